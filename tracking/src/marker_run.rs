//! Marker-only runs (overhead video of a robot's masts, or `markers` in `run.toml`): each
//! marker found and followed in every frame, named by the motion, written to `markers.csv`.

use crate::error::TrackError;
use crate::gray::Gray;
use crate::markers::{associate, find_markers};
use crate::segmentation::Segmenter;
use crate::track_summary::TrackSummary;
use sandswim_core::atomic_file::write_atomic;
use sandswim_ingest::{Calibration, RunFolder};
use std::path::Path;

pub(crate) fn marker_names(folder: &RunFolder) -> Vec<String> {
    match &folder.config.markers {
        Some(toml::Value::Array(a)) => a.iter().filter_map(|v| v.as_str().map(str::to_owned)).collect(),
        Some(toml::Value::Integer(n)) => (0..*n).map(|i| format!("m{i}")).collect(),
        _ => Vec::new(),
    }
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn track_markers(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    mm_per_px: f64,
    seg: &Segmenter,
    names: &[String],
    out: &Path,
    mut summary: TrackSummary,
    tick: &(dyn Fn() + Sync),
) -> Result<TrackSummary, TrackError> {
    summary.mode = "markers".into();
    summary.method = "markers".into();
    let names: Vec<String> = if names.is_empty() { vec!["head".into(), "tail".into()] } else { names.to_vec() };
    let n = names.len();
    let mut rows: Vec<MarkerRow> = Vec::new();
    let mut prev: Vec<Option<[f64; 2]>> = vec![None; n];
    let mut frames = folder.frames(calibration)?;
    for frame in frames.by_ref() {
        tick();
        summary.frames += 1;
        let g = Gray::from_frame(&frame);
        let hits = find_markers(seg, &g, 2 * n + 2);
        let got = associate(&prev, &hits[..hits.len().min(n + 2)]);
        for (p, g) in prev.iter_mut().zip(&got) {
            if g.is_some() {
                *p = *g;
            }
        }
        rows.push((frame.index, frame.t_s, got));
    }
    // Names by motion: the marker that leads along the net displacement is the first name.
    let first_full = rows.iter().find(|r| r.2.iter().all(|p| p.is_some()));
    let last_full = rows.iter().rev().find(|r| r.2.iter().all(|p| p.is_some()));
    let mut order: Vec<usize> = (0..n).collect();
    if let (Some(a), Some(b)) = (first_full, last_full) {
        let centre = |r: &Vec<Option<[f64; 2]>>| {
            let m = r.len() as f64;
            [r.iter().map(|p| p.unwrap()[0]).sum::<f64>() / m, r.iter().map(|p| p.unwrap()[1]).sum::<f64>() / m]
        };
        let (ca, cb) = (centre(&a.2), centre(&b.2));
        let d = [cb[0] - ca[0], cb[1] - ca[1]];
        let lead = |i: usize| (a.2[i].unwrap()[0] - ca[0]) * d[0] + (a.2[i].unwrap()[1] - ca[1]) * d[1];
        order.sort_by(|&i, &j| lead(j).total_cmp(&lead(i)));
        summary.head_certain = (d[0] * d[0] + d[1] * d[1]).sqrt() > 2.0;
    }
    let path = out.join("markers.csv");
    let mut tracked = 0;
    let mut gaps = 0;
    write_atomic(&path, |w| {
        let mut w = csv::Writer::from_writer(w);
        w.write_record(["frame", "t_s", "name", "x_px", "y_px", "x_mm", "y_mm", "flags"])?;
        for (index, t, got) in &rows {
            let mut all = true;
            for (slot, &i) in order.iter().enumerate() {
                let (index, t, name) = (index.to_string(), format!("{t:.6}"), names[slot].as_str());
                match got[i] {
                    Some(p) => {
                        let (x, y) = (format!("{:.4}", p[0]), format!("{:.4}", p[1]));
                        let (x_mm, y_mm) = (format!("{:.5}", p[0] * mm_per_px), format!("{:.5}", p[1] * mm_per_px));
                        w.write_record([index.as_str(), &t, name, &x, &y, &x_mm, &y_mm, ""])?
                    }
                    None => {
                        all = false;
                        gaps += 1;
                        w.write_record([index.as_str(), &t, name, "", "", "", "", "missing"])?
                    }
                }
            }
            tracked += all as usize;
        }
        w.flush()
    })?;
    summary.frames_tracked = tracked;
    if gaps > 0 {
        summary.flag_counts.insert("missing-marker".into(), gaps);
    }
    summary.outputs.push(path);
    if tracked * 2 < summary.frames {
        summary.problem = Some(format!(
            "markers: all {n} markers found in only {tracked} of {} frames (threshold {:.1}, contrast {:.1}); check the markers are in \
                view and brighter than the surface",
            summary.frames, seg.threshold, seg.peak
        ));
    } else if let Some((i, still, moving)) = still_marker(&rows) {
        summary.unusable = true;
        let name = &names[order.iter().position(|&o| o == i).unwrap_or(0)];
        summary.problem = Some(format!(
            "markers: `{name}` stood still in {still} of the {moving} frames in which another marker moved: markers on one body travel \
                together, so it is not one of them (a still blob taken for a marker that left the view?); check the body stays in view"
        ));
    }
    Ok(summary)
}

/// One frame of marker positions: frame index, time (s), each marker where found.
type MarkerRow = (usize, f64, Vec<Option<[f64; 2]>>);

/// A marker that stands still while another moves, in over half the frames where one moves
/// (over a pixel since the frame before, the still one under a fifth of that): markers on one
/// body travel together, so such a track is something else — a still blob taken for a marker
/// that left the view. Its index, the frames it stood still and those where one moved.
fn still_marker(rows: &[MarkerRow]) -> Option<(usize, usize, usize)> {
    let n = rows.first()?.2.len();
    let (mut still, mut moving) = (vec![0usize; n], 0usize);
    for w in rows.windows(2) {
        let step: Vec<Option<f64>> = (0..n)
            .map(|i| match (w[0].2[i], w[1].2[i]) {
                (Some(a), Some(b)) => Some((b[0] - a[0]).hypot(b[1] - a[1])),
                _ => None,
            })
            .collect();
        let fastest = step.iter().flatten().cloned().fold(0.0, f64::max);
        if fastest <= 1.0 {
            continue;
        }
        moving += 1;
        for (i, d) in step.iter().enumerate() {
            if d.is_some_and(|d| d < 0.2 * fastest) {
                still[i] += 1;
            }
        }
    }
    let (i, &most) = still.iter().enumerate().max_by_key(|(_, &c)| c)?;
    (n > 1 && moving >= 10 && most * 2 > moving).then_some((i, most, moving))
}

#[cfg(test)]
mod tests {
    use super::still_marker;

    /// Two masts on one body travel together; a still blob beside a moving mast is found, and
    /// so is the marker it stood in for, whichever slot it has.
    #[test]
    fn a_still_blob_is_not_a_marker() {
        let rows = |still_tail: bool| -> Vec<super::MarkerRow> {
            (0..40)
                .map(|k| {
                    let x = 100.0 + 2.0 * k as f64;
                    let sway = 3.0 * (0.3 * k as f64).sin();
                    let tail = if still_tail { [60.0, 40.0] } else { [x - 80.0, 50.0 - sway] };
                    (k, k as f64 * 0.01, vec![Some(tail), Some([x, 50.0 + sway])])
                })
                .collect()
        };
        assert_eq!(still_marker(&rows(false)), None);
        let (i, still, moving) = still_marker(&rows(true)).unwrap();
        assert_eq!((i, still, moving), (0, 39, 39));
        // A body at rest: nothing moves, nothing is judged.
        let rest: Vec<_> = (0..40).map(|k| (k, k as f64, vec![Some([10.0, 10.0]), Some([50.0, 10.0])])).collect();
        assert_eq!(still_marker(&rest), None);
    }
}
