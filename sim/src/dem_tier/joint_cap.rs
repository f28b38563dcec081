//! Caps over a DEM body's joints: a vertical cylinder of the body's width at each joint whose
//! wedge can take a grain whole.
//!
//! A chain of box segments hinged at their ends opens a wedge on the outside of every bent
//! joint: the two end faces part by `w · sin(|β| / 2)` at the outer corners (w the narrower
//! segment's width, β the joint angle). Where that gap passes a grain's diameter, grains slip in
//! while the joint opens and are crushed between the end faces when it closes — far past the
//! contact law's range, and their reaction kicks the body (the 7-segment robot's joints swing
//! ±50°: 12 mm at the corners for 6 mm grains). The thesis' robot wears a skin over its joints
//! (Lycra over latex, §4.1.2) that keeps grains out; a cylinder of the segment's width centred on
//! the joint fills the wedge up to the corners, so the body's outline is closed, as that skin's
//! is. The caps are massless: they carry the grains' forces to the body and add nothing to its
//! inertia. A joint that never opens so wide gets no cap: the 50-segment sandfish's open 1.7 mm
//! at most (A/λ 0.2), where a 3 mm grain pokes in a quarter of a millimetre and its swims crushed
//! none.

use sandswim_dem::solid::Solid;
use sandswim_dem::vec3::{self, M3};

/// A cap at the joint between segments `joint` and `joint + 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCap {
    pub joint: usize,
    /// The cylinder's diameter (m): the narrower segment's width.
    pub diameter: f64,
}

/// The joint between segments `j` and `j + 1` of a chain (segment centres and angles in the
/// plane, lengths along their axes): where their facing ends meet, the midpoint of the closest
/// pair of ends.
pub fn joint_point(centre: &[[f64; 2]], theta: &[f64], lengths: &[f64], j: usize) -> [f64; 2] {
    let ends = |i: usize| {
        let (s, c) = theta[i].sin_cos();
        let h = 0.5 * lengths[i];
        [[centre[i][0] + h * c, centre[i][1] + h * s], [centre[i][0] - h * c, centre[i][1] - h * s]]
    };
    let (a, b) = (ends(j), ends(j + 1));
    let mut best = (f64::MAX, [0.0; 2]);
    for p in a {
        for q in b {
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d2 < best.0 {
                best = (d2, [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0]);
            }
        }
    }
    best.1
}

/// The joints that need a cap: those whose largest angle over `angles` (the segments' angles at
/// instants over a cycle) opens the outer corners wider than `grain_diameter`.
pub fn caps_needed(angles: &[Vec<f64>], widths: &[f64], grain_diameter: f64) -> Vec<JointCap> {
    let n = widths.len();
    (0..n.saturating_sub(1))
        .filter_map(|j| {
            let beta = angles.iter().map(|th| wrap(th[j + 1] - th[j]).abs()).fold(0.0, f64::max);
            let w = widths[j].min(widths[j + 1]);
            (w * (beta / 2.0).sin() > grain_diameter).then_some(JointCap { joint: j, diameter: w })
        })
        .collect()
}

/// The cap's solid for a body of `height`, and its pose's rotation: a cylinder standing upright
/// (its axis, the solid's y, turned to the vertical).
pub fn cap_solid(cap: &JointCap, height: f64) -> (Solid, M3) {
    (Solid::cylinder(cap.diameter, height), vec3::rotation([std::f64::consts::FRAC_PI_2, 0.0, 0.0]))
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use sandswim_dem::engine::EngineSetup;

    /// Two segments end to end along x meet at the origin whichever way each points; bent, they
    /// still meet at their shared end.
    #[test]
    fn the_joint_is_where_the_ends_meet() {
        let lengths = [0.06, 0.04];
        let j = joint_point(&[[-0.03, 0.0], [0.02, 0.0]], &[0.0, std::f64::consts::PI], &lengths, 0);
        assert!(j[0].abs() < 1e-15 && j[1].abs() < 1e-15, "{j:?}");
        let b: f64 = 0.7;
        let centre = [[-0.03, 0.0], [0.02 * b.cos(), 0.02 * b.sin()]];
        let j = joint_point(&centre, &[0.0, b], &lengths, 0);
        assert!(j[0].abs() < 1e-15 && j[1].abs() < 1e-15, "{j:?}");
    }

    /// A joint swinging ±50° with 28 mm segments opens 12 mm at the corners: capped for 6 mm
    /// grains; one swinging ±0.22 rad with 16 mm segments opens 1.7 mm: not capped for 3 mm.
    #[test]
    fn wide_openings_are_capped_narrow_ones_not() {
        let swing = |amp: f64| (0..32).map(|k| vec![0.0, amp * (k as f64 / 32.0 * std::f64::consts::TAU).sin()]).collect::<Vec<_>>();
        let caps = caps_needed(&swing(50f64.to_radians()), &[0.028, 0.028], 0.006);
        assert_eq!(caps, vec![JointCap { joint: 0, diameter: 0.028 }]);
        assert!(caps_needed(&swing(0.22), &[0.016, 0.016], 0.003).is_empty());
        // 35° with 12 mm segments opens 3.6 mm: capped for 3 mm grains.
        assert_eq!(caps_needed(&swing(35f64.to_radians()), &[0.012, 0.012], 0.003).len(), 1);
        // Angles that wrap past ±π are the same small bend.
        let wrapped = vec![vec![3.1, -3.1]];
        assert!(caps_needed(&wrapped, &[0.028, 0.028], 0.006).is_empty());
    }

    /// A box swinging ±50° about its joint with a fixed one, in a bed of 3 mm glass: bare, the
    /// wedge that opens at the outer corners takes grains and crushes them as it closes (overlaps
    /// far past [`crate::dem_tier::crush::crushing_overlap`]); capped, the same swing crushes none.
    #[test]
    fn a_cap_keeps_grains_out_of_a_closing_joint() {
        use sandswim_dem::engine::{lattice_bed, Engine};
        use sandswim_dem::intruder::{Intruder, Motion};
        use sandswim_dem::media::Medium;
        let m = Medium::glass_3mm();
        let crushing = crate::dem_tier::crush::crushing_overlap(&m);
        let (length, width, height) = (0.02, 0.01, 0.01);
        let joint = [0.03, 0.02, 0.014];
        let (amp, f) = (50f64.to_radians(), 4.0);
        let mut settled = Engine::new(
            lattice_bed([0.0016; 3], [0.0584, 0.0384, 0.03], 0.00305, 0.003, 2470.0),
            EngineSetup::one_law(m.particle_particle, [0.06, 0.04, 0.05], 1.2e-5),
        );
        for _ in 0..3000 {
            settled.step();
        }
        let crushed = |capped: bool| {
            let mut e = Engine::new(settled.particles().clone(), EngineSetup::one_law(m.particle_particle, [0.06, 0.04, 0.05], 1.2e-5));
            let fixed = Intruder::new(
                "fixed",
                Solid::cuboid([length, width, height]),
                [joint[0] - length / 2.0, joint[1], joint[2]],
                vec3::IDENTITY,
                m.particle_body,
                Motion::Prescribed,
            );
            let swing = Intruder::new(
                "swing",
                Solid::cuboid([length, width, height]),
                [joint[0] + length / 2.0, joint[1], joint[2]],
                vec3::IDENTITY,
                m.particle_body,
                Motion::Prescribed,
            );
            let mut bodies = vec![fixed, swing];
            if capped {
                let (solid, rot) = cap_solid(&JointCap { joint: 0, diameter: width }, height);
                bodies.push(Intruder::new("cap", solid, joint, rot, m.particle_body, Motion::Prescribed));
            }
            e.remove_particles(|x, r| bodies.iter().any(|b| b.holds(x, r)));
            for b in bodies {
                e.add_intruder(b);
            }
            let (mut records, mut peak) = (0, 0.0f64);
            let steps = (1.0 / f / e.dt()).round() as usize;
            for k in 0..steps {
                let t = k as f64 * e.dt();
                let (beta, rate) =
                    (amp * (std::f64::consts::TAU * f * t).sin(), amp * std::f64::consts::TAU * f * (std::f64::consts::TAU * f * t).cos());
                let arm = [0.5 * length * beta.cos(), 0.5 * length * beta.sin(), 0.0];
                let s = &mut e.intruders_mut()[1];
                s.pos = [joint[0] + arm[0], joint[1] + arm[1], joint[2]];
                s.rot = vec3::about_z(beta);
                s.vel = [-rate * arm[1], rate * arm[0], 0.0];
                s.omega = [0.0, 0.0, rate];
                if capped {
                    e.intruders_mut()[2].omega = [0.0, 0.0, 0.5 * rate];
                }
                e.step();
                if (k + 1) % 83 == 0 {
                    let p = e.take_peak_intruder_overlap().fraction;
                    peak = peak.max(p);
                    records += (p > crushing) as usize;
                }
            }
            (records, peak)
        };
        let (bare, bare_peak) = crushed(false);
        let (capped, capped_peak) = crushed(true);
        assert!(bare > 0 && bare_peak > 2.0 * crushing, "bare: {bare} records crushed past {crushing}, peak {bare_peak}");
        assert!(capped == 0 && capped_peak < crushing, "capped: {capped} records crushed past {crushing}, peak {capped_peak}");
    }

    /// The cap stands upright: its surface is the body's height tall and the width across.
    #[test]
    fn the_cap_stands_upright() {
        let (solid, rot) = cap_solid(&JointCap { joint: 0, diameter: 0.028 }, 0.054);
        let local = |w: [f64; 3]| vec3::apply_t(&rot, w);
        // 14 mm out sideways on the surface, 27 mm up on the top face.
        assert!(solid.nearest(local([0.014, 0.0, 0.0])).distance.abs() < 1e-12);
        assert!(solid.nearest(local([0.0, 0.0, 0.027])).distance.abs() < 1e-12);
        assert!(solid.nearest(local([0.0, 0.014, 0.0])).distance.abs() < 1e-12);
    }
}
