//! Head and tail, frame by frame: the taper cue (the sandfish's snout tapers over 1/6 of its
//! length, its tail over 2/5, so near the head end the body is fuller; a larva's eyes and swim
//! bladder are its fullest part) and continuity (each line
//! turned to match the last). The run's verdict from these and its other cues is
//! [`crate::head_identity`]'s.

use crate::midline::Midline;
use crate::segmentation::Segmentation;

/// Brightness mass across the body at a station: ∝ width × thickness there.
fn cross_mass(seg: &Segmentation, line: &Midline, i: usize, reach: f64) -> f64 {
    let p = &line.points;
    let (a, b) = (p[i.saturating_sub(1)], p[(i + 1).min(p.len() - 1)]);
    let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
    let l = (tx * tx + ty * ty).sqrt().max(1e-9);
    let n = [-ty / l, tx / l];
    let mut s = -reach;
    let mut m = 0.0;
    while s <= reach {
        m += seg.diff_at(p[i][0] + s * n[0], p[i][1] + s * n[1]).max(0.0);
        s += 0.5;
    }
    m
}

/// Taper cue in [−1, 1]: positive when `line.points[0]` looks like the head.
pub fn taper_score(seg: &Segmentation, line: &Midline) -> f64 {
    let k = line.points.len();
    let reach = 1.6 * crate::midline::half_width(seg, line.length()) + 1.5;
    // Over the fifth of the body that starts a twentieth in from each end: one station would
    // land on a larva's light neck between its eyes and its swim bladder in some frames and on
    // the bladder in others.
    let (i0, i1) = ((k as f64 * 0.05).round() as usize, (k as f64 * 0.25).round() as usize);
    let a: f64 = (i0..=i1).map(|i| cross_mass(seg, line, i, reach)).sum();
    let b: f64 = (i0..=i1).map(|i| cross_mass(seg, line, k - 1 - i, reach)).sum();
    if a + b <= 0.0 {
        0.0
    } else {
        (a - b) / (a + b)
    }
}

/// Turns `line` to match `prev` (the end nearer the previous head first).
pub fn align(line: Midline, prev: &Midline) -> Midline {
    let d = |l: &Midline| l.points.iter().zip(&prev.points).map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sum::<f64>();
    let r = line.reversed();
    if d(&r) < d(&line) {
        r
    } else {
        line
    }
}
