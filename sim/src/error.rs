//! Errors of the simulation: each names the scene file and key, or the output path.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{path}: key `{key}`: {message}")]
    SceneKey { path: PathBuf, key: String, message: String },
    #[error("{path}: not a valid scene: {message}")]
    Scene { path: PathBuf, message: String },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Ingest(#[from] sandswim_ingest::IngestError),
    #[error("{0}")]
    Model(String),
}

impl From<sandswim_core::FileError> for SimError {
    fn from(e: sandswim_core::FileError) -> Self {
        SimError::Io { path: e.path, source: e.source }
    }
}
