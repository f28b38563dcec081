//! Rendered fixtures of what real footage does to a tracker built on renders, each with truth:
//! a dark body holding station on a backlit field, a body filling the frame and touching its
//! border, debris and a dark corner, limbs, a light body on black, and a low-contrast blurred
//! body entering an x-ray field. Each is tracked with the defaults (`--method auto`,
//! `background = "auto"`, `polarity = "auto"`) and must keep the body, its mid-line and its head.

use sandswim_ingest::RunFolder;
use sandswim_tracking::accuracy::frame_errors;
use sandswim_tracking::track::background_samples;
use sandswim_tracking::{track_run, TrackOptions, TrackSummary};
use std::path::{Path, PathBuf};

/// A sandfish at A/λ 0.2, 2 Hz, 100 frames/s, its wave efficiency `eta`, seen by `view` (a
/// `[[view]]` table's keys); `extra` goes at the top level (limbs).
fn scene(name: &str, eta: f64, view: &str, extra: &str) -> String {
    format!(
        "name = \"{name}\"\nbody = \"sandfish\"\ncycles = 2.5\nfps = 100\nseed = 3\nheading_deg = \
            12\n{extra}\n[gait]\namplitude_to_wavelength = 0.2\nfrequency_hz = 2.0\nwave_efficiency = {eta}\n[[view]]\n{view}\n"
    )
}

struct Tracked {
    summary: TrackSummary,
    run: PathBuf,
    out: PathBuf,
    frames: usize,
    in_view: usize,
    _tmp: tempfile::TempDir,
}

fn track(text: &str) -> Tracked {
    let tmp = tempfile::tempdir().unwrap();
    let scene = sandswim_sim::Scene::parse(text, Path::new("fixture.toml")).unwrap().remove(0);
    sandswim_sim::simulate::simulate(&scene, tmp.path(), Some(&sandswim_ingest::OpenCvVideo), &|| {}).unwrap();
    let run = std::fs::read_dir(tmp.path().join(&scene.name))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.join("run.toml").is_file())
        .unwrap();
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("truth.json")).unwrap()).unwrap();
    let folder = RunFolder::open(&run).unwrap();
    let samples = background_samples(&folder, None).unwrap();
    let out = tmp.path().join("out");
    let summary = track_run(&folder, None, scene.views[0].mm_per_px, &samples, &out, &TrackOptions::default(), &|| {}).unwrap();
    eprintln!(
        "{}: background {} ({}); polarity {}; method {} ({}); flags {:?}; {} of {} frames tracked; head {:?}",
        scene.name,
        summary.background.kind,
        summary.background.why,
        summary.polarity,
        summary.method,
        summary.method_why,
        summary.flag_counts,
        summary.frames_tracked,
        summary.frames,
        summary.head.iter().map(|h| (h.frames, h.flip, h.certain)).collect::<Vec<_>>()
    );
    Tracked {
        frames: truth["frames"].as_u64().unwrap() as usize,
        in_view: truth["frames_in_view"].as_u64().unwrap() as usize,
        summary,
        run,
        out,
        _tmp: tmp,
    }
}

/// Checks that at least 95 % of the frames with the whole body in view are tracked, that no
/// tracked frame has head and tail swapped, and that the median distance to the true centre
/// line over the frames in view is under `bound` px.
fn holds(t: &Tracked, bound: f64) {
    let e = frame_errors(&t.run.join("truth.json"), &t.out.join("midlines.csv")).unwrap();
    let whole: Vec<_> = e.iter().filter(|f| f.in_view).collect();
    let swapped = whole.iter().filter(|f| f.swapped).count();
    let mut rms: Vec<f64> = whole.iter().map(|f| f.rms_px).collect();
    rms.sort_by(|a, b| a.total_cmp(b));
    let median = rms.get(rms.len() / 2).copied().unwrap_or(f64::INFINITY);
    eprintln!("  {} of {} frames in view tracked, {swapped} swapped, median RMS {median:.3} px", whole.len(), t.in_view);
    assert!(whole.len() * 100 >= 95 * t.in_view, "{} of {} frames in view tracked ({} frames in all)", whole.len(), t.in_view, t.frames);
    assert_eq!(swapped, 0, "head and tail swapped in {swapped} frames");
    assert!(median < bound, "median RMS {median:.3} px, over {bound}");
}

/// A dark body on a light backlit field, undulating in place (a flow tank without its flow):
/// a temporal median would hold it, so the background is the field's large-scale level there.
#[test]
fn a_dark_body_holding_station_on_a_backlit_field() {
    let t = track(&scene("hold", 0.0, "kind = \"visible\"\nwidth = 400\nheight = 300\nmm_per_px = 0.5", ""));
    assert_eq!(t.summary.background.kind, "spatial", "{}", t.summary.background.why);
    assert!(t.summary.polarity.starts_with("dark-on-light (detected"), "{}", t.summary.polarity);
    holds(&t, 1.0);
}

/// The frame is smaller than the body's path: it touches and leaves the border. The frames it
/// touches are kept (`at-edge`), and head identity holds through them.
#[test]
fn a_body_filling_the_frame_touches_its_border() {
    let t = track(&scene("fill", 0.1, "kind = \"visible\"\nwidth = 240\nheight = 200\nmm_per_px = 0.5", ""));
    assert!(t.summary.flag_counts.get("at-edge").copied().unwrap_or(0) > 0, "{:?}", t.summary.flag_counts);
    assert!(t.summary.problem.is_none(), "{:?}", t.summary.problem);
    holds(&t, 1.0);
}

/// Debris of the body's own darkness scattered over the field and a dark corner larger than the
/// body: the body is the elongated blob, not the largest.
#[test]
fn debris_and_a_dark_corner_are_not_the_body() {
    let t = track(&scene(
        "clutter",
        0.5,
        "kind = \"visible\"\nwidth = 480\nheight = 360\nmm_per_px = 0.5\ndebris = 8\ndark_corner = 0.2\noffset_y_mm = -20",
        "",
    ));
    assert!(t.summary.flag_counts.get("several-bodies").copied().unwrap_or(0) * 20 < t.frames, "{:?}", t.summary.flag_counts);
    holds(&t, 1.0);
}

/// Four limbs held out at 60° from the body: pruned from the axial mid-line. Their roots pull
/// the line by about a pixel (0.9 px median against 0.1–0.16 px in the same frames without
/// limbs); a line run out along a limb would be 10 px or more off.
#[test]
fn limbs_stay_off_the_mid_line() {
    let limbs = "[[limbs]]\ns_mm = 26\nlength_mm = 14\nwidth_mm = 3\nangle_deg = 60\n[[limbs]]\ns_mm = 60\nlength_mm = 18\nwidth_mm = \
        3\nangle_deg = 60";
    let t = track(&scene("limbs", 0.5, "kind = \"visible\"\nwidth = 480\nheight = 360\nmm_per_px = 0.5", limbs));
    holds(&t, 1.5);
}

/// A light body on a black field with strong shading (a lizard on black cloth). Its stations
/// are as sure as its line along the trunk and less so at the tapered tail's tip.
#[test]
fn a_light_body_on_black() {
    let t = track(&scene(
        "light",
        0.5,
        "kind = \"visible\"\nwidth = 480\nheight = 360\nmm_per_px = 0.5\nfield_grey = 25\nbody_grey = 190\nshading = 0.3",
        "",
    ));
    assert!(t.summary.polarity.starts_with("light-on-dark (detected"), "{}", t.summary.polarity);
    holds(&t, 1.0);
    let mut rdr = csv::Reader::from_path(t.out.join("midlines.csv")).unwrap();
    let mut frames: std::collections::BTreeMap<usize, Vec<f64>> = Default::default();
    for r in rdr.records().map(|r| r.unwrap()).filter(|r| !r[4].is_empty()) {
        let q: f64 = r[8].parse().unwrap();
        assert!((0.0..=1.0).contains(&q), "quality {q}");
        frames.entry(r[0].parse().unwrap()).or_default().push(q);
    }
    // Along the trunk every station has the line's own quality (its stations' factor is 1).
    let even = frames.values().filter(|q| q[5..=30].iter().all(|v| (v - q[20]).abs() < 1e-3)).count();
    assert!(even * 100 >= 95 * frames.len(), "the trunk's stations differ in {} of {} frames", frames.len() - even, frames.len());
    let (trunk, tip): (Vec<f64>, Vec<f64>) = frames.values().map(|q| (q[20], q[40])).unzip();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(mean(&tip) < mean(&trunk), "tail tip quality {} against the trunk's {}", mean(&tip), mean(&trunk));
}

/// A dorsal x-ray of a body barely brighter than the bed (about 6 noise σ), blurred by 2 px,
/// swimming into the intensifier's field from outside it: flagged low-contrast, not failed; the
/// head found the same end in every frame it is whole in view.
#[test]
fn a_low_contrast_blurred_body_entering_the_field() {
    let view = "kind = \"xray-dorsal\"\nwidth = 400\nheight = 400\nmm_per_px = 0.5\nblur_px = 2.0\nphotons_per_px = 400\nmu_body_per_mm = \
        0.024\noffset_x_mm = 40";
    let t = track(&scene("entering", 0.6, view, "").replace("cycles = 2.5", "cycles = 3"));
    assert!(
        t.summary.contrast < 8.0 * t.summary.noise_sigma,
        "contrast {} against σ {}: not the low-contrast case",
        t.summary.contrast,
        t.summary.noise_sigma
    );
    assert!(t.summary.problem.is_none(), "{:?}", t.summary.problem);
    holds(&t, 1.5);
}

/// Every frame stored twice (a camera or encoder repeating frames, as in one of the real clips):
/// the repeats are flagged `duplicate`, count as tracked, and carry the line of the frame they
/// repeat.
#[test]
fn repeated_frames_are_flagged_and_keep_their_line() {
    use sandswim_ingest::{FrameFormat, RunWriter};
    let t = track(
        &scene("twice", 0.5, "kind = \"visible\"\nwidth = 320\nheight = 240\nmm_per_px = 0.6", "").replace("cycles = 2.5", "cycles = 1.5"),
    );
    let folder = RunFolder::open(&t.run).unwrap();
    let doubled = t.out.parent().unwrap().join("doubled");
    let mut w = RunWriter::create(&doubled, FrameFormat::Png, 200.0, "fps = 200\nmm_per_px = 0.6\nview = \"visible\"\n").unwrap();
    let mut n = 0;
    for f in folder.frames(None).unwrap() {
        for _ in 0..2 {
            w.write(&sandswim_ingest::Frame { index: n, t_s: n as f64 / 200.0, ..f.clone() }).unwrap();
            n += 1;
        }
    }
    w.finish().unwrap();
    let folder = RunFolder::open(&doubled).unwrap();
    let samples = background_samples(&folder, None).unwrap();
    let out = doubled.join("out");
    let s = track_run(&folder, None, 0.6, &samples, &out, &TrackOptions::default(), &|| {}).unwrap();
    let repeats = s.flag_counts.get("duplicate").copied().unwrap_or(0);
    eprintln!("{n} frames, {repeats} repeats, {} tracked, flags {:?}", s.frames_tracked, s.flag_counts);
    // Each chunk's first frame has no frame before it in memory: it is tracked afresh.
    assert!(repeats * 100 >= 45 * n && repeats * 2 <= n, "{repeats} of {n} frames flagged as repeats");
    assert!(s.frames_tracked * 100 >= 95 * n, "{} of {n} tracked", s.frames_tracked);
    let mut rdr = csv::Reader::from_path(out.join("midlines.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    for pair in rows.chunks(41).collect::<Vec<_>>().windows(2) {
        if pair[1][0][9].contains("duplicate") {
            assert_eq!(&pair[1][0][4], &pair[0][0][4], "a repeat's head x differs from its frame's (frame {})", &pair[1][0][0]);
        }
    }
}
