//! Per-level time steps (`TimeStepping::PerLevel`, not in the paper; docs/method-choices.md,
//! "Multi-resolution speed"): a particle of a level whose spacing is `r` times the finest
//! evaluates its number density, pressure and pressure gradient on every `r`-th step only, and
//! applies the held gradient on the steps between (gravity and the move act every step). A
//! coarse particle that is split or blended, or that has a (non-ghost) neighbour evaluated at
//! another scale, evaluates every step, and so do walls and the water next to a coarse wall:
//! every pair between levels and every pair the balancing of interface forces touches is then
//! evaluated on both sides at the same step, and the held particles meet only unsplit
//! particles of their own scale.
//!
//! Which slots evaluate is decided by [`crate::systems::multi_resolution::number_density_mr`]
//! (`ParticleTable::active`); these two systems carry the held terms between steps in the
//! particles' [`HeldTerms`] components (the cell-sorted table is rebuilt every step), touching
//! only the coarse particles (the finest level always evaluates).
//!
//! The held form is not symplectic: over a cycle of `r` steps the held gradient moves a
//! particle by `dt^2 F r (r + 1) / 2` where one step of `r dt` would move it by `(r dt)^2 F`,
//! which adds energy every cycle (a third level, `r` = 4, blows up in the extended tank). The
//! impulse form (the cycle's gradient at its first step) was tried and is stable there, but
//! not on the landslide: docs/method-choices.md, "Why per-level time steps gain energy".

use crate::components::HeldTerms;
use crate::neighbours::{ParticleTable, walk_in_binning_order};
use bevy_ecs::prelude::*;
use glam::DMat2;

/// After the number density: gives every slot that holds its terms this step its last
/// number density, pressure, free-surface flag, pressure gradient and correction matrix.
/// Walks the query in the order [`crate::neighbours::bin_particles`] read it (as
/// [`crate::systems::correction::write_back`] does), so that no particle is looked up.
pub fn restore_held_terms(particles: Query<(Entity, &HeldTerms)>, mut table: ResMut<ParticleTable>) {
    let t = &mut *table;
    t.gradient_correction.resize(t.len(), DMat2::IDENTITY);
    let (slot_of_query, entity_of_query, entity) = (&t.slot_of_query, &t.entity_of_query, &t.entity);
    let (active, n_out, p_out, fs_out) = (&t.active, &mut t.n, &mut t.p, &mut t.free_surface);
    let (grad_out, corr_out) = (&mut t.grad_p, &mut t.gradient_correction);
    let mut restore = |s: usize, held: &HeldTerms| {
        if !active[s] {
            n_out[s] = held.n;
            p_out[s] = held.p;
            fs_out[s] = held.free_surface;
            grad_out[s] = held.grad_p;
            corr_out[s] = held.correction;
        }
    };
    if !walk_in_binning_order(slot_of_query, entity_of_query, particles.iter(), &mut restore) {
        // Only if something changed the particle set within the step: slower but correct (a
        // slot whose particle is gone keeps this step's values; nothing writes them back).
        for (s, e) in entity.iter().enumerate().filter(|(s, _)| !active[*s]) {
            if let Ok((_, held)) = particles.get(*e) {
                restore(s, held);
            }
        }
    }
}

/// End of stage 7: keeps the pressure gradient, correction matrix, number density, pressure and
/// free-surface flag of every coarse slot that evaluated this step, for the steps that hold
/// them. Walks the query in binning order, as the restore does.
pub fn store_held_terms(mut particles: Query<(Entity, &mut HeldTerms)>, table: Res<ParticleTable>) {
    let t = &*table;
    let store = |s: usize, mut held: Mut<HeldTerms>| {
        if t.level[s] > 0 && t.active[s] {
            held.grad_p = t.grad_p[s];
            held.correction = t.gradient_correction.get(s).copied().unwrap_or(DMat2::IDENTITY);
            (held.n, held.p, held.free_surface) = (t.n[s], t.p[s], t.free_surface[s]);
        }
    };
    if !walk_in_binning_order(&t.slot_of_query, &t.entity_of_query, particles.iter_mut(), store) {
        for (s, e) in t.entity.iter().enumerate().filter(|(s, _)| t.level[*s] > 0 && t.active[*s]) {
            if let Ok((_, held)) = particles.get_mut(*e) {
                store(s, held);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::components::ParticleBundle;
    use crate::scene::{Scene, tests_support::SMALL};
    use bevy_ecs::system::RunSystemOnce;
    use glam::DVec2;

    /// A held slot takes its own particle's number density, pressure, flag and held terms,
    /// whether the query walks the particles binned or one was spawned or despawned since (the
    /// look-up by slot, which passes over a slot whose particle is gone, as storing does): each
    /// particle's values are made distinct, so that a slot given another's shows.
    #[test]
    fn restore_gives_each_held_slot_its_own_particles_terms_whatever_changed_the_particle_set() {
        let text = SMALL.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, time_stepping: PerLevel,").replace(
            "fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1))]",
            "levels: [(spacing_ratio: 2)], fluid: [(min_m: (0.0, 0.0), max_m: (0.06, 0.1)), (min_m: (0.06, 0.0), max_m: (0.1, 0.1), level: 1)]",
        );
        for (spawn, despawn) in [(false, false), (true, false), (false, true)] {
            let mut sim = Simulation::new(&Scene::from_ron(&text).unwrap(), 1).unwrap();
            let w = sim.world_mut();
            w.run_system_once(crate::neighbours::bin_particles).unwrap();
            let mut q = w.query::<(Entity, &mut HeldTerms)>();
            for (k, (_, mut held)) in q.iter_mut(w).enumerate() {
                let v = k as f64;
                (held.n, held.p, held.free_surface, held.grad_p) = (v, 2.0 * v, k % 3 == 0, DVec2::new(3.0 * v, -v));
            }
            if spawn {
                // In the particles' table, after them: the query walks one item more than was binned.
                w.spawn((ParticleBundle::at_rest(DVec2::new(0.05, 0.05), crate::components::Role::Fluid), HeldTerms::default()));
            }
            let gone = despawn.then(|| {
                // A coarse particle despawned after the binning: its slot keeps its values, the
                // others are restored as before, and storing skips it.
                let t = w.resource::<ParticleTable>();
                let s = (0..t.len()).find(|&s| t.level[s] > 0 && t.role[s] == crate::components::Role::Fluid).unwrap();
                let e = t.entity[s];
                w.despawn(e);
                e
            });
            let len = w.resource::<ParticleTable>().len();
            w.resource_mut::<ParticleTable>().active = vec![false; len];
            w.run_system_once(restore_held_terms).unwrap();
            let t = w.resource::<ParticleTable>();
            for s in (0..t.len()).filter(|&s| Some(t.entity[s]) != gone) {
                let held = w.entity(t.entity[s]).get::<HeldTerms>().unwrap();
                assert_eq!(t.n[s], held.n, "slot {s}, spawn {spawn}, despawn {despawn}");
                assert_eq!(t.p[s], held.p);
                assert_eq!(t.free_surface[s], held.free_surface);
                assert_eq!(t.grad_p[s], held.grad_p);
            }
            // Storing: every coarse slot evaluated, with a gradient of its own (distinct from
            // the one restored), goes to its particle's held terms, the gone one passed over.
            {
                let mut t = w.resource_mut::<ParticleTable>();
                t.active = vec![true; len];
                for s in 0..len {
                    t.grad_p[s] = DVec2::new(-7.0 * s as f64, 0.5);
                    (t.n[s], t.p[s], t.free_surface[s]) = (-(s as f64), -2.0 * s as f64, s % 2 == 0);
                }
            }
            w.run_system_once(store_held_terms).unwrap();
            let t = w.resource::<ParticleTable>();
            for s in (0..t.len()).filter(|&s| t.level[s] > 0 && Some(t.entity[s]) != gone) {
                let held = w.entity(t.entity[s]).get::<HeldTerms>().unwrap();
                assert_eq!(held.grad_p, t.grad_p[s], "slot {s}, spawn {spawn}, despawn {despawn}");
                assert_eq!((held.n, held.p, held.free_surface), (t.n[s], t.p[s], t.free_surface[s]), "slot {s}");
            }
        }
    }
}
