//! Mid-lines against a rendered run's truth (`truth.json`): the distance from each tracked
//! station to the true centre line, per frame, and head order.

use sandswim_core::polyline::distance_to_polyline;

/// Per usable frame of `midlines.csv`: RMS distance (px) of its stations to the true centre
/// line, relative length error, and whether its head was swapped (the reversed line matches
/// the true stations better).
pub struct FrameError {
    pub frame: usize,
    pub rms_px: f64,
    pub length_error: f64,
    pub swapped: bool,
    /// The whole body is in view in the truth (the renderer's frame and field).
    pub in_view: bool,
}

pub fn frame_errors(truth_json: &std::path::Path, midlines_csv: &std::path::Path) -> Result<Vec<FrameError>, crate::TrackError> {
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(truth_json).map_err(|e| crate::TrackError::io(truth_json, e))?)
        .map_err(|e| crate::TrackError::table(truth_json, e))?;
    let m = &truth["midlines"];
    let col =
        |k: &str| -> Vec<f64> { m[k].as_array().map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect()).unwrap_or_default() };
    let (tf, tx, ty, tq) = (col("frame"), col("x_px"), col("y_px"), col("quality"));
    let mut truth_by_frame: std::collections::BTreeMap<usize, Vec<(f64, f64)>> = Default::default();
    let mut whole: std::collections::BTreeMap<usize, bool> = Default::default();
    for i in 0..tf.len() {
        truth_by_frame.entry(tf[i] as usize).or_default().push((tx[i], ty[i]));
        *whole.entry(tf[i] as usize).or_insert(true) &= tq.get(i).is_none_or(|&q| q >= 1.0);
    }
    let mut rdr = csv::Reader::from_path(midlines_csv).map_err(|e| crate::TrackError::table(midlines_csv, e))?;
    let mut rows: std::collections::BTreeMap<usize, Vec<(f64, f64)>> = Default::default();
    for rec in rdr.records() {
        let r = rec.map_err(|e| crate::TrackError::table(midlines_csv, e))?;
        let flags = sandswim_core::Flags::parse(&r[9]);
        if !flags.usable() {
            continue;
        }
        let (f, x, y) =
            (r[0].parse::<usize>().unwrap_or(0), r[4].parse::<f64>().unwrap_or(f64::NAN), r[5].parse::<f64>().unwrap_or(f64::NAN));
        rows.entry(f).or_default().push((x, y));
    }
    let line = |p: &[(f64, f64)]| p.windows(2).map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt()).sum::<f64>();
    Ok(rows
        .iter()
        .filter_map(|(f, pts)| {
            let t = truth_by_frame.get(f)?;
            let d = |a: &[(f64, f64)]| a.iter().zip(t).map(|(p, q)| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sum::<f64>();
            let rev: Vec<(f64, f64)> = pts.iter().rev().cloned().collect();
            let true_line: Vec<[f64; 2]> = t.iter().map(|q| [q.0, q.1]).collect();
            Some(FrameError {
                frame: *f,
                rms_px: (pts.iter().map(|p| distance_to_polyline([p.0, p.1], &true_line).powi(2)).sum::<f64>() / pts.len() as f64).sqrt(),
                length_error: line(pts) / line(t) - 1.0,
                swapped: d(&rev) < d(pts),
                in_view: whole.get(f).copied().unwrap_or(true),
            })
        })
        .collect())
}

/// Median RMS (px), frames usable, frames swapped.
pub fn compare_with_truth(truth_json: &std::path::Path, midlines_csv: &std::path::Path) -> Result<(f64, usize, usize), crate::TrackError> {
    let e = frame_errors(truth_json, midlines_csv)?;
    let mut rms: Vec<f64> = e.iter().map(|f| f.rms_px).collect();
    rms.sort_by(|a, b| a.total_cmp(b));
    let median = rms.get(rms.len() / 2).copied().unwrap_or(f64::INFINITY);
    Ok((median, e.len(), e.iter().filter(|f| f.swapped).count()))
}
