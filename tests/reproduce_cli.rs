//! `sandswim reproduce --earlier CSV`: an earlier reproduction's runs join this one's table,
//! figures and report where this one did not run the same scene and point; a run of this one
//! replaces an earlier one of the same point; an earlier table of another tier is refused.

use assert_cmd::Command;

fn sandswim() -> Command {
    Command::cargo_bin("sandswim").unwrap()
}

const LAW: &str = "medium = \"glass-3mm\"\nwidth_mm = 16.0\ndepth_mm = 29.0\nsource = \"test\"\npsi_deg = [0.0, 45.0, 90.0]\nperp_n_per_m \
    = [0.0, 40.0, 60.0]\npar_n_per_m = [20.0, 15.0, 0.0]\n";

const SCENE: &str = "name = \"sandfish-rft\"\nbody = \"sandfish\"\nsegments = 20\ntier = \"rft\"\ncycles = 2\nfps = \
    40\n[gait]\namplitude_to_wavelength = 0.2\nfrequency_hz = 2.0\n[medium]\nname = \"glass-3mm\"\n[[view]]\nkind = \"xray-dorsal\"\nwidth \
    = 200\nheight = 200\nmm_per_px = 0.8\n";

#[test]
fn earlier_runs_join_a_reproduction_where_it_did_not_run_them() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    std::fs::create_dir_all(t.join("media")).unwrap();
    std::fs::write(t.join("media/rft-glass-3mm.toml"), LAW).unwrap();
    std::fs::create_dir_all(t.join("scenes")).unwrap();
    std::fs::write(t.join("scenes/sandfish-rft.toml"), SCENE).unwrap();
    // An earlier part: the sandfish (to be replaced by this run's) and two amplitude points.
    let header = "scene,label,tier,segments,amplitude_to_wavelength,periods_on_body,frequency_hz,mu_pb,mu_pp,wave_efficiency,\
        forward_speed_mm_s,forward_speed_bl_per_cycle,particles,active_particles,model_wall_s,processed_wave_efficiency,\
        processed_amplitude_to_wavelength,body,medium,tightest_bend_to_half_width,crushed_s,wave_efficiency_over_run";
    let rows = [
        "sandfish-rft,,rft,20,0.2000,1.0000,2.0000,,,0.11111,10.000,0.05000,0,0,0.00100,,,sandfish,glass-3mm,1.44,,",
        "sweep-amplitude-rft,a0.1,rft,20,0.1000,1.0000,2.0000,,,0.30000,40.000,0.20000,0,0,0.00100,0.30500,0.10100,sandfish,glass-3mm,3.48,,0.29",
        "sweep-amplitude-rft,a0.3,rft,20,0.3000,1.0000,2.0000,,,0.70000,60.000,0.30000,0,0,0.00100,,,sandfish,glass-3mm,0.78,0,",
        // A run whose grains were crushed (a DEM run's `model_health`): reported, not drawn.
        "sweep-amplitude-rft,a0.4,rft,20,0.4000,1.0000,2.0000,,,0.90000,60.000,0.30000,0,0,0.00100,,,sandfish,glass-3mm,0.49,0.012,",
    ];
    let earlier = t.join("earlier.csv");
    std::fs::write(&earlier, format!("{header}\n{}\n", rows.join("\n"))).unwrap();

    let out = t.join("out");
    sandswim()
        .arg("--quiet")
        .arg("reproduce")
        .arg("--tier")
        .arg("rft")
        .arg("--scenes")
        .arg(t.join("scenes"))
        .arg("--out")
        .arg(&out)
        .arg("--earlier")
        .arg(&earlier)
        .assert()
        .success();
    let csv = std::fs::read_to_string(out.join("reproduction.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    let sandfish: Vec<&&str> = lines.iter().filter(|l| l.starts_with("sandfish-rft,")).collect();
    assert_eq!(sandfish.len(), 1, "{csv}");
    assert!(!sandfish[0].contains("0.11111"), "this run's sandfish replaces the earlier one: {csv}");
    assert!(
        csv.contains("sweep-amplitude-rft,a0.1,rft,20,0.1000,1.0000,2.0000,,,0.30000,40.000,0.20000")
            && csv.contains("sweep-amplitude-rft,a0.3,"),
        "{csv}"
    );
    let md = std::fs::read_to_string(out.join("reproduction.md")).unwrap();
    assert!(md.contains("3 of the 4 runs below are an earlier reproduction's") && md.contains("a0.3 (earlier: "), "{md}");
    // A render is held to the η over the whole run it shows (a DEM run's start from rest
    // included); a run without one, to its steady η.
    assert!(md.contains("| 0.30500 (0.290) |") && md.contains("|  (0.700) |"), "{md}");
    assert!(
        md.contains(
            "- sweep-amplitude-rft a0.4: crushed for 12 ms; its tightest bend's radius is 0.49 of its half-width: the body folds onto itself"
        ) && !md.contains("- sweep-amplitude-rft a0.3:"),
        "{md}"
    );
    // The earlier points make the amplitude figure (this run has no amplitude sweep).
    let svg = std::fs::read_to_string(out.join("eta-amplitude.svg")).unwrap();
    assert!(svg.contains("<svg"), "{svg}");
    // Its page: every figure it shows, and the processed renders' own report, exist.
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let srcs: Vec<&str> = page.split("src=\"").skip(1).filter_map(|s| s.split('"').next()).collect();
    assert!(!srcs.is_empty() && srcs.iter().all(|s| out.join(s).is_file()), "{srcs:?}");
    assert!(page.contains("href=\"processed/report.html\"") && out.join("processed/report.html").is_file());
    // The merged table serves as an earlier one in turn (its added columns read back).
    let again = t.join("again");
    sandswim()
        .arg("--quiet")
        .arg("reproduce")
        .arg("--tier")
        .arg("rft")
        .arg("--scenes")
        .arg(t.join("scenes"))
        .arg("--out")
        .arg(&again)
        .arg("--earlier")
        .arg(out.join("reproduction.csv"))
        .assert()
        .success();
    let again_csv = std::fs::read_to_string(again.join("reproduction.csv")).unwrap();
    assert_eq!(again_csv.lines().count(), 5);
    // …, its tightest bend and crushed time, its η over the run (none), then the vertical
    // plane's columns (none: a held body).
    assert!(again_csv.contains(",0.490,0.01200,,,,,,\n") || again_csv.contains(",0.49000,0.01200,,,,,,\n"), "{again_csv}");

    // Another tier's table, or something else, is refused with the file named.
    let dem = t.join("dem.csv");
    std::fs::write(&dem, format!("{header}\n{}\n", rows[1].replace(",rft,", ",dem,"))).unwrap();
    let err = sandswim()
        .arg("reproduce")
        .arg("--tier")
        .arg("rft")
        .arg("--scenes")
        .arg(t.join("scenes"))
        .arg("--out")
        .arg(t.join("bad"))
        .arg("--earlier")
        .arg(&dem)
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8_lossy(&err);
    assert!(err.contains("dem.csv line 2: a dem run, where this reproduction is of the rft tier"), "{err}");
    std::fs::write(&dem, "nonsense\n1,2\n").unwrap();
    let err = sandswim()
        .arg("reproduce")
        .arg("--tier")
        .arg("rft")
        .arg("--scenes")
        .arg(t.join("scenes"))
        .arg("--out")
        .arg(t.join("bad"))
        .arg("--earlier")
        .arg(&dem)
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    assert!(String::from_utf8_lossy(&err).contains("not a reproduction.csv (no column scene)"), "{}", String::from_utf8_lossy(&err));
}
