//! Which background a run gets, and why: a survey of frames sampled across the run against the
//! field's large-scale level ([`crate::spatial_background`], which no body narrower than its
//! scale enters, moving or not) finds the body's polarity, its width and how much it moves.
//!
//! - **temporal** (each pixel's median over the samples, the body masked out: keeps the field's
//!   texture) where the body moves: its pixels are covered in under half the samples;
//! - **spatial** where it holds station (flow tanks, treadmills, head-fixed preparations, an
//!   animal resting): a temporal median would keep the body itself, so the temporal estimate
//!   also masks out each sample's body as found against the large-scale level, and fills the
//!   pixels the body never uncovers from the field around them (the field's fixed texture —
//!   scratches, speckle, sand grains — kept wherever the body ever uncovers it);
//! - **none** (the field's median level) where it holds station on a flat field (backlit
//!   footage), whose large-scale level varies by under two noise σ;
//! - or what `run.toml` says (`background = "temporal" | "spatial" | "none" | "FILE"`).

use crate::components::label;
use crate::gray::Gray;
use crate::polarity::{detect, PolarityEvidence};
use crate::spatial_background::spatial_background;
use crate::threshold::{robust_sigma, select_nth};
use serde::Serialize;

/// What the survey measured and what was chosen, for `tracking.json` and `inspect`.
#[derive(Clone, Debug, Serialize, Default)]
pub struct BackgroundPlan {
    /// `temporal`, `spatial`, `none` or `file`.
    pub kind: String,
    /// Why: run.toml's word, or the measurement that decided.
    pub why: String,
    /// Of the body's pixels in a sample, the fraction covered by the body in over half the
    /// samples (median over samples): near 1 for a body that holds station.
    pub held_fraction: Option<f64>,
    /// The body's width from the survey (px).
    pub body_width_px: Option<f64>,
    /// The scale (px) of the large-scale level the bodies were found against.
    pub scale_px: Option<usize>,
    /// The field's large-scale spread (98th − 2nd percentile of the spatial estimate) in noise σ.
    pub field_spread_sigma: Option<f64>,
}

/// The survey's findings.
pub struct Survey {
    /// The field's large-scale level (which no body narrower than its scale enters, moving or
    /// still) the bodies were found against.
    pub level: Gray,
    /// Its scale (px): a quarter of the frame's shorter side, 24 to 128 px.
    pub scale_px: usize,
    pub polarity: PolarityEvidence,
    pub held_fraction: f64,
    pub body_width_px: f64,
    pub field_spread_sigma: f64,
    pub noise_sigma: f32,
}

/// A body's pixels covered in over half the samples, above which the body holds station.
const HELD: f64 = 0.5;

/// Surveys `samples` inside `fov`: polarity (`forced` where run.toml gives it, else detected,
/// `default_sign` where too even), the body's width and how much it holds station.
pub fn survey(samples: &[Gray], median: &Gray, fov: &[u8], forced: Option<f32>, default_sign: f32) -> Survey {
    let (w, h) = (samples[0].w, samples[0].h);
    let first_scale = (w.min(h) / 4).clamp(24, 128);
    let level = spatial_background(median, first_scale, Some(fov));
    let mut polarity = detect(samples, median, &level, fov, default_sign);
    if let Some(sign) = forced {
        polarity.sign = sign;
        polarity.detected = false;
    }
    let sign = polarity.sign;
    // Sixteen samples at most: each one's body against the large-scale level.
    let picked: Vec<Gray> = samples.iter().step_by(samples.len().div_ceil(16).max(1)).cloned().collect();
    let (noise, masks): (Vec<f32>, Vec<Option<Vec<u8>>>) = bodies(&picked, &level, fov, sign).into_iter().unzip();
    let n = picked.len();
    let mut covered = vec![0u16; w * h];
    for m in masks.iter().flatten() {
        for (c, &v) in covered.iter_mut().zip(m) {
            *c += v as u16;
        }
    }
    let mut held: Vec<f64> = masks
        .iter()
        .flatten()
        .map(|m| {
            let (mut body, mut kept) = (0usize, 0usize);
            for (&v, &c) in m.iter().zip(&covered) {
                if v == 1 {
                    body += 1;
                    kept += (2 * c as usize > n) as usize;
                }
            }
            kept as f64 / body.max(1) as f64
        })
        .collect();
    let mut widths: Vec<f64> = masks.iter().flatten().map(|m| width_of(m, w, h)).collect();
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let noise_sigma = {
        let mut v: Vec<f64> = noise.iter().map(|&s| s as f64).collect();
        med(&mut v) as f32
    };
    let mut inside: Vec<f32> = level.data.iter().zip(fov).filter(|(_, &f)| f == 1).map(|(v, _)| *v).collect();
    let spread = if inside.is_empty() {
        0.0
    } else {
        let n = inside.len() - 1;
        select_nth(&mut inside, n * 98 / 100) - select_nth(&mut inside, n * 2 / 100)
    };
    Survey {
        level,
        scale_px: first_scale,
        polarity,
        held_fraction: med(&mut held),
        body_width_px: med(&mut widths),
        field_spread_sigma: (spread / noise_sigma.max(1e-3)) as f64,
        noise_sigma,
    }
}

/// Each sample's noise σ (of its difference from `level`, from every third pixel inside the
/// field: as sure, and a third of the selection) and its strongest body-like blob above 4 σ,
/// grown by a pixel.
fn bodies(samples: &[Gray], level: &Gray, fov: &[u8], sign: f32) -> Vec<(f32, Option<Vec<u8>>)> {
    use rayon::prelude::*;
    let (w, h) = (level.w, level.h);
    samples
        .par_iter()
        .map(|s| {
            let d: Vec<f32> = s.data.iter().zip(&level.data).map(|(a, b)| sign * (a - b)).collect();
            let mut inside: Vec<f32> = d.iter().zip(fov).step_by(3).filter(|(_, &f)| f == 1).map(|(v, _)| *v).collect();
            let sigma = robust_sigma(&mut inside).max(1e-3);
            (sigma, body_mask(&d, fov, w, h, 4.0 * sigma))
        })
        .collect()
}

impl Survey {
    /// Every sample's body against the large-scale level, grown by 4 px (empty where none):
    /// what a still body hides, for the spatial background.
    pub fn body_masks(&self, samples: &[Gray], fov: &[u8]) -> Vec<Vec<u8>> {
        let (w, h) = (self.level.w, self.level.h);
        use rayon::prelude::*;
        bodies(samples, &self.level, fov, self.polarity.sign)
            .into_par_iter()
            .map(|(_, m)| m.map_or_else(|| vec![0u8; w * h], |m| crate::morphology::dilate_r(&m, w, h, 3)))
            .collect()
    }

    /// `auto`'s choice: `temporal`, `spatial` or `none`, with the reason.
    pub fn choose(&self) -> (&'static str, String) {
        let held = self.held_fraction;
        if held <= HELD {
            (
                "temporal",
                format!(
                    "the body moves: {:.0} % of its pixels are covered in over half the samples (a temporal median holds it from {:.0} %)",
                    100.0 * held,
                    100.0 * HELD
                ),
            )
        } else if self.field_spread_sigma < 2.0 {
            (
                "none",
                format!(
                    "the body holds station ({:.0} % of its pixels covered in over half the samples) on a flat field (its \
                large-scale level varies by {:.1} noise σ)",
                    100.0 * held,
                    self.field_spread_sigma
                ),
            )
        } else {
            (
                "spatial",
                format!(
                    "the body holds station: {:.0} % of its pixels are covered in over half the samples, so a temporal median \
                would hold the body itself",
                    100.0 * held
                ),
            )
        }
    }
}

/// The sample's most body-like blob above `bar` (at least 12 px, at most a quarter of the field;
/// [`crate::blob_shape::BlobShape::score`]), grown by a pixel; `None` without one.
fn body_mask(d: &[f32], fov: &[u8], w: usize, h: usize, bar: f32) -> Option<Vec<u8>> {
    let mask: Vec<u8> = d.iter().zip(fov).map(|(v, &f)| (f == 1 && *v > bar) as u8).collect();
    let mask = crate::morphology::close(&mask, w, h);
    let (labels, comps) = label(&mask, w, h);
    let best = crate::blob_shape::blob_shapes(&labels, w, &comps, d)
        .into_iter()
        .filter(|c| c.area >= 12 && c.area * 4 <= w * h)
        .max_by(|a, b| a.score().total_cmp(&b.score()))?;
    let m: Vec<u8> = labels.iter().map(|&l| (l == best.label) as u8).collect();
    Some(crate::morphology::dilate(&m, w, h))
}

/// A mask's width: its area over its length, the length taken as the longer side of its box
/// (short of a bent body's arc, so the width is on the wide side).
fn width_of(m: &[u8], w: usize, h: usize) -> f64 {
    let (mut x0, mut x1, mut y0, mut y1, mut area) = (w, 0, h, 0, 0usize);
    for (i, &v) in m.iter().enumerate() {
        if v == 1 {
            let (x, y) = (i % w, i / w);
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            area += 1;
        }
    }
    if area == 0 {
        return 0.0;
    }
    area as f64 / ((x1 - x0).max(y1 - y0) + 1) as f64
}
