//! The RFT tier's swimmer: granular swimming is non-inertial, so at each instant the body's
//! rigid-body velocity — the shape frame's (U_x, U_y) and its turning rate Ω — is the one at
//! which the grains' forces on all its elements sum to zero force and zero torque. The shape and
//! its rate of change come from the gait; each element's velocity is the frame's motion plus its
//! own in the frame; the [`ForceLaw`] gives its force.
//!
//! Written in the shape frame the balance does not depend on where the body is or which way it
//! faces, so it is solved once per instant of one cycle (Newton's method with the exact Jacobian,
//! warm-started from the instants before) and the frame's path integrated from those velocities
//! ([`super::cycle_path`], the solution periodic in time). Speeds over whole cycles give
//! η = v / (f λ).

use super::cycle_path::cycle_path;
use super::force_law::{ForceLaw, Lookup};
use crate::body::Body;
use crate::gait::Gait;
use crate::shape::{moving_shape, shape_with};

/// Instants per cycle at which a scene's swim solves the balance, for a body of `segments`
/// segments. A chain of N rigid segments swims with a ripple in a band around the N-th harmonic
/// of the cycle (its joints passing the wave's crests, modulated by the wave's own harmonics:
/// for the 50-segment sandfish harmonics ~40–80, up to 0.4 mm/s on a 28 mm/s mean), and
/// sampled at n instants the harmonics at multiples of n fold onto the mean speed. N + 40
/// instants clear the band: η within 0.35 % of 1024 instants' for 7–100 segments (64 instants,
/// inside the band, are 2 % low for the sandfish; `sandswim sim bench-rft --instants N
/// --segments S`, docs/rft.md).
pub fn instants_per_cycle(segments: usize) -> usize {
    (segments + 40).max(48)
}

/// The thesis' variations of the RFT body (ch. III: a square-tube head against the tapered one,
/// and limbs held out against limbs laid along the sides).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RftOptions {
    /// A blunt head: the snout's end face pushes grains ahead, the law's `head_drag_n` (the
    /// calibration element's end face, moving along its axis) against the head's forward
    /// motion, scaled by cos ψ and nothing when the head backs. Without it the head is tapered
    /// to a point and feels only its sides' drag.
    pub flat_head: bool,
    /// The body's limbs held out at their angles: each a rod (both sides) moving with its
    /// segment, its force per length the law's scaled by its width over the law element's
    /// (broadside drag goes with the face that pushes the grains).
    pub limbs: bool,
}

/// What a run of the RFT tier gives.
#[derive(Clone, Debug)]
pub struct RftSwim {
    /// Frame velocity in the shape frame (mm/s, mm/s, rad/s) at `solve_times` over one cycle.
    pub solve_times: Vec<f64>,
    pub frame_velocity: Vec<[f64; 3]>,
    /// The shape frame's path: (t s, x mm, y mm, heading rad) at every solved instant of every
    /// cycle.
    pub frame_path: Vec<[f64; 4]>,
    /// The centre of mass in the world (mm) and the frame's heading (rad) after each cycle.
    pub centre_per_cycle: Vec<[f64; 2]>,
    pub heading_per_cycle: Vec<f64>,
    pub forward_speed_mm_s: f64,
    pub wave_efficiency: f64,
    pub bl_per_cycle: f64,
    pub wavelength_mm: f64,
    /// Largest force residual of the balance (N) over the solves, against the body's typical
    /// force (the sum of its elements' broadside forces).
    pub worst_residual: f64,
    pub force_scale: f64,
    /// Instants at which the balance was solved (half the cycle's when it mirrors itself) and
    /// the evaluations of the balance (each with its Jacobian) over those solves.
    pub solved_instants: usize,
    pub evaluations: usize,
}

/// One element at an instant, in the shape frame: centre (mm), velocity (mm/s), unit tangent,
/// length (m).
struct Element {
    r: [f64; 2],
    v: [f64; 2],
    t: [f64; 2],
    /// The length (m) the law's force per length acts over (a limb's scaled by its width).
    length_m: f64,
}

/// The body at an instant: its elements, and with a flat head the snout's point, velocity and
/// forward tangent.
struct Instant {
    elements: Vec<Element>,
    snout: Option<Element>,
}

/// The body at each of the first `count` of `n` instants evenly over a cycle, its elements'
/// velocities in the shape frame from the shape's own rate ([`moving_shape`]).
fn elements_over_cycle(
    body: &Body,
    gait: &Gait,
    geometry: Option<(f64, f64)>,
    n: usize,
    count: usize,
    options: RftOptions,
    law_width_mm: f64,
) -> Vec<Instant> {
    let dt = 1.0 / (gait.frequency_hz() * n as f64);
    (0..count)
        .map(|k| {
            let m = moving_shape(body, gait, geometry, k as f64 * dt);
            let (joints, rates) = (&m.shape.joints, &m.joint_velocity);
            let mut elements: Vec<Element> = (0..body.segments())
                .map(|i| {
                    let v = [(rates[i][0] + rates[i + 1][0]) / 2.0, (rates[i][1] + rates[i + 1][1]) / 2.0];
                    Element { r: m.shape.segment_centre(i), v, t: m.tangent[i], length_m: body.segment_length_mm[i] * 1e-3 }
                })
                .collect();
            if options.limbs {
                for limb in &body.limbs {
                    // The segment the limb hangs from, the point on it, and that segment's
                    // turning rate θ̇ = −(ė · n) / ℓ (e = joint i+1 − joint i = −ℓ t).
                    let (mut i, mut s0) = (0, 0.0);
                    while i + 1 < body.segments() && limb.s_mm > s0 + body.segment_length_mm[i] {
                        s0 += body.segment_length_mm[i];
                        i += 1;
                    }
                    let (l, t) = (body.segment_length_mm[i], m.tangent[i]);
                    let u = ((limb.s_mm - s0) / l).clamp(0.0, 1.0);
                    let lerp = |a: [f64; 2], b: [f64; 2]| [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])];
                    let (p, vp) = (lerp(joints[i], joints[i + 1]), lerp(rates[i], rates[i + 1]));
                    let n = [-t[1], t[0]];
                    let e_dot = [rates[i + 1][0] - rates[i][0], rates[i + 1][1] - rates[i][1]];
                    let spin = -(e_dot[0] * n[0] + e_dot[1] * n[1]) / l;
                    let half = body.width_at(limb.s_mm) / 2.0;
                    let a = limb.angle_deg.to_radians();
                    for side in [-1.0, 1.0] {
                        let out = [n[0] * side, n[1] * side];
                        let dir = [-t[0] * a.cos() + out[0] * a.sin(), -t[1] * a.cos() + out[1] * a.sin()];
                        let arm = [out[0] * half + dir[0] * limb.length_mm / 2.0, out[1] * half + dir[1] * limb.length_mm / 2.0];
                        let r = [p[0] + arm[0], p[1] + arm[1]];
                        let v = [vp[0] - spin * arm[1], vp[1] + spin * arm[0]];
                        elements.push(Element { r, v, t: dir, length_m: limb.length_mm * 1e-3 * limb.width_mm / law_width_mm });
                    }
                }
            }
            let snout = options.flat_head.then(|| Element { r: joints[0], v: rates[0], t: m.tangent[0], length_m: 0.0 });
            Instant { elements, snout }
        })
        .collect()
}

/// Whether half a cycle on, the body is its own mirror image (y → −y in the shape frame) and
/// moves as its mirror image, checked at an instant: so for eqs. 3, 5 and 6, whose angles change
/// sign over half a period (and the chain is built the same way from either). Then the balance at t + T/2 is the mirror of the balance at
/// t, its solution (U_x, −U_y, −Ω), and half the cycle's solves suffice.
fn mirrors_over_half_a_cycle(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>) -> bool {
    let period = 1.0 / gait.frequency_hz();
    let tol = 1e-9 * body.length_mm;
    [0.123].iter().all(|&u| {
        let (a, b) = (moving_shape(body, gait, geometry, u * period), moving_shape(body, gait, geometry, (u + 0.5) * period));
        let mirrored = |p: &[f64; 2], q: &[f64; 2], scale: f64| (p[0] - q[0]).abs() <= scale && (p[1] + q[1]).abs() <= scale;
        let speed_tol = tol * gait.frequency_hz() * std::f64::consts::TAU;
        a.shape.joints.iter().zip(&b.shape.joints).all(|(p, q)| mirrored(p, q, tol))
            && a.joint_velocity.iter().zip(&b.joint_velocity).all(|(p, q)| mirrored(p, q, speed_tol))
    })
}

/// A flat head's drag (N) at the snout, of tangent `t` (forward) moving at `v`: −H cos ψ t while
/// the head moves forward (cos ψ = v̂·t > 0), nothing while it backs, softened as the elements'
/// forces are; with its derivative by v (∂ cos ψ / ∂v = (t − cos ψ v̂) / |v|).
fn head_force_and_jacobian(h: f64, t: [f64; 2], v: [f64; 2], v_soft: f64) -> ([f64; 2], [[f64; 2]; 2]) {
    let s = (v[0] * v[0] + v[1] * v[1]).sqrt();
    let along = v[0] * t[0] + v[1] * t[1];
    if s == 0.0 || along <= 0.0 {
        return ([0.0; 2], [[0.0; 2]; 2]);
    }
    let (cos, soft) = (along / s, s / (s + v_soft));
    let dsoft = v_soft / ((s + v_soft) * (s + v_soft));
    let size = h * cos * soft;
    // ∂size/∂v_k = h (soft ∂cos/∂v_k + cos ∂soft/∂v_k), ∂soft/∂v_k = dsoft v_k / s.
    let grad = [0, 1].map(|k| h * (soft * (t[k] - cos * v[k] / s) / s + cos * dsoft * v[k] / s));
    ([-size * t[0], -size * t[1]], [[-t[0] * grad[0], -t[0] * grad[1]], [-t[1] * grad[0], -t[1] * grad[1]]])
}

/// Net force (N) and torque about the frame's origin (N·m) at frame velocity q = (U_x, U_y, Ω)
/// (a flat head's drag `head_drag_n` included when the body has a snout face), and their
/// Jacobian with respect to q from each element's force derivative: the element moves at
/// v = (U_x − Ω r_y, U_y + Ω r_x) + its own velocity, so ∂v/∂q = [[1, 0, −r_y], [0, 1, r_x]].
fn balance_and_jacobian(law: &Lookup, body: &Instant, head_drag_n: f64, q: [f64; 3], v_soft: f64) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut out = [0.0; 3];
    let mut jac = [[0.0; 3]; 3];
    let velocity = |e: &Element| [q[0] - q[2] * e.r[1] + e.v[0], q[1] + q[2] * e.r[0] + e.v[1]];
    // Adds a force f (per length l, acting at e.r) and its derivative by the velocity there.
    let mut add = |e: &Element, f: [f64; 2], dfdv: [[f64; 2]; 2], l: f64| {
        let arm = 1e-3 * l;
        out[0] += f[0] * l;
        out[1] += f[1] * l;
        out[2] += (e.r[0] * f[1] - e.r[1] * f[0]) * arm;
        // ∂(f_x, f_y, τ)/∂v, then by ∂v/∂q.
        let rows = [
            [dfdv[0][0] * l, dfdv[0][1] * l],
            [dfdv[1][0] * l, dfdv[1][1] * l],
            [(e.r[0] * dfdv[1][0] - e.r[1] * dfdv[0][0]) * arm, (e.r[0] * dfdv[1][1] - e.r[1] * dfdv[0][1]) * arm],
        ];
        for (m, row) in rows.iter().enumerate() {
            jac[m][0] += row[0];
            jac[m][1] += row[1];
            jac[m][2] += -row[0] * e.r[1] + row[1] * e.r[0];
        }
    };
    for e in &body.elements {
        let (f, dfdv) = law.force_and_jacobian(e.t, velocity(e), v_soft);
        add(e, f, dfdv, e.length_m);
    }
    if let Some(e) = &body.snout {
        let (f, dfdv) = head_force_and_jacobian(head_drag_n, e.t, velocity(e), v_soft);
        add(e, f, dfdv, 1.0);
    }
    (out, jac)
}

/// The frame velocity at which the elements' forces balance, from the guess `q`, by Newton's
/// method with the balance's exact Jacobian, each step held to a trust region and halved until
/// the residual falls. Solves to a residual of `tol` (N); returns the solution, its residual and
/// the balance evaluations it took.
fn solve(law: &Lookup, body: &Instant, head_drag_n: f64, mut q: [f64; 3], speed: f64, length_mm: f64, tol: f64) -> ([f64; 3], f64, usize) {
    let v_soft = 1e-3 * speed;
    // Torque in N·m over the body length in m: comparable with the forces.
    let to_m = length_mm * 1e-3;
    let scaled = |q: [f64; 3]| {
        let (b, mut j) = balance_and_jacobian(law, body, head_drag_n, q, v_soft);
        for x in j[2].iter_mut() {
            *x /= to_m;
        }
        ([b[0], b[1], b[2] / to_m], j)
    };
    let norm = |r: [f64; 3]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let (mut r, mut j) = scaled(q);
    let mut evaluations = 1;
    for _ in 0..100 {
        if norm(r) < tol {
            break;
        }
        let Some(mut dq) = solve3(j, [-r[0], -r[1], -r[2]]) else {
            break;
        };
        // A trust region of one wave speed per step (Ω by the body length): the forces do not
        // grow with speed, so the balance flattens far out and an unbounded step can run off
        // to a 'solution at infinity'.
        let size = (dq[0] * dq[0] + dq[1] * dq[1] + (dq[2] * length_mm).powi(2)).sqrt();
        if size > speed {
            dq = dq.map(|x| x * speed / size);
        }
        let mut a = 1.0;
        loop {
            let trial = [q[0] + a * dq[0], q[1] + a * dq[1], q[2] + a * dq[2]];
            let (rt, jt) = scaled(trial);
            evaluations += 1;
            if norm(rt) < norm(r) || a < 1e-4 {
                (q, r, j) = (trial, rt, jt);
                break;
            }
            a *= 0.5;
        }
    }
    (q, norm(r), evaluations)
}

pub(crate) fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 || !d.is_finite() {
        return None;
    }
    let mut x = [0.0; 3];
    for k in 0..3 {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        x[k] = det(m) / d;
    }
    Some(x)
}

/// The body's wavelength (mm): eq. 3's geometry, or the body length over its periods.
pub fn wavelength_mm(body: &Body, gait: &Gait) -> f64 {
    wavelength_with(body, gait, gait.traveling_wave_geometry(body.length_mm))
}

/// [`wavelength_mm`] with eq. 3's geometry worked out already.
fn wavelength_with(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>) -> f64 {
    geometry.map(|g| g.0).unwrap_or(body.length_mm / gait.periods_on_body())
}

/// Swims `cycles` whole cycles with the balance solved at `per_cycle` instants per cycle.
pub fn swim(
    body: &Body,
    gait: &Gait,
    law: &ForceLaw,
    options: RftOptions,
    cycles: usize,
    per_cycle: usize,
) -> Result<RftSwim, crate::SimError> {
    let head_drag_n = match (options.flat_head, law.head_drag_n) {
        (false, _) => 0.0,
        (true, Some(h)) => h,
        (true, None) => {
            return Err(crate::SimError::tier(format!(
                "a flat head needs the law's head_drag_n (the end face's drag), which the {} law ({}) has not: recalibrate it",
                law.medium, law.source
            )))
        }
    };
    let f = gait.frequency_hz();
    let period = 1.0 / f;
    // Eq. 3's wavelength and amplitude take an arc-length quadrature: once.
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let lambda = wavelength_with(body, gait, geometry);
    let speed = f * lambda;
    let n = per_cycle.max(8);
    let dt = period / n as f64;
    // Half a cycle solved and the other half mirrored when the gait allows it.
    let mirror = n.is_multiple_of(2) && mirrors_over_half_a_cycle(body, gait, geometry);
    let solved = if mirror { n / 2 } else { n };
    let instants = elements_over_cycle(body, gait, geometry, n, solved, options, law.width_mm);
    let (mut times, mut vel): (Vec<f64>, Vec<[f64; 3]>) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut q = [0.0; 3];
    let mut worst: f64 = 0.0;
    let force_scale: f64 =
        (0..body.segments()).map(|i| body.segment_length_mm[i] * 1e-3).sum::<f64>() * law.at(std::f64::consts::FRAC_PI_2).0;
    // One pass over the cycle, each instant's solve started from the one before.
    // Solved to 1e-9 of the body's force (the swim is refused above 1e-6); each instant
    // started from the line through the two before.
    let tol = 1e-9 * force_scale.max(1e-12);
    let lookup = law.lookup();
    let mut evaluations = 0;
    for (k, els) in instants.iter().enumerate() {
        // The line through the two instants before (a parabola through three does worse).
        let guess = if k >= 2 { [0, 1, 2].map(|c| 2.0 * vel[k - 1][c] - vel[k - 2][c]) } else { q };
        let (mut sol, mut res, used) = solve(&lookup, els, head_drag_n, guess, speed, body.length_mm, tol);
        evaluations += used;
        // Lost (the extrapolation overshot into a flat or kinked part of the balance): again
        // from the instant before and from rest.
        for start in [q, [0.0; 3]] {
            if res <= tol {
                break;
            }
            let (s2, r2, used) = solve(&lookup, els, head_drag_n, start, speed, body.length_mm, tol);
            evaluations += used;
            if r2 < res {
                (sol, res) = (s2, r2);
            }
        }
        q = sol;
        worst = worst.max(res);
        vel.push(q);
    }
    for k in solved..n {
        let q = vel[k - solved];
        vel.push([q[0], -q[1], -q[2]]);
    }
    times.extend((0..n).map(|k| k as f64 * dt));
    if worst > 1e-6 * force_scale.max(1e-12) {
        return Err(crate::SimError::tier(format!(
            "RFT: the force balance did not converge (residual {worst:.3e} N against the body's {force_scale:.3e} N)"
        )));
    }
    // The centre of mass in the shape frame over the cycle.
    let m_total: f64 = body.segment_mass_g.iter().sum();
    let com_at = |t: f64| {
        let s = shape_with(body, gait, geometry, t);
        let mut c = [0.0, 0.0];
        for (i, m) in body.segment_mass_g.iter().enumerate() {
            let p = s.segment_centre(i);
            c[0] += m * p[0] / m_total;
            c[1] += m * p[1] / m_total;
        }
        c
    };
    // One cycle's path in the frame it starts in (exact for the samples' band), then the
    // cycles one after another: each starts where and as the last ended.
    let one = cycle_path(&vel, period);
    let (mut x, mut y, mut phi) = (0.0f64, 0.0f64, 0.0f64);
    let (mut centres, mut headings) = (Vec::new(), Vec::new());
    let place = |x: f64, y: f64, phi: f64, t: f64| {
        let c = com_at(t);
        let (s, co) = phi.sin_cos();
        [x + co * c[0] - s * c[1], y + s * c[0] + co * c[1]]
    };
    centres.push(place(x, y, phi, 0.0));
    headings.push(0.0);
    let mut path = vec![[0.0, x, y, phi]];
    for c in 0..cycles {
        let (s, co) = phi.sin_cos();
        for (k, p) in one.iter().enumerate().skip(1) {
            path.push([c as f64 * period + k as f64 * dt, x + co * p[0] - s * p[1], y + s * p[0] + co * p[1], phi + p[2]]);
        }
        let last = path[path.len() - 1];
        (x, y, phi) = (last[1], last[2], last[3]);
        centres.push(place(x, y, phi, 0.0));
        headings.push(phi);
    }
    let (a, b) = (centres[0], centres[centres.len() - 1]);
    let dist = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let v = dist / (cycles as f64 * period);
    Ok(RftSwim {
        solve_times: times,
        frame_velocity: vel,
        frame_path: path,
        centre_per_cycle: centres,
        heading_per_cycle: headings,
        forward_speed_mm_s: v,
        wave_efficiency: v / speed,
        bl_per_cycle: v / (f * body.length_mm),
        wavelength_mm: lambda,
        worst_residual: worst,
        force_scale,
        solved_instants: solved,
        evaluations,
    })
}

/// The body placed at each of `times` (s) by an RFT swim: its net path turned to `heading_rad`
/// and started with its centre of mass at `start` (mm). Returns the poses and the swim.
pub fn place(
    body: &Body,
    gait: &Gait,
    law: &ForceLaw,
    options: RftOptions,
    heading_rad: f64,
    start: [f64; 2],
    times: &[f64],
) -> Result<(Vec<crate::kinematic::Pose>, RftSwim), crate::SimError> {
    let period = 1.0 / gait.frequency_hz();
    let end = times.iter().cloned().fold(0.0, f64::max);
    let cycles = ((end / period).ceil() as usize).max(1);
    let swim = swim(body, gait, law, options, cycles, instants_per_cycle(body.segments()))?;
    let poses =
        poses_on_path(body, gait, &swim.frame_path, swim.centre_per_cycle[0], swim.centre_per_cycle[cycles], heading_rad, start, times);
    Ok((poses, swim))
}

/// The body's poses at `times` along a shape frame's `path` ((t s, x mm, y mm, heading rad),
/// linear between its points), the whole turned so the net travel from the centre of mass at
/// `from` to `to` (mm, the path's coordinates) points along `heading_rad`, and moved so the path
/// starts with the centre of mass at `start` (mm).
#[allow(clippy::too_many_arguments)]
pub fn poses_on_path(
    body: &Body,
    gait: &Gait,
    path: &[[f64; 4]],
    from: [f64; 2],
    to: [f64; 2],
    heading_rad: f64,
    start: [f64; 2],
    times: &[f64],
) -> Vec<crate::kinematic::Pose> {
    let turn = heading_rad - (to[1] - from[1]).atan2(to[0] - from[0]);
    let (ts, tc) = turn.sin_cos();
    let rot = |p: [f64; 2]| [tc * p[0] - ts * p[1], ts * p[0] + tc * p[1]];
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let m_total: f64 = body.segment_mass_g.iter().sum();
    // The centre of mass at the path's start, in the path's coordinates.
    let first = {
        let shape = shape_with(body, gait, geometry, path[0][0]);
        let (s, c) = path[0][3].sin_cos();
        let mut com = [0.0, 0.0];
        for (i, m) in body.segment_mass_g.iter().enumerate() {
            let r = shape.segment_centre(i);
            com[0] += m * (path[0][1] + c * r[0] - s * r[1]) / m_total;
            com[1] += m * (path[0][2] + s * r[0] + c * r[1]) / m_total;
        }
        com
    };
    times
        .iter()
        .map(|&t| {
            // The frame at t, linear between the solved steps.
            let k = path.partition_point(|p| p[0] <= t).clamp(1, path.len() - 1);
            let (p, q) = (path[k - 1], path[k]);
            let u = ((t - p[0]) / (q[0] - p[0])).clamp(0.0, 1.0);
            let f = [p[1] + u * (q[1] - p[1]), p[2] + u * (q[2] - p[2]), p[3] + u * (q[3] - p[3])];
            let (s, c) = f[2].sin_cos();
            let shape = shape_with(body, gait, geometry, t);
            let to_world = |r: [f64; 2]| {
                let w = rot([f[0] + c * r[0] - s * r[1] - first[0], f[1] + s * r[0] + c * r[1] - first[1]]);
                [start[0] + w[0], start[1] + w[1]]
            };
            let joints: Vec<[f64; 2]> = shape.joints.iter().map(|&r| to_world(r)).collect();
            let mut com = [0.0, 0.0];
            for (i, m) in body.segment_mass_g.iter().enumerate() {
                let r = shape.segment_centre(i);
                com[0] += m * r[0] / m_total;
                com[1] += m * r[1] / m_total;
            }
            crate::kinematic::Pose {
                t_s: t,
                joints,
                theta: shape.theta.iter().map(|th| th + f[2] + turn).collect(),
                centre_of_mass: to_world(com),
                yaw: f[2] + turn - heading_rad,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::sandfish;

    fn law(perp_over_par: f64) -> ForceLaw {
        let psi: Vec<f64> = (0..=6).map(|k| 15.0 * k as f64).collect();
        // Resistance k times larger across than along: perp = k c sin ψ, par = c cos ψ (k = 1:
        // the same every way).
        let perp = psi.iter().map(|p: &f64| 10.0 * perp_over_par * p.to_radians().sin()).collect();
        let par = psi.iter().map(|p: &f64| if *p == 90.0 { 0.0 } else { 10.0 * p.to_radians().cos() }).collect();
        ForceLaw {
            medium: "test".into(),
            width_mm: 10.0,
            depth_mm: 20.0,
            source: "test".into(),
            psi_deg: psi,
            perp_n_per_m: perp,
            par_n_per_m: par,
            head_drag_n: None,
            fit: None,
        }
    }

    fn gait(a_over_lambda: f64) -> Gait {
        Gait::TravelingWave { amplitude_to_wavelength: a_over_lambda, periods_on_body: 1.0, frequency_hz: 2.0 }
    }

    /// The balance holds at every instant; a body whose elements are pushed harder across than
    /// along swims forward (head first), and more so the more anisotropic the drag; with drag
    /// the same every way it does not move on average.
    #[test]
    fn anisotropic_drag_propels_head_first() {
        let body = sandfish(50);
        let weak = swim(&body, &gait(0.2), &law(1.5), RftOptions::default(), 2, 64).unwrap();
        let strong = swim(&body, &gait(0.2), &law(3.0), RftOptions::default(), 2, 64).unwrap();
        assert!(weak.worst_residual < 1e-6 * weak.force_scale);
        assert!(
            strong.wave_efficiency > weak.wave_efficiency && weak.wave_efficiency > 0.05,
            "{} {}",
            weak.wave_efficiency,
            strong.wave_efficiency
        );
        assert!(strong.wave_efficiency < 1.0);
        let none = swim(&body, &gait(0.2), &law(1.0), RftOptions::default(), 2, 64).unwrap();
        assert!(none.wave_efficiency < 0.02, "isotropic drag: η = {}", none.wave_efficiency);
        // Head first: the snout is at +x of the shape frame; the frame moves along +x on average.
        let mean_ux: f64 = strong.frame_velocity.iter().map(|q| q[0]).sum::<f64>() / strong.frame_velocity.len() as f64;
        assert!(mean_ux > 0.0, "{mean_ux}");
        // Periodic: the second cycle advances as the first.
        let c = &strong.centre_per_cycle;
        let d1 = ((c[1][0] - c[0][0]).powi(2) + (c[1][1] - c[0][1]).powi(2)).sqrt();
        let d2 = ((c[2][0] - c[1][0]).powi(2) + (c[2][1] - c[1][1]).powi(2)).sqrt();
        assert!((d1 / d2 - 1.0).abs() < 1e-3, "{d1} {d2}");
    }

    /// The second half of the cycle, mirrored from the first, balances: its velocities give
    /// zero net force and torque on the body as it is then.
    #[test]
    fn the_mirrored_half_cycle_balances() {
        let body = sandfish(20);
        let g = gait(0.25);
        let n = 40;
        let swim = swim(&body, &g, &law(3.0), RftOptions::default(), 1, n).unwrap();
        assert_eq!(swim.solved_instants, n / 2);
        let all = elements_over_cycle(&body, &g, g.traveling_wave_geometry(body.length_mm), n, n, RftOptions::default(), 10.0);
        let lookup = law(3.0).lookup();
        let speed = g.frequency_hz() * wavelength_mm(&body, &g);
        for k in n / 2..n {
            let (r, _) = balance_and_jacobian(&lookup, &all[k], 0.0, swim.frame_velocity[k], 1e-3 * speed);
            let size = (r[0] * r[0] + r[1] * r[1] + (r[2] / (body.length_mm * 1e-3)).powi(2)).sqrt();
            assert!(size < 1e-6 * swim.force_scale, "instant {k}: residual {size:e} N");
        }
        // An odd count cannot be mirrored: every instant is solved, and η agrees.
        let odd = super::swim(&body, &g, &law(3.0), RftOptions::default(), 1, n + 1).unwrap();
        assert_eq!(odd.solved_instants, n + 1);
        assert!((odd.wave_efficiency - swim.wave_efficiency).abs() < 1e-3, "{} vs {}", odd.wave_efficiency, swim.wave_efficiency);
    }

    /// A blunt head's drag and limbs held out both slow the body (thesis ch. III: the square-tube
    /// head and the extended limbs lower η); a flat head needs the law's end-face drag.
    #[test]
    fn a_flat_head_and_limbs_out_slow_the_body() {
        let mut body = sandfish(30);
        body.limbs = vec![
            crate::body::Limb { s_mm: 25.0, length_mm: 12.0, width_mm: 3.0, angle_deg: 90.0 },
            crate::body::Limb { s_mm: 60.0, length_mm: 14.0, width_mm: 3.0, angle_deg: 90.0 },
        ];
        let mut l = law(3.0);
        let g = gait(0.2);
        let plain = swim(&body, &g, &l, RftOptions::default(), 1, 70).unwrap().wave_efficiency;
        let err = swim(&body, &g, &l, RftOptions { flat_head: true, limbs: false }, 1, 70).unwrap_err().to_string();
        assert!(err.contains("head_drag_n"), "{err}");
        l.head_drag_n = Some(0.2);
        let flat = swim(&body, &g, &l, RftOptions { flat_head: true, limbs: false }, 1, 70).unwrap();
        let limbs = swim(&body, &g, &l, RftOptions { flat_head: false, limbs: true }, 1, 70).unwrap();
        assert!(flat.wave_efficiency < 0.97 * plain && flat.wave_efficiency > 0.0, "flat head {} vs {plain}", flat.wave_efficiency);
        assert!(limbs.wave_efficiency < 0.97 * plain && limbs.wave_efficiency > 0.0, "limbs out {} vs {plain}", limbs.wave_efficiency);
        assert!(flat.worst_residual < 1e-6 * flat.force_scale && limbs.worst_residual < 1e-6 * limbs.force_scale);
    }

    #[test]
    fn the_head_drag_derivative_is_its_slope() {
        let t = [0.8, 0.6];
        for v in [[1.0, 0.2], [0.3, 0.9], [2.0, -1.0]] {
            let (f, j) = head_force_and_jacobian(0.5, t, v, 0.01);
            assert!(f[0] * t[0] + f[1] * t[1] < 0.0, "against the head's forward motion");
            for k in 0..2 {
                let h = 1e-6;
                let (mut up, mut down) = (v, v);
                up[k] += h;
                down[k] -= h;
                let (fu, fd) = (head_force_and_jacobian(0.5, t, up, 0.01).0, head_force_and_jacobian(0.5, t, down, 0.01).0);
                for m in 0..2 {
                    let slope = (fu[m] - fd[m]) / (2.0 * h);
                    assert!((j[m][k] - slope).abs() < 1e-5 * (1.0 + slope.abs()), "{v:?}: {} vs {slope}", j[m][k]);
                }
            }
        }
        assert_eq!(head_force_and_jacobian(0.5, t, [-1.0, 0.1], 0.01).0, [0.0, 0.0], "a backing head pushes no grains ahead");
    }

    /// Placed poses keep the body's length, start at the start point, and travel along the
    /// heading at the swim's speed.
    #[test]
    fn placed_poses_travel_along_the_heading() {
        let body = sandfish(50);
        let g = gait(0.2);
        let times: Vec<f64> = (0..=200).map(|k| k as f64 / 100.0).collect();
        let (poses, swim) = place(&body, &g, &law(3.0), RftOptions::default(), 0.5, [10.0, 20.0], &times).unwrap();
        let c0 = poses[0].centre_of_mass;
        assert!((c0[0] - 10.0).abs() < 1e-9 && (c0[1] - 20.0).abs() < 1e-9, "{c0:?}");
        // Four whole cycles at 2 Hz: the centre of mass advances v·t along the heading.
        let c = poses[200].centre_of_mass;
        let (dx, dy) = (c[0] - c0[0], c[1] - c0[1]);
        let along = dx * 0.5f64.cos() + dy * 0.5f64.sin();
        assert!((along / (swim.forward_speed_mm_s * 2.0) - 1.0).abs() < 1e-3, "{along} vs {}", swim.forward_speed_mm_s * 2.0);
        assert!((dy * 0.5f64.cos() - dx * 0.5f64.sin()).abs() < 1e-6 * along.abs().max(1.0), "no sideways drift over whole cycles");
        for p in poses.iter().step_by(37) {
            let len: f64 = p.joints.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum();
            assert!((len - body.length_mm).abs() < 1e-6, "{len}");
        }
    }
}
