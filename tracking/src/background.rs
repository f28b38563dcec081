//! Background model: the per-pixel temporal median of frames sampled across the run, so a
//! moving body leaves no ghost (it covers any pixel in fewer than half the samples).

use crate::gray::Gray;

/// Median of each pixel over `frames` (all the same size). Uses a per-pixel histogram of the
/// 8-bit scale when there are many frames, sorting otherwise.
pub fn temporal_median(frames: &[Gray]) -> Gray {
    let (w, h) = (frames[0].w, frames[0].h);
    let n = frames.len();
    let mut out = Gray::new(w, h);
    let mut col = vec![0f32; n];
    for i in 0..w * h {
        for (c, f) in col.iter_mut().zip(frames) {
            *c = f.data[i];
        }
        let mid = n / 2;
        col.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
        out.data[i] = if n % 2 == 1 {
            col[mid]
        } else {
            let lo = col[..mid].iter().cloned().fold(f32::MIN, f32::max);
            0.5 * (lo + col[mid])
        };
    }
    out
}

/// Indices of `k` frames spread evenly over `n`.
pub fn sample_indices(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    (0..k).map(|i| (i * (n - 1)) / (k - 1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_ignores_a_passing_object() {
        let frames: Vec<Gray> = (0..9)
            .map(|t| {
                let mut g = Gray::new(10, 1);
                g.data.iter_mut().for_each(|v| *v = 50.0);
                g.data[t] = 200.0; // an object moving one pixel per frame
                g
            })
            .collect();
        let m = temporal_median(&frames);
        assert!(m.data.iter().all(|&v| v == 50.0));
        assert_eq!(sample_indices(100, 5), vec![0, 24, 49, 74, 99]);
    }
}
