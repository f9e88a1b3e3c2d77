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

    #[test]
    fn on_the_initial_block_exactly_the_rows_open_to_air_are_free_surface() {
        // SMALL: a 10 x 10 block (1 cm spacing) in the left corner of a 20 cm tank, re = 2 l0.
        // A fluid particle whose kernel reaches no empty lattice site has n = n0 (the walls
        // and ghosts continue the lattice), so it is not flagged; one that misses a neighbour
        // has n <= n0 - w(sqrt 2 l0) = 0.79 n0 < 0.99 n0. With re = 2 l0 only the sites at
        // distance 1 and sqrt 2 weigh, so exactly the top row and the right-most column (open
        // to the air beside the block) are flagged.
        use crate::Simulation;
        use crate::components::Role;
        use crate::scene::{Scene, tests_support::SMALL};
        let sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 1).unwrap();
        let t = sim.world().resource::<ParticleTable>();
        let mut flagged = 0;
        for i in (0..t.len()).filter(|&i| t.role[i] == Role::Fluid) {
            let open = t.pos[i].y > 0.09 || t.pos[i].x > 0.09;
            assert_eq!(t.free_surface[i], open, "fluid particle at {} (n/n0 = {})", t.pos[i], t.n[i] / sim.params().n0);
            flagged += usize::from(open);
        }
        assert_eq!(flagged, 19);
    }
}
