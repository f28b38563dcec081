//! Bouts: the stretches of a run in which the body undulates, between rests. Real animals beat
//! in bouts (a larva's tail beats for a few cycles and stops; a sandfish rests before it dives),
//! and a traveling wave fitted across the rests fits nothing. A frame is active when its bend
//! (the stations' RMS distance from the line's own principal axis) is over 40 % of the run's
//! 90th percentile, taking the largest bend within two frames either side (a bend passes through
//! a straighter shape twice a cycle); a bout is a run of active frames, rests shorter than three
//! frames bridged.

/// The RMS distance (same units) of `points` from their principal axis: 0 for a straight body.
pub fn bend(points: &[[f64; 2]]) -> f64 {
    let n = points.len().max(1) as f64;
    let (mx, my) = (points.iter().map(|p| p[0]).sum::<f64>() / n, points.iter().map(|p| p[1]).sum::<f64>() / n);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    // The smaller eigenvalue of the scatter is the variance across the principal axis.
    let (a, d, b) = (sxx / n, syy / n, sxy / n);
    let minor = 0.5 * (a + d) - (0.25 * (a - d).powi(2) + b * b).sqrt();
    minor.max(0.0).sqrt()
}

/// Index ranges `[start, end)` of the bouts in frames of bend `bends` (in time order).
pub fn bouts(bends: &[f64]) -> Vec<(usize, usize)> {
    let n = bends.len();
    if n == 0 {
        return Vec::new();
    }
    let mut sorted = bends.to_vec();
    sorted.sort_by(f64::total_cmp);
    let p90 = sorted[((n - 1) as f64 * 0.9).round() as usize];
    let bar = 0.4 * p90;
    let active: Vec<bool> = (0..n).map(|i| bends[i.saturating_sub(2)..(i + 3).min(n)].iter().cloned().fold(0.0, f64::max) > bar).collect();
    let mut out: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if !active[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && active[i] {
            i += 1;
        }
        match out.last_mut() {
            Some(last) if start - last.1 < 3 => last.1 = i,
            _ => out.push((start, i)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_line_has_no_bend_and_an_arc_has_some() {
        let straight: Vec<[f64; 2]> = (0..20).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert!(bend(&straight) < 1e-9);
        let wave: Vec<[f64; 2]> = (0..40).map(|i| [i as f64, 3.0 * (i as f64 * 0.157).sin()]).collect();
        // One period: the principal axis tilts to take up part of the sine (2.1 px RMS about x).
        assert!(bend(&wave) > 1.0, "{}", bend(&wave));
    }

    /// Beats at 0–30, a rest, beats at 60–130: two bouts; a steady swimmer is one bout.
    #[test]
    fn bouts_are_found_between_rests() {
        let beat = |i: usize| if (0..30).contains(&i) || (60..130).contains(&i) { 5.0 * (0.8 * i as f64).sin().abs() + 0.3 } else { 0.2 };
        let b: Vec<f64> = (0..150).map(beat).collect();
        let found = bouts(&b);
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(found[0].0 == 0 && (28..=33).contains(&found[0].1), "{found:?}");
        assert!((57..=60).contains(&found[1].0) && (128..=133).contains(&found[1].1), "{found:?}");
        let steady: Vec<f64> = (0..150).map(|i| 4.0 + (0.5 * i as f64).sin()).collect();
        assert_eq!(bouts(&steady), vec![(0, 150)]);
    }
}
