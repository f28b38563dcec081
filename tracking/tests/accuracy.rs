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

/// Per-frame RMS distance (px) from the tracked stations to the true centre line, the frames
/// whose head was swapped, the frames tracked, and the median relative length error.
pub fn errors(run: &Path, out: &Path) -> (Vec<f64>, usize, usize, f64) {
    let e = sandswim_tracking::accuracy::frame_errors(&run.join("truth.json"), &out.join("midlines.csv")).unwrap();
    let mut len: Vec<f64> = e.iter().map(|f| f.length_error.abs()).collect();
    len.sort_by(|a, b| a.total_cmp(b));
    (e.iter().map(|f| f.rms_px).collect(), e.iter().filter(|f| f.swapped).count(), e.len(), len.get(len.len() / 2).copied().unwrap_or(1.0))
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
    sandswim_sim::simulate::simulate(&scene, &base, Some(&sandswim_ingest::OpenCvVideo), &|| {}).unwrap();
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
        eprintln!(
            "{}: median RMS to the true centre line {med:.3} px, worst {:.3}, length off by {:.2} %, {n}/{frames} frames tracked, \
            {swapped} swapped, flags {:?}",
            method.name(),
            rms.last().unwrap(),
            100.0 * len_err,
            s.flag_counts
        );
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

/// A visible-light run: the body dark on a light ground. Made from a rendered x-ray run by
/// inverting its grey levels (no field-of-view circle), labelled `view = "visible"`, polarity
/// left to the tracker.
#[test]
fn visible_light_runs_track_dark_on_light() {
    use sandswim_ingest::{FrameFormat, Pixels, RunWriter};
    let tmp = tempfile::tempdir().unwrap();
    let scene_text = SCENE.replace("mm_per_px = 0.5", "mm_per_px = 0.5\nfield_of_view = 0\nvignetting = 0");
    let scene = sandswim_sim::Scene::parse(&scene_text, Path::new("vis.toml")).unwrap().remove(0);
    sandswim_sim::simulate::simulate(&scene, tmp.path(), Some(&sandswim_ingest::OpenCvVideo), &|| {}).unwrap();
    let xray = tmp.path().join("acc/xray-dorsal");
    let visible = tmp.path().join("visible");
    let toml = std::fs::read_to_string(xray.join("run.toml")).unwrap().replace("view = \"xray-dorsal\"", "view = \"visible\"");
    let mut w = RunWriter::create(&visible, FrameFormat::Png, 100.0, &toml).unwrap();
    for mut f in RunFolder::open(&xray).unwrap().frames(None).unwrap() {
        if let Pixels::Gray8(p) = &mut f.pixels {
            p.iter_mut().for_each(|v| *v = 255 - *v);
        }
        w.write(&f).unwrap();
    }
    w.finish().unwrap();
    std::fs::copy(xray.join("truth.json"), visible.join("truth.json")).unwrap();
    let folder = RunFolder::open(&visible).unwrap();
    let samples = background_samples(&folder, None).unwrap();
    let out = tmp.path().join("out");
    let s = track_run(&folder, None, 0.5, &samples, &out, &TrackOptions::default(), &|| {}).unwrap();
    assert!(s.polarity.starts_with("dark-on-light"), "{}", s.polarity);
    let (mut rms, swapped, n, _) = errors(&visible, &out);
    let med = median(&mut rms);
    assert_eq!(swapped, 0);
    assert!(n * 100 >= scene.times().len() * 99, "{n} frames tracked");
    assert!(med < 0.4, "median RMS {med} px");
}

/// A body that barely advances (η 0.05 at A/λ 0.05: it moves less than its width over the
/// run) covers the core of its path in every background sample; the background must not keep
/// a ghost of it, or the mask loses the body's core (a whole ghost left the model 3.7 px and the
/// contour 4.4 px off the true centre line; de-ghosting, 0.76 and 1.07 px; with each sample's
/// mask also taken against the bed without the bodies, 0.44 and 0.77 px). The bed under that
/// core is never seen: filled smooth, it lacks the grain texture the frames show there, so the
/// bounds are looser than a moving body's.
#[test]
fn a_body_that_barely_moves_leaves_no_ghost() {
    let slow = SCENE
        .replace("amplitude_to_wavelength = 0.22", "amplitude_to_wavelength = 0.05")
        .replace("wave_efficiency = 0.54", "wave_efficiency = 0.05");
    check_methods(&slow, "acc-slow", &[(Method::Model, 0.6), (Method::Contour, 1.0)]);
}
