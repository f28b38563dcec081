//! The DEM tier: a multi-segment body swimming in a prepared bed of the `sandswim-dem` engine's
//! grains ([`swimmer`]), the caps its wide-open joints wear ([`joint_cap`]) and the overlap at
//! which a closing joint would crush a grain ([`crush`]).

pub mod crush;
pub mod joint_cap;
pub mod swimmer;
