//! Correction and integration (paper sec. 2.3, step 3): `u' = -dt/rho0 grad(P)`,
//! `u^{n+1} = u* + u'`, `r^{n+1} = r* + dt u'`; then the positions and velocities go back to
//! the particles' components.

use crate::components::{Position, Role, Velocity};
use crate::neighbours::{PASS_RUN, ParticleTable};
use crate::params::{MpsParams, SimClock};
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Applies the pressure correction to fluid particles.
pub fn pressure_correction(params: Res<MpsParams>, clock: Res<SimClock>, mut table: ResMut<ParticleTable>) {
    let dt = clock.dt;
    let k = -dt / params.rho0;
    let t = &mut *table;
    // In runs of `PASS_RUN` slots, each a plain loop, as the other walks over the table: the
    // four columns zipped slot by slot in rayon's own splitting took 26 us a step of the paper
    // dam break on two threads against 16-17 us so (an instrumented run to 0.1 s; issue 17).
    let (pos, vel) = (t.pos.par_chunks_mut(PASS_RUN), t.vel.par_chunks_mut(PASS_RUN));
    let runs = pos.zip(vel).zip(t.grad_p.par_chunks(PASS_RUN).zip(t.role.par_chunks(PASS_RUN)));
    runs.for_each(|((xs, us), (gs, roles))| {
        for (((x, u), g), role) in xs.iter_mut().zip(us.iter_mut()).zip(gs).zip(roles) {
            if *role == Role::Fluid {
                let du = *g * k;
                *u += du;
                *x += du * dt;
            }
        }
    });
}

/// Writes the table's positions and velocities back into the components, the state the next
/// step starts from (the step's number density, pressure and free-surface flag stay in the
/// table: [`crate::Simulation::particle_rows`]), table by table of the ECS storage: the `k`-th
/// particle of the query is the one binned into slot `slot_of_query[k]` (the same order
/// [`crate::neighbours::bin_particles`] read them in). Each table of the storage is split
/// between the threads in runs of rows; each run first checks that its particles are the ones
/// binned there (its entities against `entity_of_query`), then gathers one column at a time: a
/// row's values gathered together queued their scattered loads behind each other (the paper
/// dam break, one thread, five columns: 153-165 us a step that way, 80-92 us so).
pub fn write_back(
    table: Res<ParticleTable>,
    mut particles: Query<(Entity, &mut Position, &mut Velocity)>,
    mut ecs: ResMut<crate::timers::EcsCopyTimes>,
) {
    let start = std::time::Instant::now();
    let t = &*table;
    let mut first = 0;
    let mut in_order = true;
    // A run of rows per task: the whole table split between the threads, not below `PASS_RUN`
    // rows (the dam break's 14,738 in two on two threads).
    let run = |rows: usize| rows.div_ceil(rayon::current_num_threads()).max(PASS_RUN);
    // Written past the change ticks: no system reads them (no `Changed` filter anywhere), and
    // setting the ticks per particle cost about as much as the copy itself.
    for (entities, mut x, mut u) in particles.contiguous_iter_mut().expect("particle components are stored in tables") {
        let rows = first..first + entities.len();
        // The same query rows at the binning: their slots and their entities.
        let (Some(slots), Some(binned)) = (t.slot_of_query.get(rows.clone()), t.entity_of_query.get(rows.clone())) else {
            in_order = false;
            break;
        };
        first = rows.end;
        let r = run(entities.len());
        let columns = (
            (entities.par_chunks(r), binned.par_chunks(r)),
            slots.par_chunks(r),
            x.bypass_change_detection().par_chunks_mut(r),
            u.bypass_change_detection().par_chunks_mut(r),
        );
        // Each task first checks that its rows' particles are the ones binned there (else the
        // particle set changed within the step and its rows are left to the slow path below),
        // so the check of every entity is split between the threads like the copy (it was a
        // serial comparison of the whole column before the gathers). Rows of a task that
        // passed are its binned particles', which the slow path would write the same.
        in_order = columns
            .into_par_iter()
            .map(|((es, binned), s, x, u)| {
                if es != binned {
                    return false;
                }
                gather(x, s, &t.pos, |x, v| x.0 = v);
                gather(u, s, &t.vel, |u, v| u.0 = v);
                true
            })
            .reduce(|| true, |a, b| a & b);
        if !in_order {
            break;
        }
    }
    if !in_order || first != t.len() {
        // Only if something changed the particle set within the step: slower but correct.
        for s in 0..t.len() {
            if let Ok((_, mut x, mut u)) = particles.get_mut(t.entity[s]) {
                (x.0, u.0) = (t.pos[s], t.vel[s]);
            }
        }
    }
    ecs.copy_out_s += start.elapsed().as_secs_f64();
}

/// `set(to[k], from[slots[k]])` for every row `k`: one column gathered from the table.
fn gather<T, V: Copy>(to: &mut [T], slots: &[u32], from: &[V], set: impl Fn(&mut T, V)) {
    for (to, &s) in to.iter_mut().zip(slots) {
        set(to, from[s as usize]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::scene::{Scene, tests_support::SMALL};
    use bevy_ecs::system::RunSystemOnce;
    use glam::DVec2;

    /// Every particle gets its own slot's values, whether the query still walks the particles
    /// binned (the gathers) or the particle set changed since: one despawned (the query is
    /// shorter), or one despawned and another spawned in its table (as long as before, its
    /// rows in another order). Each slot's values are distinct, so that a row written from
    /// another slot shows. On a small scene (one task of rows) and on one of 11,818 particles
    /// on two threads (two tasks, each checking its own rows), the particle despawned early or
    /// late in the query (so that one task's rows still match and are gathered, the other's
    /// are left to the slow path).
    #[test]
    fn write_back_gives_each_particle_its_own_slot_whatever_changed_the_particle_set() {
        let large = SMALL.replace("spacing_m: 0.01,", "spacing_m: 0.001,");
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let cases = [(SMALL, false, false, 5), (SMALL, true, false, 5), (SMALL, true, true, 5)];
        let large_cases = [(false, false, 5), (true, false, 5), (true, true, 5), (true, false, 11_000), (true, true, 11_000)];
        for (text, despawn, respawn, at) in cases.into_iter().chain(large_cases.map(|(d, r, at)| (large.as_str(), d, r, at))) {
            let mut sim = Simulation::new(&Scene::from_ron(text).unwrap(), 2).unwrap();
            let w = sim.world_mut();
            w.run_system_once(crate::neighbours::bin_particles).unwrap();
            {
                let mut t = w.resource_mut::<ParticleTable>();
                for s in 0..t.len() {
                    let v = s as f64;
                    (t.pos[s], t.vel[s], t.p[s], t.n[s], t.free_surface[s]) =
                        (DVec2::new(v, -v), DVec2::new(2.0 * v, 1.0), 3.0 * v, 4.0 * v, s % 3 == 0);
                }
            }
            let (gone, new) = if despawn {
                let e = w.resource::<ParticleTable>().entity_of_query[at];
                let role = *w.get::<Role>(e).unwrap();
                w.despawn(e);
                let new = respawn.then(|| w.spawn(crate::components::ParticleBundle::at_rest(DVec2::new(-1.0, -1.0), role)).id());
                (Some(e), new)
            } else {
                (None, None)
            };
            let rows = w.query::<&Position>().iter(w).count();
            assert_eq!(rows, w.resource::<ParticleTable>().len() + respawn as usize - despawn as usize);
            if text != SMALL {
                assert_eq!(rows, 11_818 + respawn as usize - despawn as usize);
            }
            pool.install(|| w.run_system_once(write_back)).unwrap();
            let t = w.resource::<ParticleTable>();
            for s in 0..t.len() {
                let Ok(e) = w.get_entity(t.entity[s]) else {
                    assert_eq!(Some(t.entity[s]), gone);
                    continue;
                };
                let v = s as f64;
                assert_eq!(e.get::<Position>().unwrap().0, DVec2::new(v, -v), "slot {s}");
                assert_eq!(e.get::<Velocity>().unwrap().0, DVec2::new(2.0 * v, 1.0));
            }
            // The last step's pressure, number density and flag as a program reads them: each
            // particle's own slot's, whatever changed the particle set (a particle with no
            // slot reads zeros).
            let rows = sim.particle_rows();
            let w = sim.world_mut();
            let entities: Vec<Entity> = w.query::<(Entity, &Position)>().iter(w).map(|(e, _)| e).collect();
            let t = w.resource::<ParticleTable>();
            for (row, e) in rows.iter().zip(&entities) {
                match t.entity.iter().position(|x| x == e) {
                    Some(s) => {
                        let v = s as f64;
                        assert_eq!((row.pressure, row.number_density, row.free_surface), (3.0 * v, 4.0 * v, s % 3 == 0), "slot {s}");
                        assert_eq!(row.position, DVec2::new(v, -v));
                    }
                    None => assert_eq!((row.pressure, row.number_density, row.free_surface, Some(*e)), (0.0, 0.0, false, new)),
                }
            }
            // A particle spawned after the binning has no slot: it keeps what it was spawned with.
            if let Some(new) = new {
                assert_eq!(sim.world().get::<Position>(new).unwrap().0, DVec2::new(-1.0, -1.0));
            }
        }
    }
}
