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
//! let scene = mrmps_engine::scene::Scene::load("scenes/dam_break.ron".as_ref()).unwrap();
//! let mut sim = mrmps_engine::Simulation::new(&scene, 2).unwrap();
//! while sim.time() < 0.1 {
//!     sim.step().unwrap();
//! }
//! ```

pub mod build;
pub mod checkpoint;
pub mod components;
pub mod diagnostics;
pub mod kernel;
pub mod neighbours;
pub mod operators;
pub mod overrides;
pub mod params;
pub mod plugin;
pub mod probes;
pub mod scene;
pub mod schedule;
pub mod sim;
pub mod systems;
pub mod timers;
pub mod validation;

pub use sim::Simulation;
