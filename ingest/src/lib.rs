//! Ingest: run folders, `run.toml`, frame sources and calibration.
//!
//! A *run* is a folder holding a `run.toml` and its frames: an image sequence in `frames/`,
//! one video file, or one MCAP file (see docs/usage.md, "Run folders"). [`RunFolder::open`] validates the
//! metadata and picks the source; [`RunFolder::frames`] streams decoded grayscale frames,
//! undistorted when the run has a calibration, within the `start_s`/`end_s` window.

pub mod body_points;
pub mod calibration;
pub mod error;
pub mod foxglove;
pub mod frame;
pub mod frame_source;
pub mod image_sequence;
pub mod mcap_source;
pub mod mcap_writer;
pub mod run_config;
pub mod run_discovery;
pub mod run_folder;
pub mod run_writer;
pub mod sample_runs;
pub mod table_keys;
pub mod video_file;

pub use calibration::{Calibration, GridPattern};
pub use error::{FrameError, IngestError};
pub use frame::{Frame, Pixels};
pub use frame_source::{FrameFault, FrameSource};
pub use run_config::{RunConfig, View};
pub use run_discovery::discover_runs;
pub use run_folder::{RunFolder, SourceKind};
pub use run_writer::{FrameFormat, RunWriter};
pub use table_keys::TableKeys;
