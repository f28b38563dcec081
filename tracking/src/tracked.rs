//! One frame's tracking result: its mid-line, flags and the cues that later decide head and
//! tail, held until it is written.

use crate::gray::Gray;
use crate::midline::Midline;
use sandswim_core::Flags;

/// One frame's result, waiting to be written.
pub struct Tracked {
    pub index: usize,
    pub t_s: f64,
    pub line: Option<Midline>,
    pub flags: Flags,
    pub(crate) centroid: Option<(f64, f64)>,
    /// Taper cue of the frame's line, while head and tail are being settled.
    pub(crate) taper: Option<f64>,
    /// How sure each station is, 0–1, in the line's order: the body's contrast there over the
    /// segmentation's threshold (a faint tail's stations fall below 1 as it fades).
    pub(crate) station_quality: Vec<f64>,
    pub(crate) image: Option<Gray>,
}

impl Tracked {
    /// A copy without the frame's image (the image is not copied).
    pub(crate) fn without_image(&self) -> Tracked {
        Tracked {
            index: self.index,
            t_s: self.t_s,
            line: self.line.clone(),
            flags: self.flags,
            centroid: self.centroid,
            taper: self.taper,
            station_quality: self.station_quality.clone(),
            image: None,
        }
    }
}
