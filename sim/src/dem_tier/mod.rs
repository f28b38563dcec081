//! The DEM tier: a multi-segment body swimming in a prepared bed of the `sandswim-dem` engine's
//! grains ([`swimmer`], set up by [`swim_setup`]): its segments as rigid solids ([`segments`]),
//! its shape in its own frame ([`body_frame`]), what each segment feels ([`segment_drag`]), its rigid motion from the grains' forces
//! ([`body_motion`]), the caps its wide-open joints wear ([`joint_cap`]) and the overlap at
//! which a closing joint would crush a grain ([`crush`]).

pub mod body_frame;
pub mod body_motion;
pub mod crush;
pub mod head_shape;
pub mod joint_cap;
pub mod segment_drag;
pub mod segments;
pub mod swim_setup;
pub mod swimmer;
