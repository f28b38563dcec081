//! The `kinematic` tier: no forces, a prescribed wave efficiency η. The body's centre of mass
//! moves at v = η f λ along the heading; its orientation follows from conserving angular
//! momentum about the centre (zero external torque): the body yaws and recoils laterally as its
//! shape changes, as a free swimmer does.
//!
//! For a shape with segment centres c_i(t) (shape frame, centre of mass c̄), masses m_i and rod
//! inertias I_i = m_i ℓ_i²/12, zero total angular momentum gives the yaw rate
//! ψ̇ = −[Σ m_i (c_i − c̄) × (ċ_i − ċ̄) + I_i θ̇_i] / [Σ m_i |c_i − c̄|² + I_i],
//! integrated over time. A net rotation per cycle (non-zero for some shapes) is removed, so the
//! mean heading holds, and the mean orientation of the body's tail-to-head chord is the heading.

use crate::body::Body;
use crate::gait::Gait;
use crate::shape::{shape_at, Shape};

/// How the body's placement responds to its shape changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recoil {
    /// A free body: linear and angular momentum conserved (the centre of mass on a straight
    /// line, yaw from zero angular momentum). For a one-period wave of A/λ 0.22 the body yaws
    /// about ±0.45 rad, as a swimmer in vacuum would; sand damps most of it.
    Free,
    /// The wave's own frame moves rigidly along the heading: no yaw, no recoil (the idealised
    /// kinematics that resistive force theory assumes).
    None,
}

/// A body placed in the world (mm) at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    pub t_s: f64,
    /// Joint points, snout tip first, in world mm.
    pub joints: Vec<[f64; 2]>,
    /// World tangent angle of each segment (forward).
    pub theta: Vec<f64>,
    pub centre_of_mass: [f64; 2],
    /// Yaw ψ of the shape frame relative to the heading.
    pub yaw: f64,
}

struct Moments {
    /// Angular momentum of the shape change about the centre of mass.
    l_shape: f64,
    /// Moment of inertia about the centre of mass.
    inertia: f64,
}

fn com(body: &Body, s: &Shape) -> [f64; 2] {
    let m: f64 = body.segment_mass_g.iter().sum();
    let mut c = [0.0, 0.0];
    for (i, mi) in body.segment_mass_g.iter().enumerate() {
        let p = s.segment_centre(i);
        c[0] += mi * p[0];
        c[1] += mi * p[1];
    }
    [c[0] / m, c[1] / m]
}

fn moments(body: &Body, gait: &Gait, t: f64, h: f64) -> Moments {
    let (a, s, b) = (shape_at(body, gait, t - h), shape_at(body, gait, t), shape_at(body, gait, t + h));
    let (ca, c, cb) = (com(body, &a), com(body, &s), com(body, &b));
    let (mut l, mut j) = (0.0, 0.0);
    for (i, &m) in body.segment_mass_g.iter().enumerate() {
        let p = s.segment_centre(i);
        let (pa, pb) = (a.segment_centre(i), b.segment_centre(i));
        let r = [p[0] - c[0], p[1] - c[1]];
        let v = [((pb[0] - cb[0]) - (pa[0] - ca[0])) / (2.0 * h), ((pb[1] - cb[1]) - (pa[1] - ca[1])) / (2.0 * h)];
        let rod = m * body.segment_length_mm[i].powi(2) / 12.0;
        let omega = (b.theta[i] - a.theta[i]) / (2.0 * h);
        l += m * (r[0] * v[1] - r[1] * v[0]) + rod * omega;
        j += m * (r[0] * r[0] + r[1] * r[1]) + rod;
    }
    Moments { l_shape: l, inertia: j }
}

fn rotate(p: [f64; 2], a: f64) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Places the body at each of `times` (s): the centre of mass starts at `start` (mm) and moves
/// at `speed_mm_s` along `heading_rad`.
pub fn place(body: &Body, gait: &Gait, recoil: Recoil, speed_mm_s: f64, heading_rad: f64, start: [f64; 2], times: &[f64]) -> Vec<Pose> {
    if recoil == Recoil::None {
        return place_rigid(body, gait, speed_mm_s, heading_rad, start, times);
    }
    let period = 1.0 / gait.frequency_hz();
    // ψ̇ depends on t only and is periodic (the gait is), so one cycle of quadrature serves
    // the whole run: 400 Simpson steps per cycle.
    let steps = 400usize;
    let dt = period / steps as f64;
    let h = dt * 0.25;
    let rate = |t: f64| {
        let m = moments(body, gait, t, h);
        -m.l_shape / m.inertia
    };
    let mut psi = vec![0.0; steps + 1];
    let mut prev = rate(0.0);
    for k in 0..steps {
        let t = k as f64 * dt;
        let (mid, next) = (rate(t + dt / 2.0), rate(t + dt));
        psi[k + 1] = psi[k] + dt / 6.0 * (prev + 4.0 * mid + next);
        prev = next;
    }
    // The net rotation per cycle is removed, which makes the yaw periodic too.
    let drift = (psi[steps] - psi[0]) / period;
    let yaw_at = |t: f64| {
        let tc = t.rem_euclid(period);
        let x = (tc / dt).clamp(0.0, steps as f64);
        let k = (x.floor() as usize).min(steps - 1);
        let u = x - k as f64;
        psi[k] * (1.0 - u) + psi[k + 1] * u - drift * tc
    };
    // Orientation offset: the tail-to-head chord points along the heading on average over a cycle.
    let samples = 64;
    let mean_chord = (0..samples)
        .map(|q| {
            let t = period * q as f64 / samples as f64;
            let s = shape_at(body, gait, t);
            let (head, tail) = (s.joints[0], s.joints[s.joints.len() - 1]);
            let a = (head[1] - tail[1]).atan2(head[0] - tail[0]) + yaw_at(t);
            [a.cos(), a.sin()]
        })
        .fold([0.0, 0.0], |acc, v| [acc[0] + v[0], acc[1] + v[1]]);
    let offset = heading_rad - mean_chord[1].atan2(mean_chord[0]);
    let dir = [heading_rad.cos(), heading_rad.sin()];
    times
        .iter()
        .map(|&t| {
            let s = shape_at(body, gait, t);
            let c = com(body, &s);
            let yaw = yaw_at(t) + offset;
            let centre = [start[0] + speed_mm_s * t * dir[0], start[1] + speed_mm_s * t * dir[1]];
            let joints = s.joints.iter().map(|p| {
                let q = rotate([p[0] - c[0], p[1] - c[1]], yaw);
                [centre[0] + q[0], centre[1] + q[1]]
            });
            Pose {
                t_s: t,
                joints: joints.collect(),
                theta: s.theta.iter().map(|th| th + yaw).collect(),
                centre_of_mass: centre,
                yaw: yaw - heading_rad,
            }
        })
        .collect()
}

/// The shape frame carried rigidly along the heading; its origin is placed so that the centre of
/// mass averaged over the first cycle starts at `start`.
fn place_rigid(body: &Body, gait: &Gait, speed_mm_s: f64, heading_rad: f64, start: [f64; 2], times: &[f64]) -> Vec<Pose> {
    let period = 1.0 / gait.frequency_hz();
    let samples = 64;
    let mean = (0..samples)
        .map(|q| com(body, &shape_at(body, gait, period * q as f64 / samples as f64)))
        .fold([0.0, 0.0], |a, c| [a[0] + c[0] / samples as f64, a[1] + c[1] / samples as f64]);
    let dir = [heading_rad.cos(), heading_rad.sin()];
    times
        .iter()
        .map(|&t| {
            let s = shape_at(body, gait, t);
            let origin = [start[0] + speed_mm_s * t * dir[0], start[1] + speed_mm_s * t * dir[1]];
            let to_world = |p: [f64; 2]| {
                let q = rotate([p[0] - mean[0], p[1] - mean[1]], heading_rad);
                [origin[0] + q[0], origin[1] + q[1]]
            };
            let c = com(body, &s);
            Pose {
                t_s: t,
                joints: s.joints.iter().map(|&p| to_world(p)).collect(),
                theta: s.theta.iter().map(|th| th + heading_rad).collect(),
                centre_of_mass: to_world(c),
                yaw: 0.0,
            }
        })
        .collect()
}

/// Total angular momentum about the centre of mass of placed poses, by central differences
/// (for tests: zero for a free body).
pub fn angular_momentum(body: &Body, before: &Pose, now: &Pose, after: &Pose) -> f64 {
    let dt = after.t_s - before.t_s;
    let centre = |p: &Pose, i: usize| [(p.joints[i][0] + p.joints[i + 1][0]) / 2.0, (p.joints[i][1] + p.joints[i + 1][1]) / 2.0];
    let mut l = 0.0;
    for (i, &m) in body.segment_mass_g.iter().enumerate() {
        let (a, c, b) = (centre(before, i), centre(now, i), centre(after, i));
        let r = [c[0] - now.centre_of_mass[0], c[1] - now.centre_of_mass[1]];
        let v = [
            (b[0] - after.centre_of_mass[0] - (a[0] - before.centre_of_mass[0])) / dt,
            (b[1] - after.centre_of_mass[1] - (a[1] - before.centre_of_mass[1])) / dt,
        ];
        let omega = (after.theta[i] - before.theta[i]) / dt;
        l += m * (r[0] * v[1] - r[1] * v[0]) + m * body.segment_length_mm[i].powi(2) / 12.0 * omega;
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::sandfish;

    #[test]
    fn free_body_conserves_momentum_and_keeps_heading() {
        let body = sandfish(50);
        for xi in [1.0, 0.6] {
            let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.22, periods_on_body: xi, frequency_hz: 2.0 };
            let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.0025).collect();
            let poses = place(&body, &gait, Recoil::Free, 50.0, 0.3, [10.0, 20.0], &times);
            // Centre of mass: recomputed from the placed segments, on the straight line at v.
            for p in &poses {
                let mut c = [0.0, 0.0];
                for (i, m) in body.segment_mass_g.iter().enumerate() {
                    c[0] += m * (p.joints[i][0] + p.joints[i + 1][0]) / 2.0 / body.mass_g;
                    c[1] += m * (p.joints[i][1] + p.joints[i + 1][1]) / 2.0 / body.mass_g;
                }
                let want = [10.0 + 50.0 * p.t_s * 0.3f64.cos(), 20.0 + 50.0 * p.t_s * 0.3f64.sin()];
                assert!((c[0] - want[0]).abs() < 1e-9 && (c[1] - want[1]).abs() < 1e-9);
            }
            // Angular momentum about the centre ≈ 0, compared with that of the shape change alone.
            let scale: f64 = body.segment_mass_g.iter().sum::<f64>() * 50.0 * 50.0 * 2.0;
            for k in (1..399).step_by(37) {
                let l = angular_momentum(&body, &poses[k - 1], &poses[k], &poses[k + 1]);
                assert!(l.abs() < 2e-3 * scale, "ξ {xi}: L = {l} at t = {}", poses[k].t_s);
            }
            // Yaw oscillates about the heading; the non-integer wave yaws more.
            // Yaw oscillates about the heading: the free-body estimate 12 (A/λ) / 2π ≈ 0.42 rad
            // for a one-period wave; a non-integer wave, with unbalanced torque, yaws more.
            let max_yaw = poses.iter().map(|p| p.yaw.abs()).fold(0.0, f64::max);
            let expect = if xi == 1.0 { 0.3..0.6 } else { 0.6..1.2 };
            assert!(expect.contains(&max_yaw), "ξ {xi}: yaw {max_yaw}");
            let mean_yaw = poses.iter().map(|p| p.yaw).sum::<f64>() / poses.len() as f64;
            assert!(mean_yaw.abs() < 0.05, "ξ {xi}: mean yaw {mean_yaw}");
        }
    }
}

#[cfg(test)]
mod rigid_tests {
    use super::*;
    use crate::body::sandfish;

    #[test]
    fn rigid_placement_has_no_yaw_and_moves_the_wave_frame() {
        let body = sandfish(50);
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.2, periods_on_body: 1.0, frequency_hz: 2.0 };
        let poses = place(&body, &gait, Recoil::None, 40.0, 0.0, [0.0, 0.0], &[0.0, 0.5, 1.0]);
        // One cycle later the shape is the same, 40 mm/s × 0.5 s further on.
        for (a, b) in poses[1].joints.iter().zip(&poses[2].joints) {
            assert!((b[0] - a[0] - 20.0).abs() < 1e-9 && (b[1] - a[1]).abs() < 1e-9);
        }
    }
}
