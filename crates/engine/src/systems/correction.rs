//! Correction and integration (paper sec. 2.3, step 3): `u' = -dt/rho0 grad(P)`,
//! `u^{n+1} = u* + u'`, `r^{n+1} = r* + dt u'`; then the step's results go back to the
//! particles' components.

use crate::components::{FreeSurface, NumberDensity, Position, Pressure, Role, Velocity};
use crate::neighbours::ParticleTable;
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
/// free-surface flag), table by table of the ECS storage, each table's rows in parallel: the
/// `k`-th particle of the query is the one binned into slot `slot_of_query[k]` (the same
/// order [`crate::neighbours::bin_particles`] read them in).
pub fn write_back(
    table: Res<ParticleTable>,
    mut particles: Query<(Entity, &mut Position, &mut Velocity, &mut Pressure, &mut NumberDensity, &mut FreeSurface)>,
    mut ecs: ResMut<crate::timers::EcsCopyTimes>,
) {
    let start = std::time::Instant::now();
    let t = &*table;
    // What slot `s` gives its particle's components.
    let values = |s: usize| (t.pos[s], t.vel[s], t.p[s], t.n[s], t.free_surface[s]);
    let mut first = 0;
    let mut in_order = true;
    // Written past the change ticks: no system reads them (no `Changed` filter anywhere), and
    // setting five ticks per particle cost about as much as the copy itself.
    for (entities, mut x, mut u, mut p, mut n, mut fs) in particles.contiguous_iter_mut().expect("particle components are stored in tables") {
        let rows = entities.len();
        let Some(slots) = t.slot_of_query.get(first..first + rows) else {
            in_order = false;
            break;
        };
        first += rows;
        let columns = (
            entities.par_iter(),
            slots.par_iter(),
            x.bypass_change_detection().par_iter_mut(),
            u.bypass_change_detection().par_iter_mut(),
            p.bypass_change_detection().par_iter_mut(),
            n.bypass_change_detection().par_iter_mut(),
            fs.bypass_change_detection().par_iter_mut(),
        );
        // Each row is written only if it is the particle binned there (else the particle set
        // changed within the step). A fold, not `all`: `all` checks a shared flag per row.
        in_order &= columns
            .into_par_iter()
            .with_min_len(1024)
            .fold(
                || true,
                |ok, (e, &s, x, u, p, n, fs)| {
                    let s = s as usize;
                    if t.entity[s] != *e {
                        return false;
                    }
                    (x.0, u.0, p.0, n.0, fs.0) = values(s);
                    ok
                },
            )
            .reduce(|| true, |a, b| a && b);
        if !in_order {
            break;
        }
    }
    if !in_order || first != t.len() {
        // Only if something changed the particle set within the step: slower but correct.
        for s in 0..t.len() {
            if let Ok((_, mut x, mut u, mut p, mut n, mut fs)) = particles.get_mut(t.entity[s]) {
                (x.0, u.0, p.0, n.0, fs.0) = values(s);
            }
        }
    }
    ecs.copy_out_s += start.elapsed().as_secs_f64();
}
