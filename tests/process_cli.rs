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

/// A tiny CSV reader for the test (quoted cells with commas).
mod csv_row {
    use std::collections::HashMap;
    pub type Row = HashMap<String, String>;
    pub fn read(path: &std::path::Path) -> Vec<Row> {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines().map(split);
        let header = lines.next().unwrap();
        lines.map(|cells| header.iter().cloned().zip(cells).collect()).collect()
    }
    fn split(line: &str) -> Vec<String> {
        let (mut cells, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted && chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                '"' => quoted = !quoted,
                ',' if !quoted => cells.push(std::mem::take(&mut cur)),
                c => cur.push(c),
            }
        }
        cells.push(cur);
        cells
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
        assert!(row(good)["status"] == "ok" || row(good)["status"] == "rejected", "{good}: {} {}", row(good)["status"], row(good)["reason"]);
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
