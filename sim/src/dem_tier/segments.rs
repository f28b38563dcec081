//! A swimmer's segments as the DEM's rigid bodies (SI units): each one's mass, length, width
//! (the body's width at its centre) and yaw inertia, and its solid — a box where the body's
//! width does not change along it (or with [`Taper::Stepped`]), a tapered block where it does.
//! Segment i runs forward from its back joint to its front one (snout side).

use super::body_frame::segment_reach;
use super::swim_setup::Taper;
use crate::body::Body;
use sandswim_dem::solid::Solid;
use sandswim_dem::vec3::{self, M3};

/// The body cut into its segments' solids.
pub(super) struct Segments {
    /// Mass (kg), length and width (m) of each segment, and the whole body's mass and height.
    pub(super) mass: Vec<f64>,
    pub(super) total_mass: f64,
    pub(super) lengths: Vec<f64>,
    pub(super) widths: Vec<f64>,
    pub(super) height: f64,
    /// Yaw inertia about each segment's centre (kg m²): a box's.
    pub(super) inertia: Vec<f64>,
    /// Each segment's solid and the turn that lays it in the segment's frame (None: none needed).
    solids: Vec<(Solid, Option<M3>)>,
    /// How far forward along its axis each solid's centre lies from its segment's centre (m):
    /// 0 but for a head that is not the segment's own box.
    pub(super) offset: Vec<f64>,
}

impl Segments {
    /// `body`'s segments, tapered as `taper` says.
    pub(super) fn of(body: &Body, taper: Taper) -> Segments {
        let mass: Vec<f64> = body.segment_mass_g.iter().map(|g| 1e-3 * g).collect();
        let total_mass: f64 = mass.iter().sum();
        let (height, lengths) = (1e-3 * body.height_mm, body.segment_length_mm.iter().map(|l| 1e-3 * l).collect::<Vec<f64>>());
        let widths: Vec<f64> = {
            let mut s0 = 0.0;
            body.segment_length_mm
                .iter()
                .map(|l| {
                    let w = body.width_at(s0 + l / 2.0);
                    s0 += l;
                    1e-3 * w
                })
                .collect()
        };
        let solids: Vec<(Solid, Option<M3>)> = {
            let mut s0 = 0.0;
            body.segment_length_mm
                .iter()
                .zip(&widths)
                .map(|(l, &w)| {
                    let (front, back) = (1e-3 * body.width_at(s0), 1e-3 * body.width_at(s0 + l));
                    s0 += l;
                    if taper == Taper::Stepped || (front - back).abs() < 1e-9 {
                        (Solid::cuboid([1e-3 * l, w, height]), None)
                    } else {
                        let (solid, lay) = Solid::tapered_block(1e-3 * l, back, front, height);
                        (solid, Some(lay))
                    }
                })
                .collect()
        };
        let inertia: Vec<f64> = (0..mass.len()).map(|i| mass[i] * (lengths[i].powi(2) + widths[i].powi(2)) / 12.0).collect();
        let offset = vec![0.0; mass.len()];
        Segments { mass, total_mass, lengths, widths, height, inertia, solids, offset }
    }

    /// With the first segment's solid a head of `shape` ([`super::head_shape`]): its trailing
    /// face at the segment's back joint, centred across and on the mid-plane.
    pub(super) fn with_head(mut self, shape: &super::head_shape::HeadShape) -> Result<Segments, sandswim_dem::DemError> {
        if let Some(solid) = shape.solid()? {
            self.offset[0] = (solid.length_x() - self.lengths[0]) / 2.0;
            self.solids[0] = (solid, None);
        }
        Ok(self)
    }

    pub(super) fn count(&self) -> usize {
        self.mass.len()
    }

    /// Segment `i`'s solid.
    pub(super) fn solid(&self, i: usize) -> &Solid {
        &self.solids[i].0
    }

    /// Segment `i`'s orientation in the world when its axis points at `yaw`.
    pub(super) fn rot(&self, i: usize, yaw: f64) -> M3 {
        match &self.solids[i].1 {
            Some(lay) => vec3::matmul(&vec3::about_z(yaw), lay),
            None => vec3::about_z(yaw),
        }
    }

    /// How far each segment reaches from its centre in the plane (m): a head's solid from where
    /// it lies ahead of the centre.
    pub(super) fn reaches(&self) -> Vec<f64> {
        (0..self.count())
            .map(|i| {
                if self.offset[i] == 0.0 {
                    segment_reach(self.lengths[i], self.widths[i])
                } else {
                    self.offset[i].abs() + self.solids[i].0.bound()
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem_tier::head_shape::HeadShape;

    /// A head's trailing face sits at the first segment's back joint, whatever its length, and
    /// its reach covers it; the block head leaves the segments as they were.
    #[test]
    fn a_head_trails_from_the_first_segment_s_back_joint() {
        let body = crate::body::robot(7);
        let plain = Segments::of(&body, Taper::Smooth);
        let block = Segments::of(&body, Taper::Smooth).with_head(&HeadShape::Block).unwrap();
        assert_eq!(block.offset, plain.offset);
        assert_eq!(block.reaches(), plain.reaches());
        for head in [HeadShape::Wedge { alpha_deg: 25.0 }, HeadShape::Wedge { alpha_deg: 140.0 }, HeadShape::TwoFaced { edge: 0.5 }] {
            let s = Segments::of(&body, Taper::Smooth).with_head(&head).unwrap();
            let (len, l0) = (s.solid(0).length_x(), s.lengths[0]);
            // Trailing face: the solid's centre less half its length, at the back joint (−l0/2).
            assert!((s.offset[0] - len / 2.0 + l0 / 2.0).abs() < 1e-15 && s.offset[1..].iter().all(|&o| o == 0.0), "{head:?}");
            assert!(s.reaches()[0] >= s.offset[0] + len / 2.0, "{head:?}: reach {} short of its front", s.reaches()[0]);
        }
    }
}
