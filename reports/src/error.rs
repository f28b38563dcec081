//! Errors of reports: each names the table, page or chart it concerns.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file that could not be opened, written or renamed into place.
    #[error(transparent)]
    Io(#[from] sandswim_core::FileError),
    /// A table that could not be read: which file and what was wrong (line and column when known).
    #[error("{path}: {message}")]
    Table { path: PathBuf, message: String },
    /// A table or page that could not be encoded.
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
    /// A chart that could not be drawn.
    #[error("chart `{chart}`: {message}")]
    Chart { chart: String, message: String },
}

impl ReportError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ReportError::Io(sandswim_core::FileError::new(path.into(), source))
    }
    pub fn table(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        ReportError::Table { path: path.into(), message: message.into() }
    }
}
