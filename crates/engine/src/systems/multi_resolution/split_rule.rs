//! Who is split, and how (the paper's "a large particle with at least one small neighbour",
//! with the reach of its fictitious particles and the blend band), and the per-level limiter's
//! marks of the neighbours of particles evaluated at another scale.

use super::*;

impl Scan<'_> {
    /// How slot `i` (not a ghost) evaluates its pair terms this step: `(s_f level, split
    /// weight, blend base level)`.
    ///
    /// `s_f(i)`: the finest level with a particle within i's own kernel (the paper's "a large
    /// particle with at least one small neighbour"), or close enough to reach one of i's
    /// fictitious particles at its own scale. Splitting only on the second criterion leaves a
    /// coarse particle blind to a wall or to fine fluid inside its kernel: its n drops, and
    /// jumps back when it comes close enough to be split. `Blended` looks one spacing further
    /// and blends the two routes over that band (weight 1: split, 0: not split).
    pub(super) fn decide(&self, i: usize) -> (u8, f64, u8) {
        let (p, pos, grid, margin) = (&self.p, self.pos, self.grid, self.margin);
        let (li, xi, bi) = (self.level[i] as usize, pos[i], self.binned[i]);
        let blend = self.blend_band(li);
        let finest_to_search = if p.coarse_split == CoarseSplit::Always { 0 } else { li };
        // Split radius towards level lj, and the squared distance to its nearest particle
        // among those within `reach` (exact beyond the split radius; nearer than it, only
        // known to be nearer: fully split whatever the exact distance).
        let split_radius = |lj: usize| self.split_radius(li, lj);
        let nearest2 = |lj: usize, reach: f64, split_r: f64| {
            let cells = ((reach + margin) / grid.levels[lj].cell).ceil() as u32;
            // Most coarse particles have no finer one anywhere near: four look-ups say so.
            if !grid.any_in_block(lj, bi, cells) {
                return f64::INFINITY;
            }
            grid.nearest_on_level(lj, pos, xi, bi, cells, margin, split_r * split_r)
        };
        let mut lf = finest_to_search;
        let mut lambda = if lf < li { 1.0 } else { 0.0 };
        for lj in 0..finest_to_search {
            let split_r = split_radius(lj);
            let reach_r = split_r + blend;
            let d2 = nearest2(lj, reach_r, split_r);
            if d2 < reach_r * reach_r {
                lf = lj;
                // Smoothstep from 1 at the split radius to 0 one spacing beyond it.
                let x = if blend > 0.0 { ((d2.sqrt() - split_r) / blend).clamp(0.0, 1.0) } else { 0.0 };
                lambda = 1.0 - x * x * (3.0 - 2.0 * x);
                break;
            }
        }
        // What the rest of a blended particle is evaluated at: its own scale, unless a coarser
        // level than lf but finer than its own is within its split radius (three or more
        // levels): then that level's split route, so that those neighbours are never left out
        // (the unsplit route sees only its own level and coarser ones).
        let base = if lambda < 1.0 {
            (lf + 1..li)
                .find(|&lj| {
                    let split_r = split_radius(lj);
                    nearest2(lj, split_r, split_r) < split_r * split_r
                })
                .unwrap_or(li)
        } else {
            li
        };
        (lf as u8, lambda, base as u8)
    }

    /// Whether no non-ghost slot of a coarse level among `slots` has a finer particle within
    /// the reach of [`Scan::decide`]'s search, so that each would be given `(own level, 0,
    /// own level)`: one look-up in each finer level's summed-area table for the box of the
    /// slots' binned positions (a run of consecutive slots lies on one level's few neighbouring
    /// cell rows), instead of one per slot and finer level. Most coarse particles
    /// are far from every finer one (the extended tank's far field); there the per-slot
    /// look-ups were an eighth of the number density (`diag run_for tank:10:3`). False when
    /// every coarse particle is split (`CoarseSplit::Always`) or any slot is near.
    pub(super) fn block_far_from_finer(&self, slots: std::ops::Range<usize>) -> bool {
        if self.p.coarse_split == CoarseSplit::Always {
            return false;
        }
        let (mut lo, mut hi, mut top) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY), 0usize);
        for i in slots {
            if self.level[i] > 0 && !self.role[i].is_ghost() {
                (lo, hi, top) = (lo.min(self.binned[i]), hi.max(self.binned[i]), top.max(self.level[i] as usize));
            }
        }
        // Each finer level, with the widest block any of the slots' levels searches it in.
        (0..top).all(|lj| {
            let cells = (lj + 1..=top).map(|li| self.search_cells(li, lj)).max().unwrap_or(0);
            !self.grid.any_in_box(lj, lo, hi, cells)
        })
    }

    /// Cells of level `lj`'s grid that [`Scan::decide`] searches around a slot of level `li`
    /// (its first search, the widest: the split radius and the blend band).
    fn search_cells(&self, li: usize, lj: usize) -> u32 {
        ((self.split_radius(li, lj) + self.blend_band(li) + self.margin) / self.grid.levels[lj].cell).ceil() as u32
    }

    /// The split radius of a level-`li` particle towards level `lj`: its own kernel radius, or
    /// the distance at which a level-`lj` particle reaches one of its fictitious particles at
    /// `lj`'s scale, whichever is larger ([`Scan::decide`]).
    fn split_radius(&self, li: usize, lj: usize) -> f64 {
        let (si, sj) = (self.p.spacing(li as u8), self.p.spacing(lj as u8));
        (self.ratio * si).max(self.ratio * sj + FictitiousLayout::widest_extent(si, sj))
    }

    /// How far beyond the split radius a level-`li` particle is blended (`CoarseSplit::Blended`:
    /// one of its spacings), m.
    fn blend_band(&self, li: usize) -> f64 {
        if self.p.coarse_split == CoarseSplit::Blended { self.p.spacing(li as u8) } else { 0.0 }
    }

    /// Collects in `active` every non-ghost slot of the levels from 1 to `k`'s own that lies
    /// within the reach of its own-scale pair terms from slot `k` (`re_j + (s_k - s_j)/sqrt 2`): the
    /// unsplit particles that have `k`, evaluated at another scale, among their neighbours.
    pub(super) fn mark_neighbours(&self, k: usize, active: &mut Vec<u32>) {
        let pos = self.pos;
        let lk = self.level[k] as usize;
        for lj in 1..=lk {
            // The reach of an unsplit level-lj particle's pair terms towards level lk, scanned
            // from k on level lj's grid.
            let reach_r = self.scales[lj][lj][lk].reach_r;
            let cells = ((reach_r + self.margin) / self.grid.levels[lj].cell).ceil() as u32;
            self.grid.for_each_on_level_near(lj, self.binned[k], cells, |j| {
                if !self.role[j].is_ghost() && (pos[j] - pos[k]).length_squared() < reach_r * reach_r {
                    active.push(j as u32);
                }
            });
        }
    }
}
