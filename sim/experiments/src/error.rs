//! Errors of the experiments: the engine's and the tiers' own, and what a trial or the
//! calibration found wrong, naming the trial or file.

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Dem(#[from] sandswim_dem::DemError),
    #[error(transparent)]
    Sim(#[from] sandswim_sim::SimError),
    /// A trial's record (CSV or MCAP) that could not be written.
    #[error(transparent)]
    Record(#[from] sandswim_frames::IngestError),
    /// A file that could not be written.
    #[error(transparent)]
    Io(#[from] sandswim_core::FileError),
    /// A trial that gave too little to measure, or was stopped: its name and what happened.
    #[error("{trial}: {message}")]
    Trial { trial: String, message: String },
    /// A medium the RFT calibration has no element and bed for.
    #[error("unknown medium {0:?} (calibrate-rft knows glass-3mm and plastic-6mm)")]
    UnknownMedium(String),
}
