//! The dominant frequency of a body's lateral motion, from a periodogram of its stations'
//! lateral positions: a start for the joint wave fit where the per-frame phases mislead it
//! (a larva's tail beat sampled at four frames a cycle, a beat whose amplitude grows tenfold
//! from head to tail).

/// The frequency (Hz) with the most power summed over `series` (one lateral-position series per
/// station, all at times `t`, each its mean taken out), between `f_min` and `f_max`: scanned on
/// a grid an eighth of 1/span apart, refined by a parabola through the peak and its neighbours.
pub fn dominant_frequency(t: &[f64], series: &[Vec<f64>], f_min: f64, f_max: f64) -> Option<f64> {
    let n = t.len();
    if n < 4 || series.is_empty() || !(f_max > f_min) {
        return None;
    }
    let span = t[n - 1] - t[0];
    if span <= 0.0 {
        return None;
    }
    let centred: Vec<Vec<f64>> = series
        .iter()
        .map(|y| {
            let m = y.iter().sum::<f64>() / y.len() as f64;
            y.iter().map(|v| v - m).collect()
        })
        .collect();
    // The sines and cosines at each frequency are the same for every station: taken once.
    let mut wave: Vec<(f64, f64)> = Vec::with_capacity(n);
    let mut power = |f: f64| -> f64 {
        let w = std::f64::consts::TAU * f;
        wave.clear();
        wave.extend(t.iter().map(|ti| (w * ti).sin_cos()));
        centred
            .iter()
            .map(|y| {
                let (mut re, mut im) = (0.0, 0.0);
                for ((s, c), yi) in wave.iter().zip(y) {
                    re += yi * c;
                    im += yi * s;
                }
                re * re + im * im
            })
            .sum()
    };
    let df = 1.0 / (8.0 * span);
    let grid: Vec<f64> = (0..).map(|i| f_min + i as f64 * df).take_while(|&f| f <= f_max).collect();
    let p: Vec<f64> = grid.iter().map(|&f| power(f)).collect();
    let (i, _) = p.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    if i == 0 || i + 1 == p.len() {
        return Some(grid[i]);
    }
    let (a, b, c) = (p[i - 1], p[i], p[i + 1]);
    let den = a - 2.0 * b + c;
    let shift = if den.abs() > 0.0 { (0.5 * (a - c) / den).clamp(-0.5, 0.5) } else { 0.0 };
    Some(grid[i] + shift * df)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 24.6 Hz beat at 100 frames/s (four frames a cycle), its amplitude growing along the body.
    #[test]
    fn finds_a_beat_sampled_near_nyquist() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 / 100.0).collect();
        let series: Vec<Vec<f64>> = (1..6)
            .map(|s| t.iter().map(|&ti| (s * s) as f64 * (std::f64::consts::TAU * 24.6 * ti - 0.5 * s as f64).sin()).collect())
            .collect();
        let f = dominant_frequency(&t, &series, 2.0, 49.0).unwrap();
        assert!((f - 24.6).abs() < 0.25, "{f}");
    }
}
