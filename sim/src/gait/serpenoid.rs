//! Thesis eq. 5: the serpenoid joint angles of the robot, β(i, t) = β0 ξ sin(2πξ i/N − 2πft),
//! i = 1…N over the N motors.

use super::TAU;

#[inline]
pub fn serpenoid_angle(beta0: f64, xi: f64, f: f64, i: f64, n: f64, t: f64) -> f64 {
    beta0 * xi * (TAU * xi * i / n - TAU * f * t).sin()
}
