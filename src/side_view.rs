//! A side view's vertical plane in `process`: the bed's surface found in the frames
//! (`sandswim_tracking::surface_line`), each tracked mid-line turned into depth below it against
//! the position along it, and the run's depth, pitch, entry angle, time to bury and vertical
//! speed (`sandswim_fitting::side_view`). Writes `OUT/<run>/side.csv`, one row a frame.
//!
//! A frame whose tracked mid-line is nearly the whole body — 90 % of the run's 90th-percentile
//! mid-line length (a side view sees the undulating body's extent along the travel axis, not
//! its length) — counts as seen whole. A shorter one counts when one end lies at the surface
//! (within [`AT_SURFACE_MM`] or three pixels): the body entering, its part in the air unseen (an
//! x-ray saturates there), its deep end the head. Other short ones are left out: a frame would
//! otherwise pass for buried with its tail still in the air.

use sandswim_core::polyline::polyline_length;
use sandswim_fitting::midline_series::found_stations;
use sandswim_fitting::side_view::{measure, SideFrame};
use sandswim_fitting::MidlineSeries;
use sandswim_ingest::RunFolder;
use sandswim_reports::{SideView, Value};
use std::path::Path;

/// An end of a short mid-line this close to the surface (mm) is where the body leaves the sand.
pub const AT_SURFACE_MM: f64 = 4.0;

/// Frames sampled for the surface.
const SURFACE_FRAMES: usize = 15;

/// The run's side view, from its frames and the `midlines.csv` tracking wrote in `run_out`.
pub fn measure_run(
    folder: &RunFolder,
    calibration: Option<&sandswim_ingest::Calibration>,
    run_out: &Path,
    mm_per_px: f64,
) -> anyhow::Result<SideView> {
    /// A frame counts when its mid-line is at least this part of the body.
    const WHOLE: f64 = 0.9;
    let frames = folder.frames(calibration)?;
    let step = frames.len_hint().map_or(1, |n| (n / SURFACE_FRAMES).max(1));
    let sample: Vec<_> = frames.step_by(step).take(SURFACE_FRAMES).collect();
    let surface = sandswim_tracking::surface_line::surface_line(&sample).map_err(|e| anyhow::anyhow!("{}: {e}", folder.dir.display()))?;
    let series = MidlineSeries::read_csv(&run_out.join("midlines.csv")).map_err(anyhow::Error::msg)?;
    // The surface in mm, and the axes along it and down from it.
    let norm = (1.0 + surface.slope * surface.slope).sqrt();
    let row0 = surface.row_at_0 * mm_per_px;
    // Each usable frame's found stations, once.
    let found: Vec<(usize, Vec<[f64; 2]>)> = series.usable_frames().into_iter().map(|i| (i, found_stations(series.stations(i)))).collect();
    let body = {
        let mut l: Vec<f64> = found.iter().map(|(_, p)| polyline_length(p)).collect();
        l.sort_by(f64::total_cmp);
        l.get(l.len() * 9 / 10).copied().unwrap_or(0.0)
    };
    let contact = AT_SURFACE_MM.max(3.0 * mm_per_px);
    // (frame number, its side view) for the frames that count.
    let side_frames: Vec<(usize, SideFrame)> = found
        .iter()
        .filter_map(|(i, found)| {
            if found.len() < 2 {
                return None;
            }
            let mut f = SideFrame {
                t_s: series.t_s[*i],
                along_mm: found.iter().map(|p| (p[0] + surface.slope * p[1]) / norm).collect(),
                depth_mm: found.iter().map(|p| (p[1] - (row0 + surface.slope * p[0])) / norm).collect(),
                ends_at_surface: false,
            };
            if polyline_length(found) >= WHOLE * body {
                return Some((series.frame[*i], f));
            }
            // Entering: the shallow end at the surface, the deep end first.
            if f.head_depth().min(f.tail_depth()) > contact {
                return None;
            }
            if f.head_depth() < f.tail_depth() {
                f.along_mm.reverse();
                f.depth_mm.reverse();
            }
            f.ends_at_surface = true;
            Some((series.frame[*i], f))
        })
        .collect();
    anyhow::ensure!(
        !side_frames.is_empty(),
        "{}: no frame with the whole body tracked ({:.0} % of {body:.1} mm) to measure depth on",
        run_out.display(),
        100.0 * WHOLE
    );
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "frame",
        "t_s",
        "head_depth_mm",
        "tail_depth_mm",
        "mean_depth_mm",
        "pitch_deg",
        "seen_length_mm",
        "entering",
        "buried",
    ])?;
    for (frame, f) in &side_frames {
        let n = |v: f64| format!("{v:.4}");
        csv.write_record([
            frame.to_string(),
            format!("{:.6}", f.t_s),
            n(f.head_depth()),
            n(f.tail_depth()),
            n(f.mean_depth()),
            n(f.pitch_deg()),
            n(f.length_mm()),
            f.entering().to_string(),
            f.buried().to_string(),
        ])?;
    }
    sandswim_core::atomic_file::write_bytes_atomic(&run_out.join("side.csv"), &csv.into_inner()?)?;
    let m = measure(&side_frames.into_iter().map(|(_, f)| f).collect::<Vec<_>>());
    let some = |v: f64| v.is_finite().then_some(v);
    let frequency = folder.config.metadata.get("frequency_hz").and_then(|f| f.trim().parse::<f64>().ok()).filter(|f| *f > 0.0);
    Ok(SideView {
        depth_mm: Value::new(m.depth_mm.value, m.depth_mm.se),
        pitch_deg: some(m.pitch_deg),
        entry_angle_deg: some(m.entry_angle_deg),
        time_to_bury_s: some(m.time_to_bury_s),
        vertical_speed_mm_s: some(m.vertical_speed_mm_s),
        vertical_displacement_per_cycle_mm: frequency.and_then(|f| some(m.vertical_speed_mm_s / f)),
        surface_tilt_deg: some(surface.slope.atan().to_degrees()),
    })
}
