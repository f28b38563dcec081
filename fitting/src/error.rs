//! Errors of fitting: a table that cannot be read (its file and line), or a run that holds too
//! little to fit (how many frames it had, and of what).

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// A `midlines.csv` or `markers.csv` that is not one: the file, the line when known, what.
    #[error("{}", located(path, *line, message))]
    Table { path: PathBuf, line: Option<u64>, message: String },
    /// Fewer usable frames than a fit needs: how many there were, and the sentence saying of what.
    #[error("{message}")]
    TooFewFrames { frames: usize, message: String },
    /// The joint traveling-wave fit found no minimum from its starts.
    #[error("the joint traveling-wave fit did not converge")]
    JointFitDiverged,
    /// Too few frames, or no spread in time, for the forward speed's regression.
    #[error("too few frames for the forward speed")]
    NoForwardSpeed,
    /// The markers' lateral regression was singular.
    #[error("lateral fit failed")]
    LateralFit,
}

fn located(path: &std::path::Path, line: Option<u64>, message: &str) -> String {
    match line {
        Some(l) => format!("{}: line {l}: {message}", path.display()),
        None => format!("{}: {message}", path.display()),
    }
}

impl FitError {
    pub fn table(path: &std::path::Path, line: Option<u64>, message: impl Into<String>) -> Self {
        FitError::Table { path: path.to_path_buf(), line, message: message.into() }
    }
    pub fn too_few(frames: usize, message: String) -> Self {
        FitError::TooFewFrames { frames, message }
    }
}
