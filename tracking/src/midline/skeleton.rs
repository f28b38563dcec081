//! Skeleton mid-line: Zhang–Suen thinning of the mask [Zhang & Suen 1984, CACM 27:236], the
//! longest path through the skeleton (spurs drop out), smoothing, tips found along the axis.

use super::{half_width, polyline_length, refine_tips, resample, smooth, Midline, MidlineExtractor};
use crate::segmentation::Segmentation;
use std::collections::VecDeque;

pub struct Skeleton;

/// Thins a 0/1 mask in place to a one-pixel-wide skeleton.
pub fn thin(m: &mut [u8], w: usize, h: usize) {
    let mut changed = true;
    let mut kill = Vec::new();
    while changed {
        changed = false;
        for pass in 0..2 {
            kill.clear();
            for y in 1..h.saturating_sub(1) {
                for x in 1..w.saturating_sub(1) {
                    if m[y * w + x] == 0 {
                        continue;
                    }
                    let p = |dx: isize, dy: isize| m[(y as isize + dy) as usize * w + (x as isize + dx) as usize] as u32;
                    let n = [p(0, -1), p(1, -1), p(1, 0), p(1, 1), p(0, 1), p(-1, 1), p(-1, 0), p(-1, -1)];
                    let b: u32 = n.iter().sum();
                    if !(2..=6).contains(&b) {
                        continue;
                    }
                    let a = (0..8).filter(|&i| n[i] == 0 && n[(i + 1) % 8] == 1).count();
                    if a != 1 {
                        continue;
                    }
                    let ok = if pass == 0 {
                        n[0] * n[2] * n[4] == 0 && n[2] * n[4] * n[6] == 0
                    } else {
                        n[0] * n[2] * n[6] == 0 && n[0] * n[4] * n[6] == 0
                    };
                    if ok {
                        kill.push(y * w + x);
                    }
                }
            }
            for &i in &kill {
                m[i] = 0;
            }
            changed |= !kill.is_empty();
        }
    }
}

/// Breadth-first distances over skeleton pixels from `start`; returns (farthest, parents).
fn bfs(m: &[u8], w: usize, h: usize, start: usize) -> (usize, Vec<usize>) {
    let mut parent = vec![usize::MAX; w * h];
    let mut q = VecDeque::new();
    parent[start] = start;
    q.push_back(start);
    let mut last = start;
    while let Some(i) = q.pop_front() {
        last = i;
        let (x, y) = ((i % w) as isize, (i / w) as isize);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (nx, ny) = (x + dx, y + dy);
                if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if m[j] == 1 && parent[j] == usize::MAX {
                    parent[j] = i;
                    q.push_back(j);
                }
            }
        }
    }
    (last, parent)
}

impl MidlineExtractor for Skeleton {
    fn extract(&mut self, seg: &Segmentation, threshold: f32, _prev: Option<&Midline>, k: usize) -> Option<Midline> {
        // Thinned on the mask's box and a pixel round it (the same skeleton as over the whole
        // region, whose other pixels are unset: a sampled frame is segmented over all of it).
        let crop = crate::morphology::bounding_box(&seg.mask, seg.w(), seg.h())?.grow(1, seg.w(), seg.h());
        let (w, h) = (crop.width(), crop.height());
        let mut m = crate::morphology::crop(&seg.mask, seg.w(), crop);
        thin(&mut m, w, h);
        let start = m.iter().position(|&v| v == 1)?;
        let (a, _) = bfs(&m, w, h, start);
        let (b, parent) = bfs(&m, w, h, a);
        let mut path = Vec::new();
        let mut i = b;
        let (x0, y0) = (seg.roi.x0 + crop.x0, seg.roi.y0 + crop.y0);
        loop {
            path.push([(i % w + x0) as f64, (i / w + y0) as f64]);
            if i == a {
                break;
            }
            i = parent[i];
        }
        if path.len() < 5 {
            return None;
        }
        // Smooth the pixel staircase, then drop a few end pixels (thinning rounds the ends off)
        // before finding the tips along the axis.
        let _ = threshold;
        let path = smooth(&resample(&path, path.len()), 3);
        let path = refine_tips(seg, &path, half_width(seg, polyline_length(&path)));
        Some(Midline { points: resample(&path, k), quality: 1.0 })
    }
}
