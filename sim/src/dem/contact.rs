//! The contact law of thesis eq. 2: F_n = k δ^{3/2} − G_n v_n δ^{1/2} normal to the contact,
//! F_s = μ F_n against the tangential sliding.
//!
//! δ is the overlap of the two surfaces, v_n the normal component of their relative velocity,
//! positive when they separate (so the viscous term adds to the repulsion while they approach
//! and takes from it while they part: it dissipates). The normal force never pulls (F_n ≥ 0).
//! The Coulomb force is regularised at vanishing slip: it is never more than the force that
//! would stop the slip within one time step, m_t |v_t| / dt (m_t the contact's tangential
//! effective mass, 2/7 of the reduced mass for spheres that also roll). So a contact at rest
//! does not chatter between ±μ F_n from one step to the next — the force follows the slip down
//! to zero smoothly — and a contact that needs less than μ F_n to hold does hold, as static
//! friction does (a regularisation by a slip speed, μ F_n tanh(|v_t|/v_reg), cannot: its
//! contacts creep at about v_reg under any load, and it chatters when μ F_n dt / (m v_reg) > 2,
//! which a 3 mm bed reaches 20 grains down). `v_reg` can still be set (> 0) to smooth further.

/// The law's parameters (SI: k in N/m^{3/2}, G_n in N·s/m^{3/2}).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    pub k: f64,
    pub g_n: f64,
    /// Friction coefficient of this pair of materials (particle–particle or particle–body).
    pub mu: f64,
    /// Slip speed (m/s) below which friction is also scaled by tanh(|v_t|/v_reg); 0 for none.
    pub v_reg: f64,
}

impl ContactLaw {
    /// Normal force magnitude (N) at overlap `delta` (m) and separation speed `v_sep` (m/s).
    #[inline]
    pub fn normal_force(&self, delta: f64, v_sep: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        let root = delta.sqrt();
        (self.k * delta * root - self.g_n * v_sep * root).max(0.0)
    }

    /// Tangential force (N) opposing the slip velocity `v_t` (m/s, in the contact plane);
    /// `stop` = m_t / dt (kg/s), so the force is at most what stops the slip in one step.
    #[inline]
    pub fn friction(&self, f_n: f64, v_t: [f64; 3], stop: f64) -> [f64; 3] {
        let s = (v_t[0] * v_t[0] + v_t[1] * v_t[1] + v_t[2] * v_t[2]).sqrt();
        if s <= 0.0 || f_n <= 0.0 {
            return [0.0; 3];
        }
        let coulomb = if self.v_reg > 0.0 { self.mu * f_n * (s / self.v_reg).tanh() } else { self.mu * f_n };
        // Per unit slip speed: the Coulomb force, or the force that stops the slip in a step.
        let per = (coulomb / s).min(stop);
        [-per * v_t[0], -per * v_t[1], -per * v_t[2]]
    }

    /// Duration (s) of an undamped head-on contact at impact speed `v` (m/s) for reduced mass
    /// `m_eff` (kg): m δ̈ = −k δ^{3/2} gives δ_max = (5 m v² / 4k)^{2/5} and
    /// t_c = 2 (δ_max / v) ∫₀¹ (1 − u^{5/2})^{−1/2} du = 2.9432 δ_max / v.
    pub fn contact_time(&self, m_eff: f64, v: f64) -> f64 {
        let delta_max = (5.0 * m_eff * v * v / (4.0 * self.k)).powf(0.4);
        2.0 * HERTZ_INTEGRAL * delta_max / v
    }
}

/// ∫₀¹ (1 − u^{5/2})^{−1/2} du = (2/5) B(2/5, 1/2) = (2/5) Γ(2/5) √π / Γ(9/10) (checked by
/// quadrature in the test).
pub const HERTZ_INTEGRAL: f64 = 1.471_638;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_integral_is_right() {
        // Substitute u = 1 − s² to remove the endpoint singularity: du = −2s ds.
        let n = 200_000;
        let f = |s: f64| {
            let u: f64 = 1.0 - s * s;
            2.0 * s / (1.0 - u.powf(2.5)).sqrt()
        };
        let h = 1.0 / n as f64;
        let integral: f64 = (0..n).map(|i| f((i as f64 + 0.5) * h) * h).sum();
        assert!((integral - HERTZ_INTEGRAL).abs() < 1e-4, "{integral}");
    }

    #[test]
    fn force_signs() {
        let law = ContactLaw { k: 2e6, g_n: 15.0, mu: 0.1, v_reg: 1e-3 };
        assert_eq!(law.normal_force(-1e-6, 0.0), 0.0);
        let elastic = law.normal_force(1e-5, 0.0);
        assert!((elastic - 2e6 * 1e-5f64.powf(1.5)).abs() < 1e-12);
        assert!(law.normal_force(1e-5, -0.5) > elastic, "approaching adds to the repulsion");
        assert!(law.normal_force(1e-5, 0.5) < elastic, "separating takes from it");
        assert_eq!(law.normal_force(1e-5, 1e3), 0.0, "never pulls");
        let f = law.friction(1.0, [0.3, 0.0, -0.4], 1e3);
        assert!((f[0] + 0.1 * 0.6).abs() < 1e-9 && (f[2] - 0.1 * 0.8).abs() < 1e-9);
        let slow = ContactLaw { v_reg: 0.0, ..law }.friction(1.0, [1e-6, 0.0, 0.0], 1e3);
        assert!((slow[0] + 1e-3).abs() < 1e-12, "near zero slip, the force that stops it in a step: {slow:?}");
        let smooth = ContactLaw { v_reg: 1e-3, ..law }.friction(1.0, [1e-4, 0.0, 0.0], 1e9);
        assert!((smooth[0] + 0.1 * (0.1f64).tanh()).abs() < 1e-9, "{smooth:?}");
    }
}
