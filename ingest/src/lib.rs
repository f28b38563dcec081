//! Ingest: run folders, `run.toml`, frame sources and calibration.
//!
//! A *run* is a folder holding a `run.toml` and its frames: an image sequence in `frames/`,
//! one video file, or one MCAP file (see docs/usage.md, "Run folders"). [`RunFolder::open`] validates the
//! metadata and picks the source; [`RunFolder::frames`] streams decoded grayscale frames,
//! undistorted when the run has a calibration, within the `start_s`/`end_s` window.
//!
//! What needs no video codec — frames, views, `run.toml`'s tables and errors, MCAP writing and
//! the run writer — is in `sandswim-frames`, re-exported here under the same names; this crate
//! adds the OpenCV-backed parts: video sources, calibration and the AVI encoder
//! ([`OpenCvVideo`]).

pub mod body_points;
pub mod calibration;
pub use sandswim_frames::error;
pub use sandswim_frames::foxglove;
pub use sandswim_frames::frame;
pub mod frame_files;
pub mod frame_source;
pub mod image_sequence;
pub mod mcap_source;
pub use sandswim_frames::mcap_writer;
pub mod run_config;
pub mod run_discovery;
pub mod run_folder;
pub use sandswim_frames::run_writer;
pub mod sample_runs;
pub use sandswim_frames::table_keys;
pub mod video_file;
pub mod video_writer;

pub use calibration::{Calibration, GridPattern};
pub use frame_source::{FrameFault, FrameSource};
pub use run_config::{RunConfig, View};
pub use run_discovery::discover_runs;
pub use run_folder::{RunFolder, SourceKind};
pub use sandswim_frames::TableKeys;
pub use sandswim_frames::{Frame, Pixels};
pub use sandswim_frames::{FrameError, IngestError};
pub use sandswim_frames::{FrameFormat, RunWriter, VideoEncoder};
pub use video_writer::OpenCvVideo;
