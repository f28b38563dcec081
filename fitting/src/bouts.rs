//! Bouts: the stretches of a run in which the body undulates, between rests. Real animals beat
//! in bouts (a larva's tail beats for a few cycles and stops; a sandfish rests before it dives),
//! and a traveling wave fitted across the rests fits nothing. A frame's activity is how fast its
//! line moves sideways: each station's distance from the frame before's line (motion along the
//! line — a tracker's tips coming and going, a body sliding along its own track — does not
//! count), its 75th percentile over the stations (a wave moves most of the body; a flicker of
//! the tracked tip moves a few stations), so a resting body, straight or bent, holds still. A
//! frame is active when its activity is over 40 % of the run's 90th percentile; a bout is a run
//! of active frames, joined across stiller stretches shorter than a beat (the lateral motion's
//! dominant period: a body that undulates passes through stiller phases, and duplicated frames
//! hold still).

use sandswim_core::polyline::distance_to_polyline;

/// Each frame's activity: the 75th percentile over its stations of their distance from the
/// previous frame's line, per second (the stations in fixed axes). The first frame takes the
/// second's. A station lost (NaN) in either frame is left out, and the previous line is not
/// drawn across its lost stations: a chord across a bent body's missing point lies far off the
/// body and would read as motion.
pub fn activity(stations: &[&[[f64; 2]]], t: &[f64]) -> Vec<f64> {
    let n = stations.len();
    let found = crate::midline_series::is_found;
    let mut out: Vec<f64> = (1..n)
        .map(|i| {
            let (a, b) = (stations[i - 1], stations[i]);
            let dt = (t[i] - t[i - 1]).abs().max(1e-12);
            // The previous line in pieces of consecutive found stations.
            // (A lone station is no line: it would count motion along the body.)
            let pieces: Vec<&[[f64; 2]]> = a.split(|q| !found(q)).filter(|p| p.len() >= 2).collect();
            let mut d: Vec<f64> = b
                .iter()
                .zip(a.iter().chain(std::iter::repeat(&[f64::NAN, f64::NAN])))
                .filter(|(q, before)| found(q) && (a.len() != b.len() || found(before)))
                .map(|(q, _)| pieces.iter().map(|p| distance_to_polyline(*q, p)).fold(f64::INFINITY, f64::min))
                .filter(|d| d.is_finite())
                .collect();
            d.sort_by(f64::total_cmp);
            d.get((d.len().saturating_sub(1) as f64 * 0.75).round() as usize).copied().unwrap_or(0.0) / dt
        })
        .collect();
    if let Some(&first) = out.first() {
        out.insert(0, first);
    } else if n == 1 {
        out.push(0.0);
    }
    out
}

/// Index ranges `[start, end)` of the bouts in frames of `activity` (in time order): runs of
/// frames over the bar, joined across stiller stretches shorter than a beat (`reach` frames
/// either side: half a beat).
pub fn bouts(activity: &[f64], reach: usize) -> Vec<(usize, usize)> {
    let n = activity.len();
    if n == 0 {
        return Vec::new();
    }
    let mut sorted = activity.to_vec();
    sorted.sort_by(f64::total_cmp);
    let p90 = sorted[((n - 1) as f64 * 0.9).round() as usize];
    let bar = 0.4 * p90;
    let join = 2 * reach.max(1) + 1;
    let mut out: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if activity[i] <= bar {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && activity[i] > bar {
            i += 1;
        }
        match out.last_mut() {
            Some(last) if start - last.1 < join => last.1 = i,
            _ => out.push((start, i)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body at rest (bent or straight) has no activity; a wave passing along it has.
    #[test]
    fn a_resting_body_is_still_and_a_wave_is_not() {
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.01).collect();
        // Bent, its tail tip coming and going along it (every station shifts along the line).
        let bent: Vec<Vec<[f64; 2]>> = (0..20)
            .map(|k| {
                (0..30)
                    .map(|s| {
                        let x = s as f64 * (1.0 + 0.02 * (k % 3) as f64);
                        [x, 0.01 * x * x]
                    })
                    .collect()
            })
            .collect();
        let wave: Vec<Vec<[f64; 2]>> =
            (0..20).map(|k| (0..30).map(|s| [s as f64, 3.0 * (0.2 * s as f64 - 0.5 * k as f64).sin()]).collect()).collect();
        let view = |v: &[Vec<[f64; 2]>]| -> Vec<f64> { activity(&v.iter().map(|f| f.as_slice()).collect::<Vec<_>>(), &t) };
        assert!(view(&bent).iter().all(|&a| a < 0.5), "{:?}", view(&bent));
        assert!(view(&wave).iter().all(|&a| a > 50.0), "{:?}", view(&wave));
    }

    /// Beats at 0–30, a rest, beats at 60–130: two bouts; a steady swimmer is one bout.
    #[test]
    fn bouts_are_found_between_rests() {
        let beat = |i: usize| if (0..30).contains(&i) || (60..130).contains(&i) { 5.0 * (0.8 * i as f64).sin().abs() + 0.3 } else { 0.2 };
        let b: Vec<f64> = (0..150).map(beat).collect();
        let found = bouts(&b, 2);
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(found[0].0 <= 2 && (28..=33).contains(&found[0].1), "{found:?}");
        assert!((57..=62).contains(&found[1].0) && (128..=133).contains(&found[1].1), "{found:?}");
        let steady: Vec<f64> = (0..150).map(|i| 4.0 + (0.5 * i as f64).sin()).collect();
        assert_eq!(bouts(&steady, 2), vec![(0, 150)]);
    }
}
