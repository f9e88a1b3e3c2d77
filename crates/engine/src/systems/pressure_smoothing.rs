//! Shepard smoothing of the pressure (`numerics.pressure_smoothing: Shepard`, not in the paper;
//! issue 16): after the equation of state, every fluid and wall particle off the free surface
//! takes
//!
//! `Pbar_i = (w_s P_i + sum_j w_ij P_j) / (w_s + sum_j w_ij)`
//!
//! over its pressured neighbours `j` within `re` (the step's pair list and its weights:
//! fluid and wall particles, free-surface ones with their `P = 0`; ghosts have no pressure),
//! with the self weight `w_s = w(l0) = re/l0 - 1`, a nearest lattice neighbour's (the kernel of
//! Eq. 2 is infinite at 0). Why: with `c` = 35 m/s a 1 % ripple of `n` is 12 kPa, four times
//! the dam break's `rho g H`; the ripple is at the particle scale, which the average over a
//! kernel removes, while a pressure varying over several spacings (hydrostatics, an impact)
//! passes. The free-surface particles keep `P = 0` (the boundary condition of Eq. 8). The
//! smoothed pressure is the one the gradient, the outputs and the probes see.

use crate::neighbours::{BLOCK, PairList, ParticleTable};
use crate::params::MpsParams;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// The smoothed pressures of the step before they replace the table's (reused between steps).
#[derive(Resource, Default)]
pub struct SmoothedPressure(Vec<f64>);

/// Replaces the pressure of every fluid and wall particle off the free surface by the Shepard
/// average above.
pub fn smooth_pressure_shepard(
    params: Res<MpsParams>,
    pairs: Res<PairList>,
    mut table: ResMut<ParticleTable>,
    mut scratch: ResMut<SmoothedPressure>,
) {
    let w_self = crate::kernel::weight(params.l0, params.re);
    let t = &mut *table;
    let out = &mut scratch.0;
    out.resize(t.len(), 0.0);
    let (p, role, fs) = (&t.p, &t.role, &t.free_surface);
    out.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, o) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            if !role[i].has_pressure() || fs[i] {
                *o = p[i];
                continue;
            }
            let (js, ws) = blk.of(k);
            let (mut sum, mut weight) = (w_self * p[i], w_self);
            for (j, w) in js.iter().zip(ws) {
                let j = *j as usize;
                if role[j].has_pressure() {
                    sum += w * p[j];
                    weight += w;
                }
            }
            *o = sum / weight;
        }
    });
    t.p.copy_from_slice(out);
}
