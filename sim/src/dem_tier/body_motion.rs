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
//!
//! Out of the plane ([`Freedom`]): the centre of mass's height z and the pitch ψ about the
//! horizontal axis e_p across the body's mean direction e_h (ψ > 0 turns +e_h downwards). The
//! planar pose is laid in the pitched plane: an arm a e_h + b e_p becomes
//! a (cos ψ e_h − sin ψ ẑ) + b e_p. Free, M ż̇ = F_z − M g and J_p ψ̈ = τ·e_p (τ about the centre of
//! mass, J_p = Σ m_i a_i² + m_i (l_i² + h²) / 12); held, z and ψ stay as they started. The
//! planar motion is integrated in the plane, as it is for a level body: the pitches a swimmer
//! takes (a few degrees to tens) change it by their cosine.

use super::body_frame::{mean_axis, turn, Frame};
use super::joint_cap::{self, JointCap};
use super::segments::Segments;
use super::swim_setup::Freedom;
use sandswim_dem::intruder::Intruder;
use sandswim_dem::vec3::{self, V3};

/// Gravity (m/s²).
const G: f64 = 9.81;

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
    /// The step (s), and the height of the centre of mass (m, world z).
    h: f64,
    pub(super) z: f64,
    /// Pitch (rad, +e_h downwards), vertical momentum (kg m/s) and pitch angular momentum.
    pub(super) pitch: f64,
    momentum_z: f64,
    pitch_momentum: f64,
    free: Freedom,
    /// Whether the shape frame is the head's (its mean axis the segments' mean angle).
    head_frame: bool,
}

/// The shape's terms at the instant of a step's start, which its update uses again.
pub(super) struct Drive {
    l_shape: f64,
    j: f64,
    /// The centre of mass's velocity (m/s).
    vel: [f64; 2],
    /// The pitch axis in the world, and the inertia about it.
    e_p: [f64; 2],
    j_pitch: f64,
}

impl BodyMotion {
    /// At rest: the shape at −h, 0 and h, the centre of mass at `com_w` and height `z`, level,
    /// the frame turned by `phi`.
    pub(super) fn at_rest(frames: [Frame; 3], com_w: [f64; 2], phi: f64, h: f64, z: f64, free: Freedom, head_frame: bool) -> BodyMotion {
        let [prev, now, next] = frames;
        BodyMotion {
            prev,
            now,
            next,
            com_w,
            phi,
            momentum: [0.0; 2],
            ang_momentum: 0.0,
            h,
            z,
            pitch: 0.0,
            momentum_z: 0.0,
            pitch_momentum: 0.0,
            free,
            head_frame,
        }
    }

    /// The body's mean direction in the world now (the pitch axis is across it).
    fn heading(&self, segs: &Segments) -> [f64; 2] {
        let h = self.phi + mean_axis(&self.now, &segs.mass, self.head_frame);
        [h.cos(), h.sin()]
    }

    /// A planar arm from the centre of mass laid in the pitched plane (m, world; level: as it
    /// is).
    fn pitched(&self, arm: [f64; 2], e_h: [f64; 2]) -> V3 {
        if self.pitch == 0.0 {
            return [arm[0], arm[1], 0.0];
        }
        let e_p = [-e_h[1], e_h[0]];
        let (a, b) = (arm[0] * e_h[0] + arm[1] * e_h[1], arm[0] * e_p[0] + arm[1] * e_p[1]);
        let (s, c) = self.pitch.sin_cos();
        [a * c * e_h[0] + b * e_p[0], a * c * e_h[1] + b * e_p[1], -a * s]
    }

    /// Segment `i`'s centre in the world now.
    pub(super) fn segment_pose(&self, i: usize, segs: &Segments) -> [f64; 3] {
        let fr = &self.now;
        let off = turn(fr.theta[i] + self.phi, [segs.offset[i], 0.0]);
        let arm = turn(self.phi, [fr.centre[i][0] - fr.com[0], fr.centre[i][1] - fr.com[1]]);
        let arm = [arm[0] + off[0], arm[1] + off[1]];
        let r = self.pitched(arm, self.heading(segs));
        [self.com_w[0] + r[0], self.com_w[1] + r[1], self.z + r[2]]
    }

    /// Cap `c`'s joint in the world now.
    pub(super) fn joint_pose(&self, c: &JointCap, segs: &Segments) -> [f64; 3] {
        let arm = joint_arm(&self.now, c, self.phi, segs);
        let r = self.pitched(arm, self.heading(segs));
        [self.com_w[0] + r[0], self.com_w[1] + r[1], self.z + r[2]]
    }

    /// The pitch (degrees), positive with the head lower than the tail.
    pub(super) fn nose_down_deg(&self, segs: &Segments) -> f64 {
        let e_h = self.heading(segs);
        let fr = &self.now;
        let head = turn(self.phi, [fr.centre[0][0] - fr.com[0], fr.centre[0][1] - fr.com[1]]);
        let side = (head[0] * e_h[0] + head[1] * e_h[1]).signum();
        side * self.pitch.to_degrees()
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
        let e_h = self.heading(segs);
        let e_p = [-e_h[1], e_h[0]];
        let axis: V3 = [e_p[0], e_p[1], 0.0];
        let tilt = vec3::rotation(vec3::scale(axis, self.pitch));
        let j_pitch = self.j_pitch(segs, e_h);
        let (vz, pitch_rate) = (self.momentum_z / segs.total_mass, self.pitch_momentum / j_pitch);
        let up = vec3::apply(&tilt, [0.0, 0.0, 1.0]);
        let level = self.pitch == 0.0 && pitch_rate == 0.0 && vz == 0.0;
        // A point at planar arm ρ, its velocity relative to the frame v, its turning rate spin,
        // placed: level, in the plane exactly as a held body is; else pitched.
        let place = |rho: [f64; 2], v: [f64; 2], s: &mut Intruder, spin: f64| {
            if level {
                s.pos = [com_w[0] + rho[0], com_w[1] + rho[1], self.z];
                s.vel = [vel[0] - omega * rho[1] + v[0], vel[1] + omega * rho[0] + v[1], 0.0];
                s.omega = [0.0, 0.0, omega + spin];
                return;
            }
            let r = self.pitched(rho, e_h);
            let u3 = self.pitched([-omega * rho[1] + v[0], omega * rho[0] + v[1]], e_h);
            let w = vec3::cross(vec3::scale(axis, pitch_rate), r);
            s.pos = [com_w[0] + r[0], com_w[1] + r[1], self.z + r[2]];
            s.vel = [vel[0] + u3[0] + w[0], vel[1] + u3[1] + w[1], vz + u3[2] + w[2]];
            s.omega = vec3::add(vec3::scale(up, omega + spin), vec3::scale(axis, pitch_rate));
        };
        for (i, (s, (rho, v, spin))) in bodies.iter_mut().zip(&arms).enumerate() {
            if segs.offset[i] == 0.0 {
                place(*rho, *v, s, *spin);
            } else {
                // A solid ahead of its segment's centre: its arm and its velocity in the frame
                // take the segment's turn.
                let off = turn(now.theta[i] + phi, [segs.offset[i], 0.0]);
                place([rho[0] + off[0], rho[1] + off[1]], [v[0] - spin * off[1], v[1] + spin * off[0]], s, *spin);
            }
            let flat = segs.rot(i, now.theta[i] + phi);
            s.rot = if level { flat } else { vec3::matmul(&tilt, &flat) };
        }
        for (c, s) in caps.iter().zip(bodies[n..].iter_mut()) {
            let (rho, before, after) = (joint_arm(now, c, phi, segs), joint_at(prev, c, segs), joint_at(next, c, segs));
            let v = turn(phi, [(after[0] - before[0]) / (2.0 * h) - cdot[0], (after[1] - before[1]) / (2.0 * h) - cdot[1]]);
            let spin = 0.5 * (arms[c.joint].2 + arms[c.joint + 1].2);
            place(rho, v, s, spin);
        }
        Drive { l_shape, j, vel, e_p, j_pitch }
    }

    /// The body's inertia about the pitch axis through its centre of mass (kg m²): each
    /// segment's mass at its arm along e_h, and its own as a box of its length and the body's
    /// height.
    fn j_pitch(&self, segs: &Segments, e_h: [f64; 2]) -> f64 {
        let fr = &self.now;
        (0..segs.count())
            .map(|i| {
                let arm = turn(self.phi, [fr.centre[i][0] - fr.com[0], fr.centre[i][1] - fr.com[1]]);
                let a = arm[0] * e_h[0] + arm[1] * e_h[1];
                segs.mass[i] * (a * a + (segs.lengths[i].powi(2) + segs.height.powi(2)) / 12.0)
            })
            .sum()
    }

    /// After the grains' step: their total force on `bodies` and its torque about the centre of
    /// mass (the bodies moved by their velocities over the step, their arms taken there) change
    /// the momenta; the centre of mass and the yaw move on; the shape moves on a step, `ahead`
    /// being the shape at t + 2h. Returns the force (N) and torque (N m).
    pub(super) fn advance(&mut self, drive: &Drive, bodies: &[Intruder], total_mass: f64, ahead: Frame) -> ([f64; 3], f64) {
        let dt = self.h;
        let (mut force, mut torque, mut torque_pitch) = ([0.0; 3], 0.0, 0.0);
        let com_w = self.com_w;
        let com_next = [com_w[0] + drive.vel[0] * dt, com_w[1] + drive.vel[1] * dt];
        let z_next = self.z + self.momentum_z / total_mass * dt;
        let axis: V3 = [drive.e_p[0], drive.e_p[1], 0.0];
        for s in bodies {
            for k in 0..3 {
                force[k] += s.force[k];
            }
            let arm = [s.pos[0] - com_next[0], s.pos[1] - com_next[1]];
            torque += arm[0] * s.force[1] - arm[1] * s.force[0] + s.torque[2];
            if self.free.pitch {
                let arm3 = [arm[0], arm[1], s.pos[2] - z_next];
                torque_pitch += vec3::dot(vec3::add(vec3::cross(arm3, s.force), s.torque), axis);
            }
        }
        self.momentum[0] += force[0] * dt;
        self.momentum[1] += force[1] * dt;
        self.ang_momentum += torque * dt;
        self.com_w = [com_w[0] + self.momentum[0] / total_mass * dt, com_w[1] + self.momentum[1] / total_mass * dt];
        if self.free.heave {
            self.momentum_z += (force[2] - total_mass * G) * dt;
            self.z += self.momentum_z / total_mass * dt;
        }
        if self.free.pitch {
            self.pitch_momentum += torque_pitch * dt;
            self.pitch += self.pitch_momentum / drive.j_pitch * dt;
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem_tier::body_frame::frame_at;
    use crate::dem_tier::swim_setup::Taper;
    use crate::gait::Gait;
    use sandswim_dem::solid::Solid;

    /// The robot at rest in its shape (a still gait) with no grains: (motion, segments, bodies).
    fn still(free: Freedom) -> (BodyMotion, Segments, Vec<Intruder>, impl Fn(f64) -> Frame) {
        let body = crate::body::robot(7);
        let gait = Gait::Serpenoid { beta0_rad: 0.6, periods_on_body: 1.0, frequency_hz: 1e-9 };
        let segs = Segments::of(&body, Taper::Smooth);
        let mass = segs.mass.clone();
        let frame = move |t: f64| frame_at(&body, &gait, None, t, &mass);
        let h = 1e-4;
        let motion = BodyMotion::at_rest([frame(-h), frame(0.0), frame(h)], [0.1, 0.1], 0.3, h, 0.05, free, true);
        let bodies = (0..segs.count())
            .map(|_| {
                let law = sandswim_dem::contact::ContactLaw::new(1e5, 0.0, 0.3);
                Intruder::new(
                    "s",
                    Solid::cuboid([0.01, 0.01, 0.01]),
                    [0.0; 3],
                    vec3::IDENTITY,
                    law,
                    sandswim_dem::intruder::Motion::Prescribed,
                )
            })
            .collect();
        (motion, segs, bodies, frame)
    }

    /// Free to heave with nothing under it, the body falls as symplectic Euler has it
    /// (z_n = z_0 − g h² n(n+1)/2); held, it stays; level, its segments lie at its height.
    #[test]
    fn a_free_body_falls_and_a_held_one_stays() {
        for heave in [true, false] {
            let (mut m, segs, mut bodies, frame) = still(Freedom { heave, pitch: false });
            let n = 200;
            for k in 0..n {
                let d = m.drive(&segs, &[], &mut bodies);
                bodies.iter_mut().for_each(|b| b.force = [0.0; 3]);
                m.advance(&d, &bodies, segs.total_mass, frame((k + 2) as f64 * 1e-4));
            }
            let fall = 9.81 * 1e-8 * (n * (n + 1)) as f64 / 2.0;
            let expect = if heave { 0.05 - fall } else { 0.05 };
            assert!((m.z - expect).abs() < 1e-12, "heave {heave}: z {} against {expect}", m.z);
            m.drive(&segs, &[], &mut bodies);
            assert!(bodies.iter().all(|b| (b.pos[2] - m.z).abs() < 1e-12), "level: every segment at the body's height");
        }
    }

    /// Free to pitch under a torque about its pitch axis, the body turns as J_p ψ̈ = τ says, its
    /// centre of mass unmoved, the segments ahead of it going down for ψ > 0.
    #[test]
    fn a_torque_about_the_pitch_axis_pitches_the_body() {
        let (mut m, segs, mut bodies, frame) = still(Freedom { heave: false, pitch: true });
        let tau = 1e-3;
        let n = 400;
        let mut j = 0.0;
        for k in 0..n {
            let d = m.drive(&segs, &[], &mut bodies);
            j = d.j_pitch;
            let axis = [d.e_p[0], d.e_p[1], 0.0];
            bodies.iter_mut().for_each(|b| {
                b.force = [0.0; 3];
                b.torque = [0.0; 3];
            });
            bodies[0].torque = vec3::scale(axis, tau);
            m.advance(&d, &bodies, segs.total_mass, frame((k + 2) as f64 * 1e-4));
        }
        let expect = tau / j * 1e-8 * (n * (n + 1)) as f64 / 2.0;
        assert!((m.pitch - expect).abs() < 1e-9 * expect.abs().max(1e-12) + 1e-12, "ψ {} against {expect}", m.pitch);
        assert!(m.pitch > 0.0);
        m.drive(&segs, &[], &mut bodies);
        let e_h = m.heading(&segs);
        for b in &bodies {
            let ahead = (b.pos[0] - m.com_w[0]) * e_h[0] + (b.pos[1] - m.com_w[1]) * e_h[1];
            let below = m.z - b.pos[2];
            assert!((below - ahead * m.pitch.tan()).abs() < 1e-9, "a segment {ahead} m ahead lies {below} m below");
        }
    }
}
