//! One system per physical term, each in a file named after the equation it implements.

pub mod collision;
pub mod continuity;
pub mod correction;
pub mod equation_of_state;
pub mod free_surface;
pub mod gravity;
pub mod multi_resolution;
pub mod number_density;
pub mod per_level;
pub mod pressure_gradient;
pub mod rigid_motion;
pub mod viscosity;
