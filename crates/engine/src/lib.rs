//! # mrmps-engine
//!
//! The multi-resolution weakly compressible MPS method (MR-WC-MPS, Nabian & Farhadi 2019) on
//! bevy_ecs. Particles are entities ([`components`]); the method's parameters, the clock and
//! the neighbour structures are resources; the step is a schedule of one system per physical
//! term in ordered stages ([`schedule::MpsStep`], whose docs list the algorithm).
//!
//! Start from a scene file ([`scene::Scene::load`]) and a [`Simulation`]:
//!
//! ```no_run
//! use mrmps_engine::prelude::*;
//! let scene = Scene::load("scenes/dam_break.ron".as_ref()).unwrap();
//! let mut sim = Simulation::new(&scene, 2).unwrap();
//! while sim.time() < 0.1 {
//!     sim.step().unwrap();
//! }
//! ```
//!
//! [`prelude`] holds what a program that drives a simulation or writes a plugin needs.

pub mod build;
mod checkpoint;
pub mod components;
mod diagnostics;
pub mod kernel;
pub mod neighbours;
mod operators;
pub mod overrides;
pub mod params;
pub mod plugin;
pub mod probes;
pub mod scene;
pub mod schedule;
pub mod sim;
pub mod systems;
pub mod terms;
mod timers;
pub mod validation;

// Internals not public (the checkpoint format, the guards, the shared sums, the stage clock);
// what a user reads of them comes out here.
pub use diagnostics::{Blowup, CRUSHED_N_RATIO, RunExtremes, StepStats};
pub use sim::Simulation;

/// What a program that drives a simulation or writes a plugin needs, in one `use`: the
/// simulation and its scene, overrides and plugins, the stages to add systems to, the state a
/// system reads and writes each step (the cell-sorted table and the clock), the particle
/// components and their role, the method's parameters, the rigid bodies and their kinematics.
/// `crates/example-plugins` is written with it.
pub mod prelude {
    pub use crate::Simulation;
    pub use crate::components::{Level, Position, Role, Velocity};
    pub use crate::neighbours::ParticleTable;
    pub use crate::overrides::Override;
    pub use crate::params::{MpsParams, SimClock};
    pub use crate::plugin::{Plugin, PluginContext, params};
    pub use crate::scene::Scene;
    pub use crate::schedule::MpsStep;
    pub use crate::sim::ParticleRow;
    pub use crate::systems::gravity::predict_with_gravity;
    pub use crate::systems::rigid_motion::{Kinematics, RigidBodies};
}
