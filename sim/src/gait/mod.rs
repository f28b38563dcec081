//! Gaits: joint angles between neighbouring segments over time (thesis eq. 3, 5 and 6).
//!
//! Joint `j` (0-based) sits between segments `j` and `j + 1`, counted from the head; its angle
//! β_j = θ_{j+1} − θ_j is the change of the segments' forward tangent angle.

mod serpenoid;
mod standing_wave;
mod traveling_wave;

pub use serpenoid::serpenoid_angle;
pub use standing_wave::standing_wave_angle;
pub use traveling_wave::{arc_length_per_wavelength, traveling_wave_tangent};

use std::f64::consts::PI;

#[derive(Clone, Debug, PartialEq)]
pub enum Gait {
    /// Eq. 3: segment tangents follow y = A sin(2πx/λ + 2πft), given A/λ and ξ periods on the
    /// body (λ follows from the body's length).
    TravelingWave { amplitude_to_wavelength: f64, periods_on_body: f64, frequency_hz: f64 },
    /// Eq. 5: β(i, t) = β0 ξ sin(2πξ i/N − 2πft), N joints (the robot's motors).
    Serpenoid { beta0_rad: f64, periods_on_body: f64, frequency_hz: f64 },
    /// Eq. 6: β(i, t) = β0 ξ sin(2πft) sin(2πξ i/N).
    StandingWave { beta0_rad: f64, periods_on_body: f64, frequency_hz: f64 },
}

impl Gait {
    pub fn frequency_hz(&self) -> f64 {
        match *self {
            Gait::TravelingWave { frequency_hz, .. } | Gait::Serpenoid { frequency_hz, .. } | Gait::StandingWave { frequency_hz, .. } => {
                frequency_hz
            }
        }
    }

    pub fn periods_on_body(&self) -> f64 {
        match *self {
            Gait::TravelingWave { periods_on_body, .. }
            | Gait::Serpenoid { periods_on_body, .. }
            | Gait::StandingWave { periods_on_body, .. } => periods_on_body,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Gait::TravelingWave { .. } => "traveling-wave",
            Gait::Serpenoid { .. } => "serpenoid",
            Gait::StandingWave { .. } => "standing-wave",
        }
    }

    /// For eq. 3: wavelength and amplitude (mm) of a body of arc length `length_mm`.
    pub fn traveling_wave_geometry(&self, length_mm: f64) -> Option<(f64, f64)> {
        match *self {
            Gait::TravelingWave { amplitude_to_wavelength, periods_on_body, .. } => {
                let lambda = length_mm / (periods_on_body * arc_length_per_wavelength(amplitude_to_wavelength));
                Some((lambda, amplitude_to_wavelength * lambda))
            }
            _ => None,
        }
    }

    /// Joint angle of eq. 5 or 6 for joint `j` of `joints` at time `t` (not eq. 3, whose angles
    /// depend on the joints' positions; see [`crate::shape`]).
    pub fn prescribed_joint_angle(&self, j: usize, joints: usize, t: f64) -> Option<f64> {
        let i = (j + 1) as f64;
        let n = joints as f64;
        match *self {
            Gait::Serpenoid { beta0_rad, periods_on_body, frequency_hz } => {
                Some(serpenoid_angle(beta0_rad, periods_on_body, frequency_hz, i, n, t))
            }
            Gait::StandingWave { beta0_rad, periods_on_body, frequency_hz } => {
                Some(standing_wave_angle(beta0_rad, periods_on_body, frequency_hz, i, n, t))
            }
            Gait::TravelingWave { .. } => None,
        }
    }
}

pub(crate) const TAU: f64 = 2.0 * PI;
