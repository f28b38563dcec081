//! The experiments run on the engine and the tiers: the thesis' validation suite of the DEM
//! medium ([`validation`], `sandswim sim validate`) and the DEM drag tests that calibrate the
//! RFT force laws ([`rft_calibration`], `sandswim sim calibrate-rft`). They sit above
//! `sandswim-dem` and `sandswim-sim`; nothing below them knows of them.

pub mod error;
pub mod rft_calibration;
pub mod validation;

pub use error::ExperimentError;
