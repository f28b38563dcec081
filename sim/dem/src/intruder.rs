//! Rigid intruders in the granular bed: a [`Solid`] at a pose, moving on a prescribed path or
//! freely under gravity and the grains' forces, with the force and torque the grains put on it
//! recorded every step.
//!
//! The grains touch it with the particle–body contact law (eq. 2 with its own friction, μ_pb, or
//! a test's own — the drag rod's 0.15). Its pose is `pos` (centre, m) and `rot` (body → world).

use super::contact::ContactLaw;
use super::solid::Solid;
use super::vec3::{self, add, cross, scale, sub, M3, V3};

/// How an intruder moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// At its `vel` and `omega`, whatever the grains do (a robot arm's drag; change them between
    /// steps for a path).
    Prescribed,
    /// Newton–Euler under gravity and the grains' forces: `mass` (kg), principal moments about
    /// the body axes (kg m²). `rotate = false` keeps its orientation (a ball that only falls).
    Free { mass: f64, inertia: V3, rotate: bool },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Intruder {
    pub name: String,
    pub solid: Solid,
    pub pos: V3,
    pub rot: M3,
    pub vel: V3,
    pub omega: V3,
    pub motion: Motion,
    pub law: ContactLaw,
    /// Force (N) and torque about `pos` (N m) from the grains at the last force evaluation.
    pub force: V3,
    pub torque: V3,
    /// The part of `force` on a prism's end faces (across its axis; none on a sphere): a body
    /// segment's ends are joined to its neighbours, so an RFT law per unit length leaves them
    /// out, and the front one is the head's drag.
    pub force_ends: V3,
}

impl Intruder {
    pub fn new(name: &str, solid: Solid, pos: V3, rot: M3, law: ContactLaw, motion: Motion) -> Intruder {
        Intruder {
            name: name.into(),
            solid,
            pos,
            rot,
            vel: [0.0; 3],
            omega: [0.0; 3],
            motion,
            law,
            force: [0.0; 3],
            torque: [0.0; 3],
            force_ends: [0.0; 3],
        }
    }

    /// Contact with a grain at `c` of radius `r`: the overlap, the unit normal from the grain
    /// towards the surface, and the contact point (on the surface), or None when apart.
    #[inline]
    pub fn touch(&self, c: V3, r: f64) -> Option<(f64, V3, V3)> {
        self.touch_within(c, r, self.solid.bound())
    }

    /// [`Intruder::touch`] with the solid's bounding radius `bound` given (the engine computes
    /// it once per step, not once per grain: it costs two square roots).
    #[inline]
    pub fn touch_within(&self, c: V3, r: f64, bound: f64) -> Option<(f64, V3, V3)> {
        let d = sub(c, self.pos);
        let reach = bound + r;
        if vec3::dot(d, d) >= reach * reach {
            return None;
        }
        let local = vec3::apply_t(&self.rot, d);
        let near = self.solid.nearest(local);
        if near.distance >= r {
            return None;
        }
        let n_world = vec3::apply(&self.rot, near.normal);
        // The surface point: the grain's centre moved back along the outward normal.
        let point = sub(c, scale(n_world, near.distance));
        Some((r - near.distance, scale(n_world, -1.0), point))
    }

    /// Whether a contact point (world, on the surface) lies on an end face of a prism.
    #[inline]
    pub fn on_end(&self, point: V3) -> bool {
        match &self.solid {
            Solid::Prism { half_length, .. } => vec3::apply_t(&self.rot, sub(point, self.pos))[1].abs() >= half_length * (1.0 - 1e-9),
            Solid::Sphere { .. } => false,
        }
    }

    /// Velocity of the body's material point at `point` (world).
    #[inline]
    pub fn velocity_at(&self, point: V3) -> V3 {
        add(self.vel, cross(self.omega, sub(point, self.pos)))
    }

    /// Whether a point lies inside the solid grown by `margin`.
    pub fn holds(&self, c: V3, margin: f64) -> bool {
        let local = vec3::apply_t(&self.rot, sub(c, self.pos));
        self.solid.nearest(local).distance < margin
    }

    /// First half of velocity Verlet for a free body (half kick from the last forces), then the
    /// drift of every body.
    pub(crate) fn kick_and_drift(&mut self, dt: f64, gravity: f64) {
        self.half_kick(dt, gravity);
        self.pos = add(self.pos, scale(self.vel, dt));
        if vec3::norm(self.omega) > 0.0 {
            self.rot = vec3::orthonormalise(&vec3::matmul(&vec3::rotation(scale(self.omega, dt)), &self.rot));
        }
    }

    /// Half kick of a free body from `force`, `torque` and gravity (nothing for a prescribed one).
    pub(crate) fn half_kick(&mut self, dt: f64, gravity: f64) {
        if let Motion::Free { mass, inertia, rotate } = self.motion {
            let f = add(self.force, [0.0, 0.0, -mass * gravity]);
            self.vel = add(self.vel, scale(f, 0.5 * dt / mass));
            if rotate {
                // Euler's equations in the body frame: I ω̇ = τ − ω × I ω.
                let w = vec3::apply_t(&self.rot, self.omega);
                let t = vec3::apply_t(&self.rot, self.torque);
                let iw = [inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]];
                let rhs = sub(t, cross(w, iw));
                let w = [0, 1, 2].map(|k| w[k] + 0.5 * dt * rhs[k] / inertia[k]);
                self.omega = vec3::apply(&self.rot, w);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::media::Medium;

    /// A box's end faces are the ones across its axis (its y), wherever it is turned; a
    /// sphere has none.
    #[test]
    fn end_faces_are_across_the_axis() {
        let law = Medium::glass_3mm().particle_body;
        // 4 × 20 × 6 mm, its axis turned from y onto x.
        let b = Intruder::new(
            "box",
            Solid::cuboid([0.004, 0.02, 0.006]),
            [0.1, 0.1, 0.05],
            vec3::about_z(-std::f64::consts::FRAC_PI_2),
            law,
            Motion::Prescribed,
        );
        assert!(b.on_end([0.11, 0.1, 0.05]), "the face 10 mm along the axis");
        assert!(b.on_end([0.09, 0.1005, 0.051]));
        assert!(!b.on_end([0.105, 0.102, 0.05]), "a side face");
        let ball = Intruder::new("ball", Solid::Sphere { radius: 0.01 }, [0.0; 3], vec3::IDENTITY, law, Motion::Prescribed);
        assert!(!ball.on_end([0.0, 0.01, 0.0]));
    }
}
