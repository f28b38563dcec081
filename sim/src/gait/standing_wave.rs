//! Thesis eq. 6: the standing wave, β(i, t) = β0 ξ sin(2πft) sin(2πξ i/N), used to separate the
//! lift of lateral motion from that of forward motion (ch. IV, 4.7.1).

use super::TAU;

#[inline]
pub fn standing_wave_angle(beta0: f64, xi: f64, f: f64, i: f64, n: f64, t: f64) -> f64 {
    beta0 * xi * (TAU * f * t).sin() * (TAU * xi * i / n).sin()
}
