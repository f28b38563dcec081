//! The body's shape in its own frame, in metres: where each segment's centre is and how it is
//! turned at time t, the centre of mass, the body's mean axis and the region it sweeps over a
//! cycle — what the DEM swim places in the grains and integrates the rigid motion about.

use crate::body::Body;
use crate::gait::Gait;
use crate::shape::{shape_with, Shape};

/// The shape at t in metres: segment centres, angles, centre of mass and the yaw inertia terms.
pub(super) struct Frame {
    pub(super) centre: Vec<[f64; 2]>,
    pub(super) theta: Vec<f64>,
    pub(super) com: [f64; 2],
}

pub(super) fn frame_at(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>, t: f64, mass: &[f64]) -> Frame {
    let s: Shape = shape_with(body, gait, geometry, t);
    let centre: Vec<[f64; 2]> = (0..body.segments()).map(|i| s.segment_centre(i)).map(|c| [1e-3 * c[0], 1e-3 * c[1]]).collect();
    let m: f64 = mass.iter().sum();
    let mut com = [0.0; 2];
    for (c, mi) in centre.iter().zip(mass) {
        com[0] += mi * c[0] / m;
        com[1] += mi * c[1] / m;
    }
    Frame { centre, theta: s.theta, com }
}

#[inline]
pub(super) fn turn(phi: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The mean direction of the body in its shape frame: 0 for eq. 3 (whose frame lies along the
/// wave's axis), the mass-weighted mean segment angle for the joint-angle gaits (eqs. 5–6, whose
/// frame is the head's).
pub(super) fn mean_axis(fr: &Frame, mass: &[f64], head_frame: bool) -> f64 {
    if !head_frame {
        return 0.0;
    }
    fr.theta.iter().zip(mass).map(|(th, mi)| th * mi).sum::<f64>() / mass.iter().sum::<f64>()
}

/// How far a segment of `length` by `width` reaches from its centre in the plane: half its
/// diagonal.
pub(super) fn segment_reach(length: f64, width: f64) -> f64 {
    0.5 * (length * length + width * width).sqrt()
}

/// The region the body sweeps over a cycle (m): its segments' reach, for eq. 3 in the shape
/// frame's own coordinates, for eqs. 5–6 about the centre of mass in axes along the body's mean
/// direction — the head frame swings with the head, a free body's mean axis keeps its direction
/// (the robot's bed is then a third as wide as the head frame's sweep would make it); both
/// turned by `turn_by` (the start's turn back from its travel, [`super::swim_setup::Setup::travel_turn`]).
pub(super) fn sweep(
    body: &Body,
    gait: &Gait,
    geometry: Option<(f64, f64)>,
    mass: &[f64],
    lengths: &[f64],
    widths: &[f64],
    turn_by: f64,
) -> ([f64; 2], [f64; 2]) {
    let period = 1.0 / gait.frequency_hz();
    let head_frame = geometry.is_none();
    let mut lo = [f64::MAX; 2];
    let mut hi = [f64::MIN; 2];
    for k in 0..32 {
        let fr = frame_at(body, gait, geometry, k as f64 * period / 32.0, mass);
        let (alpha, about) = if head_frame { (mean_axis(&fr, mass, true), fr.com) } else { (0.0, [0.0, 0.0]) };
        for (i, c) in fr.centre.iter().enumerate() {
            let c = turn(turn_by, turn(-alpha, [c[0] - about[0], c[1] - about[1]]));
            let reach = segment_reach(lengths[i], widths[i]);
            for d in 0..2 {
                lo[d] = lo[d].min(c[d] - reach);
                hi[d] = hi[d].max(c[d] + reach);
            }
        }
    }
    (lo, hi)
}
