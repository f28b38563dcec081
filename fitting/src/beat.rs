//! Beat steadiness: whether the body beats at one rate over the fitted bout. The joint fit
//! assumes one frequency; a burst that speeds up, slows down or holds the tail to one side (a
//! larva's escape after its C-start) is fitted with a rate that is none of its beats. The beat
//! is read as an observer counts it: the times at which a station near the tail crosses its
//! mean lateral position; a beat's period is the time from one crossing to the next but one (a
//! half-beat alone is not: a body bent a little to one side crosses its mean early one way and
//! late the other, 14 and 22 ms in a larva beating at 26 Hz).

/// The station read, as a fraction of the body from the head: near the tail, where the beat is
/// widest, short of the tip (the tracker's least certain stations).
pub const STATION: f64 = 0.85;

/// The longest period over the shortest above which the beat is not steady.
pub const MAX_PERIOD_RATIO: f64 = 2.0;

/// How far the joint fit's frequency may lie from the crossings' rate (a fraction of it).
pub const MAX_RATE_MISMATCH: f64 = 0.2;

/// The times (s) at which a lateral series `y` at times `t` crosses its mean, each crossing
/// counted only once the series has gone on to a quarter of its RMS beyond the mean (a
/// tracker's jitter about the mean is no beat) and placed where it crossed (linearly between
/// frames). Lost values (NaN) are skipped. (A running mean would follow a tail held to one
/// side and hide the pause it is meant to find.)
pub fn crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let known: Vec<(f64, f64)> = t.iter().zip(y).filter(|(_, v)| v.is_finite()).map(|(&a, &b)| (a, b)).collect();
    if known.len() < 3 {
        return Vec::new();
    }
    let mean = known.iter().map(|p| p.1).sum::<f64>() / known.len() as f64;
    let d: Vec<(f64, f64)> = known.iter().map(|&(ti, yi)| (ti, yi - mean)).collect();
    let rms = (d.iter().map(|p| p.1 * p.1).sum::<f64>() / d.len() as f64).sqrt();
    let h = 0.25 * rms;
    let mut crossings = Vec::new();
    let mut side = if d[0].1.abs() > h { d[0].1.signum() } else { 0.0 };
    let mut last_zero = None;
    for w in d.windows(2) {
        let (a, b) = (w[0].1, w[1].1);
        if a * b < 0.0 || (a != 0.0 && b == 0.0) {
            last_zero = Some(w[0].0 + (w[1].0 - w[0].0) * a / (a - b));
        }
        if b.abs() > h && b.signum() != side {
            if side != 0.0 {
                crossings.extend(last_zero);
            }
            side = b.signum();
        }
    }
    crossings
}

/// Why the beat is not steady, when it is not, from its `crossings` (s) and the joint fit's
/// frequency `f_hz`: periods (crossing to the next but one) whose longest is over
/// [`MAX_PERIOD_RATIO`] times the shortest, or crossings at a rate the fit's frequency misses by
/// over [`MAX_RATE_MISMATCH`] (a fit whose one frequency is none of the beat's).
pub fn unsteady(crossings: &[f64], f_hz: f64) -> Option<String> {
    if crossings.len() < 3 {
        return None;
    }
    let periods: Vec<f64> = crossings.windows(3).map(|w| w[2] - w[0]).collect();
    let ms = |v: &[f64]| v.iter().map(|h| format!("{:.0}", h * 1e3)).collect::<Vec<_>>().join(", ");
    let (lo, hi) = periods.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &h| (lo.min(h), hi.max(h)));
    let rate = (crossings.len() - 1) as f64 / (2.0 * (crossings[crossings.len() - 1] - crossings[0]));
    if hi > MAX_PERIOD_RATIO * lo {
        Some(format!(
            "the beat is not steady: periods of {} ms at {:.0} % of the body (the longest over {MAX_PERIOD_RATIO} times the shortest)",
            ms(&periods),
            STATION * 100.0
        ))
    } else if (f_hz / rate - 1.0).abs() > MAX_RATE_MISMATCH {
        let half: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
        Some(format!(
            "the beat is not steady: the fit's {f_hz:.1} Hz is not the beat's {rate:.1} Hz (half-beats of {} ms at {:.0} % of the body)",
            ms(&half),
            STATION * 100.0
        ))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A steady beat sampled at 4 frames a cycle, at any phase and bent to one side, is steady
    /// at its own rate and not at three quarters of it.
    #[test]
    fn a_steady_beat_is_steady_at_four_frames_a_cycle() {
        for k in 0..20 {
            let phase = k as f64 * 0.31;
            let t: Vec<f64> = (0..24).map(|i| i as f64 * 0.25).collect();
            let y: Vec<f64> = t.iter().map(|t| (TAU * t + phase).sin() + 0.3).collect();
            let c = crossings(&t, &y);
            assert!(c.len() >= 9, "{c:?}");
            assert!(unsteady(&c, 1.0).is_none(), "phase {phase}: {c:?}");
            assert!(unsteady(&c, 0.75).is_some(), "a fit at 0.75 of the beat's rate");
        }
    }

    /// Two beats of 20 ms then one of 50 ms (the tail held): the periods differ 2.5-fold. The
    /// escape's burst after its C-start, one beat of half-beats of 11 and 11 ms, is not the
    /// 34 Hz the joint fit reads it as.
    #[test]
    fn a_slowing_beat_and_a_burst_fitted_at_the_wrong_rate_are_not_steady() {
        let t: Vec<f64> = (0..101).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&t| if t < 0.04 { (TAU * t / 0.02).sin() } else { (TAU * (t - 0.04) / 0.05).sin() }).collect();
        let why = unsteady(&crossings(&t, &y), 25.0).expect("the slowing beat is not steady");
        assert!(why.contains("periods of"), "{why}");
        let t: Vec<f64> = (0..30).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&t| (TAU * (t - 0.004) / 0.022).sin()).collect();
        let why = unsteady(&crossings(&t, &y), 34.3).expect("a fit at 34 Hz of a 45 Hz beat");
        assert!(why.contains("is not the beat's"), "{why}");
        assert!(unsteady(&crossings(&t, &y), 45.0).is_none());
    }
}
