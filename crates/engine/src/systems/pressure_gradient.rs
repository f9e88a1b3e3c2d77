//! Pressure gradient (paper Eq. 4 and the symmetric form), for fluid particles:
//!
//! - `MinimumPressure` (Eq. 4): `grad(P)_i = d/n0 sum_j (P_j - Phat_i) / r_ij^2 (r_j - r_i) w_ij`,
//!   `Phat_i` the smallest pressure among `i` and its neighbours;
//! - `Symmetric` (the default): the same sum with `(P_i + P_j)`, whose pair forces are equal and
//!   opposite.
//!
//! Ghost particles take part in number density only, so they are left out of both the sum
//! and the minimum (sec. 2.5). Why the default is not Eq. 4: docs/method-choices.md.

use crate::components::Role;
use crate::neighbours::{BLOCK, PairList, ParticleTable};
use crate::operators::{gradient_prefactor, gradient_sum, pressure_offset};
use crate::params::MpsParams;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// Computes the pressure gradient of every fluid particle.
pub fn pressure_gradient_eq4(params: Res<MpsParams>, pairs: Res<PairList>, mut table: ResMut<ParticleTable>) {
    let scale = gradient_prefactor(params.n0);
    let form = params.pressure_gradient;
    let t = &mut *table;
    let (pos, p, role) = (&t.pos, &t.p, &t.role);
    t.grad_p.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, g) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            if role[i] != Role::Fluid {
                *g = DVec2::ZERO;
                continue;
            }
            let (js, ws) = blk.of(k);
            let pressured = || js.iter().zip(ws).filter(|(j, _)| !role[**j as usize].is_ghost());
            // `gradient_sum` takes `phi_j - offset`.
            let offset = pressure_offset(form, p[i], pressured().map(|(j, _)| p[*j as usize]));
            let xi = pos[i];
            *g = gradient_sum(offset, pressured().map(|(j, w)| (pos[*j as usize] - xi, p[*j as usize], *w))) * scale;
        }
    });
}
