//! A smooth force law fitted to an RFT table's drags, so the swimmer's force balance sees a law
//! whose slope does not jump at the table's nodes. The form is granular RFT's (Maladen, Ding,
//! Li & Goldman 2009, Science 325, 314, whose drags of a cylinder in glass beads it fitted):
//!
//! - across the element: perp(ψ) = C_S sin β₀ with tan β₀ = γ sin ψ, that is
//!   C_S γ sin ψ / √(1 + γ² sin² ψ) — zero moving along itself, rising steeply and flattening
//!   towards broadside as granular drags do;
//! - along it: par(ψ) = C_F cos ψ + C_L (1 − sin ψ) — zero moving across itself.
//!
//! `par` is linear in (C_F, C_L): least squares, each kept ≥ 0. `perp` is linear in C_S for a
//! given γ: the best C_S in closed form, γ by Brent's method (argmin's `BrentOpt`, through the fitter's `refine`) over ln γ.

use sandswim_fitting::refine;
use serde::{Deserialize, Serialize};

/// The fitted law's parameters and how far the table's points lie from it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LawFit {
    /// perp's scale C_S (N/m) and steepness γ.
    pub c_s_n_per_m: f64,
    pub gamma: f64,
    /// par's C_F and C_L (N/m).
    pub c_f_n_per_m: f64,
    pub c_l_n_per_m: f64,
    /// Root-mean-square residual of the table's points about the fit (N/m), across and along
    /// (the points the symmetry sets to zero left out).
    pub perp_rms_n_per_m: f64,
    pub par_rms_n_per_m: f64,
    /// The largest residual over both, relative to the table's largest force.
    pub worst_relative: f64,
}

/// Bounds of γ's search: from nearly sin ψ (γ → 0 scales as γ sin ψ) to nearly a step.
const GAMMA_RANGE: (f64, f64) = (1e-2, 1e3);

impl LawFit {
    /// (perp, par, ∂perp/∂ψ, ∂par/∂ψ) at the angle whose sine and cosine are `s`, `c` (both ≥ 0):
    /// the force balance has them from the velocity's components without a trigonometric call.
    #[inline]
    pub fn at_sin_cos(&self, s: f64, c: f64) -> [f64; 4] {
        let g = self.gamma;
        let q = 1.0 + g * g * s * s;
        let root = q.sqrt();
        let perp = self.c_s_n_per_m * g * s / root;
        let dperp = self.c_s_n_per_m * g * c / (q * root);
        let par = self.c_f_n_per_m * c + self.c_l_n_per_m * (1.0 - s);
        let dpar = -self.c_f_n_per_m * s - self.c_l_n_per_m * c;
        [perp, par, dperp, dpar]
    }

    /// (perp, par) at ψ (radians, in [0, π/2]).
    pub fn at(&self, psi: f64) -> (f64, f64) {
        let (s, c) = psi.clamp(0.0, std::f64::consts::FRAC_PI_2).sin_cos();
        let [perp, par, ..] = self.at_sin_cos(s, c);
        (perp, par)
    }

    /// The law through a table: angles (°, 0–90), forces across and along (N/m). Refused when a
    /// component has no point off its symmetry zero.
    pub fn fit(psi_deg: &[f64], perp: &[f64], par: &[f64]) -> Result<LawFit, String> {
        let sc: Vec<(f64, f64)> = psi_deg.iter().map(|d| d.to_radians().sin_cos()).collect();
        // Across: the points with sin ψ > 0; along: those with cos ψ > 0 (to rounding).
        let across: Vec<(f64, f64)> = sc.iter().zip(perp).filter(|((s, _), _)| *s > 1e-9).map(|(&(s, _), &y)| (s, y)).collect();
        let along: Vec<(f64, f64, f64)> = sc.iter().zip(par).filter(|((_, c), _)| *c > 1e-9).map(|(&(s, c), &y)| (s, c, y)).collect();
        if across.is_empty() || along.is_empty() {
            return Err("the table needs a force across at some ψ > 0° and one along at some ψ < 90°".into());
        }
        // perp for a given γ: g(ψ) = γ s / √(1 + γ² s²), C_S = Σ y g / Σ g² (≥ 0).
        let perp_for = |gamma: f64| {
            let g: Vec<f64> = across.iter().map(|(s, _)| gamma * s / (1.0 + gamma * gamma * s * s).sqrt()).collect();
            let c_s = (across.iter().zip(&g).map(|((_, y), g)| y * g).sum::<f64>() / g.iter().map(|g| g * g).sum::<f64>()).max(0.0);
            let sse = across.iter().zip(&g).map(|((_, y), g)| (y - c_s * g).powi(2)).sum::<f64>();
            (c_s, sse)
        };
        let (lo, hi) = (GAMMA_RANGE.0.ln(), GAMMA_RANGE.1.ln());
        // A coarse scan brackets the minimum (the cost need not be unimodal over six decades),
        // Brent refines it.
        let steps = 60;
        let at = |k: usize| lo + (hi - lo) * k as f64 / steps as f64;
        let best_k = (0..=steps).min_by(|&a, &b| perp_for(at(a).exp()).1.total_cmp(&perp_for(at(b).exp()).1)).unwrap_or(0);
        let (a, b) = (at(best_k.saturating_sub(1)), at((best_k + 1).min(steps)));
        let gamma = refine::minimum_in(|ln_gamma| perp_for(ln_gamma.exp()).1, a, b).x.exp();
        let (c_s, perp_sse) = perp_for(gamma);
        let (c_f, c_l) = nonnegative_least_squares_2(&along.iter().map(|&(s, c, y)| ([c, 1.0 - s], y)).collect::<Vec<_>>());
        let par_sse = along.iter().map(|&(s, c, y)| (y - c_f * c - c_l * (1.0 - s)).powi(2)).sum::<f64>();
        let mut fit = LawFit {
            c_s_n_per_m: c_s,
            gamma,
            c_f_n_per_m: c_f,
            c_l_n_per_m: c_l,
            perp_rms_n_per_m: (perp_sse / across.len() as f64).sqrt(),
            par_rms_n_per_m: (par_sse / along.len() as f64).sqrt(),
            worst_relative: 0.0,
        };
        let scale = perp.iter().chain(par).fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
        fit.worst_relative = psi_deg
            .iter()
            .zip(perp.iter().zip(par))
            .map(|(&d, (&p, &q))| {
                let (fp, fq) = fit.at(d.to_radians());
                (fp - p).abs().max((fq - q).abs())
            })
            .fold(0.0, f64::max)
            / scale;
        Ok(fit)
    }
}

/// Least squares of y ≈ a x₀ + b x₁ over `rows` with a, b ≥ 0: the unconstrained solution when
/// both are, else the better of the two one-parameter fits.
fn nonnegative_least_squares_2(rows: &[([f64; 2], f64)]) -> (f64, f64) {
    let dot = |i: usize, j: usize| rows.iter().map(|(x, _)| x[i] * x[j]).sum::<f64>();
    let xy = |i: usize| rows.iter().map(|(x, y)| x[i] * y).sum::<f64>();
    let (a00, a01, a11, b0, b1) = (dot(0, 0), dot(0, 1), dot(1, 1), xy(0), xy(1));
    let det = a00 * a11 - a01 * a01;
    if det.abs() > 1e-12 * (a00 * a11).max(f64::MIN_POSITIVE) {
        let (a, b) = ((b0 * a11 - b1 * a01) / det, (a00 * b1 - a01 * b0) / det);
        if a >= 0.0 && b >= 0.0 {
            return (a, b);
        }
    }
    let sse = |a: f64, b: f64| rows.iter().map(|(x, y)| (y - a * x[0] - b * x[1]).powi(2)).sum::<f64>();
    let only_a = if a00 > 0.0 { (b0 / a00).max(0.0) } else { 0.0 };
    let only_b = if a11 > 0.0 { (b1 / a11).max(0.0) } else { 0.0 };
    if sse(only_a, 0.0) <= sse(0.0, only_b) {
        (only_a, 0.0)
    } else {
        (0.0, only_b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points drawn from the form itself come back: the parameters and a zero residual.
    #[test]
    fn a_table_on_the_form_gives_its_parameters_back() {
        let truth = LawFit {
            c_s_n_per_m: 25.0,
            gamma: 3.2,
            c_f_n_per_m: 2.1,
            c_l_n_per_m: 1.0,
            perp_rms_n_per_m: 0.0,
            par_rms_n_per_m: 0.0,
            worst_relative: 0.0,
        };
        let psi = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0];
        let (perp, par): (Vec<f64>, Vec<f64>) = psi.iter().map(|d: &f64| truth.at(d.to_radians())).unzip();
        let fit = LawFit::fit(&psi, &perp, &par).unwrap();
        assert!((fit.gamma / truth.gamma - 1.0).abs() < 1e-5, "{fit:?}");
        assert!((fit.c_s_n_per_m / truth.c_s_n_per_m - 1.0).abs() < 1e-5, "{fit:?}");
        assert!((fit.c_f_n_per_m - 2.1).abs() < 1e-9 && (fit.c_l_n_per_m - 1.0).abs() < 1e-9, "{fit:?}");
        assert!(fit.worst_relative < 1e-5, "{fit:?}");
        // The symmetry zeros hold by the form.
        let (p0, _) = fit.at(0.0);
        let (_, q90) = fit.at(std::f64::consts::FRAC_PI_2);
        assert!(p0 == 0.0 && q90.abs() < 1e-12);
    }

    /// A table off the form is fitted with its misfit reported, not hidden; the slopes are
    /// the values' derivatives.
    #[test]
    fn a_table_off_the_form_reports_its_residuals_and_slopes_are_derivatives() {
        let psi = [0.0, 22.5, 45.0, 67.5, 90.0];
        // par rising from 0° to 22.5° (as a DEM element's does): the form cannot.
        let (perp, par) = ([0.0, 18.0, 21.8, 23.8, 24.4], [3.09, 3.18, 2.32, 1.13, 0.0]);
        let fit = LawFit::fit(&psi, &perp, &par).unwrap();
        assert!(fit.par_rms_n_per_m > 0.05 && fit.worst_relative > 0.003, "{fit:?}");
        assert!(fit.perp_rms_n_per_m < 0.5, "{fit:?}");
        for k in 1..90 {
            let psi = (k as f64).to_radians();
            let h = 1e-6;
            let (s, c) = psi.sin_cos();
            let [_, _, dp, dq] = fit.at_sin_cos(s, c);
            let (up, down) = (fit.at(psi + h), fit.at(psi - h));
            assert!((dp - (up.0 - down.0) / (2.0 * h)).abs() < 1e-5 * (1.0 + dp.abs()), "ψ {k}°");
            assert!((dq - (up.1 - down.1) / (2.0 * h)).abs() < 1e-5 * (1.0 + dq.abs()), "ψ {k}°");
        }
        assert!(LawFit::fit(&[0.0, 90.0], &[0.0, 0.0], &[0.0, 0.0]).is_ok());
        assert!(LawFit::fit(&[0.0], &[0.0], &[1.0]).is_err());
    }

    #[test]
    fn least_squares_keeps_its_coefficients_not_negative() {
        // y = 2 x0 − 1 x1 exactly: the constraint takes b to 0 and refits a.
        let rows: Vec<([f64; 2], f64)> = [([1.0, 0.0], 2.0), ([1.0, 1.0], 1.0), ([0.5, 1.0], 0.0)].to_vec();
        let (a, b) = nonnegative_least_squares_2(&rows);
        assert!(a >= 0.0 && b == 0.0, "{a} {b}");
        let exact: Vec<([f64; 2], f64)> = [([1.0, 0.0], 2.0), ([1.0, 1.0], 3.0), ([0.5, 1.0], 2.0)].to_vec();
        let (a, b) = nonnegative_least_squares_2(&exact);
        assert!((a - 2.0).abs() < 1e-12 && (b - 1.0).abs() < 1e-12);
    }
}
