//! The cell-sorted copy of the particles that every pair loop reads, and the walk that maps a
//! particle query onto it.

use super::*;

/// Dense, cell-sorted copy of the particle state used by every pair loop of the step.
/// Index `i` is a particle's slot this step; `entity[i]` says which particle it is.
#[derive(Resource, Default, Debug)]
pub struct ParticleTable {
    /// Entity of each slot.
    pub entity: Vec<Entity>,
    /// Role of each slot.
    pub role: Vec<Role>,
    /// Resolution level of each slot (0 = finest).
    pub level: Vec<u8>,
    /// Position, m (at binning, then moved by the step's systems).
    pub pos: Vec<DVec2>,
    /// Velocity, m/s.
    pub vel: Vec<DVec2>,
    /// Number density `n*`.
    pub n: Vec<f64>,
    /// Pressure, Pa.
    pub p: Vec<f64>,
    /// Free-surface flag.
    pub free_surface: Vec<bool>,
    /// Pressure gradient, Pa/m (fluid only).
    pub grad_p: Vec<DVec2>,
    /// Multi-resolution scenes: how each slot is split into fictitious particles, from its
    /// particle's component (`multi_resolution::gather_layouts`). Empty otherwise.
    pub layout: Vec<crate::components::FictitiousLayout>,
    /// Multi-resolution scenes: the level whose spacing the slot's pair terms were evaluated at
    /// this step (its own, or a finer one when it is split). Empty otherwise.
    pub scale_level: Vec<u8>,
    /// Multi-resolution scenes: the weight of the split route in the slot's pair terms (1:
    /// split or finest level, 0: not split, between: blended). Empty otherwise.
    pub split_weight: Vec<f64>,
    /// Multi-resolution scenes: the level whose scale the rest of a blended slot's pair terms
    /// (weight `1 - split_weight`) were evaluated at: its own level, or a finer one that is
    /// within its split radius while the finest one is only in the blend band (three or more
    /// levels). Empty otherwise.
    pub blend_base: Vec<u8>,
    /// Multi-resolution scenes: with `GradientCorrection::Coarse`, for fluid slots of the
    /// coarser levels, the gain of the slot's gradient on a linear field without the `d/n0`
    /// prefactor, `sum r (x) r w / r^2` over its pressured (non-ghost) pair terms and its self
    /// pairs, as (xx, xy, yy); zero elsewhere. Empty in single-resolution scenes.
    pub gradient_gain: Vec<glam::DVec3>,
    /// Multi-resolution scenes with `GradientCorrection::Coarse`: the matrix that multiplies the
    /// slot's side of its pressure-gradient pair terms (identity where it is not corrected).
    /// Empty otherwise.
    pub gradient_correction: Vec<glam::DMat2>,
    /// Multi-resolution scenes: whether the slot evaluates its pair terms at its own level's
    /// scale, unsplit (`split_weight` 0, `scale_level` and `blend_base` its level); true for
    /// ghosts, which have no pair terms of their own and take no part in the gradient. Empty
    /// otherwise.
    pub own_scale: Vec<bool>,
    /// Multi-resolution scenes: whether every pair of the slot with a non-ghost particle is
    /// between two slots that evaluate at their own scale, on the slot's level, so that the
    /// balancing of interface forces has nothing to do there. Empty otherwise.
    pub single_scale: Vec<bool>,
    /// Multi-resolution scenes with per-level time steps: whether the slot evaluates its number
    /// density, pressure and pressure gradient this step (`systems::per_level`). Empty otherwise
    /// (every slot evaluates).
    pub active: Vec<bool>,
    /// Scenes with `DensityModel::Continuity`: the density carried by each slot, kg/m^3, at
    /// binning and then advanced by the step (`systems::continuity`). Empty otherwise.
    pub rho: Vec<f64>,
    /// Grid cell the slot was binned in.
    pub cell: Vec<u32>,
    /// Position at binning, m (for the skin check).
    pub binned_at: Vec<DVec2>,
    /// The largest distance a slot moved between its binning and the end of the prediction
    /// (the positions the step's pair list is built at), m: set by [`guard_skin`] (0 when it
    /// bins again) and by [`bin_particles`].
    pub predicted_move_m: f64,
    /// Slot of the k-th particle in component-query order (to write results back).
    pub slot_of_query: Vec<u32>,
    /// The k-th particle of the component query at binning: `entity[slot_of_query[k]]`, in
    /// query order, so that a system writing back checks that the query still walks the same
    /// particles with one sequential comparison instead of a look-up per row.
    pub entity_of_query: Vec<Entity>,
}

impl ParticleTable {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The slot of each of `entities` (a query's particles, in its order): the binning's if the
    /// query is the one binned, else looked up by entity; `None` for a particle that has no
    /// slot (spawned since).
    fn slots_in_query_order(&self, entities: &[Entity]) -> Vec<Option<usize>> {
        if self.entity_of_query == entities && self.slot_of_query.len() == entities.len() {
            return self.slot_of_query.iter().map(|&s| Some(s as usize)).collect();
        }
        let slot: std::collections::HashMap<Entity, usize> = self.entity.iter().enumerate().map(|(s, e)| (*e, s)).collect();
        entities.iter().map(|e| slot.get(e).copied()).collect()
    }

    /// The number density, pressure and free-surface flag of the last evaluation of each of
    /// `entities` (a query's particles, in its order), from its slot
    /// (`slots_in_query_order`); `(0, 0, false)` for a particle that has no slot.
    pub fn results_in_query_order(&self, entities: &[Entity]) -> Vec<(f64, f64, bool)> {
        let of = |s: usize| Some((*self.n.get(s)?, *self.p.get(s)?, *self.free_surface.get(s)?));
        self.slots_in_query_order(entities).into_iter().map(|s| s.and_then(of).unwrap_or((0.0, 0.0, false))).collect()
    }

    /// Sets the number density, pressure and free-surface flag of each of `entities` (a query's
    /// particles, in its order) in its slot, as [`ParticleTable::results_in_query_order`] finds
    /// it (a particle with no slot is passed over): a resumed run's values from its checkpoint.
    pub(crate) fn set_results_in_query_order(&mut self, entities: &[Entity], results: &[(f64, f64, bool)]) {
        for (s, &(n, p, fs)) in self.slots_in_query_order(entities).into_iter().zip(results) {
            if let Some(s) = s.filter(|&s| s < self.n.len() && s < self.p.len() && s < self.free_surface.len()) {
                (self.n[s], self.p[s], self.free_surface[s]) = (n, p, fs);
            }
        }
    }
}

/// Walks the items of a particle query in the order [`bin_particles`] read it, calling
/// `f(slot, item)` for each, without looking any particle up: the `k`-th item is the particle
/// binned into slot `slot_of_query[k]`. Stops and returns false at the first item whose
/// entity is not the one the binning read there (`entity_of_query[k]`: the particle set changed
/// within the step); the caller then looks its particles up.
pub fn walk_in_binning_order<T>(
    slot_of_query: &[u32],
    entity_of_query: &[Entity],
    items: impl Iterator<Item = (Entity, T)>,
    mut f: impl FnMut(usize, T),
) -> bool {
    // Internal iteration (`for_each`): a query's `fold` walks its tables directly, about
    // twice as fast as calling `next` per item. After a mismatch the rest is only skipped.
    // The entity is checked against the query-order list (read in order) rather than the
    // slot's (a scattered load per item).
    let mut ok = true;
    items.enumerate().for_each(|(q, (e, item))| {
        if ok {
            match (slot_of_query.get(q), entity_of_query.get(q)) {
                (Some(&slot), Some(&binned)) if binned == e => f(slot as usize, item),
                _ => ok = false,
            }
        }
    });
    ok
}
