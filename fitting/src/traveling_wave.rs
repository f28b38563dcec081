//! The joint spatiotemporal fit y(x, t) = A sin(k x + ω t + φ) + c over all stations of all
//! frames in a window, x and y in each frame's body frame (origin at the mid-line centroid,
//! turned by the frame's yaw): stations are body-fixed, so ω is the frequency the body itself
//! undulates at, not the (1 − η) f a lab-fixed point would see.
//!
//! Levenberg–Marquardt on (a, b, k, ω, c) with y = a sin u + b cos u + c, u = k x + ω (t − t̄),
//! started from the per-frame fits (median k; ω from the unwrapped phase regression). Its
//! covariance is σ² (JᵀJ)⁻¹ inflated for serial correlation: the residuals of neighbouring
//! stations and of consecutive frames are correlated (the tracker's errors are smooth along the
//! body and in time), so N points carry fewer than N independent errors. With lag-one
//! correlations ρ_s (along the body) and ρ_t (in time) the AR(1) variance inflation is
//! (1 + ρ_s)/(1 − ρ_s) · (1 + ρ_t)/(1 − ρ_t).

use nalgebra::{Matrix5, Vector5};
use std::f64::consts::TAU;

/// Points of one frame in its body frame.
#[derive(Clone, Debug)]
pub struct FramePoints {
    pub t_s: f64,
    pub xy: Vec<[f64; 2]>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveFit {
    pub amplitude: f64,
    pub amplitude_se: f64,
    /// rad/mm
    pub k: f64,
    pub k_se: f64,
    /// rad/s
    pub omega: f64,
    pub omega_se: f64,
    pub phase: f64,
    pub offset: f64,
    /// Time origin of the phase (the window's mean time).
    pub t_mid: f64,
    pub r2: f64,
    /// RMS residual (mm).
    pub rms: f64,
    /// Lag-one residual correlation along the body and in time.
    pub rho_s: f64,
    pub rho_t: f64,
    pub points: usize,
}

impl WaveFit {
    pub fn wavelength(&self) -> f64 {
        TAU / self.k
    }
    pub fn wavelength_se(&self) -> f64 {
        TAU * self.k_se / (self.k * self.k)
    }
    pub fn frequency(&self) -> f64 {
        self.omega / TAU
    }
    /// The fitted wave at body-frame `x` (mm) and time `t_s`.
    pub fn model(&self, x: f64, t_s: f64) -> f64 {
        self.amplitude * (self.k * x + self.omega * (t_s - self.t_mid) + self.phase).sin() + self.offset
    }
    pub fn frequency_se(&self) -> f64 {
        self.omega_se / TAU
    }
}

fn residuals(frames: &[FramePoints], p: &Vector5<f64>, t_mid: f64, out: &mut Vec<f64>) {
    out.clear();
    for f in frames {
        let dt = f.t_s - t_mid;
        for q in &f.xy {
            let (s, c) = (p[2] * q[0] + p[3] * dt).sin_cos();
            out.push(q[1] - (p[0] * s + p[1] * c + p[4]));
        }
    }
}

fn normal_equations(frames: &[FramePoints], p: &Vector5<f64>, t_mid: f64) -> (Matrix5<f64>, Vector5<f64>, f64) {
    let mut jtj = Matrix5::zeros();
    let mut jtr = Vector5::zeros();
    let mut rss = 0.0;
    for f in frames {
        let dt = f.t_s - t_mid;
        for q in &f.xy {
            let (s, c) = (p[2] * q[0] + p[3] * dt).sin_cos();
            let r = q[1] - (p[0] * s + p[1] * c + p[4]);
            let du = p[0] * c - p[1] * s;
            let j = Vector5::new(s, c, q[0] * du, dt * du, 1.0);
            jtj += j * j.transpose();
            jtr += j * r;
            rss += r * r;
        }
    }
    (jtj, jtr, rss)
}

/// Lag-one correlation of residual pairs.
fn lag_one(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut num, mut den_a, mut den_b) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        num += a * b;
        den_a += a * a;
        den_b += b * b;
    }
    if den_a <= 0.0 || den_b <= 0.0 {
        0.0
    } else {
        (num / (den_a * den_b).sqrt()).clamp(0.0, 0.98)
    }
}

/// Fits the window. `k0`, `omega0` start the search; `frames` must hold ≥ 3 frames with the same
/// number of stations.
pub fn fit_traveling_wave(frames: &[FramePoints], k0: f64, omega0: f64) -> Option<WaveFit> {
    if frames.len() < 3 {
        return None;
    }
    let t_mid = frames.iter().map(|f| f.t_s).sum::<f64>() / frames.len() as f64;
    let n: usize = frames.iter().map(|f| f.xy.len()).sum();
    // Linear start at (k0, ω0): a, b, c by least squares.
    let mut p = Vector5::new(0.0, 0.0, k0, omega0, 0.0);
    {
        let mut m = nalgebra::Matrix3::<f64>::zeros();
        let mut v = nalgebra::Vector3::<f64>::zeros();
        for f in frames {
            let dt = f.t_s - t_mid;
            for q in &f.xy {
                let (s, c) = (k0 * q[0] + omega0 * dt).sin_cos();
                let row = nalgebra::Vector3::new(s, c, 1.0);
                m += row * row.transpose();
                v += row * q[1];
            }
        }
        let sol = m.lu().solve(&v)?;
        p[0] = sol[0];
        p[1] = sol[1];
        p[4] = sol[2];
    }
    let mut lambda = 1e-3;
    let (mut jtj, mut jtr, mut rss) = normal_equations(frames, &p, t_mid);
    for _ in 0..100 {
        let mut a = jtj;
        for i in 0..5 {
            a[(i, i)] *= 1.0 + lambda;
        }
        let Some(step) = a.lu().solve(&jtr) else { break };
        let trial = p + step;
        let (tj, tr, trss) = normal_equations(frames, &trial, t_mid);
        if trss < rss {
            let converged = (rss - trss) < 1e-12 * rss.max(1e-30);
            p = trial;
            jtj = tj;
            jtr = tr;
            rss = trss;
            lambda = (lambda * 0.3).max(1e-9);
            if converged {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e9 {
                break;
            }
        }
    }
    if p[2] < 0.0 {
        // k < 0: the same wave written with the opposite sign of x; keep k > 0.
        p[2] = -p[2];
        p[3] = -p[3];
        p[0] = -p[0];
    }
    let mut res = Vec::with_capacity(n);
    residuals(frames, &p, t_mid, &mut res);
    // Residual correlations: along the body within frames, and in time at each station.
    let k = frames[0].xy.len();
    let same_k = frames.iter().all(|f| f.xy.len() == k);
    let rho_s = lag_one((0..frames.len()).flat_map(|fi| (1..k).map(move |i| (fi, i))).map(|(fi, i)| (res[fi * k + i - 1], res[fi * k + i])));
    let rho_t = if same_k { lag_one((1..frames.len()).flat_map(|fi| (0..k).map(move |i| (fi, i))).map(|(fi, i)| (res[(fi - 1) * k + i], res[fi * k + i]))) } else { 0.0 };
    let inflation = (1.0 + rho_s) / (1.0 - rho_s) * (1.0 + rho_t) / (1.0 - rho_t);
    let sigma2 = rss / (n as f64 - 5.0).max(1.0);
    let cov = jtj.try_inverse()? * (sigma2 * inflation);
    let mean = frames.iter().flat_map(|f| f.xy.iter().map(|q| q[1])).sum::<f64>() / n as f64;
    let tss: f64 = frames.iter().flat_map(|f| f.xy.iter().map(move |q| (q[1] - mean).powi(2))).sum();
    let amplitude = p[0].hypot(p[1]);
    // SE of A = √(a² + b²) by the delta method.
    let g = [p[0] / amplitude, p[1] / amplitude];
    let var_a = g[0] * g[0] * cov[(0, 0)] + 2.0 * g[0] * g[1] * cov[(0, 1)] + g[1] * g[1] * cov[(1, 1)];
    Some(WaveFit {
        amplitude,
        amplitude_se: var_a.max(0.0).sqrt(),
        k: p[2],
        k_se: cov[(2, 2)].max(0.0).sqrt(),
        omega: p[3],
        omega_se: cov[(3, 3)].max(0.0).sqrt(),
        phase: p[1].atan2(p[0]),
        offset: p[4],
        t_mid,
        r2: if tss > 0.0 { 1.0 - rss / tss } else { 0.0 },
        rms: (rss / n as f64).sqrt(),
        rho_s,
        rho_t,
        points: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_traveling_wave() {
        let (a, lambda, f) = (17.0, 80.0, 2.0);
        let (k, w) = (TAU / lambda, TAU * f);
        let frames: Vec<FramePoints> = (0..100)
            .map(|i| {
                let t = i as f64 / 250.0;
                FramePoints { t_s: t, xy: (0..41).map(|s| { let x = -45.0 + 90.0 * s as f64 / 40.0; [x, a * (k * x + w * t + 0.4).sin()] }).collect() }
            })
            .collect();
        let fit = fit_traveling_wave(&frames, k * 1.05, w * 0.97).unwrap();
        assert!((fit.amplitude - a).abs() < 1e-6 && (fit.wavelength() - lambda).abs() < 1e-6 && (fit.frequency() - f).abs() < 1e-8, "{fit:?}");
        assert!(fit.r2 > 0.999999);
    }
}
