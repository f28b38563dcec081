//! The bed's surface in a side view: the line where the image steps from the air above to the
//! sand below (sand attenuates the beam: darker in an x-ray, whichever polarity the run has, the
//! step is the image's one long horizontal edge).
//!
//! Per sampled frame and per column, the row of the largest step between the mean of the `d`
//! rows above and the `d` rows below, in the sign the frame's column-mean profile steps in; a
//! column counts where its step is at least a quarter of the frame's strongest (columns outside
//! an image intensifier's circle, black throughout, do not); per column the median row over the
//! frames where it counts (the body moves, the surface does not); then a line through the
//! columns by least squares, refitted without the columns more than three median absolute
//! deviations (and a pixel) from it.

use sandswim_core::line_fit::line_fit;
use sandswim_core::median::median;
use sandswim_ingest::{Frame, Pixels};

/// The surface: its row at column 0 and its slope (rows per column), in image pixels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SurfaceLine {
    pub row_at_0: f64,
    pub slope: f64,
    /// Columns that agree with the line within three pixels, over the columns with an edge.
    pub support: f64,
}

impl SurfaceLine {
    pub fn row_at(&self, x: f64) -> f64 {
        self.row_at_0 + self.slope * x
    }

    /// The depth (px, positive below) of image point (x, y), perpendicular to the line.
    pub fn depth_px(&self, x: f64, y: f64) -> f64 {
        (y - self.row_at(x)) / (1.0 + self.slope * self.slope).sqrt()
    }
}

/// Rows above and below a candidate row that its step compares.
const HALF: usize = 4;

fn grey(frame: &Frame, i: usize) -> f64 {
    match &frame.pixels {
        Pixels::Gray8(p) => f64::from(p[i]),
        Pixels::Gray16(p) => f64::from(p[i]),
    }
}

/// Each column's step row in one frame (None for a column whose step is weak; None for all
/// where the frame is too small).
fn column_steps(frame: &Frame) -> Option<Vec<Option<f64>>> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    if h < 2 * HALF + 2 || w == 0 {
        return None;
    }
    // The frame's polarity: whether its mean row profile falls or rises from the top down.
    let row_mean: Vec<f64> = (0..h).map(|y| (0..w).map(|x| grey(frame, y * w + x)).sum::<f64>() / w as f64).collect();
    let best_step = |col: &dyn Fn(usize) -> f64| -> (usize, f64) {
        let mut prefix = vec![0.0; h + 1];
        for y in 0..h {
            prefix[y + 1] = prefix[y] + col(y);
        }
        let mut best = (HALF, f64::NEG_INFINITY);
        for y in HALF..=h - HALF {
            let above = (prefix[y] - prefix[y - HALF]) / HALF as f64;
            let below = (prefix[y + HALF] - prefix[y]) / HALF as f64;
            if above - below > best.1 {
                best = (y, above - below);
            }
        }
        best
    };
    let (_, falls) = best_step(&|y| row_mean[y]);
    let (_, rises) = best_step(&|y| -row_mean[y]);
    let sign = if falls >= rises { 1.0 } else { -1.0 };
    let steps: Vec<(usize, f64)> = (0..w).map(|x| best_step(&|y| sign * grey(frame, y * w + x))).collect();
    let strongest = steps.iter().map(|s| s.1).fold(0.0, f64::max);
    // The step lies between rows y − 1 and y: its line is at y − 0.5 in pixel centres.
    Some(steps.iter().map(|&(y, step)| (strongest > 0.0 && step >= 0.25 * strongest).then_some(y as f64 - 0.5)).collect())
}

/// The surface line of a run from some of its frames, or why none was found.
pub fn surface_line(frames: &[Frame]) -> Result<SurfaceLine, String> {
    let per_frame: Vec<Vec<Option<f64>>> = frames.iter().filter_map(column_steps).collect();
    let w = per_frame.iter().map(Vec::len).min().unwrap_or(0);
    if per_frame.is_empty() || w < 2 {
        return Err("no frame to find the sand's surface in".into());
    }
    let rows: Vec<(f64, f64)> = (0..w)
        .filter_map(|x| {
            let mut at: Vec<f64> = per_frame.iter().filter_map(|f| f[x]).collect();
            (2 * at.len() >= per_frame.len() && !at.is_empty()).then(|| (x as f64, median(&mut at)))
        })
        .collect();
    if rows.len() * 5 < w {
        return Err(format!("no sand surface: only {} of {w} columns show a strong horizontal edge", rows.len()));
    }
    let (a, b) = line_fit(&rows).ok_or("the surface's columns do not fit a line")?;
    let mut residual: Vec<f64> = rows.iter().map(|&(x, y)| (y - (a + b * x)).abs()).collect();
    let cut = 3.0 * median(&mut residual) + 1.0;
    let kept: Vec<(f64, f64)> = rows.iter().copied().filter(|&(x, y)| (y - (a + b * x)).abs() <= cut).collect();
    let (a, b) = line_fit(&kept).ok_or("the surface's columns do not fit a line")?;
    let support = rows.iter().filter(|&&(x, y)| (y - (a + b * x)).abs() <= 3.0).count() as f64 / rows.len() as f64;
    if support < 0.5 {
        return Err(format!(
            "no sand surface: the image's strongest horizontal edge runs along a line in only {:.0} % of its columns (a side view needs the bed's surface in the frame)",
            100.0 * support
        ));
    }
    Ok(SurfaceLine { row_at_0: a, slope: b, support })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame with bright air above a tilted surface and darker sand below, a dark blob (the
    /// body) across part of it, and noise.
    fn frame(seed: u64, tilt: f64, invert: bool) -> Frame {
        let (w, h) = (160usize, 120usize);
        let mut s = seed;
        let mut px = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let noise = ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 30.0;
                let surface = 40.0 + tilt * x as f64;
                let mut v = if (y as f64) < surface { 200.0 } else { 120.0 };
                let bx = 20.0 + 10.0 * seed as f64;
                if (x as f64 - bx).abs() < 15.0 && (y as f64 - 60.0).abs() < 6.0 {
                    v = 60.0;
                }
                v += noise;
                px.push((if invert { 255.0 - v } else { v }).clamp(0.0, 255.0) as u8);
            }
        }
        Frame { index: seed as usize, t_s: 0.0, width: w as u32, height: h as u32, pixels: Pixels::Gray8(px) }
    }

    #[test]
    fn finds_a_tilted_surface_either_polarity() {
        for invert in [false, true] {
            let frames: Vec<Frame> = (0..5).map(|i| frame(i, 0.05, invert)).collect();
            let s = surface_line(&frames).unwrap();
            // Rows above 40 + 0.05 x are air: the edge lies between rows at 39.5 + 0.05 x, to
            // within the rounding of each column's edge to a whole row.
            assert!((s.slope - 0.05).abs() < 0.01 && (s.row_at(80.0) - (39.5 + 4.0) - 0.5).abs() < 1.0, "{s:?} (inverted {invert})");
            assert!(s.support > 0.9);
            assert!((s.depth_px(80.0, s.row_at(80.0) + 10.0) - 10.0 / (1.0 + s.slope * s.slope).sqrt()).abs() < 1e-9);
        }
    }

    #[test]
    fn a_frame_without_a_surface_is_refused() {
        let mut s = 7u64;
        let px: Vec<u8> = (0..160 * 120)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 56) as u8
            })
            .collect();
        let f = Frame { index: 0, t_s: 0.0, width: 160, height: 120, pixels: Pixels::Gray8(px) };
        let err = surface_line(&[f]).unwrap_err();
        assert!(err.contains("no sand surface"), "{err}");
    }
}
