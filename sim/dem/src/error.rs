//! Errors of the DEM engine: each names the checkpoint, medium file or bed it concerns.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// A file that could not be read or written.
    #[error(transparent)]
    Io(#[from] sandswim_core::FileError),
    /// A checkpoint that is not one, or is truncated or corrupt: where, and what was found.
    #[error("{path}: {message}")]
    Checkpoint { path: PathBuf, message: String },
    /// A medium's TOML (`file` names the file or preset): the key and what was wrong.
    #[error("{file}: {message}")]
    Medium { file: String, message: String },
    /// A bed that could not be prepared (too small for its grains, or never settled).
    #[error("{message}")]
    Bed { message: String },
    /// A prepared bed of the store (`name`) that failed, in this process or before.
    #[error("bed {name}: {message}")]
    StoredBed { name: String, message: String },
    /// A body shape that cannot be built from its parameters.
    #[error("{0}")]
    Shape(String),
    /// A tangential law's name that is not one.
    #[error("`{0}`: expected \"spring\" or \"coulomb\"")]
    UnknownFriction(String),
}

impl DemError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        DemError::Io(sandswim_core::FileError::new(path.to_path_buf(), source))
    }
    pub fn checkpoint(path: &Path, message: impl Into<String>) -> Self {
        DemError::Checkpoint { path: path.to_path_buf(), message: message.into() }
    }
    pub fn medium(file: &str, message: impl Into<String>) -> Self {
        DemError::Medium { file: file.to_string(), message: message.into() }
    }
}
