//! The WC-MPS step as a bevy_ecs [`Schedule`] of systems in ordered stages.
//!
//! One step, in order (paper sec. 2.3; each stage is a [`MpsStep`] set, chained):
//!
//! 1. **Neighbour search**: copy the particles into the cell-sorted table and bin them.
//! 2. **Prediction**: forces other than pressure, `u* = u^n + dt (nu lap(u) + g)`, and the move
//!    to `r* = r^n + dt u*`; viscosity (Eq. 5) only when the scene has it.
//! 3. **Number density** `n*` at `r*` (Eq. 3; Eqs. 9-16 between resolution levels), filling
//!    the step's pair list.
//! 4. **Free surface**: `n* < beta n0` (Eq. 8).
//! 5. **Equation of state**: `P` from `n*` (Eq. 7), 0 on the free surface.
//! 6. **Pressure gradient** (Eq. 4).
//! 7. **Correction and integration**: `u' = -dt/rho0 grad(P)`, `u^{n+1} = u* + u'`,
//!    `r^{n+1} = r* + dt u'`; the collision model when the scene has it; results written
//!    back to the components.
//! 8. **Rigid motion**: prescribed motion of rigid bodies (Eq. 17 for the landslide), only when
//!    the scene has a moving body.
//! 9. **Diagnostics**: clock, next `dt`, health numbers and guards.
//! 10. **Output**: probes, when due.
//!
//! A new term is a system added to its stage with [`crate::Simulation::schedule_mut`]; the
//! loop itself never changes.

use crate::diagnostics::{advance_clock, check_health};
use crate::neighbours::{bin_particles, guard_skin};
use crate::probes::{probes_due, sample_probes, sample_profiles};
use crate::systems::{
    collision, correction, equation_of_state, free_surface, gravity, multi_resolution, number_density, per_level, pressure_gradient, rigid_motion,
    viscosity,
};
use crate::timers::StageTimers;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

/// The stages of one step, in the order they run.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MpsStep {
    /// 1. Binning into the cell grid.
    NeighbourSearch,
    /// 2. Body and viscous forces, move to `r*`.
    Prediction,
    /// 3. `n*` (Eq. 3).
    NumberDensity,
    /// 4. Free-surface flag (Eq. 8).
    FreeSurface,
    /// 5. Pressure (Eq. 7).
    EquationOfState,
    /// 6. Pressure gradient (Eq. 4).
    PressureGradient,
    /// 7. Pressure correction, write-back.
    Correction,
    /// 8. Prescribed motion of rigid bodies.
    RigidMotion,
    /// 9. Clock, time step, guards.
    Diagnostics,
    /// 10. Probes.
    Output,
}

impl MpsStep {
    /// All stages in order.
    pub const ALL: [MpsStep; 10] = [
        MpsStep::NeighbourSearch,
        MpsStep::Prediction,
        MpsStep::NumberDensity,
        MpsStep::FreeSurface,
        MpsStep::EquationOfState,
        MpsStep::PressureGradient,
        MpsStep::Correction,
        MpsStep::RigidMotion,
        MpsStep::Diagnostics,
        MpsStep::Output,
    ];

    /// snake_case name used in reports and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            MpsStep::NeighbourSearch => "neighbour_search",
            MpsStep::Prediction => "prediction",
            MpsStep::NumberDensity => "number_density",
            MpsStep::FreeSurface => "free_surface",
            MpsStep::EquationOfState => "equation_of_state",
            MpsStep::PressureGradient => "pressure_gradient",
            MpsStep::Correction => "correction",
            MpsStep::RigidMotion => "rigid_motion",
            MpsStep::Diagnostics => "diagnostics",
            MpsStep::Output => "output",
        }
    }
}

/// Label of the step schedule.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct MpsStepSchedule;

/// Label of the schedule that evaluates the initial state (no motion).
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct MpsInitialSchedule;

/// What a scene needs scheduled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Features {
    /// Viscosity is non-zero.
    pub viscosity: bool,
    /// The scene asks for the collision model.
    pub collision: bool,
    /// The scene has more than one resolution level.
    pub multi_resolution: bool,
    /// Multi-resolution pair forces are balanced between scales.
    pub balanced_interface_forces: bool,
    /// Multi-resolution scene whose coarse levels correct their pressure gradient.
    pub coarse_gradient_correction: bool,
    /// Multi-resolution scene whose coarse levels evaluate every `r`-th step
    /// (`TimeStepping::PerLevel`).
    pub per_level_time_steps: bool,
    /// The scene has a rigid body that moves.
    pub moving_bodies: bool,
    /// The scene has a free-surface profile probe.
    pub profiles: bool,
}

fn chained_stages(schedule: &mut Schedule) {
    // The stages run in the order of `MpsStep::ALL`.
    for pair in MpsStep::ALL.windows(2) {
        schedule.configure_sets(pair[0].before(pair[1]));
    }
    // Timing: one mark before the first stage and one lap after each stage.
    schedule.add_systems((|mut t: ResMut<StageTimers>| t.start()).before(MpsStep::NeighbourSearch));
    for (k, stage) in MpsStep::ALL.iter().enumerate() {
        let lap = move |mut t: ResMut<StageTimers>| t.lap(k);
        match MpsStep::ALL.get(k + 1) {
            Some(next) => schedule.add_systems(lap.after(*stage).before(*next)),
            None => schedule.add_systems(lap.after(*stage)),
        };
    }
}

/// Build settings that refuse a schedule with ambiguous system order.
fn strict() -> bevy_ecs::schedule::ScheduleBuildSettings {
    bevy_ecs::schedule::ScheduleBuildSettings { ambiguity_detection: bevy_ecs::schedule::LogLevel::Error, ..Default::default() }
}

/// The step schedule for a scene with `features`: only the systems it needs. Built with
/// ambiguity detection at error level: two systems that share data with no order between them
/// (a system added to a stage that races another, say) make the build fail, at
/// [`crate::Simulation::new`] or at the first step after a system is added.
pub fn step_schedule(features: Features) -> Schedule {
    let mut s = Schedule::new(MpsStepSchedule);
    s.set_build_settings(strict());
    chained_stages(&mut s);
    s.add_systems(bin_particles.in_set(MpsStep::NeighbourSearch));
    if features.viscosity {
        s.add_systems(viscosity::viscosity_eq5.in_set(MpsStep::Prediction).before(gravity::predict_with_gravity));
    }
    s.add_systems((gravity::predict_with_gravity, guard_skin).chain().in_set(MpsStep::Prediction));
    if features.multi_resolution {
        s.add_systems(multi_resolution::number_density_mr.in_set(MpsStep::NumberDensity));
        if features.per_level_time_steps {
            // Before the balancing of interface forces: they touch different fields (the restore
            // the held slots' n, P, flag, gradient and correction; the balancing the pair
            // factors), but a schedule with no order between two systems that share data is
            // refused (tests below).
            s.add_systems(
                per_level::restore_held_terms
                    .in_set(MpsStep::NumberDensity)
                    .after(multi_resolution::number_density_mr)
                    .before(multi_resolution::symmetrize_pair_forces),
            );
        }
        if features.balanced_interface_forces {
            s.add_systems(multi_resolution::symmetrize_pair_forces.in_set(MpsStep::NumberDensity).after(multi_resolution::number_density_mr));
        }
    } else {
        s.add_systems(number_density::number_density_eq3.in_set(MpsStep::NumberDensity));
    }
    s.add_systems(free_surface::free_surface_eq8.in_set(MpsStep::FreeSurface));
    s.add_systems(equation_of_state::equation_of_state_eq7.in_set(MpsStep::EquationOfState));
    if features.multi_resolution {
        if features.coarse_gradient_correction {
            s.add_systems(
                multi_resolution::gradient_correction_matrix.in_set(MpsStep::PressureGradient).before(multi_resolution::pressure_gradient_mr),
            );
        }
        s.add_systems(multi_resolution::pressure_gradient_mr.in_set(MpsStep::PressureGradient));
    } else {
        s.add_systems(pressure_gradient::pressure_gradient_eq4.in_set(MpsStep::PressureGradient));
    }
    s.add_systems(correction::pressure_correction.in_set(MpsStep::Correction));
    if features.collision {
        s.add_systems(collision::collision_model.in_set(MpsStep::Correction).after(correction::pressure_correction).before(correction::write_back));
    }
    s.add_systems(correction::write_back.in_set(MpsStep::Correction).after(correction::pressure_correction));
    if features.per_level_time_steps {
        s.add_systems(per_level::store_held_terms.in_set(MpsStep::Correction).after(correction::write_back));
    }
    if features.moving_bodies {
        s.add_systems(rigid_motion::prescribed_motion.in_set(MpsStep::RigidMotion));
    }
    s.add_systems((advance_clock, check_health).chain().in_set(MpsStep::Diagnostics));
    s.add_systems(sample_probes.run_if(probes_due).in_set(MpsStep::Output));
    if features.profiles {
        // Both write the probes' buffers (different ones): an order, so that the schedule has
        // no ambiguity.
        s.add_systems(sample_profiles.in_set(MpsStep::Output).after(sample_probes));
    }
    s
}

/// Evaluates `n`, the free surface and `P` of the initial state without moving anything, and
/// takes the `t = 0` probe samples.
pub fn initial_schedule(features: Features) -> Schedule {
    let mut s = Schedule::new(MpsInitialSchedule);
    s.set_build_settings(strict());
    let mr = features.multi_resolution;
    s.add_systems(
        (
            bin_particles,
            number_density::number_density_eq3.run_if(move || !mr),
            multi_resolution::number_density_mr.run_if(move || mr),
            free_surface::free_surface_eq8,
            equation_of_state::equation_of_state_eq7,
            correction::write_back,
            sample_probes.run_if(probes_due),
            sample_profiles.run_if(move || features.profiles),
        )
            .chain(),
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every combination of the optional terms.
    fn all_features() -> impl Iterator<Item = Features> {
        (0..1u32 << 8).map(|m| {
            let on = |k: u32| m & (1 << k) != 0;
            Features {
                viscosity: on(0),
                collision: on(1),
                multi_resolution: on(2),
                balanced_interface_forces: on(3),
                coarse_gradient_correction: on(4),
                per_level_time_steps: on(5),
                moving_bodies: on(6),
                profiles: on(7),
            }
        })
    }

    #[test]
    fn schedules_have_no_ambiguous_system_order() {
        // Two systems that touch the same data with no order between them would run in either
        // order (and, on several threads, at once): bevy_ecs reports each such pair, here as an
        // error, for every combination of the optional terms.
        for features in all_features() {
            for mut schedule in [step_schedule(features), initial_schedule(features)] {
                assert_eq!(schedule.get_build_settings().ambiguity_detection, bevy_ecs::schedule::LogLevel::Error);
                let mut world = World::new();
                if let Err(e) = schedule.initialize(&mut world) {
                    panic!("{features:?}: {}", e.to_string(schedule.graph(), &world));
                }
            }
        }
    }
}
