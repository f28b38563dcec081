//! Segmentation: background subtraction with the body's contrast polarity (flat-fielded for the
//! mid-lines after thresholding: an intensifier's vignetting scales the body's contrast with its place in the
//! field, so an unnormalised difference moves the found snout as the animal crosses the field),
//! the intensifier's circular field masked out, a threshold between noise and body, closing, and the body blob
//! chosen with temporal continuity (not merely the largest), broken masks rejoined along the body.

use crate::background::{bed_without, deghost, inpaint, temporal_median, temporal_quantile};
use crate::background_choice::{survey, BackgroundPlan};
use crate::blob_shape::blob_shapes;
use crate::components::{label, Component};
use crate::flicker::FlickerCheck;
use crate::gray::{Gray, Rect};
use crate::morphology::{close, close_r, dilate, fill_holes};
use crate::polarity::PolarityEvidence;
use crate::threshold::{percentile, robust_sigma};
use sandswim_core::Flags;
use sandswim_ingest::run_config::{BackgroundChoice, Polarity};
use sandswim_ingest::View;

/// What one run's frames share: background, polarity, field of view, threshold.
#[derive(Clone, Debug)]
pub struct Segmenter {
    pub w: usize,
    pub h: usize,
    pub background: Gray,
    /// Flat-field gain per pixel: the background's median over its local mean (clamped to
    /// 0.25–4), so the difference is the body's contrast relative to the shading of the field,
    /// in the grey levels of a median pixel.
    pub gain: Vec<f32>,
    /// +1: the body is lighter than the background; −1: darker.
    pub sign: f32,
    /// 1 inside the usable field of view.
    pub fov: Vec<u8>,
    /// 1 on the field's edge band (a blob touching it is cut by the field).
    pub fov_edge: Vec<u8>,
    /// Noise of the smoothed difference image (grey levels).
    pub noise_sigma: f32,
    /// Typical body contrast of the smoothed difference image.
    pub peak: f32,
    pub threshold: f32,
    /// The mask's lower level: pixels above it belong to a blob that has pixels above
    /// `threshold` (hysteresis), so a faint part of the body (a larva's thin tail behind its
    /// dark eyes) stays joined to the strong part that found it. `threshold` itself unless the
    /// run's bodies have faint parts (`Segmenter::with_faint_parts`).
    pub low_threshold: f32,
    pub polarity_note: String,
    /// The background used and why.
    pub plan: BackgroundPlan,
    /// The polarity survey's evidence.
    pub polarity: Option<PolarityEvidence>,
    /// Whether the lamp flickers (each frame's field level then taken out), and why.
    pub flicker: FlickerCheck,
}

fn is_xray(view: View) -> bool {
    matches!(view, View::XrayDorsal | View::XraySagittal)
}

/// The usable field of view: in an x-ray view, the intensifier's circle (background far darker
/// than its median is outside it) less saturated pixels, eroded by 3 px; a camera's frame is
/// usable throughout (its border is the frame's own, tested apart).
fn field_of_view(background: &Gray, view: View) -> Vec<u8> {
    let (w, h) = (background.w, background.h);
    if !is_xray(view) {
        return vec![1u8; w * h];
    }
    let mut sorted: Vec<f32> = background.data.clone();
    let med = percentile(&mut sorted, 0.5);
    let fov: Vec<u8> = background.data.iter().map(|&v| (v > 0.25 * med && v < 250.0) as u8).collect();
    crate::morphology::erode_r(&fov, w, h, 3)
}

/// One frame's segmentation, in the coordinates of `roi`.
#[derive(Clone, Debug)]
pub struct Segmentation {
    pub roi: Rect,
    /// Smoothed, polarity-signed difference from the background, flat-fielded (times
    /// [`Segmenter::gain`]): the body's contrast relative to the field's shading, so a profile
    /// across the body is not tilted by vignetting (which would move every centre towards the
    /// brighter side of the field). The threshold is applied before the gain.
    pub diff: Vec<f32>,
    /// The chosen body (pieces rejoined), 0/1.
    pub mask: Vec<u8>,
    /// The chosen blob in image coordinates (area, box, centroid).
    pub body: Option<Component>,
    pub flags: Flags,
    /// The noise σ of `diff` (grey levels; the run's): where a sum across the body stops
    /// standing out of it.
    pub noise_sigma: f32,
    /// The run's body has faint parts (a larva's tail: the mask's level was lowered for them,
    /// `Segmenter::low_threshold`): a tip search follows a thin part past where the mass across
    /// the body's width has fallen into its noise.
    pub faint_parts: bool,
}

impl Segmentation {
    /// The mask in whole-image coordinates.
    pub fn mask_full(&self, w: usize, h: usize) -> Vec<u8> {
        let mut m = vec![0u8; w * h];
        for y in 0..self.h() {
            let row = (self.roi.y0 + y) * w + self.roi.x0;
            m[row..row + self.w()].copy_from_slice(&self.mask[y * self.w()..(y + 1) * self.w()]);
        }
        m
    }

    pub fn w(&self) -> usize {
        self.roi.width()
    }
    /// Whether the image point (rounded to its pixel) lies in the body's mask.
    pub fn in_mask(&self, x: f64, y: f64) -> bool {
        let (lx, ly) = ((x - self.roi.x0 as f64).round(), (y - self.roi.y0 as f64).round());
        lx >= 0.0
            && ly >= 0.0
            && (lx as usize) < self.w()
            && (ly as usize) < self.h()
            && self.mask[ly as usize * self.w() + lx as usize] == 1
    }
    pub fn h(&self) -> usize {
        self.roi.height()
    }
    /// The smoothed, flat-fielded difference at a sub-pixel image point.
    ///
    /// The model's cross-sections sample here tens of thousands of times a frame, so the
    /// conversions go through `i32` (one instruction each way on x86-64; `usize`'s take
    /// several) and the floor is a truncation (no call to `floor`: no SSE4.1 in the baseline
    /// target). A region is far under 2³¹ px, and both coordinates are ≥ 0 where it matters.
    pub fn diff_at(&self, x: f64, y: f64) -> f64 {
        let (w, h) = (self.w(), self.h());
        let (lx, ly) = (x - self.roi.x0 as i32 as f64, y - self.roi.y0 as i32 as f64);
        if !(lx >= 0.0 && ly >= 0.0 && lx <= (w - 1) as i32 as f64 && ly <= (h - 1) as i32 as f64) {
            return 0.0;
        }
        let (xi, yi) = (lx as i32, ly as i32);
        let (fx, fy) = ((lx - xi as f64) as f32, (ly - yi as f64) as f32);
        let (x0, y0) = (xi as usize, yi as usize);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let d = &self.diff;
        let top = d[y0 * w + x0] * (1.0 - fx) + d[y0 * w + x1] * fx;
        let bottom = d[y1 * w + x0] * (1.0 - fx) + d[y1 * w + x1] * fx;
        (top * (1.0 - fy) + bottom * fy) as f64
    }
}

/// Continuity from the previous frame.
#[derive(Clone, Debug, Default)]
pub struct Continuity {
    pub centroid: Option<(f64, f64)>,
    pub area: Option<f64>,
}

/// The flat-field gain of a background (see [`Segmenter::gain`]), from its large-scale shading
/// only: the mean over a 33 px box of the pixels inside the field (an intensifier's vignetting
/// varies over hundreds of pixels; the bed's grain texture, a few, is left alone so the gain does
/// not amplify noise where the sand happens to be thick).
fn flat_field_gain(bg: &Gray, median: f32, inside: impl Fn(f32) -> bool) -> Vec<f32> {
    const R: usize = 16;
    let (w, h) = (bg.w, bg.h);
    // Integral images of the in-field values and of their count.
    let mut sum = vec![0f64; (w + 1) * (h + 1)];
    let mut cnt = vec![0u32; (w + 1) * (h + 1)];
    for y in 0..h {
        let (mut rs, mut rc) = (0f64, 0u32);
        for x in 0..w {
            let v = bg.data[y * w + x];
            if inside(v) {
                rs += v as f64;
                rc += 1;
            }
            sum[(y + 1) * (w + 1) + x + 1] = sum[y * (w + 1) + x + 1] + rs;
            cnt[(y + 1) * (w + 1) + x + 1] = cnt[y * (w + 1) + x + 1] + rc;
        }
    }
    let mut gain = vec![1f32; w * h];
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(R), (y + R + 1).min(h));
        for x in 0..w {
            let (x0, x1) = (x.saturating_sub(R), (x + R + 1).min(w));
            let at = |yy: usize, xx: usize| (sum[yy * (w + 1) + xx], cnt[yy * (w + 1) + xx]);
            let (a, b, c, d) = (at(y1, x1), at(y0, x1), at(y1, x0), at(y0, x0));
            let (s, n) = (a.0 - b.0 - c.0 + d.0, a.1 + d.1 - b.1 - c.1);
            gain[y * w + x] = if n > 0 && s > 0.0 { (median as f64 * n as f64 / s).clamp(0.25, 4.0) as f32 } else { 1.0 };
        }
    }
    gain
}

/// [1 2 1]/4 smoothing in x and y of a region of `img` (σ ≈ 0.7 px) minus the background, times
/// `sign`: the difference image the thresholds work on (mid-lines read it flat-fielded, see
/// [`Segmentation::diff_at`]).
fn signed_smoothed_diff(img: &Gray, bg: &Gray, sign: f32, r: Rect) -> Vec<f32> {
    let (w, rw, rh) = (img.w, r.width(), r.height());
    if rw < 2 || rh < 2 {
        return signed_smoothed_diff_small(img, bg, sign, r);
    }
    // Difference and the row pass together, edges replicated; then the column pass. Written
    // once into fresh vectors, in loops over slices the compiler vectorises (the hottest
    // per-pixel work of every frame).
    let mut t = Vec::with_capacity(rw * rh);
    let mut d = vec![0f32; rw];
    for y in 0..rh {
        let row = (r.y0 + y) * w + r.x0;
        let (src, b) = (&img.data[row..row + rw], &bg.data[row..row + rw]);
        d.iter_mut().zip(src.iter().zip(b)).for_each(|(o, (s, b))| *o = sign * (s - b));
        t.push(0.25 * (3.0 * d[0] + d[1]));
        t.extend(d.windows(3).map(|q| 0.25 * (q[0] + 2.0 * q[1] + q[2])));
        t.push(0.25 * (d[rw - 2] + 3.0 * d[rw - 1]));
    }
    let mut out = Vec::with_capacity(rw * rh);
    for y in 0..rh {
        let (up, dn) = (y.saturating_sub(1), (y + 1).min(rh - 1));
        let (a, c, e) = (&t[up * rw..(up + 1) * rw], &t[y * rw..(y + 1) * rw], &t[dn * rw..(dn + 1) * rw]);
        out.extend(a.iter().zip(c).zip(e).map(|((a, c), e)| 0.25 * (a + 2.0 * c + e)));
    }
    out
}

/// The same for a region under two pixels wide or high.
fn signed_smoothed_diff_small(img: &Gray, bg: &Gray, sign: f32, r: Rect) -> Vec<f32> {
    let (w, rw, rh) = (img.w, r.width(), r.height());
    let at = |x: usize, y: usize| sign * (img.data[(r.y0 + y) * w + r.x0 + x] - bg.data[(r.y0 + y) * w + r.x0 + x]);
    let t: Vec<f32> = (0..rh)
        .flat_map(|y| (0..rw).map(move |x| (y, x)))
        .map(|(y, x)| 0.25 * (at(x.saturating_sub(1), y) + 2.0 * at(x, y) + at((x + 1).min(rw - 1), y)))
        .collect();
    (0..rh)
        .flat_map(|y| (0..rw).map(move |x| (y, x)))
        .map(|(y, x)| 0.25 * (t[y.saturating_sub(1) * rw + x] + 2.0 * t[y * rw + x] + t[(y + 1).min(rh - 1) * rw + x]))
        .collect()
}

impl Segmenter {
    /// Builds the run's model from frames sampled across it: polarity and the background as
    /// `choice` says (`auto`: chosen by [`crate::background_choice`]); `empty_field` is the
    /// frame of the empty field where `choice` names one.
    pub fn from_samples(
        samples: &[Gray],
        polarity: Polarity,
        view: View,
        choice: &BackgroundChoice,
        empty_field: Option<&Gray>,
    ) -> Result<Segmenter, crate::TrackError> {
        if samples.is_empty() {
            return Err(crate::TrackError::Segmentation("no frames to build a background from".into()));
        }
        let (w, h) = (samples[0].w, samples[0].h);
        let median = temporal_median(samples);
        let fov = field_of_view(&median, view);
        let forced = match polarity {
            Polarity::LightOnDark => Some(1.0),
            Polarity::DarkOnLight => Some(-1.0),
            Polarity::Auto => None,
        };
        let default_sign = if matches!(view, View::Overhead | View::Visible) { -1.0 } else { 1.0 };
        let survey = survey(samples, &median, &fov, forced, default_sign);
        let sign = survey.polarity.sign;
        let polarity_note = match polarity {
            Polarity::Auto => survey.polarity.note(),
            _ => format!("{} (run.toml)", survey.polarity.name()),
        };
        let plan = background_plan(choice, &survey);
        let setting = Setting { samples, sign, polarity_note: &polarity_note, view, plan: &plan, polarity: &survey.polarity };
        match plan.kind.as_str() {
            "none" => {
                let mut inside: Vec<f32> = median.data.iter().zip(&fov).filter(|(_, &f)| f == 1).map(|(v, _)| *v).collect();
                let level = if inside.is_empty() { 0.0 } else { percentile(&mut inside, 0.5) };
                return Ok(setting
                    .against(Gray { w, h, data: vec![level; w * h] })
                    .with_faint_parts(samples)
                    .with_flicker_checked(samples));
            }
            "file" => {
                let bg = empty_field
                    .ok_or_else(|| crate::TrackError::Segmentation("background: the empty field's image was not loaded".into()))?;
                if (bg.w, bg.h) != (w, h) {
                    return Err(crate::TrackError::Segmentation(format!(
                        "background: the empty field's image is {}×{} px, the frames {w}×{h}",
                        bg.w, bg.h
                    )));
                }
                return Ok(setting.against(bg.clone()).with_faint_parts(samples).with_flicker_checked(samples));
            }
            _ => {}
        }
        // Spatial (a body holding station): a still body is in the temporal quantile too, so the
        // masks found against it miss it; each sample's body found against the field's
        // large-scale level (the survey's) is masked out as well, every round, and the pixels it
        // never uncovers are filled from around them.
        let still: Option<Vec<(Rect, Vec<u8>)>> =
            (plan.kind == "spatial").then(|| survey.body_masks(samples, &fov).into_iter().map(|m| (Rect::full(w, h), m)).collect());
        Ok(setting.temporal(&median, &fov, still.as_deref()).with_faint_parts(samples).with_flicker_checked(samples))
    }

    /// Field of view, noise and threshold against a given background, for a body of `sign`.
    fn estimate(samples: &[Gray], background: Gray, sign: f32, polarity_note: &str, view: View) -> Segmenter {
        let (w, h) = (samples[0].w, samples[0].h);
        let mut sorted: Vec<f32> = background.data.clone();
        let med = percentile(&mut sorted, 0.5);
        let xray = is_xray(view);
        // Saturated pixels (the bright air above the sand in a side view) carry no contrast.
        let gain = flat_field_gain(&background, med, |v| (!xray || v > 0.25 * med) && v < 250.0);
        let fov = field_of_view(&background, view);
        let fov_edge = if xray {
            let inner = crate::morphology::erode_r(&fov, w, h, 2);
            fov.iter().zip(&inner).map(|(a, b)| (*a == 1 && *b == 0) as u8).collect()
        } else {
            vec![0u8; w * h]
        };
        let full = Rect::full(w, h);
        // Each sample's noise σ and contrast tail, on the pool (a full-frame difference and three
        // selections over its pixels each: most of a round of the background's setup).
        let picked: Vec<&Gray> = samples.iter().step_by((samples.len() / 8).max(1)).collect();
        let (mut sig, mut tail): (Vec<f32>, Vec<f32>) = {
            use rayon::prelude::*;
            picked
                .par_iter()
                .map(|s| {
                    let mut d: Vec<f32> = signed_smoothed_diff(s, &background, sign, full)
                        .into_iter()
                        .zip(&fov)
                        .filter(|(_, f)| **f == 1)
                        .map(|(v, _)| v)
                        .collect();
                    let mut copy = d.clone();
                    (robust_sigma(&mut copy), percentile(&mut d, 0.998))
                })
                .unzip()
        };
        let median = |v: &mut Vec<f32>| percentile(v, 0.5);
        let (peak, noise_sigma) = (median(&mut tail).max(0.0), median(&mut sig).max(1e-3));
        let threshold = (0.5 * peak).max(4.0 * noise_sigma);
        Segmenter {
            w,
            h,
            background,
            gain,
            sign,
            fov,
            fov_edge,
            noise_sigma,
            peak,
            threshold,
            low_threshold: threshold,
            polarity_note: polarity_note.to_string(),
            plan: BackgroundPlan::default(),
            polarity: None,
            flicker: FlickerCheck::default(),
        }
    }

    /// Measures whether the lamp flickers over the sampled frames (see `crate::flicker`).
    fn with_flicker_checked(mut self, samples: &[Gray]) -> Segmenter {
        self.flicker = crate::flicker::survey(samples, &self.background, self.sign, &self.fov, self.low_threshold, self.noise_sigma);
        self
    }

    /// Lowers the mask's level (to a fifth of the body's contrast, at least 4 noise σ) where the
    /// sampled bodies reach over a quarter further at it than at the threshold: a body with
    /// faint parts (a larva's tail, four times fainter than its eyes). A body of even contrast
    /// (the x-ray renders: 1.0–1.1 times as far) keeps the threshold, its mask's edge where it was.
    fn with_faint_parts(mut self, samples: &[Gray]) -> Segmenter {
        let low = (0.2 * self.peak).max(4.0 * self.noise_sigma).min(self.threshold);
        if low >= self.threshold {
            return self;
        }
        let extent = |seg: &Segmenter, g: &Gray| {
            seg.segment(g, Rect::full(seg.w, seg.h), &Continuity::default()).body.map(|b| ((b.x1 - b.x0).max(b.y1 - b.y0) + 1) as f64)
        };
        let mut lowered = self.clone();
        lowered.low_threshold = low;
        let picked: Vec<&Gray> = samples.iter().step_by((samples.len() / 9).max(1)).collect();
        let mut ratios: Vec<f64> = picked.iter().filter_map(|g| Some(extent(&lowered, g)? / extent(&self, g)?)).collect();
        ratios.sort_by(|a, b| a.total_cmp(b));
        if ratios.get(ratios.len() / 2).is_some_and(|&r| r > 1.25) {
            self.low_threshold = low;
        }
        self
    }

    /// Segments `frame` within `roi`, choosing the body by continuity with `prev`.
    pub fn segment(&self, frame: &Gray, roi: Rect, prev: &Continuity) -> Segmentation {
        let (rw, rh) = (roi.width(), roi.height());
        let mut diff = signed_smoothed_diff(frame, &self.background, self.sign, roi);
        // A flickering lamp (see `crate::flicker`): this frame's field level is taken out.
        if self.flicker.corrected {
            let level = crate::flicker::field_level(&diff, roi, &self.fov, self.w, self.low_threshold);
            diff.iter_mut().for_each(|d| *d -= level);
        }
        let mut raw = Vec::with_capacity(rw * rh);
        let mut strong = Vec::with_capacity(rw * rh);
        for (y, drow) in diff.chunks_exact_mut(rw).enumerate() {
            let row = (roi.y0 + y) * self.w + roi.x0;
            let (fov, gain) = (&self.fov[row..row + rw], &self.gain[row..row + rw]);
            raw.extend(drow.iter().zip(fov).map(|(d, f)| (*d > self.low_threshold && *f == 1) as u8));
            strong.extend(drow.iter().map(|d| (*d > self.threshold) as u8));
            drow.iter_mut().zip(gain).for_each(|(d, g)| *d *= g);
        }
        let closed = close(&raw, rw, rh);
        let (labels, comps) = label(&closed, rw, rh);
        // Hysteresis: only blobs holding a pixel above the threshold.
        let mut has_strong = vec![false; comps.len() + 1];
        for (l, s) in labels.iter().zip(&strong) {
            if *s == 1 && *l > 0 {
                has_strong[*l as usize] = true;
            }
        }
        let comps: Vec<Component> = comps.into_iter().filter(|c| has_strong[c.label as usize]).collect();
        let mut flags = Flags::default();
        if self.peak < 6.0 * self.noise_sigma {
            flags.insert(Flags::LOW_CONTRAST);
        }
        let min_area = prev.area.map(|a| 0.02 * a).unwrap_or(0.0).max(12.0);
        let comps: Vec<Component> = comps.into_iter().filter(|c| c.area as f64 >= min_area).collect();
        if comps.is_empty() {
            flags.insert(Flags::NO_BODY);
            return Segmentation {
                roi,
                diff,
                mask: vec![0; rw * rh],
                body: None,
                flags,
                noise_sigma: self.noise_sigma,
                faint_parts: self.has_faint_parts(),
            };
        }
        // Shapes, where there is a choice: the body is the strong elongated blob, not the
        // largest (a dark corner, the tank's edge, debris).
        let shapes = if comps.len() > 1 { blob_shapes(&labels, rw, &comps, &diff) } else { Vec::new() };
        let shape_of = |c: &Component| shapes.iter().find(|s| s.label == c.label).copied();
        let most_body_like = || {
            comps
                .iter()
                .max_by(|a, b| shape_of(a).map_or(0.0, |s| s.score()).total_cmp(&shape_of(b).map_or(0.0, |s| s.score())))
                .unwrap_or(&comps[0])
                .clone()
        };
        // Continuity: the blob nearest the last centroid among those of plausible size.
        let chosen = match (prev.centroid, prev.area) {
            (Some((px, py)), Some(a)) => comps
                .iter()
                .filter(|c| c.area as f64 > 0.3 * a)
                .min_by(|p, q| {
                    let d = |c: &Component| (c.cx + roi.x0 as f64 - px).powi(2) + (c.cy + roi.y0 as f64 - py).powi(2);
                    d(p).total_cmp(&d(q))
                })
                .cloned()
                .unwrap_or_else(most_body_like),
            _ => most_body_like(),
        };
        let mut mask: Vec<u8> = labels.iter().map(|&l| (l == chosen.label) as u8).collect();
        let mut body = chosen.clone();
        // Rejoin pieces of the body broken by a low-contrast gap: blobs within two body widths
        // that look like a piece of a body — elongated, or over a tenth of its area (a compact
        // blob beside it is debris, food, a grain).
        let width = (chosen.area as f64 / ((chosen.x1 - chosen.x0).max(chosen.y1 - chosen.y0) + 1) as f64).max(2.0);
        let gap = 2.0 * width;
        let mut others = 0;
        for c in comps.iter().filter(|c| c.label != chosen.label) {
            let dx = (c.x0 as f64 - body.x1 as f64).max(body.x0 as f64 - c.x1 as f64).max(0.0);
            let dy = (c.y0 as f64 - body.y1 as f64).max(body.y0 as f64 - c.y1 as f64).max(0.0);
            let piece_like = shape_of(c).is_none_or(|sh| sh.elongation >= 2.0) || c.area * 10 > chosen.area;
            if (dx * dx + dy * dy).sqrt() <= gap && (c.area as f64) < chosen.area as f64 && piece_like {
                if let Some((a, b)) = nearest_pair(&labels, rw, rh, chosen.label, c.label) {
                    bridge(&mut mask, rw, a, b, (width / 2.0).max(1.0));
                    for (i, l) in labels.iter().enumerate() {
                        if *l == c.label {
                            mask[i] = 1;
                        }
                    }
                    flags.insert(Flags::REJOINED);
                    body.area += c.area;
                    body.x0 = body.x0.min(c.x0);
                    body.y0 = body.y0.min(c.y0);
                    body.x1 = body.x1.max(c.x1);
                    body.y1 = body.y1.max(c.y1);
                    continue;
                }
            }
            // Another body: as large and as elongated (not debris or a corner).
            if c.area as f64 > 0.3 * chosen.area as f64 && shape_of(c).is_none_or(|s| s.body_likeness() >= 0.5) {
                others += 1;
            }
        }
        if others > 0 {
            flags.insert(Flags::SEVERAL_BODIES);
        }
        // Touching the field's edge or the frame's border: the body may be cut. Cut where the
        // contact (mask pixels on the frame's border, or on the field's edge band) runs over
        // half the body's width: the body goes on out of view, not a tip brushing the border.
        let (mut touches, mut sx, mut sy, mut n) = (false, 0.0, 0.0, 0usize);
        let mut contact = 0usize;
        for (y, mrow) in mask.chunks_exact(rw).enumerate() {
            let iy = roi.y0 + y;
            let edge = &self.fov_edge[iy * self.w + roi.x0..iy * self.w + roi.x0 + rw];
            let border_row = iy == 0 || iy + 1 == self.h;
            let (mut row_n, mut row_sx) = (0usize, 0usize);
            let mut on_edge = 0usize;
            for (x, (&m, &e)) in mrow.iter().zip(edge).enumerate() {
                if m == 1 {
                    row_n += 1;
                    row_sx += x;
                    on_edge += (e == 1) as usize;
                }
            }
            if row_n > 0 {
                let (first, last) =
                    (mrow.iter().position(|&m| m == 1).unwrap_or(0), rw - 1 - mrow.iter().rev().position(|&m| m == 1).unwrap_or(0));
                let sides = (roi.x0 + first == 0) as usize + (roi.x0 + last + 1 == self.w) as usize;
                // The field's edge band is a few pixels deep: a crossing body lights about a
                // third of its pixels per row crossed.
                contact += if border_row { row_n } else { sides + on_edge.div_ceil(3) };
                touches |= border_row || sides > 0 || on_edge > 0;
                n += row_n;
                sx += row_sx as f64;
                sy += (y * row_n) as f64;
            }
        }
        if touches {
            flags.insert(Flags::AT_EDGE);
            if contact as f64 >= (0.5 * width).max(2.0) {
                flags.insert(Flags::CUT);
            }
        }
        body.area = n;
        body.cx = sx / n as f64 + roi.x0 as f64;
        body.cy = sy / n as f64 + roi.y0 as f64;
        body.x0 += roi.x0;
        body.x1 += roi.x0;
        body.y0 += roi.y0;
        body.y1 += roi.y0;
        Segmentation { roi, diff, mask, body: Some(body), flags, noise_sigma: self.noise_sigma, faint_parts: self.has_faint_parts() }
    }

    /// Whether the setup lowered the mask's level for faint parts of the body (`low_threshold`).
    pub fn has_faint_parts(&self) -> bool {
        self.low_threshold < self.threshold
    }

    /// The mask grown by one pixel (for drawing).
    pub fn outline(seg: &Segmentation) -> Vec<u8> {
        let d = dilate(&seg.mask, seg.w(), seg.h());
        d.iter().zip(&seg.mask).map(|(a, b)| (*a == 1 && *b == 0) as u8).collect()
    }
}

/// A sample's body mask for the background: against a background that still holds a ghost the
/// mask loses its core, so it is sealed (closing, 3 px) and its holes filled, then grown by 4 px
/// (the blur at its edge).
///
/// Done on the mask's bounding box with a margin of 10 px (the closing reaches 3 px out, the
/// growing 4 more), so a sample segmented over the whole frame costs its body's box, not the
/// frame: the same pixels as over the whole region.
fn grown_body(s: &Segmentation) -> Vec<u8> {
    let (w, h) = (s.w(), s.h());
    let Some(b) = crate::morphology::bounding_box(&s.mask, w, h) else {
        return vec![0u8; w * h];
    };
    let r = b.grow(10, w, h);
    let (cw, ch) = (r.width(), r.height());
    let whole = fill_holes(&close_r(&crate::morphology::crop(&s.mask, w, r), cw, ch, 3), cw, ch);
    let grown = crate::morphology::dilate_r(&whole, cw, ch, 4);
    let mut out = vec![0u8; w * h];
    for (y, row) in grown.chunks_exact(cw).enumerate() {
        out[(r.y0 + y) * w + r.x0..(r.y0 + y) * w + r.x1].copy_from_slice(row);
    }
    out
}

/// Two masks (each on its own rectangle) as one on the rectangle holding both.
fn union(a: &(Rect, Vec<u8>), b: &(Rect, Vec<u8>)) -> (Rect, Vec<u8>) {
    let r = Rect { x0: a.0.x0.min(b.0.x0), y0: a.0.y0.min(b.0.y0), x1: a.0.x1.max(b.0.x1), y1: a.0.y1.max(b.0.y1) };
    let mut mask = vec![0u8; r.width() * r.height()];
    for (rect, m) in [a, b] {
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                mask[(y - r.y0) * r.width() + x - r.x0] |= m[(y - rect.y0) * rect.width() + x - rect.x0];
            }
        }
    }
    (r, mask)
}

/// The closest pixels of two labelled components (brute force over their boundary samples).
fn nearest_pair(labels: &[u32], w: usize, h: usize, a: u32, b: u32) -> Option<((usize, usize), (usize, usize))> {
    let pts = |l: u32| -> Vec<(usize, usize)> {
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| labels[y * w + x] == l).step_by(1).collect()
    };
    let (pa, pb) = (pts(a), pts(b));
    let step_a = (pa.len() / 400).max(1);
    let step_b = (pb.len() / 400).max(1);
    let mut best = None;
    let mut dist = f64::MAX;
    for &p in pa.iter().step_by(step_a) {
        for &q in pb.iter().step_by(step_b) {
            let d = (p.0 as f64 - q.0 as f64).powi(2) + (p.1 as f64 - q.1 as f64).powi(2);
            if d < dist {
                dist = d;
                best = Some((p, q));
            }
        }
    }
    best
}

/// Draws a filled line of half-width `r` between two pixels into the mask.
fn bridge(mask: &mut [u8], w: usize, a: (usize, usize), b: (usize, usize), r: f64) {
    let h = mask.len() / w;
    let (ax, ay, bx, by) = (a.0 as f64, a.1 as f64, b.0 as f64, b.1 as f64);
    let (x0, x1) = ((ax.min(bx) - r).floor().max(0.0) as usize, ((ax.max(bx) + r).ceil() as usize).min(w - 1));
    let (y0, y1) = ((ay.min(by) - r).floor().max(0.0) as usize, ((ay.max(by) + r).ceil() as usize).min(h - 1));
    let (dx, dy) = (bx - ax, by - ay);
    let len2 = (dx * dx + dy * dy).max(1e-9);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let u = (((x as f64 - ax) * dx + (y as f64 - ay) * dy) / len2).clamp(0.0, 1.0);
            let d = ((x as f64 - ax - u * dx).powi(2) + (y as f64 - ay - u * dy).powi(2)).sqrt();
            if d <= r {
                mask[y * w + x] = 1;
            }
        }
    }
}

/// The background `run.toml` asks for (`auto`: the survey's choice, with its reasons), with the
/// survey's figures.
fn background_plan(choice: &BackgroundChoice, survey: &crate::background_choice::Survey) -> BackgroundPlan {
    let (kind, why) = match choice {
        BackgroundChoice::Auto => {
            let (k, why) = survey.choose();
            (k, format!("auto: {why}"))
        }
        BackgroundChoice::Temporal => ("temporal", "run.toml".to_string()),
        BackgroundChoice::Spatial => ("spatial", "run.toml".to_string()),
        BackgroundChoice::None => ("none", "run.toml".to_string()),
        BackgroundChoice::File(p) => ("file", format!("run.toml: {}", p.display())),
    };
    BackgroundPlan {
        kind: kind.to_string(),
        why,
        held_fraction: Some(survey.held_fraction),
        body_width_px: Some(survey.body_width_px),
        scale_px: Some(survey.scale_px),
        field_spread_sigma: Some(survey.field_spread_sigma),
    }
}

/// What a segmenter is estimated from besides its background: the samples, the body's
/// contrast sign, the polarity found and its note, the view and the background's plan.
struct Setting<'a> {
    samples: &'a [Gray],
    sign: f32,
    polarity_note: &'a str,
    view: View,
    plan: &'a BackgroundPlan,
    polarity: &'a PolarityEvidence,
}

impl Setting<'_> {
    /// The segmenter against `bg`.
    fn against(&self, bg: Gray) -> Segmenter {
        let mut seg = Segmenter::estimate(self.samples, bg, self.sign, self.polarity_note, self.view);
        seg.plan = self.plan.clone();
        seg.polarity = Some(self.polarity.clone());
        seg
    }

    /// The temporal background (and the segmenter against it). A body that moves less than its
    /// length over the run covers some pixels in most samples and leaves a ghost in the median.
    /// So: start from the quantile on the background's side of the body's contrast (the 20th
    /// percentile for a light body), find the body in each sample against it (its mask sealed
    /// and filled), take each pixel's median over the samples where it is not body, fill from
    /// around the pixels it hid in all but two samples, and de-ghost where bodies lay much of
    /// the run; four times (a body that advances less than its width needs the fourth). `still`:
    /// each sample's still body, masked out as well every round (the spatial background).
    fn temporal(&self, median: &Gray, fov: &[u8], still: Option<&[(Rect, Vec<u8>)]>) -> Segmenter {
        let samples = self.samples;
        let (w, h) = (samples[0].w, samples[0].h);
        let q = if self.sign > 0.0 { 0.2 } else { 0.8 };
        let (start, _) = deghost(&temporal_quantile(samples, q), self.sign, fov, None);
        let mut seg = self.against(start);
        // Each sample is segmented in full once; later rounds look only around where its body
        // was (the region grown by a margin well beyond the mask's dilation).
        let mut rois = vec![Rect::full(w, h); samples.len()];
        // A body that never uncovers the core of its path leaves there a ghost bright enough
        // that each sample's mask, against it, misses the body's core — and the pixels so
        // "seen" keep the ghost in the median, round after round. So after the first round,
        // where bodies lay in half the samples or more, each sample is also segmented against
        // the bed without them (the block medians of the pixels bodies seldom covered): that
        // mask is blind to the ghost, and a pixel counts as body where either mask has it.
        let mut beside_ghost: Option<Vec<(Rect, Vec<u8>)>> = None;
        // The rounds stop early where the masks come back as they were (each sample's pixels,
        // wherever its region lies): the background would come out the same again.
        let mut last_masks: Option<Vec<Vec<usize>>> = None;
        for round in 0..4 {
            let mut masks = sample_masks(&seg, samples, &mut rois);
            if let Some(extra) = &beside_ghost {
                masks = masks.iter().zip(extra).map(|(a, b)| union(a, b)).collect();
            }
            if let Some(extra) = still {
                masks = masks.iter().zip(extra).map(|(a, b)| union(a, b)).collect();
            }
            let pixels: Vec<Vec<usize>> = masks.iter().map(|m| mask_pixels(m, w)).collect();
            if last_masks.as_ref() == Some(&pixels) {
                break;
            }
            last_masks = Some(pixels);
            // How many samples' bodies (grown) cover each pixel.
            let covered = coverage(&masks, w, h);
            // A pixel seen in fewer than three samples (the few left are too easily spoilt by a
            // mask that missed part of the body) is filled from the bed around it.
            let n = samples.len();
            let unseen: Vec<u8> = covered.iter().map(|&c| (n - (c as usize) < 3) as u8).collect();
            let mut bg = masked_median(samples, &masks, median, &covered, &unseen, &seg.background);
            inpaint(&mut bg, &unseen);
            // A body in half the samples or more may have left its ghost there (1), in three
            // quarters or more a faint one is likely (2).
            let suspect: Vec<u8> = covered.iter().map(|&c| (2 * c as usize >= n) as u8 + (4 * c as usize >= 3 * n) as u8).collect();
            if round == 0 && suspect.iter().any(|&v| v > 0) {
                use rayon::prelude::*;
                let plain = Segmenter::estimate(samples, bed_without(&bg, &seg.fov, &suspect), self.sign, self.polarity_note, self.view);
                beside_ghost = Some(
                    samples
                        .par_iter()
                        .zip(&rois)
                        .map(|(f, roi)| (*roi, grown_body(&plain.segment(f, *roi, &Continuity::default()))))
                        .collect(),
                );
            }
            let (bg, _) = deghost(&bg, self.sign, &seg.fov, Some(&suspect));
            seg = self.against(bg);
        }
        seg
    }
}

/// Each sample's body (grown) against `seg`, found in its region `rois` (then moved to around
/// where the body was, for the next round), with the region it was looked for in.
fn sample_masks(seg: &Segmenter, samples: &[Gray], rois: &mut [Rect]) -> Vec<(Rect, Vec<u8>)> {
    use rayon::prelude::*;
    let (w, h) = (seg.w, seg.h);
    samples
        .par_iter()
        .zip(rois.par_iter_mut())
        .map(|(f, roi)| {
            let s = seg.segment(f, *roi, &Continuity::default());
            let this = *roi;
            *roi = match &s.body {
                Some(b) => Rect { x0: b.x0, y0: b.y0, x1: b.x1 + 1, y1: b.y1 + 1 }.grow(
                    ((b.x1 - b.x0).max(b.y1 - b.y0) as f64 * 0.1) as usize + 16,
                    w,
                    h,
                ),
                None => Rect::full(w, h),
            };
            (this, grown_body(&s))
        })
        .collect()
}

/// The frame indices (row width `w`) of mask `m`'s pixels, in order.
fn mask_pixels(m: &(Rect, Vec<u8>), w: usize) -> Vec<usize> {
    let rw = m.0.width();
    m.1.iter().enumerate().filter(|(_, &v)| v == 1).map(|(i, _)| (m.0.y0 + i / rw) * w + m.0.x0 + i % rw).collect()
}

/// Whether pixel (x, y) is body in mask `m` (its region and the mask within it).
fn masked(m: &(Rect, Vec<u8>), x: usize, y: usize) -> bool {
    x >= m.0.x0 && x < m.0.x1 && y >= m.0.y0 && y < m.0.y1 && m.1[(y - m.0.y0) * m.0.width() + x - m.0.x0] == 1
}

/// How many of `masks` cover each pixel of a w×h frame.
fn coverage(masks: &[(Rect, Vec<u8>)], w: usize, h: usize) -> Vec<u16> {
    let mut covered = vec![0u16; w * h];
    for m in masks {
        for y in m.0.y0..m.0.y1 {
            for x in m.0.x0..m.0.x1 {
                covered[y * w + x] += m.1[(y - m.0.y0) * m.0.width() + x - m.0.x0] as u16;
            }
        }
    }
    covered
}

/// Each pixel's median over the samples whose body misses it: the plain `median` where no
/// sample's body lies, `previous`'s value where it is `unseen` (filled afterwards).
fn masked_median(samples: &[Gray], masks: &[(Rect, Vec<u8>)], median: &Gray, covered: &[u16], unseen: &[u8], previous: &Gray) -> Gray {
    use rayon::prelude::*;
    let (w, n) = (median.w, samples.len());
    let mut bg = previous.clone();
    bg.data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let mut col = Vec::with_capacity(n);
        for (x, out) in row.iter_mut().enumerate() {
            let i = y * w + x;
            if covered[i] == 0 {
                *out = median.data[i];
                continue;
            }
            if unseen[i] == 1 {
                continue;
            }
            col.clear();
            col.extend(samples.iter().zip(masks).filter(|(_, m)| !masked(m, x, y)).map(|(f, _)| f.data[i]));
            let mid = col.len() / 2;
            *out = crate::threshold::select_nth(&mut col, mid);
        }
    });
    bg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grown_body_on_the_box_matches_the_whole_region() {
        let (w, h) = (90, 70);
        let whole = |m: &[u8]| crate::morphology::dilate_r(&fill_holes(&close_r(m, w, h, 3), w, h), w, h, 4);
        // A ring with a hole and a notch, in the middle and against two borders.
        for (cx, cy) in [(45.0, 35.0), (4.0, 30.0), (80.0, 66.0)] {
            let mask: Vec<u8> = (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f64 - cx, (i / w) as f64 - cy);
                    let r = (x * x + y * y).sqrt();
                    (r > 4.0 && r < 11.0 && !(x > 0.0 && y.abs() < 1.5)) as u8
                })
                .collect();
            let s = Segmentation {
                roi: Rect::full(w, h),
                diff: vec![0.0; w * h],
                mask: mask.clone(),
                body: None,
                flags: Flags::default(),
                noise_sigma: 1.0,
                faint_parts: false,
            };
            assert_eq!(grown_body(&s), whole(&mask), "ring at ({cx}, {cy})");
        }
    }

    #[test]
    fn smoothed_difference_fast_path_matches_the_plain_one() {
        let (w, h) = (13, 9);
        let img = Gray { w, h, data: (0..w * h).map(|i| ((i * 37 % 17) as f32) * 1.5).collect() };
        let bg = Gray { w, h, data: (0..w * h).map(|i| (i % 5) as f32).collect() };
        for r in [Rect { x0: 2, y0: 1, x1: 11, y1: 8 }, Rect::full(w, h), Rect { x0: 0, y0: 3, x1: 2, y1: 5 }] {
            let (fast, plain) = (signed_smoothed_diff(&img, &bg, -1.0, r), signed_smoothed_diff_small(&img, &bg, -1.0, r));
            assert_eq!(fast.len(), plain.len());
            for (a, b) in fast.iter().zip(&plain) {
                assert!((a - b).abs() < 1e-5, "{a} {b} in {r:?}");
            }
        }
    }
}
