//! Model mid-line: a smooth centre line fitted to the grey levels. Seeded by the previous
//! frame's line (or the skeleton's), each station moves along its normal to the centroid of the
//! body's brightness profile across it — which is symmetric about the centre line — within a
//! window that recentres as it goes; the line is then smoothed, its tips found along its axis,
//! and it is resampled uniform in arc length. No threshold enters the fit, so noise averages out
//! over the whole cross-section instead of moving an edge — except where a fold or another part
//! of the body fills one side of a cross-section: there the clean side's edge is the evidence
//! (see [`centre_pass`]).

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

/// The brightness across the body at one station, sampled every `step` px along its normal
/// from −`span` to +`span`.
struct Across {
    values: Vec<f64>,
    span: f64,
    step: f64,
}

impl Across {
    fn at(&self, k: usize) -> f64 {
        // Through u32: one instruction (a usize takes several), exact for any profile's length.
        -self.span + k as u32 as f64 * self.step
    }

    fn index(&self, s: f64) -> usize {
        // The nearest sample, rounding halves up: `round()` (a call to libm without SSE4.1)
        // done as a truncation and a step up from a half, exact for x ≥ 0.
        let x = (s + self.span) / self.step;
        let k = if x > 0.0 {
            let t = x as i64;
            t.saturating_add((x - t as f64 >= 0.5) as i64)
        } else {
            0
        };
        (k as usize).min(self.values.len() - 1)
    }

    /// Going `dir` (±1) from `c`: the distance from `c` to the bottom of a dip below half the
    /// cross-section's top that rises again by a fifth of it (the gap before another part of
    /// the body), or to the end of the samples. The brightness first rises to the top (while
    /// `c` is still off it), then falls.
    fn to_gap(&self, c: f64, dir: isize) -> f64 {
        let centre = self.index(c);
        let (mut top, mut k) = (self.values[centre], centre as isize);
        let (mut low, mut low_k) = (top, centre);
        loop {
            k += dir;
            if k < 0 || k as usize >= self.values.len() {
                return (self.at((k - dir) as usize) - c).abs();
            }
            let v = self.values[k as usize];
            if v > top && low == top {
                (top, low, low_k) = (v, v, k as usize);
            } else if v < low {
                (low, low_k) = (v, k as usize);
            } else if low < 0.5 * top && v > low + 0.2 * top {
                return (self.at(low_k) - c).abs();
            }
        }
    }

    /// Going `dir` from `c`: where the brightness first falls below each of `levels` times the
    /// highest value met so far, between samples; the distance from `c`, or `None` past the
    /// samples' end. On a side that a fold or another part of the body fills, it falls late or
    /// never. `levels` in falling order.
    fn fall<const N: usize>(&self, c: f64, dir: isize, levels: [f64; N]) -> [Option<f64>; N] {
        self.fall_by(c, dir, |next, top| levels[next] * top)
    }

    /// As [`Across::fall`], to below the fixed brightness `bar`.
    fn fall_below(&self, c: f64, dir: isize, bar: f64) -> Option<f64> {
        let [d] = self.fall_by::<1>(c, dir, |_, _| bar);
        d
    }

    /// The scan behind [`Across::fall`] and [`Across::fall_below`]: `bar(n, top)` is the n-th
    /// level given the highest value met so far.
    fn fall_by<const N: usize>(&self, c: f64, dir: isize, bar: impl Fn(usize, f64) -> f64) -> [Option<f64>; N] {
        let centre = self.index(c);
        let (mut top, mut k) = (self.values[centre], centre as isize);
        let mut out = [None; N];
        let mut next = 0;
        while next < N {
            k += dir;
            if k < 0 || k as usize >= self.values.len() {
                break;
            }
            let v = self.values[k as usize];
            top = top.max(v);
            while next < N {
                let bar = bar(next, top);
                if v >= bar {
                    break;
                }
                let before = self.values[(k - dir) as usize];
                let u = ((before - bar) / (before - v).max(1e-12)).clamp(0.0, 1.0);
                out[next] = Some((self.at((k - dir) as usize) + dir as f64 * u * self.step - c).abs());
                next += 1;
            }
        }
        out
    }

    /// The highest value within `w` of `c`.
    fn top(&self, c: f64, w: f64) -> f64 {
        let (lo, hi) = (self.index(c - w), self.index(c + w));
        self.values[lo..=hi].iter().copied().fold(0.0, f64::max)
    }

    /// The centroid within `window` of `c`, each sample weighed by how much of its step lies
    /// inside, so the centroid moves smoothly with the window's edges.
    fn centroid(&self, c: f64, window: f64) -> Option<f64> {
        let (mut m0, mut m1) = (0.0, 0.0);
        let (lo, hi) = (self.index(c - window - self.step), self.index(c + window + self.step));
        for (k, &v) in self.values.iter().enumerate().take(hi + 1).skip(lo) {
            let s = self.at(k);
            let w = ((window - (s - c).abs()) / self.step + 0.5).clamp(0.0, 1.0);
            m0 += w * v;
            m1 += w * v * s;
        }
        (m0 > 0.0).then(|| m1 / m0)
    }
}

/// What one station's cross-section says: the centre found on its normal (px from the
/// station), whether one side of it is filled by a fold or another part of the body
/// (`lopsided`, with the clean side's direction), and — for a clean section — its top and the
/// half-width at half that top.
struct Section {
    c: f64,
    lopsided: bool,
    clean_dir: isize,
    top: f64,
    half_width: f64,
}

/// The centre of one cross-section. The centroid of a symmetric profile is its centre, taken
/// over a window symmetric about the centre that stops where the brightness has fallen to a
/// tenth of its top on the nearer side, at the bottom of a dip before another part of the
/// body, and at the bend's radius of curvature (past the centre of curvature, on the inside,
/// the normal leaves the station's own cross-section for its neighbours'). Iterated to
/// convergence.
fn section(across: &Across, reach: f64, radius: f64) -> Section {
    let step = across.step;
    let (mut c, mut lopsided, mut clean_dir) = (0.0, false, 1);
    let (mut h, mut window) = ([0.0, 0.0], reach);
    for _ in 0..30 {
        let far = 2.0 * across.span;
        let [h0, t0] = across.fall(c, -1, [0.5, 0.1]).map(|d| d.unwrap_or(far));
        let [h1, t1] = across.fall(c, 1, [0.5, 0.1]).map(|d| d.unwrap_or(far));
        let (half, tenth) = ([h0, h1], [t0, t1]);
        lopsided = half[0].max(half[1]) > 1.25 * half[0].min(half[1]) || tenth[0].max(tenth[1]) > 1.25 * tenth[0].min(tenth[1]);
        clean_dir = if tenth[0] < tenth[1] { -1 } else { 1 };
        h = half;
        window = reach.min(radius).min(across.to_gap(c, -1)).min(across.to_gap(c, 1)).min(tenth[0].min(tenth[1])).max(step);
        let Some(next) = across.centroid(c, window) else { break };
        let next = next.clamp(-reach, reach);
        let done = (next - c).abs() < 1e-3;
        c = next;
        if done {
            break;
        }
    }
    Section { c, lopsided, clean_dir, top: across.top(c, window), half_width: 0.5 * (h[0] + h[1]) }
}

/// Each inner station moved along its normal to the centre of the body's brightness across
/// it, from profiles `along_offsets` px along the line on each side (sharing the work against
/// noise); returns the moved line and the sum of squared moves.
///
/// Where a fold or another part of the body fills one side of a cross-section (the crests of a
/// wave tighter than the body is wide, and the limbs either side of them, which touch), no
/// window about the centre is free of it, and the centroid is pulled towards it. There the
/// clean side's edge is kept instead: the centre lies the body's half-width inside the point
/// where the brightness falls to half the cross-section's top, both taken from the nearest
/// clean sections along the line (the body's width does not change as it bends).
fn centre_pass(seg: &Segmentation, pts: &[[f64; 2]], reach: f64, along_offsets: &[f64]) -> (Vec<[f64; 2]>, f64) {
    let k = pts.len();
    let step = 0.5;
    let mut normals = vec![[0.0, 0.0]; k];
    // The profiles of lopsided sections, kept for their edges (the others' are done with).
    let mut kept: Vec<Option<Across>> = Vec::with_capacity(k);
    let mut sections: Vec<Section> = Vec::with_capacity(k);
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
        let profiles: Vec<([f64; 2], [f64; 2])> = along_offsets
            .iter()
            .map(|&along| {
                let off = c1 * along + c2 * along * along;
                let base = [pts[i][0] + along * t[0] + off * n[0], pts[i][1] + along * t[1] + off * n[1]];
                let slope = c1 + 2.0 * c2 * along;
                let norm = (1.0 + slope * slope).sqrt();
                (base, [(n[0] - slope * t[0]) / norm, (n[1] - slope * t[1]) / norm])
            })
            .collect();
        // The brightness across the body, summed over the profiles, sampled once.
        let span = 2.0 * reach;
        let n_s = (2.0 * span / step).round() as usize + 1;
        let mut across = Across { values: vec![0.0; n_s], span, step };
        for (base, dir) in &profiles {
            for kk in 0..n_s {
                let s = across.at(kk);
                across.values[kk] += seg.diff_at(base[0] + s * dir[0], base[1] + s * dir[1]).max(0.0);
            }
        }
        let radius = (1.0 + c1 * c1).powf(1.5) / (2.0 * c2.abs()).max(1e-12);
        let sec = section(&across, reach, radius);
        kept.push(sec.lopsided.then_some(across));
        sections.push(sec);
        normals[i] = n;
    }
    // The clean sections' top and half-width at a lopsided one, linear in the station index
    // between the nearest clean ones on either side.
    let clean: Vec<usize> = (0..sections.len()).filter(|&j| !sections[j].lopsided).collect();
    let mut moved = pts.to_vec();
    let mut residual = 0.0;
    for (j, sec) in sections.iter().enumerate() {
        let mut c = sec.c;
        if sec.lopsided {
            let after = clean.partition_point(|&q| q < j);
            // Only between clean sections: towards the tips the body tapers, and the sections
            // there, lopsided where a profile runs past the end, have nothing to go by.
            if let (Some(p), Some(q)) = (after.checked_sub(1).map(|q| clean[q]), clean.get(after).copied()) {
                let u = (j - p) as f64 / (q - p) as f64;
                let (sp, sq) = (&sections[p], &sections[q]);
                let (top, half_width) = (sp.top + u * (sq.top - sp.top), sp.half_width + u * (sq.half_width - sp.half_width));
                let across = kept[j].as_ref().expect("a lopsided section keeps its profile");
                if let Some(edge) = across.fall_below(c, sec.clean_dir, 0.5 * top) {
                    let from_edge = c + sec.clean_dir as f64 * (edge - half_width);
                    // An edge farther than half a body width from the centroid is not this
                    // section's (the clean side was misjudged): keep the centroid.
                    if (from_edge - c).abs() <= 0.5 * half_width {
                        c = from_edge.clamp(-reach, reach);
                    }
                }
            }
        }
        let i = j + 1;
        residual += c * c;
        moved[i] = [pts[i][0] + c * normals[i][0], pts[i][1] + c * normals[i][1]];
    }
    (moved, residual)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_is_the_rounded_sample() {
        let a = Across { values: vec![0.0; 41], span: 10.0, step: 0.5 };
        let plain = |s: f64| ((((s + a.span) / a.step).round().max(0.0)) as usize).min(a.values.len() - 1);
        for i in -500..=500 {
            let s = i as f64 * 0.0625 + 1e-9 * (i % 3) as f64;
            assert_eq!(a.index(s), plain(s), "at {s}");
        }
        for s in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -10.25, -9.75, 9.75, 0.25 - 1e-17] {
            assert_eq!(a.index(s), plain(s), "at {s}");
        }
    }

    /// An ellipse profile (a round body's chord) of half-width `r` centred at `c0`, plus `fill`
    /// from `c0` outwards on the positive side to `fill_to` (a fold or a touching limb).
    fn profile(c0: f64, r: f64, fill: f64, fill_to: f64) -> Across {
        let (span, step) = (40.0, 0.5);
        let n = (2.0 * span / step) as usize + 1;
        let mut a = Across { values: vec![0.0; n], span, step };
        for k in 0..n {
            let s = a.at(k);
            let d = (s - c0).abs() / r;
            let body = if d < 1.0 { (1.0 - d * d).sqrt() } else { 0.0 };
            let filled = if s > c0 && s < fill_to { fill } else { 0.0 };
            a.values[k] = body.max(filled);
        }
        a
    }

    #[test]
    fn a_symmetric_section_is_centred_and_clean() {
        let sec = section(&profile(1.3, 10.0, 0.0, 0.0), 17.0, 1e9);
        assert!((sec.c - 1.3).abs() < 0.02, "{}", sec.c);
        assert!(!sec.lopsided);
        assert!((sec.half_width - 10.0 * 0.75f64.sqrt()).abs() < 0.3, "{}", sec.half_width);
    }

    /// The inside of a tight crest: filled at 0.9 of the top out to 25 px. The section reads
    /// lopsided, its clean side the other one; the window, held to the radius of curvature
    /// (4 px), keeps the centroid on the centre (without it the centroid runs into the fill).
    #[test]
    fn a_filled_side_reads_lopsided_with_the_other_side_clean() {
        let sec = section(&profile(0.0, 10.0, 0.9, 25.0), 17.0, 4.0);
        assert!(sec.lopsided);
        assert_eq!(sec.clean_dir, -1);
        assert!(sec.c.abs() < 0.05, "{}", sec.c);
        let free = section(&profile(0.0, 10.0, 0.9, 25.0), 17.0, 1e9);
        assert!(free.c > 1.0, "{}", free.c);
    }

    /// `fall` finds both levels in one scan, between samples.
    #[test]
    fn fall_finds_each_level_between_samples() {
        let a = profile(0.0, 10.0, 0.0, 0.0);
        let [half, tenth] = a.fall(0.0, 1, [0.5, 0.1]);
        assert!((half.unwrap() - 10.0 * 0.75f64.sqrt()).abs() < 0.05, "{half:?}");
        // The ellipse's edge is vertical: the line between samples crosses a tenth short of it.
        assert!((tenth.unwrap() - 10.0 * 0.99f64.sqrt()).abs() < 0.25, "{tenth:?}");
        assert!(a.fall_below(0.0, 1, -1.0).is_none());
    }
}
