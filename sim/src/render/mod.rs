//! Renderers: frames that look like the lab's, from placed bodies, deterministic for a seed.
//!
//! Every renderer draws with area coverage (a box filter across the body's edge, computed in
//! closed form), so sub-pixel positions are real; the truth they record is the body's own
//! geometry, not what was drawn.

pub mod blur;
pub mod camera;
pub mod noise;
pub mod overhead;
pub mod texture;
pub mod tube_raster;
pub mod visible;
pub mod xray;

pub use camera::Camera;
pub use overhead::{Overhead, OverheadSettings};
pub use visible::{Visible, VisibleSettings};
pub use xray::{XrayDorsal, XraySagittal, XraySettings};

/// A rendered frame before quantisation: intensities relative to the background.
pub type Intensity = Vec<f32>;
