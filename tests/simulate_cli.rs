//! `sandswim simulate` on the shipped scenes writes run folders that `sandswim process` reads;
//! a distorted x-ray run brings the grid image that lets ingest undo the distortion.

use assert_cmd::Command;
use std::path::Path;

fn sandswim() -> Command {
    let mut c = Command::cargo_bin("sandswim").unwrap();
    c.arg("--quiet");
    c
}

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The fitter's result on a run's true mid-lines (`truth.json`'s `midlines`, in mm).
fn fit_true_midlines(truth: &serde_json::Value) -> sandswim_fitting::RunFit {
    let column = |k: &str| truth["midlines"][k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<f64>>();
    let (frame, t, x, y) = (column("frame"), column("t_s"), column("x_mm"), column("y_mm"));
    let k = frame.iter().filter(|&&f| f == frame[0]).count();
    let frames: Vec<Vec<[f64; 2]>> = (0..frame.len() / k).map(|i| (0..k).map(|s| [x[i * k + s], y[i * k + s]]).collect()).collect();
    let times = (0..frames.len()).map(|i| t[i * k]).collect();
    sandswim_fitting::fit_run(&sandswim_fitting::MidlineSeries::from_frames(times, frames), &sandswim_fitting::Acceptance::default())
        .unwrap()
}

#[test]
fn shipped_scenes_simulate_and_process() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    for scene in ["scenes/sandfish-kinematic.toml", "scenes/robot-kinematic.toml"] {
        sandswim().arg("simulate").arg(repo(scene)).arg("--out").arg(&sim).assert().success();
    }
    for run in ["sandfish-kinematic/xray-dorsal", "sandfish-kinematic/xray-sagittal", "robot-kinematic/overhead"] {
        let dir = sim.join(run);
        assert!(dir.join("run.toml").is_file() && dir.join("truth.json").is_file(), "{run}");
        let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("truth.json")).unwrap()).unwrap();
        assert_eq!(truth["frames"], truth["frames_in_view"], "{run}: body leaves the view");
        let n = truth["frames"].as_u64().unwrap() as usize;
        assert_eq!(truth["midlines"]["x_px"].as_array().unwrap().len(), n * 41);
        for key in ["amplitude_mm", "wavelength_mm", "frequency_hz", "forward_speed_mm_s", "wave_efficiency", "periods_on_body"] {
            assert!(truth[key].as_f64().unwrap() > 0.0, "{run}: {key}");
        }
    }
    let robot: serde_json::Value =
        serde_json::from_slice(&std::fs::read(sim.join("robot-kinematic/overhead/truth.json")).unwrap()).unwrap();
    // The robot's truth is its chain's fitted sinusoid: what the fitter makes of its true
    // mid-lines, not the extent A/λ of 0.2 that set its β0.
    let fitted = fit_true_midlines(&robot);
    for (key, value) in [
        ("amplitude_mm", fitted.amplitude_mm.value),
        ("wavelength_mm", fitted.wavelength_mm.value),
        ("amplitude_to_wavelength", fitted.amplitude_to_wavelength.value),
    ] {
        let truth = robot[key].as_f64().unwrap();
        assert!((truth / value - 1.0).abs() < 0.01, "robot {key}: truth {truth}, fit of the true mid-lines {value}");
    }
    assert!(
        (robot["amplitude_to_wavelength"].as_f64().unwrap() - 0.2).abs() > 0.01,
        "a 7-link chain is not a sinusoid: its fitted A/λ is not its extent's"
    );
    assert_eq!(robot["markers"]["name"].as_array().unwrap().len(), 2 * robot["frames"].as_u64().unwrap() as usize);
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).assert().success();
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().filter(|l| l.contains(",ok,")).count(), 3, "{summary}");
    assert!(summary.contains("sim:sandfish") && summary.contains("plastic-6mm"), "{summary}");
}

#[test]
fn pincushion_runs_carry_their_calibration() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("distorted.toml");
    std::fs::write(
        &scene,
        r#"
name = "distorted"
body = "sandfish"
cycles = 0.25
fps = 100
[gait]
amplitude_to_wavelength = 0.2
frequency_hz = 2.0
wave_efficiency = 0.5
[[view]]
kind = "xray-dorsal"
width = 400
height = 400
mm_per_px = 0.6
pincushion_k1 = 0.12
"#,
    )
    .unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    sandswim().arg("simulate").arg(&scene).arg("--out").arg(&sim).assert().success();
    let run = sim.join("distorted/xray-dorsal");
    let toml = std::fs::read_to_string(run.join("run.toml")).unwrap();
    assert!(toml.contains("[calibration]") && run.join("calibration.png").is_file(), "{toml}");
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).assert().success();
    let ingest: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("distorted/xray-dorsal/ingest.json")).unwrap()).unwrap();
    let cal = &ingest["calibration"];
    // The grid gives back the rendered scale and a pincushion of the rendered strength.
    assert!((cal["mm_per_px"].as_f64().unwrap() / 0.6 - 1.0).abs() < 0.01, "{cal}");
    assert!(cal["reprojection_rms_px"].as_f64().unwrap() < 0.3, "{cal}");
    assert!(cal["k1"].as_f64().unwrap() > 0.05, "{cal}");
}

#[test]
fn bad_scene_names_file_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("bad.toml");
    std::fs::write(
        &scene,
        "name = \"x\"\nbody = \"sandfish\"\ncycles = 1\nfps = 100\n[gait]\nfrequency_hz = 2\nwave_efficiency = \
        0.5\n[[view]]\nkind = \"xray-dorsal\"\nmm_per_px = 0.5\n",
    )
    .unwrap();
    let out = sandswim().arg("simulate").arg(&scene).arg("--out").arg(tmp.path().join("o")).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("bad.toml") && err.contains("gait.amplitude_to_wavelength"), "{err}");
}

/// A slow swimmer: the kinematic robot (η 0.34 at 0.5 Hz, 100 fps) moves 0.03 body lengths in
/// the tracker's first 32 frames, too little to tell its untapered ends apart; the tracker waits
/// for more motion, and tracks every frame head first.
#[test]
fn a_slow_untapered_swimmer_is_tracked_head_first() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("scenes/robot-kinematic.toml")).unwrap();
    let view = text.find("[[view]]").unwrap();
    let scene = tmp.path().join("robot-xray.toml");
    std::fs::write(&scene, format!("{}[[view]]\nkind = \"xray-dorsal\"\nwidth = 640\nheight = 480\nmm_per_px = 1.5\n", &text[..view]))
        .unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    sandswim().arg("simulate").arg(&scene).arg("--out").arg(&sim).assert().success();
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).assert().success();
    let run = sim.join("robot-kinematic/xray-dorsal");
    let errors =
        sandswim_tracking::accuracy::frame_errors(&run.join("truth.json"), &out.join("robot-kinematic/xray-dorsal/midlines.csv")).unwrap();
    let frames = serde_json::from_slice::<serde_json::Value>(&std::fs::read(run.join("truth.json")).unwrap()).unwrap()["frames"]
        .as_u64()
        .unwrap() as usize;
    assert!(errors.len() * 100 >= frames * 99, "{} of {frames} frames tracked", errors.len());
    assert_eq!(errors.iter().filter(|e| e.swapped).count(), 0, "head swapped");
}

#[test]
fn process_tracks_rendered_runs_head_first() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    for scene in ["scenes/sandfish-kinematic.toml", "scenes/robot-kinematic.toml"] {
        sandswim().arg("simulate").arg(repo(scene)).arg("--out").arg(&sim).assert().success();
    }
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).args(["--method", "contour"]).assert().success();
    // Dorsal x-ray: every frame tracked, the head at the true snout, within a pixel of the truth.
    let run = sim.join("sandfish-kinematic/xray-dorsal");
    let res = out.join("sandfish-kinematic/xray-dorsal");
    let header = std::fs::read_to_string(res.join("midlines.csv")).unwrap();
    assert_eq!(header.lines().next().unwrap(), "frame,t_s,station,s_mm,x_px,y_px,x_mm,y_mm,quality,flags");
    let errors = sandswim_tracking::accuracy::frame_errors(&run.join("truth.json"), &res.join("midlines.csv")).unwrap();
    let frames: usize = serde_json::from_slice::<serde_json::Value>(&std::fs::read(run.join("truth.json")).unwrap()).unwrap()["frames"]
        .as_u64()
        .unwrap() as usize;
    assert!(errors.len() * 100 >= frames * 99, "{} of {frames} frames tracked", errors.len());
    assert_eq!(errors.iter().filter(|e| e.swapped).count(), 0, "head swapped");
    let mut rms: Vec<f64> = errors.iter().map(|e| e.rms_px).collect();
    rms.sort_by(|a, b| a.total_cmp(b));
    assert!(rms[rms.len() / 2] < 1.0, "median RMS {}", rms[rms.len() / 2]);
    assert!(std::fs::read_dir(res.join("overlay")).unwrap().count() >= 2);
    // Overhead robot: markers named by motion, the head mast ball in front.
    let markers = std::fs::read_to_string(out.join("robot-kinematic/overhead/markers.csv")).unwrap();
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(sim.join("robot-kinematic/overhead/truth.json")).unwrap()).unwrap();
    let row = markers.lines().nth(1).unwrap().split(',').map(str::to_owned).collect::<Vec<_>>();
    assert_eq!(row[2], "head");
    let (tx, ty) = (truth["markers"]["x_px"][0].as_f64().unwrap(), truth["markers"]["y_px"][0].as_f64().unwrap());
    assert_eq!(truth["markers"]["name"][0], "head");
    let (x, y): (f64, f64) = (row[3].parse().unwrap(), row[4].parse().unwrap());
    assert!(((x - tx).powi(2) + (y - ty).powi(2)).sqrt() < 1.0, "head ball at ({x}, {y}), truth ({tx}, {ty})");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.lines().next().unwrap().contains("frames_tracked"));
}

/// The kinematic sandfish's dorsal render, 2 cycles at A/λ `a_l`, η `eta`, 2 Hz, processed:
/// the fitted η within 0.02 of the true, and A/λ within 2 %.
fn assert_kinematic_round_trip(a_l: &str, eta: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("scenes/sandfish-kinematic.toml")).unwrap();
    let text = text
        .replace("amplitude_to_wavelength = 0.22", &format!("amplitude_to_wavelength = {a_l}"))
        .replace("wave_efficiency = 0.54", &format!("wave_efficiency = {eta}"))
        .replace("frequency_hz = 3.0", "frequency_hz = 2.0");
    let view = text.find("[[view]]\nkind = \"xray-sagittal\"").unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, text[..view].replace("cycles = 2.5", "cycles = 2")).unwrap();
    assert_scene_round_trips(&scene, tmp.path(), "sandfish-kinematic/xray-dorsal");
}

/// `simulate` of `scene` into `dir`, then `process` of its runs: the render `run` gives back
/// the η it shows (over the whole run) within 0.02, and its A/λ within 2 %.
fn assert_scene_round_trips(scene: &std::path::Path, dir: &std::path::Path, run: &str) {
    let (sim, out) = (dir.join("sim"), dir.join("out"));
    sandswim().arg("simulate").arg(scene).arg("--out").arg(&sim).assert().success();
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).assert().success();
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(sim.join(run).join("truth.json")).unwrap()).unwrap();
    let fit: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join(run).join("fit.json")).unwrap()).unwrap();
    let got = |k: &str| fit["fit"][k]["value"].as_f64().unwrap_or_else(|| panic!("{fit}"));
    let want = |k: &str| truth[k].as_f64().unwrap();
    let (eta, a_l) =
        ([got("wave_efficiency"), want("wave_efficiency_over_run")], [got("amplitude_to_wavelength"), want("amplitude_to_wavelength")]);
    eprintln!("{run}: η {:.4} (truth {:.4}), A/λ {:.4} (truth {:.4})", eta[0], eta[1], a_l[0], a_l[1]);
    assert!((eta[0] - eta[1]).abs() < 0.02, "η {} vs {}", eta[0], eta[1]);
    assert!((a_l[0] / a_l[1] - 1.0).abs() < 0.02, "A/λ {} vs {} ({:+.1} %)", a_l[0], a_l[1], 100.0 * (a_l[0] / a_l[1] - 1.0));
}

/// A body that barely advances (A/λ 0.05 at η 0.05, as the DEM sandfish at its smallest
/// amplitude) covers the core of its path in every frame the background is built from. With
/// the whole ghost of it left in the background its A/λ came back 44 % high, with de-ghosting
/// +6.4 %; with each sample's body also found against the bed without the bodies (blind to the
/// ghost) +1.4 %, η within 0.001: the round trip's 2 % holds here too.
#[test]
fn a_barely_moving_swimmer_round_trips_within_two_percent() {
    assert_kinematic_round_trip("0.05", "0.05");
}

/// A body bent tighter than its width (A/λ 0.4: the radius of curvature half the half-width
/// at the crests) folds the inside of each bend onto itself, and another part of the body lies
/// within a body width of the crest's inside: the model tracker's profiles across the body
/// there take their centroid only over the station's own cross-section (within the radius,
/// and short of a dip before another part), or the crests come back pulled inwards (A/λ 4 %
/// low).
#[test]
fn a_tightly_bent_swimmer_round_trips_within_two_percent() {
    assert_kinematic_round_trip("0.4", "0.87");
}

/// At A/λ 0.5 the body folds onto itself: the crests' radius of curvature is 0.38 half-widths
/// and the limbs either side of each crest touch, so the inside of every cross-section there
/// is filled and no window about the centre is free of it (the centroid came back inward: A/λ
/// 3.0 % low). The model tracker keeps the clean side's edge there, the body's half-width
/// (from the clean sections along the line) inside it.
#[test]
fn a_folding_swimmer_round_trips_within_two_percent() {
    assert_kinematic_round_trip("0.5", "0.88");
}

/// The shipped flat-head RFT scene: a square tube, blunt at both ends. Where an end bends,
/// the cross-sections beyond its face still cut the body's side, so the mass across the body
/// falls to a third within the blur and levels there; the tip search took that for no tip and
/// left each end a body width short (the line 143 px for 185: A/λ 2.4 % low, η 0.0195 off).
#[test]
fn the_blunt_ended_sandfish_round_trips() {
    let tmp = tempfile::tempdir().unwrap();
    assert_scene_round_trips(&repo("scenes/sandfish-flat-head-rft.toml"), tmp.path(), "sandfish-flat-head-rft/xray-dorsal");
}

/// An `rft` scene: the body swims where its force law balances, `truth.json` holds the η the
/// swim gave, and processing the render gives that η back (within 0.02) and its A/λ (2 %). The
/// force law here is a test table (across three times along), not a calibrated one; a scene
/// whose law is missing is refused naming the file and how to make it.
#[test]
fn rft_scene_round_trips_through_process() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes = tmp.path().join("scenes");
    std::fs::create_dir_all(tmp.path().join("media")).unwrap();
    std::fs::create_dir_all(&scenes).unwrap();
    let psi: Vec<f64> = (0..=6).map(|k| 15.0 * k as f64).collect();
    let perp: Vec<String> = psi.iter().map(|p| format!("{}", 30.0 * p.to_radians().sin())).collect();
    let par: Vec<String> = psi.iter().map(|p| format!("{}", if *p == 90.0 { 0.0 } else { 10.0 * p.to_radians().cos() })).collect();
    let law = format!(
        "medium = \"glass-3mm\"\nwidth_mm = 16.0\ndepth_mm = 29.0\nsource = \"test table\"\npsi_deg = [{}]\nperp_n_per_m = \
        [{}]\npar_n_per_m = [{}]\n",
        psi.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(", "),
        perp.join(", "),
        par.join(", ")
    );
    std::fs::write(tmp.path().join("media/rft-glass-3mm.toml"), law).unwrap();
    let scene = "name = \"sandfish-rft-test\"\nbody = \"sandfish\"\ntier = \"rft\"\ncycles = 2.5\nfps = 200\nseed = 3\nheading_deg = \
        10\ndepth_mm = 25\n\n[gait]\nkind = \"traveling-wave\"\namplitude_to_wavelength = 0.2\nperiods_on_body = 1.0\nfrequency_hz = \
        2.0\n\n[medium]\nname = \"glass-3mm\"\n\n[[view]]\nkind = \"xray-dorsal\"\nwidth = 512\nheight = 512\nmm_per_px = 0.5\n";
    std::fs::write(scenes.join("rft.toml"), scene).unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    sandswim().arg("simulate").arg(scenes.join("rft.toml")).arg("--out").arg(&sim).assert().success();
    let run = sim.join("sandfish-rft-test/xray-dorsal");
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("truth.json")).unwrap()).unwrap();
    let eta = truth["wave_efficiency"].as_f64().unwrap();
    assert!(eta > 0.1 && eta < 0.9, "{eta}");
    // Granular swimming is non-inertial: the RFT body swims its steady speed from the start.
    assert_eq!(truth["wave_efficiency_over_run"], truth["wave_efficiency"]);
    assert!(std::fs::read_to_string(run.join("run.toml")).unwrap().contains("tier = \"rft\""));
    assert_eq!(truth["frames"], truth["frames_in_view"]);
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).assert().success();
    let fit: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("sandfish-rft-test/xray-dorsal/fit.json")).unwrap()).unwrap();
    let got = fit["fit"]["wave_efficiency"]["value"].as_f64().unwrap_or_else(|| panic!("{fit}"));
    assert!((got - eta).abs() < 0.02, "fitted η {got} vs simulated {eta}");
    let a_l = fit["fit"]["amplitude_to_wavelength"]["value"].as_f64().unwrap();
    assert!((a_l / truth["amplitude_to_wavelength"].as_f64().unwrap() - 1.0).abs() < 0.02, "A/λ {a_l}");

    std::fs::remove_file(tmp.path().join("media/rft-glass-3mm.toml")).unwrap();
    let err = sandswim().arg("simulate").arg(scenes.join("rft.toml")).arg("--out").arg(&sim).assert().failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(msg.contains("rft-glass-3mm.toml") && msg.contains("calibrate-rft"), "{msg}");
}
