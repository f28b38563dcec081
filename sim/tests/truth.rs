//! The truth a renderer records is what it drew: true mid-lines lie on the centre line of the
//! rendered body, measured from the rendered image alone; the body keeps its length; the same
//! seed gives the same files.

use sandswim_sim::centre_line::CentreLine;
use sandswim_sim::render::xray::{body_coverage, MediumLook};
use sandswim_sim::render::{Camera, XrayDorsal, XraySettings};
use sandswim_sim::simulate::{motion, simulate};
use sandswim_sim::Scene;
use std::path::Path;

const SCENE: &str = r#"
name = "truth-test"
body = "sandfish"
cycles = 1.0
fps = 60
heading_deg = 23
[gait]
amplitude_to_wavelength = 0.25
periods_on_body = 1.0
frequency_hz = 2.0
wave_efficiency = 0.5
[[view]]
kind = "xray-dorsal"
width = 400
height = 400
mm_per_px = 0.5
"#;

fn scene(text: &str) -> Scene {
    Scene::parse(text, Path::new("truth-test.toml")).unwrap().remove(0)
}

/// Radius of the circle through three points.
fn curvature_radius(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let d = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
    let cross = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
    if cross < 1e-12 {
        f64::INFINITY
    } else {
        d(a, b) * d(b, c) * d(c, a) / (2.0 * cross)
    }
}

/// Offset (px) along the normal of the centroid of the image's profile across the body at
/// each station in `range` whose bend is gentle enough for the profile to be defined (where
/// the curvature radius nears the half-width, the inner side pinches and "across the body"
/// has no single answer). The centroid is taken over the pixels of a short strip across the
/// body, weighted by a tent of ±4 px along it, so the pixel lattice averages out.
fn centre_offsets(img: &dyn Fn(usize, usize) -> f64, st: &[[f64; 2]], half_width_px: f64, range: std::ops::Range<usize>) -> Vec<f64> {
    range
        .filter(|&i| curvature_radius(st[i - 2], st[i], st[i + 2]) > 3.0 * half_width_px)
        .map(|i| {
            let (a, b) = (st[i - 1], st[i + 1]);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let t = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
            let n = [-t[1], t[0]];
            let reach = half_width_px + 3.0;
            let (mut m0, mut m1) = (0.0, 0.0);
            let c = st[i];
            // Signed curvature (towards +n): across the strip the centre line itself bends
            // away from the straight normal by κ a²/2 at distance a along it.
            let (p, q) = (st[i - 2], st[i + 2]);
            let cross = (c[0] - p[0]) * (q[1] - c[1]) - (c[1] - p[1]) * (q[0] - c[0]);
            let dd = |u: [f64; 2], v: [f64; 2]| ((u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2)).sqrt();
            let kappa = 2.0 * cross / (dd(p, c) * dd(c, q) * dd(p, q));
            let r = reach.ceil() as i64 + 5;
            for y in (c[1] as i64 - r)..=(c[1] as i64 + r) {
                for x in (c[0] as i64 - r)..=(c[0] as i64 + r) {
                    let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                    let (along, across) = (dx * t[0] + dy * t[1], dx * n[0] + dy * n[1]);
                    let across = across - 0.5 * kappa * along * along;
                    let w = (1.0 - along.abs() / 4.0).max(0.0);
                    if w > 0.0 && across.abs() <= reach && x >= 0 && y >= 0 {
                        let v = w * img(x as usize, y as usize);
                        m0 += v;
                        m1 += v * across;
                    }
                }
            }
            if std::env::var("TRUTH_DEBUG").is_ok() && (m1 / m0).abs() > 0.045 {
                eprintln!(
                    "station {i}: offset {:.3}, curvature radius {:.1} px (half-width {half_width_px:.1})",
                    m1 / m0,
                    curvature_radius(st[i - 2], st[i], st[i + 2])
                );
            }
            m1 / m0
        })
        .collect()
}

/// Stations of the untapered trunk, from L/6 to 3L/5 with a margin: where the width changes
/// along a bend, the profile across the normal is lopsided by the geometry of the taper itself
/// (the tapered snout and tail skew it by up to ~0.17 px at A/λ 0.25), whatever the truth.
/// Stations 7–25 are 21–75 mm from the snout.
const TRUNK: std::ops::Range<usize> = 7..25;

#[test]
fn true_midlines_lie_on_the_rendered_centre_line() {
    check_centre_line(SCENE, TRUNK);
    // The flat-head variant does not taper: every station but the tips.
    check_centre_line(&SCENE.replace("body = \"sandfish\"", "body = \"sandfish-flat-head\""), 3..38);
}

fn check_centre_line(text: &str, range: std::ops::Range<usize>) {
    let s = scene(text);
    let m = motion(&s).unwrap();
    let spec = &s.views[0];
    let cam = Camera { width: spec.width, height: spec.height, mm_per_px: spec.mm_per_px, centre_mm: m.centre_mm };
    let quiet = XraySettings {
        photons_per_px: 0.0,
        grain_texture: 0.0,
        blur_px: 0.0,
        vignetting: 0.0,
        field_of_view: 0.0,
        ..XraySettings::default()
    };
    let renderer = XrayDorsal::new(cam, quiet, MediumLook { grain_mm: 3.0, packing_fraction: 0.6 }, 1);
    let mut worst_cov: f64 = 0.0;
    let mut worst_img: f64 = 0.0;
    for (i, pose) in m.poses.iter().enumerate().step_by(5) {
        let st = CentreLine::of(&s.body, &pose.joints).map(|p| cam.to_px(p)).stations(41);
        let half = cam.len_px(s.body.max_width_mm) / 2.0;
        // 1. The body's area coverage.
        let cov = body_coverage(&cam, &s.body, pose);
        let offs = centre_offsets(&|x, y| cov.at(x, y) as f64, &st, half, range.clone());
        if std::env::var("TRUTH_DEBUG").is_ok() {
            eprintln!("frame {i}: {:?}", offs.iter().map(|o| (o * 100.0).round() / 100.0).collect::<Vec<_>>());
        }
        for o in offs {
            worst_cov = worst_cov.max(o.abs());
        }
        // 2. The rendered (noiseless) frame itself: brightness above the empty bed.
        let f = renderer.render(i, &s.body, pose, &m.depth_mm[i]);
        let sandswim_frames::Pixels::Gray8(px) = &f.pixels else { panic!() };
        let w = f.width as usize;
        let bg = renderer.settings.background_grey;
        let img = |x: usize, y: usize| px[y * w + x] as f64 - bg;
        for o in centre_offsets(&img, &st, half, range.clone()) {
            worst_img = worst_img.max(o.abs());
        }
    }
    assert!(worst_cov < 0.05, "coverage centre off the true mid-line by up to {worst_cov} px");
    // 8-bit rounding of a noiseless frame adds its own jitter; the bound is looser there.
    assert!(worst_img < 0.05, "rendered frame centre off the true mid-line by up to {worst_img} px");
    eprintln!("{}: worst centre offset: coverage {worst_cov:.4} px, 8-bit frame {worst_img:.4} px", s.body.kind.name());
}

#[test]
fn body_length_is_constant() {
    for text in [
        SCENE.to_string(),
        SCENE
            .replace("body = \"sandfish\"", "body = \"robot\"")
            .replace("amplitude_to_wavelength = 0.25", "amplitude_to_wavelength = 0.2\nkind = \"serpenoid\"")
            .replace("mm_per_px = 0.5", "mm_per_px = 1.5"),
    ] {
        let s = scene(&text);
        let m = motion(&s).unwrap();
        let mut chords = Vec::new();
        for pose in &m.poses {
            let joints_len: f64 = pose.joints.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum();
            assert!((joints_len / s.body.length_mm - 1.0).abs() < 1e-9);
            // The true mid-line's own length (its 41 stations' chords) is constant in time.
            let st = CentreLine::of(&s.body, &pose.joints).stations(41);
            chords.push(st.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum::<f64>());
        }
        // (The robot's 7 rigid modules make corners that 41 stations cut by up to 0.14 %, so
        // its length is checked on the chain above.)
        if s.body.kind != sandswim_sim::BodyKind::Robot {
            let mean = chords.iter().sum::<f64>() / chords.len() as f64;
            let worst = chords.iter().map(|c| (c / mean - 1.0).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-3, "{}: mid-line length varies by {worst}", s.body.kind.name());
            assert!((mean / s.body.length_mm - 1.0).abs() < 3e-3);
        }
    }
}

#[test]
fn same_seed_same_files_other_seed_other_noise() {
    let tmp = tempfile::tempdir().unwrap();
    let small = SCENE
        .replace("width = 400", "width = 160")
        .replace("height = 400", "height = 160")
        .replace("mm_per_px = 0.5", "mm_per_px = 1.2")
        .replace("cycles = 1.0", "cycles = 0.2");
    let read = |dir: &Path| -> Vec<Vec<u8>> {
        let mut files: Vec<_> = std::fs::read_dir(dir.join("truth-test/xray-dorsal/frames")).unwrap().flatten().map(|e| e.path()).collect();
        files.sort();
        // truth.json but for the model's wall time, which is the one thing a rerun may change.
        let mut truth: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("truth-test/xray-dorsal/truth.json")).unwrap()).unwrap();
        assert!(truth["model_wall_s"].as_f64().unwrap() >= 0.0);
        truth.as_object_mut().unwrap().remove("model_wall_s");
        files.iter().map(|f| std::fs::read(f).unwrap()).chain([serde_json::to_vec(&truth).unwrap()]).collect()
    };
    for (i, seed) in [1, 1, 2].iter().enumerate() {
        let s = scene(&format!("seed = {seed}\n{small}"));
        simulate(&s, &tmp.path().join(i.to_string()), None, &|| {}).unwrap();
    }
    let (a, b, c) = (read(&tmp.path().join("0")), read(&tmp.path().join("1")), read(&tmp.path().join("2")));
    assert_eq!(a, b, "same seed, different files");
    assert_ne!(a[0], c[0], "another seed, same noise");
}

#[test]
fn best_sinusoid_finds_a_turned_sampled_sine() {
    let (amp, lambda, turn) = (11.0, 83.0, 0.4f64);
    let (s, c) = turn.sin_cos();
    let points: Vec<[f64; 2]> = (0..41)
        .map(|i| {
            let x = 1.1 * lambda * i as f64 / 40.0 - 30.0;
            let y = amp * (std::f64::consts::TAU * x / lambda + 0.7).sin() + 5.0;
            [c * x - s * y + 12.0, s * x + c * y - 3.0]
        })
        .collect();
    let (a, l) = sandswim_sim::truth::best_sinusoid(&points, 1.1);
    assert!((a / amp - 1.0).abs() < 1e-6 && (l / lambda - 1.0).abs() < 1e-6, "A {a}, λ {l}");
}

#[test]
fn serpenoid_calibrated_to_the_asked_amplitude() {
    let body = sandswim_sim::body::robot(7);
    let b0 = sandswim_sim::truth::serpenoid_beta0_for(&body, 0.2, 1.0).unwrap();
    let g = sandswim_sim::Gait::Serpenoid { beta0_rad: b0, periods_on_body: 1.0, frequency_hz: 1.0 };
    let (a, l) = sandswim_sim::truth::extent_wave(&body, &g);
    assert!((a / l - 0.2).abs() < 1e-6);
    assert!(sandswim_sim::truth::serpenoid_beta0_for(&body, 0.9, 1.0).is_err());
}

#[test]
fn sagittal_view_shows_depth_and_entry() {
    let text = SCENE
        .replace("kind = \"xray-dorsal\"", "kind = \"xray-sagittal\"")
        .replace("heading_deg = 23", "heading_deg = 0\nentry_angle_deg = 20\ndepth_mm = 30");
    let tmp = tempfile::tempdir().unwrap();
    let s = scene(&text);
    simulate(&s, tmp.path(), None, &|| {}).unwrap();
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("truth-test/xray-sagittal/truth.json")).unwrap()).unwrap();
    let y = truth["midlines"]["y_px"].as_array().unwrap();
    let x = truth["midlines"]["x_px"].as_array().unwrap();
    // At the start the head is at the surface and the body lies on it; by the last frame the
    // front of the body follows the 20° path down: head and station 8 both on the slope.
    let last = y.len() - 41;
    let at = |k: usize| (x[last + k].as_f64().unwrap(), y[last + k].as_f64().unwrap());
    let ((hx, hy), (sx, sy), (_, ty)) = (at(0), at(8), at(40));
    assert!(hy > sy && sy > ty, "head {hy}, station 8 {sy}, tail {ty}");
    let slope = (hy - sy) / (hx - sx);
    assert!((slope - 20f64.to_radians().tan()).abs() < 1e-3, "slope {slope}");
    // Nothing goes deeper than the swimming depth, 30 mm = 60 px below the surface line.
    let surface = 0.3 * 400.0 - 0.5;
    assert!(y.iter().all(|v| v.as_f64().unwrap() - surface <= 60.0 + 1e-9));
}
