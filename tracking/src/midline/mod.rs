//! Mid-line extractors behind one trait. Each returns K stations uniform in arc length, in
//! sub-pixel image coordinates (orientation is settled later by [`crate::head_tail`]), with a
//! quality score.

mod contour;
mod model;
mod skeleton;

pub use contour::Contour;
pub use model::Model;
pub use skeleton::Skeleton;

use crate::segmentation::Segmentation;

/// A mid-line: K points from one end to the other, uniform in arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Midline {
    pub points: Vec<[f64; 2]>,
    /// 0 (useless) to 1: how well the line explains the image.
    pub quality: f64,
}

impl Midline {
    pub fn length(&self) -> f64 {
        polyline_length(&self.points)
    }
    pub fn reversed(&self) -> Midline {
        Midline { points: self.points.iter().rev().cloned().collect(), quality: self.quality }
    }
}

/// The three methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Thinning, longest path, tips extended along the axis: fastest.
    Skeleton,
    /// The sub-pixel outline split at the tips, the two sides paired and averaged.
    Contour,
    /// A smooth centre line fitted to the grey levels across the body, seeded by the previous
    /// frame: the accurate one in noise.
    Model,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Skeleton, Method::Contour, Method::Model];
    pub fn name(self) -> &'static str {
        match self {
            Method::Skeleton => "skeleton",
            Method::Contour => "contour",
            Method::Model => "model",
        }
    }
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }
    pub fn extractor(self) -> Box<dyn MidlineExtractor> {
        match self {
            Method::Skeleton => Box::new(Skeleton),
            Method::Contour => Box::new(Contour),
            Method::Model => Box::new(Model::default()),
        }
    }
}

/// One method of finding the mid-line in a segmented frame.
pub trait MidlineExtractor: Send {
    /// `threshold` is the segmentation's level on the smoothed difference image; `prev` the
    /// previous frame's mid-line when tracking; `k` the number of stations.
    fn extract(&mut self, seg: &Segmentation, threshold: f32, prev: Option<&Midline>, k: usize) -> Option<Midline>;
}

pub fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum()
}

/// `k` points uniform in arc length along a polyline.
pub fn resample(p: &[[f64; 2]], k: usize) -> Vec<[f64; 2]> {
    let total = polyline_length(p);
    if p.len() < 2 || total <= 0.0 {
        return vec![p[0]; k];
    }
    let mut out = Vec::with_capacity(k);
    let (mut seg, mut s0) = (0usize, 0.0);
    let seg_len = |i: usize| ((p[i + 1][0] - p[i][0]).powi(2) + (p[i + 1][1] - p[i][1]).powi(2)).sqrt();
    let mut l = seg_len(0);
    for q in 0..k {
        let s = total * q as f64 / (k - 1) as f64;
        while seg + 2 < p.len() && s > s0 + l {
            s0 += l;
            seg += 1;
            l = seg_len(seg);
        }
        let u = if l > 0.0 { ((s - s0) / l).clamp(0.0, 1.0) } else { 0.0 };
        out.push([p[seg][0] + u * (p[seg + 1][0] - p[seg][0]), p[seg][1] + u * (p[seg + 1][1] - p[seg][1])]);
    }
    out
}

/// Moving average over `half` neighbours each side, ends kept fixed.
pub fn smooth(p: &[[f64; 2]], half: usize) -> Vec<[f64; 2]> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            let (mut x, mut y) = (0.0, 0.0);
            for j in i - h..=i + h {
                x += p[j][0];
                y += p[j][1];
            }
            let m = (2 * h + 1) as f64;
            [x / m, y / m]
        })
        .collect()
}

/// Brightness mass across the body at `p` with unit normal `n`: the signed sum of the smoothed
/// difference over ±`reach` (unbiased by noise, ∝ width × thickness there).
pub fn cross_mass(seg: &Segmentation, p: [f64; 2], n: [f64; 2], reach: f64) -> f64 {
    let mut m = 0.0;
    let mut u = -reach;
    while u <= reach {
        m += seg.diff_at(p[0] + u * n[0], p[1] + u * n[1]);
        u += 0.5;
    }
    m * 0.5
}

/// The tip beyond the first point of `inward` (a path starting at one end of the body and
/// running into it). The body's cross-section mass m(s) along the axis is sampled from well
/// inside to beyond the end: a tapered end (the sandfish's snout and tail) makes m fall
/// linearly to zero at the tip, so the tip is where the line fitted to the 15–85 % part of the
/// fall reaches zero; a blunt end falls within the blur, and its tip is the half-way point.
/// (A threshold on grey levels would stop short wherever the tip is thinner than the blur.)
pub fn find_tip(seg: &Segmentation, inward: &[[f64; 2]], half_width: f64) -> [f64; 2] {
    // The last half-width of a path is where thinning and pairing bend it: start inside that,
    // and aim along the path's direction over the next two half-widths.
    let total = polyline_length(inward);
    let trim = half_width.min(0.1 * total);
    let inward: Vec<[f64; 2]> = {
        let pts = resample(inward, (total.ceil() as usize).max(4));
        let skip = trim.round() as usize;
        pts[skip.min(pts.len() - 3)..].to_vec()
    };
    let inward = &inward[..];
    let end = inward[0];
    let unit = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = (dx * dx + dy * dy).sqrt().max(1e-9);
        [dx / l, dy / l]
    };
    let out_dir = unit(point_at(inward, (2.0 * half_width).min(0.3 * total)), end);
    let reach = 1.6 * half_width + 1.5;
    // Samples: inside along the path (1 px apart), outside straight along its end direction.
    let inside = resample(inward, (polyline_length(inward).floor() as usize).max(2));
    let inside_len = inside.len().min((4.0 * reach) as usize + 40).min(inside.len());
    let mut samples: Vec<(f64, [f64; 2], [f64; 2])> = Vec::new();
    for i in (1..inside_len).rev() {
        let t = unit(inside[(i + 1).min(inside.len() - 1)], inside[i.saturating_sub(1)]);
        samples.push((-(i as f64), inside[i], [-t[1], t[0]]));
    }
    let inside_peak = samples.iter().map(|(_, p, n)| cross_mass(seg, *p, *n, reach)).fold(0.0, f64::max);
    // Outside: follow the ridge — step along the direction, recentre on the brightness across
    // it, turn with it — so a tip that curves away from the path's last direction is followed;
    // stop 2 px after the mass has fallen under 10 % (what lies beyond is another body part).
    let (mut pos, mut dir) = (end, out_dir);
    let mut s = 0.0;
    let mut below = 0.0;
    while s <= 3.0 * reach + 10.0 {
        let nrm = [-dir[1], dir[0]];
        samples.push((s, pos, nrm));
        if cross_mass(seg, pos, nrm, reach) < 0.1 * inside_peak {
            below += 0.5;
            if below >= 2.0 {
                break;
            }
        } else {
            below = 0.0;
        }
        let next = [pos[0] + 0.5 * dir[0], pos[1] + 0.5 * dir[1]];
        let (mut m0, mut m1) = (0.0, 0.0);
        let mut u = -reach;
        while u <= reach {
            let v = seg.diff_at(next[0] + u * nrm[0], next[1] + u * nrm[1]).max(0.0);
            m0 += v;
            m1 += v * u;
            u += 0.5;
        }
        let shift = if m0 > 0.0 { (m1 / m0).clamp(-0.6, 0.6) } else { 0.0 };
        let moved = [next[0] + shift * nrm[0], next[1] + shift * nrm[1]];
        let turn = unit(pos, moved);
        dir = unit([0.0, 0.0], [0.5 * dir[0] + 0.5 * turn[0], 0.5 * dir[1] + 0.5 * turn[1]]);
        pos = moved;
        s += 0.5;
    }
    let m: Vec<(f64, f64)> = samples.iter().map(|(s, p, n)| (*s, cross_mass(seg, *p, *n, reach))).collect();
    let Some(peak_idx) = (0..m.len()).filter(|&i| m[i].0 < 0.0).max_by(|&i, &j| m[i].1.total_cmp(&m[j].1)) else { return end };
    let peak = m[peak_idx].1;
    if peak <= 0.0 {
        return end;
    }
    // Going out from the peak: the last point still at 85 % and the first after it at 15 %
    // (whatever lies further out, e.g. another part of a curled body, is not this end).
    let hi_idx = match m[peak_idx..].iter().position(|(_, v)| *v < 0.85 * peak) {
        Some(j) => (peak_idx + j).saturating_sub(1).max(peak_idx),
        None => return end,
    };
    let lo_idx = match m[hi_idx..].iter().position(|(_, v)| *v <= 0.15 * peak) {
        Some(j) => hi_idx + j,
        None => return end,
    };
    let (s_hi, s_lo) = (m[hi_idx].0, m[lo_idx].0);
    if std::env::var_os("SANDSWIM_TIP_DEBUG").is_some() {
        eprintln!("tip at {end:?}: peak {peak:.0} at s {:.1}, 85% at {s_hi:.1}, 15% at {s_lo:.1}; m: {:?}", m[peak_idx].0, m.iter().step_by(4).map(|(s, v)| (s.round() as i64, v.round() as i64)).collect::<Vec<_>>());
    }
    let tip_s = if s_lo - s_hi < 5.0 {
        // Blunt: the half-way crossing.
        let j = (hi_idx..lo_idx).find(|&j| m[j + 1].1 < 0.5 * peak).unwrap_or(hi_idx);
        let (a, b) = (m[j], m[j + 1]);
        a.0 + (b.0 - a.0) * ((a.1 - 0.5 * peak) / (a.1 - b.1).max(1e-9)).clamp(0.0, 1.0)
    } else {
        let pts = &m[hi_idx..=lo_idx];
        let k = pts.len() as f64;
        let (ms, mv) = (pts.iter().map(|p| p.0).sum::<f64>() / k, pts.iter().map(|p| p.1).sum::<f64>() / k);
        let sxy: f64 = pts.iter().map(|p| (p.0 - ms) * (p.1 - mv)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - ms).powi(2)).sum();
        let slope = sxy / sxx.max(1e-9);
        if slope >= 0.0 {
            s_lo
        } else {
            ms - mv / slope
        }
    };
    if tip_s >= 0.0 {
        // Along the followed ridge.
        let i = samples.iter().position(|(s, _, _)| *s >= tip_s).unwrap_or(samples.len() - 1);
        let (s0, p0, _) = samples[i.saturating_sub(1)];
        let (s1, p1, _) = samples[i];
        let u = if s1 > s0 { ((tip_s - s0) / (s1 - s0)).clamp(0.0, 1.0) } else { 0.0 };
        [p0[0] + u * (p1[0] - p0[0]), p0[1] + u * (p1[1] - p0[1])]
    } else {
        // The tip lies inside the path's end: cut the path back to it.
        let cut = (-tip_s).min(polyline_length(inward));
        point_at(inward, cut)
    }
}

/// The point at arc length `s` along a polyline.
pub fn point_at(p: &[[f64; 2]], s: f64) -> [f64; 2] {
    let mut acc = 0.0;
    for w in p.windows(2) {
        let l = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        if acc + l >= s {
            let u = if l > 0.0 { (s - acc) / l } else { 0.0 };
            return [w[0][0] + u * (w[1][0] - w[0][0]), w[0][1] + u * (w[1][1] - w[0][1])];
        }
        acc += l;
    }
    *p.last().unwrap()
}

/// Re-finds both tips of an ordered centre path (see [`find_tip`]) and trims the path to them.
pub fn refine_tips(seg: &Segmentation, path: &[[f64; 2]], half_width: f64) -> Vec<[f64; 2]> {
    if path.len() < 4 {
        return path.to_vec();
    }
    let head = find_tip(seg, path, half_width);
    let rev: Vec<[f64; 2]> = path.iter().rev().cloned().collect();
    let tail = find_tip(seg, &rev, half_width);
    // Keep the inner part of the path between the two tips' projections.
    let proj = |tip: [f64; 2]| -> usize {
        (0..path.len()).min_by(|&i, &j| {
            let d = |k: usize| (path[k][0] - tip[0]).powi(2) + (path[k][1] - tip[1]).powi(2);
            d(i).total_cmp(&d(j))
        }).unwrap_or(0)
    };
    let (a, b) = (proj(head), proj(tail));
    let (a, b) = if a < b { (a, b) } else { (0, path.len() - 1) };
    let mut out = vec![head];
    out.extend_from_slice(&path[(a + 1).min(b)..b.max(a + 1)]);
    out.push(tail);
    out
}

/// Half-width of the body estimated from its mask: area over twice the length.
pub fn half_width(seg: &Segmentation, length: f64) -> f64 {
    let area = seg.mask.iter().filter(|&&v| v == 1).count() as f64;
    (area / (2.0 * length.max(1.0))).max(1.0)
}
