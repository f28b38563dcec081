//! Simulation: bodies, gaits and the fidelity tiers that place them in the world, and renderers
//! that turn a swimming body into frames that look like the lab's — with exact ground truth.
//!
//! The pieces, in the order data flows:
//! - [`body`]: the multi-segment sandfish (thesis ch. III, table 2) and the N-segment robot
//!   (ch. IV, table 3): segment lengths, masses, width profile, markers, limbs;
//! - [`gait`]: joint angles in time: the traveling wave of eq. 3, the serpenoid of eq. 5 and the
//!   standing wave of eq. 6;
//! - [`shape`]: joint angles to the inextensible chain in the body frame, and [`bend`]: its
//!   tightest bend against its width (where a body would fold onto itself);
//! - [`kinematic`]: the `kinematic` tier: forward at a prescribed η f λ, with the yaw and recoil
//!   of a free body (zero net force and torque about its centre);
//! - [`render`]: dorsal and sagittal x-ray and overhead visible video, with truth;
//! - [`rft`] and [`dem_tier`]: the physical tiers (resistive forces; the body in grains of the
//!   `sandswim-dem` engine), and [`tier_choice`]: which of them a scene's `tier = "auto"` runs;
//! - [`scene`] and [`simulate`]: scene files to run folders.

pub mod bend;
pub mod body;
pub mod centre_line;
pub mod dem_tier;
pub mod error;
pub mod gait;
pub mod kinematic;
pub mod render;
pub mod rft;
pub mod scene;
pub mod shape;
pub mod simulate;
pub mod tier_choice;
pub mod truth;

pub use body::{Body, BodyKind};
pub use error::SimError;
pub use gait::Gait;
pub use scene::Scene;
