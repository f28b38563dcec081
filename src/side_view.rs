//! A side view's vertical plane in `process`: the bed's surface found in the frames
//! (`sandswim_tracking::surface_line`), each tracked mid-line's rows moved to the body's centre
//! line column by column (`sandswim_tracking::side_midline`), turned into depth below the
//! surface against the position along it, and the run's depth, pitch, entry angle, time to bury
//! and vertical speed (`sandswim_fitting::side_view`). Writes `OUT/<run>/side.csv`, one row a
//! frame.
//!
//! A frame whose mid-line is nearly the whole body — [`WHOLE`] of the run's median mid-line
//! length over the frames with neither end at the surface (a side view sees the undulating
//! body's extent along the travel axis, not its length) — counts, and so does a shorter one
//! with an end at the surface (within [`AT_SURFACE_MM`] or three pixels): the body entering,
//! its part in the air unseen (an x-ray saturates there), its deep end the head. A frame with
//! an end at the surface is never whole. Other short ones are left out: a frame would
//! otherwise pass for buried with its tail still in the air.

use sandswim_core::median::median;
use sandswim_core::polyline::polyline_length;
use sandswim_fitting::midline_series::found_stations;
use sandswim_fitting::side_view::{self, measure, Entry, SideFrame, WHOLE};
use sandswim_fitting::MidlineSeries;
use sandswim_ingest::RunFolder;
use sandswim_reports::{SideView, Value};
use sandswim_tracking::gray::Gray;
use sandswim_tracking::side_midline::SideProfile;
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
    let frames = folder.frames(calibration)?;
    let step = frames.len_hint().map_or(1, |n| (n / SURFACE_FRAMES).max(1));
    let sample: Vec<_> = frames.step_by(step).take(SURFACE_FRAMES).collect();
    let surface = match given_surface(folder)? {
        Some(s) => s,
        None => sandswim_tracking::surface_line::surface_line(&sample).map_err(|e| anyhow::anyhow!("{}: {e}", folder.dir.display()))?,
    };
    let series = MidlineSeries::read_csv(&run_out.join("midlines.csv")).map_err(anyhow::Error::msg)?;
    // The surface in mm, and the axes along it and down from it.
    let norm = (1.0 + surface.slope * surface.slope).sqrt();
    let row0 = surface.row_at_0 * mm_per_px;
    // Each usable frame's found stations, once, their rows moved to the body's centre line.
    let found: Vec<(usize, Vec<[f64; 2]>)> = series.usable_frames().into_iter().map(|i| (i, found_stations(series.stations(i)))).collect();
    let (found, hwhm_across_mm) = centre_rows(folder, calibration, &sample, &series, found, mm_per_px, &surface)?;
    let contact = AT_SURFACE_MM.max(3.0 * mm_per_px);
    // The body's seen length: the median over the frames with neither end at the surface.
    let depth_of = |p: &[f64; 2]| (p[1] - (row0 + surface.slope * p[0])) / norm;
    let body = {
        let mut l: Vec<f64> = found
            .iter()
            .filter(|(_, p)| p.len() >= 2 && depth_of(&p[0]).min(depth_of(&p[p.len() - 1])) > contact)
            .map(|(_, p)| polyline_length(p))
            .collect();
        if l.is_empty() {
            0.0
        } else {
            median(&mut l)
        }
    };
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
                depth_mm: found.iter().map(depth_of).collect(),
                ends_at_surface: false,
            };
            let whole = polyline_length(found) >= WHOLE * body;
            // The shallow end at the surface: the body entering (or leaving), the deep end first.
            let at_surface = f.head_depth().min(f.tail_depth()) <= contact;
            if !whole && !at_surface {
                return None;
            }
            if at_surface {
                if f.head_depth() < f.tail_depth() {
                    f.along_mm.reverse();
                    f.depth_mm.reverse();
                }
                f.ends_at_surface = true;
            }
            Some((series.frame[*i], f))
        })
        .collect();
    anyhow::ensure!(
        !side_frames.is_empty(),
        "{}: no frame with the whole body tracked ({:.0} % of {body:.1} mm) to measure depth on",
        run_out.display(),
        100.0 * WHOLE
    );
    // The body's half width at half maximum across, as the image shows it.
    let hwhm_mm = hwhm_across_mm.unwrap_or(contact / side_view::MARGIN_HALF_WIDTHS);
    let (numbers, frames): (Vec<usize>, Vec<SideFrame>) = side_frames.into_iter().unzip();
    let entry = Entry::of(&frames, hwhm_mm);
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
    for (frame, f) in numbers.iter().zip(&frames) {
        let n = |v: f64| format!("{v:.4}");
        csv.write_record([
            frame.to_string(),
            format!("{:.6}", f.t_s),
            n(f.head_depth()),
            n(f.tail_depth()),
            n(f.mean_depth()),
            n(f.pitch_deg(entry.margin_mm)),
            n(f.length_mm()),
            entry.entering(f).to_string(),
            entry.buried(f).to_string(),
        ])?;
    }
    sandswim_core::atomic_file::write_bytes_atomic(&run_out.join("side.csv"), &csv.into_inner()?)?;
    let m = measure(&frames, hwhm_mm);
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

/// The surface a run's `run.toml` gives (`surface_row_px`, the row at column 0 in pixel
/// centres, and `surface_slope`, rows per column, default 0): where the lab marked it, or where
/// the air's saturation moves the imaged edge (docs/side-view.md). None when it gives none.
fn given_surface(folder: &RunFolder) -> anyhow::Result<Option<sandswim_tracking::surface_line::SurfaceLine>> {
    let number = |key: &str| -> anyhow::Result<Option<f64>> {
        folder
            .config
            .metadata
            .get(key)
            .map(|v| {
                v.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                    anyhow::anyhow!("{}: run.toml key `{key}`: expected a number of pixels, found \"{v}\"", folder.dir.display())
                })
            })
            .transpose()
    };
    match (number("surface_row_px")?, number("surface_slope")?) {
        (Some(row_at_0), slope) => {
            Ok(Some(sandswim_tracking::surface_line::SurfaceLine { row_at_0, slope: slope.unwrap_or(0.0), support: 1.0 }))
        }
        (None, Some(_)) => anyhow::bail!("{}: run.toml gives `surface_slope` without `surface_row_px`", folder.dir.display()),
        (None, None) => Ok(None),
    }
}

/// Each usable frame's index in the series and its found stations (mm).
type FoundStations = Vec<(usize, Vec<[f64; 2]>)>;

/// The tracked stations (mm) with their rows at their columns' contrast centroids
/// (`sandswim_tracking::side_midline`): a skeleton of the side-on band wanders by pixels. The
/// bed is the median of the sampled frames; the frames are read once more. Also the body's
/// half width at half maximum across (mm). Unchanged, and None, where the samples show no body.
fn centre_rows(
    folder: &RunFolder,
    calibration: Option<&sandswim_ingest::Calibration>,
    sample: &[sandswim_ingest::Frame],
    series: &MidlineSeries,
    found: Vec<(usize, Vec<[f64; 2]>)>,
    mm_per_px: f64,
    surface: &sandswim_tracking::surface_line::SurfaceLine,
) -> anyhow::Result<(FoundStations, Option<f64>)> {
    let to_px = |p: &[[f64; 2]]| p.iter().map(|q| [q[0] / mm_per_px, q[1] / mm_per_px]).collect::<Vec<_>>();
    let by_frame: std::collections::HashMap<usize, usize> = found.iter().enumerate().map(|(k, (i, _))| (series.frame[*i], k)).collect();
    let grays: Vec<Gray> = sample.iter().map(Gray::from_frame).collect();
    if grays.len() < 3 {
        return Ok((found, None));
    }
    let bed = sandswim_tracking::background::temporal_median(&grays);
    let tracked: Vec<(Gray, Vec<[f64; 2]>)> =
        sample.iter().zip(grays).filter_map(|(f, g)| by_frame.get(&f.index).map(|&k| (g, to_px(&found[k].1)))).collect();
    let Some(profile) = SideProfile::of(&tracked, bed) else {
        return Ok((found, None));
    };
    let mut out = found.clone();
    for frame in folder.frames(calibration)? {
        if let Some(&k) = by_frame.get(&frame.index) {
            let refined = profile.refine(&Gray::from_frame(&frame), &to_px(&found[k].1), |x| surface.row_at(x));
            out[k].1 = refined.iter().map(|p| [p[0] * mm_per_px, p[1] * mm_per_px]).collect();
        }
    }
    Ok((out, Some(profile.half_height_px * mm_per_px)))
}
