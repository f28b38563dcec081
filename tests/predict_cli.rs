//! `sandswim predict`: a rendered RFT swim processed as if measured, then simulated at its own
//! measured kinematics, gives back the scene's η and A/λ; bad studies are refused by name.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn sandswim() -> Command {
    let mut c = Command::cargo_bin("sandswim").unwrap();
    c.arg("--quiet");
    c
}

fn media() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("media")
}

/// The sandfish in the RFT on the shipped glass law, at A/λ `al`, rendered with photon noise.
fn scene(name: &str, al: f64, f: f64) -> String {
    format!(
        r#"
name = "{name}"
body = "sandfish"
tier = "rft"
cycles = 2
fps = 100
[gait]
amplitude_to_wavelength = {al}
periods_on_body = 1.0
frequency_hz = {f}
[medium]
name = "glass-3mm"
packing = "loose"
rft_law = "{}"
[[view]]
kind = "xray-dorsal"
width = 400
height = 400
mm_per_px = 0.65
photons_per_px = 800
"#,
        media().join("rft-glass-3mm.toml").display()
    )
}

fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

fn truth_eta(run: &Path) -> f64 {
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("truth.json")).unwrap()).unwrap();
    t["wave_efficiency"].as_f64().unwrap()
}

#[test]
fn round_trip_gives_back_each_scenes_eta_and_amplitude() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for (name, al, f) in [("swim-a", 0.2, 2.0), ("swim-b", 0.15, 3.0)] {
        std::fs::write(t.join(format!("{name}.toml")), scene(name, al, f)).unwrap();
        sandswim().arg("simulate").arg(t.join(format!("{name}.toml"))).arg("--out").arg(t.join("runs")).assert().success();
    }
    sandswim().arg("process").arg(t.join("runs")).arg("--out").arg(t.join("measured")).assert().success();
    let out = sandswim()
        .args(["predict"])
        .arg(t.join("measured"))
        .arg("--out")
        .arg(t.join("pred"))
        .args(["--tier", "rft", "--group-by", "packing", "--media"])
        .arg(media())
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("2 runs simulated, 0 skipped"), "{text}");
    let rows = csv_rows(&t.join("pred/predict.csv"));
    assert_eq!(rows.len(), 2);
    for (r, (name, al)) in rows.iter().zip([("swim-a", 0.2), ("swim-b", 0.15)]) {
        let num = |c: &str| r[c].parse::<f64>().unwrap_or_else(|_| panic!("{c}: {:?}", r[c]));
        let truth = truth_eta(&t.join("runs").join(name).join("xray-dorsal"));
        assert!((num("sim_wave_efficiency") - truth).abs() < 0.02, "{name}: η {} against the scene's {truth}", num("sim_wave_efficiency"));
        assert!((num("sim_amplitude_to_wavelength") / al - 1.0).abs() < 0.02, "{name}: A/λ {}", num("sim_amplitude_to_wavelength"));
        assert!(num("sim_wave_efficiency_band_se") >= 0.0 && r["tier"] == "rft" && r["group"] == "loose");
        assert!((num("eta_difference") - (num("sim_wave_efficiency") - num("wave_efficiency"))).abs() < 1e-5);
        // The scene made for the run simulates on its own.
        let scene = t.join("pred").join(&r["scene"]);
        sandswim().arg("simulate").arg(&scene).arg("--out").arg(t.join("again")).assert().success();
    }
    let groups = csv_rows(&t.join("pred/predict-groups.csv"));
    assert_eq!((groups.len(), groups[0]["group"].as_str(), groups[0]["runs"].as_str()), (1, "loose", "2"));
    let page = std::fs::read_to_string(t.join("pred/report.html")).unwrap();
    assert!(page.contains("predict-eta.svg") && page.contains("predict-residual-frequency.svg") && page.contains("swim-b"), "{page}");
    assert!(std::fs::read_to_string(t.join("pred/predict-eta.svg")).unwrap().contains("measured η"));

    // A run that names no body: refused by name, nothing but the table's absence to show.
    let summary = t.join("measured/swim-a/xray-dorsal/summary.json");
    let json = std::fs::read_to_string(&summary).unwrap();
    std::fs::write(&summary, json.replace("sim:sandfish", "S3")).unwrap();
    let err = sandswim().arg("predict").arg(t.join("measured")).arg("--out").arg(t.join("bad")).args(["--tier", "rft"]).assert().failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(msg.contains("swim-a/xray-dorsal: no body (subject `S3`)") && msg.contains("--body"), "{msg}");
    assert!(!t.join("bad/predict.csv").exists());
    // --body answers it; a rejected run is skipped and listed.
    let other = t.join("measured/swim-b/xray-dorsal/summary.json");
    let json = std::fs::read_to_string(&other).unwrap();
    std::fs::write(
        &other,
        json.replacen("\"status\":\"ok\"", "\"status\":\"rejected\"", 1).replacen("\"status\": \"ok\"", "\"status\": \"rejected\"", 1),
    )
    .unwrap();
    let out = sandswim()
        .arg("predict")
        .arg(t.join("measured"))
        .arg("--out")
        .arg(t.join("fixed"))
        .args(["--tier", "rft", "--body", "sandfish", "--media"])
        .arg(media())
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("skipped swim-b/xray-dorsal: rejected") && text.contains("1 runs simulated, 1 skipped"), "{text}");
    // A study with no accepted run: an error naming the folder.
    std::fs::write(&summary, std::fs::read_to_string(&other).unwrap().replace("swim-b", "swim-a")).unwrap();
    let err = sandswim().arg("predict").arg(t.join("measured")).arg("--out").arg(t.join("none")).args(["--tier", "rft"]).assert().failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(msg.contains("no accepted run"), "{msg}");
    assert!(!t.join("none/predict.csv").exists());
}

/// The robot: `predict` solves the serpenoid's β0 and joint periods from the measured A/λ and ξ
/// of the chain's fitted sinusoid, and runs the RFT with the robot's block head.
#[test]
fn robot_round_trip_through_its_fitted_sinusoid() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let scene = format!(
        r#"
name = "robot"
body = "robot"
tier = "rft"
cycles = 2
fps = 50
[gait]
kind = "serpenoid"
amplitude_to_wavelength = 0.2
periods_on_body = 1.0
frequency_hz = 0.5
[medium]
name = "plastic-6mm"
packing = "as-poured"
rft_law = "{}"
[rft]
head = "flat"
[[view]]
kind = "xray-dorsal"
width = 640
height = 480
mm_per_px = 1.5
photons_per_px = 800
"#,
        media().join("rft-plastic-6mm.toml").display()
    );
    std::fs::write(t.join("robot.toml"), scene).unwrap();
    sandswim().arg("simulate").arg(t.join("robot.toml")).arg("--out").arg(t.join("runs")).assert().success();
    sandswim().arg("process").arg(t.join("runs")).arg("--out").arg(t.join("measured")).assert().success();
    sandswim()
        .arg("predict")
        .arg(t.join("measured"))
        .arg("--out")
        .arg(t.join("pred"))
        .args(["--tier", "rft", "--media"])
        .arg(media())
        .assert()
        .success();
    let rows = csv_rows(&t.join("pred/predict.csv"));
    let num = |c: &str| rows[0][c].parse::<f64>().unwrap();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.join("runs/robot/xray-dorsal/truth.json")).unwrap()).unwrap();
    let (eta, al) = (truth["wave_efficiency"].as_f64().unwrap(), truth["amplitude_to_wavelength"].as_f64().unwrap());
    assert!((num("sim_wave_efficiency") - eta).abs() < 0.02, "η {} against the scene's {eta}", num("sim_wave_efficiency"));
    assert!((num("sim_amplitude_to_wavelength") / al - 1.0).abs() < 0.02, "A/λ {} against {al}", num("sim_amplitude_to_wavelength"));
    let made = std::fs::read_to_string(t.join("pred").join(&rows[0]["scene"])).unwrap();
    assert!(made.contains("kind = \"serpenoid\"") && made.contains("beta0_deg") && made.contains("head = \"flat\""), "{made}");
}
