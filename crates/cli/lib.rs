//! # mrmps
//!
//! Running MR-WC-MPS scenes with their outputs, as a library: [`run::run`] runs a scene file
//! to a time and writes into a folder everything the `mrmps` program writes (the probe series
//! as CSV, `final_particles.csv`, `summary.json`, checkpoints, ParaView frames, a Rerun
//! recording or live viewer), [`run::resume`] continues from a checkpoint bit for bit, and
//! [`run::check`] validates a scene. The `mrmps` program (crates/cli/main.rs) parses its
//! arguments into a [`run::RunOptions`] and calls these; the simulation itself is
//! `mrmps_engine` (a [`mrmps_engine::Simulation`] stepped by your own code gets none of the
//! files).
//!
//! ```no_run
//! use mrmps::run::{RunOptions, run};
//! let opt = RunOptions { until: Some(0.05), vtk_every: Some(100), checkpoint_every: Some(0.05), ..Default::default() };
//! let report = run("scenes/dam_break.ron".as_ref(), "out/dam_break".as_ref(), &opt).map_err(|f| f.message).unwrap();
//! println!("{report}");
//! ```

pub mod interrupt;
mod json;
mod progress;
pub mod run;
pub mod viewer;
mod vtk;

/// A failure of the program: what to print and the exit status.
pub struct Failure {
    /// One line, printed after `error: `.
    pub message: String,
    /// Exit status.
    pub code: u8,
}

impl Failure {
    /// Bad input: exit status 2.
    pub fn input(message: impl Into<String>) -> Self {
        Self { message: message.into(), code: 2 }
    }
    /// A run that had to stop: exit status 1.
    pub fn run(message: impl Into<String>) -> Self {
        Self { message: message.into(), code: 1 }
    }
}
