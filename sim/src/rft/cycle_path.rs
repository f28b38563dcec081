//! The path of a frame over one cycle from its velocity sampled at n instants evenly over the
//! cycle, integrated exactly for a velocity band-limited to the samples (trigonometric
//! interpolation): the heading φ from Ω harmonic by harmonic, then the position from the
//! velocity turned into the world, harmonic by harmonic again.
//!
//! Why not a Runge–Kutta step: a chain of N rigid segments swims with a ripple near the N-th
//! harmonic of the cycle (each joint passing the wave's crests), and a rule that weighs samples
//! unequally (RK4's Simpson weights) folds part of the ripple at n/2 onto the mean — η off by
//! a percent or more whenever n/2 falls in the ripple's band. Equal weights fold only harmonics
//! at multiples of n; the caller picks n above the band ([`super::swimmer::instants_per_cycle`]).

use std::f64::consts::TAU;

/// A complex number as (re, im).
type C = [f64; 2];

fn mul(a: C, b: C) -> C {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}

/// (e^{iat} − 1) / (i a), and t where a t is too small to divide by.
fn integral_of_exp(a: f64, t: f64) -> C {
    let at = a * t;
    if at.abs() < 1e-8 {
        return [t, 0.5 * a * t * t];
    }
    let (s, c) = at.sin_cos();
    [s / a, (1.0 - c) / a]
}

/// The harmonics of n samples (h, weight): 0, ±1, …, and for even n the Nyquist term split in
/// halves between +n/2 and −n/2 (real samples then give real interpolants).
fn harmonics(n: usize) -> Vec<(i64, f64)> {
    let half = (n / 2) as i64;
    let mut out = vec![(0, 1.0)];
    for h in 1..=half {
        let w = if n.is_multiple_of(2) && h == half { 0.5 } else { 1.0 };
        out.push((h, w));
        out.push((-h, w));
    }
    out
}

/// e^{2πi h j / n} for j = 0, 1, 2, … from the table `tw[m] = e^{2πi m / n}` (the index stepped
/// by h mod n: no division in the loop).
fn twiddles(tw: &[C], h: i64) -> impl Iterator<Item = C> + '_ {
    let n = tw.len();
    let step = h.rem_euclid(n as i64) as usize;
    let mut m = 0usize;
    std::iter::repeat_with(move || {
        let e = tw[m];
        m += step;
        if m >= n {
            m -= n;
        }
        e
    })
}

/// The weighted coefficients (h, w_h c_h) of samples `z` (complex) for the harmonics `hs`:
/// c_h = (1/n) Σ z_k e^{−2πi h k / n}.
fn coefficients(z: &[C], hs: &[(i64, f64)], tw: &[C]) -> Vec<(i64, C)> {
    let n = z.len() as f64;
    hs.iter()
        .map(|&(h, w)| {
            let mut acc = [0.0, 0.0];
            for (zk, e) in z.iter().zip(twiddles(tw, -h)) {
                let p = mul(*zk, e);
                acc[0] += p[0];
                acc[1] += p[1];
            }
            (h, [w * acc[0] / n, w * acc[1] / n])
        })
        .collect()
}

/// The frame's pose (x, y, φ) in the frame it started the cycle in, at the n + 1 instants
/// k T / n, k = 0..=n, from its velocity (U_x, U_y in its own axes, Ω) at the first n of them.
pub fn cycle_path(velocity: &[[f64; 3]], period: f64) -> Vec<[f64; 3]> {
    let n = velocity.len();
    assert!(n >= 2, "a cycle needs at least two samples");
    let omega = TAU / period;
    let tw: Vec<C> = (0..n).map(|m| [(TAU * m as f64 / n as f64).cos(), (TAU * m as f64 / n as f64).sin()]).collect();
    let t_at = |j: usize| period * j as f64 / n as f64;
    let turn: Vec<C> = velocity.iter().map(|q| [q[2], 0.0]).collect();
    let hs = harmonics(n);
    // φ(t) = Ω̄ t + Σ_h c_h (e^{ihωt} − 1) / (ihω).
    let turn_coefficients = coefficients(&turn, &hs, &tw);
    let mean_turn = turn_coefficients[0].1[0];
    // Harmonic by harmonic: c_h (e^{ihωt} − 1) / (ihω) = Re[g_h e^{ihωt}] − Re[g_h] with
    // g_h = c_h / (ihω) = c_h · (−i) / (hω).
    let mut heading: Vec<f64> = (0..=n).map(|j| mean_turn * t_at(j)).collect();
    for &(h, c) in &turn_coefficients[1..] {
        let hw = h as f64 * omega;
        let g = [c[1] / hw, -c[0] / hw];
        for (phi, e) in heading.iter_mut().zip(twiddles(&tw, h)) {
            *phi += g[0] * e[0] - g[1] * e[1] - g[0];
        }
    }
    // The velocity in the cycle's starting axes, less the steady turn: w = e^{i(φ − Ω̄t)} (U_x + i U_y),
    // periodic; the position is ∫ e^{iΩ̄t} w dt, each harmonic integrated exactly.
    let w: Vec<C> = (0..n)
        .map(|k| {
            let p = heading[k] - mean_turn * t_at(k);
            mul([p.cos(), p.sin()], [velocity[k][0], velocity[k][1]])
        })
        .collect();
    let wc = coefficients(&w, &hs, &tw);
    // ∫₀ᵗ W_h e^{i(hω + Ω̄)s} ds harmonic by harmonic; with no steady turn (under 10⁻⁹ rad a
    // cycle, as a symmetric gait's) that is W_h (e^{ihωt} − 1) / (ihω) (the twiddle table
    // again), and W_0 t.
    let steady = (mean_turn * period).abs() >= 1e-9;
    let mut path: Vec<[f64; 3]> = (0..=n).map(|j| [0.0, 0.0, heading[j]]).collect();
    for &(h, c) in &wc {
        if !steady && h != 0 {
            let a = h as f64 * omega;
            let g = [c[1] / a, -c[0] / a];
            for (p, e) in path.iter_mut().zip(twiddles(&tw, h)) {
                let z = mul(g, [e[0] - 1.0, e[1]]);
                p[0] += z[0];
                p[1] += z[1];
            }
        } else {
            let a = h as f64 * omega + mean_turn;
            for (j, p) in path.iter_mut().enumerate() {
                let z = mul(c, integral_of_exp(a, t_at(j)));
                p[0] += z[0];
                p[1] += z[1];
            }
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame driven at U = (u0 + u1 cos ωt, u2 sin 3ωt), Ω = a cos ωt + b (b = 0 too, a
    /// symmetric gait's case): against a fine
    /// numerical integration of the same velocity, to near rounding with 16 samples (the
    /// velocity holds few harmonics, the heading's exponential many, all resolved).
    #[test]
    fn the_path_of_a_band_limited_velocity_is_exact() {
        let period = 0.5;
        let w = TAU / period;
        for (n, steady) in [(16usize, 0.2), (17, 0.2), (40, 0.2), (16, 0.0), (17, 0.0)] {
            let vel = |t: f64| [20.0 + 5.0 * (w * t).cos(), 100.0 * (3.0 * w * t).sin(), 0.3 * (w * t).cos() + steady];
            let samples: Vec<[f64; 3]> = (0..n).map(|k| vel(period * k as f64 / n as f64)).collect();
            let path = cycle_path(&samples, period);
            // RK4 on 20 000 steps.
            let (mut x, mut y, mut phi) = (0.0f64, 0.0f64, 0.0f64);
            let steps = 20_000;
            let h = period / steps as f64;
            let rate = |t: f64, phi: f64| {
                let q = vel(t);
                let (s, c) = phi.sin_cos();
                [c * q[0] - s * q[1], s * q[0] + c * q[1], q[2]]
            };
            for i in 0..steps {
                let t = i as f64 * h;
                let k1 = rate(t, phi);
                let k2 = rate(t + 0.5 * h, phi + 0.5 * h * k1[2]);
                let k3 = rate(t + 0.5 * h, phi + 0.5 * h * k2[2]);
                let k4 = rate(t + h, phi + h * k3[2]);
                x += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
                y += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
                phi += h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]);
            }
            let end = path[n];
            assert!((end[2] - phi).abs() < 1e-9, "n = {n}: heading {} vs {phi}", end[2]);
            // The heading's exponential is not band-limited: resolved to ~1e-6 mm at 16 samples.
            assert!((end[0] - x).abs() < 1e-5 && (end[1] - y).abs() < 1e-5, "n = {n}: ({}, {}) vs ({x}, {y})", end[0], end[1]);
            assert_eq!(path[0], [0.0, 0.0, 0.0]);
        }
    }
}
