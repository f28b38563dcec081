//! Marker tracking: compact blobs of the marker's contrast (the robot's mast balls overhead,
//! opaque beads in x-ray), sub-pixel centroids weighted by contrast, associated over time by
//! least total displacement; a marker not found in a frame is a gap, flagged, never filled.

use crate::components::label;
use crate::gray::Gray;
use crate::segmentation::Segmenter;

#[derive(Clone, Debug, PartialEq)]
pub struct MarkerHit {
    pub x: f64,
    pub y: f64,
    pub area: usize,
}

/// Blobs that differ from the background in a frame, largest first, with the centroid of the
/// blob's area. A lit ball is brighter than the ground on its lit side and may be darker on its
/// shadow side: both count, so the centroid is the ball's centre, not its highlight.
pub fn find_markers(seg: &Segmenter, frame: &Gray, max: usize) -> Vec<MarkerHit> {
    let (w, h) = (seg.w, seg.h);
    let mut mask = vec![0u8; w * h];
    let mut diff = vec![0f32; w * h];
    for i in 0..w * h {
        let d = (frame.data[i] - seg.background.data[i]).abs();
        diff[i] = d;
        mask[i] = (d > seg.threshold.max(5.0 * seg.noise_sigma) && seg.fov[i] == 1) as u8;
    }
    let mask = crate::morphology::close(&mask, w, h);
    let (labels, comps) = label(&mask, w, h);
    let mut hits: Vec<MarkerHit> = comps
        .iter()
        .filter(|c| c.area >= 12)
        .take(max)
        .map(|c| {
            let (mut m0, mut mx, mut my) = (0.0f64, 0.0f64, 0.0f64);
            for y in c.y0..=c.y1 {
                for x in c.x0..=c.x1 {
                    if labels[y * w + x] == c.label {
                        m0 += 1.0;
                        mx += x as f64;
                        my += y as f64;
                    }
                }
            }
            MarkerHit { x: mx / m0, y: my / m0, area: c.area }
        })
        .collect();
    hits.sort_by_key(|h| std::cmp::Reverse(h.area));
    hits
}

/// Assigns `hits` to the `prev` positions of `n` named markers by least total squared
/// displacement (all permutations: n is small); `None` where a marker is missing.
pub fn associate(prev: &[Option<[f64; 2]>], hits: &[MarkerHit]) -> Vec<Option<[f64; 2]>> {
    let n = prev.len();
    let mut best: (f64, Vec<Option<usize>>) = (f64::MAX, vec![None; n]);
    // The search state travels as arguments: a recursive helper, not an API.
    #[allow(clippy::too_many_arguments)]
    fn rec(
        i: usize,
        n: usize,
        used: &mut Vec<bool>,
        cur: &mut Vec<Option<usize>>,
        prev: &[Option<[f64; 2]>],
        hits: &[MarkerHit],
        cost: f64,
        best: &mut (f64, Vec<Option<usize>>),
    ) {
        if i == n {
            // Prefer assigning more markers: a missing one costs as much as a large jump.
            if cost < best.0 {
                *best = (cost, cur.clone());
            }
            return;
        }
        cur[i] = None;
        rec(i + 1, n, used, cur, prev, hits, cost + 1e6, best);
        for (j, h) in hits.iter().enumerate() {
            if used[j] {
                continue;
            }
            let c = match prev[i] {
                Some(p) => (p[0] - h.x).powi(2) + (p[1] - h.y).powi(2),
                None => 0.0,
            };
            used[j] = true;
            cur[i] = Some(j);
            rec(i + 1, n, used, cur, prev, hits, cost + c, best);
            used[j] = false;
        }
        cur[i] = None;
    }
    rec(0, n, &mut vec![false; hits.len()], &mut vec![None; n], prev, hits, 0.0, &mut best);
    best.1.iter().map(|o| o.map(|j| [hits[j].x, hits[j].y])).collect()
}
