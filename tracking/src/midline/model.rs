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
        let step = 0.5;
        let mut residual = 0.0;
        for _ in 0..3 {
            let mut moved = pts.clone();
            residual = 0.0;
            for i in 1..k - 1 {
                let (a, b) = (pts[i - 1], pts[i + 1]);
                let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
                let l = (tx * tx + ty * ty).sqrt().max(1e-9);
                let n = [-ty / l, tx / l];
                let t = [tx / l, ty / l];
                let mut c = 0.0;
                for _ in 0..3 {
                    let (mut m0, mut m1) = (0.0, 0.0);
                    // Three profiles 2 px apart along the line share the work against noise.
                    for along in [-2.0, 0.0, 2.0] {
                        let base = [pts[i][0] + along * t[0], pts[i][1] + along * t[1]];
                        let mut s = c - reach;
                        while s <= c + reach {
                            let v = seg.diff_at(base[0] + s * n[0], base[1] + s * n[1]).max(0.0);
                            m0 += v;
                            m1 += v * s;
                            s += step;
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
            let line = taubin(&moved[1..k - 1], 2);
            pts = resample(&refine_tips(seg, &line, hw), k);
        }
        let rms = (residual / (k - 2) as f64).sqrt();
        Some(Midline { points: pts, quality: (1.0 / (1.0 + rms)).clamp(0.0, 1.0) })
    }
}
