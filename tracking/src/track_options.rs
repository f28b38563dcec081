//! How a run is tracked: the mid-line method, the stations along the line and the overlays
//! written.

use crate::midline::Method;

#[derive(Clone, Debug)]
pub struct TrackOptions {
    pub method: Method,
    pub stations: usize,
    /// Frames written with their mid-line drawn, spread over the run.
    pub overlay_frames: usize,
    pub overlay_video: bool,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions { method: Method::Auto, stations: 41, overlay_frames: 6, overlay_video: false }
    }
}
