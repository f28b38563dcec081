//! The RFT tier's swimmer: granular swimming is non-inertial, so at each instant the body's
//! rigid-body velocity — the shape frame's (U_x, U_y) and its turning rate Ω — is the one at
//! which the grains' forces on all its elements sum to zero force and zero torque. The shape and
//! its rate of change come from the gait; each element's velocity is the frame's motion plus its
//! own in the frame; the [`ForceLaw`] gives its force.
//!
//! Written in the shape frame the balance does not depend on where the body is or which way it
//! faces, so it is solved once per instant of one cycle (Broyden's method, warm-started from the
//! instant before) and the frame's path integrated from those velocities (RK4 over the cycle's
//! instants, the solution periodic in time). Speeds over whole cycles give η = v / (f λ).

use super::force_law::{ForceLaw, Lookup};
use crate::body::Body;
use crate::gait::Gait;
use crate::shape::{shape_with, Shape};

/// RK4 steps per cycle in a scene's swim: the balance is solved at twice as many instants (each
/// step's ends and midpoint). The frame's velocity switches quickly a few times a cycle (the
/// speed-independent law behaves like Coulomb friction), so η needs this many: with the
/// calibrated glass law 16 and 32 steps give η 2 % low, 64 within 0.2 % of 128
/// (`sandswim sim bench-rft --steps N`, docs/rft.md).
pub const PER_CYCLE: usize = 64;

/// What a run of the RFT tier gives.
#[derive(Clone, Debug)]
pub struct RftSwim {
    /// Frame velocity in the shape frame (mm/s, mm/s, rad/s) at `solve_times` over one cycle.
    pub solve_times: Vec<f64>,
    pub frame_velocity: Vec<[f64; 3]>,
    /// The shape frame's path: (t s, x mm, y mm, heading rad) at every solved step of every cycle.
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
}

/// One element at an instant, in the shape frame: centre (mm), velocity (mm/s), unit tangent,
/// length (m).
struct Element {
    r: [f64; 2],
    v: [f64; 2],
    t: [f64; 2],
    length_m: f64,
}

/// The elements at each of `n` instants evenly over a cycle: shapes once per instant, their
/// velocities by the five-point central difference around the cycle (the gait is periodic;
/// error ~ (2π/n)⁴/30 of the speed).
fn elements_over_cycle(body: &Body, gait: &Gait, n: usize) -> Vec<Vec<Element>> {
    let period = 1.0 / gait.frequency_hz();
    let dt = period / n as f64;
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let shapes: Vec<Shape> = (0..n).map(|k| shape_with(body, gait, geometry, k as f64 * dt)).collect();
    let centre = |k: usize, i: usize| shapes[k % n].segment_centre(i);
    (0..n)
        .map(|k| {
            let s = &shapes[k];
            (0..body.segments())
                .map(|i| {
                    let (m2, m1, p1, p2) = (centre(k + n - 2, i), centre(k + n - 1, i), centre(k + 1, i), centre(k + 2, i));
                    let d = |c: usize| (m2[c] - 8.0 * m1[c] + 8.0 * p1[c] - p2[c]) / (12.0 * dt);
                    Element { r: s.segment_centre(i), v: [d(0), d(1)], t: [s.theta[i].cos(), s.theta[i].sin()], length_m: body.segment_length_mm[i] * 1e-3 }
                })
                .collect()
        })
        .collect()
}

/// Net force (N) and torque about the frame's origin (N·m) at frame velocity q = (U_x, U_y, Ω).
fn balance(law: &Lookup, els: &[Element], q: [f64; 3], v_soft: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for e in els {
        let v = [q[0] - q[2] * e.r[1] + e.v[0], q[1] + q[2] * e.r[0] + e.v[1]];
        let f = law.force(e.t, v, v_soft);
        out[0] += f[0] * e.length_m;
        out[1] += f[1] * e.length_m;
        out[2] += (e.r[0] * f[1] - e.r[1] * f[0]) * 1e-3 * e.length_m;
    }
    out
}

/// The frame velocity at which the elements' forces balance, from the guess `q`, by Broyden's
/// method: `jac` is the Jacobian carried over from the instant before (built by finite
/// differences when there is none, or when a step fails), updated by rank one each step.
/// Solves to a residual of `tol` (N).
fn solve(law: &Lookup, els: &[Element], mut q: [f64; 3], jac: &mut Option<[[f64; 3]; 3]>, speed: f64, length_mm: f64, tol: f64) -> ([f64; 3], f64) {
    let v_soft = 1e-3 * speed;
    // Torque in N·m over the body length in m: comparable with the forces.
    let scaled = |q: [f64; 3]| {
        let b = balance(law, els, q, v_soft);
        [b[0], b[1], b[2] / (length_mm * 1e-3)]
    };
    let norm = |r: [f64; 3]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let steps = [1e-7 * speed, 1e-7 * speed, 1e-7 * speed / length_mm];
    let jacobian = |q: [f64; 3], r: [f64; 3]| {
        let mut j = [[0.0; 3]; 3];
        for k in 0..3 {
            let mut qk = q;
            qk[k] += steps[k];
            let rk = scaled(qk);
            for m in 0..3 {
                j[m][k] = (rk[m] - r[m]) / steps[k];
            }
        }
        j
    };
    let mut r = scaled(q);
    let mut j = jac.unwrap_or_else(|| jacobian(q, r));
    let mut fresh = jac.is_none();
    for _ in 0..100 {
        if norm(r) < tol {
            break;
        }
        let Some(mut dq) = solve3(j, [-r[0], -r[1], -r[2]]) else {
            j = jacobian(q, r);
            fresh = true;
            continue;
        };
        // A trust region of one wave speed per step (Ω by the body length): the forces do not
        // grow with speed, so the balance flattens far out and an unbounded step can run off
        // to a 'solution at infinity'.
        let size = (dq[0] * dq[0] + dq[1] * dq[1] + (dq[2] * length_mm).powi(2)).sqrt();
        if size > speed {
            dq = dq.map(|x| x * speed / size);
        }
        let trial = [q[0] + dq[0], q[1] + dq[1], q[2] + dq[2]];
        let rt = scaled(trial);
        if norm(rt) < norm(r) {
            // Broyden: J += (Δr − J Δq) Δqᵀ / |Δq|².
            let dr = [rt[0] - r[0], rt[1] - r[1], rt[2] - r[2]];
            let dd: f64 = dq.iter().map(|x| x * x).sum();
            if dd > 0.0 {
                for m in 0..3 {
                    let jdq: f64 = (0..3).map(|k| j[m][k] * dq[k]).sum();
                    for k in 0..3 {
                        j[m][k] += (dr[m] - jdq) * dq[k] / dd;
                    }
                }
            }
            q = trial;
            r = rt;
            fresh = false;
            continue;
        }
        if !fresh {
            j = jacobian(q, r);
            fresh = true;
            continue;
        }
        // A fresh Jacobian and still no better: backtrack along its step.
        let mut a = 0.5;
        loop {
            let trial = [q[0] + a * dq[0], q[1] + a * dq[1], q[2] + a * dq[2]];
            let rt = scaled(trial);
            if norm(rt) < norm(r) || a < 1e-4 {
                q = trial;
                r = rt;
                break;
            }
            a *= 0.5;
        }
        j = jacobian(q, r);
    }
    *jac = Some(j);
    (q, norm(r))
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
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
    gait.traveling_wave_geometry(body.length_mm).map(|g| g.0).unwrap_or(body.length_mm / gait.periods_on_body())
}

/// Swims `cycles` whole cycles with `per_cycle` instants solved per cycle.
pub fn swim(body: &Body, gait: &Gait, law: &ForceLaw, cycles: usize, per_cycle: usize) -> Result<RftSwim, String> {
    let f = gait.frequency_hz();
    let period = 1.0 / f;
    let lambda = wavelength_mm(body, gait);
    let speed = f * lambda;
    let n = 2 * per_cycle.max(8);
    let dt = period / n as f64;
    let instants = elements_over_cycle(body, gait, n);
    let (mut times, mut vel) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut q = [0.0; 3];
    let mut worst: f64 = 0.0;
    let force_scale: f64 = (0..body.segments()).map(|i| body.segment_length_mm[i] * 1e-3).sum::<f64>() * law.at(std::f64::consts::FRAC_PI_2).0;
    // One pass over the cycle, each instant's solve started from the one before.
    // Solved to 1e-9 of the body's force (the swim is refused above 1e-6); each instant
    // started from the line through the two before.
    let tol = 1e-9 * force_scale.max(1e-12);
    let mut jac = None;
    let mut before = q;
    let lookup = law.lookup();
    for (k, els) in instants.iter().enumerate() {
        let guess = if k >= 2 { [2.0 * q[0] - before[0], 2.0 * q[1] - before[1], 2.0 * q[2] - before[2]] } else { q };
        let (mut sol, mut res) = solve(&lookup, els, guess, &mut jac, speed, body.length_mm, tol);
        // Lost (the extrapolation overshot into a flat or kinked part of the balance): again
        // from the instant before and from rest, each with a fresh Jacobian.
        for start in [q, [0.0; 3]] {
            if res <= tol {
                break;
            }
            jac = None;
            let (s2, r2) = solve(&lookup, els, start, &mut jac, speed, body.length_mm, tol);
            if r2 < res {
                (sol, res) = (s2, r2);
            }
        }
        before = q;
        q = sol;
        worst = worst.max(res);
        times.push(k as f64 * dt);
        vel.push(q);
    }
    if worst > 1e-6 * force_scale.max(1e-12) {
        return Err(format!("RFT: the force balance did not converge (residual {worst:.3e} N against the body's {force_scale:.3e} N)"));
    }
    // The centre of mass in the shape frame over the cycle.
    let m_total: f64 = body.segment_mass_g.iter().sum();
    let geometry = gait.traveling_wave_geometry(body.length_mm);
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
    // RK4 with the solved instants: steps of 2 dt, midpoints at the odd instants.
    let (mut x, mut y, mut phi) = (0.0f64, 0.0f64, 0.0f64);
    let rate = |phi: f64, q: [f64; 3]| {
        let (s, c) = phi.sin_cos();
        [c * q[0] - s * q[1], s * q[0] + c * q[1], q[2]]
    };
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
        for k in (0..n).step_by(2) {
            let (q0, q1, q2) = (vel[k], vel[k + 1], vel[(k + 2) % n]);
            let hstep = 2.0 * dt;
            let k1 = rate(phi, q0);
            let k2 = rate(phi + 0.5 * hstep * k1[2], q1);
            let k3 = rate(phi + 0.5 * hstep * k2[2], q1);
            let k4 = rate(phi + hstep * k3[2], q2);
            x += hstep / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
            y += hstep / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
            phi += hstep / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]);
            path.push([c as f64 * period + (k + 2) as f64 * dt, x, y, phi]);
        }
        centres.push(place(x, y, phi, 0.0));
        headings.push(phi);
    }
    let (a, b) = (centres[0], centres[centres.len() - 1]);
    let dist = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let v = dist / (cycles as f64 * period);
    Ok(RftSwim { solve_times: times, frame_velocity: vel, frame_path: path, centre_per_cycle: centres, heading_per_cycle: headings, forward_speed_mm_s: v, wave_efficiency: v / speed, bl_per_cycle: v / (f * body.length_mm), wavelength_mm: lambda, worst_residual: worst, force_scale })
}

/// The body placed at each of `times` (s) by an RFT swim: its net path turned to `heading_rad`
/// and started with its centre of mass at `start` (mm). Returns the poses and the swim.
pub fn place(body: &Body, gait: &Gait, law: &ForceLaw, heading_rad: f64, start: [f64; 2], times: &[f64]) -> Result<(Vec<crate::kinematic::Pose>, RftSwim), String> {
    let period = 1.0 / gait.frequency_hz();
    let end = times.iter().cloned().fold(0.0, f64::max);
    let cycles = ((end / period).ceil() as usize).max(1);
    let swim = swim(body, gait, law, cycles, PER_CYCLE)?;
    let poses = poses_on_path(body, gait, &swim.frame_path, swim.centre_per_cycle[0], swim.centre_per_cycle[cycles], heading_rad, start, times);
    Ok((poses, swim))
}

/// The body's poses at `times` along a shape frame's `path` ((t s, x mm, y mm, heading rad),
/// linear between its points), the whole turned so the net travel from the centre of mass at
/// `from` to `to` (mm, the path's coordinates) points along `heading_rad`, and moved so the path
/// starts with the centre of mass at `start` (mm).
#[allow(clippy::too_many_arguments)]
pub fn poses_on_path(body: &Body, gait: &Gait, path: &[[f64; 4]], from: [f64; 2], to: [f64; 2], heading_rad: f64, start: [f64; 2], times: &[f64]) -> Vec<crate::kinematic::Pose> {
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
            crate::kinematic::Pose { t_s: t, joints, theta: shape.theta.iter().map(|th| th + f[2] + turn).collect(), centre_of_mass: to_world(com), yaw: f[2] + turn - heading_rad }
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
        ForceLaw { medium: "test".into(), width_mm: 10.0, depth_mm: 20.0, source: "test".into(), psi_deg: psi, perp_n_per_m: perp, par_n_per_m: par, head_drag_n: None }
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
        let weak = swim(&body, &gait(0.2), &law(1.5), 2, 64).unwrap();
        let strong = swim(&body, &gait(0.2), &law(3.0), 2, 64).unwrap();
        assert!(weak.worst_residual < 1e-6 * weak.force_scale);
        assert!(strong.wave_efficiency > weak.wave_efficiency && weak.wave_efficiency > 0.05, "{} {}", weak.wave_efficiency, strong.wave_efficiency);
        assert!(strong.wave_efficiency < 1.0);
        let none = swim(&body, &gait(0.2), &law(1.0), 2, 64).unwrap();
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

    /// Placed poses keep the body's length, start at the start point, and travel along the
    /// heading at the swim's speed.
    #[test]
    fn placed_poses_travel_along_the_heading() {
        let body = sandfish(50);
        let g = gait(0.2);
        let times: Vec<f64> = (0..=200).map(|k| k as f64 / 100.0).collect();
        let (poses, swim) = place(&body, &g, &law(3.0), 0.5, [10.0, 20.0], &times).unwrap();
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
