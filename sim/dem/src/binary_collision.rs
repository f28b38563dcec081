//! Validation test 1: two equal spheres meeting head on. In the relative coordinate, the overlap
//! δ obeys m* δ̈ = −F_n(δ, −δ̇) (reduced mass m* = m/2), from δ = 0 at the impact speed v₀ until δ
//! returns to 0; the restitution is e = −δ̇_end / v₀.
//!
//! [`integrate`] steps that ODE with the engine's scheme — velocity Verlet, the viscous term
//! evaluated with the half-step velocity (as LIGGGHTS does) — at a given time step;
//! [`reference()`] is an independent solution: classical Runge–Kutta with 20 000 steps per
//! contact. Both locate the end of contact by interpolating within the step where δ turns
//! negative.

use super::contact::ContactLaw;

/// What one collision gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    pub restitution: f64,
    pub duration_s: f64,
    pub max_overlap_m: f64,
}

fn accel(law: &ContactLaw, m_eff: f64, delta: f64, rate: f64) -> f64 {
    -law.normal_force(delta, -rate) / m_eff
}

/// The engine's velocity-Verlet scheme at time step `dt`.
pub fn integrate(law: &ContactLaw, m_eff: f64, v0: f64, dt: f64) -> Collision {
    let (mut delta, mut rate, mut t) = (0.0f64, v0, 0.0f64);
    let mut a = accel(law, m_eff, delta, rate);
    let mut max_overlap = 0.0f64;
    loop {
        let half = rate + 0.5 * a * dt;
        let next = delta + half * dt;
        let a_next = accel(law, m_eff, next, half);
        let rate_next = half + 0.5 * a_next * dt;
        if next <= 0.0 && t > 0.0 {
            // The crossing within the step, and the rate there (linear in the step).
            let f = delta / (delta - next);
            return Collision { restitution: -(rate + f * (rate_next - rate)) / v0, duration_s: t + f * dt, max_overlap_m: max_overlap };
        }
        (delta, rate, a) = (next, rate_next, a_next);
        t += dt;
        max_overlap = max_overlap.max(delta);
        if t > 1e3 * law.contact_time(m_eff, v0) {
            return Collision { restitution: f64::NAN, duration_s: f64::INFINITY, max_overlap_m: max_overlap };
        }
    }
}

/// Classical fourth-order Runge–Kutta, 20 000 steps per (undamped) contact time.
pub fn reference(law: &ContactLaw, m_eff: f64, v0: f64) -> Collision {
    let h = law.contact_time(m_eff, v0) / 20_000.0;
    let f = |d: f64, r: f64| (r, accel(law, m_eff, d, r));
    let (mut d, mut r, mut t) = (0.0f64, v0, 0.0f64);
    let mut max_overlap = 0.0f64;
    loop {
        let (k1d, k1r) = f(d, r);
        let (k2d, k2r) = f(d + 0.5 * h * k1d, r + 0.5 * h * k1r);
        let (k3d, k3r) = f(d + 0.5 * h * k2d, r + 0.5 * h * k2r);
        let (k4d, k4r) = f(d + h * k3d, r + h * k3r);
        let nd = d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
        let nr = r + h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
        if nd <= 0.0 && t > 0.0 {
            let s = d / (d - nd);
            return Collision { restitution: -(r + s * (nr - r)) / v0, duration_s: t + s * h, max_overlap_m: max_overlap };
        }
        (d, r) = (nd, nr);
        t += h;
        max_overlap = max_overlap.max(d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::media::Medium;

    /// Over 0.1–2 m/s, for both media, with the time step a fiftieth of the contact time at the
    /// fastest impact, the engine's restitution and contact duration agree with the reference
    /// within 0.5 % (`cargo test -p sandswim-sim dem -- --nocapture` prints them).
    #[test]
    fn verlet_matches_the_reference_within_half_a_percent() {
        for medium in [Medium::glass_3mm(), Medium::plastic_6mm()] {
            let m_eff = medium.particle_mass() / 2.0;
            let law = medium.particle_particle;
            for v0 in [0.1, 0.2, 0.5, 1.0, 2.0] {
                let dt = law.contact_time(m_eff, 2.0) / 50.0;
                let (got, want) = (integrate(&law, m_eff, v0, dt), reference(&law, m_eff, v0));
                let e_err = (got.restitution / want.restitution - 1.0).abs();
                let t_err = (got.duration_s / want.duration_s - 1.0).abs();
                println!(
                    "{} v0 {v0} m/s: e {:.5} (reference {:.5}, {:+.3} %), contact {:.3} µs ({:.3}, {:+.3} %)",
                    medium.name,
                    got.restitution,
                    want.restitution,
                    100.0 * (got.restitution / want.restitution - 1.0),
                    got.duration_s * 1e6,
                    want.duration_s * 1e6,
                    100.0 * (got.duration_s / want.duration_s - 1.0)
                );
                assert!(
                    e_err < 5e-3 && t_err < 5e-3,
                    "{} at {v0} m/s: e {} vs {}, t {} vs {}",
                    medium.name,
                    got.restitution,
                    want.restitution,
                    got.duration_s,
                    want.duration_s
                );
                assert!(want.restitution > 0.0 && want.restitution < 1.0, "dissipative: e = {}", want.restitution);
            }
        }
    }

    /// Without damping the reference conserves energy (e = 1) and lasts the analytic t_c.
    #[test]
    fn reference_is_exact_without_damping() {
        let law = ContactLaw::new(2e6, 0.0, 0.0);
        let m_eff = Medium::glass_3mm().particle_mass() / 2.0;
        let c = reference(&law, m_eff, 1.0);
        assert!((c.restitution - 1.0).abs() < 1e-6, "{c:?}");
        assert!((c.duration_s / law.contact_time(m_eff, 1.0) - 1.0).abs() < 1e-4, "{c:?}");
    }
}
