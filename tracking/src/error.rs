//! Errors of tracking: each names the run, file or stage it concerns.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// The run's frames could not be read.
    #[error(transparent)]
    Ingest(#[from] sandswim_ingest::IngestError),
    /// A file or folder that could not be created, read or written.
    #[error(transparent)]
    Io(#[from] sandswim_core::FileError),
    /// A table tracking writes or reads (`midlines.csv`, `markers.csv`, a truth file).
    #[error("{path}: {message}")]
    Table { path: PathBuf, message: String },
    /// OpenCV failed at a stage (encoding an overlay, writing the overlay video).
    #[error("OpenCV, {stage}: {message}")]
    OpenCv { stage: &'static str, message: String },
    /// An overlay frame could not be encoded as PNG.
    #[error("encoding an overlay frame as PNG: {0}")]
    Png(String),
    /// No segmentation could be set up from the run's sampled frames (no frames, no body that
    /// stands out, a background image of the wrong size): what was found.
    #[error("{0}")]
    Segmentation(String),
}

impl TrackError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        TrackError::Io(sandswim_core::FileError::new(path.to_path_buf(), source))
    }
    pub fn table(path: &Path, message: impl std::fmt::Display) -> Self {
        TrackError::Table { path: path.to_path_buf(), message: message.to_string() }
    }
    pub fn opencv(stage: &'static str) -> impl Fn(opencv::Error) -> TrackError {
        move |e| TrackError::OpenCv { stage, message: e.message }
    }
}
