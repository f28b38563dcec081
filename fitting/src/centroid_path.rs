//! The mid-line centroid's path: forward speed over whole cycles and how much the path turns.
//!
//! The centroid of an undulating body oscillates at f and its harmonics about its mean path
//! (recoil), so both are regressions with those harmonics in the model: x(t) = x₀ + v t +
//! Σ_{h=1..H} (a_h sin hωt + b_h cos hωt), H up to four as the sampling resolves (a harmonic left
//! out biases the slope: over whole cycles t sin 3ωt does not average out). What is left is tracking noise; its lag-one correlation
//! ρ inflates the slope's variance by (1 + ρ)/(1 − ρ). Straightness compares cycle-averaged
//! positions, which the recoil does not move.

use nalgebra::{DMatrix, DVector};

/// A linear model's coefficients and their standard errors.
#[derive(Clone, Debug)]
pub struct Regression {
    pub coef: Vec<f64>,
    pub se: Vec<f64>,
    pub residual_rms: f64,
}

/// Least squares of `y` on the columns `design` (rows × p, row-major), with AR(1)-inflated SEs.
pub fn regress(design: &[f64], p: usize, y: &[f64]) -> Option<Regression> {
    let n = y.len();
    if n <= p {
        return None;
    }
    let a = DMatrix::from_row_slice(n, p, design);
    let b = DVector::from_column_slice(y);
    let ata = a.transpose() * &a;
    let inv = ata.clone().try_inverse()?;
    let coef = &inv * (a.transpose() * &b);
    let res = &b - &a * &coef;
    let rss = res.norm_squared();
    let rho = {
        let num: f64 = (1..n).map(|i| res[i] * res[i - 1]).sum();
        if rss > 0.0 {
            (num / rss).clamp(0.0, 0.98)
        } else {
            0.0
        }
    };
    let sigma2 = rss / (n - p) as f64 * (1.0 + rho) / (1.0 - rho);
    Some(Regression {
        coef: coef.iter().copied().collect(),
        se: (0..p).map(|i| (inv[(i, i)] * sigma2).max(0.0).sqrt()).collect(),
        residual_rms: (rss / n as f64).sqrt(),
    })
}

/// Most harmonics of ω in the recoil model.
const MAX_HARMONICS: usize = 4;

/// Design rows [1, t, sin ωt, cos ωt, …, sin Hωt, cos Hωt] with t relative to `t0`.
fn design(t: &[f64], t0: f64, omega: f64) -> (Vec<f64>, usize) {
    let span = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    let harmonics = crate::harmonics::resolved(t.len(), span, omega, MAX_HARMONICS, 2, 8);
    let p = 2 + 2 * harmonics;
    let mut d = Vec::with_capacity(t.len() * p);
    for &ti in t {
        let u = ti - t0;
        d.extend([1.0, u]);
        for h in 1..=harmonics {
            let (s, c) = (h as f64 * omega * u).sin_cos();
            d.extend([s, c]);
        }
    }
    (d, p)
}

/// Mean forward speed (and SE) of positions `x` (mm along the travel axis) at times `t`.
pub fn forward_speed(t: &[f64], x: &[f64], omega: f64) -> Option<(f64, f64)> {
    let (_, v, se) = mean_path(t, x, omega)?;
    Some((v, se))
}

/// The mean path of a coordinate: its value at the mean time, its rate and the rate's SE, with
/// the recoil harmonics at ω and 2ω taken out (a plain line through an oscillation over whole
/// cycles is biased by its phase).
pub fn mean_path(t: &[f64], x: &[f64], omega: f64) -> Option<(f64, f64, f64)> {
    let t0 = t.iter().sum::<f64>() / t.len().max(1) as f64;
    let (d, p) = design(t, t0, omega);
    let r = regress(&d, p, x)?;
    Some((r.coef[0], r.coef[1], r.se[1]))
}

/// How far the path turns over the window (degrees): the angle between the path's first and
/// second halves, each end point the centroid averaged over one whole cycle (which removes the
/// recoil) — at the start, the middle and the end of the window.
pub fn turn_deg(t: &[f64], xy: &[[f64; 2]], omega: f64) -> Option<f64> {
    let period = std::f64::consts::TAU / omega.abs();
    let (t0, t1) = (*t.first()?, *t.last()?);
    if t1 - t0 < period {
        return None;
    }
    let mean_over = |a: f64| -> Option<[f64; 2]> {
        let pts: Vec<&[f64; 2]> = t.iter().zip(xy).filter(|(ti, _)| **ti >= a - 1e-9 && **ti < a + period - 1e-9).map(|(_, p)| p).collect();
        if pts.len() < 2 {
            return None;
        }
        let n = pts.len() as f64;
        Some([pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n])
    };
    let end = t1 - period + (t[1] - t[0]).abs();
    let (a, m, b) = (mean_over(t0)?, mean_over(0.5 * (t0 + end))?, mean_over(end)?);
    let (u, v) = ([m[0] - a[0], m[1] - a[1]], [b[0] - m[0], b[1] - m[1]]);
    Some((u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]).abs().to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn speed_through_recoil_and_turns() {
        let w = TAU * 2.0;
        let t: Vec<f64> = (0..200).map(|i| i as f64 / 100.0).collect();
        let x: Vec<f64> = t.iter().map(|&t| 30.0 * t + 2.0 * (w * t).sin() + 0.7 * (2.0 * w * t + 1.0).cos()).collect();
        let (v, se) = forward_speed(&t, &x, w).unwrap();
        assert!((v - 30.0).abs() < 1e-9 && se < 1e-6, "{v} {se}");
        let straight: Vec<[f64; 2]> = t.iter().zip(&x).map(|(&t, &x)| [x, 1.5 * (w * t).cos()]).collect();
        assert!(turn_deg(&t, &straight, w).unwrap() < 0.5);
        // A path on a circle turning 20°/s: the halves' chords, between cycle means at 0.25 s,
        // 1.0 s and 1.745 s, differ by the turn between their midpoints, 0.75 s apart: 15°.
        let arc: Vec<[f64; 2]> = t
            .iter()
            .map(|&t| {
                let a = 20f64.to_radians() * t;
                [100.0 * a.sin(), 100.0 * (1.0 - a.cos())]
            })
            .collect();
        let turn = turn_deg(&t, &arc, w).unwrap();
        assert!((turn - 15.0).abs() < 0.5, "{turn}");
    }
}
