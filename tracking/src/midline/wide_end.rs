//! A wide end: a larva's head, two dark eyes either side of its axis and a lighter notch
//! between them, is wider than the trunk behind it. A centre line followed into such an end
//! runs into one eye or the other from frame to frame (each eye is a ridge of its own), so the
//! tip found along it wanders by half the head's width and the length by a tenth. Read as one
//! part instead: the end is the body's mask beyond a point three half-widths (or an eighth of
//! the length) in from the path's end; it is wide when its slices across the trunk's axis are
//! (in their median) half as wide again as the body's mean width; its axis is the line through its centroid
//! about which it is most nearly mirror symmetric, and the tip is its front on that axis.

use super::{point_at, polyline_length};
use crate::follower::median;
use crate::segmentation::Segmentation;

/// How much wider than the body's mean width an end must be to be read as one wide part.
const WIDER_THAN_BODY: f64 = 1.5;

/// How far the trunk's line may turn over the two lengths of the end behind it.
const MAX_BEND_DEG: f64 = 35.0;

/// The path from well inside a wide end to its tip, when the end of `inward` (a path starting
/// at one end of the body and running into it) is one; `None` for an end no wider than the
/// trunk (a tapered snout or tail, a blunt robot's head), which the mass profile reads better.
pub fn wide_end_tip(seg: &Segmentation, inward: &[[f64; 2]], half_width: f64) -> Option<Vec<[f64; 2]>> {
    let total = polyline_length(inward);
    // A thin-tailed body's half-width (area over twice the length) is less than its head's:
    // the end is at least the last eighth of the body.
    let s_end = (3.0 * half_width).max(0.125 * total);
    let s_trunk = 2.0 * s_end;
    if s_trunk + s_end > 0.6 * total {
        return None;
    }
    let (inner, trunk) = (point_at(inward, s_end), point_at(inward, s_trunk));
    let mut axis = unit(trunk, inner)?;
    // The trunk behind the end nearly straight: where the path bends there (a sandfish's end
    // at a crest), the axis from the trunk is not the end's, and the region ahead of it holds
    // the bend's side. (Not the end's own part of the path: it may hook into one eye.)
    let behind = unit(point_at(inward, s_trunk + s_end), trunk)?;
    if behind[0] * axis[0] + behind[1] * axis[1] < MAX_BEND_DEG.to_radians().cos() {
        return None;
    }
    let lateral_reach = 4.0 * half_width + 2.0;
    // A quick look first (most ends are not wide): the mask's run across the path through
    // every other pixel of its end, along the path's own normal there (a bent end cut
    // across the trunk's axis reads wide; a round head reads wide whichever way it is cut).
    let quick: Vec<f64> = (0..(s_end / 2.0).ceil() as usize)
        .filter_map(|k| {
            let s = 1.0 + 2.0 * k as f64;
            let t = unit(point_at(inward, s + 2.0), point_at(inward, (s - 2.0).max(0.0)))?;
            Some(run_across(seg, point_at(inward, s), [-t[1], t[0]], lateral_reach))
        })
        .collect();
    if median(&quick) <= WIDER_THAN_BODY * 2.0 * half_width {
        return None;
    }
    // Twice: the axis through the end's centroid moves the centroid a little.
    let mut part = EndPart::gather(seg, trunk, axis, s_trunk - s_end, lateral_reach, inward[0])?;
    for _ in 0..2 {
        axis = unit(trunk, part.centroid)?;
        part = EndPart::gather(seg, trunk, axis, s_trunk - s_end, lateral_reach, inward[0])?;
    }
    // Against the body's mean width (its area over its length): a larva's trunk narrows just
    // behind its eyes, a sandfish's snout tapers, a robot is as wide throughout.
    let wide = part.median_width_beyond(part.inner_along) > WIDER_THAN_BODY * 2.0 * half_width;
    if !wide {
        return None;
    }
    // The end's own axis: the line through its centroid about which it is most nearly mirror
    // symmetric (the eyes either side), within 45° of the trunk's — the head turns on the body.
    // Twice: the end gathered across its own axis is the more symmetric part.
    let (mut c, mut axis) = symmetry_line(seg, &part.pixels, part.centroid, axis, half_width);
    // (The end's centroid lies about half its length in from the end: it starts half of
    // `s_end` behind that.)
    let back = [c[0] - 1.5 * s_end * axis[0], c[1] - 1.5 * s_end * axis[1]];
    if let Some(own) = EndPart::gather(seg, back, axis, s_end, lateral_reach, inward[0]) {
        (c, axis) = symmetry_line(seg, &own.pixels, c, axis, half_width);
        part = own;
    }
    // The tip: the end's front on that axis; the mask's edge lies half a pixel beyond its last
    // pixel's centre.
    let front = part.pixels.iter().map(|p| (p[0] - c[0]) * axis[0] + (p[1] - c[1]) * axis[1]).fold(0.0, f64::max);
    let tip = [c[0] + (front + 0.5) * axis[0], c[1] + (front + 0.5) * axis[1]];
    Some(vec![inner, c, tip])
}

/// The line (a point on it and its direction) within 45° of `guess` and a half-width of `c`
/// about which the positive difference over `pixels` is most nearly mirror symmetric: the
/// correlation of each pixel's value with its mirror image's, searched in 5° and 1 px steps,
/// then 1° and ¼ px steps about the best.
fn symmetry_line(seg: &Segmentation, pixels: &[[f64; 2]], c: [f64; 2], guess: [f64; 2], half_width: f64) -> ([f64; 2], [f64; 2]) {
    let at = |p: [f64; 2]| seg.diff_at(p[0], p[1]).max(0.0);
    let values: Vec<f64> = pixels.iter().map(|&p| at(p)).collect();
    // The line at angle `a` through `c` moved `off` px to its left.
    let line = |a: f64, off: f64| {
        let (u, v) = (a.cos(), a.sin());
        ([c[0] - off * v, c[1] + off * u], [u, v])
    };
    let score = |(o, d): ([f64; 2], [f64; 2])| {
        pixels
            .iter()
            .zip(&values)
            .map(|(p, w)| {
                let (dx, dy) = (p[0] - o[0], p[1] - o[1]);
                let (along, across) = (dx * d[0] + dy * d[1], -dx * d[1] + dy * d[0]);
                // The mirror image: the same distance along, the other side.
                w * at([o[0] + along * d[0] + across * d[1], o[1] + along * d[1] - across * d[0]])
            })
            .sum::<f64>()
    };
    let search = |(a0, o0): (f64, f64), half_a: f64, step_a: f64, half_o: f64, step_o: f64| {
        let (na, no) = ((half_a / step_a).round() as i64, (half_o / step_o).round() as i64);
        let mut best = ((a0, o0), f64::MIN);
        for i in -na..=na {
            for j in -no..=no {
                let (a, o) = (a0 + i as f64 * step_a, o0 + j as f64 * step_o);
                let sc = score(line(a, o));
                if sc > best.1 {
                    best = ((a, o), sc);
                }
            }
        }
        best.0
    };
    let coarse = search((guess[1].atan2(guess[0]), 0.0), 45f64.to_radians(), 5f64.to_radians(), half_width, 1.0);
    let (a, o) = search(coarse, 5f64.to_radians(), 1f64.to_radians(), 1.0, 0.25);
    line(a, o)
}

/// The length of the mask's run through `q` along `normal` (gaps of a pixel bridged), within
/// `reach` of `q` each way; zero where `q` and its neighbours are off the mask.
fn run_across(seg: &Segmentation, q: [f64; 2], normal: [f64; 2], reach: f64) -> f64 {
    let at = |u: f64| seg.in_mask(q[0] + u * normal[0], q[1] + u * normal[1]);
    let start = [0.0, -1.0, 1.0, -2.0, 2.0].into_iter().find(|&u| at(u));
    let Some(start) = start else { return 0.0 };
    let reach_side = |dir: f64| {
        let mut u = start;
        while (u + dir - start).abs() <= 2.0 * reach && (u + dir).abs() <= reach && (at(u + dir) || at(u + 2.0 * dir)) {
            u += dir;
        }
        u
    };
    reach_side(1.0) - reach_side(-1.0) + 1.0
}

fn unit(from: [f64; 2], to: [f64; 2]) -> Option<[f64; 2]> {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let l = (dx * dx + dy * dy).sqrt();
    (l > 1e-9).then(|| [dx / l, dy / l])
}

/// One 1 px slice across the axis: its distance along the axis from the trunk point and the
/// width of the mask's run across it through the axis (gaps of a pixel bridged): another part
/// of a folded body beside the end is not its width.
#[derive(Clone, Copy)]
struct Slice {
    along: f64,
    width: f64,
}

/// The mask's pixels ahead of the trunk point along `axis`, within `lateral_reach` of it, in
/// 1 px slices across the axis.
struct EndPart {
    slices: Vec<Slice>,
    /// The centroid of the pixels beyond the end's inner point.
    centroid: [f64; 2],
    /// Those pixels.
    pixels: Vec<[f64; 2]>,
    /// Where the end begins along the axis (the trunk lies before it).
    inner_along: f64,
}

impl EndPart {
    /// The part of the mask beyond `inner_along` from `trunk` along `axis` and within
    /// `lateral_reach` of it that is joined (4-connected, within that region) to the pixel
    /// nearest `seed`: another part of a bent body that comes near is not the end.
    fn gather(
        seg: &Segmentation,
        trunk: [f64; 2],
        axis: [f64; 2],
        inner_along: f64,
        lateral_reach: f64,
        seed: [f64; 2],
    ) -> Option<EndPart> {
        let normal = [-axis[1], axis[0]];
        let (x0, y0) = (seg.roi.x0 as f64, seg.roi.y0 as f64);
        // The end reaches from `inner_along` out to the tip: its own length again at most.
        let far = 2.5 * inner_along + 4.0;
        let bins = far.ceil() as usize + 1;
        // Only the box that can hold such pixels, about the region's middle.
        let mid = 0.5 * (inner_along + far);
        let (cx, cy) = (trunk[0] + mid * axis[0], trunk[1] + mid * axis[1]);
        let radius = (0.5 * (far - inner_along)).hypot(lateral_reach) + 1.0;
        let span =
            |c: f64, o: f64, n: usize| ((c - o - radius).floor().max(0.0) as usize, ((c - o + radius).ceil().max(0.0) as usize + 1).min(n));
        let ((xa, xb), (ya, yb)) = (span(cx, x0, seg.w()), span(cy, y0, seg.h()));
        let (bw, bh) = (xb.saturating_sub(xa), yb.saturating_sub(ya));
        let place = |x: usize, y: usize| {
            let (px, py) = (x0 + (xa + x) as f64, y0 + (ya + y) as f64);
            let (dx, dy) = (px - trunk[0], py - trunk[1]);
            ([px, py], dx * axis[0] + dy * axis[1], dx * normal[0] + dy * normal[1])
        };
        let inside: Vec<bool> = (0..bw * bh)
            .map(|i| {
                let (x, y) = (i % bw, i / bw);
                let (_, along, across) = place(x, y);
                seg.mask[(ya + y) * seg.w() + xa + x] == 1 && along >= inner_along && along < bins as f64 && across.abs() <= lateral_reach
            })
            .collect();
        let nearest = |i: usize| {
            let (p, _, _) = place(i % bw, i / bw);
            (p[0] - seed[0]).powi(2) + (p[1] - seed[1]).powi(2)
        };
        let start = (0..bw * bh).filter(|&i| inside[i]).min_by(|&i, &j| nearest(i).total_cmp(&nearest(j)))?;
        let mut joined = vec![false; bw * bh];
        let mut queue = vec![start];
        joined[start] = true;
        while let Some(i) = queue.pop() {
            let (x, y) = (i % bw, i / bw);
            let next = [(x > 0).then(|| i - 1), (x + 1 < bw).then(|| i + 1), (y > 0).then(|| i - bw), (y + 1 < bh).then(|| i + bw)];
            for j in next.into_iter().flatten() {
                if inside[j] && !joined[j] {
                    joined[j] = true;
                    queue.push(j);
                }
            }
        }
        // Occupancy of 1 px cells across each slice, the axis at cell `side`.
        let side = lateral_reach.ceil() as usize;
        let cells = 2 * side + 1;
        let mut occupied = vec![false; bins * cells];
        let (mut sx, mut sy) = (0.0, 0.0);
        let mut pixels = Vec::new();
        for i in (0..bw * bh).filter(|&i| joined[i]) {
            let (p, along, across) = place(i % bw, i / bw);
            occupied[along.round().min((bins - 1) as f64) as usize * cells + (across.round() + side as f64) as usize] = true;
            (sx, sy) = (sx + p[0], sy + p[1]);
            pixels.push(p);
        }
        let n = pixels.len() as f64;
        let slices: Vec<Slice> = occupied
            .chunks_exact(cells)
            .enumerate()
            .filter_map(|(b, row)| run_through(row, side).map(|w| Slice { along: b as f64, width: w as f64 }))
            .collect();
        Some(EndPart { slices, centroid: [sx / n, sy / n], pixels, inner_along })
    }

    /// The median width of the slices at or beyond `along`: a head is wide over its length,
    /// a limb held out from the side (the sandfish's) over a few slices.
    fn median_width_beyond(&self, along: f64) -> f64 {
        median(&self.slices.iter().filter(|s| s.along >= along).map(|s| s.width).collect::<Vec<_>>())
    }
}

/// The length in cells of the run of occupied cells through `centre` (or through the occupied
/// cell nearest it, within two), single empty cells bridged; `None` where none is near.
fn run_through(row: &[bool], centre: usize) -> Option<usize> {
    let start = (0..=2).flat_map(|d| [centre.checked_sub(d), Some(centre + d)]).flatten().find(|&i| row.get(i) == Some(&true))?;
    let filled = |i: usize| row[i] || (i > 0 && i + 1 < row.len() && row[i - 1] && row[i + 1]);
    let (mut lo, mut hi) = (start, start);
    while lo > 0 && filled(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < row.len() && filled(hi + 1) {
        hi += 1;
    }
    Some(hi - lo + 1)
}
