//! Thresholds on the background-subtracted image: a robust noise level (MAD) and Otsu's
//! between-class variance maximum [Otsu 1979, IEEE Trans. SMC 9:62].

/// Median absolute deviation × 1.4826: the standard deviation of Gaussian noise, unmoved by a
/// body covering a small part of the image.
pub fn robust_sigma(values: &mut [f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    values.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let med = values[mid];
    for v in values.iter_mut() {
        *v = (*v - med).abs();
    }
    values.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    1.4826 * values[mid]
}

/// Otsu's threshold of `values` over 256 bins between their min and max.
pub fn otsu(values: &[f32]) -> f32 {
    let (lo, hi) = values.iter().fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    if !(hi > lo) {
        return lo;
    }
    let bins = 256;
    let scale = (bins - 1) as f32 / (hi - lo);
    let mut hist = vec![0f64; bins];
    for &v in values {
        hist[((v - lo) * scale) as usize] += 1.0;
    }
    let total: f64 = hist.iter().sum();
    let sum_all: f64 = hist.iter().enumerate().map(|(i, c)| i as f64 * c).sum();
    let (mut w0, mut sum0, mut best, mut best_t) = (0.0, 0.0, -1.0, 0usize);
    for (t, &c) in hist.iter().enumerate() {
        w0 += c;
        sum0 += t as f64 * c;
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let (m0, m1) = (sum0 / w0, (sum_all - sum0) / w1);
        let between = w0 * w1 * (m0 - m1).powi(2);
        if between > best {
            best = between;
            best_t = t;
        }
    }
    lo + (best_t as f32 + 0.5) / scale
}

/// The `q` quantile of `values` (the nearest rank; reorders them); 0 for none.
pub(crate) fn percentile(values: &mut [f32], q: f64) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f64 * q).round() as usize;
    values.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    values[k]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn otsu_splits_two_modes_and_mad_ignores_outliers() {
        let v: Vec<f32> = (0..1000).map(|i| if i < 700 { 10.0 + (i % 7) as f32 } else { 60.0 + (i % 5) as f32 }).collect();
        let t = otsu(&v);
        assert!(t > 16.0 && t < 60.0, "{t}");
        let s = robust_sigma(&mut v[..700].to_vec());
        assert!(s > 1.0 && s < 4.0, "{s}");
    }
}
