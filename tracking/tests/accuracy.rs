//! Tracking on rendered sequences with known truth: mid-line error, head order, frames tracked.

use sandswim_ingest::RunFolder;
use sandswim_tracking::track::background_samples;
use sandswim_tracking::{track_run, Method, TrackOptions};
use std::path::Path;

pub const SCENE: &str = r#"
name = "acc"
body = "sandfish"
cycles = 1.5
fps = 100
heading_deg = 17
recoil = "free"
[gait]
amplitude_to_wavelength = 0.22
frequency_hz = 2.0
wave_efficiency = 0.54
[[view]]
kind = "xray-dorsal"
width = 400
height = 400
mm_per_px = 0.5
"#;

/// Per-frame RMS distance (px) between tracked and true stations, and whether each frame's
/// head is at the true snout (not swapped).
pub fn errors(run: &Path, out: &Path) -> (Vec<f64>, usize, usize) {
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("truth.json")).unwrap()).unwrap();
    let m = &truth["midlines"];
    let col = |v: &serde_json::Value, k: &str| v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect::<Vec<f64>>();
    let (tf, tx, ty) = (col(m, "frame"), col(m, "x_px"), col(m, "y_px"));
    let text = std::fs::read_to_string(out.join("midlines.csv")).unwrap();
    let mut rows: std::collections::BTreeMap<usize, Vec<(f64, f64)>> = Default::default();
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let (f, x, y) = (c[0].parse::<usize>().unwrap(), c[4].parse::<f64>().unwrap_or(f64::NAN), c[5].parse::<f64>().unwrap_or(f64::NAN));
        if c[9].is_empty() || c[9] == "rejoined" {
            rows.entry(f).or_default().push((x, y));
        }
    }
    let (mut rms, mut swapped) = (Vec::new(), 0);
    for (f, pts) in &rows {
        let truth_pts: Vec<(f64, f64)> = (0..tf.len()).filter(|&i| tf[i] as usize == *f).map(|i| (tx[i], ty[i])).collect();
        let d = |a: &[(f64, f64)], b: &[(f64, f64)]| (a.iter().zip(b).map(|(p, q)| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        let rev: Vec<(f64, f64)> = pts.iter().rev().cloned().collect();
        let (fwd, bwd) = (d(pts, &truth_pts), d(&rev, &truth_pts));
        if bwd < fwd {
            swapped += 1;
        }
        rms.push(fwd);
    }
    let n = rows.len();
    (rms, swapped, n)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

#[test]
#[ignore = "issue 4 in progress: the tips are not yet found reliably (the snout's hook and the tail's taper); run with --ignored"]
fn every_method_tracks_a_rendered_sandfish() {
    let tmp = tempfile::tempdir().unwrap();
    // TRACK_DEBUG_DIR keeps the rendered run and the outputs for a look.
    let base: std::path::PathBuf = std::env::var("TRACK_DEBUG_DIR").map(Into::into).unwrap_or_else(|_| tmp.path().to_path_buf());
    let scene = sandswim_sim::Scene::parse(SCENE, Path::new("acc.toml")).unwrap().remove(0);
    sandswim_sim::simulate::simulate(&scene, &base, &|| {}).unwrap();
    let run = base.join("acc/xray-dorsal");
    let folder = RunFolder::open(&run).unwrap();
    let samples = background_samples(&folder, None).unwrap();
    let frames = scene.times().len();
    for (method, bound) in [(Method::Model, 0.3), (Method::Contour, 0.6), (Method::Skeleton, 0.8)] {
        let out = base.join(method.name());
        let opts = TrackOptions { method, overlay_frames: 2, ..TrackOptions::default() };
        let s = track_run(&folder, None, 0.5, &samples, &out, &opts, &|| {}).unwrap();
        eprintln!("{}: summary {:?}", method.name(), s.flag_counts);
        let (mut rms, swapped, n) = errors(&run, &out);
        let med = median(&mut rms);
        eprintln!("threshold {} noise {} contrast {} polarity {}", s.threshold, s.noise_sigma, s.contrast, s.polarity);
        eprintln!("{}: median RMS {med:.3} px, worst {:.3}, {n}/{frames} frames tracked, {swapped} swapped, flags {:?}", method.name(), rms.last().unwrap(), s.flag_counts);
        assert_eq!(swapped, 0, "{}: head swapped", method.name());
        assert!(n * 100 >= frames * 99, "{}: {n} of {frames} frames tracked", method.name());
        assert!(med <= bound, "{}: median RMS {med} px", method.name());
        assert!(s.head_certain, "{}", method.name());
    }
}
