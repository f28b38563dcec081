//! The region of the box a run simulates: grains outside it are held fixed.

use super::intruder::Intruder;
use super::vec3::{dot, sub, V3};

/// An axis-aligned region of the box (m): grains whose centres lie outside it are held fixed —
/// at rest where they are, not stepped, their contacts with each other not evaluated — and act
/// on the grains inside as a rough, rigid boundary (they touch neither walls nor intruders, so
/// a window must hold every intruder with a margin). A swimmer's window moves with it: the
/// domain grows ahead of the body and is trimmed behind it.
///
/// With `around` set, a grain inside the box is simulated only while its centre lies within
/// that distance (m) of an intruder's surface: the region a moving body can disturb, rather
/// than the box around it (a swimmer's wave fills a fraction of its bounding box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub lo: V3,
    pub hi: V3,
    pub around: Option<f64>,
}

impl Window {
    /// The box alone.
    pub fn boxed(lo: V3, hi: V3) -> Window {
        Window { lo, hi, around: None }
    }

    /// Whether a grain at `x` is simulated, the window grown by `extra` (m) every way; `bodies`
    /// are the engine's intruders with their bounding radii.
    #[inline]
    pub fn simulates(&self, x: V3, bodies: &[(&Intruder, f64)], extra: f64) -> bool {
        if !(0..3).all(|k| x[k] >= self.lo[k] - extra && x[k] <= self.hi[k] + extra) {
            return false;
        }
        let Some(around) = self.around else { return true };
        let within = around + extra;
        bodies.iter().any(|&(b, bound)| {
            let d = sub(x, b.pos);
            let reach = bound + within;
            dot(d, d) < reach * reach && b.holds(x, within)
        })
    }
}
