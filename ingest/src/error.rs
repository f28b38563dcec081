//! Errors of ingest: each names the file and what was expected.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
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
}

impl IngestError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IngestError::Io { path: path.into(), source }
    }
    pub fn source(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        IngestError::Source { path: path.into(), message: message.into() }
    }
}

/// A failed atomic write is an I/O error on its file.
impl From<sandswim_core::FileError> for IngestError {
    fn from(e: sandswim_core::FileError) -> Self {
        IngestError::Io { path: e.path, source: e.source }
    }
}
