//! The contact law of thesis eq. 2: F_n = k δ^{3/2} − G_n v_n δ^{1/2} normal to the contact,
//! F_s = μ F_n against the tangential sliding.
//!
//! δ is the overlap of the two surfaces, v_n the normal component of their relative velocity,
//! positive when they separate (so the viscous term adds to the repulsion while they approach
//! and takes from it while they part: it dissipates). The normal force never pulls (F_n ≥ 0).
//!
//! The Coulomb force is regularised at vanishing slip by a tangential spring per contact (the
//! Cundall–Strack history, as LIGGGHTS' `tangential history`): the contact remembers how far its
//! surfaces have slid, ξ, since they touched; the friction is −k_t ξ − γ_t v_t, and where that
//! exceeds μ F_n it is cut to μ F_n and the spring to what that force stretches. So a contact
//! that needs less than μ F_n to hold holds (static friction, no creep), a sliding contact
//! carries the full μ F_n at any slip speed (granular drag is rate independent), and neither
//! depends on the time step — which a cap per step (the force that stops the slip in one step,
//! m_t |v_t| / dt) did: its threshold slip, μ F_n dt / m_t, scaled with dt and made drag rate
//! dependent below a few mm/s. The spring follows the normal stiffness, k_t = (2/7) dF_n/dδ =
//! (2/7)(3/2) k δ^{1/2}, and the damping the normal damping, γ_t = (2/7) G_n δ^{1/2}: with the
//! tangential effective mass 2/7 of the reduced mass (a sphere that slides also rolls), the
//! tangential oscillation has the normal one's frequency and damping ratio, so the time step the
//! normal contact needs serves both.
//!
//! [`Tangential::Coulomb`] is the other choice, eq. 2 as the thesis writes it: F_s = μ F_n
//! against the slip with no memory, regularised at vanishing slip by capping it at the force
//! that stops the slip within one step, m_t |v_t| / dt (m_t = 2/7 of the reduced mass) — the
//! engine's friction before the springs. It holds no static load (a contact under less than
//! μ F_n creeps at the slip that cap gives), and its threshold slip μ F_n dt / m_t scales with
//! dt: the rod drags of `docs/dem-validation.md` measured both.

use super::vec3::{dot, scale, sub, V3};

/// How the tangential force holds at vanishing slip (see the module's text).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Tangential {
    /// A spring per contact, cut to μ F_n (Cundall–Strack): static friction without creep.
    #[default]
    Spring,
    /// μ F_n against the slip, capped at the force that stops the slip in a step: no memory.
    Coulomb,
}

impl Tangential {
    pub const ALL: [Tangential; 2] = [Tangential::Spring, Tangential::Coulomb];

    /// Its name in media and scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Tangential::Spring => "spring",
            Tangential::Coulomb => "coulomb",
        }
    }

    /// The law of a name, or an error listing the names.
    pub fn parse(name: &str) -> Result<Tangential, crate::DemError> {
        Tangential::ALL.into_iter().find(|t| t.name() == name).ok_or_else(|| crate::DemError::UnknownFriction(name.to_string()))
    }

    /// What beds, drags and files made with this law add to their names: nothing for the
    /// default springs, `-coulomb` otherwise.
    pub fn tag(self) -> &'static str {
        match self {
            Tangential::Spring => "",
            Tangential::Coulomb => "-coulomb",
        }
    }
}

/// The law's parameters (SI: k in N/m^{3/2}, G_n in N·s/m^{3/2}).
#[derive(Clone, Copy, PartialEq)]
pub struct ContactLaw {
    pub k: f64,
    pub g_n: f64,
    /// Friction coefficient of this pair of materials (particle–particle or particle–body).
    pub mu: f64,
    pub tangential: Tangential,
}

/// As derived, but the default tangential law left out: a prepared bed is recognised by its
/// spec's text, and beds prepared before the choice existed (all with springs) still are.
impl std::fmt::Debug for ContactLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("ContactLaw");
        d.field("k", &self.k).field("g_n", &self.g_n).field("mu", &self.mu);
        if self.tangential != Tangential::Spring {
            d.field("tangential", &self.tangential);
        }
        d.finish()
    }
}

/// k_t / (dF_n/dδ) and γ_t / (G_n δ^{1/2}): the tangential effective mass over the reduced mass.
pub const TANGENTIAL_RATIO: f64 = 2.0 / 7.0;

impl ContactLaw {
    /// The law with tangential springs.
    pub fn new(k: f64, g_n: f64, mu: f64) -> ContactLaw {
        ContactLaw { k, g_n, mu, tangential: Tangential::Spring }
    }

    /// Normal force magnitude (N) at overlap `delta` (m) and separation speed `v_sep` (m/s).
    #[inline(always)]
    pub fn normal_force(&self, delta: f64, v_sep: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        self.normal_force_rooted(delta, delta.sqrt(), v_sep)
    }

    /// [`ContactLaw::normal_force`] at a positive overlap whose square root `root` the caller
    /// has (the friction needs it too: one root a contact).
    #[inline(always)]
    pub fn normal_force_rooted(&self, delta: f64, root: f64, v_sep: f64) -> f64 {
        (self.k * delta * root - self.g_n * v_sep * root).max(0.0)
    }

    /// Friction (N) on a surface sliding at `slip` (m/s, in the contact plane, relative to the
    /// other surface) whose spring, turned into the contact plane and advanced by this step's
    /// slip, is `shear` (m); at overlap `delta` under normal force `f_n`. Returns the force and
    /// the spring to carry to the next step (shortened when the contact slides). `stop` is
    /// m_t / dt (kg/s), the Coulomb law's cap per unit slip (unused by the springs).
    #[inline(always)]
    pub fn friction(&self, f_n: f64, delta: f64, slip: V3, shear: V3, stop: f64) -> (V3, V3) {
        if f_n <= 0.0 || delta <= 0.0 {
            return ([0.0; 3], [0.0; 3]);
        }
        self.friction_rooted(f_n, delta.sqrt(), slip, shear, stop)
    }

    /// [`ContactLaw::friction`] at a positive overlap whose square root is `root`, under a
    /// positive normal force `f_n`.
    #[inline(always)]
    pub fn friction_rooted(&self, f_n: f64, root: f64, slip: V3, shear: V3, stop: f64) -> (V3, V3) {
        if self.tangential == Tangential::Coulomb {
            let s = dot(slip, slip).sqrt();
            if s <= 0.0 {
                return ([0.0; 3], [0.0; 3]);
            }
            // Per unit slip speed: Coulomb's force, or the force that stops the slip in a step.
            let per = (self.mu * f_n / s).min(stop);
            return (scale(slip, -per), [0.0; 3]);
        }
        let k_t = TANGENTIAL_RATIO * 1.5 * self.k * root;
        let gamma_t = TANGENTIAL_RATIO * self.g_n * root;
        let trial = [-k_t * shear[0] - gamma_t * slip[0], -k_t * shear[1] - gamma_t * slip[1], -k_t * shear[2] - gamma_t * slip[2]];
        let size2 = dot(trial, trial);
        let limit = self.mu * f_n;
        if size2 <= limit * limit {
            return (trial, shear);
        }
        // Sliding: the force cut to μ F_n, the spring to the length that gives it.
        let force = scale(trial, limit / size2.sqrt());
        let spring = [-(force[0] + gamma_t * slip[0]) / k_t, -(force[1] + gamma_t * slip[1]) / k_t, -(force[2] + gamma_t * slip[2]) / k_t];
        (force, spring)
    }

    /// Duration (s) of an undamped head-on contact at impact speed `v` (m/s) for reduced mass
    /// `m_eff` (kg): m δ̈ = −k δ^{3/2} gives δ_max = (5 m v² / 4k)^{2/5} and
    /// t_c = 2 (δ_max / v) ∫₀¹ (1 − u^{5/2})^{−1/2} du = 2.9432 δ_max / v.
    pub fn contact_time(&self, m_eff: f64, v: f64) -> f64 {
        let delta_max = (5.0 * m_eff * v * v / (4.0 * self.k)).powf(0.4);
        2.0 * HERTZ_INTEGRAL * delta_max / v
    }
}

/// A contact's spring carried into the contact plane of unit normal `n` (the surfaces have
/// turned since the last step), keeping its length, then advanced by `slip · dt`.
#[inline(always)]
pub fn advance_spring(shear: V3, n: V3, slip: V3, dt: f64) -> V3 {
    let before = dot(shear, shear);
    let mut s = sub(shear, scale(n, dot(shear, n)));
    if before > 0.0 {
        let after = dot(s, s);
        if after > 0.0 {
            s = scale(s, (before / after).sqrt());
        }
    }
    [s[0] + slip[0] * dt, s[1] + slip[1] * dt, s[2] + slip[2] * dt]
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
    fn normal_force_signs() {
        let law = ContactLaw::new(2e6, 15.0, 0.1);
        assert_eq!(law.normal_force(-1e-6, 0.0), 0.0);
        let elastic = law.normal_force(1e-5, 0.0);
        assert!((elastic - 2e6 * 1e-5f64.powf(1.5)).abs() < 1e-12);
        assert!(law.normal_force(1e-5, -0.5) > elastic, "approaching adds to the repulsion");
        assert!(law.normal_force(1e-5, 0.5) < elastic, "separating takes from it");
        assert_eq!(law.normal_force(1e-5, 1e3), 0.0, "never pulls");
    }

    /// A held contact pulls back with its spring (and no more than μ F_n); a sliding one gives
    /// μ F_n whatever the slip speed, and its spring is cut to the length of that force.
    #[test]
    fn friction_sticks_then_slides_at_mu_f_n() {
        let law = ContactLaw::new(2e6, 15.0, 0.1);
        let (delta, f_n): (f64, f64) = (1e-5, 1.0);
        let k_t = TANGENTIAL_RATIO * 1.5 * 2e6 * delta.sqrt();
        // A tiny stretch at rest: Hooke.
        let (f, s) = law.friction(f_n, delta, [0.0; 3], [1e-8, 0.0, 0.0], 0.0);
        assert!((f[0] + k_t * 1e-8).abs() < 1e-15 && s == [1e-8, 0.0, 0.0], "{f:?}");
        // Stretched past the limit, at slips of 1 µm/s and 1 m/s: μ F_n against the stretch.
        for slip in [1e-6, 1.0] {
            let (f, s) = law.friction(f_n, delta, [0.0, slip, 0.0], [0.0, 1e-3, 0.0], 0.0);
            assert!((f[1] + 0.1).abs() < 1e-12 && f[0] == 0.0, "{f:?}");
            assert!(s[1] > 0.0 && s[1] < 1e-3, "the spring is cut back: {s:?}");
            // The next step starts from the spring at the limit: still μ F_n, no more.
            let (again, _) = law.friction(f_n, delta, [0.0, slip, 0.0], s, 0.0);
            assert!((again[1] + 0.1).abs() < 1e-9, "{again:?}");
        }
        assert_eq!(law.friction(0.0, delta, [1.0; 3], [1e-3; 3], 0.0).0, [0.0; 3]);
    }

    /// The Coulomb law: μ F_n against a fast slip, the stopping force m_t |v_t| / dt against a
    /// slow one, no spring kept — and the spring law's Debug text unchanged by the choice.
    #[test]
    fn coulomb_friction_is_capped_by_the_stopping_force() {
        let law = ContactLaw { tangential: Tangential::Coulomb, ..ContactLaw::new(2e6, 15.0, 0.1) };
        let (delta, f_n, stop) = (1e-5, 1.0, 50.0);
        let (f, s) = law.friction(f_n, delta, [0.0, 1.0, 0.0], [0.0, 1e-3, 0.0], stop);
        assert!((f[1] + 0.1).abs() < 1e-12 && f[0] == 0.0 && s == [0.0; 3], "{f:?} {s:?}");
        let (f, _) = law.friction(f_n, delta, [1e-4, 0.0, 0.0], [0.0; 3], stop);
        assert!((f[0] + 50.0 * 1e-4).abs() < 1e-15, "slow slip: the stopping force, {f:?}");
        assert_eq!(law.friction(f_n, delta, [0.0; 3], [1e-3, 0.0, 0.0], stop).0, [0.0; 3], "no memory");
        assert_eq!(format!("{:?}", ContactLaw::new(2e6, 15.0, 0.1)), "ContactLaw { k: 2000000.0, g_n: 15.0, mu: 0.1 }");
        assert!(format!("{law:?}").contains("tangential: Coulomb"));
    }

    #[test]
    fn springs_turn_with_the_contact_plane() {
        // A spring along x, the normal tilted to (1, 0, 1)/√2: it lies in the new plane, as long.
        let n = [0.5f64.sqrt(), 0.0, 0.5f64.sqrt()];
        let s = advance_spring([1e-4, 0.0, 0.0], n, [0.0; 3], 1e-5);
        assert!(dot(s, n).abs() < 1e-18 && (dot(s, s).sqrt() - 1e-4).abs() < 1e-16, "{s:?}");
        let s = advance_spring([0.0; 3], [0.0, 0.0, 1.0], [0.2, 0.0, 0.0], 1e-5);
        assert!((s[0] - 2e-6).abs() < 1e-18);
    }
}
