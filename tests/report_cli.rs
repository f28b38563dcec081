//! `OUT/report.html` from `sandswim process`: opened in headless Chromium (Debian's `chromium`,
//! which `make test` installs), it loads with no console errors, its table holds every run
//! (failed ones with their reasons), and every figure it references exists, is not empty and
//! has its PNG copy.

use assert_cmd::Command;

const SCENE: &str = "name = \"swim\"\nbody = \"sandfish\"\ncycles = 2.0\nfps = 250\nseed = 3\nheading_deg = 0\nrecoil = \"free\"\n\
    [gait]\nkind = \"traveling-wave\"\namplitude_to_wavelength = 0.2\nperiods_on_body = 1.0\nfrequency_hz = 3.0\nwave_efficiency = 0.5\n\
    [medium]\npacking = \"loose\"\n\
    [[view]]\nkind = \"xray-dorsal\"\nwidth = 384\nheight = 384\nmm_per_px = 0.5\nphotons_per_px = 800\n";

/// Every `src="…"` of the page.
fn sources(html: &str) -> Vec<String> {
    html.split("src=\"").skip(1).filter_map(|s| s.split('"').next()).map(str::to_string).collect()
}

fn chromium() -> String {
    for c in ["chromium", "chromium-browser", "google-chrome"] {
        if std::process::Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()) {
            return c.to_string();
        }
    }
    panic!("no headless Chromium on PATH (chromium, chromium-browser or google-chrome): `make test` installs Debian's chromium");
}

#[test]
fn the_report_loads_and_shows_every_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, out) = (tmp.path().join("study"), tmp.path().join("out"));
    let scene = tmp.path().join("swim.toml");
    std::fs::write(&scene, SCENE).unwrap();
    Command::cargo_bin("sandswim").unwrap().args(["--quiet", "simulate"]).arg(&scene).arg("--out").arg(&study).assert().success();
    // A broken run beside it: a run.toml naming frames that are not there.
    let broken = study.join("broken <run>");
    std::fs::create_dir_all(broken.join("frames")).unwrap();
    std::fs::write(broken.join("run.toml"), "fps = 100\nmm_per_px = 0.5\nview = \"xray-dorsal\"\n").unwrap();
    Command::cargo_bin("sandswim").unwrap().args(["--quiet", "process"]).arg(&study).arg("--out").arg(&out).assert().code(1);
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // Every run of summary.csv is a row of the table, the failed one with its reason.
    let mut r = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let runs: Vec<(String, String, String)> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[0].to_string(), rec[1].to_string(), rec[2].to_string())
        })
        .collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    for (run, status, reason) in &runs {
        assert!(
            html.contains(&format!(">{}</a></td><td class=\"l {status}\">{status}</td><td class=\"l\">{}</td>", esc(run), esc(reason))),
            "no row for {run} ({status}: {reason})"
        );
    }
    assert!(runs.iter().any(|r| r.1 == "failed" && !r.2.is_empty()));
    // Every figure it references exists and is not empty: the η chart, the swimmer's kymograph,
    // wave fit, amplitude and overlays.
    let srcs = sources(&html);
    assert!(
        srcs.iter().any(|s| s.ends_with("eta.svg"))
            && srcs.iter().any(|s| s.ends_with("kymograph.svg"))
            && srcs.iter().any(|s| s.ends_with("wave-fit.svg"))
            && srcs.iter().any(|s| s.contains("/overlay/")),
        "{srcs:?}"
    );
    for s in &srcs {
        let p = out.join(s.replace("&amp;", "&"));
        assert!(std::fs::metadata(&p).is_ok_and(|m| m.len() > 0), "{s}: missing or empty");
    }
    // Each figure has its PNG copy beside it (where the system has a font to draw its text).
    if !html.contains("no PNG copies of the figures") {
        for s in srcs.iter().filter(|s| s.ends_with(".svg")) {
            let png = out.join(s).with_extension("png");
            assert!(std::fs::metadata(&png).is_ok_and(|m| m.len() > 0), "{}: no PNG copy", png.display());
        }
    }
    // It loads in a browser with no console errors, and the script builds no error.
    let browser = chromium();
    let run = std::process::Command::new(&browser)
        .args(["--headless=new", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0", "--dump-dom"])
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    assert!(run.status.success(), "{browser}: {}", String::from_utf8_lossy(&run.stderr));
    let dom = String::from_utf8_lossy(&run.stdout);
    let log = String::from_utf8_lossy(&run.stderr);
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    assert!(
        dom.contains("id=\"runs\"") && dom.matches("<tr><td class=\"l\"><a href=\"#run-").count() == 2,
        "the loaded page lacks its table"
    );
    let size: u64 = std::iter::once(page.clone())
        .chain(srcs.iter().map(|s| out.join(s)))
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    eprintln!("report.html and its figures: {} kB", size / 1024);
}
