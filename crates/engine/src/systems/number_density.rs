//! Particle number density (paper Eq. 3): `n*_i = sum_{j != i} w(|r*_j - r*_i|)` at the
//! predicted positions, for every fluid and wall particle. Fills the step's [`PairList`] on the
//! way, so that later terms reuse the neighbours and weights.

use crate::kernel::weight;
use crate::neighbours::{BLOCK, CellGrid, PairList, ParticleTable, scan_row};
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
        blk.offsets.push(0);
        blk.w_max.clear();
        // Entries used so far; `j` and `w` are longer while the block fills (see below).
        let mut used = 0;
        for (k, n_i) in n_out.iter_mut().enumerate() {
            let i = blk.first + k;
            // Ghosts only lend number density to others; theirs is never used.
            if !role[i].is_ghost() {
                let xi = pos[i];
                let (rows, candidates) = grid.rows_around(cell[i]);
                if blk.j.len() < used + candidates {
                    blk.j.resize(used + candidates, 0);
                    blk.w.resize(used + candidates, 0.0);
                }
                // Two passes: the candidates within `re` are kept without a branch on the
                // distance (each candidate is written and the end moves on only if it is a
                // neighbour), their squared distance stored in `w`; then the weights. Once the
                // particles are disordered, a branch per candidate is mispredicted so often
                // that this loop cost twice as much at t = 0.1 s as on the initial lattice.
                let (js, ws) = (&mut blk.j[used..used + candidates], &mut blk.w[used..used + candidates]);
                let mut m = 0;
                for row in rows {
                    m = scan_row(pos, i, xi, re2, row, js, ws, m);
                }
                let start = used;
                used += m;
                // The weights in a pass of their own, which the compiler runs two at a time
                // (`weight` is a select), then their sum in order: the same bits as summed in
                // the same pass, which kept the pass one at a time.
                for w in &mut blk.w[start..used] {
                    *w = weight(w.sqrt(), re);
                }
                let (mut sum, mut w_max) = (0.0, 0.0f64);
                for &w in &blk.w[start..used] {
                    sum += w;
                    // A plain comparison (no NaN rule, unlike `f64::max`) keeps the loop tight.
                    w_max = if w > w_max { w } else { w_max };
                }
                *n_i = sum;
                blk.w_max.push(w_max);
            } else {
                *n_i = 0.0;
                blk.w_max.push(0.0);
            }
            blk.offsets.push(used as u32);
        }
        blk.j.truncate(used);
        blk.w.truncate(used);
    });
}
