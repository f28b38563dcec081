//! The sand-swimming robot of thesis ch. IV (table 3): N equal rigid segments (default 7: six
//! servo modules and a passive head), 0.48 × 0.028 × 0.054 m, 0.83 kg, with a mast and a visible
//! ball on the head and on the tail segment for overhead tracking.

use super::{Body, BodyKind, CrossSection, Marker};

pub const LENGTH_MM: f64 = 480.0;
/// Lateral extent of a module (in the plane of undulation).
pub const WIDTH_MM: f64 = 28.0;
/// Vertical extent of a module.
pub const HEIGHT_MM: f64 = 54.0;
pub const MASS_G: f64 = 830.0;
/// Mast balls stand this far above the body's mid-plane (the robot swims ~4 cm under the surface).
pub const MAST_HEIGHT_MM: f64 = 110.0;
pub const BALL_RADIUS_MM: f64 = 12.0;

pub fn robot(segments: usize) -> Body {
    let n = segments.max(2);
    let seg = LENGTH_MM / n as f64;
    let ball = |name: &str, s_mm: f64| Marker { name: name.into(), s_mm, radius_mm: BALL_RADIUS_MM, height_mm: MAST_HEIGHT_MM };
    Body {
        kind: BodyKind::Robot,
        length_mm: LENGTH_MM,
        mass_g: MASS_G,
        height_mm: HEIGHT_MM,
        max_width_mm: WIDTH_MM,
        cross_section: CrossSection::Box,
        segment_length_mm: vec![seg; n],
        segment_mass_g: vec![MASS_G / n as f64; n],
        width_knots: vec![(0.0, WIDTH_MM), (LENGTH_MM, WIDTH_MM)],
        markers: vec![ball("head", seg / 2.0), ball("tail", LENGTH_MM - seg / 2.0)],
        limbs: Vec::new(),
    }
}
