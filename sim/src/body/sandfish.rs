//! The sandfish model of thesis ch. III (table 2): 50 segments, 120 mm snout to tail, 16 g,
//! 16 mm maximum diameter; width tapering from the snout tip to 1/6 of the length and from 3/5
//! of the length to the tail tip; no taper in height.

use super::{Body, BodyKind, CrossSection};

pub const LENGTH_MM: f64 = 120.0;
pub const MASS_G: f64 = 16.0;
pub const DIAMETER_MM: f64 = 16.0;

/// The tapered sandfish of `segments` equal segments.
pub fn sandfish(segments: usize) -> Body {
    let l = LENGTH_MM;
    // The snout and tail tips end in a point: the drawn body ends where its centre line does.
    let tip = 0.0;
    build(segments, BodyKind::Sandfish, CrossSection::Ellipse, vec![(0.0, tip), (l / 6.0, DIAMETER_MM), (0.6 * l, DIAMETER_MM), (l, tip)])
}

/// The flat-head variant: a square tube of side b, no taper.
pub fn sandfish_flat_head(segments: usize) -> Body {
    build(segments, BodyKind::SandfishFlatHead, CrossSection::Box, vec![(0.0, DIAMETER_MM), (LENGTH_MM, DIAMETER_MM)])
}

fn build(segments: usize, kind: BodyKind, cross_section: CrossSection, width_knots: Vec<(f64, f64)>) -> Body {
    let n = segments.max(2);
    let mut body = Body {
        kind,
        length_mm: LENGTH_MM,
        mass_g: MASS_G,
        height_mm: DIAMETER_MM,
        max_width_mm: DIAMETER_MM,
        cross_section,
        segment_length_mm: vec![LENGTH_MM / n as f64; n],
        segment_mass_g: Vec::new(),
        width_knots,
        markers: Vec::new(),
        limbs: Vec::new(),
    };
    body.segment_mass_g = body.masses_by_volume();
    body
}
