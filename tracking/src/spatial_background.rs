//! A background from one image itself: the field's large-scale level, which a body narrower than
//! the estimate's scale cannot enter. Each node of a grid `scale / 2` apart takes a clipped median
//! of the `scale`-wide window around it (pixels more than 3 robust σ from the window's median
//! dropped, twice, so a body covering up to about half the window does not pull it), and the
//! nodes are interpolated bilinearly. For bodies that hold station (flow tanks, head-fixed
//! preparations), where a temporal median keeps the body itself.

use crate::gray::Gray;
use crate::threshold::robust_sigma;

/// The large-scale level of `img` at `scale` px (see the module's text). `inside` marks the
/// pixels that count (the field of view); windows with none of them take their neighbours'.
pub fn spatial_background(img: &Gray, scale: usize, inside: Option<&[u8]>) -> Gray {
    let (w, h) = (img.w, img.h);
    let cell = (scale / 2).max(2);
    // Grid nodes at cell centres, every `cell` px, covering the image.
    let (gw, gh) = (w.div_ceil(cell), h.div_ceil(cell));
    let half = scale as f64 / 2.0;
    let mut grid = vec![f32::NAN; gw * gh];
    let mut window: Vec<f32> = Vec::with_capacity(scale * scale);
    for gy in 0..gh {
        for gx in 0..gw {
            let (cx, cy) = ((gx as f64 + 0.5) * cell as f64, (gy as f64 + 0.5) * cell as f64);
            let (x0, x1) = ((cx - half).max(0.0) as usize, ((cx + half) as usize).min(w));
            let (y0, y1) = ((cy - half).max(0.0) as usize, ((cy + half) as usize).min(h));
            window.clear();
            for y in y0..y1 {
                let row = &img.data[y * w + x0..y * w + x1];
                match inside {
                    Some(m) => window.extend(row.iter().zip(&m[y * w + x0..y * w + x1]).filter(|(_, &i)| i == 1).map(|(v, _)| *v)),
                    None => window.extend_from_slice(row),
                }
            }
            if window.len() >= 8 {
                grid[gy * gw + gx] = clipped_median(&mut window);
            }
        }
    }
    fill_missing(&mut grid, gw, gh);
    let mut out = Gray::new(w, h);
    for y in 0..h {
        let fy = ((y as f32 + 0.5) / cell as f32 - 0.5).clamp(0.0, (gh - 1) as f32);
        let (y0, ty) = (fy.floor() as usize, fy - fy.floor());
        let y1 = (y0 + 1).min(gh - 1);
        for x in 0..w {
            let fx = ((x as f32 + 0.5) / cell as f32 - 0.5).clamp(0.0, (gw - 1) as f32);
            let (x0, tx) = (fx.floor() as usize, fx - fx.floor());
            let x1 = (x0 + 1).min(gw - 1);
            let g = |a: usize, b: usize| grid[b * gw + a];
            out.data[y * w + x] = (g(x0, y0) * (1.0 - tx) + g(x1, y0) * tx) * (1.0 - ty) + (g(x0, y1) * (1.0 - tx) + g(x1, y1) * tx) * ty;
        }
    }
    out
}

/// The median of `v` after dropping, twice, the values more than 3 robust σ from the median:
/// the level of the field under a body that covers a minority of the values.
pub fn clipped_median(v: &mut Vec<f32>) -> f32 {
    let mut m = median(v);
    for _ in 0..2 {
        let mut dev: Vec<f32> = v.clone();
        let s = robust_sigma(&mut dev).max(1e-3);
        let before = v.len();
        v.retain(|x| (x - m).abs() <= 3.0 * s);
        if v.is_empty() {
            return m;
        }
        m = median(v);
        if v.len() == before {
            break;
        }
    }
    m
}

fn median(v: &mut [f32]) -> f32 {
    crate::threshold::select_nth(v, v.len() / 2)
}

/// Grid nodes with no value take the mean of their known neighbours, layer by layer; a grid
/// with none known takes 0.
fn fill_missing(grid: &mut [f32], gw: usize, gh: usize) {
    loop {
        let todo: Vec<usize> = (0..grid.len()).filter(|&i| grid[i].is_nan()).collect();
        if todo.is_empty() {
            return;
        }
        let layer: Vec<(usize, f32)> = todo
            .iter()
            .filter_map(|&i| {
                let (x, y) = (i % gw, i / gw);
                let mut acc = (0f32, 0u32);
                for yy in y.saturating_sub(1)..(y + 2).min(gh) {
                    for xx in x.saturating_sub(1)..(x + 2).min(gw) {
                        let v = grid[yy * gw + xx];
                        if v.is_finite() {
                            acc = (acc.0 + v, acc.1 + 1);
                        }
                    }
                }
                (acc.1 > 0).then(|| (i, acc.0 / acc.1 as f32))
            })
            .collect();
        if layer.is_empty() {
            grid.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        for (i, v) in layer {
            grid[i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dark bar 8 px wide across a field shaded from 150 to 200: the estimate at 48 px follows
    /// the shading and does not see the bar, so the difference holds the bar alone.
    #[test]
    fn a_narrow_body_does_not_enter_the_estimate() {
        let (w, h) = (160, 96);
        let mut g = Gray::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let field = 150.0 + 50.0 * x as f32 / w as f32 + ((x * 7 + y * 13) % 5) as f32;
                let bar = (44..52).contains(&y) && (20..140).contains(&x);
                g.data[y * w + x] = if bar { field - 60.0 } else { field };
            }
        }
        let bg = spatial_background(&g, 48, None);
        for (x, y) in [(80, 47), (30, 10), (150, 90), (100, 60)] {
            let field = 150.0 + 50.0 * x as f32 / w as f32 + 2.0;
            assert!((bg.data[y * w + x] - field).abs() < 3.0, "({x}, {y}): {} against {field}", bg.data[y * w + x]);
        }
    }

    #[test]
    fn clipping_drops_a_minority() {
        let mut v: Vec<f32> = (0..100).map(|i| if i < 40 { 20.0 } else { 100.0 + (i % 3) as f32 }).collect();
        let m = clipped_median(&mut v);
        assert!((m - 101.0).abs() <= 1.0, "{m}");
    }
}
