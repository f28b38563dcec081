//! The body's shape at one instant: joint angles to an inextensible chain of segments, in the
//! shape frame (head at the origin, the wave's axis along +x, head forward).

use crate::body::Body;
use crate::gait::Gait;

/// The chain at time t: `joints[0]` is the snout tip, `joints[n]` the tail tip; segment i runs
/// from `joints[i]` back to `joints[i + 1]` with forward tangent angle `theta[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    pub joints: Vec<[f64; 2]>,
    pub theta: Vec<f64>,
}

impl Shape {
    /// Centre of segment i.
    pub fn segment_centre(&self, i: usize) -> [f64; 2] {
        let (a, b) = (self.joints[i], self.joints[i + 1]);
        [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
    }

    /// Joint angles β_j = θ_{j+1} − θ_j.
    pub fn joint_angles(&self) -> Vec<f64> {
        self.theta.windows(2).map(|w| w[1] - w[0]).collect()
    }
}

/// The shape of `body` under `gait` at time `t`.
pub fn shape_at(body: &Body, gait: &Gait, t: f64) -> Shape {
    shape_with(body, gait, gait.traveling_wave_geometry(body.length_mm), t)
}

/// [`shape_at`] with eq. 3's wavelength and amplitude (mm) worked out already (they take an
/// arc-length quadrature): for callers that need many instants of one gait.
pub fn shape_with(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>, t: f64) -> Shape {
    match gait {
        Gait::TravelingWave { frequency_hz, .. } => traveling_wave_shape(body, geometry, *frequency_hz, t).shape,
        _ => {
            let nj = body.joints();
            let mut th = 0.0;
            let mut p = [0.0, 0.0];
            let mut joints = Vec::with_capacity(body.segments() + 1);
            let mut theta = Vec::with_capacity(body.segments());
            joints.push(p);
            for (i, &l) in body.segment_length_mm.iter().enumerate() {
                if i > 0 {
                    th += gait.prescribed_joint_angle(i - 1, nj, t).expect("eq. 5/6 gait");
                }
                theta.push(th);
                p = [p[0] - l * th.cos(), p[1] - l * th.sin()];
                joints.push(p);
            }
            Shape { joints, theta }
        }
    }
}

/// A shape with its joints' velocities in the shape frame (mm/s) and its segments' unit
/// tangents (cos θ, sin θ).
pub struct MovingShape {
    pub shape: Shape,
    pub joint_velocity: Vec<[f64; 2]>,
    pub tangent: Vec<[f64; 2]>,
}

/// [`shape_with`] and the velocities of its joints in the shape frame (mm/s): for eq. 3 exact
/// (the slope's equation differentiated in time along the chain), for the prescribed joint
/// angles of eqs. 5–6 by the five-point central difference over 10⁻⁴ of a period (error ~10⁻¹³
/// of the speed for the few harmonics a chain's motion holds).
pub fn moving_shape(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>, t: f64) -> MovingShape {
    if let Gait::TravelingWave { frequency_hz, .. } = gait {
        return traveling_wave_shape(body, geometry, *frequency_hz, t);
    }
    let h = 1e-4 / gait.frequency_hz();
    let around: Vec<Shape> = [-2.0, -1.0, 1.0, 2.0].iter().map(|k| shape_with(body, gait, geometry, t + k * h)).collect();
    let joint_velocity = (0..=body.segments())
        .map(|j| {
            let d = |c: usize| {
                (around[0].joints[j][c] - 8.0 * around[1].joints[j][c] + 8.0 * around[2].joints[j][c] - around[3].joints[j][c]) / (12.0 * h)
            };
            [d(0), d(1)]
        })
        .collect();
    let shape = shape_with(body, gait, geometry, t);
    let tangent = shape.theta.iter().map(|th| [th.cos(), th.sin()]).collect();
    MovingShape { shape, joint_velocity, tangent }
}

/// Eq. 3's chain at time t, and its joints' velocities (mm/s).
///
/// Eq. 3 with x_i the position of segment i along the wave's axis, taken at the segment's centre
/// (midpoint rule: the chain stays on the sinusoid to O(ℓ²) instead of drifting off it as a
/// front-joint rule would). The tangent's slope m = tan θ = A k cos(k x + ωt) of eq. 3; the
/// segment's angle solves h(m, t) = m − A k cos φ = 0, φ = k (x_i − ℓ/2 cos θ) + ωt with
/// cos θ = (1 + m²)^{−1/2}: Newton's method, h' = ∂h/∂m = 1 + A k² sin φ · (ℓ/2) m (1 + m²)^{−3/2}
/// (near 1: |dθ/dx| ℓ/2 ≪ 1), started from the line through the two segments before. It
/// converges quadratically, so a step under 1e-7 leaves an error near 1e-14: done. Slopes rather
/// than angles keep the loop to one sin_cos per step. In time: ṁ = −(∂h/∂t)/h' with ∂h/∂t =
/// A k sin φ (k ẋ_i + ω), θ̇ = ṁ / (1 + m²), and each joint moves as the one before it plus
/// ℓ θ̇ (sin θ, −cos θ).
fn traveling_wave_shape(body: &Body, geometry: Option<(f64, f64)>, frequency_hz: f64, t: f64) -> MovingShape {
    let n = body.segments();
    let mut joints = Vec::with_capacity(n + 1);
    let mut rates = Vec::with_capacity(n + 1);
    let mut tangent = Vec::with_capacity(n);
    let mut theta = Vec::with_capacity(n);
    let (lambda, amp) = geometry.expect("traveling wave geometry");
    let k = std::f64::consts::TAU / lambda;
    let omega = std::f64::consts::TAU * frequency_hz;
    let (ak, omega_t) = (amp * k, omega * t);
    let mut p = [0.0, amp * omega_t.sin()];
    let mut p_dot = [0.0, amp * omega * omega_t.cos()];
    joints.push(p);
    rates.push(p_dot);
    let (mut m, mut earlier) = (ak * omega_t.cos(), None);
    for &l in &body.segment_length_mm {
        let last = m;
        if let Some(e) = earlier {
            m = 2.0 * last - e;
        }
        let (mut cos, mut sin) = (0.0, 0.0);
        let (mut s_phi, mut h_m) = (0.0, 1.0);
        for _ in 0..30 {
            let root = 1.0 / (1.0 + m * m).sqrt();
            let c_phi;
            (s_phi, c_phi) = (k * (p[0] - 0.5 * l * root) + omega_t).sin_cos();
            h_m = 1.0 + ak * k * s_phi * 0.5 * l * m * root * root * root;
            let step = (m - ak * c_phi) / h_m;
            m -= step;
            cos = 1.0 / (1.0 + m * m).sqrt();
            sin = m * cos;
            if step.abs() < 1e-7 {
                break;
            }
        }
        let m_dot = -ak * s_phi * (k * p_dot[0] + omega) / h_m;
        let theta_dot = m_dot * cos * cos;
        theta.push(m.atan());
        tangent.push([cos, sin]);
        earlier = Some(last);
        p = [p[0] - l * cos, p[1] - l * sin];
        p_dot = [p_dot[0] + l * sin * theta_dot, p_dot[1] - l * cos * theta_dot];
        joints.push(p);
        rates.push(p_dot);
    }
    MovingShape { shape: Shape { joints, theta }, joint_velocity: rates, tangent }
}

/// Points at `k` arc lengths uniform from snout (0) to tail tip (L) along the joint polyline.
pub fn stations(joints: &[[f64; 2]], segment_length: &[f64], k: usize) -> Vec<[f64; 2]> {
    let total: f64 = segment_length.iter().sum();
    let mut out = Vec::with_capacity(k);
    let (mut seg, mut s0) = (0usize, 0.0);
    for q in 0..k {
        let s = total * q as f64 / (k - 1).max(1) as f64;
        while seg + 1 < segment_length.len() && s > s0 + segment_length[seg] {
            s0 += segment_length[seg];
            seg += 1;
        }
        let u = ((s - s0) / segment_length[seg]).clamp(0.0, 1.0);
        let (a, b) = (joints[seg], joints[seg + 1]);
        out.push([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{robot, sandfish};
    use crate::gait::{serpenoid_angle, standing_wave_angle, traveling_wave_tangent};

    fn arc_length(s: &Shape) -> f64 {
        s.joints.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum()
    }

    /// The joints' velocities are the time derivatives of their positions, for eq. 3 (exact)
    /// and for a prescribed-angle gait.
    #[test]
    fn joint_velocities_are_the_shape_s_rate() {
        let gaits = [
            (sandfish(50), Gait::TravelingWave { amplitude_to_wavelength: 0.22, periods_on_body: 1.0, frequency_hz: 3.0 }),
            (robot(7), Gait::Serpenoid { beta0_rad: 0.6, periods_on_body: 1.0, frequency_hz: 0.5 }),
        ];
        for (body, gait) in gaits {
            let geometry = gait.traveling_wave_geometry(body.length_mm);
            let h = 1e-5 / gait.frequency_hz();
            for t in [0.0, 0.07, 0.19, 0.61] {
                let moving = moving_shape(&body, &gait, geometry, t);
                let (shape, rates) = (moving.shape, moving.joint_velocity);
                assert_eq!(shape, shape_with(&body, &gait, geometry, t));
                for (th, tg) in shape.theta.iter().zip(&moving.tangent) {
                    assert!((th.cos() - tg[0]).abs() < 1e-12 && (th.sin() - tg[1]).abs() < 1e-12);
                }
                let (a, b) = (shape_with(&body, &gait, geometry, t - h), shape_with(&body, &gait, geometry, t + h));
                let scale = rates.iter().map(|r| r[0].hypot(r[1])).fold(0.0, f64::max);
                for (j, r) in rates.iter().enumerate() {
                    for c in 0..2 {
                        let fd = (b.joints[j][c] - a.joints[j][c]) / (2.0 * h);
                        assert!((r[c] - fd).abs() < 1e-6 * scale, "{} joint {j} at t = {t}: {} vs {fd}", gait.name(), r[c]);
                    }
                }
            }
        }
    }

    #[test]
    fn traveling_wave_angles_follow_eq_3() {
        let body = sandfish(50);
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.22, periods_on_body: 1.0, frequency_hz: 3.0 };
        let (lambda, amp) = gait.traveling_wave_geometry(body.length_mm).unwrap();
        for t in [0.0, 0.07, 0.19] {
            let s = shape_at(&body, &gait, t);
            assert!((arc_length(&s) / body.length_mm - 1.0).abs() < 1e-12);
            let beta = s.joint_angles();
            let centre_x = |i: usize| s.segment_centre(i)[0];
            for (j, b) in beta.iter().enumerate() {
                let eq3 =
                    traveling_wave_tangent(amp, lambda, 3.0, centre_x(j + 1), t) - traveling_wave_tangent(amp, lambda, 3.0, centre_x(j), t);
                assert!((b - eq3).abs() < 1e-12, "joint {j}: {b} vs {eq3}");
            }
            // The joints lie on the sinusoid.
            for p in &s.joints {
                let y = amp * ((std::f64::consts::TAU / lambda) * p[0] + std::f64::consts::TAU * 3.0 * t).sin();
                assert!((p[1] - y).abs() < 0.002 * amp, "joint off the wave by {}", p[1] - y);
            }
            // One period on the body: the chain spans one wavelength along x (to discretisation).
            let span = s.joints[0][0] - s.joints[50][0];
            assert!((span / lambda - 1.0).abs() < 0.01, "span {span} λ {lambda}");
            let ymax = s.joints.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
            assert!(ymax <= amp * 1.002 && ymax >= amp * 0.9, "lateral extent {ymax} vs A {amp}");
        }
    }

    #[test]
    fn serpenoid_and_standing_wave_follow_eq_5_and_6() {
        let body = robot(7);
        let (b0, xi, f) = (0.6, 1.0, 0.5);
        for (gait, eq) in [
            (
                Gait::Serpenoid { beta0_rad: b0, periods_on_body: xi, frequency_hz: f },
                serpenoid_angle as fn(f64, f64, f64, f64, f64, f64) -> f64,
            ),
            (Gait::StandingWave { beta0_rad: b0, periods_on_body: xi, frequency_hz: f }, standing_wave_angle),
        ] {
            for t in [0.0, 0.3, 1.1] {
                let s = shape_at(&body, &gait, t);
                assert!((arc_length(&s) - 480.0).abs() < 1e-9);
                for (j, b) in s.joint_angles().iter().enumerate() {
                    let want = eq(b0, xi, f, (j + 1) as f64, 6.0, t);
                    assert!((b - want).abs() < 1e-12, "{} joint {j}", gait.name());
                }
            }
        }
    }

    #[test]
    fn stations_are_uniform_in_arc_length() {
        let body = sandfish(50);
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.3, periods_on_body: 1.2, frequency_hz: 2.0 };
        let s = shape_at(&body, &gait, 0.1);
        let st = stations(&s.joints, &body.segment_length_mm, 41);
        assert_eq!(st[0], s.joints[0]);
        let last = st[40];
        assert!((last[0] - s.joints[50][0]).abs() < 1e-9 && (last[1] - s.joints[50][1]).abs() < 1e-9);
        // Chords between neighbouring stations are at most the arc step (3 mm), and close to it.
        for w in st.windows(2) {
            let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            assert!(d <= 3.0 + 1e-9 && d > 2.95, "{d}");
        }
    }
}
