//! The body's tightest bend against its width. Where the centre line's radius of curvature falls
//! below the body's half-width, the inside of the bend would pass through itself: a real body
//! cannot bend so (its flesh is in the way), the DEM's rigid segments can, and grains caught in
//! the fold are crushed between segments closing on them from both sides (loads no force chain
//! of the bed carries, [`crate::dem_tier::crush`]) — their reaction
//! kicks the body. For the traveling wave of eq. 3 the curvature peaks at A k² = 4π² (A/λ)/λ,
//! and with ξ = 1 on the 120 mm sandfish (half-width 8 mm) the radius reaches the half-width
//! near A/λ 0.26 (on the 50-segment chain, radius over half-width 1.45 at A/λ 0.2, 1.06 at
//! 0.25, 0.81 at 0.3, 0.52 at 0.4; at A/λ 0.2 it is 0.92 with ξ = 1.6): the upper half of the
//! thesis' amplitude sweep bends the model tighter than its width allows.

use crate::body::Body;
use crate::gait::Gait;
use crate::shape::shape_with;

/// The tightest bend of a body over a cycle of its gait.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bend {
    /// The centre line's radius of curvature there (mm): the mean length of the two segments
    /// over the joint's angle.
    pub radius_mm: f64,
    /// The body's half-width at that joint (mm).
    pub half_width_mm: f64,
    /// Where along the body (mm from the snout) and when in the cycle (fraction of a period).
    pub s_mm: f64,
    pub phase: f64,
}

impl Bend {
    /// Radius over half-width: below 1 the inside of the bend folds onto itself.
    pub fn ratio(&self) -> f64 {
        self.radius_mm / self.half_width_mm
    }

    pub fn folds(&self) -> bool {
        self.ratio() < 1.0
    }

    /// What a run's log says when the bend folds.
    pub fn warning(&self) -> String {
        format!(
            "the body bends tighter than its width allows: a {:.1} mm radius of curvature {:.0} mm from the snout against its {:.1} mm \
                half-width (ratio {:.2}), so the inside of the bend folds onto itself; the DEM's rigid segments crush the grains caught \
                there and their reaction kicks the body (see the run's peak overlap)",
            self.radius_mm,
            self.s_mm,
            self.half_width_mm,
            self.ratio()
        )
    }
}

/// The bend with the smallest radius-to-half-width ratio over `instants` instants of a cycle and
/// every joint between segments (a straight body's ratio is infinite).
pub fn tightest_bend(body: &Body, gait: &Gait, instants: usize) -> Bend {
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let lengths = &body.segment_length_mm;
    let mut s_joint = Vec::with_capacity(lengths.len());
    let mut s = 0.0;
    for l in lengths {
        s += l;
        s_joint.push(s);
    }
    let mut best = Bend { radius_mm: f64::INFINITY, half_width_mm: 0.5 * body.max_width_mm, s_mm: 0.0, phase: 0.0 };
    let period = 1.0 / gait.frequency_hz();
    for q in 0..instants.max(1) {
        let phase = q as f64 / instants.max(1) as f64;
        let shape = shape_with(body, gait, geometry, phase * period);
        for (j, angle) in shape.joint_angles().iter().enumerate() {
            let half_width = 0.5 * body.width_at(s_joint[j]);
            if angle.abs() < 1e-12 || half_width <= 0.0 {
                continue;
            }
            let radius = 0.5 * (lengths[j] + lengths[j + 1]) / angle.abs();
            if radius / half_width < best.ratio() {
                best = Bend { radius_mm: radius, half_width_mm: half_width, s_mm: s_joint[j], phase };
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sandfish_at(a_over_l: f64) -> Bend {
        let body = crate::body::sandfish(50);
        tightest_bend(&body, &Gait::TravelingWave { amplitude_to_wavelength: a_over_l, periods_on_body: 1.0, frequency_hz: 2.0 }, 64)
    }

    /// On the 50-segment chain the joints sample eq. 3's curvature A k² (k = 2π/λ): the tightest
    /// radius is within a few per cent of 1/(A k²) wherever the body is full width at a crest.
    #[test]
    fn the_tightest_bend_is_the_wave_s_curvature() {
        let body = crate::body::sandfish(50);
        for a_over_l in [0.1, 0.2, 0.35] {
            let gait = Gait::TravelingWave { amplitude_to_wavelength: a_over_l, periods_on_body: 1.0, frequency_hz: 2.0 };
            let (lambda, amplitude) = gait.traveling_wave_geometry(body.length_mm).unwrap();
            let k = std::f64::consts::TAU / lambda;
            let expected = 1.0 / (amplitude * k * k);
            let bend = tightest_bend(&body, &gait, 64);
            assert!(
                (bend.radius_mm / expected - 1.0).abs() < 0.05,
                "A/λ {a_over_l}: radius {} mm against 1/(A k²) = {expected} mm",
                bend.radius_mm
            );
            assert_eq!(bend.half_width_mm, 0.5 * body.max_width_mm, "the tightest bend is where the body is full width");
        }
    }

    /// The sandfish folds above A/λ ≈ 0.26 (ξ = 1), not at the animal's own 0.2; a straight body
    /// never does; the robot's few long segments do not at the sweep's amplitudes.
    #[test]
    fn the_sandfish_folds_in_the_upper_amplitude_sweep_only() {
        assert!(!sandfish_at(0.2).folds(), "{:?}", sandfish_at(0.2));
        assert!(!sandfish_at(0.25).folds(), "{:?}", sandfish_at(0.25));
        assert!(sandfish_at(0.3).folds() && sandfish_at(0.35).folds(), "{:?} {:?}", sandfish_at(0.3), sandfish_at(0.35));
        assert!(sandfish_at(0.35).ratio() < sandfish_at(0.3).ratio());
        assert!(!sandfish_at(0.0).folds() && sandfish_at(0.0).ratio().is_infinite());
        let robot = crate::body::robot(7);
        let beta0 = crate::truth::serpenoid_beta0_for(&robot, 0.3, 1.0).unwrap();
        let bend = tightest_bend(&robot, &Gait::Serpenoid { beta0_rad: beta0, periods_on_body: 1.0, frequency_hz: 0.5 }, 64);
        assert!(!bend.folds(), "{bend:?}");
    }
}
