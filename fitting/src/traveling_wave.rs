//! The joint spatiotemporal fit y(x, t) = A sin(k x + ω τ + φ + δ(τ)) + c(τ) over all stations
//! of all frames in a window, τ = t − t̄, x and y in a frame moving with the body at its mean
//! speed (each frame turned by its own yaw, fitted with the wave): the body's own undulation,
//! so ω is the frequency the body undulates at, not the (1 − η) f a lab-fixed point would see.
//!
//! The body's origin in that frame wobbles with its shape (the centroid is not fixed in the
//! wave), which shifts each frame's phase and offset periodically: δ(τ) and c(τ) are harmonics
//! of ω (up to four, as the sampling resolves), fitted with the wave — a linear trend of phase
//! (ω) stays separate from them.
//!
//! Levenberg–Marquardt on the 5 + 4H shared parameters (a, b, k, ω, c₀, then per harmonic δ's
//! and c's sine and cosine) with y = a sin u + b cos u + c and one yaw per frame, started from
//! the per-frame fits (median k; ω from the unwrapped phase regression). A yaw touches only its
//! frame's points, so the yaws are eliminated from each step (Schur complement) and the shared
//! parameters' covariance carries their uncertainty. (Settling yaw and wave in turn instead
//! converges slowly where a tracked line is shorter than the body, and stops biased: +0.3 % in A
//! and λ.) The tracker's errors are smooth along the body and in time, so N points carry fewer
//! than N independent errors: the covariance is a sandwich with the residuals' AR(1)
//! correlations along the body and in time ([`crate::ar1_sandwich`]); `docs/fitting.md`
//! measures how often the intervals cover the truth.

use crate::midline_series::is_found;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::TAU;

/// Points of one frame: its stations about its own origin, turned by −`yaw` and moved by
/// `offset` into the frame the wave is fitted in. `yaw` is where the fit starts; with
/// `fit_yaws` it is a parameter of the fit.
#[derive(Clone, Debug)]
pub struct FramePoints {
    pub t_s: f64,
    pub xy: Vec<[f64; 2]>,
    pub offset: [f64; 2],
    pub yaw: f64,
}

impl FramePoints {
    /// Points already in the wave's frame.
    pub fn placed(t_s: f64, xy: Vec<[f64; 2]>) -> FramePoints {
        FramePoints { t_s, xy, offset: [0.0; 2], yaw: 0.0 }
    }
}

/// The frame's points turned by −ψ about its origin (before the offset is added).
fn turned(p: [f64; 2], yaw: f64) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    [c * p[0] + s * p[1], -s * p[0] + c * p[1]]
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveFit {
    /// How the Levenberg–Marquardt iteration ended, and after how many steps.
    pub stop: LmStop,
    pub iterations: usize,
    pub amplitude: f64,
    pub amplitude_se: f64,
    /// SE of A/λ (from A's and k's joint covariance).
    pub amplitude_to_wavelength_se: f64,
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

/// How the joint fit's Levenberg–Marquardt iteration ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LmStop {
    /// An accepted step lowered the residual sum by under 10⁻¹⁰ of itself.
    Converged,
    /// The damping grew past 10⁹ without a step that lowered the residuals: a minimum to the
    /// precision the residuals carry.
    NoDescent,
    /// The normal equations were singular.
    Singular,
    /// [`LM_MAX_ITERATIONS`] steps without converging: the fit may not be at its minimum.
    IterationCap,
}

/// The most Levenberg–Marquardt steps a joint fit takes.
pub const LM_MAX_ITERATIONS: usize = 100;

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
    pub fn frequency_se(&self) -> f64 {
        self.omega_se / TAU
    }
}

/// Parameters: a, b, k, ω, c₀, then for each harmonic hω (h = 1..H) the phase jitter's and the
/// lateral offset's sine and cosine terms (dₕₛ, dₕc, cₕₛ, cₕc).
const P: usize = 5 + 4 * H;

/// Harmonics of ω in the phase jitter and the lateral offset, at most (a window fits as many as
/// its frames per cycle resolve, see [`crate::harmonics`]). Two leave the body's recoil in the residuals
/// (0.12 mm RMS on a rendered run's true mid-lines, and A, λ that shift by 0.2 % when the tips
/// are left out); four take it to 0.03 mm.
const H: usize = 4;

/// What the model is at one time τ = t − t̄, whatever the station: ωτ, its harmonics, the phase
/// jitter and lateral offset, and their derivatives with respect to ω (computed once a frame).
struct Temporal {
    tau: f64,
    w: f64,
    /// sin hωτ, cos hωτ for h = 1..H.
    h: [f64; 2 * H],
    jitter: f64,
    offset: f64,
    djitter: f64,
    doffset: f64,
}

impl Temporal {
    fn at(p: &[f64; P], tau: f64) -> Temporal {
        let w = p[3] * tau;
        let mut t = Temporal { tau, w, h: [0.0; 2 * H], jitter: 0.0, offset: p[4], djitter: 0.0, doffset: 0.0 };
        for j in 0..H {
            let m = (j + 1) as f64;
            let (s, c) = (m * w).sin_cos();
            t.h[2 * j] = s;
            t.h[2 * j + 1] = c;
            let (ds, dc, os, oc) = (p[5 + 4 * j], p[6 + 4 * j], p[7 + 4 * j], p[8 + 4 * j]);
            t.jitter += ds * s + dc * c;
            t.offset += os * s + oc * c;
            t.djitter += tau * m * (ds * c - dc * s);
            t.doffset += tau * m * (os * c - oc * s);
        }
        t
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

/// Residuals (data − model) of every point, frame by frame, with the frames' yaws `yaws`.
fn residuals<'a>(frames: &'a [FramePoints], p: &[f64; P], yaws: &'a [f64], t_mid: f64) -> impl Iterator<Item = f64> + 'a {
    let p = *p;
    frames.iter().zip(yaws).flat_map(move |(f, &yaw)| {
        let tm = Temporal::at(&p, f.t_s - t_mid);
        f.xy.iter()
            .map(move |q| {
                let r = turned(*q, yaw);
                r[1] + f.offset[1] - tm.model(&p, r[0] + f.offset[0])
            })
            .filter(|r| !r.is_nan())
    })
}

/// The parameters a window fits: the wave's five and four per harmonic it resolves.
fn active_params(frames: &[FramePoints], omega: f64) -> usize {
    let span = frames[frames.len() - 1].t_s - frames[0].t_s;
    5 + 4 * crate::harmonics::resolved(frames.len(), span, omega, H, 4, 16)
}

/// Calls `visit(j, j_yaw, r)` for each point of frame `f` turned by its yaw: the model's
/// analytic Jacobian row for the shared parameters, its derivative with respect to the frame's
/// yaw, and the residual (data − model). Turning by −ψ moves a point by ∂x/∂ψ = y′,
/// ∂y/∂ψ = −x′ (x′, y′ before the offset), so the model minus the data changes by x′ + F′ y′.
fn for_each_point(f: &FramePoints, p: &[f64; P], yaw: f64, t_mid: f64, mut visit: impl FnMut(&[f64; P], f64, f64)) {
    for_each_station(f, p, yaw, t_mid, |_, j, jy, r| visit(j, jy, r));
}

/// As [`for_each_point`], with each point's station (its index in the frame's `xy`); lost
/// points (NaN) are skipped.
fn for_each_station(f: &FramePoints, p: &[f64; P], yaw: f64, t_mid: f64, mut visit: impl FnMut(usize, &[f64; P], f64, f64)) {
    let tm = Temporal::at(p, f.t_s - t_mid);
    for (station, q) in f.xy.iter().enumerate().filter(|(_, q)| is_found(q)) {
        let t = turned(*q, yaw);
        let (x, y) = (t[0] + f.offset[0], t[1] + f.offset[1]);
        let (su, cu) = tm.phase(p, x).sin_cos();
        let r = y - (p[0] * su + p[1] * cu + tm.offset);
        let g = p[0] * cu - p[1] * su;
        let mut j = [0.0; P];
        j[..5].copy_from_slice(&[su, cu, g * x, g * (tm.tau + tm.djitter) + tm.doffset, 1.0]);
        for m in 0..H {
            let (s, c) = (tm.h[2 * m], tm.h[2 * m + 1]);
            j[5 + 4 * m..9 + 4 * m].copy_from_slice(&[g * s, g * c, s, c]);
        }
        visit(station, &j, t[0] + p[2] * g * t[1], r);
    }
}

/// The normal equations of the shared parameters and the frames' yaws. Each yaw touches only
/// its own frame's points, so JᵀJ is the shared block `g`, a column `c[i]` coupling frame i's
/// yaw to the shared parameters and a diagonal `d[i]`; `r`, `r_yaw` are Jᵀ(data − model).
struct Normal {
    g: [[f64; P]; P],
    r: [f64; P],
    c: Vec<[f64; P]>,
    d: Vec<f64>,
    r_yaw: Vec<f64>,
    rss: f64,
}

fn normal_equations(frames: &[FramePoints], p: &[f64; P], yaws: &[f64], fit_yaws: bool, active: usize, t_mid: f64) -> Normal {
    let mut n = Normal {
        g: [[0.0; P]; P],
        r: [0.0; P],
        c: vec![[0.0; P]; frames.len()],
        d: vec![1.0; frames.len()],
        r_yaw: vec![0.0; frames.len()],
        rss: 0.0,
    };
    for (i, f) in frames.iter().enumerate() {
        let (mut c, mut d, mut ry) = ([0.0; P], 0.0, 0.0);
        for_each_point(f, p, yaws[i], t_mid, |j, jy, r| {
            for a in 0..active {
                n.r[a] += j[a] * r;
                for b in a..active {
                    n.g[a][b] += j[a] * j[b];
                }
                c[a] += j[a] * jy;
            }
            d += jy * jy;
            ry += jy * r;
            n.rss += r * r;
        });
        if fit_yaws && d > 0.0 {
            (n.c[i], n.d[i], n.r_yaw[i]) = (c, d, ry);
        }
    }
    for a in 0..P {
        for b in 0..a {
            n.g[a][b] = n.g[b][a];
        }
    }
    // Inactive parameters stay at zero: no gradient, unit curvature.
    for a in active..P {
        n.g[a][a] = 1.0;
    }
    n
}

impl Normal {
    /// The shared block with the yaws eliminated, G − Σ cᵢcᵢᵀ/dᵢ (each diagonal scaled by
    /// 1 + `damping`), and its right-hand side.
    fn reduced(&self, damping: f64) -> (DMatrix<f64>, DVector<f64>) {
        let mut m = DMatrix::<f64>::from_fn(P, P, |a, b| self.g[a][b]);
        let mut v = DVector::<f64>::from_column_slice(&self.r);
        for a in 0..P {
            m[(a, a)] = m[(a, a)] * (1.0 + damping) + 1e-12;
        }
        for ((c, &d), &ry) in self.c.iter().zip(&self.d).zip(&self.r_yaw) {
            let d = d * (1.0 + damping);
            for a in 0..P {
                v[a] -= c[a] * ry / d;
                for b in 0..P {
                    m[(a, b)] -= c[a] * c[b] / d;
                }
            }
        }
        (m, v)
    }

    /// A damped Gauss–Newton step: the shared parameters' and each yaw's.
    fn step(&self, damping: f64) -> Option<(DVector<f64>, Vec<f64>)> {
        let (m, v) = self.reduced(damping);
        let dp = m.lu().solve(&v)?;
        let dyaw = self
            .c
            .iter()
            .zip(&self.d)
            .zip(&self.r_yaw)
            .map(|((c, &d), &ry)| (ry - (0..P).map(|a| c[a] * dp[a]).sum::<f64>()) / (d * (1.0 + damping)))
            .collect();
        Some((dp, dyaw))
    }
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
/// frames with the same number of stations. With `fit_yaws` each frame's yaw is fitted with
/// the wave (starting from its `yaw`); the yaws come back with the fit.
pub fn fit_traveling_wave(frames: &[FramePoints], k0: f64, omega0: f64, fit_yaws: bool) -> Option<(WaveFit, Vec<f64>)> {
    if frames.len() < 4 {
        return None;
    }
    let t_mid = frames.iter().map(|f| f.t_s).sum::<f64>() / frames.len() as f64;
    let n: usize = frames.iter().map(|f| f.xy.iter().filter(|q| is_found(q)).count()).sum();
    let unknowns = active_params(frames, omega0) + if fit_yaws { frames.len() } else { 0 };
    if n <= 2 * unknowns {
        return None;
    }
    let mut yaws: Vec<f64> = frames.iter().map(|f| f.yaw).collect();
    let active = active_params(frames, omega0);
    // Linear start at (k0, ω0): a, b, c₀ by least squares.
    let mut p = [0.0; P];
    p[2] = k0;
    p[3] = omega0;
    {
        let mut m = nalgebra::Matrix3::<f64>::zeros();
        let mut v = nalgebra::Vector3::<f64>::zeros();
        for f in frames {
            let dt = f.t_s - t_mid;
            for q in f.xy.iter().filter(|q| is_found(q)) {
                let t = turned(*q, f.yaw);
                let (s, c) = (k0 * (t[0] + f.offset[0]) + omega0 * dt).sin_cos();
                let row = nalgebra::Vector3::new(s, c, 1.0);
                m += row * row.transpose();
                v += row * (t[1] + f.offset[1]);
            }
        }
        let sol = m.lu().solve(&v)?;
        p[0] = sol[0];
        p[1] = sol[1];
        p[4] = sol[2];
    }
    let mut lambda = 1e-3;
    let mut normal = normal_equations(frames, &p, &yaws, fit_yaws, active, t_mid);
    let (mut stop, mut iterations) = (LmStop::IterationCap, 0);
    for _ in 0..LM_MAX_ITERATIONS {
        iterations += 1;
        let Some((dp, dyaw)) = normal.step(lambda) else {
            stop = LmStop::Singular;
            break;
        };
        let mut trial = p;
        for i in 0..P {
            trial[i] += dp[i];
        }
        let trial_yaws: Vec<f64> = yaws.iter().zip(&dyaw).map(|(y, d)| y + d).collect();
        let trss: f64 = residuals(frames, &trial, &trial_yaws, t_mid).map(|r| r * r).sum();
        if trss < normal.rss {
            let converged = (normal.rss - trss) < 1e-10 * normal.rss.max(1e-30);
            p = trial;
            yaws = trial_yaws;
            normal = normal_equations(frames, &p, &yaws, fit_yaws, active, t_mid);
            lambda = (lambda * 0.3).max(1e-9);
            if converged {
                stop = LmStop::Converged;
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e9 {
                stop = LmStop::NoDescent;
                break;
            }
        }
    }
    let res: Vec<f64> = residuals(frames, &p, &yaws, t_mid).collect();
    // Residual correlations: along the body within frames, and in time at each station, from
    // the residuals on the frames × stations grid (NaN where a point was lost: pairs with a
    // lost point are left out).
    let k = frames[0].xy.len();
    let same_k = frames.iter().all(|f| f.xy.len() == k);
    let grid: Vec<f64> = {
        let mut g = Vec::with_capacity(frames.len() * k);
        let mut next = res.iter();
        for f in frames {
            g.extend(f.xy.iter().map(|q| if is_found(q) { *next.next().expect("a residual per found point") } else { f64::NAN }));
        }
        g
    };
    let starts: Vec<usize> = frames
        .iter()
        .scan(0, |at, f| {
            let s = *at;
            *at += f.xy.len();
            Some(s)
        })
        .collect();
    let both = |(a, b): (f64, f64)| !a.is_nan() && !b.is_nan();
    let rho_s = lag_one(
        frames
            .iter()
            .zip(&starts)
            .flat_map(|(f, &s0)| (1..f.xy.len()).map(move |i| (s0 + i - 1, s0 + i)))
            .map(|(a, b)| (grid[a], grid[b]))
            .filter(|&p| both(p)),
    );
    let rho_t = if same_k {
        lag_one(
            (1..frames.len())
                .flat_map(|fi| (0..k).map(move |i| (fi, i)))
                .map(|(fi, i)| (grid[(fi - 1) * k + i], grid[fi * k + i]))
                .filter(|&p| both(p)),
        )
    } else {
        0.0
    };
    let rss = normal.rss;
    let sigma2 = rss / (n - active - if fit_yaws { frames.len() } else { 0 }) as f64;
    // The shared parameters' covariance, with the yaws' uncertainty carried and the residuals'
    // correlation along the body and in time (see `ar1_sandwich`); frames of unequal station
    // counts fall back to one AR(1) inflation factor.
    let cov = if same_k {
        let s_inv = normal.reduced(0.0).0.try_inverse()?;
        sandwich_cov(frames, &p, &yaws, fit_yaws, active, t_mid, rho_s, rho_t, &s_inv) * sigma2
    } else {
        let inflation = (1.0 + rho_s) / (1.0 - rho_s) * (1.0 + rho_t) / (1.0 - rho_t);
        normal.reduced(0.0).0.try_inverse()? * (sigma2 * inflation)
    };
    let placed: Vec<f64> = frames
        .iter()
        .zip(&yaws)
        .flat_map(|(f, &yaw)| f.xy.iter().filter(|q| is_found(q)).map(move |q| turned(*q, yaw)[1] + f.offset[1]))
        .collect();
    let mean = placed.iter().sum::<f64>() / n as f64;
    let tss: f64 = placed.iter().map(|y| (y - mean).powi(2)).sum();
    let amplitude = p[0].hypot(p[1]);
    // SE of A = √(a² + b²) by the delta method.
    let g = [p[0] / amplitude, p[1] / amplitude];
    let var_a = g[0] * g[0] * cov[(0, 0)] + 2.0 * g[0] * g[1] * cov[(0, 1)] + g[1] * g[1] * cov[(1, 1)];
    // A/λ = A k / 2π, with A's and k's covariance (their errors are correlated).
    let grad = [p[2] * g[0] / TAU, p[2] * g[1] / TAU, amplitude / TAU];
    let var_aol: f64 = (0..3).flat_map(|r| (0..3).map(move |c| (r, c))).map(|(r, c)| grad[r] * grad[c] * cov[(r, c)]).sum();
    let fit = WaveFit {
        stop,
        iterations,
        params: p,
        amplitude,
        amplitude_se: var_a.max(0.0).sqrt(),
        amplitude_to_wavelength_se: var_aol.max(0.0).sqrt(),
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
    };
    Some((fit, yaws))
}

/// [(JᵀJ)⁻¹ Jᵀ R J (JᵀJ)⁻¹] for the shared parameters (P × P, zero outside the active ones),
/// R = R_t ⊗ R_s, J = [G | Y] with G the shared parameters' columns and Y the yaws' (column f
/// nonzero only on frame f). With D = diag(YᵀY), C = (GᵀY) D⁻¹ and S = GᵀG − C (YᵀG) the Schur
/// complement (`s_inv` its inverse, from the normal equations the fit already has), the shared
/// rows of (JᵀJ)⁻¹ are S⁻¹ [I, −C], so the block is S⁻¹ Eᵀ R E S⁻¹ with E = G − Y Cᵀ: each
/// shared column less its projection on its frame's yaw column. O(n) in the points (R is
/// applied as two recursions).
#[allow(clippy::too_many_arguments)]
fn sandwich_cov(
    frames: &[FramePoints],
    p: &[f64; P],
    yaws: &[f64],
    fit_yaws: bool,
    active: usize,
    t_mid: f64,
    rho_s: f64,
    rho_t: f64,
    s_inv: &DMatrix<f64>,
) -> DMatrix<f64> {
    use crate::ar1_sandwich::apply_separable;
    let k = frames[0].xy.len();
    let n = frames.len() * k;
    let mut e = vec![0.0; active * n]; // column-major: e[c * n + i]
    let mut y = vec![0.0; k];
    for (fi, f) in frames.iter().enumerate() {
        // A lost point's row stays zero: the sandwich then weighs the found points' residual
        // correlation alone (Σ's block of the found points).
        y.iter_mut().for_each(|v| *v = 0.0);
        for_each_station(f, p, yaws[fi], t_mid, |s, j, jy, _| {
            for c in 0..active {
                e[c * n + fi * k + s] = j[c];
            }
            y[s] = jy;
        });
        if fit_yaws {
            // This frame's yaw eliminated: each column less its projection on y_f.
            let d: f64 = y.iter().map(|v| v * v).sum();
            if d > 0.0 {
                let gy: Vec<f64> = (0..active).map(|c| (0..k).map(|s| e[c * n + fi * k + s] * y[s]).sum::<f64>()).collect();
                for r in 0..active {
                    for s in 0..k {
                        e[r * n + fi * k + s] -= gy[r] / d * y[s];
                    }
                }
            }
        }
    }
    let mut re = e.clone();
    for c in 0..active {
        apply_separable(&mut re[c * n..(c + 1) * n], k, rho_s, rho_t);
    }
    let middle =
        DMatrix::from_fn(active, active, |r, c| e[r * n..(r + 1) * n].iter().zip(&re[c * n..(c + 1) * n]).map(|(a, b)| a * b).sum::<f64>());
    // S⁻¹'s active block (the inactive parameters are uncoupled: unit rows of their own).
    let s_act = s_inv.view((0, 0), (active, active));
    let block = s_act * middle * s_act;
    let mut cov = DMatrix::<f64>::zeros(P, P);
    cov.view_mut((0, 0), (active, active)).copy_from(&block);
    cov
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
                FramePoints::placed(
                    t,
                    (0..41)
                        .map(|s| {
                            let x = -45.0 + 90.0 * s as f64 / 40.0;
                            [x, a * (k * x + w * t + 0.4).sin()]
                        })
                        .collect(),
                )
            })
            .collect();
        let (fit, _) = fit_traveling_wave(&frames, k * 1.05, w * 0.97, false).unwrap();
        assert!(
            (fit.amplitude - a).abs() < 1e-6 && (fit.wavelength() - lambda).abs() < 1e-6 && (fit.frequency() - f).abs() < 1e-8,
            "{fit:?}"
        );
        // Its end is reported: at the minimum (noise-free residuals fall until no step lowers
        // them), well within the cap.
        assert!(
            matches!(fit.stop, LmStop::Converged | LmStop::NoDescent) && fit.iterations < LM_MAX_ITERATIONS / 2,
            "{:?} after {}",
            fit.stop,
            fit.iterations
        );
        assert!(fit.r2 > 0.999999);
    }

    #[test]
    fn fits_each_frames_yaw_with_the_wave() {
        // Each frame of a traveling wave turned by its own yaw (up to ±0.15 rad) and started
        // from zero yaw: the fit recovers wave and yaws.
        let (a, lambda, f) = (15.0, 90.0, 3.0);
        let (k, w) = (TAU / lambda, TAU * f);
        let yaw_of = |i: usize| 0.15 * (0.37 * i as f64).sin();
        let frames: Vec<FramePoints> = (0..120)
            .map(|i| {
                let t = i as f64 / 250.0;
                let (s, c) = yaw_of(i).sin_cos();
                // Points in the wave's frame, turned by +yaw (the fit turns them back by −yaw).
                let xy = (0..41)
                    .map(|j| {
                        let x = -50.0 + 100.0 * j as f64 / 40.0;
                        let y = a * (k * x + w * t + 0.4).sin();
                        [c * x - s * y, s * x + c * y]
                    })
                    .collect();
                FramePoints { t_s: t, xy, offset: [0.0; 2], yaw: 0.0 }
            })
            .collect();
        let (fit, yaws) = fit_traveling_wave(&frames, k * 1.03, w * 0.98, true).unwrap();
        assert!(
            (fit.amplitude - a).abs() < 1e-6 && (fit.wavelength() - lambda).abs() < 1e-6 && (fit.frequency() - f).abs() < 1e-8,
            "{fit:?}"
        );
        for (i, y) in yaws.iter().enumerate() {
            assert!((y - yaw_of(i)).abs() < 1e-8, "frame {i}: {y} vs {}", yaw_of(i));
        }
        // Held at zero instead, the turned frames cannot be fitted as well.
        let (held, _) = fit_traveling_wave(&frames, k, w, false).unwrap();
        assert!(held.r2 < fit.r2 - 1e-3, "{} {}", held.r2, fit.r2);
    }
}
