//! Per-stage wall-time counters, filled by a small timing system after each stage.

use bevy_ecs::prelude::*;
use std::time::Instant;

/// Wall time spent in each stage of the step, s, summed over the run.
#[derive(Resource, Clone, Debug)]
pub struct StageTimers {
    /// Seconds per stage, in [`crate::schedule::MpsStep::ALL`] order.
    pub seconds: [f64; crate::schedule::MpsStep::ALL.len()],
    last: Instant,
}

impl Default for StageTimers {
    fn default() -> Self {
        Self { seconds: [0.0; crate::schedule::MpsStep::ALL.len()], last: Instant::now() }
    }
}

impl StageTimers {
    /// Starts timing a step.
    pub fn start(&mut self) {
        self.last = Instant::now();
    }

    /// Charges the time since the last mark to stage `k`.
    pub fn lap(&mut self, k: usize) {
        let now = Instant::now();
        self.seconds[k] += (now - self.last).as_secs_f64();
        self.last = now;
    }
}

/// Wall time of the copies between the particles' components and the cell-sorted table, s,
/// summed over the run: what keeping the particles as entities costs (the "ECS tax"). Part of
/// the neighbour-search stage (`copy_in_s`, what [`crate::neighbours::bin_particles`] copies
/// out of the components before its sort: the entities only when the particles are in one ECS
/// table, whose columns the sort and the fill then read in place; all five columns with
/// several) and of the correction stage (`copy_out_s`,
/// [`crate::systems::correction::write_back`]).
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct EcsCopyTimes {
    /// Components to the table, s.
    pub copy_in_s: f64,
    /// Table to the components, s.
    pub copy_out_s: f64,
}
