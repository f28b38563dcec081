//! The body's rigid motion in the plane, from the grains' forces (thesis §3.2).
//!
//! The motion is carried as the centre of mass C with the momentum P, and the yaw φ of the
//! shape frame with the angular momentum L about C: with the shape (segment centres r_i and
//! angles θ_i in the frame, their rates from the gait) given at every instant,
//! Ċ = P / M, Ω = (L − L_shape) / J, where J = Σ m_i |ρ_i|² + I_i and L_shape =
//! Σ m_i ρ_i × R(ṙ_i − ċ) + I_i θ̇_i (ρ_i the segment's arm from C), and Ṗ = F, L̇ = τ from the
//! grains (symplectic Euler at the DEM's step). Each step `BodyMotion::drive` places the
//! segments at their poses with their velocities, the grains are stepped, and
//! `BodyMotion::advance` reads their forces back.

use super::body_frame::{turn, Frame};
use super::joint_cap::{self, JointCap};
use super::segments::Segments;
use sandswim_dem::intruder::Intruder;

/// The body's state between steps: the shape a step before, now and a step ahead (the rates are
/// central differences over them), where its centre of mass is and how its frame is turned, and
/// its momenta.
pub(super) struct BodyMotion {
    pub(super) prev: Frame,
    pub(super) now: Frame,
    next: Frame,
    /// Centre of mass in the world (m) and the frame's yaw (rad).
    pub(super) com_w: [f64; 2],
    pub(super) phi: f64,
    momentum: [f64; 2],
    ang_momentum: f64,
    /// The step (s), and the depth of the body's mid-plane (m, world z).
    h: f64,
    z: f64,
}

/// The shape's terms at the instant of a step's start, which its update uses again.
pub(super) struct Drive {
    l_shape: f64,
    j: f64,
    /// The centre of mass's velocity (m/s).
    vel: [f64; 2],
}

impl BodyMotion {
    /// At rest: the shape at −h, 0 and h, the centre of mass at `com_w`, the frame turned by `phi`.
    pub(super) fn at_rest(frames: [Frame; 3], com_w: [f64; 2], phi: f64, h: f64, z: f64) -> BodyMotion {
        let [prev, now, next] = frames;
        BodyMotion { prev, now, next, com_w, phi, momentum: [0.0; 2], ang_momentum: 0.0, h, z }
    }

    /// Segment `i`'s centre in the world now.
    pub(super) fn segment_pose(&self, i: usize) -> [f64; 3] {
        let fr = &self.now;
        let arm = turn(self.phi, [fr.centre[i][0] - fr.com[0], fr.centre[i][1] - fr.com[1]]);
        [self.com_w[0] + arm[0], self.com_w[1] + arm[1], self.z]
    }

    /// Cap `c`'s joint in the world now.
    pub(super) fn joint_pose(&self, c: &JointCap, segs: &Segments) -> [f64; 3] {
        let arm = joint_arm(&self.now, c, self.phi, segs);
        [self.com_w[0] + arm[0], self.com_w[1] + arm[1], self.z]
    }

    /// Places the segments (`bodies[..n]`) and the caps (`bodies[n..]`) at their poses with
    /// their velocities: the frame's motion from the momenta (the yaw rate from L less the
    /// shape's own L_shape) plus the shape's rates; a cap turns at the mean of its two
    /// segments' rates.
    pub(super) fn drive(&self, segs: &Segments, caps: &[JointCap], bodies: &mut [Intruder]) -> Drive {
        let (prev, now, next, phi, com_w, h) = (&self.prev, &self.now, &self.next, self.phi, self.com_w, self.h);
        let n = segs.count();
        let mut l_shape = 0.0;
        let mut j = 0.0;
        let cdot = [(next.com[0] - prev.com[0]) / (2.0 * h), (next.com[1] - prev.com[1]) / (2.0 * h)];
        // Per segment, in the world: its arm from the centre of mass, its velocity in the shape
        // frame relative to the centre of mass, and its turning rate.
        let arms: Vec<([f64; 2], [f64; 2], f64)> = (0..n)
            .map(|i| {
                let rho = turn(phi, [now.centre[i][0] - now.com[0], now.centre[i][1] - now.com[1]]);
                let v = turn(
                    phi,
                    [
                        (next.centre[i][0] - prev.centre[i][0]) / (2.0 * h) - cdot[0],
                        (next.centre[i][1] - prev.centre[i][1]) / (2.0 * h) - cdot[1],
                    ],
                );
                (rho, v, (next.theta[i] - prev.theta[i]) / (2.0 * h))
            })
            .collect();
        for (i, (rho, v, spin)) in arms.iter().enumerate() {
            l_shape += segs.mass[i] * (rho[0] * v[1] - rho[1] * v[0]) + segs.inertia[i] * spin;
            j += segs.mass[i] * (rho[0] * rho[0] + rho[1] * rho[1]) + segs.inertia[i];
        }
        let omega = (self.ang_momentum - l_shape) / j;
        let vel = [self.momentum[0] / segs.total_mass, self.momentum[1] / segs.total_mass];
        for (i, (s, (rho, v, spin))) in bodies.iter_mut().zip(&arms).enumerate() {
            s.pos = [com_w[0] + rho[0], com_w[1] + rho[1], self.z];
            s.rot = segs.rot(i, now.theta[i] + phi);
            s.vel = [vel[0] - omega * rho[1] + v[0], vel[1] + omega * rho[0] + v[1], 0.0];
            s.omega = [0.0, 0.0, omega + spin];
        }
        for (c, s) in caps.iter().zip(bodies[n..].iter_mut()) {
            let (rho, before, after) = (joint_arm(now, c, phi, segs), joint_at(prev, c, segs), joint_at(next, c, segs));
            let v = turn(phi, [(after[0] - before[0]) / (2.0 * h) - cdot[0], (after[1] - before[1]) / (2.0 * h) - cdot[1]]);
            let spin = 0.5 * (arms[c.joint].2 + arms[c.joint + 1].2);
            s.pos = [com_w[0] + rho[0], com_w[1] + rho[1], self.z];
            s.vel = [vel[0] - omega * rho[1] + v[0], vel[1] + omega * rho[0] + v[1], 0.0];
            s.omega = [0.0, 0.0, omega + spin];
        }
        Drive { l_shape, j, vel }
    }

    /// After the grains' step: their total force on `bodies` and its torque about the centre of
    /// mass (the bodies moved by their velocities over the step, their arms taken there) change
    /// the momenta; the centre of mass and the yaw move on; the shape moves on a step, `ahead`
    /// being the shape at t + 2h. Returns the force (N) and torque (N m).
    pub(super) fn advance(&mut self, drive: &Drive, bodies: &[Intruder], total_mass: f64, ahead: Frame) -> ([f64; 3], f64) {
        let dt = self.h;
        let (mut force, mut torque) = ([0.0; 3], 0.0);
        let com_w = self.com_w;
        let com_next = [com_w[0] + drive.vel[0] * dt, com_w[1] + drive.vel[1] * dt];
        for s in bodies {
            for k in 0..3 {
                force[k] += s.force[k];
            }
            let arm = [s.pos[0] - com_next[0], s.pos[1] - com_next[1]];
            torque += arm[0] * s.force[1] - arm[1] * s.force[0] + s.torque[2];
        }
        self.momentum[0] += force[0] * dt;
        self.momentum[1] += force[1] * dt;
        self.ang_momentum += torque * dt;
        self.com_w = [com_w[0] + self.momentum[0] / total_mass * dt, com_w[1] + self.momentum[1] / total_mass * dt];
        // Ω over the step from the updated momentum, with the shape terms of this instant.
        self.phi += (self.ang_momentum - drive.l_shape) / drive.j * dt;
        self.prev = std::mem::replace(&mut self.now, std::mem::replace(&mut self.next, ahead));
        (force, torque)
    }
}

/// Cap `c`'s joint in the shape frame `fr`.
fn joint_at(fr: &Frame, c: &JointCap, segs: &Segments) -> [f64; 2] {
    joint_cap::joint_point(&fr.centre, &fr.theta, &segs.lengths, c.joint)
}

/// Cap `c`'s joint's arm from the centre of mass in the world, the frame turned by `phi`.
fn joint_arm(fr: &Frame, c: &JointCap, phi: f64, segs: &Segments) -> [f64; 2] {
    let p = joint_at(fr, c, segs);
    turn(phi, [p[0] - fr.com[0], p[1] - fr.com[1]])
}
