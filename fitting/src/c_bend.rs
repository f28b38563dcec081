//! C-bends: frames in which the body curls round on itself, as in a fish's C-start (an escape:
//! the body bends into a C within a few milliseconds, then springs back into a burst of
//! swimming). A traveling wave y = A sin(kx − ωt) is a graph over its axis: its tangent stays
//! within ±atan(2πA/λ) of the axis (±72° at A/λ = 0.5), so between any two points the line turns
//! by less than 180°, however steep the wave. A larva's C-start curls its body through 200–250°.
//! Frames that turn by more are not a steady wave: the fit flags them and splits its bouts there.

/// Over this many degrees of turning between a tenth and nine tenths of its length, a line is no
/// traveling wave's (see the module's text).
pub const C_BEND_DEG: f64 = 180.0;

/// How far the line's direction turns (degrees, signed) between a tenth and nine tenths of its
/// stations, unwrapped along it (a body curled past a half-turn reads over 180°). The direction
/// at each station is the chord over the next eighth of the stations: a tracked tip that hooks
/// (into one of a larva's eyes) or wanders turns the short chords at the ends, not these.
pub fn bend_deg(line: &[[f64; 2]]) -> f64 {
    let n = line.len();
    if n < 8 {
        return 0.0;
    }
    let step = n / 8;
    let (from, to) = ((n as f64 * 0.1).round() as usize, ((n as f64 * 0.9).round() as usize).min(n - 1 - step));
    let angle = |i: usize| (line[i + step][1] - line[i][1]).atan2(line[i + step][0] - line[i][0]);
    let mut total = 0.0;
    let mut last = angle(from);
    for i in from + 1..=to {
        let a = angle(i);
        let mut d = a - last;
        while d > std::f64::consts::PI {
            d -= std::f64::consts::TAU;
        }
        while d < -std::f64::consts::PI {
            d += std::f64::consts::TAU;
        }
        total += d;
        last = a;
    }
    total.to_degrees()
}

/// Splits each bout `[start, end)` (indices into frames at times `t`) where a C-bend lies
/// within it: at each C-bend time, the frames before it and those after it become two bouts.
pub fn split_bouts(bouts: &[(usize, usize)], t: &[f64], c_bend_times: &[f64]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for &(a, b) in bouts {
        let mut start = a;
        for i in a..b {
            // Frame i is a C-bend's, or the first after one that fell between it and the last.
            let bent = c_bend_times.iter().any(|&c| (c - t[i]).abs() < 1e-9 || (i > a && c > t[i - 1] && c < t[i]));
            if bent {
                if i > start {
                    out.push((start, i));
                }
                start = if c_bend_times.iter().any(|&c| (c - t[i]).abs() < 1e-9) { i + 1 } else { i };
            }
        }
        if b > start {
            out.push((start, b));
        }
    }
    out
}

/// Runs of consecutive flagged frames, as `(first, last)` indices.
pub fn spans(flagged: &[bool]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < flagged.len() {
        if flagged[i] {
            let start = i;
            while i + 1 < flagged.len() && flagged[i + 1] {
                i += 1;
            }
            out.push((start, i));
        }
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A traveling wave at A/λ = 0.5 (half a wavelength to one and a half on the body, every
    /// phase) turns its line by under the bar; an arc bent through 260° (a C-start's curl) reads
    /// 260° × 31/40 (from the chord at stations 4–9 to that at 35–40); a straight line 0.
    #[test]
    fn a_wave_is_not_a_c_bend_and_a_curl_is() {
        let worst = [0.5, 1.0, 1.5]
            .iter()
            .flat_map(|&waves| {
                (0..24).map(move |p| {
                    let phase = p as f64 * std::f64::consts::TAU / 24.0;
                    let line: Vec<[f64; 2]> = (0..41)
                        .map(|i| {
                            let x = i as f64 * waves / 40.0;
                            [x, 0.5 * (std::f64::consts::TAU * x + phase).sin()]
                        })
                        .collect();
                    bend_deg(&line).abs()
                })
            })
            .fold(0.0, f64::max);
        assert!(worst < C_BEND_DEG - 20.0, "a wave turns its line {worst:.0}°");
        let arc: Vec<[f64; 2]> = (0..41)
            .map(|i| {
                let a = (260.0f64 * i as f64 / 40.0).to_radians();
                [a.sin(), 1.0 - a.cos()]
            })
            .collect();
        let bend = bend_deg(&arc);
        assert!((bend - 201.5).abs() < 1.0, "{bend}");
        let flipped: Vec<[f64; 2]> = arc.iter().map(|p| [p[0], -p[1]]).collect();
        assert!((bend_deg(&flipped) + 201.5).abs() < 1.0);
        let straight: Vec<[f64; 2]> = (0..41).map(|i| [i as f64, 0.0]).collect();
        assert!(bend_deg(&straight).abs() < 1e-9);
    }

    /// A bout of ten frames with a C-bend at frame 4 (and one between frames 7 and 8, in a frame
    /// that could not be fitted) splits into three.
    #[test]
    fn bouts_split_at_c_bends() {
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        assert_eq!(split_bouts(&[(0, 10)], &t, &[4.0, 7.5]), vec![(0, 4), (5, 8), (8, 10)]);
        assert_eq!(split_bouts(&[(0, 10)], &t, &[]), vec![(0, 10)]);
        assert_eq!(spans(&[false, true, true, false, true]), vec![(1, 2), (4, 4)]);
    }
}
