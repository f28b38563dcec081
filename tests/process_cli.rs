//! `sandswim process` end to end on a mixed folder: good runs in every format, damaged and
//! broken runs, statuses and reasons in summary.csv, re-runs and exit codes.

use assert_cmd::Command;
use std::path::Path;

fn sandswim() -> Command {
    let mut c = Command::cargo_bin("sandswim").unwrap();
    c.arg("--quiet");
    c
}

fn summary(out: &Path) -> Vec<csv_row::Row> {
    csv_row::read(&out.join("summary.csv"))
}

/// Rows of a CSV table by column name.
mod csv_row {
    use std::collections::HashMap;
    pub type Row = HashMap<String, String>;
    pub fn read(path: &std::path::Path) -> Vec<Row> {
        let mut reader = csv::Reader::from_path(path).unwrap();
        reader.deserialize().map(|r| r.unwrap()).collect()
    }
}

#[test]
fn mixed_folder_gets_the_right_statuses() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, out) = (tmp.path().join("study"), tmp.path().join("out"));
    sandswim().args(["sample-runs", "--frames", "12", "--size", "64", "--out"]).arg(&study).assert().success();
    // Broken runs make the exit code 1, but every other run is processed.
    sandswim().arg("process").arg(&study).arg("--out").arg(&out).assert().code(1);
    let rows = summary(&out);
    let row = |name: &str| rows.iter().find(|r| r["run"] == name).unwrap_or_else(|| panic!("no row {name}"));
    for good in ["good/png", "good/tiff16", "good/avi", "good/mcap"] {
        // Ingested and tracked; whether 12 frames of this toy band pass the fit's acceptance
        // rules (cycles, straightness) is not what this test is about (tests/fit_cli.rs is).
        assert!(
            row(good)["status"] == "ok" || row(good)["status"] == "rejected",
            "{good}: {} {}",
            row(good)["status"],
            row(good)["reason"]
        );
        assert_eq!(row(good)["frames"], "12", "{good}");
        assert_eq!(row(good)["view"], "xray-dorsal");
        assert_eq!(row(good)["medium"], "glass-3mm");
    }
    assert_eq!(row("good/png")["packing"], "loose");
    assert_eq!(row("good/png")["duration_s"], format!("{:.6}", 11.0 / 250.0));

    let bad_frame = row("damaged/one-bad-frame");
    assert!(bad_frame["status"] == "ok" || bad_frame["status"] == "rejected", "{}", bad_frame["reason"]);
    assert_eq!(bad_frame["frames"], "11");
    assert_eq!(bad_frame["frames_skipped"], "1");
    assert!(bad_frame["reason"].contains("frame_000002.png") && bad_frame["reason"].contains("frame 2"), "{}", bad_frame["reason"]);
    let ingest: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("damaged/one-bad-frame/ingest.json")).unwrap()).unwrap();
    assert_eq!(ingest["skipped"][0]["index"], 2);

    let cut = row("damaged/truncated-mcap");
    assert!(cut["reason"].contains("frames.mcap"), "{}", cut["reason"]);

    let no_fps = row("broken/no-fps");
    assert_eq!(no_fps["status"], "failed");
    assert!(no_fps["reason"].contains("no-fps/run.toml") && no_fps["reason"].contains("`fps`"), "{}", no_fps["reason"]);
    let empty = row("broken/empty");
    assert_eq!(empty["status"], "failed");
    assert!(empty["reason"].contains("no frames"), "{}", empty["reason"]);
    let not_video = row("broken/not-a-video");
    assert_eq!(not_video["status"], "failed");
    assert!(not_video["reason"].contains("clip.avi"), "{}", not_video["reason"]);

    // Outputs are readable by others (temporary files start owner-only).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(out.join("summary.csv")).unwrap().permissions().mode();
        assert_eq!(mode & 0o044, 0o044, "summary.csv mode {mode:o}");
    }
    // Nothing half-written is left behind.
    let partial = walk(&out).into_iter().filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(".partial")).count();
    assert_eq!(partial, 0);
}

#[test]
fn rerun_skips_complete_runs_unless_changed_or_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, out) = (tmp.path().join("study"), tmp.path().join("out"));
    sandswim().args(["sample-runs", "--frames", "12", "--size", "96", "--out"]).arg(&study).assert().success();
    let good = study.join("good");
    Command::cargo_bin("sandswim").unwrap().arg("process").arg(&good).arg("--out").arg(&out).assert().success();
    let again = Command::cargo_bin("sandswim").unwrap().arg("process").arg(&good).arg("--out").arg(&out).assert().success();
    let text = String::from_utf8_lossy(&again.get_output().stdout).into_owned();
    assert!(text.contains("4 up to date"), "{text}");
    // A changed run.toml makes that run current no more.
    let toml = good.join("png/run.toml");
    let changed = std::fs::read_to_string(&toml).unwrap().replace("loose", "close");
    std::fs::write(&toml, changed).unwrap();
    let third = Command::cargo_bin("sandswim").unwrap().arg("process").arg(&good).arg("--out").arg(&out).assert().success();
    let text = String::from_utf8_lossy(&third.get_output().stdout).into_owned();
    assert!(text.contains("3 up to date"), "{text}");
    assert_eq!(summary(&out).iter().find(|r| r["run"] == "png").unwrap()["packing"], "close");
    let forced = Command::cargo_bin("sandswim").unwrap().arg("process").arg(&good).arg("--out").arg(&out).arg("--force").assert().success();
    assert!(!String::from_utf8_lossy(&forced.get_output().stdout).contains("up to date"));
}

/// `-v` prints what tracking decided and each run's outcome on stderr; `--quiet` silences them;
/// a metadata value that is not a number (`grain_mm = "0.25-0.3"`) is carried as text.
#[test]
fn verbose_logs_decisions_and_text_metadata_is_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, out) = (tmp.path().join("study"), tmp.path().join("out"));
    sandswim().args(["sample-runs", "--frames", "12", "--size", "96", "--out"]).arg(&study).assert().success();
    let run = study.join("good/png");
    let toml = run.join("run.toml");
    std::fs::write(&toml, std::fs::read_to_string(&toml).unwrap() + "grain_mm = \"0.25-0.3\"\n").unwrap();
    let loud = Command::cargo_bin("sandswim").unwrap().arg("process").arg(&run).arg("--out").arg(&out).arg("-v").assert().success();
    let err = String::from_utf8_lossy(&loud.get_output().stderr).into_owned();
    assert!(err.contains("INFO") && err.contains("tracking set up") && err.contains("run processed"), "{err}");
    assert_eq!(summary(&out)[0]["grain_mm"], "0.25-0.3");
    assert!(out.join("summary.parquet").is_file() && out.join("groups.csv").is_file());
    let quiet = sandswim().arg("process").arg(&run).arg("--out").arg(&out).arg("--force").arg("-v").assert().success();
    let err = String::from_utf8_lossy(&quiet.get_output().stderr).into_owned();
    assert!(!err.contains("INFO"), "--quiet shows errors only: {err}");
}

#[test]
fn missing_input_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sandswim().arg("process").arg(tmp.path().join("nowhere")).arg("--out").arg(tmp.path().join("o")).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("nowhere"), "{err}");
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = sandswim().arg("process").arg(&empty).arg("--out").arg(tmp.path().join("o")).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("empty") && err.contains("no run.toml"), "{err}");
}

#[test]
fn help_lists_only_built_verbs() {
    let out = Command::cargo_bin("sandswim").unwrap().arg("--help").assert().success();
    let help = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    for verb in ["process", "sample-runs", "bench"] {
        assert!(help.contains(verb), "{verb} missing from --help:\n{help}");
    }
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Footage with no usable body gets a named reason, and the other runs go on: an all-black
/// video, a field with no animal, and an animal that never fully appears (its body runs out of
/// the frame in every frame).
#[test]
fn footage_without_a_whole_body_gets_a_named_reason() {
    use sandswim_ingest::{Frame, FrameFormat, RunWriter};
    let tmp = tempfile::tempdir().unwrap();
    let (study, out) = (tmp.path().join("study"), tmp.path().join("out"));
    let toml = "fps = 100\nmm_per_px = 0.1\nview = \"visible\"\n";
    let mut state = 12345u64;
    let mut noise = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 33) % 9) as u8
    };
    for (name, grey) in [("black", None), ("empty", Some(180u8))] {
        let mut w = RunWriter::create(&study.join(name), FrameFormat::Png, 100.0, toml).unwrap();
        for i in 0..30 {
            let px: Vec<u8> = (0..120 * 160).map(|_| grey.map_or(0, |g| g - 4 + noise())).collect();
            w.write(&Frame::new_gray8(i, i as f64 / 100.0, 160, 120, px)).unwrap();
        }
        w.finish().unwrap();
    }
    let scene = tmp.path().join("never.toml");
    std::fs::write(
        &scene,
        "name = \"never\"\nbody = \"sandfish\"\ncycles = 2.5\nfps = 100\nseed = 3\nheading_deg = \
        12\n[gait]\namplitude_to_wavelength = 0.2\nfrequency_hz = 2.0\nwave_efficiency = 0.3\n[[view]]\nkind = \"visible\"\nwidth = \
        200\nheight = 200\nmm_per_px = 0.5\noffset_x_mm = -60\n",
    )
    .unwrap();
    sandswim().arg("simulate").arg(&scene).arg("--out").arg(study.join("sim")).assert().success();
    sandswim().arg("process").arg(&study).arg("--out").arg(&out).assert().code(1);
    let rows = summary(&out);
    let row = |name: &str| {
        rows.iter()
            .find(|r| r["run"] == name)
            .unwrap_or_else(|| panic!("no row {name} in {:?}", rows.iter().map(|r| &r["run"]).collect::<Vec<_>>()))
    };
    let black = row("black");
    assert_eq!(black["status"], "failed");
    assert!(black["reason"].contains("black or blank video"), "{}", black["reason"]);
    let empty = row("empty");
    assert_eq!(empty["status"], "failed");
    assert!(empty["reason"].contains("no body") && empty["reason"].contains("in view"), "{}", empty["reason"]);
    let never = row("sim/never/visible");
    assert_eq!(never["status"], "rejected", "{}", never["reason"]);
    assert!(never["reason"].contains("never fully appears"), "{}", never["reason"]);
}

/// A body undulating in place (η 0 in the frame): without a medium speed η is left empty with
/// the reason; with `flow_speed_mm_s` the flow is added to its speed, so η is the flow over the
/// wave speed.
#[test]
fn a_station_holder_gets_its_speed_from_the_flow() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("hold.toml");
    std::fs::write(
        &scene,
        "name = \"hold\"\nbody = \"sandfish\"\ncycles = 2.5\nfps = 100\nseed = 3\nheading_deg = \
        12\n[gait]\namplitude_to_wavelength = 0.2\nfrequency_hz = 2.0\nwave_efficiency = 0.0\n[[view]]\nkind = \"visible\"\nwidth = \
        400\nheight = 300\nmm_per_px = 0.5\n",
    )
    .unwrap();
    let sim = tmp.path().join("sim");
    sandswim().arg("simulate").arg(&scene).arg("--out").arg(&sim).assert().success();
    let run = sim.join("hold/visible");
    let out = tmp.path().join("still");
    sandswim().arg("process").arg(&run).arg("--out").arg(&out).assert().success();
    let still = summary(&out).remove(0);
    assert_eq!(still["status"], "ok", "{}", still["reason"]);
    assert_eq!(still["wave_efficiency"], "");
    assert!(still["reason"].contains("holds station") && still["reason"].contains("flow_speed_mm_s"), "{}", still["reason"]);
    let f: f64 = still["frequency_hz"].parse().unwrap();
    assert!((f - 2.0).abs() < 0.04, "f {f}");
    // The flow at 60 mm/s past a wave of f λ ≈ 2 × 90.9 mm/s: η ≈ 0.33.
    let toml = std::fs::read_to_string(run.join("run.toml")).unwrap();
    std::fs::write(run.join("run.toml"), format!("{toml}\nflow_speed_mm_s = 60\n")).unwrap();
    let out = tmp.path().join("flow");
    sandswim().arg("process").arg(&run).arg("--out").arg(&out).assert().success();
    let flow = summary(&out).remove(0);
    let (eta, vw): (f64, f64) = (flow["wave_efficiency"].parse().unwrap(), flow["wave_speed_mm_s"].parse().unwrap());
    assert!((eta - 60.0 / vw).abs() < 0.02, "η {eta} against {}", 60.0 / vw);
}

/// `bench process` renders its runs, times `process` on one (five times) and on the batch as child processes,
/// splits the time by stage from every run's timing.json, and prints frames_per_s= last.
#[test]
fn bench_process_times_the_whole_command() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("sandswim")
        .unwrap()
        .env("TMPDIR", tmp.path())
        .args(["bench", "process", "--runs", "2", "--frames", "40", "--size", "128"])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    let last = text.lines().last().unwrap_or("");
    let rate: f64 = last.strip_prefix("frames_per_s=").unwrap_or_else(|| panic!("last line: {last}")).parse().unwrap();
    assert!(rate > 0.0, "{text}");
    assert!(text.contains("(fastest of 5; median "), "the lone run is timed five times:\n{text}");
    for stage in ["first pass", "tracking setup", "segmentation and mid-lines", "Parquet copies", "fit (fit.json)"] {
        assert!(text.contains(stage), "{stage} missing:\n{text}");
    }
    // The runs were rendered under the temporary folder given, and are kept for the next call.
    let kept = walk(tmp.path()).into_iter().filter(|p| p.ends_with("run.toml")).count();
    assert_eq!(kept, 2, "{text}");
    Command::cargo_bin("sandswim").unwrap().args(["bench", "process", "--format", "gif"]).assert().failure();
}

/// An image sequence is checked as tracking reads it (its first pass decodes only the
/// background's samples): with most of its frames unreadable, the run still fails, naming a
/// file, and leaves no tracks behind; with one unreadable frame between two samples, that frame
/// is listed in `ingest.json`.
#[test]
fn an_image_sequence_mostly_unreadable_fails_without_tracks() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, out) = (tmp.path().join("study"), tmp.path().join("out"));
    sandswim().args(["sample-runs", "--frames", "40", "--size", "64", "--out"]).arg(&study).assert().success();
    let frames = study.join("good/png/frames");
    let mut files: Vec<_> = std::fs::read_dir(&frames).unwrap().flatten().map(|e| e.path()).collect();
    files.sort();
    // Samples are every frame here (40 frames, 31 wanted): spoil all but the first 12 of them.
    for f in &files[12..] {
        std::fs::write(f, b"not a PNG").unwrap();
    }
    sandswim().arg("process").arg(study.join("good/png")).arg("--out").arg(&out).assert().code(1);
    let rows = summary(&out);
    assert_eq!(rows[0]["status"], "failed", "{}", rows[0]["reason"]);
    assert!(rows[0]["reason"].contains("readable") && rows[0]["reason"].contains(".png"), "{}", rows[0]["reason"]);
    let run = out.join("png");
    assert!(!run.join("midlines.csv").exists() && !run.join("overlay").exists(), "tracks left behind");
    let ingest: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("ingest.json")).unwrap()).unwrap();
    assert_eq!(ingest["frames_read"], 12);
    assert_eq!(ingest["skipped"].as_array().unwrap().len(), 28);
}

/// A side view: the bed's surface found in the frames and the body's depth, pitch and vertical
/// speed measured against the render's truth (the same definitions, `fitting::side_view`).
#[test]
fn side_view_measures_depth_against_the_truth() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let scene = r#"
name = "dive"
body = "sandfish"
tier = "kinematic"
cycles = 5
fps = 100
depth_mm = 25
entry_angle_deg = 20
[gait]
amplitude_to_wavelength = 0.2
frequency_hz = 2.0
wave_efficiency = 0.5
[medium]
name = "glass-3mm"
[[view]]
kind = "xray-sagittal"
width = 640
height = 320
mm_per_px = 0.6
photons_per_px = 800
"#;
    std::fs::write(t.join("dive.toml"), scene).unwrap();
    sandswim().arg("simulate").arg(t.join("dive.toml")).arg("--out").arg(t.join("runs")).assert().success();
    sandswim().arg("process").arg(t.join("runs")).arg("--out").arg(t.join("out")).assert().success();
    let rows = summary(&t.join("out"));
    let num = |c: &str| rows[0][c].parse::<f64>().unwrap_or_else(|_| panic!("{c}: {:?}", rows[0][c]));
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(t.join("runs/dive/xray-sagittal/truth.json")).unwrap()).unwrap();
    let side = &truth["side_view"];
    assert!((side["entry_angle_deg"].as_f64().unwrap() - 20.0).abs() < 0.5, "the truth's entry: {side}");
    assert_eq!(rows[0]["status"], "ok", "{:?}", rows[0]);
    assert!(num("surface_tilt_deg").abs() < 0.5, "a level bed: {}", num("surface_tilt_deg"));
    // The depth's error is mostly the surface's: the saturated air, blurred, moves the imaged
    // edge about two pixels into the sand (1.2 mm here; docs/side-view.md).
    let depth = side["depth_mm"]["value"].as_f64().unwrap();
    assert!((num("depth_mm") - depth).abs() < 1.5, "depth {} against {depth}", num("depth_mm"));
    assert!((num("pitch_deg") - side["pitch_deg"].as_f64().unwrap()).abs() < 1.0, "pitch {}", num("pitch_deg"));
    assert!(num("vertical_speed_mm_s").abs() < 2.0, "the body swims level: {}", num("vertical_speed_mm_s"));
    // The entry, seen only below the surface (the x-ray saturates in the air): the angle from
    // the part in the sand, the time to bury from the first frame the body is seen in it
    // (the tracker finds the snout a few frames after it goes in: 0.065 s here).
    let bury = side["time_to_bury_s"].as_f64().unwrap();
    assert!((num("time_to_bury_s") - bury).abs() < 0.1, "time to bury {} against {bury}", num("time_to_bury_s"));
    let entry = side["entry_angle_deg"].as_f64().unwrap();
    assert!((num("entry_angle_deg") - entry).abs() < 2.0, "entry {} against {entry}", num("entry_angle_deg"));
    // Per cycle with the frequency the render's run.toml gives (2 Hz).
    assert!((num("vertical_displacement_per_cycle_mm") - num("vertical_speed_mm_s") / 2.0).abs() < 1e-5);
    let side_csv = std::fs::read_to_string(t.join("out/dive/xray-sagittal/side.csv")).unwrap();
    assert!(side_csv.starts_with("frame,t_s,head_depth_mm,tail_depth_mm,mean_depth_mm,pitch_deg,seen_length_mm,entering,buried"));
    // The surface where the render drew it (0.3 of the 320 rows, in pixel centres), given in
    // run.toml: the depth is then the mid-line's alone.
    let run_toml = t.join("runs/dive/xray-sagittal/run.toml");
    let text = std::fs::read_to_string(&run_toml).unwrap();
    std::fs::write(&run_toml, format!("{text}surface_row_px = 95.5\n")).unwrap();
    sandswim().arg("process").arg(t.join("runs")).arg("--out").arg(t.join("given")).assert().success();
    let given = summary(&t.join("given"));
    let depth_given = given[0]["depth_mm"].parse::<f64>().unwrap();
    assert!((depth_given - depth).abs() < 0.5, "depth from the given surface {depth_given} against {depth}");
    std::fs::write(&run_toml, format!("{text}surface_slope = 0.01\n")).unwrap();
    sandswim().arg("process").arg(t.join("runs")).arg("--out").arg(t.join("bad")).assert().success();
    let bad = summary(&t.join("bad"));
    assert!(bad[0]["status"] == "rejected" && bad[0]["reason"].contains("surface_row_px"), "{:?}", bad[0]);
}
