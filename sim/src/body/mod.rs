//! Bodies: chains of rigid segments, head (snout) first, with flat per-segment arrays.

mod robot;
mod sandfish;

pub use robot::robot;
pub use sandfish::{sandfish, sandfish_flat_head};

/// Which body a scene asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyKind {
    Sandfish,
    SandfishFlatHead,
    Robot,
}

impl BodyKind {
    pub const ALL: [BodyKind; 3] = [BodyKind::Sandfish, BodyKind::SandfishFlatHead, BodyKind::Robot];
    pub fn name(self) -> &'static str {
        match self {
            BodyKind::Sandfish => "sandfish",
            BodyKind::SandfishFlatHead => "sandfish-flat-head",
            BodyKind::Robot => "robot",
        }
    }
    pub fn parse(s: &str) -> Option<BodyKind> {
        BodyKind::ALL.into_iter().find(|k| k.name() == s)
    }
    /// The segments a scene's body has unless it says (`segments`): the thesis' 7-segment
    /// robot and 50-segment sandfish.
    pub fn default_segments(self) -> usize {
        if self == BodyKind::Robot {
            7
        } else {
            50
        }
    }
}

/// Cross-section, which decides the thickness an x-ray beam crosses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrossSection {
    /// Elliptical: width w(s) by height b (the tapered sandfish).
    Ellipse,
    /// Rectangular: width w(s) by height b (the flat-head tube, the robot's modules).
    Box,
}

/// A marker fixed to a segment: a bead (opaque in x-ray) or a mast ball (visible overhead).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    pub name: String,
    /// Arc length from the snout where the marker sits.
    pub s_mm: f64,
    pub radius_mm: f64,
    /// Height of the marker's centre above the body's mid-plane (mast balls stand above it).
    pub height_mm: f64,
}

/// A limb laid along the body: a thin rod from its attachment point backwards, beside the body.
#[derive(Clone, Debug, PartialEq)]
pub struct Limb {
    pub s_mm: f64,
    pub length_mm: f64,
    pub width_mm: f64,
    /// Angle from the body's tangent, pointing backwards (0: laid flat along the body).
    pub angle_deg: f64,
}

/// A chain of rigid segments, head first.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub kind: BodyKind,
    pub length_mm: f64,
    pub mass_g: f64,
    /// Height b of the segments (dorso-ventral extent).
    pub height_mm: f64,
    /// Maximum width.
    pub max_width_mm: f64,
    pub cross_section: CrossSection,
    /// Per-segment length, head first.
    pub segment_length_mm: Vec<f64>,
    /// Per-segment mass.
    pub segment_mass_g: Vec<f64>,
    /// Width at arc length s, sampled: `width_knots` are (s_mm, width_mm) pairs, linear between.
    pub width_knots: Vec<(f64, f64)>,
    pub markers: Vec<Marker>,
    pub limbs: Vec<Limb>,
}

impl Body {
    pub fn segments(&self) -> usize {
        self.segment_length_mm.len()
    }

    /// Joints between segments (segments − 1).
    pub fn joints(&self) -> usize {
        self.segments().saturating_sub(1)
    }

    /// Width of the body at arc length `s_mm` from the snout.
    pub fn width_at(&self, s_mm: f64) -> f64 {
        let k = &self.width_knots;
        if s_mm <= k[0].0 {
            return k[0].1;
        }
        for w in k.windows(2) {
            let ((s0, w0), (s1, w1)) = (w[0], w[1]);
            if s_mm <= s1 {
                return if s1 > s0 { w0 + (w1 - w0) * (s_mm - s0) / (s1 - s0) } else { w1 };
            }
        }
        k[k.len() - 1].1
    }

    /// The same body made `length_mm` long: every length, width and height scaled alike, the
    /// mass with the volume (geometric similarity).
    pub fn scaled_to(&self, length_mm: f64) -> Body {
        let k = length_mm / self.length_mm;
        let mut b = self.clone();
        b.length_mm = length_mm;
        b.mass_g *= k.powi(3);
        b.height_mm *= k;
        b.max_width_mm *= k;
        b.segment_length_mm.iter_mut().for_each(|l| *l *= k);
        b.segment_mass_g.iter_mut().for_each(|m| *m *= k.powi(3));
        b.width_knots.iter_mut().for_each(|(s, w)| (*s, *w) = (*s * k, *w * k));
        for m in &mut b.markers {
            (m.s_mm, m.radius_mm, m.height_mm) = (m.s_mm * k, m.radius_mm * k, m.height_mm * k);
        }
        for l in &mut b.limbs {
            (l.s_mm, l.length_mm, l.width_mm) = (l.s_mm * k, l.length_mm * k, l.width_mm * k);
        }
        b
    }

    /// Masses of segments proportional to their volume (width × height × length), summing to
    /// the body's mass.
    pub(crate) fn masses_by_volume(&self) -> Vec<f64> {
        let mut s = 0.0;
        let vol: Vec<f64> = self
            .segment_length_mm
            .iter()
            .map(|&l| {
                let w = self.width_at(s + l / 2.0).max(1e-3 * self.max_width_mm);
                s += l;
                w * l
            })
            .collect();
        let total: f64 = vol.iter().sum();
        vol.iter().map(|v| self.mass_g * v / total).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sandfish_matches_table_2_and_tapers() {
        let b = sandfish(50);
        assert_eq!(b.segments(), 50);
        assert!((b.segment_length_mm.iter().sum::<f64>() - 120.0).abs() < 1e-9);
        assert!((b.segment_mass_g.iter().sum::<f64>() - 16.0).abs() < 1e-9);
        let l = b.length_mm;
        assert!(b.width_at(0.0) < 0.2 * b.max_width_mm);
        assert!((b.width_at(l / 6.0) - b.max_width_mm).abs() < 1e-9);
        assert!((b.width_at(0.5 * l) - b.max_width_mm).abs() < 1e-9);
        assert!((b.width_at(0.6 * l) - b.max_width_mm).abs() < 1e-9);
        assert!(b.width_at(0.8 * l) < b.max_width_mm && b.width_at(0.8 * l) > b.width_at(0.99 * l));
        let flat = sandfish_flat_head(50);
        assert_eq!(flat.width_at(0.0), flat.max_width_mm);
        assert_eq!(flat.cross_section, CrossSection::Box);
    }

    #[test]
    fn scaled_body_keeps_its_shape() {
        let b = sandfish(50);
        let big = b.scaled_to(2.0 * b.length_mm);
        assert!((big.segment_length_mm.iter().sum::<f64>() - 240.0).abs() < 1e-9);
        assert!((big.segment_mass_g.iter().sum::<f64>() - 8.0 * 16.0).abs() < 1e-9);
        assert!((big.width_at(0.5 * big.length_mm) - 2.0 * b.width_at(0.5 * b.length_mm)).abs() < 1e-9);
        assert!((big.height_mm - 2.0 * b.height_mm).abs() < 1e-12);
        let r = robot(7);
        let small = r.scaled_to(240.0);
        assert!(small.markers.iter().zip(&r.markers).all(|(a, m)| (a.s_mm - m.s_mm / 2.0).abs() < 1e-12));
    }

    #[test]
    fn robot_matches_table_3() {
        let r = robot(7);
        assert_eq!(r.segments(), 7);
        assert!((r.length_mm - 480.0).abs() < 1e-9);
        assert!((r.segment_mass_g.iter().sum::<f64>() - 830.0).abs() < 1e-9);
        assert_eq!(r.markers.len(), 2);
        assert!(r.markers.iter().all(|m| m.height_mm > r.height_mm));
    }
}
