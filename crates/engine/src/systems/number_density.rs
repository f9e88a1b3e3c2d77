//! Particle number density (paper Eq. 3): `n*_i = sum_{j != i} w(|r*_j - r*_i|)` at the
//! predicted positions, for every fluid and wall particle. Fills the step's [`PairList`] on the
//! way, so that later terms reuse the neighbours and weights.

use crate::kernel::weight;
use crate::neighbours::{BLOCK, CellGrid, PairList, ParticleTable};
use crate::params::MpsParams;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Computes `n*` and the pair list.
pub fn number_density_eq3(params: Res<MpsParams>, grid: Res<CellGrid>, mut pairs: ResMut<PairList>, mut table: ResMut<ParticleTable>) {
    let re = params.re;
    let re2 = re * re;
    let t = &mut *table;
    let blocks = t.len().div_ceil(BLOCK);
    pairs.blocks.resize_with(blocks, Default::default);
    let (pos, role, cell) = (&t.pos, &t.role, &t.cell);
    pairs.blocks.par_iter_mut().zip(t.n.par_chunks_mut(BLOCK)).enumerate().for_each(|(b, (blk, n_out))| {
        blk.first = b * BLOCK;
        blk.offsets.clear();
        blk.j.clear();
        blk.w.clear();
        blk.offsets.push(0);
        for (k, n_i) in n_out.iter_mut().enumerate() {
            let i = blk.first + k;
            // Ghosts only lend number density to others; theirs is never used.
            if !role[i].is_ghost() {
                let xi = pos[i];
                let mut sum = 0.0;
                grid.for_each_around(cell[i], |j| {
                    let d2 = (pos[j] - xi).length_squared();
                    if d2 < re2 && j != i {
                        let w = weight(d2.sqrt(), re);
                        blk.j.push(j as u32);
                        blk.w.push(w);
                        sum += w;
                    }
                });
                *n_i = sum;
            } else {
                *n_i = 0.0;
            }
            blk.offsets.push(blk.j.len() as u32);
        }
    });
}
