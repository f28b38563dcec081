//! Contour mid-line: the mask's outline traced [Moore neighbour tracing], each boundary pixel
//! moved to the sub-pixel edge (where the smoothed difference crosses the threshold), split at
//! the two tips, each point of one side paired with the nearest point of the other, and the
//! midpoints joined from tip to tip.

use super::{half_width, polyline_length, refine_tips, resample, smooth, Midline, MidlineExtractor};
use crate::segmentation::Segmentation;

pub struct Contour;

/// The outer boundary of the mask's component containing its first set pixel, in order.
pub fn trace_boundary(m: &[u8], w: usize, h: usize) -> Vec<(usize, usize)> {
    let set = |x: isize, y: isize| x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && m[y as usize * w + x as usize] == 1;
    let Some(first) = m.iter().position(|&v| v == 1) else { return Vec::new() };
    let start = ((first % w) as isize, (first / w) as isize);
    // Neighbours clockwise from west.
    const DIRS: [(isize, isize); 8] = [(-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1)];
    let mut out = vec![(start.0 as usize, start.1 as usize)];
    let (mut cur, mut from) = (start, 0usize);
    for _ in 0..4 * (w * h).max(16) {
        let mut found = None;
        for k in 0..8 {
            let d = (from + k) % 8;
            let (nx, ny) = (cur.0 + DIRS[d].0, cur.1 + DIRS[d].1);
            if set(nx, ny) {
                found = Some((d, (nx, ny)));
                break;
            }
        }
        let Some((d, next)) = found else { break };
        if next == start && out.len() > 2 {
            break;
        }
        out.push((next.0 as usize, next.1 as usize));
        cur = next;
        from = (d + 6) % 8;
    }
    out
}

impl MidlineExtractor for Contour {
    fn extract(&mut self, seg: &Segmentation, threshold: f32, _prev: Option<&Midline>, k: usize) -> Option<Midline> {
        let (w, h) = (seg.w(), seg.h());
        let boundary = trace_boundary(&seg.mask, w, h);
        if boundary.len() < 12 {
            return None;
        }
        let (ox, oy) = (seg.roi.x0 as f64, seg.roi.y0 as f64);
        let t = threshold as f64;
        // Sub-pixel edge: along the local gradient from the boundary pixel, where diff = t.
        let pts: Vec<[f64; 2]> = boundary
            .iter()
            .map(|&(x, y)| {
                let (px, py) = (x as f64 + ox, y as f64 + oy);
                let gx = seg.diff_at(px + 1.0, py) - seg.diff_at(px - 1.0, py);
                let gy = seg.diff_at(px, py + 1.0) - seg.diff_at(px, py - 1.0);
                let g = (gx * gx + gy * gy).sqrt();
                if g < 1e-6 {
                    return [px, py];
                }
                // Walk down the gradient (outwards) until the level is crossed.
                let (dx, dy) = (-gx / g, -gy / g);
                let mut prev = seg.diff_at(px, py);
                let mut s = 0.0;
                while s < 2.5 {
                    let v = seg.diff_at(px + (s + 0.1) * dx, py + (s + 0.1) * dy);
                    if v < t {
                        let f = ((prev - t) / (prev - v).max(1e-9)).clamp(0.0, 1.0);
                        let e = s + 0.1 * f;
                        return [px + e * dx, py + e * dy];
                    }
                    prev = v;
                    s += 0.1;
                }
                [px, py]
            })
            .collect();
        let pts = smooth(&pts, 1);
        let n = pts.len();
        let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        let (cx, cy) = (pts.iter().map(|p| p[0]).sum::<f64>() / n as f64, pts.iter().map(|p| p[1]).sum::<f64>() / n as f64);
        let ia = (0..n).max_by(|&i, &j| d2(pts[i], [cx, cy]).total_cmp(&d2(pts[j], [cx, cy])))?;
        let ib = (0..n).max_by(|&i, &j| d2(pts[i], pts[ia]).total_cmp(&d2(pts[j], pts[ia])))?;
        // Refine each tip to the sharpest turn nearby.
        let sharpest = |c: usize| {
            let win = (n / 20).max(2);
            let gap = (n / 40).max(2);
            (0..=2 * win)
                .map(|o| (c + n - win + o) % n)
                .max_by(|&i, &j| {
                    let turn = |i: usize| {
                        let (a, b, q) = (pts[(i + n - gap) % n], pts[i], pts[(i + gap) % n]);
                        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [q[0] - b[0], q[1] - b[1]]);
                        (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]).abs()
                    };
                    turn(i).total_cmp(&turn(j))
                })
                .unwrap_or(c)
        };
        let (ia, ib) = (sharpest(ia), sharpest(ib));
        let walk = |from: usize, to: usize| -> Vec<[f64; 2]> {
            let mut v = Vec::new();
            let mut i = from;
            loop {
                v.push(pts[i]);
                if i == to {
                    break;
                }
                i = (i + 1) % n;
            }
            v
        };
        let side1 = walk(ia, ib);
        let mut side2 = walk(ib, ia);
        side2.reverse();
        if side1.len() < 4 || side2.len() < 4 {
            return None;
        }
        let m = 4 * k;
        let (s1, s2) = (resample(&side1, m), resample(&side2, m));
        // Pair each point of one side with the nearest point of the other (searched near the
        // same arc fraction), midpoint of the pair.
        let mut mid = vec![pts[ia]];
        let win = m / 6;
        for (j, p) in s1.iter().enumerate().skip(1).take(m - 2) {
            let lo = j.saturating_sub(win);
            let hi = (j + win).min(m - 1);
            let q = (lo..=hi).map(|i| s2[i]).min_by(|a, b| d2(*a, *p).total_cmp(&d2(*b, *p)))?;
            mid.push([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0]);
        }
        mid.push(pts[ib]);
        let mid = smooth(&mid, 2);
        let mid = refine_tips(seg, &mid, half_width(seg, polyline_length(&mid)));
        Some(Midline { points: resample(&mid, k), quality: 1.0 })
    }
}
