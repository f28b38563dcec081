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

/// Distance from a point to a polyline.
fn to_curve(p: (f64, f64), c: &[(f64, f64)]) -> f64 {
    c.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let u = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy).max(1e-12)).clamp(0.0, 1.0);
            ((p.0 - a.0 - u * dx).powi(2) + (p.1 - a.1 - u * dy).powi(2)).sqrt()
        })
        .fold(f64::MAX, f64::min)
}

/// Per-frame RMS distance (px) from the tracked stations to the true centre line, the frames
/// whose head was swapped, the frames tracked, and the median relative length error.
pub fn errors(run: &Path, out: &Path) -> (Vec<f64>, usize, usize, f64) {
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
    let mut len_err = Vec::new();
    for (f, pts) in &rows {
        let truth_pts: Vec<(f64, f64)> = (0..tf.len()).filter(|&i| tf[i] as usize == *f).map(|i| (tx[i], ty[i])).collect();
        let d = |a: &[(f64, f64)], b: &[(f64, f64)]| (a.iter().zip(b).map(|(p, q)| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        let rev: Vec<(f64, f64)> = pts.iter().rev().cloned().collect();
        let (fwd, bwd) = (d(pts, &truth_pts), d(&rev, &truth_pts));
        if bwd < fwd {
            swapped += 1;
        }
        let line = |p: &[(f64, f64)]| p.windows(2).map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt()).sum::<f64>();
        len_err.push((line(pts) / line(&truth_pts) - 1.0).abs());
        rms.push((pts.iter().map(|p| to_curve(*p, &truth_pts).powi(2)).sum::<f64>() / pts.len() as f64).sqrt());
    }
    let n = rows.len();
    len_err.sort_by(|a, b| a.total_cmp(b));
    (rms, swapped, n, len_err.get(len_err.len() / 2).copied().unwrap_or(1.0))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Without noise or grain texture: what is left is each method's bias.
#[test]
fn noiseless_bias() {
    let quiet = SCENE.replace("mm_per_px = 0.5", "mm_per_px = 0.5\nphotons_per_px = 0\ngrain_texture = 0");
    check_methods(&quiet, "acc-quiet", &[(Method::Skeleton, 0.7), (Method::Contour, 0.6), (Method::Model, 0.15)]);
}

/// At the default dose (800 photons per pixel, grain texture, intensifier blur).
#[test]
fn every_method_tracks_a_rendered_sandfish() {
    check_methods(SCENE, "acc", &[(Method::Skeleton, 0.8), (Method::Contour, 0.6), (Method::Model, 0.3)]);
}

fn check_methods(scene_text: &str, sub: &str, methods: &[(Method, f64)]) {
    let tmp = tempfile::tempdir().unwrap();
    // TRACK_DEBUG_DIR keeps the rendered run and the outputs for a look.
    let base: std::path::PathBuf = std::env::var("TRACK_DEBUG_DIR").map(Into::into).unwrap_or_else(|_| tmp.path().to_path_buf());
    let base = base.join(sub);
    let scene = sandswim_sim::Scene::parse(scene_text, Path::new("acc.toml")).unwrap().remove(0);
    sandswim_sim::simulate::simulate(&scene, &base, &|| {}).unwrap();
    let run = base.join("acc/xray-dorsal");
    let folder = RunFolder::open(&run).unwrap();
    let samples = background_samples(&folder, None).unwrap();
    let frames = scene.times().len();
    let mut failures = Vec::new();
    for &(method, bound) in methods {
        let out = base.join(method.name());
        let opts = TrackOptions { method, overlay_frames: 2, ..TrackOptions::default() };
        let s = track_run(&folder, None, 0.5, &samples, &out, &opts, &|| {}).unwrap();
        eprintln!("{}: summary {:?}", method.name(), s.flag_counts);
        let (mut rms, swapped, n, len_err) = errors(&run, &out);
        if rms.is_empty() {
            failures.push(format!("{}: no frame tracked", method.name()));
            continue;
        }
        let med = median(&mut rms);
        eprintln!("threshold {} noise {} contrast {} polarity {}", s.threshold, s.noise_sigma, s.contrast, s.polarity);
        eprintln!("{}: median RMS to the true centre line {med:.3} px, worst {:.3}, length off by {:.2} %, {n}/{frames} frames tracked, {swapped} swapped, flags {:?}", method.name(), rms.last().unwrap(), 100.0 * len_err, s.flag_counts);
        if len_err > 0.03 {
            failures.push(format!("{}: length off by {:.1} %", method.name(), 100.0 * len_err));
        }
        if swapped > 0 {
            failures.push(format!("{}: head swapped in {swapped} frames", method.name()));
        }
        if n * 100 < frames * 99 {
            failures.push(format!("{}: {n} of {frames} frames tracked", method.name()));
        }
        if med > bound {
            failures.push(format!("{}: median RMS {med:.3} px > {bound}", method.name()));
        }
        if !s.head_certain {
            failures.push(format!("{}: head uncertain", method.name()));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
