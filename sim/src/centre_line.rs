//! The body's centre line as drawn and as recorded in the truth: for the smooth animal, a
//! Catmull–Rom curve through the chain's joints (refined 4× per segment), for the robot its
//! rigid segments. Renderers draw around this line and truth stations lie on it, so both
//! describe one curve.
//!
//! Why not the bare chain for the animal: at the sandfish's tightest bends (curvature radius
//! ~20 px against a 16 px half-width at 0.5 mm/px) the 50-segment chain's kinks make the drawn
//! outline lopsided by ~0.1 px; the refined curve's kinks are 4× smaller, their effect 16×.

use crate::body::{Body, BodyKind};

#[derive(Clone, Debug, PartialEq)]
pub struct CentreLine {
    /// Points snout first (world mm, or px after mapping).
    pub points: Vec<[f64; 2]>,
    /// Nominal arc length of each point along the body (mm from the snout), for the width.
    pub s_mm: Vec<f64>,
}

const REFINE: usize = 4;

impl CentreLine {
    /// The centre line of `body` with its chain at `joints`.
    pub fn of(body: &Body, joints: &[[f64; 2]]) -> CentreLine {
        let mut s_j = vec![0.0];
        for l in &body.segment_length_mm {
            s_j.push(s_j.last().unwrap() + l);
        }
        if body.kind == BodyKind::Robot {
            return CentreLine { points: joints.to_vec(), s_mm: s_j };
        }
        let n = joints.len();
        let at = |i: isize| -> [f64; 2] {
            if i < 0 {
                let (a, b) = (joints[0], joints[1]);
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]]
            } else if i as usize >= n {
                let (a, b) = (joints[n - 1], joints[n - 2]);
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]]
            } else {
                joints[i as usize]
            }
        };
        let mut points = Vec::with_capacity((n - 1) * REFINE + 1);
        let mut s_mm = Vec::with_capacity(points.capacity());
        for j in 0..n - 1 {
            let (p0, p1, p2, p3) = (at(j as isize - 1), at(j as isize), at(j as isize + 1), at(j as isize + 2));
            for q in 0..REFINE {
                let u = q as f64 / REFINE as f64;
                points.push(catmull_rom(p0, p1, p2, p3, u));
                s_mm.push(s_j[j] + u * (s_j[j + 1] - s_j[j]));
            }
        }
        points.push(joints[n - 1]);
        s_mm.push(s_j[n - 1]);
        CentreLine { points, s_mm }
    }

    /// Length of the curve (sum of its chords).
    pub fn length(&self) -> f64 {
        self.points.windows(2).map(|w| dist(w[0], w[1])).sum()
    }

    /// `k` points uniform in arc length along the curve, snout (0) to tail tip.
    pub fn stations(&self, k: usize) -> Vec<[f64; 2]> {
        let lengths: Vec<f64> = self.points.windows(2).map(|w| dist(w[0], w[1])).collect();
        crate::shape::stations(&self.points, &lengths, k)
    }

    /// The same curve with every point mapped (e.g. to pixels).
    pub fn map(&self, f: impl Fn([f64; 2]) -> [f64; 2]) -> CentreLine {
        CentreLine { points: self.points.iter().map(|&p| f(p)).collect(), s_mm: self.s_mm.clone() }
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

/// Uniform Catmull–Rom between p1 (u = 0) and p2 (u = 1).
fn catmull_rom(p0: [f64; 2], p1: [f64; 2], p2: [f64; 2], p3: [f64; 2], u: f64) -> [f64; 2] {
    let (u2, u3) = (u * u, u * u * u);
    let c = |a: f64, b: f64, c: f64, d: f64| {
        0.5 * (2.0 * b + (-a + c) * u + (2.0 * a - 5.0 * b + 4.0 * c - d) * u2 + (-a + 3.0 * b - 3.0 * c + d) * u3)
    };
    [c(p0[0], p1[0], p2[0], p3[0]), c(p0[1], p1[1], p2[1], p3[1])]
}
