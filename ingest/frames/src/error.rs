//! Errors of ingest: each names the file and what was expected.

use std::path::PathBuf;

/// A frame that could not be decoded or encoded (a truncated image, an encoding not known,
/// a frame of the wrong size): what was wrong. The caller names the file or message it came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct FrameError(pub String);

impl From<String> for FrameError {
    fn from(message: String) -> Self {
        FrameError(message)
    }
}

impl From<&str> for FrameError {
    fn from(message: &str) -> Self {
        FrameError(message.to_string())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    #[error(transparent)]
    Io(#[from] sandswim_core::FileError),
    #[error("{path}: key `{key}`: {message}")]
    RunKey { path: PathBuf, key: String, message: String },
    #[error("{path}: not a valid run.toml: {message}")]
    RunToml { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    NoFrames { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Source { path: PathBuf, message: String },
    #[error("{path}: calibration: {message}")]
    Calibration { path: PathBuf, message: String },
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
    /// Too few of a run's frames could be read for it to go on: how many were, how many were
    /// not, and the sentence saying so (with the first fault).
    #[error("{message}")]
    TooFewReadable { readable: usize, unreadable: usize, message: String },
}

impl IngestError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IngestError::Io(sandswim_core::FileError::new(path.into(), source))
    }
    pub fn source(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        IngestError::Source { path: path.into(), message: message.into() }
    }
}
