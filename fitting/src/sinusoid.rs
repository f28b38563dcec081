//! One frame's fit of y = A sin(2π x/λ + φ) + c to its stations, in the body's own frame.
//!
//! The fit is separable (variable projection): for a given wavenumber k the model
//! a sin kx + b cos kx + c + m x is linear, so only k is searched — on a grid of 0.4–4 periods
//! across the body's extent, a tenth of a period apart (robust: no starting guess needed, the
//! global optimum is kept), then refined by Brent's method. The tilt m x absorbs a small yaw of
//! the body. One frame alone cannot tell a turned body from a different wave (at phases near 0
//! and π a rotated sinusoid of longer wavelength fits almost as well), so these fits only start
//! the joint fit
//! ([`crate::traveling_wave`]), which settles each frame's yaw against the wave all frames share.

use std::f64::consts::TAU;

/// The fitted wave of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameWave {
    pub amplitude: f64,
    /// Wavenumber 2π/λ (rad/mm), > 0.
    pub k: f64,
    /// Phase at x = 0 (the centroid), rad.
    pub phase: f64,
    pub offset: f64,
    /// atan of the fitted tilt m: the body's apparent yaw (rad).
    pub yaw: f64,
    pub r2: f64,
}

impl FrameWave {
    pub fn wavelength(&self) -> f64 {
        TAU / self.k
    }
}

/// Least squares of y on [sin kx, cos kx, 1, x]; returns (coefficients, residual sum of squares).
pub fn linear_fit(x: &[f64], y: &[f64], k: f64) -> ([f64; 4], f64) {
    let mut ata = [[0.0f64; 4]; 4];
    let mut aty = [0.0f64; 4];
    for (&xi, &yi) in x.iter().zip(y) {
        let (s, c) = (k * xi).sin_cos();
        let row = [s, c, 1.0, xi];
        for r in 0..4 {
            aty[r] += row[r] * yi;
            for q in 0..4 {
                ata[r][q] += row[r] * row[q];
            }
        }
    }
    let coef = solve4(ata, aty).unwrap_or([0.0; 4]);
    let rss = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| {
            let (s, c) = (k * xi).sin_cos();
            (yi - coef[0] * s - coef[1] * c - coef[2] - coef[3] * xi).powi(2)
        })
        .sum();
    (coef, rss)
}

/// Gaussian elimination with partial pivoting on a 4×4 system.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for col in 0..4 {
        let p = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[p][col].abs() < 1e-12 * (1.0 + a[col][col].abs()) {
            return None;
        }
        a.swap(col, p);
        b.swap(col, p);
        for r in col + 1..4 {
            let f = a[r][col] / a[col][col];
            for q in col..4 {
                a[r][q] -= f * a[col][q];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|q| a[r][q] * x[q]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// The best wavenumber for points `x, y`: grid over 0.4–4 periods across the extent, then
/// Brent's refinement ([`crate::refine`]) around the best grid point.
pub fn best_k(x: &[f64], y: &[f64]) -> f64 {
    let (lo, hi) = x.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let extent = (hi - lo).max(1e-9);
    let k_of = |periods: f64| TAU * periods / extent;
    let step = 0.1;
    let mut best = (f64::MAX, 0.4);
    let mut p = 0.4;
    while p <= 4.0 {
        let rss = linear_fit(x, y, k_of(p)).1;
        if rss < best.0 {
            best = (rss, p);
        }
        p += step;
    }
    crate::refine::minimum_in(|k| linear_fit(x, y, k).1, k_of(best.1 - step), k_of(best.1 + step)).x
}

/// Fits one frame. `points` are in a frame whose x axis is the travel direction, origin at the
/// points' centroid. Returns `None` for fewer than 6 points.
pub fn fit_frame(points: &[[f64; 2]]) -> Option<FrameWave> {
    if points.len() < 6 {
        return None;
    }
    let x: Vec<f64> = points.iter().map(|p| p[0]).collect();
    let y: Vec<f64> = points.iter().map(|p| p[1]).collect();
    let k = best_k(&x, &y);
    let (c, rss) = linear_fit(&x, &y, k);
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let tss: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let r2 = if tss > 0.0 { 1.0 - rss / tss } else { 0.0 };
    Some(FrameWave { amplitude: c[0].hypot(c[1]), k, phase: c[1].atan2(c[0]), offset: c[2], yaw: c[3].atan(), r2 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(a: f64, lambda: f64, phase: f64, yaw: f64, n: usize, extent: f64) -> Vec<[f64; 2]> {
        let (s, c) = yaw.sin_cos();
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let x = -extent / 2.0 + extent * i as f64 / (n - 1) as f64;
                let y = a * (TAU * x / lambda + phase).sin();
                [c * x - s * y, s * x + c * y]
            })
            .collect();
        let (mx, my) = (pts.iter().map(|p| p[0]).sum::<f64>() / n as f64, pts.iter().map(|p| p[1]).sum::<f64>() / n as f64);
        pts.iter().map(|p| [p[0] - mx, p[1] - my]).collect()
    }

    #[test]
    fn recovers_a_sinusoid() {
        for &(a, lambda, phase, yaw) in &[(10.0, 80.0, 0.3, 0.0), (17.0, 80.0, -2.0, 0.0), (4.0, 60.0, 1.0, 0.0)] {
            let f = fit_frame(&wave(a, lambda, phase, yaw, 41, 80.0)).unwrap();
            assert!((f.amplitude - a).abs() < 0.02 * a, "A {} vs {a}", f.amplitude);
            assert!((f.wavelength() - lambda).abs() < 0.01 * lambda, "λ {} vs {lambda}", f.wavelength());
            assert!((f.yaw - yaw).abs() < 0.02, "yaw {} vs {yaw}", f.yaw);
            assert!(f.r2 > 0.999);
        }
    }

    #[test]
    fn noise_lowers_r2() {
        let mut pts = wave(10.0, 80.0, 0.0, 0.0, 41, 80.0);
        let mut state = 7u64;
        for p in &mut pts {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            p[1] += 12.0 * (((state >> 33) as f64 / (1u64 << 31) as f64) - 0.5);
        }
        let f = fit_frame(&pts).unwrap();
        assert!(f.r2 < 0.95 && f.r2 > 0.3, "{}", f.r2);
    }
}
