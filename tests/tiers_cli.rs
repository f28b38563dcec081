//! `sandswim tiers` pairs a `reproduce` of each tier into the tier-agreement table, and a scene's
//! `tier = "auto"` runs the tier that table picks for its body (of its number of segments), medium
//! and kinematics.

use assert_cmd::Command;

fn sandswim() -> Command {
    Command::cargo_bin("sandswim").unwrap()
}

const HEADER: &str = "scene,label,tier,segments,amplitude_to_wavelength,periods_on_body,frequency_hz,mu_pb,mu_pp,wave_efficiency,\
    forward_speed_mm_s,forward_speed_bl_per_cycle,particles,model_wall_s,processed_wave_efficiency,processed_amplitude_to_wavelength,body,medium";

fn reproduction(dir: &std::path::Path, tier: &str, rows: &[(&str, &str, f64, &str, &str)]) {
    std::fs::create_dir_all(dir).unwrap();
    let mut text = format!("{HEADER}\n");
    for (scene, label, eta, body, medium) in rows {
        let particles = if tier == "dem" { 70000 } else { 0 };
        let segments = if *body == "robot" { 7 } else { 20 };
        text += &format!(
            "{scene}-{tier},{label},{tier},{segments},0.2,1,2,,,{eta},80,0.33,{particles},{},,,{body},{medium}\n",
            if tier == "dem" { 900.0 } else { 0.001 }
        );
    }
    std::fs::write(dir.join("reproduction.csv"), text).unwrap();
}

#[test]
fn the_table_pairs_the_tiers_and_auto_follows_it() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    reproduction(
        &t.join("rft"),
        "rft",
        &[
            ("sandfish", "", 0.47, "sandfish", "glass-3mm"),
            ("robot", "", 0.61, "robot", "plastic-6mm"),
            ("sandfish-limbs", "", 0.40, "sandfish", "glass-3mm"),
        ],
    );
    reproduction(&t.join("dem"), "dem", &[("sandfish", "", 0.444, "sandfish", "glass-3mm"), ("robot", "", 0.36, "robot", "plastic-6mm")]);
    std::fs::create_dir_all(t.join("media")).unwrap();
    let table = t.join("media/tier-agreement.csv");
    let out = sandswim()
        .arg("tiers")
        .arg(t.join("rft"))
        .arg(t.join("dem"))
        .arg("--out")
        .arg(&table)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("2 pairs, 1 where the RFT agrees"), "{text}");
    assert!(text.contains("| sandfish |  | 0.470 | 0.444 | +6 % |"), "{text}");
    assert!(text.contains("| robot |  | 0.610 | 0.360 | +69 % |"), "{text}");

    // A `simulate` output serves as well: run folders with truth.json and run.toml.
    let run = t.join("dem-runs/sandfish-dem/xray-dorsal");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join("truth.json"),
        r#"{"tier":"dem","segments":20,"wave_efficiency":0.5,"forward_speed_bl_per_cycle":0.3,"model_wall_s":1000.0,"particles":70000}"#,
    )
    .unwrap();
    std::fs::write(run.join("run.toml"), "scene = \"sandfish-dem\"\nsubject = \"sim:sandfish\"\nmedium = \"glass-3mm\"\n").unwrap();
    let out = sandswim()
        .arg("tiers")
        .arg(t.join("rft"))
        .arg(t.join("dem-runs"))
        .arg("--out")
        .arg(t.join("t2.csv"))
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("| sandfish |  | 0.470 | 0.500 | -6 % |") && text.contains("1 pairs, 1 where"), "{text}");
    // --update replaces the sandfish's row of the first table and keeps the robot's.
    let out = sandswim()
        .arg("tiers")
        .arg(t.join("rft"))
        .arg(t.join("dem-runs"))
        .arg("--out")
        .arg(&table)
        .arg("--update")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("2 pairs (1 paired here, the rest kept), 1 where"), "{text}");
    let rows = std::fs::read_to_string(&table).unwrap();
    assert!(
        rows.lines().nth(1).unwrap().starts_with("sandfish,20,glass-3mm,sandfish,,0.2000,1.0000,0.47000,0.50000,")
            && rows.lines().nth(2).unwrap().starts_with("robot,7,plastic-6mm,robot,,0.2000,1.0000,0.61000,0.36000,")
            && rows.lines().count() == 3,
        "{rows}"
    );
    let err = sandswim()
        .arg("tiers")
        .arg(t.join("rft"))
        .arg(t.join("dem-runs"))
        .arg("--out")
        .arg(t.join("none.csv"))
        .arg("--update")
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    assert!(String::from_utf8_lossy(&err).contains("none.csv"), "{}", String::from_utf8_lossy(&err));
    let err = sandswim().arg("tiers").arg(t.join("rft")).arg(t.join("media")).assert().failure().get_output().stderr.clone();
    assert!(String::from_utf8_lossy(&err).contains("neither a reproduction.csv nor run folders"));

    // The sandfish in glass: the RFT (its law in media/); the robot in plastic would be the DEM.
    let law = "medium = \"glass-3mm\"\nwidth_mm = 16.0\ndepth_mm = 29.0\nsource = \"test\"\npsi_deg = [0.0, 45.0, 90.0]\nperp_n_per_m = \
        [0.0, 40.0, 60.0]\npar_n_per_m = [20.0, 15.0, 0.0]\n";
    std::fs::write(t.join("media/rft-glass-3mm.toml"), law).unwrap();
    std::fs::create_dir_all(t.join("scenes")).unwrap();
    let scene = "name = \"auto\"\nbody = \"sandfish\"\nsegments = 20\ntier = \"auto\"\ncycles = 1\nfps = \
        50\n[gait]\namplitude_to_wavelength = 0.2\nfrequency_hz = 2.0\n[medium]\nname = \"glass-3mm\"\n[[view]]\nkind \
        = \"xray-dorsal\"\nwidth = 200\nheight = 200\nmm_per_px = 0.8\n[dem]\nmargin_mm = 10\n";
    std::fs::write(t.join("scenes/auto.toml"), scene).unwrap();
    let out = sandswim()
        .arg("simulate")
        .arg(t.join("scenes/auto.toml"))
        .arg("--out")
        .arg(t.join("runs"))
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8_lossy(&out);
    assert!(text.contains("tier auto → rft") && text.contains("within 10 %"), "{text}");
    let truth = std::fs::read_to_string(t.join("runs/auto/xray-dorsal/truth.json")).unwrap();
    assert!(truth.contains("\"tier\":\"rft\""), "{truth}");

    // A broken table is named.
    std::fs::write(&table, "nonsense\n").unwrap();
    let err = sandswim()
        .arg("simulate")
        .arg(t.join("scenes/auto.toml"))
        .arg("--out")
        .arg(t.join("runs2"))
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8_lossy(&err);
    assert!(err.contains("tier-agreement.csv") && err.contains("header"), "{err}");
}
