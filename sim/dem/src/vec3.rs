//! Three-vectors as `[f64; 3]` (the engine's flat arrays hold them), and 3×3 rotations.

pub type V3 = [f64; 3];
/// A rotation matrix, rows first: `apply(r, v)` = R v.
pub type M3 = [[f64; 3]; 3];

#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
#[inline]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

pub const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// R v.
#[inline]
pub fn apply(r: &M3, v: V3) -> V3 {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}
/// Rᵀ v.
#[inline]
pub fn apply_t(r: &M3, v: V3) -> V3 {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}
pub fn matmul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// Rotation by angle |w| about w/|w| (Rodrigues).
pub fn rotation(w: V3) -> M3 {
    let theta = norm(w);
    if theta < 1e-300 {
        return IDENTITY;
    }
    let k = scale(w, 1.0 / theta);
    let (s, c) = theta.sin_cos();
    let t = 1.0 - c;
    [
        [c + k[0] * k[0] * t, k[0] * k[1] * t - k[2] * s, k[0] * k[2] * t + k[1] * s],
        [k[1] * k[0] * t + k[2] * s, c + k[1] * k[1] * t, k[1] * k[2] * t - k[0] * s],
        [k[2] * k[0] * t - k[1] * s, k[2] * k[1] * t + k[0] * s, c + k[2] * k[2] * t],
    ]
}

/// Rotation about the vertical (z) by `yaw`, then nothing else: the pose of an intruder lying flat.
pub fn about_z(yaw: f64) -> M3 {
    rotation([0.0, 0.0, yaw])
}

/// Re-orthonormalises a rotation that has drifted by rounding (Gram–Schmidt on its columns).
pub fn orthonormalise(r: &M3) -> M3 {
    let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
    let a = col(0);
    let a = scale(a, 1.0 / norm(a));
    let b = col(1);
    let b = sub(b, scale(a, dot(a, b)));
    let b = scale(b, 1.0 / norm(b));
    let c = cross(a, b);
    [[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rodrigues_turns_x_into_y_about_z() {
        let r = rotation([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = apply(&r, [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-15 && (v[1] - 1.0).abs() < 1e-15);
        let back = apply_t(&r, v);
        assert!((back[0] - 1.0).abs() < 1e-15 && back[1].abs() < 1e-15);
        let o = orthonormalise(&matmul(&r, &r));
        assert!((apply(&o, [1.0, 0.0, 0.0])[0] + 1.0).abs() < 1e-12);
    }
}
