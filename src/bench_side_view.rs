//! `sandswim bench side-view`: the side view's measures on rendered sagittal x-ray dives with
//! known truth (render → track → surface → side view), against the round-trip targets: depth
//! within 1 mm, pitch within 1°, entry angle within 2°, time to bury within two frames. One
//! condition at a time varies from a 20° dive to 25 mm at 0.6 mm/px and 800 photons/px: the
//! entry angle, the pixel size and the dose.

use crate::progress::Progress;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Clone, Copy)]
struct Dive {
    angle_deg: f64,
    mm_per_px: f64,
    photons: f64,
}

const DEFAULT: Dive = Dive { angle_deg: 20.0, mm_per_px: 0.6, photons: 800.0 };
const FPS: f64 = 100.0;
const FREQUENCY_HZ: f64 = 2.0;

fn scene_text(name: &str, seed: u64, d: Dive) -> String {
    // The same field of view (384 × 192 mm) at every pixel size.
    let (w, h) = ((384.0 / d.mm_per_px).round(), (192.0 / d.mm_per_px).round());
    format!(
        "name = \"{name}\"\nbody = \"sandfish\"\ntier = \"kinematic\"\ncycles = 5\nfps = {FPS}\nseed = {seed}\ndepth_mm = 25\n\
         entry_angle_deg = {}\n[gait]\namplitude_to_wavelength = 0.2\nfrequency_hz = {FREQUENCY_HZ}\nwave_efficiency = 0.5\n\
         [medium]\nname = \"glass-3mm\"\n[[view]]\nkind = \"xray-sagittal\"\nwidth = {w}\nheight = {h}\nmm_per_px = {}\nphotons_per_px = {}\n",
        d.angle_deg, d.mm_per_px, d.photons
    )
}

/// (label, summary value, truth key, target, unit): errors are absolute.
const QUANTITIES: [(&str, &str, f64, &str); 5] = [
    ("depth", "depth_mm", 1.0, "mm"),
    ("pitch", "pitch_deg", 1.0, "°"),
    ("entry angle", "entry_angle_deg", 2.0, "°"),
    ("time to bury", "time_to_bury_s", 2.0 / FPS, "s"),
    ("vertical displacement per cycle", "vertical_displacement_per_cycle_mm", f64::NAN, "mm"),
];

fn measured(side: &sandswim_reports::SideView, key: &str) -> Option<f64> {
    match key {
        "depth_mm" => side.depth_mm.value,
        "pitch_deg" => side.pitch_deg,
        "entry_angle_deg" => side.entry_angle_deg,
        "time_to_bury_s" => side.time_to_bury_s,
        "vertical_displacement_per_cycle_mm" => side.vertical_displacement_per_cycle_mm,
        _ => unreachable!("a listed quantity"),
    }
}

fn truth_of(side: &serde_json::Value, key: &str) -> Option<f64> {
    match key {
        "depth_mm" => side["depth_mm"]["value"].as_f64(),
        "vertical_displacement_per_cycle_mm" => side["vertical_speed_mm_s"].as_f64().map(|v| v / FREQUENCY_HZ),
        k => side[k].as_f64(),
    }
}

pub fn side_view(seeds: u64, markdown: Option<&Path>, quiet: bool) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let tmp = tempfile::tempdir()?;
    let sim = tmp.path().join("sim");
    let mut conditions: Vec<(String, Dive)> = vec![("default (20°, 0.6 mm/px, 800 photons/px)".into(), DEFAULT)];
    for angle_deg in [12.0, 30.0] {
        conditions.push((format!("entry {angle_deg}°"), Dive { angle_deg, ..DEFAULT }));
    }
    for mm_per_px in [0.4, 0.8] {
        conditions.push((format!("{mm_per_px} mm/px"), Dive { mm_per_px, ..DEFAULT }));
    }
    conditions.push(("200 photons/px".into(), Dive { photons: 200.0, ..DEFAULT }));
    let scenes: Vec<(usize, String, String)> = conditions
        .iter()
        .enumerate()
        .flat_map(|(i, (_, d))| {
            (0..seeds).map(move |s| (i, format!("dive{i}-{s}"), scene_text(&format!("dive{i}-{s}"), 1 + 31 * i as u64 + s, *d)))
        })
        .collect();
    let progress = Progress::new(quiet);
    let bar = progress.overall(scenes.len(), "dives rendered");
    scenes.par_iter().try_for_each(|(_, _, text)| -> anyhow::Result<()> {
        let s = sandswim_sim::Scene::parse(text, Path::new("bench-side-view.toml"))?.remove(0);
        sandswim_sim::simulate::simulate(&s, &sim, Some(&sandswim_ingest::OpenCvVideo), &|| {})?;
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let opts = sandswim_tracking::TrackOptions { overlay_frames: 0, ..Default::default() };
    let (_, rows) = crate::process::process(std::slice::from_ref(&sim), &tmp.path().join("out"), true, &opts, &[], true)?;
    // Per scene, (measured, truth) of each quantity.
    let pairs = |name: &str| -> Option<Vec<(Option<f64>, Option<f64>)>> {
        let run = format!("{name}/xray-sagittal");
        let row = rows.iter().find(|r| r.run == run)?;
        let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(sim.join(&run).join("truth.json")).ok()?).ok()?;
        Some(QUANTITIES.iter().map(|q| (measured(&row.side_view, q.1), truth_of(&truth["side_view"], q.1))).collect())
    };
    let mut md = String::new();
    writeln!(
        md,
        "Rendered sandfish dives (sagittal x-ray, kinematic, 2 Hz, A/λ 0.2, η 0.5, to 25 mm, {FPS} fps, 5 cycles), `process` \
         with its defaults; each cell the worst of {seeds} seeds, measured − truth (truth in brackets). Targets: depth 1 mm, \
         pitch 1°, entry 2°, time to bury two frames ({:.2} s).\n",
        2.0 / FPS
    )?;
    writeln!(
        md,
        "| condition | {} |\n|---|---|---|---|---|---|",
        QUANTITIES.iter().map(|q| format!("{} ({})", q.0, q.3)).collect::<Vec<_>>().join(" | ")
    )?;
    for (i, (label, _)) in conditions.iter().enumerate() {
        let per_seed: Vec<Vec<(Option<f64>, Option<f64>)>> = scenes.iter().filter(|s| s.0 == i).filter_map(|s| pairs(&s.1)).collect();
        let cells: Vec<String> = (0..QUANTITIES.len())
            .map(|q| {
                let worst = per_seed.iter().map(|p| p[q]).fold(None, |w: Option<(Option<f64>, Option<f64>)>, p| {
                    let err = |p: (Option<f64>, Option<f64>)| p.0.zip(p.1).map_or(f64::INFINITY, |(m, t)| (m - t).abs());
                    Some(match w {
                        Some(w) if err(w) >= err(p) => w,
                        _ => p,
                    })
                });
                match worst {
                    Some((Some(m), Some(t))) => {
                        let target = QUANTITIES[q].2;
                        let miss = if target.is_finite() && (m - t).abs() > target { " ✗" } else { "" };
                        format!("{:+.3} ({t:.3}){miss}", m - t)
                    }
                    Some((m, t)) => {
                        format!("{} ({})", m.map_or("—".into(), |v| format!("{v:.3}")), t.map_or("—".into(), |v| format!("{v:.3}")))
                    }
                    None => "not processed".into(),
                }
            })
            .collect();
        writeln!(md, "| {label} | {} |", cells.join(" | "))?;
    }
    writeln!(md, "\n{} dives rendered and processed in {:.0} s.", scenes.len(), started.elapsed().as_secs_f64())?;
    print!("{md}");
    if let Some(p) = markdown {
        sandswim_core::atomic_file::write_bytes_atomic(p, md.as_bytes())?;
        println!("written: {}", p.display());
    }
    Ok(())
}
