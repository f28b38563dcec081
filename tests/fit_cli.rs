//! Fitting on rendered runs with known truth: `sandswim process` gives back the simulation's A,
//! λ, f and η (the targets of docs/fitting.md at default noise from ≥ 1.5 cycles), and rejects a run of
//! 1.2 cycles by the thesis' rule.

use assert_cmd::Command;

fn scene(name: &str, cycles: f64) -> String {
    format!(
        "name = \"{name}\"\nbody = \"sandfish\"\ncycles = {cycles}\nfps = 250\nseed = 5\nheading_deg = -8\nrecoil = \"free\"\n\
         [gait]\nkind = \"traveling-wave\"\namplitude_to_wavelength = 0.2\nperiods_on_body = 1.0\nfrequency_hz = 3.0\nwave_efficiency = 0.5\n\
         [medium]\npacking = \"loose\"\n\
         [[view]]\nkind = \"xray-dorsal\"\nwidth = 512\nheight = 512\nmm_per_px = 0.5\nphotons_per_px = 800\n"
    )
}

fn rows(path: &std::path::Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(str::to_string)).collect()).collect()
}

#[test]
fn rendered_runs_give_back_their_kinematics() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    for (name, cycles) in [("long", 2.0), ("short", 1.2)] {
        let path = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&path, scene(name, cycles)).unwrap();
        Command::cargo_bin("sandswim").unwrap().args(["--quiet", "simulate"]).arg(&path).arg("--out").arg(&sim).assert().success();
    }
    Command::cargo_bin("sandswim")
        .unwrap()
        .args(["--quiet", "process"])
        .arg(&sim)
        .arg("--out")
        .arg(&out)
        .args(["--group-by", "packing"])
        .assert()
        .success();
    let rows = rows(&out.join("summary.csv"));
    let get = |run: &str, key: &str| -> f64 { rows.iter().find(|r| r["run"] == run).unwrap()[key].parse().unwrap_or(f64::NAN) };
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(sim.join("long/xray-dorsal/truth.json")).unwrap()).unwrap();
    let t = |key: &str| truth[key].as_f64().unwrap();
    let long = "long/xray-dorsal";
    let row = rows.iter().find(|r| r["run"] == long).unwrap();
    assert_eq!(row["status"], "ok", "{row:?}");
    for (key, tolerance) in [("amplitude_mm", 0.01), ("wavelength_mm", 0.01), ("frequency_hz", 0.005)] {
        let (got, want) = (get(long, key), t(key));
        assert!((got / want - 1.0).abs() < tolerance, "{key}: {got} vs truth {want}");
        assert!(get(long, &format!("{key}_se")) > 0.0, "{key}_se");
    }
    let eta = get(long, "wave_efficiency");
    assert!((eta - t("wave_efficiency")).abs() < 0.01, "η {eta} vs {}", t("wave_efficiency"));
    assert!(get(long, "r2") > 0.99);
    // The standard errors mean what they say: calibrated 95 % intervals (docs/fitting.md) put a
    // run's error beyond 4 SEs about once in 16 000 runs per quantity.
    for key in ["amplitude_mm", "wavelength_mm", "amplitude_to_wavelength", "frequency_hz", "forward_speed_mm_s", "wave_efficiency"] {
        let (got, se, want) = (get(long, key), get(long, &format!("{key}_se")), t(key));
        assert!((got - want).abs() < 4.0 * se, "{key}: {got} ± {se} vs truth {want}: {:.1} SEs off", (got - want).abs() / se);
    }
    let short = rows.iter().find(|r| r["run"] == "short/xray-dorsal").unwrap();
    assert_eq!(short["status"], "rejected", "{short:?}");
    assert!(short["reason"].contains("tracked cycles"), "{short:?}");
    // fit.json, Parquet copies and groups.csv are written.
    let fit: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join(long).join("fit.json")).unwrap()).unwrap();
    assert!(fit["fit"]["wave_efficiency"]["se"].as_f64().unwrap() > 0.0);
    assert!(out.join(long).join("midlines.parquet").is_file() && out.join("summary.parquet").is_file());
    let groups = std::fs::read_to_string(out.join("groups.csv")).unwrap();
    assert!(groups.starts_with("packing,n,eta_slope") && groups.contains("\nloose,1,"), "{groups}");
}
