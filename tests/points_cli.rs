//! `sandswim fit POINTS`: body points from other trackers through the fitter. A rendered run is
//! tracked by `process`; its mid-lines are then written as a DeepLabCut CSV, a SLEAP analysis
//! HDF5 and an XMALab 2D points CSV (nineteen parts snout to tail, one point in eleven lost), and
//! fitted from those: A, λ, f and η agree with the fit from the frames within their standard
//! errors. Bad points files get named
//! errors and leave nothing that looks complete.

use assert_cmd::Command;
use std::collections::HashMap;
use std::path::Path;

fn sandswim() -> Command {
    let mut c = Command::cargo_bin("sandswim").unwrap();
    c.arg("--quiet");
    c
}

const SCENE: &str = "name = \"swim\"\nbody = \"sandfish\"\ncycles = 2.0\nfps = 250\nseed = 7\nheading_deg = 10\nrecoil = \"free\"\n\
    [gait]\nkind = \"traveling-wave\"\namplitude_to_wavelength = 0.2\nperiods_on_body = 1.0\nfrequency_hz = 3.0\nwave_efficiency = 0.5\n\
    [medium]\npacking = \"loose\"\n\
    [[view]]\nkind = \"xray-dorsal\"\nwidth = 512\nheight = 512\nmm_per_px = 0.5\nphotons_per_px = 800\n";

fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(str::to_string)).collect()).collect()
}

/// The tracked mid-lines: per frame, its 41 stations in px.
fn midlines_px(path: &Path) -> Vec<(usize, Vec<[f64; 2]>)> {
    let mut out: Vec<(usize, Vec<[f64; 2]>)> = Vec::new();
    for r in rows(path) {
        let frame: usize = r["frame"].parse().unwrap();
        let p = [r["x_px"].parse().unwrap_or(f64::NAN), r["y_px"].parse().unwrap_or(f64::NAN)];
        match out.last_mut() {
            Some((f, st)) if *f == frame => st.push(p),
            _ => out.push((frame, vec![p])),
        }
    }
    out
}

/// Whether point (frame, part) is lost: one in about eleven, fixed by a hash.
fn lost(frame: usize, part: usize) -> bool {
    (frame * 7919 + part * 104_729) % 11 == 3
}

/// Nineteen parts at every second station from the snout to nine tenths of the body (the
/// tracked tail tip, noisy, is what a point tracker would not be trusted with either).
const PARTS: [&str; 19] = [
    "snout", "eye", "head", "neck", "shoulder", "chest", "trunk1", "trunk2", "trunk3", "trunk4", "trunk5", "waist", "hip", "pelvis",
    "tail1", "tail2", "tail3", "tail4", "tail5",
];

fn parts_of(stations: &[[f64; 2]]) -> impl Iterator<Item = &[f64; 2]> {
    stations.iter().step_by(2).take(PARTS.len())
}

fn write_dlc(lines: &[(usize, Vec<[f64; 2]>)], path: &Path) {
    let mut s = String::from("scorer");
    for _ in 0..PARTS.len() * 3 {
        s.push_str(",DLC_resnet50_sandfishDec24shuffle1_50000");
    }
    s.push_str("\nbodyparts");
    for p in PARTS {
        s.push_str(&format!(",{p},{p},{p}"));
    }
    s.push_str("\ncoords");
    for _ in PARTS {
        s.push_str(",x,y,likelihood");
    }
    s.push('\n');
    for (frame, st) in lines {
        s.push_str(&frame.to_string());
        for (j, q) in parts_of(st).enumerate() {
            // A lost point: DeepLabCut still writes its best guess, with a low likelihood.
            let like = if lost(*frame, j) { 0.05 } else { 0.98 };
            s.push_str(&format!(",{:.4},{:.4},{like}", q[0], q[1]));
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

fn write_xmalab(lines: &[(usize, Vec<[f64; 2]>)], path: &Path) {
    let mut s = PARTS.iter().map(|p| format!("{p}_cam1_X,{p}_cam1_Y")).collect::<Vec<_>>().join(",");
    s.push('\n');
    for (frame, st) in lines {
        let cells: Vec<String> = parts_of(st)
            .enumerate()
            .map(|(j, q)| if lost(*frame, j) { "NaN,NaN".into() } else { format!("{:.4},{:.4}", q[0], q[1]) })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

/// SLEAP's analysis layout: `tracks` 1 × 2 × nodes × frames (NaN where lost), `point_scores`
/// 1 × nodes × frames, fixed-length byte-string `node_names`.
fn write_sleap(lines: &[(usize, Vec<[f64; 2]>)], path: &Path) {
    use hdf5_metno::types::FixedAscii;
    let f = hdf5_metno::File::create(path).unwrap();
    let names: Vec<FixedAscii<16>> = PARTS.iter().map(|p| FixedAscii::from_ascii(p.as_bytes()).unwrap()).collect();
    f.new_dataset_builder().with_data(&names).create("node_names").unwrap();
    let (n, frames) = (PARTS.len(), lines.len());
    let (mut xy, mut score) = (vec![f64::NAN; 2 * n * frames], vec![0.0; n * frames]);
    for (fi, (frame, st)) in lines.iter().enumerate() {
        for (j, q) in parts_of(st).enumerate() {
            if !lost(*frame, j) {
                xy[j * frames + fi] = q[0];
                xy[(n + j) * frames + fi] = q[1];
                score[j * frames + fi] = 0.9;
            }
        }
    }
    f.new_dataset::<f64>().shape((1, 2, n, frames)).create("tracks").unwrap().write_raw(&xy).unwrap();
    f.new_dataset::<f64>().shape((1, n, frames)).create("point_scores").unwrap().write_raw(&score).unwrap();
}

#[test]
fn points_from_other_trackers_fit_as_the_frames_do() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, out) = (tmp.path().join("sim"), tmp.path().join("out"));
    let scene = tmp.path().join("swim.toml");
    std::fs::write(&scene, SCENE).unwrap();
    sandswim().arg("simulate").arg(&scene).arg("--out").arg(&sim).assert().success();
    sandswim().arg("process").arg(&sim).arg("--out").arg(&out).assert().success();
    let run = "swim/xray-dorsal";
    let frames = rows(&out.join("summary.csv")).into_iter().find(|r| r["run"] == run).unwrap();
    assert_eq!(frames["status"], "ok", "{frames:?}");
    let lines = midlines_px(&out.join(run).join("midlines.csv"));
    // (XMALab numbers its rows from 1: its times run 1/fps later, which moves no fitted value.)
    let (dlc, xma, sleap) = (tmp.path().join("swim_dlc.csv"), tmp.path().join("swim_xma.csv"), tmp.path().join("swim_sleap.h5"));
    write_dlc(&lines, &dlc);
    write_xmalab(&lines, &xma);
    write_sleap(&lines, &sleap);
    for (file, format) in [(&dlc, "dlc"), (&xma, "xmalab"), (&sleap, "sleap")] {
        let fit_out = tmp.path().join(format!("fit-{format}"));
        sandswim()
            .arg("fit")
            .arg(file)
            .args(["--format", format, "--fps", "250", "--mm-per-px", "0.5", "--out"])
            .arg(&fit_out)
            .assert()
            .success();
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let got = rows(&fit_out.join("summary.csv")).into_iter().find(|r| r["run"] == name).unwrap();
        assert_eq!(got["status"], "ok", "{format}: {got:?}");
        for key in ["amplitude_mm", "wavelength_mm", "frequency_hz", "wave_efficiency"] {
            let v = |r: &HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
            let (a, sa, b, sb) = (v(&frames, key), v(&frames, &format!("{key}_se")), v(&got, key), v(&got, &format!("{key}_se")));
            // (With ten parts, every fourth station, λ comes out 0.16 % long: 2.6 combined SEs,
            // as it does with no point lost — the coarser sampling's; docs/fitting.md.)
            assert!((a - b).abs() <= 2.0 * sa.hypot(sb), "{format} {key}: {b} ± {sb} from points, {a} ± {sa} from the frames");
        }
        assert!(fit_out.join(&name).join("fit.json").is_file() && fit_out.join(&name).join("midlines.csv").is_file());
    }
    // sandswim's own mid-lines give back exactly the frames' fit.
    let own = tmp.path().join("fit-own");
    sandswim().arg("fit").arg(out.join(run).join("midlines.csv")).args(["--format", "midlines", "--out"]).arg(&own).assert().success();
    let got = rows(&own.join("summary.csv")).pop().unwrap();
    for key in ["amplitude_mm", "wavelength_mm", "frequency_hz", "wave_efficiency"] {
        assert_eq!(got[key], frames[key], "{key}");
    }
}

#[test]
fn bad_points_files_are_named_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("pts.csv");
    let fit = |args: &[&str], out: &Path| {
        let a = sandswim().arg("fit").arg(&file).args(args).arg("--out").arg(out).assert().failure();
        String::from_utf8_lossy(&a.get_output().stderr).into_owned()
    };
    // A wrong header.
    std::fs::write(&file, "frame,x,y\n0,1,2\n").unwrap();
    let out = tmp.path().join("o1");
    let err = fit(&["--format", "dlc", "--fps", "100", "--mm-per-px", "1"], &out);
    assert!(err.contains("pts.csv") && err.contains("`scorer` was expected"), "{err}");
    assert!(!out.join("summary.csv").exists());
    // Six parts, all under the cutoff; then unknown parts; then no frame rate.
    let parts = ["a", "b", "c", "d", "e", "f"];
    let mut s = format!(
        "scorer{}\nbodyparts{}\ncoords{}\n",
        ",s".repeat(18),
        parts.iter().map(|p| format!(",{p},{p},{p}")).collect::<String>(),
        ",x,y,likelihood".repeat(6)
    );
    for i in 0..20 {
        s.push_str(&format!("{i}{}\n", (0..6).map(|j| format!(",{},{},0.1", 10 * j, i)).collect::<String>()));
    }
    std::fs::write(&file, &s).unwrap();
    let err = fit(&["--format", "dlc", "--fps", "100", "--mm-per-px", "1"], &tmp.path().join("o2"));
    assert!(err.contains("every point is lost (120 points under the likelihood cutoff 0.6)"), "{err}");
    let err = fit(
        &["--format", "dlc", "--fps", "100", "--mm-per-px", "1", "--pcutoff", "0", "--parts", "a,b,c,d,e,tail"],
        &tmp.path().join("o3"),
    );
    assert!(err.contains("no body part `tail` (the file has a, b, c, d, e, f)"), "{err}");
    let err = fit(&["--format", "dlc", "--mm-per-px", "1", "--pcutoff", "0"], &tmp.path().join("o4"));
    assert!(err.contains("--fps is needed"), "{err}");
    let err = fit(&["--format", "dlc", "--fps", "100", "--mm-per-px", "1", "--pcutoff", "0", "--parts", "a,b,c"], &tmp.path().join("o5"));
    assert!(err.contains("3 body parts (a, b, c); a traveling wave needs at least 6"), "{err}");
    for o in ["o2", "o3", "o4", "o5"] {
        assert!(!tmp.path().join(o).join("summary.csv").exists(), "{o}");
    }
}
