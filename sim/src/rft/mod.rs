//! The resistive-force tier (`tier = "rft"`): the body's elements feel granular forces that
//! depend on their orientation to their velocity, not on speed ([`force_law`]); the body moves
//! so that those forces balance at every instant ([`swimmer`]). The force laws come from DEM
//! drag tests of a short element in a prepared bed, or from the drags a DEM swim's own segments
//! felt ([`swim_drags`]).

pub mod cycle_path;
pub mod force_law;
pub mod law_fit;
pub mod swim_drags;
pub mod swimmer;
