//! `sandswim simulate SCENE --out OUT`: every run of a scene (its views × its sweep), with a
//! progress bar over frames.

use crate::progress::Progress;
use anyhow::Context;
use rayon::prelude::*;
use sandswim_sim::simulate::simulate as simulate_scene;
use sandswim_sim::Scene;
use std::path::Path;

pub fn simulate(scene_path: &Path, out: &Path, quiet: bool) -> anyhow::Result<i32> {
    let scenes = Scene::load(scene_path)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let frames: usize = scenes.iter().map(|s| s.times().len() * s.views.len()).sum();
    let progress = Progress::new(quiet);
    let bar = progress.overall(frames, "frames");
    let results: Vec<_> = scenes.par_iter().map(|s| simulate_scene(s, out, &|| bar.inc(1))).collect();
    bar.finish_and_clear();
    let mut runs = Vec::new();
    for r in results {
        let w = r?;
        for n in &w.notes {
            eprintln!("warning: {n}");
        }
        runs.extend(w.runs);
    }
    if !quiet {
        println!("{} runs written ({} frames):", runs.len(), frames);
        for r in &runs {
            println!("  {}", r.display());
        }
        println!("next: sandswim process {} --out <OUT>", out.display());
    }
    Ok(0)
}
