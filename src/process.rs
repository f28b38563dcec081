//! `sandswim process`: every run found under the inputs, in parallel, into `OUT/`.
//!
//! Per run: `OUT/<run>/ingest.json` (frames read, frames skipped with file and index, source
//! notes, calibration) and last `OUT/<run>/summary.json` (the run's row, marking its outputs
//! complete). Then `OUT/summary.csv` from all rows. Every file is written atomically.

use crate::progress::Progress;
use anyhow::Context;
use rayon::prelude::*;
use sandswim_ingest::frame_files::FrameFiles;
use sandswim_ingest::run_discovery::FoundRun;
use sandswim_ingest::run_folder::{readable_verdict, RunFrames};
use sandswim_ingest::{discover_runs, Calibration, Frame, FrameFault, RunFolder};
use sandswim_reports::{read_row_json, write_row_json, write_summary_csv, RunStatus, SummaryRow};
use sandswim_tracking::background::thin_samples;
use sandswim_tracking::track::{background_samples, BACKGROUND_SAMPLES};
use sandswim_tracking::{track_run, TrackOptions};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What ingest saw of one run, kept beside its outputs.
#[derive(Serialize)]
struct IngestRecord {
    run_dir: PathBuf,
    source: String,
    source_path: PathBuf,
    frames_declared: Option<usize>,
    frames_read: usize,
    first_t_s: Option<f64>,
    last_t_s: Option<f64>,
    width: Option<u32>,
    height: Option<u32>,
    bit_depth: Option<u8>,
    mm_per_px: f64,
    calibration: Option<CalibrationRecord>,
    skipped: Vec<FrameFault>,
    notes: Vec<String>,
}

/// Where one run's wall time went (`OUT/<run>/timing.json`, read by `sandswim bench process`):
/// the first pass over the frames (an image sequence's background samples decoded; a video's or
/// an MCAP's every frame read and checked, a few kept), tracking's setup
/// (background, polarity, threshold) and its streaming pass (of which decoding and closing the
/// outputs), the Parquet copies, the fit, and the whole run.
#[derive(Serialize, Default)]
pub struct RunTimes {
    pub check_s: f64,
    pub setup_s: f64,
    pub track_s: f64,
    pub decode_s: f64,
    pub close_s: f64,
    pub parquet_s: f64,
    pub fit_s: f64,
    pub total_s: f64,
}

#[derive(Serialize)]
struct CalibrationRecord {
    image: PathBuf,
    mm_per_px: f64,
    reprojection_rms_px: f64,
    k1: f64,
    k2: f64,
    undistort: bool,
}

impl From<&Calibration> for CalibrationRecord {
    fn from(c: &Calibration) -> Self {
        CalibrationRecord {
            image: c.spec.image.clone(),
            mm_per_px: c.mm_per_px,
            reprojection_rms_px: c.reprojection_rms_px,
            k1: c.k1,
            k2: c.k2,
            undistort: c.spec.undistort,
        }
    }
}

/// Processes every run; returns the exit code (1 when any run failed) and the rows.
pub fn process(
    inputs: &[PathBuf],
    out: &Path,
    force: bool,
    opts: &TrackOptions,
    group_by: &[String],
    quiet: bool,
) -> anyhow::Result<(i32, Vec<SummaryRow>)> {
    // The report's fonts load on the pool while the runs are tracked.
    rayon::spawn(sandswim_reports::charts::png::load_fonts);
    let runs = discover_runs(inputs)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let progress = Progress::new(quiet);
    let overall = progress.overall(runs.len(), "runs");
    let results: Vec<(SummaryRow, bool)> = runs
        .par_iter()
        .map(|run| {
            let result = process_run(run, out, force, opts, &progress);
            overall.inc(1);
            result
        })
        .collect();
    overall.finish_and_clear();
    let rows: Vec<SummaryRow> = results.iter().map(|(r, _)| r.clone()).collect();
    let summary = out.join("summary.csv");
    write_summary_csv(&summary, &rows)?;
    sandswim_reports::parquet_table::csv_to_parquet(&summary, &out.join("summary.parquet"))?;
    let groups_path = out.join("groups.csv");
    let (groups, welch) = crate::groups::write_groups_csv(&groups_path, &rows, group_by)?;
    let title = format!("sandswim: {}", inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    let report = sandswim_reports::html_report::write_report(out, &title, &rows, &crate::groups::report_groups(&rows, group_by, &groups))
        .map_err(anyhow::Error::msg)?;

    let count = |s: RunStatus| rows.iter().filter(|r| r.status == s).count();
    let reused = results.iter().filter(|(_, reused)| *reused).count();
    let failed = count(RunStatus::Failed);
    if !quiet {
        for r in rows.iter().filter(|r| r.status != RunStatus::Ok) {
            eprintln!("{} {}: {}", r.status.name(), r.run, r.reason);
        }
        let reused_note = if reused > 0 { format!(", {reused} up to date and not re-run (--force re-runs them)") } else { String::new() };
        println!(
            "{} runs: {} ok, {} rejected, {} failed{reused_note}\nsummary: {}",
            rows.len(),
            count(RunStatus::Ok),
            count(RunStatus::Rejected),
            failed,
            summary.display()
        );
        for g in &groups {
            let name = if g.key.is_empty() {
                "all runs".to_string()
            } else {
                group_by.iter().zip(&g.key).map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")
            };
            let se = if g.stats.eta_slope_se.is_finite() { format!(" ± {:.3}", g.stats.eta_slope_se) } else { String::new() };
            println!("  {name}: N = {}, η = {:.3}{se} (slope of v_x/λ against f)", g.stats.n, g.stats.eta_slope);
        }
        if let Some((t, df, p)) = welch {
            println!("  Welch's t-test on η between the two groups: t = {t:.2}, df = {df:.1}, p = {p:.2e}");
        }
        println!("groups: {}", groups_path.display());
        println!("report: {}", report.display());
    }
    Ok((if failed > 0 { 1 } else { 0 }, rows))
}

/// One run's row, and whether it was reused from complete outputs.
fn process_run(run: &FoundRun, out: &Path, force: bool, opts: &TrackOptions, progress: &Progress) -> (SummaryRow, bool) {
    let run_out = out.join(&run.name);
    let marker = run_out.join("summary.json");
    let folder = RunFolder::open(&run.dir);
    if let (false, Ok(folder)) = (force, &folder) {
        if let Some(row) = read_row_json(&marker) {
            if row.status != RunStatus::Failed && row.input_fingerprint == fingerprint(folder, opts) {
                tracing::debug!(run = %run.name, "up to date: {} read back", marker.display());
                return (row, true);
            }
        }
    }
    // Outputs about to be rewritten are no longer complete.
    let _ = std::fs::remove_file(&marker);
    let row = match folder {
        Err(e) => SummaryRow::failed(&run.name, e.to_string()),
        Ok(folder) => ingest_run(run, &folder, &run_out, opts, progress).unwrap_or_else(|e| {
            let mut row = SummaryRow::failed(&run.name, format!("{e:#}"));
            row.view = folder.config.view.name().to_string();
            row.metadata = folder.config.metadata.clone();
            row
        }),
    };
    tracing::info!(run = %run.name, status = row.status.name(), reason = %row.reason, "run processed");
    if let Err(e) = write_row_json(&marker, &row) {
        progress.warn(&e.to_string());
    }
    (row, false)
}

/// The inputs' fingerprint together with the tracking options that shaped the outputs.
fn fingerprint(folder: &RunFolder, opts: &TrackOptions) -> String {
    format!("{}-{}-{}-fit{}", folder.fingerprint(), opts.method.name(), opts.stations, crate::fit::FIT_VERSION)
}

fn ingest_run(run: &FoundRun, folder: &RunFolder, run_out: &Path, opts: &TrackOptions, progress: &Progress) -> anyhow::Result<SummaryRow> {
    let started = std::time::Instant::now();
    let mut times = RunTimes::default();
    let config = &folder.config;
    for w in &config.warnings {
        progress.warn(w);
    }
    let calibration = folder.calibrate()?;
    let mm_per_px = config.mm_per_px.or(calibration.as_ref().map(|c| c.mm_per_px)).expect("run.toml validation requires a scale");
    let mut frames = folder.frames(calibration.as_ref())?;
    let files = FrameFiles::of(folder, calibration.as_ref())?;
    // The first pass: an image sequence's frames can be read in any order, so only the
    // background's samples are decoded now, the rest once, by tracking (which lists the
    // unreadable ones); a video's or an MCAP's are read in order, every frame checked and a few
    // kept, and tracking reads them again.
    let sampled = files.as_ref().and_then(sampled_pass);
    let bar = progress.task(&run.name, frames.len_hint().map(|n| if sampled.is_some() { n } else { 2 * n }));
    let pass = match sampled {
        Some(pass) => pass,
        None => in_order_pass(&mut frames, &|| bar.inc(1)),
    };
    times.check_s = started.elapsed().as_secs_f64();
    let mut notes = frames.notes();
    if let (Some(c), Some(_)) = (&calibration, config.mm_per_px) {
        notes.push(format!("mm_per_px from run.toml overrides the grid's {:.5} mm/px", c.mm_per_px));
    }
    let record = |read: usize, skipped: &[FrameFault]| IngestRecord {
        run_dir: folder.dir.clone(),
        source: folder.kind.name().to_string(),
        source_path: folder.source_path.clone(),
        frames_declared: frames.len_hint(),
        frames_read: read,
        first_t_s: pass.first,
        last_t_s: pass.last,
        width: pass.shape.map(|s| s.0),
        height: pass.shape.map(|s| s.1),
        bit_depth: pass.shape.map(|s| s.2),
        mm_per_px,
        calibration: calibration.as_ref().map(CalibrationRecord::from),
        skipped: skipped.to_vec(),
        notes: notes.clone(),
    };
    let write_record = |r: &IngestRecord| -> anyhow::Result<()> {
        let json = serde_json::to_vec_pretty(r).expect("the ingest record serialises");
        Ok(sandswim_core::atomic_file::write_bytes_atomic(&run_out.join("ingest.json"), &json)?)
    };
    let verdict = |read: usize, skipped: &[FrameFault]| match readable_verdict(read, skipped) {
        Ok(()) if !skipped.is_empty() => (
            RunStatus::Ok,
            format!(
                "{} frame{} skipped (listed in ingest.json); first: {}",
                skipped.len(),
                if skipped.len() == 1 { "" } else { "s" },
                skipped[0]
            ),
        ),
        Ok(()) => (RunStatus::Ok, String::new()),
        Err(why) => (RunStatus::Failed, why.to_string()),
    };
    let (mut status, mut reason) = if pass.sampled {
        (RunStatus::Ok, String::new())
    } else {
        write_record(&record(frames.read(), &frames.faults))?;
        verdict(frames.read(), &frames.faults)
    };
    let samples = &pass.samples;
    let (mut frames_read, mut frames_skipped) = (frames.read(), frames.faults.len());
    let mut frames_tracked = None;
    let mut fitted = None;
    let mut side_view = sandswim_reports::SideView::default();
    if status == RunStatus::Ok {
        let tracked = track_run(folder, calibration.as_ref(), mm_per_px, samples, run_out, opts, &|| bar.inc(1));
        if pass.sampled {
            // Only now is it known how many frames could be read.
            let (read, faults) = tracked.as_ref().map(|t| (t.frames, t.faults.clone())).unwrap_or((0, Vec::new()));
            write_record(&record(read, &faults))?;
            (frames_read, frames_skipped) = (read, faults.len());
            if let Ok(t) = &tracked {
                (status, reason) = verdict(read, &faults);
                if status == RunStatus::Failed {
                    // Too few readable frames: the tracks are not the run's.
                    for f in &t.outputs {
                        let _ = std::fs::remove_file(f);
                    }
                    let _ = std::fs::remove_dir(run_out.join("overlay"));
                }
            }
        }
        match tracked {
            Ok(t) if status == RunStatus::Failed => frames_tracked = Some(t.frames_tracked),
            Ok(t) => {
                let json = serde_json::to_vec_pretty(&t).expect("the tracking summary serialises");
                sandswim_core::atomic_file::write_bytes_atomic(&run_out.join("tracking.json"), &json)?;
                frames_tracked = Some(t.frames_tracked);
                (times.setup_s, times.track_s, times.decode_s, times.close_s) = (t.setup_s, t.track_s, t.decode_s, t.close_s);
                let parquet = std::time::Instant::now();
                for table in ["midlines", "markers"] {
                    let csv = run_out.join(format!("{table}.csv"));
                    if t.outputs.contains(&csv) {
                        sandswim_reports::parquet_table::csv_to_parquet(&csv, &run_out.join(format!("{table}.parquet")))?;
                    }
                }
                times.parquet_s = parquet.elapsed().as_secs_f64();
                if let Some(problem) = t.problem.clone() {
                    if t.frames_tracked == 0 {
                        status = RunStatus::Failed;
                    } else if t.unusable {
                        status = RunStatus::Rejected;
                    }
                    reason = if reason.is_empty() { problem } else { format!("{problem}; {reason}") };
                }
                // A side view shows depth, pitch and entry, not the lateral wave.
                if status == RunStatus::Ok && config.view == sandswim_ingest::View::XraySagittal {
                    match crate::side_view::measure_run(folder, calibration.as_ref(), run_out, mm_per_px) {
                        Ok(v) => side_view = v,
                        Err(e) => {
                            status = RunStatus::Rejected;
                            reason = if reason.is_empty() { format!("side view: {e:#}") } else { format!("side view: {e:#}; {reason}") };
                        }
                    }
                }
                if status == RunStatus::Ok && config.view != sandswim_ingest::View::XraySagittal {
                    let fitting = std::time::Instant::now();
                    let fit = crate::fit::fit_tracked(folder, run_out, &t.mode);
                    times.fit_s = fitting.elapsed().as_secs_f64();
                    match fit {
                        Ok(f) => {
                            if let Some(rule) = f.rejected() {
                                status = RunStatus::Rejected;
                                reason = if reason.is_empty() { rule } else { format!("{rule}; {reason}") };
                            } else if let Some(why) = f.eta_missing() {
                                reason = if reason.is_empty() { why } else { format!("{why}; {reason}") };
                            }
                            fitted = Some(f);
                        }
                        Err(e) => {
                            status = RunStatus::Rejected;
                            reason = if reason.is_empty() { format!("fitting: {e:#}") } else { format!("fitting: {e:#}; {reason}") };
                        }
                    }
                }
            }
            Err(e) => {
                status = RunStatus::Failed;
                reason = format!("tracking: {e}");
            }
        }
    }
    bar.finish_and_clear();
    let row = SummaryRow {
        run: run.name.clone(),
        status,
        reason,
        view: config.view.name().to_string(),
        frames: Some(frames_read),
        frames_skipped: Some(frames_skipped),
        frames_tracked,
        duration_s: pass.first.zip(pass.last).map(|(a, b)| b - a),
        body_length_mm: config.body_length_mm.or(fitted.as_ref().and_then(|f| f.midline_length_mm())),
        kinematics: fitted.as_ref().map(|f| f.kinematics()).unwrap_or_default(),
        side_view,
        input_fingerprint: fingerprint(folder, opts),
        metadata: config.metadata.clone(),
    };
    if let Some(f) = &fitted {
        crate::fit::write_fit_json(&run_out.join("fit.json"), &row, f)?;
    }
    times.total_s = started.elapsed().as_secs_f64();
    let json = serde_json::to_vec_pretty(&times).expect("the run's times serialise");
    sandswim_core::atomic_file::write_bytes_atomic(&run_out.join("timing.json"), &json)?;
    Ok(row)
}

/// The first pass over a run's frames: the first and last frame's times, the frames' shape
/// (width, height, bit depth), the frames sampled for the background, and whether only those
/// were read.
struct FirstPass {
    first: Option<f64>,
    last: Option<f64>,
    shape: Option<(u32, u32, u8)>,
    samples: Vec<Frame>,
    sampled: bool,
}

/// Every frame read in order (each checked; `frames` keeps the count and the faults), every
/// `len / BACKGROUND_SAMPLES`-th kept for the background.
fn in_order_pass(frames: &mut RunFrames, tick: &dyn Fn()) -> FirstPass {
    let stride = (frames.len_hint().unwrap_or(0) / BACKGROUND_SAMPLES).max(1);
    let (mut first, mut last, mut shape) = (None, None, None);
    let mut samples = Vec::new();
    for (i, frame) in frames.by_ref().enumerate() {
        first.get_or_insert(frame.t_s);
        last = Some(frame.t_s);
        shape.get_or_insert((frame.width, frame.height, frame.pixels.bit_depth()));
        if i % stride == 0 {
            samples.push(frame);
        }
        tick();
    }
    let samples = thin_samples(samples, BACKGROUND_SAMPLES);
    FirstPass { first, last, shape, samples, sampled: false }
}

/// Only the background's samples of an image sequence (the same frames `in_order_pass` keeps
/// where every frame reads), decoded in parallel; those of another size than the first left
/// out. `None` where the window holds under two frames or no sample reads: the in-order pass
/// then says what is wrong, frame by frame.
fn sampled_pass(files: &FrameFiles) -> Option<FirstPass> {
    let window = files.in_window();
    if window.len() < sandswim_ingest::run_folder::MIN_FRAMES {
        return None;
    }
    let stride = (files.len() / BACKGROUND_SAMPLES).max(1);
    let picked = thin_samples(window.iter().step_by(stride).copied().collect(), BACKGROUND_SAMPLES);
    let decoded: Vec<Frame> = picked.par_iter().filter_map(|&i| files.read(i).ok()).collect();
    let size = decoded.first().map(|f| (f.width, f.height))?;
    let samples: Vec<Frame> = decoded.into_iter().filter(|f| (f.width, f.height) == size).collect();
    let shape = Some((size.0, size.1, samples[0].pixels.bit_depth()));
    let (first, last) = (window.first().map(|&i| files.time_of(i)), window.last().map(|&i| files.time_of(i)));
    Some(FirstPass { first, last, shape, samples, sampled: true })
}

/// `sandswim inspect RUN`: segmentation and mid-line on a few sampled frames.
pub fn inspect(run: &Path, out: Option<&Path>, frames: usize, method: sandswim_tracking::Method) -> anyhow::Result<i32> {
    let folder = RunFolder::open(run)?;
    let calibration = folder.calibrate()?;
    let samples = background_samples(&folder, calibration.as_ref()).map_err(anyhow::Error::msg)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| run.join("inspect"));
    let report = sandswim_tracking::inspect::inspect(&folder, calibration.as_ref(), &samples, &out, frames.max(1), method)
        .map_err(anyhow::Error::msg)?;
    print!("{report}");
    println!("images: {}", out.display());
    Ok(0)
}
