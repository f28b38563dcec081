//! `sandswim simulate SCENE --out OUT`: every run of a scene (its views × its sweep), with a
//! progress bar over frames; DEM runs already finished for the same scene are kept unless
//! `--force`.

use crate::progress::Progress;
use anyhow::Context;
use rayon::prelude::*;
use sandswim_sim::simulate::{simulate as simulate_scene, simulate_with};
use sandswim_sim::Scene;
use std::path::Path;

pub fn simulate(scene_path: &Path, out: &Path, quiet: bool, force: bool) -> anyhow::Result<i32> {
    simulate_logged(scene_path, out, quiet, !quiet, force)
}

/// [`simulate`], with the progress and each run's result line unless `quiet`, and the list of
/// the run folders written only when `list` (`reproduce` runs many scenes and lists its own).
pub fn simulate_logged(scene_path: &Path, out: &Path, quiet: bool, list: bool, force: bool) -> anyhow::Result<i32> {
    let scenes = Scene::load(scene_path)?;
    if let Some(why) = scenes.first().and_then(|s| s.tier_reason.as_ref()) {
        if !quiet {
            println!("{}: tier auto → {} ({why})", scene_path.display(), scenes[0].tier.name());
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let frames: usize = scenes.iter().map(|s| s.times().len() * s.views.len()).sum();
    let progress = Progress::new(quiet);
    let bar = progress.overall(frames, "frames");
    // DEM runs one after another (each uses every core); the others in parallel.
    let dem = scenes.iter().any(|s| s.tier == sandswim_sim::scene::Tier::Dem);
    let results: Vec<_> = if dem {
        scenes
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let label = if s.label.is_empty() { s.name.clone() } else { format!("{} {}", s.name, s.label) };
                let mut tell = progress.teller(&bar, format!("run {} of {} ({label})", k + 1, scenes.len()));
                let r = simulate_with(s, out, Some(&sandswim_ingest::OpenCvVideo), &|| bar.inc(1), &mut tell, force);
                if let Ok(w) = &r {
                    if let Some(p) = w.runs.first().and_then(|d| std::fs::read(d.join("truth.json")).ok()) {
                        if let Ok(t) = serde_json::from_slice::<serde_json::Value>(&p) {
                            let kept = if w.kept { " (kept from an earlier run of the same scene; --force runs it again)" } else { "" };
                            progress.println(&format!(
                                "{label}: η = {:.3}, {:.3} bl/cycle, {} grains ({:.0} simulated at a time), {}{kept}",
                                t["wave_efficiency"].as_f64().unwrap_or(f64::NAN),
                                t["forward_speed_bl_per_cycle"].as_f64().unwrap_or(f64::NAN),
                                t["particles"],
                                t["active_particles"].as_f64().unwrap_or(f64::NAN),
                                model_cost_text(&t)
                            ));
                        }
                    }
                }
                r
            })
            .collect()
    } else {
        scenes.par_iter().map(|s| simulate_scene(s, out, Some(&sandswim_ingest::OpenCvVideo), &|| bar.inc(1))).collect()
    };
    bar.finish_and_clear();
    let mut runs = Vec::new();
    for r in results {
        let w = r?;
        for n in &w.notes {
            eprintln!("warning: {n}");
        }
        runs.extend(w.runs);
    }
    if list {
        println!("{} runs written ({} frames):", runs.len(), frames);
        for r in &runs {
            println!("  {}", r.display());
        }
        println!("next: sandswim process {} --out <OUT>", out.display());
    }
    Ok(0)
}

/// A run's model wall time as the summary line gives it: in all, and per simulated cycle (a DEM
/// run's swim apart from its bed's preparation; a truth without the DEM's cost, in seconds
/// either way), from its truth.json.
fn model_cost_text(truth: &serde_json::Value) -> String {
    let (wall, cycles) = (truth["model_wall_s"].as_f64().unwrap_or(f64::NAN), truth["cycles"].as_f64().unwrap_or(f64::NAN));
    match truth["model_cost"]["bed_s"].as_f64() {
        Some(bed) => format!("{wall:.0} s: the bed {bed:.0} s, the swim {:.0} s a simulated cycle", (wall - bed) / cycles),
        None => format!("{wall:.3} s, {:.3} s a simulated cycle", wall / cycles),
    }
}
