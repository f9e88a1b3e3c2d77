//! Prediction, body force (paper sec. 2.3, step 1): `u* = u^n + dt g`, `r* = r^n + dt u*`
//! (with the scene's optional gravity ramp, [`crate::params::MpsParams::gravity_at`]).
//!
//! Runs after any other prediction force (e.g. [`super::viscosity`]) has added its `dt a` to
//! the velocity, and is the one that moves the fluid to the predicted positions `r*`.

use crate::components::Role;
use crate::neighbours::ParticleTable;
use crate::params::{MpsParams, SimClock};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Adds gravity and moves fluid particles to their predicted positions.
pub fn predict_with_gravity(params: Res<MpsParams>, clock: Res<SimClock>, mut table: ResMut<ParticleTable>) {
    let dt = clock.dt;
    let dv = params.gravity_at(clock.time) * dt;
    let t = &mut *table;
    t.pos.par_iter_mut().zip(t.vel.par_iter_mut()).zip(t.role.par_iter()).for_each(|((x, u), role)| {
        if *role == Role::Fluid {
            *u += dv;
            *x += *u * dt;
        }
    });
}
