//! `--method auto`: which mid-line method a run gets, by measurement. The model method fits the
//! brightness across the body, assuming a cross-section symmetric about the centre line — true
//! of an x-ray's attenuation (∝ thickness) and of a plain silhouette, false of a body patterned
//! in pigment (a larva's two dark eyes either side of its head, where the model's sections lock
//! onto one eye and its end jumps between them from frame to frame). So both the model and the
//! skeleton are run on the sampled frames, and the model is kept unless it strays from the
//! skeleton's line — its stations' mean distance from the skeleton's over a quarter of the
//! body's half-width, median over the samples (on a rendered sandfish the two agree to a
//! twentieth) — with a length less steady than the skeleton's, or its length is far less steady
//! (a coefficient of variation over 3 % and over twice the skeleton's).

use crate::gray::{Gray, Rect};
use crate::midline::{distance_to_polyline, Method};
use crate::segmentation::{Continuity, Segmenter};

/// The method for a run whose sampled frames are `samples`, and why.
pub fn choose(segmenter: &Segmenter, samples: &[Gray], stations: usize) -> (Method, String) {
    // Sixteen samples at most: enough for a median and a spread. (In sequence: done on the
    // pool's threads, the setup's large buffers slowed the streaming after it by a tenth.)
    let picked: Vec<&Gray> = samples.iter().step_by(samples.len().div_ceil(16).max(1)).collect();
    let found: Vec<(f64, f64, f64)> = picked
        .iter()
        .filter_map(|g| {
            let seg = segmenter.segment(g, Rect::full(segmenter.w, segmenter.h), &Continuity::default());
            seg.body.as_ref()?;
            let b = Method::Skeleton.extractor().extract(&seg, segmenter.threshold, None, stations)?;
            // The model seeds itself with the skeleton's line where it has no line before: the
            // same line, given.
            let a = Method::Model.extractor().extract(&seg, segmenter.threshold, Some(&b), stations)?;
            let hw = crate::midline::half_width(&seg, b.length());
            let d: f64 = a.points.iter().map(|&q| distance_to_polyline(q, &b.points)).sum::<f64>() / a.points.len() as f64;
            Some((a.length(), b.length(), d / hw))
        })
        .collect();
    let (lm, ls, mut apart): (Vec<f64>, Vec<f64>, Vec<f64>) =
        (found.iter().map(|f| f.0).collect(), found.iter().map(|f| f.1).collect(), found.iter().map(|f| f.2).collect());
    if lm.len() < 3 {
        return (Method::Model, format!("auto: the model (only {} sampled frames with a body to compare the methods on)", lm.len()));
    }
    let (cm, cs) = (cv(&lm), cv(&ls));
    apart.sort_by(|a, b| a.total_cmp(b));
    let strays = apart[apart.len() / 2];
    let numbers = format!(
        "the model's stations lie {strays:.2} half-widths from the skeleton's line (median over {} sampled frames), its \
        length varies by {:.1} %, the skeleton's by {:.1} %",
        apart.len(),
        100.0 * cm,
        100.0 * cs
    );
    // Straying alone is not enough: in noise the skeleton's own line wanders (the model, fitted
    // to the whole cross-section, is the steadier one there).
    if (strays > 0.25 && cm > cs) || (cm > 0.03 && cm > 2.0 * cs) {
        (Method::Skeleton, format!("auto: the skeleton — {numbers} (a patterned body: the model's symmetric sections do not hold)"))
    } else {
        (Method::Model, format!("auto: the model — {numbers}"))
    }
}

/// Coefficient of variation, robust: 1.4826 × MAD over the median.
fn cv(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let med = s[s.len() / 2];
    let mut dev: Vec<f64> = s.iter().map(|x| (x - med).abs()).collect();
    dev.sort_by(|a, b| a.total_cmp(b));
    1.4826 * dev[dev.len() / 2] / med.max(1e-9)
}
