//! The multi-resolution pressure gradient (sec. 3.3) from the stored pair factors.

use super::*;

/// Pressure gradient of every fluid particle with the multi-resolution pair terms, and with
/// the coarse levels' correction where it is computed (`C_i` on the reference's side of each
/// pair term, `C_j` on the neighbour's).
pub fn pressure_gradient_mr(params: Res<MpsParams>, pairs: Res<PairList>, mut table: ResMut<ParticleTable>) {
    let scale = gradient_prefactor(params.n0);
    let form = params.pressure_gradient;
    let t = &mut *table;
    let (p, role, level, active) = (&t.p, &t.role, &t.level, &t.active);
    let corr = (params.gradient_correction != GradientCorrection::Off).then_some(&t.gradient_correction);
    let finest_identity = params.gradient_correction != GradientCorrection::All;
    t.grad_p.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, grad) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            if !active.is_empty() && !active[i] {
                // Held (per-level time steps): the gradient of its last evaluation.
                continue;
            }
            *grad = DVec2::ZERO;
            if role[i] != Role::Fluid {
                continue;
            }
            let (a, b) = (blk.offsets[k] as usize, blk.offsets[k + 1] as usize);
            let (js, gs) = (&blk.j[a..b], &blk.g[a..b]);
            let pressured = || js.iter().zip(gs).filter(|(j, _)| !role[**j as usize].is_ghost());
            let offset = pressure_offset(form, p[i], pressured().map(|(j, _)| p[*j as usize]));
            // The paper's pair terms: sum_j (P_j - offset) g_ij + h_ij.
            let uncorrected = || {
                let mut sum = DVec2::ZERO;
                for (j, g) in pressured() {
                    sum += *g * (p[*j as usize] - offset);
                }
                if !blk.h.is_empty() {
                    for (j, h) in js.iter().zip(&blk.h[a..b]) {
                        if !role[*j as usize].is_ghost() {
                            sum += *h;
                        }
                    }
                }
                sum
            };
            let sum = match (corr, form) {
                (None, _) => uncorrected(),
                // Eq. 4 corrected: C_i sum_j ((P_j - Phat_i) g_ij + h_ij).
                (Some(c), PressureGradientForm::MinimumPressure) => c[i] * uncorrected(),
                (Some(c), PressureGradientForm::Symmetric) => {
                    // sum_j C_i (P_i g_ij + h_ij) + C_j (P_j g_ij + hj_ij): the pair's two
                    // sides, each with its particle's correction (the identity on the finest
                    // level, so not multiplied there).
                    let (mut own, mut sum, hydrostatic) = (DVec2::ZERO, DVec2::ZERO, !blk.h.is_empty());
                    for e in a..b {
                        let j = blk.j[e] as usize;
                        if role[j].is_ghost() {
                            continue;
                        }
                        let g = blk.g[e];
                        let (hi, hj) = if hydrostatic { (blk.h[e], blk.hj[e]) } else { (DVec2::ZERO, DVec2::ZERO) };
                        own += g * p[i] + hi;
                        let theirs = g * p[j] + hj;
                        sum += if level[j] == 0 && finest_identity { theirs } else { c[j] * theirs };
                    }
                    sum + if level[i] == 0 && finest_identity { own } else { c[i] * own }
                }
            };
            *grad = sum * scale;
        }
    });
}
