//! The robot's head in the DEM tier (thesis §4.4, Fig. 65): its square block (the first
//! segment, as the other modules), or one of the thesis' wedge heads in its place — group I, a
//! flat base, a vertical trailing face and the leading face at α, the side area fixed; group II,
//! two inclined faces meeting at a leading edge h above the base, the length fixed. Each head is
//! 50 mm high and 55 mm wide (the thesis' transverse area of 27.5 cm²), its side area that of a
//! 60 mm block (30 cm², as validation test 4's wedges), its trailing face at the first segment's
//! back joint, centred on the body's mid-plane; it weighs what the first segment does (the
//! thesis matched its heads to the block head's 110 g; our robot's first segment is 119 g).
//!
//! α is the thesis' (Fig. 67): the leading face's angle to the direction of motion measured at
//! its lower edge, so below 90° the top overhangs the base and the face looks forward and down
//! (the thesis' positive lift), above it a ramp; `sandswim_dem::solid::Solid::wedge` takes the
//! angle inside the solid, π − α.

use sandswim_dem::solid::Solid;

/// The heads' height, width and side area (m, m²).
pub const HEIGHT: f64 = 0.05;
pub const WIDTH: f64 = 0.055;
pub const SIDE_AREA: f64 = HEIGHT * 0.06;
/// Group II's length (m): the thesis' 11 cm, the length of its α = 155° wedge.
pub const GROUP_II_LENGTH: f64 = 0.11;

/// A robot head (`[dem] head`, with `head_angle_deg` or `head_edge`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum HeadShape {
    /// The first segment as it is: the square block head.
    #[default]
    Block,
    /// Group I at the thesis' α (degrees).
    Wedge { alpha_deg: f64 },
    /// Group II with its leading edge this fraction of the height above the base (0 … ½).
    TwoFaced { edge: f64 },
}

impl HeadShape {
    /// The head named by a scene: `"block"`, `"wedge"` (with `alpha_deg`) or `"two-faced"`
    /// (with `edge`, h/H).
    pub fn parse(name: &str, alpha_deg: Option<f64>, edge: Option<f64>) -> Result<HeadShape, String> {
        match (name, alpha_deg, edge) {
            ("block", None, None) => Ok(HeadShape::Block),
            ("wedge", Some(a), None) if a > 0.0 && a < 180.0 => Ok(HeadShape::Wedge { alpha_deg: a }),
            ("wedge", Some(a), None) => Err(format!("head_angle_deg {a}: between 0 and 180 expected")),
            ("wedge", None, _) => Err("a wedge head needs head_angle_deg (the thesis' α, 25–155)".into()),
            ("two-faced", None, Some(e)) if (0.0..=0.5).contains(&e) => Ok(HeadShape::TwoFaced { edge: e }),
            ("two-faced", None, Some(e)) => Err(format!("head_edge {e}: the leading edge's height over the head's, 0 to 0.5 expected")),
            ("two-faced", _, None) => Err("a two-faced head needs head_edge (h/H, 0 to 0.5)".into()),
            ("block" | "wedge" | "two-faced", _, _) => Err(format!(
                "head = \"{name}\" takes {}",
                if name == "wedge" {
                    "head_angle_deg only"
                } else if name == "two-faced" {
                    "head_edge only"
                } else {
                    "neither head_angle_deg nor head_edge"
                }
            )),
            _ => Err(format!("`{name}` is not a head (block, wedge, two-faced)")),
        }
    }

    /// The head's solid, None for the block (the segment's own box).
    pub fn solid(&self) -> Result<Option<Solid>, sandswim_dem::DemError> {
        Ok(match *self {
            HeadShape::Block => None,
            HeadShape::Wedge { alpha_deg } => {
                Some(Solid::wedge(std::f64::consts::PI - alpha_deg.to_radians(), HEIGHT, WIDTH, SIDE_AREA / HEIGHT)?)
            }
            HeadShape::TwoFaced { edge } => Some(Solid::two_faced(edge * HEIGHT, HEIGHT, WIDTH, GROUP_II_LENGTH, SIDE_AREA)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heads_parse_and_keep_their_areas() {
        assert_eq!(HeadShape::parse("block", None, None), Ok(HeadShape::Block));
        assert_eq!(HeadShape::parse("wedge", Some(40.0), None), Ok(HeadShape::Wedge { alpha_deg: 40.0 }));
        assert_eq!(HeadShape::parse("two-faced", None, Some(0.25)), Ok(HeadShape::TwoFaced { edge: 0.25 }));
        for (name, a, e, says) in [
            ("wedge", None, None, "head_angle_deg"),
            ("wedge", Some(200.0), None, "between 0 and 180"),
            ("two-faced", None, Some(0.7), "0 to 0.5"),
            ("block", Some(40.0), None, "neither"),
            ("cone", None, None, "not a head"),
        ] {
            let err = HeadShape::parse(name, a, e).unwrap_err();
            assert!(err.contains(says), "{name}: {err}");
        }
        for head in [HeadShape::Wedge { alpha_deg: 25.0 }, HeadShape::Wedge { alpha_deg: 155.0 }, HeadShape::TwoFaced { edge: 0.0 }] {
            let s = head.solid().unwrap().unwrap();
            assert!((s.volume() - SIDE_AREA * WIDTH).abs() < 1e-12, "{head:?}: {}", s.volume());
        }
        assert!(HeadShape::Block.solid().unwrap().is_none());
    }

    /// Below 90° the leading face looks forward and down: just behind the front at the top is
    /// inside, at the bottom outside (the top overhangs).
    #[test]
    fn a_small_alpha_overhangs() {
        let s = HeadShape::Wedge { alpha_deg: 40.0 }.solid().unwrap().unwrap();
        let front = s.length_x() / 2.0;
        let inside = |z: f64| s.nearest([front - 2e-3, 0.0, z]).distance < 0.0;
        assert!(inside(HEIGHT / 2.0 - 1e-3) && !inside(-HEIGHT / 2.0 + 1e-3));
    }
}
