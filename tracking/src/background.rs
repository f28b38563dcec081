//! Background model: the per-pixel temporal median of frames sampled across the run, so a
//! moving body leaves no ghost (it covers any pixel in fewer than half the samples).

use crate::gray::Gray;
use crate::threshold::select_nth;

/// Median of each pixel over `frames` (all the same size), by selection.
pub fn temporal_median(frames: &[Gray]) -> Gray {
    let n = frames.len();
    per_pixel(frames, |col| {
        let mid = n / 2;
        let at_mid = select_nth(col, mid);
        if n % 2 == 1 {
            at_mid
        } else {
            let lo = col[..mid].iter().cloned().fold(f32::MIN, f32::max);
            0.5 * (lo + at_mid)
        }
    })
}

/// Each pixel's values over `frames` reduced by `reduce` (which may reorder them), rows in
/// parallel.
fn per_pixel(frames: &[Gray], reduce: impl Fn(&mut [f32]) -> f32 + Sync) -> Gray {
    use rayon::prelude::*;
    let (w, h) = (frames[0].w, frames[0].h);
    let mut out = Gray::new(w, h);
    out.data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let mut col = vec![0f32; frames.len()];
        for (x, value) in row.iter_mut().enumerate() {
            for (c, f) in col.iter_mut().zip(frames) {
                *c = f.data[y * w + x];
            }
            *value = reduce(&mut col);
        }
    });
    out
}

/// The `q`-quantile of each pixel over `frames`: a low one (q ≈ 0.2) is a background a light
/// body must cover in 80 % of the frames to ghost, a high one the same for a dark body.
pub fn temporal_quantile(frames: &[Gray], q: f64) -> Gray {
    let k = ((frames.len() - 1) as f64 * q).round() as usize;
    per_pixel(frames, |col| select_nth(col, k))
}

/// Removes ghosts from a background: where a body covered a pixel in nearly every sample, the
/// temporal estimate keeps the body. The bed behind is smooth apart from fine grain texture, so
/// pixels that stand out from a coarse (16 px block median) version of the background by more
/// than 4 robust σ on the body's side (`sign`) take the coarse value. A ghost wider than a block
/// makes its own block median, so with `suspect` (1 where a body lay in much of the run, 2 in
/// most of it) each block's median is also taken without the suspect pixels (a block left with
/// too few takes the mean of its neighbours'); where that is lower by over 4 σ on the body's side
/// the block holds a ghost, takes the lower value, and its pixels at `suspect` 2 count as ghost
/// from 2 σ. Elsewhere the block keeps its full median, so a bed rightly seen behind a moving
/// body keeps its texture (a lower bar smooths that texture away: at 1 σ it cost moving bodies
/// 0.22 → 0.30 px, or low-contrast bodies a step of the contrast they hold to). Returns the
/// cleaned background and how many pixels were replaced.
pub fn deghost(bg: &Gray, sign: f32, fov: &[u8], suspect: Option<&[u8]>) -> (Gray, usize) {
    let (w, h) = (bg.w, bg.h);
    let b = 16usize;
    let (gw, gh) = (w.div_ceil(b), h.div_ceil(b));
    let mut grid = block_medians(bg, fov, b, |_| true);
    let mut smooth = interpolate(&grid, gw, gh, b, w, h);
    let sigma = {
        let mut resid: Vec<f32> =
            bg.data.iter().zip(&smooth).zip(fov).filter(|((_, s), f)| **f == 1 && s.is_finite()).map(|((a, s), _)| a - s).collect();
        crate::threshold::robust_sigma(&mut resid).max(1e-3)
    };
    let mut ghosted = vec![false; gw * gh];
    if let Some(suspect) = suspect {
        let clean = block_medians(bg, fov, b, |i| suspect[i] == 0);
        for ((g, c), gh) in grid.iter_mut().zip(&clean).zip(ghosted.iter_mut()) {
            if g.is_finite() && c.is_finite() && sign * (*g - c) > 4.0 * sigma {
                *g = *c;
                *gh = true;
            }
        }
    }
    if ghosted.contains(&true) {
        smooth = interpolate(&grid, gw, gh, b, w, h);
    }
    // Blocks mostly outside the field of view (NaN) are left alone.
    let limit =
        |i: usize| if ghosted[(i / w / b) * gw + (i % w) / b] && suspect.is_some_and(|s| s[i] >= 2) { 2.0 * sigma } else { 4.0 * sigma };
    let mut ghost: Vec<u8> =
        (0..w * h).map(|i| (fov[i] == 1 && smooth[i].is_finite() && sign * (bg.data[i] - smooth[i]) > limit(i)) as u8).collect();
    ghost = crate::morphology::dilate_r(&ghost, w, h, 2);
    let mut out = bg.clone();
    let mut n = 0;
    for i in 0..w * h {
        if ghost[i] == 1 && smooth[i].is_finite() {
            out.data[i] = smooth[i];
            n += 1;
        }
    }
    (out, n)
}

/// The bed without the bodies: the median of each 16 px block of `bg` over its pixels not
/// `suspect` (bodies lay there in half the samples or more; a block left with too few takes its
/// neighbours' mean), interpolated between block centres; outside the field `bg` as it is. No
/// grain texture, and no ghost of a body that never uncovered the core of its path.
pub fn bed_without(bg: &Gray, fov: &[u8], suspect: &[u8]) -> Gray {
    let b = 16usize;
    let (gw, gh) = (bg.w.div_ceil(b), bg.h.div_ceil(b));
    let smooth = interpolate(&block_medians(bg, fov, b, |i| suspect[i] == 0), gw, gh, b, bg.w, bg.h);
    let mut out = bg.clone();
    for (o, s) in out.data.iter_mut().zip(smooth) {
        if s.is_finite() {
            *o = s;
        }
    }
    out
}

/// The median of each `b`×`b` block of `bg` over its in-field pixels that `keep` (by index):
/// NaN for a block mostly outside the field; a block inside it with under a quarter of its
/// pixels kept takes the mean of its neighbours' ([`fill_inward`]).
fn block_medians(bg: &Gray, fov: &[u8], b: usize, keep: impl Fn(usize) -> bool) -> Vec<f32> {
    let (w, h) = (bg.w, bg.h);
    let (gw, gh) = (w.div_ceil(b), h.div_ceil(b));
    let mut grid = vec![0f32; gw * gh];
    let mut unknown = vec![false; gw * gh];
    let mut cell = Vec::with_capacity(b * b);
    for gy in 0..gh {
        for gx in 0..gw {
            cell.clear();
            let mut in_field = 0;
            for y in gy * b..((gy + 1) * b).min(h) {
                for x in gx * b..((gx + 1) * b).min(w) {
                    if fov[y * w + x] == 1 {
                        in_field += 1;
                        if keep(y * w + x) {
                            cell.push(bg.data[y * w + x]);
                        }
                    }
                }
            }
            grid[gy * gw + gx] = if in_field * 2 < b * b {
                f32::NAN
            } else if cell.len() * 4 < b * b {
                unknown[gy * gw + gx] = true;
                f32::NAN
            } else {
                let mid = cell.len() / 2;
                select_nth(&mut cell, mid)
            };
        }
    }
    fill_inward(&mut grid, &unknown, gw, gh, 1);
    grid
}

/// A `gw`×`gh` grid of `b`-pixel block values interpolated bilinearly between block centres
/// over a `w`×`h` image.
fn interpolate(grid: &[f32], gw: usize, gh: usize, b: usize, w: usize, h: usize) -> Vec<f32> {
    use rayon::prelude::*;
    let coarse = |x: usize, y: usize| -> f32 {
        let (fx, fy) = ((x as f32 + 0.5) / b as f32 - 0.5, (y as f32 + 0.5) / b as f32 - 0.5);
        // Both > −1: the cast's truncation (to 0 below 0) is `floor().max(0.0)`, without
        // libm's floorf per pixel.
        let (x0, y0) = (fx as usize, fy as usize);
        let (x1, y1) = ((x0 + 1).min(gw - 1), (y0 + 1).min(gh - 1));
        let (tx, ty) = ((fx - x0 as f32).clamp(0.0, 1.0), (fy - y0 as f32).clamp(0.0, 1.0));
        let g = |a: usize, c: usize| grid[c * gw + a];
        (g(x0, y0) * (1.0 - tx) + g(x1, y0) * tx) * (1.0 - ty) + (g(x0, y1) * (1.0 - tx) + g(x1, y1) * tx) * ty
    };
    let mut out = vec![0f32; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| row.iter_mut().enumerate().for_each(|(x, o)| *o = coarse(x, y)));
    out
}

/// Fills the unknown values of a `w`×`h` grid from the known ones around them, from the edge of
/// each unknown region inward: each takes the mean of the known, finite values in its
/// (2r+1)² window, then counts as known. Values with no known one anywhere stay as they were.
/// Returns how many were filled.
fn fill_inward(values: &mut [f32], unknown: &[bool], w: usize, h: usize, r: usize) -> usize {
    let mut known: Vec<bool> = unknown.iter().map(|&u| !u).collect();
    let mut todo: Vec<usize> = (0..w * h).filter(|&i| !known[i]).collect();
    let mut filled = 0;
    while !todo.is_empty() {
        // This layer: the unknown values with a known one in their window, from the values
        // known before it.
        let layer: Vec<(usize, f32)> = todo
            .iter()
            .filter_map(|&i| {
                let (x, y) = (i % w, i / w);
                let (mut sum, mut n) = (0f32, 0u32);
                for yy in y.saturating_sub(r)..(y + r + 1).min(h) {
                    for xx in x.saturating_sub(r)..(x + r + 1).min(w) {
                        let v = values[yy * w + xx];
                        if known[yy * w + xx] && v.is_finite() {
                            sum += v;
                            n += 1;
                        }
                    }
                }
                (n > 0).then(|| (i, sum / n as f32))
            })
            .collect();
        if layer.is_empty() {
            break;
        }
        for &(i, v) in &layer {
            values[i] = v;
            known[i] = true;
        }
        filled += layer.len();
        todo.retain(|&i| !known[i]);
    }
    filled
}

/// Fills the pixels of `bg` flagged in `unknown` (a body covered them in nearly every sample:
/// the samples hold no view of the bed there) from the known pixels around them, from the edge
/// of each unknown region inward, each from the mean of the known pixels in its 5×5 window
/// (`fill_inward`). The bed behind a body is smooth apart from its grain texture, which the
/// fill leaves out. Returns how many pixels were filled.
pub fn inpaint(bg: &mut Gray, unknown: &[u8]) -> usize {
    let unknown: Vec<bool> = unknown.iter().map(|&u| u == 1).collect();
    fill_inward(&mut bg.data, &unknown, bg.w, bg.h, 2)
}

/// Indices of `k` frames spread evenly over `n`.
pub fn sample_indices(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    (0..k).map(|i| (i * (n - 1)) / (k - 1)).collect()
}

/// Frames taken every (length hint / `k`)-th, thinned to `k` spread evenly where over twice as
/// many came (a run whose length was not known ahead).
pub fn thin_samples<T: Clone>(taken: Vec<T>, k: usize) -> Vec<T> {
    if taken.len() <= 2 * k {
        return taken;
    }
    sample_indices(taken.len(), k).into_iter().map(|i| taken[i].clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_ignores_a_passing_object() {
        let frames: Vec<Gray> = (0..9)
            .map(|t| {
                let mut g = Gray::new(10, 1);
                g.data.iter_mut().for_each(|v| *v = 50.0);
                g.data[t] = 200.0; // an object moving one pixel per frame
                g
            })
            .collect();
        let m = temporal_median(&frames);
        assert!(m.data.iter().all(|&v| v == 50.0));
        assert_eq!(sample_indices(100, 5), vec![0, 24, 49, 74, 99]);
    }

    #[test]
    fn inpainting_fills_an_unseen_patch_from_around_it() {
        // A bed shaded along x, an unseen 6×6 patch holding a ghost at 200.
        let (w, h) = (20, 16);
        let mut g = Gray::new(w, h);
        let mut unknown = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let inside = (7..13).contains(&x) && (5..11).contains(&y);
                g.data[y * w + x] = if inside { 200.0 } else { 50.0 + x as f32 };
                unknown[y * w + x] = inside as u8;
            }
        }
        assert_eq!(inpaint(&mut g, &unknown), 36);
        for y in 5..11 {
            for x in 7..13 {
                let v = g.data[y * w + x];
                assert!((v - (50.0 + x as f32)).abs() < 3.0, "({x}, {y}): {v}");
            }
        }
        assert_eq!(g.data[0], 50.0, "known pixels are left alone");
    }
}
