//! A side view's mid-line, column by column. Seen side-on, a body swimming in the horizontal
//! plane is a band of its height along the travel axis; a skeleton of that band wanders by a
//! few pixels and hooks at its ends, which is the whole of a depth or a pitch. Here each
//! tracked station keeps its position along the image's x and takes, for its row, the centroid
//! of the body's contrast against the bed in its column (and the column either side): the
//! body's vertical profile is symmetric about its mid-line, so the centroid is the mid-line's
//! row to a fraction of a pixel. Near the body's ends a column through an inclined body
//! crosses the end's cap, not the mid-line: `fitting::side_view` reads angles away from them.
//!
//! The contrast is the frame minus the bed (the temporal median of frames sampled across the
//! run), in the sign the body shows, less one noise standard deviation, and nothing below zero;
//! the centroid is taken within [`WINDOW`] half-heights of the current row and re-centred until
//! it moves less than a hundredth of a pixel. The half-height comes from the run itself: the
//! half width at half maximum of the mean vertical contrast profile across its stations.

use crate::gray::Gray;
use crate::threshold::robust_sigma;

/// The centroid's window, in half-heights either side.
pub const WINDOW: f64 = 1.5;

/// What the refinement needs of a run: the bed, the body's sign and half-height, the noise.
#[derive(Clone, Debug)]
pub struct SideProfile {
    pub bed: Gray,
    /// +1: the body is lighter than the bed; −1 darker.
    pub sign: f32,
    /// The body's half-height in the image (px).
    pub half_height_px: f64,
    /// Standard deviation of frame − bed where there is no body (grey levels).
    pub noise: f32,
    /// The mean contrast at the run's stations (grey levels, in the body's sign).
    pub peak: f64,
}

/// Rows either side of a station the run's mean profile spans (px).
const PROFILE_REACH: usize = 40;

impl SideProfile {
    /// The run's profile from sampled frames (`Gray`, the same size) and each one's tracked
    /// stations (image px), or None when the samples show no body.
    pub fn of(samples: &[(Gray, Vec<[f64; 2]>)], bed: Gray) -> Option<SideProfile> {
        let mut diffs: Vec<f32> = Vec::new();
        let mut profile = vec![0f64; 2 * PROFILE_REACH + 1];
        let mut count = 0usize;
        for (g, stations) in samples {
            if g.w != bed.w || g.h != bed.h {
                continue;
            }
            diffs.extend(g.data.iter().zip(&bed.data).step_by(7).map(|(a, b)| a - b));
            // Interior stations: an end's column crosses the body's tip.
            let n = stations.len();
            for p in stations.iter().skip(n / 5).take(n.saturating_sub(2 * (n / 5))) {
                let (x, y) = (p[0].round() as i64, p[1].round() as i64);
                if x < 0 || x >= g.w as i64 || y < PROFILE_REACH as i64 || y + PROFILE_REACH as i64 >= g.h as i64 {
                    continue;
                }
                for (k, v) in profile.iter_mut().enumerate() {
                    let i = (y as usize + k - PROFILE_REACH) * g.w + x as usize;
                    *v += f64::from(g.data[i] - bed.data[i]);
                }
                count += 1;
            }
        }
        if count == 0 {
            return None;
        }
        let noise = robust_sigma(&mut diffs);
        profile.iter_mut().for_each(|v| *v /= count as f64);
        let centre = profile[PROFILE_REACH];
        let sign = if centre >= 0.0 { 1.0 } else { -1.0 };
        let peak = sign as f64 * centre;
        if peak <= 0.0 {
            return None;
        }
        // Half maximum either side of the centre, interpolated between rows.
        let edge = |dir: i64| -> Option<f64> {
            let at = |k: i64| sign as f64 * profile[(PROFILE_REACH as i64 + dir * k) as usize];
            (1..=PROFILE_REACH as i64).find(|&k| at(k) < peak / 2.0).map(|k| {
                let (a, b) = (at(k - 1), at(k));
                (k - 1) as f64 + (a - peak / 2.0) / (a - b)
            })
        };
        let half_height_px = (edge(1)? + edge(-1)?) / 2.0;
        Some(SideProfile { bed, sign, half_height_px, noise, peak })
    }

    /// The stations of one frame with each row moved to its column's contrast centroid; a
    /// station whose column shows no body is left out (a skeleton runs on past the body's tips,
    /// or along the bright edge of the surface). `surface(x)` is the bed's surface row
    /// at column x: where the centroid's window reaches above it, the body's top may be in the
    /// air (unseen in an x-ray), and the row is read from the body's lower edge instead — the
    /// row below the centroid where the contrast falls to half its peak, less the run's half
    /// width at half maximum.
    pub fn refine(&self, frame: &Gray, stations: &[[f64; 2]], surface: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
        stations
            .iter()
            .filter_map(|&p| {
                let row = self.column_centroid(frame, p[0], p[1]).map(|c| {
                    if c - WINDOW * self.half_height_px > surface(p[0]) {
                        c
                    } else {
                        self.lower_edge(frame, p[0], c).map_or(c, |e| e - self.half_height_px)
                    }
                });
                row.map(|r| [p[0], r])
            })
            .collect()
    }

    /// The contrast at row y of the three columns about xc, less the noise, not below zero.
    fn contrast(&self, frame: &Gray, xc: i64, y: i64) -> f64 {
        let w = frame.w as i64;
        ((xc - 1).max(0)..=(xc + 1).min(w - 1))
            .map(|xx| {
                let i = (y * w + xx) as usize;
                f64::from(self.sign * (frame.data[i] - self.bed.data[i]) - self.noise).max(0.0)
            })
            .sum()
    }

    /// The row below `from` where the column's contrast falls to half its peak between `from`
    /// and there, interpolated.
    fn lower_edge(&self, frame: &Gray, x: f64, from: f64) -> Option<f64> {
        let xc = x.round() as i64;
        let reach = (2.0 * WINDOW * self.half_height_px).ceil() as i64;
        let start = from.round() as i64;
        let rows: Vec<(i64, f64)> = (start..(start + reach).min(frame.h as i64)).map(|y| (y, self.contrast(frame, xc, y))).collect();
        let peak = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
        let peak_at = rows.iter().position(|r| r.1 == peak)?;
        let k = rows[peak_at..].iter().position(|r| r.1 < peak / 2.0)? + peak_at;
        let (a, b) = (rows[k - 1], rows[k]);
        Some(a.0 as f64 + (a.1 - peak / 2.0) / (a.1 - b.1))
    }

    /// The contrast centroid's row in the column about x within [`WINDOW`] half-heights of the
    /// current row, re-centred until it settles; None where the column shows less than a few
    /// pixels' worth of contrast.
    fn column_centroid(&self, frame: &Gray, x: f64, y: f64) -> Option<f64> {
        let xc = x.round() as i64;
        let h = frame.h as i64;
        let reach = WINDOW * self.half_height_px;
        let mut row = y;
        for _ in 0..8 {
            let (lo, hi) = (((row - reach).ceil() as i64).max(0), ((row + reach).floor() as i64).min(h - 1));
            let (mut sum, mut moment) = (0f64, 0f64);
            for yy in lo..=hi {
                let c = self.contrast(frame, xc, yy);
                sum += c;
                moment += c * yy as f64;
            }
            // Less than a quarter of the body's typical contrast across: no body in this column.
            if sum <= 0.25 * self.peak * 3.0 * self.half_height_px || sum <= 3.0 * f64::from(self.noise.max(1.0)) {
                return None;
            }
            let next = moment / sum;
            // A centroid that walks off its window is noise, not the body.
            if (next - y).abs() > reach {
                return None;
            }
            let moved = (next - row).abs();
            row = next;
            if moved < 0.01 {
                break;
            }
        }
        Some(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A band 8 px in half-height with an elliptical profile along `centre(x)`, light on a bed
    /// of 100 with deterministic noise.
    fn band(centre: impl Fn(f64) -> f64, seed: u64) -> Gray {
        let (w, h) = (200usize, 120usize);
        let mut g = Gray::new(w, h);
        let mut s = seed;
        for y in 0..h {
            for x in 0..w {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let noise = ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 8.0;
                let u = (y as f64 - centre(x as f64)) / 8.0;
                let body = if (40..160).contains(&x) && u.abs() < 1.0 { 30.0 * (1.0 - u * u).sqrt() } else { 0.0 };
                g.data[y * w + x] = (100.0 + body + noise) as f32;
            }
        }
        g
    }

    #[test]
    fn rows_move_to_the_bands_centre_line() {
        let line = |x: f64| 60.3 + 0.1 * (x - 100.0);
        let bed = Gray { w: 200, h: 120, data: vec![100.0; 200 * 120] };
        let frames: Vec<Gray> = (0..3).map(|k| band(line, k + 1)).collect();
        // The skeleton's guess: 2.5 px off and wandering.
        let guess: Vec<[f64; 2]> = (0..11).map(|k| 50.0 + 10.0 * k as f64).map(|x| [x, line(x) + 2.5 * (x / 17.0).sin()]).collect();
        let samples: Vec<(Gray, Vec<[f64; 2]>)> = frames.iter().map(|f| (f.clone(), guess.clone())).collect();
        let profile = SideProfile::of(&samples, bed).unwrap();
        assert_eq!(profile.sign, 1.0);
        // The ellipse's half maximum lies at √0.75 of its half-height of 8 px.
        assert!((profile.half_height_px - 8.0 * 0.75f64.sqrt()).abs() < 1.0, "{}", profile.half_height_px);
        let refined = profile.refine(&frames[0], &guess, |_| 0.0);
        for p in &refined {
            assert!((p[1] - line(p[0])).abs() < 0.3, "{p:?} against {}", line(p[0]));
        }
        // The band's top cut off by a surface at row 57 (its part above unseen, as in the air
        // of an x-ray): the centroid of what is left lies low, the lower edge does not.
        let cut =
            |g: &Gray| Gray { data: g.data.iter().enumerate().map(|(i, &v)| if i / 200 < 57 { 100.0 } else { v }).collect(), ..g.clone() };
        let at = [[100.0, line(100.0)]];
        let seen = cut(&frames[0]);
        let centroid_only = profile.refine(&seen, &at, |_| 0.0);
        let near_surface = profile.refine(&seen, &at, |_| 57.0);
        assert!(centroid_only[0][1] - line(100.0) > 1.0, "{centroid_only:?}");
        assert!((near_surface[0][1] - line(100.0)).abs() < 0.7, "{near_surface:?} against {}", line(100.0));
        // No band in the column: the station is left out.
        assert!(profile.refine(&frames[0], &[[10.0, 33.0]], |_| 0.0).is_empty());
    }
}
