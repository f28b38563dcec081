//! Thresholds on the background-subtracted image: a robust noise level (MAD) and Otsu's
//! between-class variance maximum [Otsu 1979, IEEE Trans. SMC 9:62].

/// Median absolute deviation × 1.4826: the standard deviation of Gaussian noise, unmoved by a
/// body covering a small part of the image.
pub fn robust_sigma(values: &mut [f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    let med = select_nth(values, mid);
    for v in values.iter_mut() {
        *v = (*v - med).abs();
    }
    1.4826 * select_nth(values, mid)
}

/// The `k`-th smallest of `values` in `f32::total_cmp`'s order, the slice left partitioned about
/// it (as `select_nth_unstable_by(k, total_cmp)`). It selects on the integer keys that order is
/// defined by (the bits, the negatives' lower 31 flipped), turned back after: integer comparisons
/// instead of a closure's, about twice as fast over the background's per-pixel medians and the
/// noise levels of whole frames.
pub fn select_nth(values: &mut [f32], k: usize) -> f32 {
    let keys: &mut [i32] = bytemuck::cast_slice_mut(values);
    let flip = |b: &mut i32| *b ^= (((*b >> 31) as u32) >> 1) as i32;
    keys.iter_mut().for_each(flip);
    keys.select_nth_unstable(k);
    keys.iter_mut().for_each(flip);
    values[k]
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
    select_nth(values, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_nth_is_total_cmp_s_order_statistic() {
        let values: Vec<f32> =
            (0..301).map(|i| ((i * 7919 % 613) as f32 - 300.0) * 0.37).chain([-0.0, 0.0, f32::INFINITY, -1e-30]).collect();
        let mut sorted = values.clone();
        sorted.sort_by(|a, b| a.total_cmp(b));
        for k in [0, 1, 150, 152, 303, values.len() - 1] {
            let mut v = values.clone();
            let x = select_nth(&mut v, k);
            assert_eq!(x.to_bits(), sorted[k].to_bits(), "k = {k}");
            assert!(v[..k].iter().all(|a| a.total_cmp(&x).is_le()) && v[k + 1..].iter().all(|a| a.total_cmp(&x).is_ge()));
            let mut back: Vec<u32> = v.iter().map(|a| a.to_bits()).collect();
            let mut orig: Vec<u32> = values.iter().map(|a| a.to_bits()).collect();
            back.sort_unstable();
            orig.sort_unstable();
            assert_eq!(back, orig, "the values themselves are kept");
        }
    }

    #[test]
    fn otsu_splits_two_modes_and_mad_ignores_outliers() {
        let v: Vec<f32> = (0..1000).map(|i| if i < 700 { 10.0 + (i % 7) as f32 } else { 60.0 + (i % 5) as f32 }).collect();
        let t = otsu(&v);
        assert!(t > 16.0 && t < 60.0, "{t}");
        let s = robust_sigma(&mut v[..700].to_vec());
        assert!(s > 1.0 && s < 4.0, "{s}");
    }
}
