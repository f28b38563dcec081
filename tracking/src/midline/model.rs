//! Model mid-line: a smooth centre line fitted to the grey levels. Seeded by the previous
//! frame's line (or the skeleton's), each station moves along its normal to the centroid of the
//! body's brightness profile across it — which is symmetric about the centre line — within a
//! window that recentres as it goes; the line is then smoothed, its tips found along its axis,
//! and it is resampled uniform in arc length. No threshold enters the fit, so noise averages out
//! over the whole cross-section instead of moving an edge.

use super::{half_width, refine_tips, resample, taubin, Midline, MidlineExtractor, Skeleton};
use crate::segmentation::Segmentation;

#[derive(Default)]
pub struct Model {
    seed: Skeleton,
}

impl Default for Skeleton {
    fn default() -> Self {
        Skeleton
    }
}

impl MidlineExtractor for Model {
    fn extract(&mut self, seg: &Segmentation, threshold: f32, prev: Option<&Midline>, k: usize) -> Option<Midline> {
        let seed = match prev {
            Some(p) => p.points.clone(),
            None => self.seed.extract(seg, threshold, None, k)?.points,
        };
        let mut pts = resample(&seed, k);
        let hw = half_width(seg, super::polyline_length(&pts));
        let reach = 1.6 * hw + 1.0;
        let mut residual = 0.0;
        for _ in 0..3 {
            let moved;
            (moved, residual) = centre_pass(seg, &pts, reach, &[-2.0, 0.0, 2.0]);
            let line = taubin(&moved[1..k - 1], 2);
            pts = resample(&refine_tips(seg, &line, hw), k);
        }
        // The tip search leaves the last half-width at each end straight along the body's end
        // direction; one more pass moves those stations onto the centre too (the tips stay).
        // Five profiles instead of three: the tail is thin there and its profiles noisy.
        let (moved, _) = centre_pass(seg, &pts, reach, &[-4.0, -2.0, 0.0, 2.0, 4.0]);
        let mut line = taubin(&moved[1..k - 1], 2);
        line.insert(0, pts[0]);
        line.push(pts[k - 1]);
        pts = resample(&line, k);
        let rms = (residual / (k - 2) as f64).sqrt();
        Some(Midline { points: pts, quality: (1.0 / (1.0 + rms)).clamp(0.0, 1.0) })
    }
}

/// Each inner station moved along its normal to the centroid of the body's brightness across
/// it, from profiles `along_offsets` px along the line on each side (sharing the work against
/// noise); returns the moved line and the sum of squared moves.
fn centre_pass(seg: &Segmentation, pts: &[[f64; 2]], reach: f64, along_offsets: &[f64]) -> (Vec<[f64; 2]>, f64) {
    let k = pts.len();
    let step = 0.5;
    let mut moved = pts.to_vec();
    let mut residual = 0.0;
    for i in 1..k - 1 {
        let (a, b) = (pts[i - 1], pts[i + 1]);
        let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
        let l = (tx * tx + ty * ty).sqrt().max(1e-9);
        let n = [-ty / l, tx / l];
        let t = [tx / l, ty / l];
        // The line near the station as a parabola through its neighbours, b = c₁a + c₂a²
        // in the station's (tangent, normal) frame: the side profiles start on the line
        // and run along its normal there, not along a tangent that a bend leaves behind
        // (which would pull every station towards the inside of its bend).
        let local = |q: [f64; 2]| {
            let d = [q[0] - pts[i][0], q[1] - pts[i][1]];
            (d[0] * t[0] + d[1] * t[1], d[0] * n[0] + d[1] * n[1])
        };
        let ((a1, b1), (a0, b0)) = (local(b), local(a));
        let det = a1 * a0 * (a0 - a1);
        let (c1, c2) = if det.abs() > 1e-9 { ((b1 * a0 * a0 - b0 * a1 * a1) / det, (b0 * a1 - b1 * a0) / det) } else { (0.0, 0.0) };
        let profiles: Vec<([f64; 2], [f64; 2])> = along_offsets.iter().map(|&along| {
            let off = c1 * along + c2 * along * along;
            let base = [pts[i][0] + along * t[0] + off * n[0], pts[i][1] + along * t[1] + off * n[1]];
            let slope = c1 + 2.0 * c2 * along;
            let norm = (1.0 + slope * slope).sqrt();
            (base, [(n[0] - slope * t[0]) / norm, (n[1] - slope * t[1]) / norm])
        }).collect();
        // The brightness across the body, summed over the profiles, sampled once.
        let span = 2.0 * reach;
        let n_s = (2.0 * span / step).round() as usize + 1;
        let at = |k: usize| -span + k as f64 * step;
        let mut across = vec![0.0; n_s];
        for (base, dir) in &profiles {
            for (k, v) in across.iter_mut().enumerate() {
                let s = at(k);
                *v += seg.diff_at(base[0] + s * dir[0], base[1] + s * dir[1]).max(0.0);
            }
        }
        // Past the bend's centre of curvature, on its inside, the normal leaves the station's
        // own cross-section for those of its neighbours (a tight bend folds the body's inside
        // onto itself), and in a tight wave another part of the body lies within the reach on
        // the inside: both pull the centroid inwards. So the centroid is taken over a window
        // symmetric about the centre that stops at the radius of curvature and at the bottom
        // of a dip between the station's cross-section and another part.
        let radius = (1.0 + c1 * c1).powf(1.5) / (2.0 * c2.abs()).max(1e-12);
        let mut c = 0.0;
        for _ in 0..3 {
            let centre = ((c + span) / step).round() as usize;
            // Outward from the centre the brightness rises to the cross-section's top (while
            // the centre is still off it), then falls; a dip below half the top that rises
            // again by a fifth of it is the gap before another part of the body.
            let own = |dir: isize| -> f64 {
                let (mut top, mut k) = (across[centre], centre as isize);
                let (mut low, mut low_k) = (top, centre);
                loop {
                    k += dir;
                    if k < 0 || k as usize >= n_s {
                        return (at((k - dir) as usize) - c).abs();
                    }
                    let v = across[k as usize];
                    if v > top && low == top {
                        (top, low, low_k) = (v, v, k as usize);
                    } else if v < low {
                        (low, low_k) = (v, k as usize);
                    } else if low < 0.5 * top && v > low + 0.2 * top {
                        return (at(low_k) - c).abs();
                    }
                }
            };
            let window = reach.min(radius).min(own(-1)).min(own(1)).max(step);
            let (mut m0, mut m1) = (0.0, 0.0);
            for (k, &v) in across.iter().enumerate() {
                let s = at(k);
                if (s - c).abs() <= window {
                    m0 += v;
                    m1 += v * s;
                }
            }
            if m0 <= 0.0 {
                break;
            }
            c = (m1 / m0).clamp(-reach, reach);
        }
        residual += c * c;
        moved[i] = [pts[i][0] + c * n[0], pts[i][1] + c * n[1]];
    }
    (moved, residual)
}
