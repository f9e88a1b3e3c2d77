//! Balanced interface forces: equal and opposite pair forces where the two particles of a pair
//! evaluate it at different scales.

use super::*;

/// Makes the gradient's pair factors momentum-conserving where the two particles of a pair
/// evaluate it at different scales (a split coarse particle and an unsplit one of the same
/// level: Eq. 11 on one side, scenario 1 on the other). There the paper's pair forces are not
/// equal and opposite (10 % apart on the axis of a 2 l0 pair) and still water gains energy at
/// the boundary between split and unsplit particles. Both sides get the mass-weighted
/// antisymmetric part, `g_ij <- (g_ij - (m_j/m_i) g_ji) / 2`, masses going as spacing^2. Pairs
/// evaluated at the same scale on both sides (every fine-coarse pair: Eqs. 9 and 10 sum the
/// same fictitious pairs) already balance and are left alone. Scheduled unless the scene asks
/// for `interface_forces: Paper` (see docs/method-choices.md).
pub fn symmetrize_pair_forces(params: Res<MpsParams>, mut pairs: ResMut<PairList>, table: Res<ParticleTable>) {
    let p = *params;
    let t = &*table;
    // How each slot evaluated its pair terms.
    let scale_of = |i: usize| (t.split_weight[i], t.scale_level[i], t.blend_base[i]);
    let snapshot = &*pairs;
    // Only the pairs evaluated differently on the two sides change: collect them, then write.
    let updates: Vec<Vec<(u32, DVec2)>> = snapshot
        .blocks
        .par_iter()
        .map(|blk| {
            let mut changed = Vec::new();
            for k in 0..blk.offsets.len() - 1 {
                let i = blk.first + k;
                // Most slots: every neighbour evaluated alike, at the slot's own scale.
                if t.single_scale[i] {
                    continue;
                }
                let own = scale_of(i);
                for e in blk.offsets[k] as usize..blk.offsets[k + 1] as usize {
                    let j = blk.j[e] as usize;
                    // Ghost pairs take no part in the gradient (sec. 2.5): their factor is
                    // never read, so it is left as it is.
                    if t.role[j].is_ghost() || scale_of(j) == own {
                        continue;
                    }
                    let mass_ratio = (p.spacing(t.level[j]) / p.spacing(t.level[i])).powi(2);
                    let jb = &snapshot.blocks[j / BLOCK];
                    let jk = j % BLOCK;
                    let (a, b) = (jb.offsets[jk] as usize, jb.offsets[jk + 1] as usize);
                    let g_ji = jb.j[a..b].iter().position(|&x| x as usize == i).map_or(DVec2::ZERO, |q| jb.g[a + q]);
                    changed.push((e as u32, 0.5 * (blk.g[e] - g_ji * mass_ratio)));
                }
            }
            changed
        })
        .collect();
    for (blk, changed) in pairs.blocks.iter_mut().zip(updates) {
        for (e, g) in changed {
            blk.g[e as usize] = g;
        }
    }
}
