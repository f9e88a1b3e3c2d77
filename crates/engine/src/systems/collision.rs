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
    du.resize(t.len(), DVec2::ZERO);
    let (pos, vel, role, level) = (&t.pos, &t.vel, &t.role, &t.level);
    du.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, d) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            *d = DVec2::ZERO;
            if role[i] != Role::Fluid {
                continue;
            }
            let si = p.spacing(level[i]);
            for &j in blk.of(k).0 {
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
    let dt = clock.dt;
    t.vel.par_iter_mut().zip(t.pos.par_iter_mut()).zip(du.par_iter()).for_each(|((u, x), d)| {
        *u += *d;
        *x += *d * dt;
    });
}
