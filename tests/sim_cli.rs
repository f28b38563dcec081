//! `sandswim sim bench`: runs the DEM engine on (part of) the LIGGGHTS benchmark bed and ends
//! with its figure, after the state's digest (the same on any thread count); a bed larger than the box is refused with the limit.

use assert_cmd::Command;

#[test]
fn sim_bench_prints_particle_steps_last() {
    let out = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["--threads", "1", "sim", "bench", "--particles", "600", "--steps", "20"])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    let last = text.lines().last().unwrap_or("");
    let rate: f64 = last.strip_prefix("particle_steps_per_s=").unwrap_or_else(|| panic!("last line: {last}")).parse().unwrap();
    assert!(rate > 0.0);
    // The state's digest: the same bits on two threads as on one.
    let digest = |text: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix("state digest ").map(|d| d.split(' ').next().unwrap().to_string()))
            .unwrap_or_else(|| panic!("no digest in {text}"))
    };
    let two = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["--threads", "2", "sim", "bench", "--particles", "600", "--steps", "20"])
        .assert()
        .success();
    assert_eq!(digest(&text), digest(&String::from_utf8_lossy(&two.get_output().stdout)));
    let err = Command::cargo_bin("sandswim").unwrap().args(["sim", "bench", "--particles", "10000000", "--steps", "1"]).assert().failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(msg.contains("--particles must be between 1 and"), "{msg}");
}

/// `sandswim sim validate --quick`: the six tests run on small beds, each says what it checked,
/// the report, tables, figures and the trials' MCAP records are written, the exit code says
/// whether all passed, and the last line sums it up. Run again in the same folder, the beds and
/// trials are read back (the same numbers, much faster).
#[test]
fn sim_validate_quick_runs_the_suite_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let run = || {
        let started = std::time::Instant::now();
        let o =
            Command::cargo_bin("sandswim").unwrap().args(["--quiet", "sim", "validate", "--quick", "--out"]).arg(&out).output().unwrap();
        (o, started.elapsed().as_secs_f64())
    };
    let (first, first_s) = run();
    let text = String::from_utf8_lossy(&first.stdout).into_owned();
    let last = text.lines().last().unwrap_or("");
    assert!(last.starts_with("validate (quick): "), "{text}\n{}", String::from_utf8_lossy(&first.stderr));
    // Every test passes; the seeds are fixed and the engine deterministic, so this holds on any
    // machine.
    assert!(!last.contains("FAILED"), "{text}");
    assert_eq!(first.status.code(), Some(0), "{text}");
    for n in 1..=6 {
        assert!(text.lines().any(|l| l.starts_with(&format!("test {n} ")) && l.contains(": passed")), "test {n}:\n{text}");
    }
    for f in [
        "validation.md",
        "collision.csv",
        "packing.csv",
        "rod-drag-angle.csv",
        "rod-drag-speed.csv",
        "wedge-drag.csv",
        "sphere-impact.csv",
        "time-step.csv",
        "rod-drag-angle.svg",
        "wedge-drag.svg",
        "sphere-impact.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let mcap = std::fs::read(out.join("trials/rod-psi90-v5-dt1e-5.mcap")).unwrap();
    assert!(mcap.starts_with(b"\x89MCAP0\r\n") && mcap.ends_with(b"\x89MCAP0\r\n"), "a complete MCAP file");
    let tables: Vec<String> = ["rod-drag-angle.csv", "wedge-drag.csv", "sphere-impact.csv", "packing.csv"]
        .iter()
        .map(|f| std::fs::read_to_string(out.join(f)).unwrap())
        .collect();
    let (second, second_s) = run();
    assert_eq!(second.status.code(), first.status.code());
    let again: Vec<String> = ["rod-drag-angle.csv", "wedge-drag.csv", "sphere-impact.csv", "packing.csv"]
        .iter()
        .map(|f| std::fs::read_to_string(out.join(f)).unwrap())
        .collect();
    assert_eq!(tables, again, "read back, not rerun");
    assert!(second_s < 0.5 * first_s, "the second run reuses the beds and trials ({second_s:.1} s vs {first_s:.1} s)");
}

/// `sandswim sim calibrate-rft --quick`: a force law from small DEM drags — across the element
/// it grows from nothing end-on, along it from nothing broadside — written as TOML the RFT tier
/// reads; an unknown medium is refused by name.
#[test]
fn calibrate_rft_quick_writes_a_force_law() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["--quiet", "sim", "calibrate-rft", "--medium", "glass-3mm", "--quick", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(text.lines().last().unwrap_or("").starts_with("calibrated glass-3mm"), "{text}");
    let law = sandswim_sim::rft::force_law::ForceLaw::from_toml(
        &std::fs::read_to_string(dir.path().join("rft-glass-3mm.toml")).unwrap(),
        "rft-glass-3mm.toml",
    )
    .unwrap();
    let n = law.psi_deg.len();
    assert!(law.perp_n_per_m[n - 1] > 0.0 && law.par_n_per_m[0] > 0.0, "{law:?}");
    assert!(law.perp_n_per_m[n - 1] > law.par_n_per_m[0], "broadside resists more than end-on: {law:?}");
    assert!(dir.path().join("rft-glass-3mm.svg").is_file() && dir.path().join("rft-glass-3mm.csv").is_file());
    // The smooth law is fitted to the drags and written with its residuals, which the line
    // before the last reports.
    let fit = law.fit.expect("calibrate-rft fits the law");
    assert!(fit.c_s_n_per_m > 0.0 && fit.gamma > 0.0 && fit.worst_relative.is_finite(), "{fit:?}");
    assert!(text.lines().any(|l| l.starts_with("fitted: perp = ")), "{text}");
    // `sim fit-rft` fits a law without one: the same fit from the same table.
    let bare = sandswim_sim::rft::force_law::ForceLaw { fit: None, ..law.clone() };
    let bare_path = dir.path().join("bare.toml");
    std::fs::write(&bare_path, toml::to_string(&bare).unwrap()).unwrap();
    Command::cargo_bin("sandswim").unwrap().args(["--quiet", "sim", "fit-rft"]).arg(&bare_path).assert().success();
    let refitted = sandswim_sim::rft::force_law::ForceLaw::from_toml(&std::fs::read_to_string(&bare_path).unwrap(), "bare.toml").unwrap();
    assert_eq!(refitted.fit, Some(fit));
    let err = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["sim", "calibrate-rft", "--medium", "glass-3mm", "--quick", "--angles", "0,45,80", "--out"])
        .arg(dir.path())
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&err.get_output().stderr).contains("--angles [0.0, 45.0, 80.0]: angles rising from 0 to 90"));
    let err =
        Command::cargo_bin("sandswim").unwrap().args(["sim", "calibrate-rft", "--medium", "mud", "--out"]).arg(dir.path()).assert().code(2);
    let text = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(text.contains("'mud'") && text.contains("glass-3mm, plastic-6mm"), "a usage error listing the media: {text}");
    let err = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["sim", "calibrate-rft", "--medium", "glass-3mm", "--quick", "--mu-pp", "3", "--out"])
        .arg(dir.path())
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&err.get_output().stderr).contains("--mu-pp 3: a friction coefficient between 0 and 2 is expected"));
}

/// `sim swim-law` reads the segments.csv under the folders it is given and writes the law, its
/// bins and its figure; a folder without one is named.
#[test]
fn swim_law_writes_the_swim_s_law_and_names_a_run_without_drags() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("dem/sandfish-dem");
    std::fs::create_dir_all(&run).unwrap();
    // Segments moving at ψ 2–28°, each feeling 20 sin ψ N/m across and 6 N/m along, against
    // its motion, over two cycles (the first left out).
    let mut text = String::from("t_s,cycle,segment,vx_m_s,vy_m_s,axis_x,axis_y,fx_n,fy_n,length_m\n");
    for k in 0..3000 {
        let psi = (2.0 + 26.0 * (k % 100) as f64 / 100.0f64).to_radians();
        let (v, l) = ([0.05 * psi.cos(), 0.05 * psi.sin()], 0.002);
        let (perp, par) = (20.0 * psi.sin(), 6.0);
        text += &format!("{},{},{},{},{},1,0,{},{},{l}\n", k as f64 * 1e-3, 1 + k / 1500, k % 50, v[0], v[1], -par * l, -perp * l);
    }
    std::fs::write(run.join("segments.csv"), text).unwrap();
    let lone = dir.path().join("lone.toml");
    std::fs::write(
        &lone,
        "medium = \"glass-3mm\"\nwidth_mm = 16.0\ndepth_mm = 29.0\nsource = \"test\"\npsi_deg = [0.0, 45.0, 90.0]\n\
         perp_n_per_m = [0.0, 21.0, 24.0]\npar_n_per_m = [3.0, 2.0, 0.0]\nhead_drag_n = 0.2\n",
    )
    .unwrap();
    let out = dir.path().join("law.toml");
    let ok = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["sim", "swim-law"])
        .arg(dir.path().join("dem"))
        .arg("--law")
        .arg(&lone)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let said = String::from_utf8_lossy(&ok.get_output().stdout).into_owned();
    assert!(said.contains("1500 samples from 1 run(s)"), "{said}");
    let law = sandswim_sim::rft::force_law::ForceLaw::from_toml(&std::fs::read_to_string(&out).unwrap(), "law.toml").unwrap();
    // The swim's bins below 36°, the lone element's 45° and 90° beyond them.
    assert_eq!(&law.psi_deg[law.psi_deg.len() - 2..], &[45.0, 90.0]);
    let (_, par) = law.table_at(13f64.to_radians());
    assert!((par - 6.0).abs() < 1e-6 && law.fit.is_some() && law.head_drag_n == Some(0.2), "{law:?}");
    assert!(out.with_extension("csv").is_file() && out.with_extension("svg").is_file());
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = Command::cargo_bin("sandswim")
        .unwrap()
        .args(["sim", "swim-law"])
        .arg(&empty)
        .arg("--law")
        .arg(&lone)
        .arg("--out")
        .arg(dir.path().join("x.toml"))
        .assert()
        .failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(msg.contains("no segments.csv") && msg.contains("empty"), "{msg}");
    assert!(!dir.path().join("x.toml").exists());
}
