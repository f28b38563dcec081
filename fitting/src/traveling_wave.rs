//! The joint spatiotemporal fit y(x, t) = A sin(k x + ω τ + φ + δ(τ)) + c(τ) over all stations
//! of all frames in a window, τ = t − t̄, x and y in a frame moving with the body at its mean
//! speed (each frame turned by its own yaw): the body's own undulation, so ω is the frequency
//! the body undulates at, not the (1 − η) f a lab-fixed point would see.
//!
//! The body's origin in that frame wobbles with its shape (the centroid is not fixed in the
//! wave), which shifts each frame's phase and offset periodically: δ(τ) and c(τ) are harmonics
//! at ω and 2ω, fitted with the wave — a linear trend of phase (ω) stays separate from them.
//!
//! Levenberg–Marquardt on the 13 parameters (a, b, k, ω, c₀, four of δ, four of c) with
//! y = a sin u + b cos u + c, started from the per-frame fits (median k; ω from the unwrapped
//! phase regression). The tracker's errors are smooth along the body and in time, so N points
//! carry fewer than N independent errors: the model covariance σ² (JᵀJ)⁻¹ is inflated by the
//! AR(1) factors (1 + ρ)/(1 − ρ) of the lag-one residual correlations along the body and in
//! time. It does not see errors that stay with a run throughout (a background model's residue
//! the body keeps crossing, a tracker's bias at bends); `docs/fitting.md` measures how often the
//! intervals cover the truth.

use nalgebra::{DMatrix, DVector};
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
    /// All parameters (see `model`).
    params: [f64; P],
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
    /// ∂y/∂x of the fitted wave at `x`, `t_s`.
    pub fn model_dx(&self, x: f64, t_s: f64) -> f64 {
        let p = &self.params;
        let tm = Temporal::at(p, t_s - self.t_mid);
        let (su, cu) = tm.phase(p, x).sin_cos();
        p[2] * (p[0] * cu - p[1] * su)
    }

    /// The fitted wave at body-frame `x` (mm) and time `t_s`.
    pub fn model(&self, x: f64, t_s: f64) -> f64 {
        Temporal::at(&self.params, t_s - self.t_mid).model(&self.params, x)
    }
    pub fn frequency_se(&self) -> f64 {
        self.omega_se / TAU
    }
}

/// Parameters: a, b, k, ω, c₀, then the phase jitter (d₁ₛ, d₁c, d₂ₛ, d₂c) and the lateral
/// offset's recoil (c₁ₛ, c₁c, c₂ₛ, c₂c) at ω and 2ω.
const P: usize = 13;

/// What the model is at one time τ = t − t̄, whatever the station: ωτ, its harmonics, the phase
/// jitter and lateral offset, and their derivatives with respect to ω (computed once a frame).
struct Temporal {
    tau: f64,
    w: f64,
    h: [f64; 4],
    jitter: f64,
    offset: f64,
    djitter: f64,
    doffset: f64,
}

impl Temporal {
    fn at(p: &[f64; P], tau: f64) -> Temporal {
        let w = p[3] * tau;
        let (s1, c1) = w.sin_cos();
        let (s2, c2) = (2.0 * w).sin_cos();
        Temporal {
            tau,
            w,
            h: [s1, c1, s2, c2],
            jitter: p[5] * s1 + p[6] * c1 + p[7] * s2 + p[8] * c2,
            offset: p[4] + p[9] * s1 + p[10] * c1 + p[11] * s2 + p[12] * c2,
            djitter: tau * (p[5] * c1 - p[6] * s1 + 2.0 * (p[7] * c2 - p[8] * s2)),
            doffset: tau * (p[9] * c1 - p[10] * s1 + 2.0 * (p[11] * c2 - p[12] * s2)),
        }
    }

    /// The wave's phase at body-frame x.
    #[inline]
    fn phase(&self, p: &[f64; P], x: f64) -> f64 {
        p[2] * x + self.w + self.jitter
    }

    #[inline]
    fn model(&self, p: &[f64; P], x: f64) -> f64 {
        let (s, c) = self.phase(p, x).sin_cos();
        p[0] * s + p[1] * c + self.offset
    }
}

/// Residuals (data − model) of every point, frame by frame.
fn residuals<'a>(frames: &'a [FramePoints], p: &[f64; P], t_mid: f64) -> impl Iterator<Item = f64> + 'a {
    let p = *p;
    frames.iter().flat_map(move |f| {
        let tm = Temporal::at(&p, f.t_s - t_mid);
        f.xy.iter().map(move |q| q[1] - tm.model(&p, q[0]))
    })
}

/// Frames a window needs before the recoil harmonics are fitted (twelve temporal parameters
/// in all); shorter windows fit the plain wave.
const FRAMES_FOR_HARMONICS: usize = 16;

/// Calls `visit(j, r)` for each point of frame `f`: the model's analytic Jacobian row and the
/// residual (data − model).
fn for_each_point(f: &FramePoints, p: &[f64; P], t_mid: f64, mut visit: impl FnMut(&[f64; P], f64)) {
    let tm = Temporal::at(p, f.t_s - t_mid);
    let [s1, c1, s2, c2] = tm.h;
    for q in &f.xy {
        let (su, cu) = tm.phase(p, q[0]).sin_cos();
        let r = q[1] - (p[0] * su + p[1] * cu + tm.offset);
        let g = p[0] * cu - p[1] * su;
        visit(&[su, cu, g * q[0], g * (tm.tau + tm.djitter) + tm.doffset, 1.0, g * s1, g * c1, g * s2, g * c2, s1, c1, s2, c2], r);
    }
}

fn active_params(frames: &[FramePoints]) -> usize {
    if frames.len() >= FRAMES_FOR_HARMONICS { P } else { 5 }
}

/// JᵀJ, Jᵀr and the residual sum of squares.
fn normal_equations(frames: &[FramePoints], p: &[f64; P], t_mid: f64) -> (DMatrix<f64>, DVector<f64>, f64) {
    let active = active_params(frames);
    // Accumulated in fixed arrays (the hot loop), converted once.
    let mut ata = [[0.0f64; P]; P];
    let mut atr = [0.0f64; P];
    let mut rss = 0.0;
    for f in frames {
        for_each_point(f, p, t_mid, |j, r| {
            for r_ in 0..active {
                atr[r_] += j[r_] * r;
                for c in r_..active {
                    ata[r_][c] += j[r_] * j[c];
                }
            }
            rss += r * r;
        });
    }
    let mut jtj = DMatrix::<f64>::zeros(P, P);
    let jtr = DVector::<f64>::from_column_slice(&atr);
    for r_ in 0..P {
        for c in r_..P {
            jtj[(r_, c)] = ata[r_][c];
            jtj[(c, r_)] = ata[r_][c];
        }
    }
    // Inactive parameters stay at zero: no gradient, unit curvature.
    for i in active..P {
        jtj[(i, i)] = 1.0;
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

/// Fits the window. `k0`, `omega0` start the search; `frames` (in time order) must hold ≥ 4
/// frames with the same number of stations.
pub fn fit_traveling_wave(frames: &[FramePoints], k0: f64, omega0: f64) -> Option<WaveFit> {
    if frames.len() < 3 {
        return None;
    }
    let t_mid = frames.iter().map(|f| f.t_s).sum::<f64>() / frames.len() as f64;
    let n: usize = frames.iter().map(|f| f.xy.len()).sum();
    if n <= 2 * P || frames.len() < 4 {
        return None;
    }
    // Linear start at (k0, ω0): a, b, c₀ by least squares.
    let mut p = [0.0; P];
    p[2] = k0;
    p[3] = omega0;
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
    for _ in 0..60 {
        let mut a = jtj.clone();
        for i in 0..P {
            a[(i, i)] *= 1.0 + lambda;
            a[(i, i)] += 1e-12;
        }
        let Some(step) = a.lu().solve(&jtr) else { break };
        let mut trial = p;
        for i in 0..P {
            trial[i] += step[i];
        }
        let trss: f64 = residuals(frames, &trial, t_mid).map(|r| r * r).sum();
        if trss < rss {
            let converged = (rss - trss) < 1e-10 * rss.max(1e-30);
            p = trial;
            (jtj, jtr, rss) = normal_equations(frames, &p, t_mid);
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
        for d in &mut p[5..9] {
            *d = -*d;
        }
    }
    let res: Vec<f64> = residuals(frames, &p, t_mid).collect();
    // Residual correlations: along the body within frames, and in time at each station.
    let k = frames[0].xy.len();
    let same_k = frames.iter().all(|f| f.xy.len() == k);
    let rho_s = lag_one((0..frames.len()).flat_map(|fi| (1..k).map(move |i| (fi, i))).map(|(fi, i)| (res[fi * k + i - 1], res[fi * k + i])));
    let rho_t = if same_k { lag_one((1..frames.len()).flat_map(|fi| (0..k).map(move |i| (fi, i))).map(|(fi, i)| (res[(fi - 1) * k + i], res[fi * k + i]))) } else { 0.0 };
    let inflation = (1.0 + rho_s) / (1.0 - rho_s) * (1.0 + rho_t) / (1.0 - rho_t);
    let sigma2 = rss / (n - active_params(frames)) as f64;
    let cov = jtj.try_inverse()? * (sigma2 * inflation);
    let mean = frames.iter().flat_map(|f| f.xy.iter().map(|q| q[1])).sum::<f64>() / n as f64;
    let tss: f64 = frames.iter().flat_map(|f| f.xy.iter().map(move |q| (q[1] - mean).powi(2))).sum();
    let amplitude = p[0].hypot(p[1]);
    // SE of A = √(a² + b²) by the delta method.
    let g = [p[0] / amplitude, p[1] / amplitude];
    let var_a = g[0] * g[0] * cov[(0, 0)] + 2.0 * g[0] * g[1] * cov[(0, 1)] + g[1] * g[1] * cov[(1, 1)];
    Some(WaveFit {
        params: p,
        amplitude,
        amplitude_se: var_a.max(0.0).sqrt(),
        k: p[2],
        k_se: cov[(2, 2)].max(0.0).sqrt(),
        omega: p[3],
        omega_se: cov[(3, 3)].max(0.0).sqrt(),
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
