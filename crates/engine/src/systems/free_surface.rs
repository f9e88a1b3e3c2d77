//! Free-surface detection (paper Eq. 8): a fluid or wall particle with `n*_i < beta n0` is on
//! the free surface, where the reference pressure (0) is imposed.

use crate::neighbours::ParticleTable;
use crate::params::MpsParams;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Whether a particle of number density `n` is on the free surface.
#[inline]
pub fn is_free_surface(n: f64, beta: f64, n0: f64) -> bool {
    n < beta * n0
}

/// Flags free-surface particles.
pub fn free_surface_eq8(params: Res<MpsParams>, mut table: ResMut<ParticleTable>) {
    let t = &mut *table;
    let threshold = params.beta * params.n0;
    t.free_surface.par_iter_mut().zip(&t.n).zip(&t.role).for_each(|((fs, n), role)| {
        *fs = role.has_pressure() && *n < threshold;
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_is_set_strictly_below_beta_n0() {
        let n0 = 0.6;
        assert!(is_free_surface(0.98 * n0, 0.99, n0));
        assert!(!is_free_surface(0.99 * n0, 0.99, n0));
        assert!(!is_free_surface(n0, 0.99, n0));
        assert!(!is_free_surface(n0, 1.0, n0));
        assert!(is_free_surface(0.9999 * n0, 1.0, n0));
    }
}
