//! The lamp's flicker: mains light at 100 or 120 Hz, filmed by a high-speed camera, brightens
//! and dims the whole field from frame to frame (the larval escape clip at 1000 fps: by 10 grey
//! levels, two noise σ, every 5 frames). Against one background the body's faint parts then
//! grow and shrink with the lamp. Whether a run flickers is measured once, from the sampled
//! frames' field levels; only a run that does has each frame's field level taken out (a steady
//! field's level is zero, and an estimate of it is only noise).

use crate::gray::{Gray, Rect};
use crate::threshold::percentile;
use serde::Serialize;

/// How far the sampled frames' field levels may spread (robust σ) before the run counts as
/// flickering, in the difference image's noise σ: a steady lamp's levels agree to a few
/// hundredths of it (each is a median over thousands of pixels).
const FLICKER_SPREAD_SIGMA: f32 = 0.25;

/// What the flicker survey measured and decided, for `tracking.json`.
#[derive(Clone, Debug, Serialize, Default)]
pub struct FlickerCheck {
    /// Each frame's field level is taken out.
    pub corrected: bool,
    /// The sampled frames' field levels: their robust σ (grey levels) and range.
    pub spread: f32,
    pub range: [f32; 2],
    pub why: String,
}

/// The sampled frames' field levels against `background` (each the median over a sparse grid,
/// every 7th pixel each way, of the signed differences under `low_threshold` in the field of
/// view: the field, not the body), and whether they spread by over a quarter of `noise_sigma`.
pub fn survey(samples: &[Gray], background: &Gray, sign: f32, fov: &[u8], low_threshold: f32, noise_sigma: f32) -> FlickerCheck {
    let mut levels: Vec<f32> = samples
        .iter()
        .filter_map(|s| {
            let mut field: Vec<f32> = (0..s.h)
                .step_by(7)
                .flat_map(|y| (0..s.w).step_by(7).map(move |x| y * s.w + x))
                .filter(|&i| fov[i] == 1)
                .map(|i| sign * (s.data[i] - background.data[i]))
                .filter(|d| *d < low_threshold)
                .collect();
            (!field.is_empty()).then(|| percentile(&mut field, 0.5))
        })
        .collect();
    if levels.is_empty() {
        return FlickerCheck { why: "no sampled frame to measure the field's level in".into(), ..Default::default() };
    }
    let mid = percentile(&mut levels.clone(), 0.5);
    let mut dev: Vec<f32> = levels.iter().map(|l| (l - mid).abs()).collect();
    let spread = 1.4826 * percentile(&mut dev, 0.5);
    levels.sort_by(f32::total_cmp);
    let range = [levels[0], levels[levels.len() - 1]];
    let corrected = spread > FLICKER_SPREAD_SIGMA * noise_sigma;
    let why = format!(
        "the field's level over {} sampled frames spreads by {spread:.2} grey levels (robust σ; {:.1} to {:.1}), {} {FLICKER_SPREAD_SIGMA} noise σ ({:.2}){}",
        levels.len(),
        range[0],
        range[1],
        if corrected { "over" } else { "within" },
        FLICKER_SPREAD_SIGMA * noise_sigma,
        if corrected { ": the lamp flickers, each frame's field level is taken out" } else { ": a steady lamp" }
    );
    FlickerCheck { corrected, spread, range, why }
}

/// A frame's field level in `diff` (its signed difference from the background over `roi`):
/// the median of the differences under `low_threshold` in the field of view, every third pixel
/// — close about the body, where the lamp's bands (a rolling shutter's) are what the body
/// sees. Zero where under 64 such pixels are sampled (a body filling its region).
pub fn field_level(diff: &[f32], roi: Rect, fov: &[u8], frame_w: usize, low_threshold: f32) -> f32 {
    let rw = roi.width();
    let mut field: Vec<f32> = diff
        .iter()
        .enumerate()
        .step_by(3)
        .filter(|(i, d)| **d < low_threshold && fov[(roi.y0 + i / rw) * frame_w + roi.x0 + i % rw] == 1)
        .map(|(_, d)| *d)
        .collect();
    if field.len() < 64 {
        return 0.0;
    }
    percentile(&mut field, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(w: usize, h: usize, level: f32, seed: u64) -> Gray {
        let mut state = seed | 1;
        let data = (0..w * h)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                level + ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) as f32 * 8.0
            })
            .collect();
        Gray { w, h, data }
    }

    /// Frames alternating 5 grey levels above and below the background flicker; the same
    /// frames at the background's level do not; the check says which.
    #[test]
    fn a_lamp_that_flickers_is_told_from_a_steady_one() {
        let (w, h) = (140, 140);
        let bg = Gray { w, h, data: vec![100.0; w * h] };
        let fov = vec![1u8; w * h];
        let flickering: Vec<Gray> = (0..12).map(|i| field(w, h, if i % 2 == 0 { 95.0 } else { 105.0 }, i + 1)).collect();
        let steady: Vec<Gray> = (0..12).map(|i| field(w, h, 100.0, i + 1)).collect();
        let f = survey(&flickering, &bg, -1.0, &fov, 20.0, 2.3);
        let s = survey(&steady, &bg, -1.0, &fov, 20.0, 2.3);
        assert!(f.corrected && f.spread > 4.0, "{f:?}");
        assert!(!s.corrected && s.spread < 0.3, "{s:?}");
    }
}
