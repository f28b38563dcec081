//! `sandswim compare`: a simulated study and a "measured" one (rendered with another η, standing
//! in for experiments), both processed, lined up by medium and packing with their differences.

use assert_cmd::Command;

fn sandswim() -> Command {
    let mut c = Command::cargo_bin("sandswim").unwrap();
    c.arg("--quiet");
    c
}

fn scene(name: &str, eta: f64, packing: &str) -> String {
    format!(
        r#"
name = "{name}"
body = "sandfish"
cycles = 2
fps = 100
[gait]
amplitude_to_wavelength = 0.2
frequency_hz = 2.0
wave_efficiency = {eta}
[medium]
name = "glass-3mm"
packing = "{packing}"
[[view]]
kind = "xray-dorsal"
width = 400
height = 400
mm_per_px = 0.6
"#
    )
}

#[test]
fn simulated_and_measured_line_up_with_their_differences() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    std::fs::write(t.join("sim.toml"), scene("sim-loose", 0.55, "loose")).unwrap();
    std::fs::write(t.join("lab.toml"), scene("lab-loose", 0.45, "loose")).unwrap();
    std::fs::write(t.join("lab-close.toml"), scene("lab-close", 0.45, "close")).unwrap();
    sandswim().arg("simulate").arg(t.join("sim.toml")).arg("--out").arg(t.join("sim")).assert().success();
    for s in ["lab.toml", "lab-close.toml"] {
        sandswim().arg("simulate").arg(t.join(s)).arg("--out").arg(t.join("lab")).assert().success();
    }
    sandswim().arg("process").arg(t.join("sim")).arg("--out").arg(t.join("sim-out")).assert().success();
    sandswim().arg("process").arg(t.join("lab")).arg("--out").arg(t.join("lab-out")).assert().success();
    let out = sandswim().arg("compare").arg(t.join("sim-out")).arg(t.join("lab-out")).assert().success().get_output().stdout.clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("unmatched (measured only): glass-3mm / close"), "{text}");
    let csv = std::fs::read_to_string(t.join("sim-out/compare.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(lines.next().is_none(), "one matched group: {csv}");
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name} in {header:?}"))];
    assert_eq!((col("medium"), col("packing"), col("sim_runs"), col("measured_runs")), ("glass-3mm", "loose", "1", "1"));
    let diff: f64 = col("eta_mean_diff").parse().unwrap();
    assert!((diff - 0.10).abs() < 0.03, "η differs by the rendered 0.10: {diff}");
    let a_diff: f64 = col("amplitude_to_wavelength_diff").parse().unwrap();
    assert!(a_diff.abs() < 0.01, "same A/λ: {a_diff}");
    // The page beside the table: the row, and the chart of both sides.
    let page = std::fs::read_to_string(t.join("sim-out/compare.html")).unwrap();
    assert!(page.contains("<td data-v=\"\">glass-3mm</td><td data-v=\"\">loose</td>") && page.contains("src=\"compare.svg\""), "{page}");
    let svg = std::fs::read_to_string(t.join("sim-out/compare.svg")).unwrap();
    assert!(svg.contains("glass-3mm, loose: sim") && svg.contains("glass-3mm, loose: measured") && svg.contains("A/λ"));
    // A folder that is not a process output is refused by name.
    let err = sandswim().arg("compare").arg(t.join("sim")).arg(t.join("lab-out")).assert().failure().get_output().stderr.clone();
    assert!(String::from_utf8_lossy(&err).contains("no processed runs"), "{}", String::from_utf8_lossy(&err));
}

/// `--match frequency_hz=0.5`: a measured run at another frequency has no simulated partner; it
/// is left out of its group and listed, and a bad tolerance is refused.
#[test]
fn match_holds_runs_to_their_kinematics() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    std::fs::write(t.join("sim.toml"), scene("sim-loose", 0.55, "loose")).unwrap();
    std::fs::write(t.join("lab.toml"), scene("lab-slow", 0.45, "loose")).unwrap();
    std::fs::write(t.join("lab-fast.toml"), scene("lab-fast", 0.35, "loose").replace("frequency_hz = 2.0", "frequency_hz = 4.0")).unwrap();
    sandswim().arg("simulate").arg(t.join("sim.toml")).arg("--out").arg(t.join("sim")).assert().success();
    for s in ["lab.toml", "lab-fast.toml"] {
        sandswim().arg("simulate").arg(t.join(s)).arg("--out").arg(t.join("lab")).assert().success();
    }
    sandswim().arg("process").arg(t.join("sim")).arg("--out").arg(t.join("sim-out")).assert().success();
    sandswim().arg("process").arg(t.join("lab")).arg("--out").arg(t.join("lab-out")).assert().success();
    let out = sandswim()
        .arg("compare")
        .arg(t.join("sim-out"))
        .arg(t.join("lab-out"))
        .args(["--match", "frequency_hz=0.5,amplitude_to_wavelength=0.02"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("unmatched measured run, no partner within --match: lab-fast"), "{text}");
    let csv = std::fs::read_to_string(t.join("sim-out/compare.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(col("measured_runs"), "1", "{csv}");
    let diff: f64 = col("eta_mean_diff").parse().unwrap();
    assert!((diff - 0.10).abs() < 0.03, "only the matched run's η: {diff}");
    assert!(std::fs::read_to_string(t.join("sim-out/compare.html")).unwrap().contains("lab-fast"));
    let err = sandswim().arg("compare").arg(t.join("sim-out")).arg(t.join("lab-out")).args(["--match", "frequency_hz"]).assert().failure();
    assert!(String::from_utf8_lossy(&err.get_output().stderr).contains("expected KEY=TOLERANCE"));
}
