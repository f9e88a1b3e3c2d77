//! Inelastic particle collisions (Koshizuka et al. 1998), the guard against particles passing
//! through each other or through a wall that explicit MPS codes use. For a fluid particle `i`
//! closer than `d_c` to a neighbour `j` and approaching it (`(u_i - u_j) . r_ij > 0`, with
//! `r_ij = r_j - r_i`), the normal relative velocity is taken off `i` and given back times the
//! restitution `e`: `u_i -= (1 + e) m_j/(m_i + m_j) ((u_i - u_j) . n) n`, `n = r_ij/|r_ij|`,
//! where `m_j/(m_i + m_j)` is 1/2 for a fluid neighbour of the same size (masses go as the
//! spacing squared between resolution levels) and 1 for a wall or ghost (immovable). Between
//! resolution levels the collision distance is `(s_i + s_j)/2 - (1 - distance_ratio) s_f`
//! (`s_f` the finer spacing): the host distance at which the pair's fictitious particles come
//! within `distance_ratio s_f` of each other along an axis; `distance_ratio l0` on one level.
//! All changes are computed from the velocities before collisions (so the result does not
//! depend on the order particles are visited) and the position moves with the change,
//! `r += dt du`, as the pressure correction moves it. Scheduled only when a scene asks for it.

use crate::components::Role;
use crate::neighbours::{BLOCK, PairList, ParticleTable};
use crate::params::{MpsParams, SimClock};
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// The step's velocity changes, one list per block of the pair list: the slots that collide,
/// each with its change (most slots change nothing), reused between steps.
#[derive(Resource, Default)]
pub struct CollisionScratch(Vec<Vec<(u32, DVec2)>>);

/// Applies the collision model to fluid particles.
pub fn collision_model(
    params: Res<MpsParams>,
    clock: Res<SimClock>,
    pairs: Res<PairList>,
    mut scratch: ResMut<CollisionScratch>,
    mut table: ResMut<ParticleTable>,
) {
    let Some(c) = params.collision else { return };
    let p = *params;
    let t = &mut *table;
    let changes = &mut scratch.0;
    let drift = drift(t);
    let least = (p.levels == 1).then(|| least_weight(&p, c.distance_ratio, drift));
    let nearest = (p.levels > 1).then(|| nearest_bound(&p, c.distance_ratio, drift));
    velocity_changes(&p, c, &pairs, t, least, nearest, changes);
    // Only the slots that collide, a few in a thousand: in one loop here rather than a
    // parallel pass over every slot adding zeros.
    let dt = clock.dt;
    for &(i, d) in changes.iter().flatten() {
        let i = i as usize;
        t.vel[i] += d;
        t.pos[i] += d * dt;
    }
}

/// How far any slot can have moved since the pair list took its distances, m: the
/// prediction's move since binning ([`ParticleTable::predicted_move_m`]) plus the move since
/// binning measured now (the triangle inequality bounds the move since the prediction by
/// their sum).
fn drift(t: &ParticleTable) -> f64 {
    let since_binning = crate::neighbours::largest_move_squared(&t.pos, &t.binned_at);
    t.predicted_move_m + since_binning.sqrt()
}

/// The smallest weight a pair of a one-level scene can have had in the step's pair list and
/// still be closer than the collision distance `distance_ratio l0` now: every slot moved at
/// most `drift` since the pair list took its distances, so such a pair was closer than
/// `distance_ratio l0 + 2 drift` then.
fn least_weight(p: &MpsParams, distance_ratio: f64, drift: f64) -> f64 {
    // Widened by a part in 1e9 against the round-off of distances and weights.
    let reach = (distance_ratio * p.l0 + 2.0 * drift) * (1.0 + 1e-9);
    crate::kernel::weight(reach, p.re)
}

/// Between levels: the `(r / d_c)^2` of a pair's hosts when the pair list was made
/// ([`crate::neighbours::PairBlock::near_min`]) above which they cannot be within their
/// collision distance `d_c` now: `r - 2 drift >= d_c` for every pair if `r / d_c >= 1 + 2 drift
/// / d_c,min`, the smallest collision distance between any two levels (widened by a part in
/// 1e9 against round-off).
fn nearest_bound(p: &MpsParams, distance_ratio: f64, drift: f64) -> f64 {
    let spacings: Vec<f64> = (0..p.levels as u8).map(|l| p.spacing(l)).collect();
    let dc_min =
        spacings.iter().flat_map(|&si| spacings.iter().map(move |&sj| collision_distance(si, sj, distance_ratio))).fold(f64::INFINITY, f64::min);
    let ratio = (1.0 + 2.0 * drift / dc_min) * (1.0 + 1e-9);
    ratio * ratio
}

/// Host distance below which the fictitious particles of hosts of spacings `si` and `sj` come
/// within `distance_ratio` of the finer spacing of each other along an axis; for one level it
/// is `distance_ratio * l0`.
#[inline]
pub(crate) fn collision_distance(si: f64, sj: f64, distance_ratio: f64) -> f64 {
    0.5 * (si + sj) - (1.0 - distance_ratio) * si.min(sj)
}

/// Each fluid slot's velocity change by the collisions, from the velocities before any, into
/// `changes`: one list per block of `pairs`, the slots of the block whose change is not zero,
/// in slot order, with the change. With `least` (one level, [`least_weight`]) the pairs of a
/// smaller weight are left out on the weight alone, read in order without looking their
/// particles up (most pairs), and a slot whose heaviest pair
/// ([`crate::neighbours::PairBlock::w_max`]) is lighter is skipped without reading its pairs
/// (most slots); the rest take the same test in the same order, so the result is bitwise the
/// one without it.
/// Between levels the weights are sums over fictitious particles; with `nearest`
/// ([`nearest_bound`]) a slot none of whose pairs was nearer than that when the pair list was
/// made ([`crate::neighbours::PairBlock::near_min`]) is skipped (most slots), and the rest
/// test every pair, again bitwise as without it.
fn velocity_changes(
    p: &MpsParams,
    c: crate::scene::Collision,
    pairs: &PairList,
    t: &ParticleTable,
    least: Option<f64>,
    nearest: Option<f64>,
    changes: &mut Vec<Vec<(u32, DVec2)>>,
) {
    changes.resize_with(pairs.blocks.len(), Vec::new);
    let (pos, vel, role, level) = (&t.pos, &t.vel, &t.role, &t.level);
    changes.par_iter_mut().zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        out.clear();
        let len = BLOCK.min(t.len() - blk.first);
        // Whether slot `k`'s heaviest pair is too light (one level), or its nearest pair too far
        // (between levels), for it to collide: then nothing to test.
        let light = |k: usize| least.is_some_and(|least| blk.w_max.get(k).is_some_and(|w| *w < least));
        let far = |k: usize| nearest.is_some_and(|bound| blk.near_min.get(k).is_some_and(|q| *q > bound));
        // Most blocks have no slot that can collide: each passed over after one test of its
        // heaviest (nearest) pairs, a loop without branches that the compiler runs several
        // slots at a time (the slot by slot tests, with the role's first, took 17-30 us a step
        // of the paper dam break on two threads, its walls and fluid alternating along the
        // cell order against the branch predictor; issue 17). The same slots are passed over.
        if let Some(least) = least
            && let Some(w_max) = blk.w_max.get(..len)
            && w_max.iter().fold(true, |all, w| all & (*w < least))
        {
            return;
        }
        if let Some(bound) = nearest
            && let Some(near) = blk.near_min.get(..len)
            && near.iter().fold(true, |all, q| all & (*q > bound))
        {
            return;
        }
        for k in 0..len {
            let i = blk.first + k;
            if light(k) || far(k) || role[i] != Role::Fluid {
                continue;
            }
            let si = p.spacing(level[i]);
            let (js, ws) = blk.of(k);
            let mut d = DVec2::ZERO;
            for (&j, &w) in js.iter().zip(ws) {
                if least.is_some_and(|least| w < least) {
                    continue;
                }
                let j = j as usize;
                let r = pos[j] - pos[i];
                let r2 = r.length_squared();
                let sj = p.spacing(level[j]);
                // Hosts closer than this bring their fictitious particles closer than
                // `distance_ratio` of the finer spacing (along an axis); for one level it is
                // `distance_ratio * l0`. Masses go as spacing^2.
                let dc = collision_distance(si, sj, c.distance_ratio);
                let dc2 = dc * dc;
                if r2 < dc2 && r2 > 0.0 {
                    let approach = (vel[i] - vel[j]).dot(r);
                    if approach > 0.0 {
                        let share = if role[j] == Role::Fluid { sj * sj / (si * si + sj * sj) } else { 1.0 };
                        d -= r * ((1.0 + c.restitution) * share * approach / r2);
                    }
                }
            }
            if d != DVec2::ZERO {
                out.push((i as u32, d));
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::scene::{Scene, tests_support::SMALL};

    /// `text` with the collision model on.
    fn with_collisions(text: &str) -> String {
        text.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, collision: Some((distance_ratio: 0.5, restitution: 0.2)),")
    }

    /// The parameters, collision model, pair list and table of the scene `text` after five
    /// steps, taken out of the world.
    fn after_five_steps(text: &str) -> (MpsParams, crate::scene::Collision, PairList, ParticleTable) {
        let mut sim = Simulation::new(&Scene::from_ron(text).unwrap(), 1).unwrap();
        for _ in 0..5 {
            sim.step().unwrap();
        }
        let p = sim.params();
        let w = sim.world_mut();
        let pairs = std::mem::take(&mut *w.resource_mut::<PairList>());
        let t = std::mem::take(&mut *w.resource_mut::<ParticleTable>());
        (p, p.collision.unwrap(), pairs, t)
    }

    /// The bits of every velocity change with its slot, to compare two results exactly.
    fn bits(changes: &[Vec<(u32, DVec2)>]) -> Vec<(u32, [u64; 2])> {
        changes.iter().flatten().map(|(i, d)| (*i, d.to_array().map(f64::to_bits))).collect()
    }

    /// Slot `i`'s velocity change (zero if it has none).
    fn change_of(changes: &[Vec<(u32, DVec2)>], i: usize) -> DVec2 {
        changes.iter().flatten().find(|(s, _)| *s as usize == i).map_or(DVec2::ZERO, |(_, d)| *d)
    }

    /// The system applies each listed change to its slot's velocity, and `dt` times it to its
    /// position, and leaves every other slot as it was (bit for bit).
    #[test]
    fn the_changes_go_to_their_slots_and_no_other() {
        use bevy_ecs::system::RunSystemOnce;
        let mut sim = Simulation::new(&Scene::from_ron(&with_collisions(SMALL)).unwrap(), 1).unwrap();
        for _ in 0..5 {
            sim.step().unwrap();
        }
        let (p, dt) = (sim.params(), sim.dt());
        let w = sim.world_mut();
        // A fluid slot brought to 0.3 l0 of a fluid neighbour and coming at it, so that it collides.
        let before = {
            let pairs = w.resource::<PairList>();
            let (i, j) = {
                let t = w.resource::<ParticleTable>();
                (0..t.len())
                    .filter(|&i| t.role[i] == Role::Fluid)
                    .find_map(|i| pairs.of(i).0.iter().find(|j| t.role[**j as usize] == Role::Fluid).map(|j| (i, *j as usize)))
                    .unwrap()
            };
            let mut t = std::mem::take(&mut *w.resource_mut::<ParticleTable>());
            let away = (t.pos[i] - t.pos[j]).normalize();
            t.pos[i] = t.pos[j] + away * 0.3 * p.l0;
            t.vel[i] = t.vel[j] - away;
            let before = (t.pos.clone(), t.vel.clone());
            *w.resource_mut::<ParticleTable>() = t;
            before
        };
        let expected = {
            let (pairs, t) = (w.resource::<PairList>(), w.resource::<ParticleTable>());
            let c = p.collision.unwrap();
            let mut changes = Vec::new();
            velocity_changes(&p, c, pairs, t, Some(least_weight(&p, c.distance_ratio, drift(t))), None, &mut changes);
            changes
        };
        assert!(expected.iter().flatten().next().is_some(), "a slot collides");
        w.run_system_once(collision_model).unwrap();
        let t = w.resource::<ParticleTable>();
        for s in 0..t.len() {
            let d = change_of(&expected, s);
            let (x, u) = if d == DVec2::ZERO { (before.0[s], before.1[s]) } else { (before.0[s] + d * dt, before.1[s] + d) };
            assert_eq!(t.vel[s].to_array().map(f64::to_bits), u.to_array().map(f64::to_bits), "slot {s}");
            assert_eq!(t.pos[s].to_array().map(f64::to_bits), x.to_array().map(f64::to_bits), "slot {s}");
        }
    }

    #[test]
    fn the_weight_prefilter_changes_nothing_even_for_a_particle_moved_since_the_pair_list() {
        let (p, c, pairs, mut t) = after_five_steps(&with_collisions(SMALL));
        let (mut all, mut filtered) = (Vec::new(), Vec::new());
        // As the step left it: the filter leaves most pairs out, and the same changes come out.
        let least = least_weight(&p, c.distance_ratio, drift(&t));
        let total: usize = pairs.blocks.iter().map(|b| b.w.len()).sum();
        // The slots' heaviest pairs, which let the filter skip a slot whole, are their pairs'.
        for (i, _) in t.role.iter().enumerate().filter(|(_, r)| !r.is_ghost()) {
            let b = &pairs.blocks[i / BLOCK];
            assert_eq!(b.w_max[i % BLOCK], pairs.of(i).1.iter().fold(0.0, |a: f64, w| a.max(*w)), "slot {i}");
        }
        let skipped = (0..t.len()).filter(|&i| t.role[i] == Role::Fluid && pairs.blocks[i / BLOCK].w_max[i % BLOCK] < least).count();
        assert!(skipped > t.role.iter().filter(|r| **r == Role::Fluid).count() / 2, "{skipped} fluid slots skipped whole");
        let kept = pairs.blocks.iter().flat_map(|b| b.w.iter()).filter(|w| **w >= least).count();
        assert!(kept < total / 4, "{kept} of {total} pairs kept");
        velocity_changes(&p, c, &pairs, &t, None, None, &mut all);
        velocity_changes(&p, c, &pairs, &t, Some(least), None, &mut filtered);
        assert_eq!(bits(&all), bits(&filtered));
        // A fluid slot and a fluid neighbour about one spacing away in the pair list (a weight
        // far below the collision distance's): the slot is moved to 0.3 l0 from it, coming at
        // it, as if something had moved it after the pair list was built.
        let (i, j, wij) = (0..t.len())
            .filter(|&i| t.role[i] == Role::Fluid)
            .find_map(|i| {
                let (js, ws) = pairs.of(i);
                js.iter()
                    .zip(ws)
                    .find(|(j, _)| t.role[**j as usize] == Role::Fluid && (t.pos[**j as usize] - t.pos[i]).length() > 0.9 * p.l0)
                    .map(|(j, w)| (i, *j as usize, *w))
            })
            .unwrap();
        assert!(wij < crate::kernel::weight(c.distance_ratio * p.l0, p.re));
        let away = (t.pos[i] - t.pos[j]).normalize();
        t.pos[i] = t.pos[j] + away * 0.3 * p.l0;
        t.vel[i] = t.vel[j] - away;
        velocity_changes(&p, c, &pairs, &t, None, None, &mut all);
        let least = least_weight(&p, c.distance_ratio, drift(&t));
        assert!(wij >= least, "the moved slot's pair is kept");
        velocity_changes(&p, c, &pairs, &t, Some(least), None, &mut filtered);
        assert!(change_of(&all, i).length() > 0.0, "the moved slot collides");
        assert_eq!(bits(&all), bits(&filtered));
    }

    /// The weight prefilter passes over whole blocks whose slots' heaviest pairs are all below
    /// the bound and tests the others, with the same changes as no filter: SMALL's block at a
    /// tenth of its spacing (47 blocks of the pair list) after five steps, one particle put at
    /// 0.4 l0 from a neighbour (binned there, its pair list made again) and sent at it.
    #[test]
    fn blocks_passed_over_whole_change_nothing() {
        use bevy_ecs::system::RunSystemOnce;
        let text = with_collisions(SMALL).replace("spacing_m: 0.01,", "spacing_m: 0.001,");
        let mut sim = Simulation::new(&Scene::from_ron(&text).unwrap(), 2).unwrap();
        for _ in 0..5 {
            sim.step().unwrap();
        }
        let p = sim.params();
        let c = p.collision.unwrap();
        let w = sim.world_mut();
        let (i, j) = {
            let (pairs, mut t) = (std::mem::take(&mut *w.resource_mut::<PairList>()), w.resource_mut::<ParticleTable>());
            let i = (0..t.len()).find(|&i| t.role[i] == Role::Fluid && t.pos[i].y > 0.05).unwrap();
            let j = pairs.of(i).0.iter().map(|&j| j as usize).find(|&j| t.role[j] == Role::Fluid).unwrap();
            let x = t.pos[j] + (t.pos[i] - t.pos[j]).normalize() * 0.4 * p.l0;
            (t.pos[i], t.binned_at[i]) = (x, x);
            (i, j)
        };
        w.run_system_once(crate::systems::number_density::number_density_eq3).unwrap();
        let pairs = std::mem::take(&mut *w.resource_mut::<PairList>());
        let mut t = std::mem::take(&mut *w.resource_mut::<ParticleTable>());
        t.vel[i] = t.vel[j] + (t.pos[j] - t.pos[i]).normalize();
        let least = least_weight(&p, c.distance_ratio, drift(&t));
        let (mut all, mut filtered) = (Vec::new(), Vec::new());
        velocity_changes(&p, c, &pairs, &t, None, None, &mut all);
        velocity_changes(&p, c, &pairs, &t, Some(least), None, &mut filtered);
        assert!(change_of(&all, i).length() > 0.0, "the sent particle collides");
        assert_eq!(bits(&all), bits(&filtered));
        let whole = |b: &crate::neighbours::PairBlock| b.w_max.iter().all(|w| *w < least);
        assert!(!whole(&pairs.blocks[i / BLOCK]), "its block is tested");
        let passed = pairs.blocks.iter().filter(|b| whole(b)).count();
        assert!(passed > pairs.blocks.len() / 2, "{passed} of {} blocks passed over", pairs.blocks.len());
    }

    #[test]
    fn the_distance_prefilter_between_levels_changes_nothing_even_for_a_particle_moved_since_the_pair_list() {
        // SMALL's block with its right part (x > 6 cm) at twice the spacing.
        let text = with_collisions(SMALL).replace(
            "fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1))]",
            "levels: [(spacing_ratio: 2)], fluid: [(min_m: (0.0, 0.0), max_m: (0.06, 0.1)), (min_m: (0.06, 0.0), max_m: (0.1, 0.1), level: 1)]",
        );
        let (p, c, pairs, mut t) = after_five_steps(&text);
        assert_eq!(p.levels, 2);
        let (mut all, mut filtered) = (Vec::new(), Vec::new());
        // As the step left it: most fluid slots are skipped whole, and the same changes come out.
        let bound = nearest_bound(&p, c.distance_ratio, drift(&t));
        let fluid: Vec<usize> = (0..t.len()).filter(|&i| t.role[i] == Role::Fluid).collect();
        let near = |i: usize| pairs.blocks[i / BLOCK].near_min[i % BLOCK];
        let skipped = fluid.iter().filter(|&&i| near(i) > bound).count();
        assert!(skipped > fluid.len() / 2, "{skipped} of {} fluid slots skipped whole", fluid.len());
        // Each slot's figure is its nearest pair's (host distances at the positions of the
        // number density, which the slots have left by the correction's move only).
        for &i in &fluid {
            let (js, _) = pairs.of(i);
            let si = p.spacing(t.level[i]);
            let want = js.iter().map(|&j| {
                let j = j as usize;
                let dc = collision_distance(si, p.spacing(t.level[j]), c.distance_ratio);
                (t.pos[j] - t.pos[i]).length_squared() / (dc * dc)
            });
            let want = want.fold(f64::INFINITY, f64::min);
            assert!((near(i) - want).abs() <= 0.05 * want, "slot {i}: {} against {want}", near(i));
        }
        velocity_changes(&p, c, &pairs, &t, None, None, &mut all);
        velocity_changes(&p, c, &pairs, &t, None, Some(bound), &mut filtered);
        assert_eq!(bits(&all), bits(&filtered));
        // A coarse fluid slot and a fine fluid neighbour in its pair list: the slot is moved
        // to a third of the fine spacing from it, coming at it, as if something had moved it
        // after the pair list was built.
        let (i, j) = fluid
            .iter()
            .filter(|&&i| t.level[i] == 1)
            .find_map(|&i| pairs.of(i).0.iter().find(|j| t.role[**j as usize] == Role::Fluid && t.level[**j as usize] == 0).map(|j| (i, *j as usize)))
            .expect("a coarse slot with a fine neighbour");
        let away = (t.pos[i] - t.pos[j]).normalize();
        t.pos[i] = t.pos[j] + away * 0.3 * p.l0;
        t.vel[i] = t.vel[j] - away;
        velocity_changes(&p, c, &pairs, &t, None, None, &mut all);
        let bound = nearest_bound(&p, c.distance_ratio, drift(&t));
        assert!(near(i) <= bound, "the moved slot is not skipped");
        velocity_changes(&p, c, &pairs, &t, None, Some(bound), &mut filtered);
        assert!(change_of(&all, i).length() > 0.0, "the moved slot collides");
        assert_eq!(bits(&all), bits(&filtered));
    }
}
