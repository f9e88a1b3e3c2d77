//! The step's pair list: the neighbours within `re` of every non-ghost slot with their terms,
//! in blocks of [`BLOCK`] slots that fill in parallel.

use super::*;

/// Neighbours within `re` of every non-ghost slot and their weights `w(r_ij)`, in blocks of
/// [`BLOCK`] consecutive slots so that blocks fill in parallel.
#[derive(Resource, Default, Debug)]
pub struct PairList {
    /// One block per [`BLOCK`] slots.
    pub blocks: Vec<PairBlock>,
}

/// The neighbours of slots `first..first + offsets.len() - 1`.
#[derive(Default, Debug, Clone)]
pub struct PairBlock {
    /// First slot of the block.
    pub first: usize,
    /// `offsets[k]..offsets[k + 1]` index `j` and `w` for slot `first + k`.
    pub offsets: Vec<u32>,
    /// Neighbour slots.
    pub j: Vec<u32>,
    /// Weights `w(r_ij)` at the step's predicted positions.
    pub w: Vec<f64>,
    /// Single-resolution scenes: the largest weight among each slot's pairs (0 for a slot with
    /// none, and for ghosts), i.e. its nearest neighbour, so that a pass that only wants close
    /// pairs (the collision model) skips the slots that have none without reading their
    /// pairs. Empty in multi-resolution scenes.
    pub w_max: Vec<f64>,
    /// Multi-resolution scenes with the collision model: the smallest `(r / d_c)^2` among each
    /// slot's pairs (host distance `r` at the step's predicted positions over the pair's
    /// collision distance; infinite for a slot with none), so that the collision model skips
    /// the slots with no pair near enough, as `w_max` lets it on one level (between levels a
    /// pair's weight is a sum over fictitious particles, not a distance). Infinite for every
    /// slot without the collision model; empty in single-resolution scenes.
    pub near_min: Vec<f64>,
    /// Multi-resolution scenes only: the geometric factor of the pressure gradient,
    /// `sum r_mk w(r_mk) / r_mk^2` over the pair's (fictitious) particles, so that the
    /// gradient's pair term is `(P_j - Phat_i) g` or `(P_i + P_j) g`. Empty otherwise.
    pub g: Vec<DVec2>,
    /// Multi-resolution scenes with hydrostatic fictitious pressures only: the pair's
    /// hydrostatic term of the gradient, Pa/m (`multi_resolution::PairTerm`); with the
    /// symmetric form and the coarse gradient correction, only the part from the reference's
    /// fictitious offsets. Empty otherwise.
    pub h: Vec<DVec2>,
    /// Symmetric form with hydrostatic fictitious pressures and the coarse gradient
    /// correction: the part of the hydrostatic term from the neighbour's fictitious offsets,
    /// Pa/m (it takes the neighbour's correction). Empty otherwise.
    pub hj: Vec<DVec2>,
}

impl PairBlock {
    /// Neighbour slots and weights of the block's `k`-th slot.
    #[inline]
    pub fn of(&self, k: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.offsets[k] as usize, self.offsets[k + 1] as usize);
        (&self.j[a..b], &self.w[a..b])
    }
}

impl PairList {
    /// Neighbour slots and weights of `slot`.
    #[inline]
    pub fn of(&self, slot: usize) -> (&[u32], &[f64]) {
        self.blocks[slot / BLOCK].of(slot % BLOCK)
    }
}
