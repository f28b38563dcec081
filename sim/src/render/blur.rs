//! Separable Gaussian blur (the image intensifier's point spread), on f32 buffers.

/// Normalised Gaussian taps of standard deviation `sigma` px, radius ⌈3σ⌉.
pub fn gaussian_kernel(sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let r = (3.0 * sigma).ceil() as i64;
    let taps: Vec<f64> = (-r..=r).map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp()).collect();
    let sum: f64 = taps.iter().sum();
    taps.iter().map(|t| (t / sum) as f32).collect()
}

/// Blurs `img` (w × h) in place with `kernel`; edges are clamped.
pub fn blur(img: &mut [f32], w: usize, h: usize, kernel: &[f32]) {
    if kernel.len() <= 1 || w == 0 || h == 0 {
        return;
    }
    let r = kernel.len() / 2;
    let mut tmp = vec![0f32; w * h];
    // Horizontal: interior without bounds checks, clamped borders.
    for y in 0..h {
        let row = &img[y * w..(y + 1) * w];
        let out = &mut tmp[y * w..(y + 1) * w];
        for x in 0..w {
            let mut acc = 0.0;
            if x >= r && x + r < w {
                for (k, &c) in kernel.iter().enumerate() {
                    acc += c * row[x + k - r];
                }
            } else {
                for (k, &c) in kernel.iter().enumerate() {
                    let xx = (x as i64 + k as i64 - r as i64).clamp(0, w as i64 - 1) as usize;
                    acc += c * row[xx];
                }
            }
            out[x] = acc;
        }
    }
    // Vertical: whole rows at a time, so the inner loop runs along memory.
    img.iter_mut().for_each(|v| *v = 0.0);
    for y in 0..h {
        let out = &mut img[y * w..(y + 1) * w];
        for (k, &c) in kernel.iter().enumerate() {
            let yy = (y as i64 + k as i64 - r as i64).clamp(0, h as i64 - 1) as usize;
            let src = &tmp[yy * w..(yy + 1) * w];
            for (o, s) in out.iter_mut().zip(src) {
                *o += c * s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_preserves_mass_and_constant() {
        let k = gaussian_kernel(1.3);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let (w, h) = (30, 20);
        let mut img = vec![0f32; w * h];
        img[10 * w + 15] = 1.0;
        blur(&mut img, w, h, &k);
        assert!((img.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        // Second moment along x matches σ².
        let var: f32 = (0..w * h).map(|i| img[i] * ((i % w) as f32 - 15.0).powi(2)).sum();
        assert!((var - 1.69).abs() < 0.02, "{var}");
        let mut flat = vec![2.5f32; w * h];
        blur(&mut flat, w, h, &k);
        assert!(flat.iter().all(|v| (v - 2.5).abs() < 1e-5));
    }
}
