//! The discrete-element granular medium (thesis ch. III), knowing nothing of swimmers, scenes or
//! validation: soft spheres with the thesis' contact
//! law (eq. 2). Built up in pieces: [`contact`] (the law, one small unit with its parameters,
//! as LIGGGHTS keeps its pair styles), [`media`] (the thesis' tables 1 and 4),
//! [`binary_collision`] (two spheres meeting head on: the integrator against an independent
//! high-accuracy solution of the same contact ODE — validation test 1), [`cell_list`] (the
//! neighbour search, particles binned and ordered by cell), [`neighbour_list`] (Verlet lists
//! with a skin, rebuilt when a particle has moved half of it), [`engine`] (spheres in a box
//! under gravity, velocity Verlet, forces gathered per particle in parallel) and `block_forces`
//! (one block's pass over its grains and pairs, compiled apart for blocks with no held grain and
//! no intruder near).

pub mod bed;
pub mod bed_store;
pub mod binary_collision;
mod block_forces;
pub mod cell_list;
mod cells;
pub mod checkpoint;
pub mod contact;
pub mod engine;
pub mod engine_parts;
pub mod error;
pub mod force_pass;
pub mod integrate;
pub mod intruder;
pub mod media;
pub mod neighbour_list;
pub mod particles;
pub mod solid;
pub mod spring_history;
mod team;
#[cfg(test)]
mod test_random;
pub mod vec3;
pub mod window;

pub use error::DemError;
