//! Tracking: frames to the animal's mid-line, head first, at sub-pixel accuracy — and, per
//! frame, a flag saying when it cannot.
//!
//! Stages, each a module: [`background`] (temporal median), [`segmentation`] (polarity,
//! field-of-view mask, threshold, morphology, body blob chosen with temporal continuity),
//! [`midline`] (three extractors behind one trait: skeleton, contour, model), [`head_tail`]
//! (orientation kept over the run), [`markers`] (bright or opaque beads), the frames' flags (`sandswim_core::Flags`), and
//! [`track`], the run-level driver that streams frames and writes `midlines.csv`.

pub mod accuracy;
pub mod background;
pub mod background_choice;
pub mod blob_shape;
pub mod components;
pub mod emitter;
pub mod error;
pub mod flicker;
pub mod follower;
pub mod gray;
pub mod head_identity;
pub mod head_tail;
pub mod inspect;
pub mod marker_run;
pub mod markers;
pub mod method_choice;
pub mod midline;
pub mod midline_sink;
pub mod morphology;
pub mod overlay;
pub mod polarity;
pub mod segmentation;
pub mod side_midline;
pub mod spatial_background;
pub mod surface_line;
pub mod threshold;
pub mod track;
pub mod track_options;
pub mod track_summary;
pub mod tracked;

pub use error::TrackError;
pub use midline::{Method, Midline};
pub use track::{track_run, TrackOptions, TrackSummary};
