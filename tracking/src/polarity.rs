//! Polarity: whether the body is lighter or darker than the field, from the frames. Against a
//! background that holds no body, each side's strongest body-like blob is scored by its summed
//! contrast and its elongation ([`crate::blob_shape`]); the side whose blob is clearly stronger
//! is the body's. A dark fish on white, a dark
//! worm on light, a light lizard on black and a light sandfish in x-ray all come out right, and
//! the evidence is recorded.

use crate::blob_shape::blob_shapes;
use crate::components::label;
use crate::gray::Gray;
use crate::threshold::robust_sigma;
use serde::Serialize;

/// What the frames said about polarity.
#[derive(Clone, Debug, Serialize)]
pub struct PolarityEvidence {
    /// +1 light on dark, −1 dark on light.
    pub sign: f32,
    /// The median over the samples of the strongest light blob's summed contrast (grey levels × px).
    pub light_score: f64,
    /// The same for dark blobs.
    pub dark_score: f64,
    /// Decided by the scores (false: the view's default, the scores too even).
    pub detected: bool,
}

impl PolarityEvidence {
    pub fn name(&self) -> &'static str {
        if self.sign > 0.0 {
            "light-on-dark"
        } else {
            "dark-on-light"
        }
    }

    pub fn note(&self) -> String {
        if self.detected {
            format!(
                "{} (detected: strongest {} blob {:.0}, {} blob {:.0} grey levels × px)",
                self.name(),
                if self.sign > 0.0 { "light" } else { "dark" },
                self.score(self.sign),
                if self.sign > 0.0 { "dark" } else { "light" },
                self.score(-self.sign)
            )
        } else {
            format!(
                "{} (the view's default: light blobs {:.0} and dark blobs {:.0} too even to tell)",
                self.name(),
                self.light_score,
                self.dark_score
            )
        }
    }

    fn score(&self, sign: f32) -> f64 {
        if sign > 0.0 {
            self.light_score
        } else {
            self.dark_score
        }
    }
}

/// Ratio of one side's score to the other's that decides.
const DECISIVE: f64 = 1.5;

/// Polarity of the body in `samples` against two backgrounds — the samples' temporal `median`
/// (which holds a field's fixed dark corner and debris, and a moving body nowhere) and the
/// field's large-scale `level` (which holds no body, moving or still) — inside `fov`; the one
/// whose sides differ the more decides. The view's `default_sign` where both are too even.
pub fn detect(samples: &[Gray], median: &Gray, level: &Gray, fov: &[u8], default_sign: f32) -> PolarityEvidence {
    let (a, b) = rayon::join(|| scores(samples, median, fov), || scores(samples, level, fov));
    let contrast = |(l, d): (f64, f64)| (l - d).abs() / (l + d).max(1e-9);
    let (light_score, dark_score) = if contrast(a) >= contrast(b) { a } else { b };
    let (sign, detected) = if light_score > DECISIVE * dark_score {
        (1.0, true)
    } else if dark_score > DECISIVE * light_score {
        (-1.0, true)
    } else {
        (default_sign, false)
    };
    PolarityEvidence { sign, light_score, dark_score, detected }
}

/// The median over (up to six of) the samples of the strongest light and dark blob's score
/// against `background`.
fn scores(samples: &[Gray], background: &Gray, fov: &[u8]) -> (f64, f64) {
    let picked: Vec<&Gray> = samples.iter().step_by(samples.len().div_ceil(6).max(1)).collect();
    use rayon::prelude::*;
    let (mut light, mut dark): (Vec<f64>, Vec<f64>) = picked
        .par_iter()
        .map(|s| {
            let d: Vec<f32> = box3(s, background);
            let mut inside: Vec<f32> = d.iter().zip(fov).step_by(3).filter(|(_, &f)| f == 1).map(|(v, _)| *v).collect();
            let sigma = robust_sigma(&mut inside).max(1e-3);
            (strongest_blob(&d, fov, s.w, s.h, 1.0, 4.0 * sigma), strongest_blob(&d, fov, s.w, s.h, -1.0, 4.0 * sigma))
        })
        .unzip();
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    (med(&mut light), med(&mut dark))
}

/// The difference of `img` from `bg`, averaged over 3×3 (edges replicated), in two passes.
fn box3(img: &Gray, bg: &Gray) -> Vec<f32> {
    let (w, h) = (img.w, img.h);
    let d: Vec<f32> = img.data.iter().zip(&bg.data).map(|(a, b)| a - b).collect();
    let mut rows = vec![0f32; w * h];
    for y in 0..h {
        let r = &d[y * w..(y + 1) * w];
        for x in 0..w {
            rows[y * w + x] = r[x.saturating_sub(1)] + r[x] + r[(x + 1).min(w - 1)];
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        let (a, b, c) = (y.saturating_sub(1) * w, y * w, (y + 1).min(h - 1) * w);
        for x in 0..w {
            out[b + x] = (rows[a + x] + rows[b + x] + rows[c + x]) / 9.0;
        }
    }
    out
}

/// The best body score ([`crate::blob_shape::BlobShape::score`]: summed contrast `sign · d`
/// times body-likeness) of a blob above `bar` (at least 12 px, at most a quarter of the field:
/// a body, not the field's shading).
fn strongest_blob(d: &[f32], fov: &[u8], w: usize, h: usize, sign: f32, bar: f32) -> f64 {
    let mask: Vec<u8> = d.iter().zip(fov).map(|(v, &f)| (f == 1 && sign * v > bar) as u8).collect();
    let (labels, comps) = label(&mask, w, h);
    let signed: Vec<f32> = d.iter().map(|v| sign * v).collect();
    blob_shapes(&labels, w, &comps, &signed).iter().filter(|c| c.area >= 12 && c.area * 4 <= w * h).map(|c| c.score()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial_background::spatial_background;

    /// A field with fine speckle and a body 6 px wide, dark or light; the field's speckle is
    /// symmetric, so only the body decides.
    fn scene(sign: f32, w: usize, h: usize) -> Vec<Gray> {
        (0..5)
            .map(|k| {
                let mut g = Gray::new(w, h);
                for y in 0..h {
                    for x in 0..w {
                        let speckle = (((x * 31 + y * 17 + k * 7) % 11) as f32 - 5.0) * 1.5;
                        let body = (30..36).contains(&y) && (20 + k..90 + k).contains(&x);
                        g.data[y * w + x] = 150.0 + speckle + if body { sign * 40.0 } else { 0.0 };
                    }
                }
                g
            })
            .collect()
    }

    #[test]
    fn dark_and_light_bodies_are_told_apart() {
        let (w, h) = (120, 64);
        for sign in [1.0f32, -1.0] {
            let s = scene(sign, w, h);
            let median = crate::background::temporal_median(&s);
            let bg = spatial_background(&median, 32, None);
            let e = detect(&s, &median, &bg, &vec![1u8; w * h], -sign);
            assert_eq!(e.sign, sign, "{e:?}");
            assert!(e.detected, "{}", e.note());
        }
    }
}
