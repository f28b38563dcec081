//! Errors of the simulation: each names the scene file and key, or the output path.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{path}: key `{key}`: {message}")]
    SceneKey { path: PathBuf, key: String, message: String },
    #[error("{path}: not a valid scene: {message}")]
    Scene { path: PathBuf, message: String },
    #[error(transparent)]
    Io(#[from] sandswim_core::FileError),
    #[error(transparent)]
    Ingest(#[from] sandswim_frames::IngestError),
    /// The DEM engine's own errors (its checkpoints, media and beds name themselves).
    #[error(transparent)]
    Dem(#[from] sandswim_dem::DemError),
    /// A physical tier's run that failed (the RFT's balance did not converge, the DEM body's
    /// motion diverged or would touch the bed's floor): the scene when known, and what happened.
    #[error("{}", in_scene(scene.as_deref(), message))]
    Tier { scene: Option<PathBuf>, message: String },
    /// An RFT force law that is not one: its file (or source) and what is wrong.
    #[error("{file}: {message}")]
    ForceLaw { file: String, message: String },
    /// A table the simulation reads (the tier-agreement table) that is not one.
    #[error("{path}: {message}")]
    Table { path: PathBuf, message: String },
    /// A gait the body cannot take (an A/λ beyond what a serpenoid chain reaches).
    #[error("{0}")]
    Gait(String),
    /// A frame or image that could not be encoded.
    #[error("encoding {what}: {message}")]
    Encode { what: &'static str, message: String },
}

fn in_scene(scene: Option<&std::path::Path>, message: &str) -> String {
    match scene {
        Some(p) => format!("{}: {message}", p.display()),
        None => message.to_string(),
    }
}

impl SimError {
    /// A tier's failure, its scene not yet known.
    pub fn tier(message: impl Into<String>) -> Self {
        SimError::Tier { scene: None, message: message.into() }
    }
    /// The error, naming `scene` when it is a tier's failure that names none yet.
    pub fn in_scene(self, scene: &std::path::Path) -> Self {
        match self {
            SimError::Tier { scene: None, message } => SimError::Tier { scene: Some(scene.to_path_buf()), message },
            other => other,
        }
    }
}
