//! `sandswim fit POINTS`: body points tracked by another program (DeepLabCut, SLEAP, XMALab) or a
//! sandswim `midlines.csv`, snout to tail, through the same fitter, acceptance rules and outputs
//! as `process`: `OUT/summary.csv`, `OUT/<name>/fit.json` and, for points, `OUT/<name>/midlines.csv`
//! (the parts as stations, empty where a point was lost).

use crate::fit::{write_fit_json, Fitted};
use anyhow::{bail, Context};
use sandswim_fitting::midline_series::{holds_enough, is_found};
use sandswim_fitting::{fit_run_in_medium, Acceptance, MidlineSeries};
use sandswim_ingest::body_points::{dlc_csv, sleap_h5, xmalab_csv, BodyPoints};
use sandswim_reports::{write_row_json, write_summary_csv, RunStatus, SummaryRow};
use std::collections::BTreeMap;
use std::path::Path;

/// What `sandswim fit` was told.
pub struct PointsOptions {
    /// `dlc`, `sleap`, `xmalab` or `midlines`.
    pub format: String,
    pub fps: Option<f64>,
    pub mm_per_px: Option<f64>,
    /// Parts snout to tail (default: the file's order).
    pub parts: Vec<String>,
    /// DeepLabCut, SLEAP: points of lower likelihood (score) are lost.
    pub pcutoff: f64,
    /// DeepLabCut multi-animal files, SLEAP files of several tracks: the one to fit.
    pub individual: Option<String>,
    /// XMALab: the camera (from 1).
    pub camera: usize,
    /// The medium's speed past the frame (mm/s), added to the body's.
    pub medium_speed_mm_s: Option<f64>,
    pub max_turn_deg: Option<f64>,
}

/// A traveling wave's per-frame fit needs this many points along the body.
const MIN_PARTS: usize = 6;

/// Reads the points as a mid-line series (mm, s), with how many rows the file held.
fn read_series(points: &Path, opts: &PointsOptions) -> anyhow::Result<(MidlineSeries, usize)> {
    if opts.format == "midlines" {
        let s = MidlineSeries::read_csv(points).map_err(anyhow::Error::msg)?;
        let n = s.frames();
        return Ok((s, n));
    }
    let raw = match opts.format.as_str() {
        "dlc" => dlc_csv::read(points, opts.pcutoff, opts.individual.as_deref()),
        "sleap" => sleap_h5::read(points, opts.pcutoff, opts.individual.as_deref()),
        "xmalab" => xmalab_csv::read(points, opts.camera),
        other => bail!("--format {other}: expected dlc, sleap, xmalab or midlines"),
    }
    .map_err(anyhow::Error::msg)?;
    let raw: BodyPoints = if opts.parts.is_empty() { raw } else { raw.select(&opts.parts).map_err(anyhow::Error::msg)? };
    if raw.parts.len() < MIN_PARTS {
        bail!(
            "{}: {} body parts ({}); a traveling wave needs at least {MIN_PARTS} along the body, snout to tail",
            points.display(),
            raw.parts.len(),
            raw.parts.join(", ")
        );
    }
    let fps = opts
        .fps
        .filter(|f| *f > 0.0)
        .with_context(|| format!("{}: --fps is needed (a positive frame rate): the file's rows are frames", points.display()))?;
    let scale = opts
        .mm_per_px
        .filter(|s| *s > 0.0)
        .with_context(|| format!("{}: --mm-per-px is needed (a positive scale): the file's points are pixels", points.display()))?;
    Ok((points_series(&raw, fps, scale), raw.frames.len()))
}

/// Body points as a mid-line series: each part a station, t = frame / fps, mm = px × scale. A
/// frame is usable when it holds at least half its parts.
pub fn points_series(points: &BodyPoints, fps: f64, mm_per_px: f64) -> MidlineSeries {
    let k = points.parts.len();
    let mut s = MidlineSeries { k, ..Default::default() };
    for (i, &frame) in points.frames.iter().enumerate() {
        let row = points.row(i);
        let found = row.iter().filter(|p| is_found(p)).count();
        s.frame.push(frame);
        s.t_s.push(frame as f64 / fps);
        s.usable.push(holds_enough(found, k));
        s.xy_mm.extend(row.iter().map(|p| [p[0] * mm_per_px, p[1] * mm_per_px]));
    }
    s
}

/// Writes the series as `midlines.csv` (stations are the parts; empty where lost).
fn write_midlines(path: &Path, s: &MidlineSeries, mm_per_px: f64) -> anyhow::Result<()> {
    sandswim_core::atomic_file::write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(["frame", "t_s", "station", "s_mm", "x_px", "y_px", "x_mm", "y_mm", "quality", "flags"])
            .map_err(std::io::Error::other)?;
        for i in 0..s.frames() {
            let mut arc = 0.0;
            let mut last: Option<[f64; 2]> = None;
            for (j, p) in s.stations(i).iter().enumerate() {
                let cells: [String; 10] = if is_found(p) {
                    if let Some(q) = last {
                        arc += (p[0] - q[0]).hypot(p[1] - q[1]);
                    }
                    last = Some(*p);
                    [
                        s.frame[i].to_string(),
                        format!("{:.6}", s.t_s[i]),
                        j.to_string(),
                        format!("{arc:.4}"),
                        format!("{:.4}", p[0] / mm_per_px),
                        format!("{:.4}", p[1] / mm_per_px),
                        format!("{:.5}", p[0]),
                        format!("{:.5}", p[1]),
                        "1".into(),
                        String::new(),
                    ]
                } else {
                    [
                        s.frame[i].to_string(),
                        format!("{:.6}", s.t_s[i]),
                        j.to_string(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                        "0".into(),
                        String::new(),
                    ]
                };
                csv.write_record(&cells).map_err(std::io::Error::other)?;
            }
        }
        csv.flush()
    })?;
    Ok(())
}

/// `sandswim fit`: returns the exit code (0 when the run is fitted or rejected by a rule).
pub fn fit_points(points: &Path, out: &Path, opts: &PointsOptions, quiet: bool) -> anyhow::Result<i32> {
    let (series, rows) = read_series(points, opts)?;
    let name = points.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "points".into());
    let run_out = out.join(&name);
    std::fs::create_dir_all(&run_out).with_context(|| format!("cannot create {}", run_out.display()))?;
    // What was there is no longer complete.
    let _ = std::fs::remove_file(run_out.join("summary.json"));
    if opts.format != "midlines" {
        write_midlines(&run_out.join("midlines.csv"), &series, opts.mm_per_px.expect("checked in read_series"))?;
    }
    let mut rules = Acceptance::default();
    if let Some(t) = opts.max_turn_deg {
        rules.max_turn_deg = t;
    }
    let usable = series.usable_frames();
    let (mut status, mut reason, mut fitted) = (RunStatus::Ok, String::new(), None);
    match fit_run_in_medium(&series, &rules, opts.medium_speed_mm_s) {
        Ok(f) => {
            if let Some(rule) = f.rejected.clone() {
                (status, reason) = (RunStatus::Rejected, rule);
            } else if let Some(why) = f.eta_missing.clone() {
                reason = why;
            }
            fitted = Some(Fitted::Midline(Box::new(f)));
        }
        Err(e) => (status, reason) = (RunStatus::Rejected, format!("fitting: {e}")),
    }
    let metadata: BTreeMap<String, String> =
        [("points".to_string(), points.display().to_string()), ("points_format".to_string(), opts.format.clone())].into_iter().collect();
    let (t0, t1) = (series.t_s.first().copied(), series.t_s.last().copied());
    let row = SummaryRow {
        run: name.clone(),
        status,
        reason,
        view: format!("{} points", opts.format),
        frames: Some(rows),
        frames_skipped: Some(0),
        frames_tracked: Some(usable.len()),
        duration_s: t0.zip(t1).map(|(a, b)| b - a),
        body_length_mm: fitted.as_ref().and_then(|f| f.midline_length_mm()),
        kinematics: fitted.as_ref().map(|f| f.kinematics()).unwrap_or_default(),
        side_view: Default::default(),
        input_fingerprint: String::new(),
        metadata,
    };
    if let Some(f) = &fitted {
        write_fit_json(&run_out.join("fit.json"), &row, f)?;
    }
    let summary = out.join("summary.csv");
    write_summary_csv(&summary, std::slice::from_ref(&row))?;
    write_row_json(&run_out.join("summary.json"), &row)?;
    if !quiet {
        let k = &row.kinematics;
        let show = |v: &sandswim_reports::Value| match (v.value, v.se) {
            (Some(x), Some(se)) => format!("{x:.4} ± {se:.4}"),
            (Some(x), None) => format!("{x:.4}"),
            _ => "—".into(),
        };
        println!(
            "{name}: {} of {rows} frames usable, {} parts; {}{}",
            usable.len(),
            series.k,
            row.status.name(),
            if row.reason.is_empty() { String::new() } else { format!(" ({})", row.reason) }
        );
        println!(
            "  A {} mm, λ {} mm, f {} Hz, v_x {} mm/s, η {}",
            show(&k.amplitude_mm),
            show(&k.wavelength_mm),
            show(&k.frequency_hz),
            show(&k.forward_speed_mm_s),
            show(&k.wave_efficiency)
        );
        println!("summary: {}", summary.display());
    }
    Ok(0)
}
