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

/// Per-slot velocity change, reused between steps.
#[derive(Resource, Default)]
pub struct CollisionScratch(Vec<DVec2>);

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
    let du = &mut scratch.0;
    let least = (p.levels == 1).then(|| least_weight(&p, c.distance_ratio, t));
    velocity_changes(&p, c, &pairs, t, least, du);
    let dt = clock.dt;
    t.vel.par_iter_mut().zip(t.pos.par_iter_mut()).zip(du.par_iter()).for_each(|((u, x), d)| {
        *u += *d;
        *x += *d * dt;
    });
}

/// The smallest weight a pair of a one-level scene can have had in the step's pair list and
/// still be closer than the collision distance `distance_ratio l0` now. Every slot moved at
/// most `drift` since the pair list took its distances (the prediction's move since binning,
/// [`ParticleTable::predicted_move_m`], plus what moved it after, measured here), so such a
/// pair was closer than `distance_ratio l0 + 2 drift` then.
fn least_weight(p: &MpsParams, distance_ratio: f64, t: &ParticleTable) -> f64 {
    let since_prediction = t.pos.par_iter().zip(t.binned_at.par_iter()).map(|(x, b)| (*x - *b).length_squared()).reduce(|| 0.0, f64::max);
    let drift = t.predicted_move_m + since_prediction.sqrt();
    // Widened by a part in 1e9 against the round-off of distances and weights.
    let reach = (distance_ratio * p.l0 + 2.0 * drift) * (1.0 + 1e-9);
    crate::kernel::weight(reach, p.re)
}

/// Each fluid slot's velocity change by the collisions, into `du`, from the velocities before
/// any. With `least` (one level, [`least_weight`]) the pairs of a smaller weight are left out
/// on the weight alone, read in order without looking their particles up (most pairs), and a
/// slot whose heaviest pair ([`crate::neighbours::PairBlock::w_max`]) is lighter is skipped
/// without reading its pairs (most slots); the rest take the same test in the same order, so
/// the result is bitwise the one without it.
/// Between levels the weights are sums over fictitious particles, and every pair is tested.
fn velocity_changes(p: &MpsParams, c: crate::scene::Collision, pairs: &PairList, t: &ParticleTable, least: Option<f64>, du: &mut Vec<DVec2>) {
    du.resize(t.len(), DVec2::ZERO);
    let (pos, vel, role, level) = (&t.pos, &t.vel, &t.role, &t.level);
    du.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, d) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            *d = DVec2::ZERO;
            if role[i] != Role::Fluid {
                continue;
            }
            // No pair of the slot as close as that: nothing to test (one level).
            if least.is_some_and(|least| blk.w_max.get(k).is_some_and(|w| *w < least)) {
                continue;
            }
            let si = p.spacing(level[i]);
            let (js, ws) = blk.of(k);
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
                let dc = 0.5 * (si + sj) - (1.0 - c.distance_ratio) * si.min(sj);
                let dc2 = dc * dc;
                if r2 < dc2 && r2 > 0.0 {
                    let approach = (vel[i] - vel[j]).dot(r);
                    if approach > 0.0 {
                        let share = if role[j] == Role::Fluid { sj * sj / (si * si + sj * sj) } else { 1.0 };
                        *d -= r * ((1.0 + c.restitution) * share * approach / r2);
                    }
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::scene::{Scene, tests_support::SMALL};

    #[test]
    fn the_weight_prefilter_changes_nothing_even_for_a_particle_moved_since_the_pair_list() {
        let text = SMALL.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, collision: Some((distance_ratio: 0.5, restitution: 0.2)),");
        let mut sim = Simulation::new(&Scene::from_ron(&text).unwrap(), 1).unwrap();
        for _ in 0..5 {
            sim.step().unwrap();
        }
        let p = sim.params();
        let c = p.collision.unwrap();
        let w = sim.world_mut();
        let pairs = std::mem::take(&mut *w.resource_mut::<PairList>());
        let mut t = std::mem::take(&mut *w.resource_mut::<ParticleTable>());
        let bits = |du: &[DVec2]| du.iter().map(|d| d.to_array().map(f64::to_bits)).collect::<Vec<_>>();
        let (mut all, mut filtered) = (Vec::new(), Vec::new());
        // As the step left it: the filter leaves most pairs out, and the same changes come out.
        let least = least_weight(&p, c.distance_ratio, &t);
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
        velocity_changes(&p, c, &pairs, &t, None, &mut all);
        velocity_changes(&p, c, &pairs, &t, Some(least), &mut filtered);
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
        velocity_changes(&p, c, &pairs, &t, None, &mut all);
        let least = least_weight(&p, c.distance_ratio, &t);
        assert!(wij >= least, "the moved slot's pair is kept");
        velocity_changes(&p, c, &pairs, &t, Some(least), &mut filtered);
        assert!(all[i].length() > 0.0, "the moved slot collides");
        assert_eq!(bits(&all), bits(&filtered));
    }
}
