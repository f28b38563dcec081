//! What a blob looks like: its summed contrast and its elongation (from second moments), so the
//! body is chosen as the strong *elongated* blob — not the largest one, which in real footage is
//! as often a dark corner, the tank's edge or a clump of debris.

use crate::components::Component;

/// A labelled blob's contrast and shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlobShape {
    pub label: u32,
    pub area: usize,
    /// Σ of the signed difference over the blob.
    pub contrast: f64,
    /// √(λ₁/λ₂) of the blob's second moments: its length over its width (1 for a disc, ~6 for
    /// a straight body six times as long as wide, less as it bends).
    pub elongation: f64,
}

impl BlobShape {
    /// How body-like the shape is, 0.1 to 1: a disc or a quarter disc (a corner) scores 0.1, a
    /// blob three times as long as wide or more scores 1.
    pub fn body_likeness(&self) -> f64 {
        ((self.elongation - 1.0) / 2.0).clamp(0.1, 1.0)
    }

    /// The score the body is chosen by: contrast times body-likeness.
    pub fn score(&self) -> f64 {
        self.contrast * self.body_likeness()
    }
}

/// The shapes of `comps` in `labels` (a `w`-wide label image) with the difference `d`.
pub fn blob_shapes(labels: &[u32], w: usize, comps: &[Component], d: &[f32]) -> Vec<BlobShape> {
    let n = comps.iter().map(|c| c.label as usize).max().unwrap_or(0) + 1;
    // Per label: Σd, Σx, Σy, Σxx, Σxy, Σyy, count.
    let mut acc = vec![[0f64; 7]; n];
    for (i, (&l, &v)) in labels.iter().zip(d).enumerate() {
        // Labels of blobs not among `comps` (dropped by the caller) are skipped.
        if l == 0 || l as usize >= n {
            continue;
        }
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        let a = &mut acc[l as usize];
        a[0] += v as f64;
        a[1] += x;
        a[2] += y;
        a[3] += x * x;
        a[4] += x * y;
        a[5] += y * y;
        a[6] += 1.0;
    }
    comps
        .iter()
        .map(|c| {
            let a = acc[c.label as usize];
            let m = a[6].max(1.0);
            let (mx, my) = (a[1] / m, a[2] / m);
            let (sxx, sxy, syy) = (a[3] / m - mx * mx + 1.0 / 12.0, a[4] / m - mx * my, a[5] / m - my * my + 1.0 / 12.0);
            let half = 0.5 * (sxx + syy);
            let root = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
            let (l1, l2) = (half + root, (half - root).max(1e-9));
            BlobShape { label: c.label, area: c.area, contrast: a[0], elongation: (l1 / l2).sqrt() }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::label;

    /// A bar 40 × 6 px and a disc of the same area: the bar is body-like, the disc is not.
    #[test]
    fn a_bar_is_elongated_and_a_disc_is_not() {
        let (w, h) = (80, 40);
        let mut m = vec![0u8; w * h];
        for y in 5..11 {
            for x in 5..45 {
                m[y * w + x] = 1;
            }
        }
        for y in 0..h {
            for x in 0..w {
                if ((x as f64 - 62.0).powi(2) + (y as f64 - 25.0).powi(2)).sqrt() <= 8.7 {
                    m[y * w + x] = 1;
                }
            }
        }
        let (labels, comps) = label(&m, w, h);
        let d: Vec<f32> = m.iter().map(|&v| v as f32).collect();
        let shapes = blob_shapes(&labels, w, &comps, &d);
        let bar = shapes.iter().find(|s| s.area == 240).unwrap();
        let disc = shapes.iter().find(|s| s.area != 240).unwrap();
        assert!((bar.elongation - 40.0 / 6.0).abs() < 0.3, "{bar:?}");
        assert!(disc.elongation < 1.1, "{disc:?}");
        assert!(bar.score() > 5.0 * disc.score());
    }
}
