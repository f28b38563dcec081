//! Thesis eq. 3: the tangent of each segment follows a sinusoidal traveling wave,
//! β(i, t) = atan[(2πA/λ) cos(2π x_{i+1}/λ + 2πft)] − atan[(2πA/λ) cos(2π x_i/λ + 2πft)].

use super::TAU;

/// Tangent angle of y = A sin(2πx/λ + 2πft) at `x`: the segment angle whose differences give
/// eq. 3. The wave travels towards −x (head at the front, +x; the wave runs posteriorly).
#[inline]
pub fn traveling_wave_tangent(amplitude: f64, wavelength: f64, frequency_hz: f64, x: f64, t: f64) -> f64 {
    let k = TAU / wavelength;
    (amplitude * k * (k * x + TAU * frequency_hz * t).cos()).atan()
}

/// Arc length of one wavelength of a sinusoid divided by the wavelength, as a function of A/λ:
/// ∫₀¹ √(1 + (2π a cos 2πu)²) du (Simpson's rule, 2000 intervals).
pub fn arc_length_per_wavelength(a: f64) -> f64 {
    let n = 2000;
    let f = |u: f64| (1.0 + (TAU * a * (TAU * u).cos()).powi(2)).sqrt();
    let h = 1.0 / n as f64;
    let mut sum = f(0.0) + f(1.0);
    for i in 1..n {
        sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_length_limits() {
        assert!((arc_length_per_wavelength(0.0) - 1.0).abs() < 1e-12);
        // Small amplitude: 1 + (πa)² to first order.
        let a = 0.01;
        assert!((arc_length_per_wavelength(a) - (1.0 + (std::f64::consts::PI * a).powi(2))).abs() < 1e-6);
        // Brute-force polyline length of one wavelength at A/λ = 0.22.
        let n = 200_000;
        let mut len = 0.0;
        let y = |x: f64| 0.22 * (TAU * x).sin();
        for i in 0..n {
            let (x0, x1) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            len += ((x1 - x0).powi(2) + (y(x1) - y(x0)).powi(2)).sqrt();
        }
        assert!((arc_length_per_wavelength(0.22) - len).abs() < 1e-7);
    }
}
