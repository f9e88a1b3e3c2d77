//! Correction and integration (paper sec. 2.3, step 3): `u' = -dt/rho0 grad(P)`,
//! `u^{n+1} = u* + u'`, `r^{n+1} = r* + dt u'`; then the step's results go back to the
//! particles' components.

use crate::components::{FreeSurface, NumberDensity, Position, Pressure, Role, Velocity};
use crate::neighbours::{ParticleTable, walk_in_binning_order};
use crate::params::{MpsParams, SimClock};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Applies the pressure correction to fluid particles.
pub fn pressure_correction(params: Res<MpsParams>, clock: Res<SimClock>, mut table: ResMut<ParticleTable>) {
    let dt = clock.dt;
    let k = -dt / params.rho0;
    let t = &mut *table;
    t.pos.par_iter_mut().zip(t.vel.par_iter_mut()).zip(t.grad_p.par_iter()).zip(t.role.par_iter()).for_each(|(((x, u), g), role)| {
        if *role == Role::Fluid {
            let du = *g * k;
            *u += du;
            *x += du * dt;
        }
    });
}

/// Writes the table back into the components (positions, velocities, pressure, number density,
/// free-surface flag). Walks the query in the order [`crate::neighbours::bin_particles`] read it.
pub fn write_back(
    table: Res<ParticleTable>,
    mut particles: Query<(Entity, &mut Position, &mut Velocity, &mut Pressure, &mut NumberDensity, &mut FreeSurface)>,
    mut ecs: ResMut<crate::timers::EcsCopyTimes>,
) {
    let start = std::time::Instant::now();
    type Row<'a> = (Mut<'a, Position>, Mut<'a, Velocity>, Mut<'a, Pressure>, Mut<'a, NumberDensity>, Mut<'a, FreeSurface>);
    // Written past the change ticks: no system reads them (no `Changed` filter anywhere), and
    // setting five ticks per particle cost about as much as the copy itself.
    let copy = |s: usize, (mut x, mut u, mut p, mut n, mut fs): Row| {
        x.bypass_change_detection().0 = table.pos[s];
        u.bypass_change_detection().0 = table.vel[s];
        p.bypass_change_detection().0 = table.p[s];
        n.bypass_change_detection().0 = table.n[s];
        fs.bypass_change_detection().0 = table.free_surface[s];
    };
    let rows = particles.iter_mut().map(|(e, x, u, p, n, fs)| (e, (x, u, p, n, fs)));
    if !walk_in_binning_order(&table.slot_of_query, &table.entity, rows, copy) {
        // Only if something changed the particle set within the step: slower but correct.
        for s in 0..table.len() {
            if let Ok((_, x, u, p, n, fs)) = particles.get_mut(table.entity[s]) {
                copy(s, (x, u, p, n, fs));
            }
        }
    }
    ecs.copy_out_s += start.elapsed().as_secs_f64();
}
