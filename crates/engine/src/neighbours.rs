//! Neighbour search: a dense, cell-sorted copy of the particles and a uniform cell grid.
//!
//! Stage 1 of the step ([`bin_particles`]) copies every particle's state from its components
//! into [`ParticleTable`], sorted by grid cell (a counting sort, O(N)), so that the pair loops
//! read contiguous memory and neighbours of a particle are near it in the arrays. The grid's
//! cells are `re (1 + SKIN) / 2` wide and a particle's neighbours are looked for in the 5 x 5
//! cells around its own (31 % fewer candidates than 3 x 3 cells of the full radius). Every pair
//! loop checks distances with the particles' current positions, so a pair closer than `re` is
//! found as long as no particle moved more than `SKIN re / 2` since binning. [`guard_skin`] checks that after
//! the prediction moves the particles and bins again if it was exceeded (with the Courant and
//! Mach limits of the paper's cases a step moves a particle by ~0.025 re, so it never is).
//!
//! Stage 3 ([`crate::systems::number_density`]) fills [`PairList`], the neighbours within
//! `re` of every non-ghost particle with their weights, which the later terms of the same step
//! reuse (positions do not change between number density and pressure gradient).

use crate::components::{Level, Position, Role, Velocity};
use crate::params::{Domain, MpsParams};
use bevy_ecs::prelude::*;
use glam::DVec2;

/// Extra cell width beyond `re`, as a fraction of `re`.
pub const SKIN: f64 = 0.1;

/// Particles per block of the parallel pair loops.
pub const BLOCK: usize = 256;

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
    /// Grid cell the slot was binned in.
    pub cell: Vec<u32>,
    /// Position at binning, m (for the skin check).
    pub binned_at: Vec<DVec2>,
    /// Slot of the k-th particle in component-query order (to write results back).
    pub slot_of_query: Vec<u32>,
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
}

/// Walks the items of a particle query in the order [`bin_particles`] read it, calling
/// `f(slot, item)` for each, without looking any particle up: the `k`-th item is the particle
/// binned into slot `slot_of_query[k]`. Stops and returns false at the first item whose
/// entity is not the one binned there (the particle set changed within the step); the caller
/// then looks its particles up.
pub fn walk_in_binning_order<T>(
    slot_of_query: &[u32],
    entity: &[Entity],
    items: impl Iterator<Item = (Entity, T)>,
    mut f: impl FnMut(usize, T),
) -> bool {
    for (q, (e, item)) in items.enumerate() {
        match slot_of_query.get(q) {
            Some(&slot) if entity[slot as usize] == e => f(slot as usize, item),
            _ => return false,
        }
    }
    true
}

/// Cells scanned on each side of a particle's own cell, for pairs of its own level.
pub const REACH: u32 = 2;

/// The grid of one resolution level: cells of `re_level (1 + SKIN) / REACH` on a lattice over
/// the whole domain, of which only a window (the cells of the level's particles' bounding
/// box, refitted at every binning) is numbered, from `first` in the global cell numbering.
/// The window keeps the bookkeeping per step proportional to where the level's particles
/// are, not to the domain (issue 13: an extended tank's fine level covers a tenth of it).
#[derive(Debug, Default, Clone, Copy)]
pub struct GridLevel {
    /// Lower-left corner of the domain lattice's cell (0, 0), m.
    pub origin: DVec2,
    /// Cell width, m.
    pub cell: f64,
    /// Cells of the window along x.
    pub nx: u32,
    /// Cells of the window along y.
    pub ny: u32,
    /// Global number of the window's cell (0, 0).
    pub first: u32,
    /// Domain lattice cells along x and y.
    pub full: (u32, u32),
    /// Domain lattice coordinates of the window's cell (0, 0).
    pub offset: (u32, u32),
}

impl GridLevel {
    /// Coordinates of `p` on the domain lattice, clamped to it (particles outside the domain
    /// still bin; the health check stops the run for them).
    #[inline]
    fn lattice_coords(&self, p: DVec2) -> (u32, u32) {
        let q = (p - self.origin) / self.cell;
        ((q.x.max(0.0) as u32).min(self.full.0 - 1), (q.y.max(0.0) as u32).min(self.full.1 - 1))
    }

    /// Window cell coordinates of `p`, clamped to the window. Every slot of the level lies in
    /// it; a point outside it is given the nearest window cell, and a scan of the cells
    /// around that covers every window cell of the scan around its own (those outside the
    /// window are empty).
    #[inline]
    pub fn coords(&self, p: DVec2) -> (u32, u32) {
        let (cx, cy) = self.lattice_coords(p);
        (cx.saturating_sub(self.offset.0).min(self.nx - 1), cy.saturating_sub(self.offset.1).min(self.ny - 1))
    }
}

/// One uniform grid per resolution level over the domain (a single-resolution scene has one).
/// Slots are sorted by level, then by cell: `cell_start[c]..cell_start[c + 1]` are the slots of
/// global cell `c`, and each level's slots are contiguous.
#[derive(Resource, Debug, Default)]
pub struct CellGrid {
    /// The grids, finest first.
    pub levels: Vec<GridLevel>,
    /// Prefix sums of the slots per global cell.
    pub cell_start: Vec<u32>,
    /// How many times the grid was built (for reports).
    pub builds: u64,
    /// Multi-resolution scenes: per level, the summed-area table of its
    /// slots per cell (`(nx + 1) x (ny + 1)`, entry `(x, y)` the slots in cells `[0, x) x
    /// [0, y)`), so that whether any slot of a finer level lies in a block of cells is four
    /// look-ups ([`CellGrid::any_in_block`]). Empty otherwise.
    pub counts: Vec<Vec<u32>>,
}

impl CellGrid {
    /// Grids covering `domain` (plus one cell of margin), one per kernel radius in
    /// `re_per_level` (finest first).
    pub fn for_domain(domain: &Domain, re_per_level: &[f64]) -> Self {
        let mut levels = Vec::new();
        let mut first = 0;
        for re in re_per_level {
            let cell = re * (1.0 + SKIN) / REACH as f64;
            let origin = domain.min - DVec2::splat(cell);
            let size = domain.max - domain.min + DVec2::splat(2.0 * cell);
            let nx = ((size.x / cell).ceil() as u32).max(1);
            let ny = ((size.y / cell).ceil() as u32).max(1);
            levels.push(GridLevel { origin, cell, nx, ny, first, full: (nx, ny), offset: (0, 0) });
            first += nx * ny;
        }
        Self { levels, cell_start: vec![0; first as usize + 1], builds: 0, counts: Vec::new() }
    }

    /// Fits every level's window to the cells of its slots' positions (`level[k]`, `pos[k]`)
    /// and renumbers the cells. Cells keep their order (level, then row, then column), so the
    /// slots sort exactly as on the whole domain's grid.
    fn fit(&mut self, level: &[u8], pos: &[DVec2]) {
        let n = self.levels.len();
        let mut lo = vec![(u32::MAX, u32::MAX); n];
        let mut hi = vec![(0u32, 0u32); n];
        for (l, p) in level.iter().zip(pos) {
            let l = *l as usize;
            let (cx, cy) = self.levels[l].lattice_coords(*p);
            lo[l] = (lo[l].0.min(cx), lo[l].1.min(cy));
            hi[l] = (hi[l].0.max(cx), hi[l].1.max(cy));
        }
        let mut first = 0;
        for (l, g) in self.levels.iter_mut().enumerate() {
            if lo[l].0 == u32::MAX {
                // No slot on this level: one empty cell.
                (g.offset, g.nx, g.ny) = ((0, 0), 1, 1);
            } else {
                (g.offset, g.nx, g.ny) = (lo[l], hi[l].0 - lo[l].0 + 1, hi[l].1 - lo[l].1 + 1);
            }
            g.first = first;
            first += g.nx * g.ny;
        }
        self.cell_start.resize(first as usize + 1, 0);
    }

    /// Rebuilds [`CellGrid::counts`] from the cell ranges (multi-resolution scenes only).
    fn build_counts(&mut self) {
        self.counts.resize_with(self.levels.len(), Vec::new);
        for (l, sat) in self.counts.iter_mut().enumerate() {
            let g = self.levels[l];
            let (nx, ny) = (g.nx as usize, g.ny as usize);
            sat.clear();
            sat.resize((nx + 1) * (ny + 1), 0);
            for y in 0..ny {
                let row = g.first as usize + y * nx;
                let mut run = 0;
                for x in 0..nx {
                    run += self.cell_start[row + x + 1] - self.cell_start[row + x];
                    sat[(y + 1) * (nx + 1) + x + 1] = sat[y * (nx + 1) + x + 1] + run;
                }
            }
        }
    }

    /// Whether any slot of `level` is binned in the cells within `reach`
    /// cells of the level's cell that holds `p`: the block that [`CellGrid::nearest_on_level`]
    /// scans.
    #[inline]
    pub fn any_in_block(&self, level: usize, p: DVec2, reach: u32) -> bool {
        let g = &self.levels[level];
        // The block around `p`'s own cell, in window coordinates; none of it in the window
        // (a point far from the level's particles): nothing there.
        let (cx, cy) = g.lattice_coords(p);
        let (cx, cy) = (cx as i64 - g.offset.0 as i64, cy as i64 - g.offset.1 as i64);
        let r = reach as i64;
        let (x0, x1) = ((cx - r).max(0), (cx + r).min(g.nx as i64 - 1));
        let (y0, y1) = ((cy - r).max(0), (cy + r).min(g.ny as i64 - 1));
        if x0 > x1 || y0 > y1 {
            return false;
        }
        let (x0, x1, y0, y1) = (x0 as usize, x1 as usize + 1, y0 as usize, y1 as usize + 1);
        let w = g.nx as usize + 1;
        let s = &self.counts[level];
        s[y1 * w + x1] + s[y0 * w + x0] != s[y0 * w + x1] + s[y1 * w + x0]
    }

    /// Total number of cells over all levels.
    pub fn cells(&self) -> usize {
        self.cell_start.len() - 1
    }

    /// Global cell of `p` in the grid of `level`.
    #[inline]
    pub fn index_in(&self, level: usize, p: DVec2) -> u32 {
        let g = &self.levels[level];
        let (cx, cy) = g.coords(p);
        g.first + cy * g.nx + cx
    }

    /// Global cell of `p` on the finest level.
    #[inline]
    pub fn index(&self, p: DVec2) -> u32 {
        self.index_in(0, p)
    }

    /// Calls `f(slot)` for every slot binned in the cells within [`REACH`] cells of global cell
    /// `c` on `c`'s own level, row by row (each row's cells are contiguous slots).
    #[inline]
    pub fn for_each_around(&self, c: u32, f: impl FnMut(usize)) {
        let level = self.levels.iter().rposition(|g| g.first <= c).unwrap_or(0);
        let g = &self.levels[level];
        let local = c - g.first;
        self.scan(level, local % g.nx, local / g.nx, REACH, f);
    }

    /// Calls `f(slot)` for every slot binned on `level` within `reach` cells of the level's
    /// cell that holds `p`.
    #[inline]
    pub fn for_each_on_level_near(&self, level: usize, p: DVec2, reach: u32, f: impl FnMut(usize)) {
        let (cx, cy) = self.levels[level].coords(p);
        self.scan(level, cx, cy, reach, f);
    }

    #[inline]
    fn scan(&self, level: usize, cx: u32, cy: u32, reach: u32, mut f: impl FnMut(usize)) {
        let g = &self.levels[level];
        let x0 = cx.saturating_sub(reach);
        let x1 = (cx + reach).min(g.nx - 1);
        for y in cy.saturating_sub(reach)..=(cy + reach).min(g.ny - 1) {
            let row = g.first + y * g.nx;
            let start = self.cell_start[(row + x0) as usize] as usize;
            let end = self.cell_start[(row + x1 + 1) as usize] as usize;
            for s in start..end {
                f(s);
            }
        }
    }

    /// Squared distance from `x` to the nearest slot of `level` (current positions `pos`)
    /// among the cells within `reach` cells of `binned`, `x`'s binned position: the same
    /// answer as scanning them all, found faster by taking the rows nearest first and leaving
    /// out rows that cannot hold anything nearer than the best so far (every slot is within
    /// `slack` of where it was binned). Stops as soon as the best is under `enough2`.
    /// Infinity if there is none.
    #[allow(clippy::too_many_arguments, reason = "one call site, each argument a distinct quantity")]
    pub fn nearest_on_level(&self, level: usize, pos: &[DVec2], x: DVec2, binned: DVec2, reach: u32, slack: f64, enough2: f64) -> f64 {
        let g = &self.levels[level];
        let (cx, cy) = g.coords(binned);
        let x0 = cx.saturating_sub(reach);
        let x1 = (cx + reach).min(g.nx - 1);
        let mut best = f64::INFINITY;
        for k in 0..=2 * reach {
            // 0, -1, +1, -2, +2, ...
            let dy = if k % 2 == 1 { -(k.div_ceil(2) as i64) } else { (k / 2) as i64 };
            let y = cy as i64 + dy;
            if y < 0 || y >= g.ny as i64 || dy.unsigned_abs() > reach as u64 {
                continue;
            }
            let gap = (dy.unsigned_abs() as f64 - 1.0).max(0.0) * g.cell - slack;
            if gap > 0.0 && gap * gap >= best {
                // Rows come in order of |dy|: the rest are farther still.
                if k % 2 == 0 {
                    break;
                }
                continue;
            }
            let row = g.first + y as u32 * g.nx;
            let start = self.cell_start[(row + x0) as usize] as usize;
            let end = self.cell_start[(row + x1 + 1) as usize] as usize;
            for p in &pos[start..end] {
                best = best.min((*p - x).length_squared());
            }
            if best < enough2 {
                break;
            }
        }
        best
    }

    /// Calls `f(slot, distance)` for every slot of any level whose current position is within
    /// `radius` of `point`, given the table binned on this grid; `radius` must not exceed the
    /// finest level's `REACH * cell` less the skin (the finest kernel radius is always fine).
    pub fn for_each_near(&self, table: &ParticleTable, point: DVec2, radius: f64, mut f: impl FnMut(usize, f64)) {
        let r2 = radius * radius;
        for level in 0..self.levels.len() {
            let reach = ((radius * (1.0 + SKIN)) / self.levels[level].cell).ceil() as u32;
            self.for_each_on_level_near(level, point, reach.max(1), |s| {
                let d2 = (table.pos[s] - point).length_squared();
                if d2 < r2 {
                    f(s, d2.sqrt());
                }
            });
        }
    }
}

/// Sorts `table` in place by the grid cell of each slot's current position and rebuilds the
/// grid's cell ranges. `order` is scratch space.
fn sort_by_cell(table: &mut ParticleTable, grid: &mut CellGrid, order: &mut Vec<u32>) {
    let n = table.len();
    grid.fit(&table.level, &table.pos);
    let cells = grid.cells();
    grid.cell_start.clear();
    grid.cell_start.resize(cells + 1, 0);
    for slot in 0..n {
        let c = grid.index_in(table.level[slot] as usize, table.pos[slot]);
        table.cell[slot] = c;
        grid.cell_start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        grid.cell_start[c + 1] += grid.cell_start[c];
    }
    // Counting sort, stable: slots keep their relative order within a cell, so the result
    // depends only on the positions (deterministic whatever the thread count).
    order.clear();
    order.resize(n, 0);
    let mut next: Vec<u32> = grid.cell_start[..cells].to_vec();
    for slot in 0..n {
        let c = table.cell[slot] as usize;
        order[next[c] as usize] = slot as u32;
        next[c] += 1;
    }
    permute(&mut table.entity, order);
    permute(&mut table.role, order);
    permute(&mut table.level, order);
    permute(&mut table.pos, order);
    permute(&mut table.vel, order);
    permute(&mut table.cell, order);
    let mut new_slot = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        new_slot[old as usize] = new as u32;
    }
    for s in table.slot_of_query.iter_mut() {
        *s = new_slot[*s as usize];
    }
    table.binned_at.clone_from(&table.pos);
    grid.builds += 1;
    if grid.levels.len() > 1 {
        grid.build_counts();
    }
}

fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    let sorted: Vec<T> = order.iter().map(|&k| v[k as usize]).collect();
    *v = sorted;
}

/// Scratch buffers of the binning (component-query order).
#[derive(Resource, Default)]
pub struct SortScratch {
    order: Vec<u32>,
    key: Vec<u32>,
    entity: Vec<Entity>,
    role: Vec<Role>,
    level: Vec<u8>,
    pos: Vec<DVec2>,
    vel: Vec<DVec2>,
}

/// Stage 1, neighbour search: copies the particles into [`ParticleTable`] in cell order
/// (a stable counting sort: slots depend only on positions and spawn order, whatever the
/// thread count).
pub fn bin_particles(
    particles: Query<(Entity, &Position, &Velocity, &Role, &Level)>,
    mut table: ResMut<ParticleTable>,
    mut grid: ResMut<CellGrid>,
    mut scratch: ResMut<SortScratch>,
) {
    // Deref the resources once: every `ResMut` deref marks it changed, which in these loops
    // cost as much as the loops themselves.
    let s = &mut *scratch;
    let grid = &mut *grid;
    s.entity.clear();
    s.role.clear();
    s.level.clear();
    s.pos.clear();
    s.vel.clear();
    s.key.clear();
    for (e, p, v, r, l) in &particles {
        s.entity.push(e);
        s.role.push(*r);
        s.level.push(l.0);
        s.pos.push(p.0);
        s.vel.push(v.0);
    }
    grid.fit(&s.level, &s.pos);
    for (l, p) in s.level.iter().zip(&s.pos) {
        s.key.push(grid.index_in(*l as usize, *p));
    }
    let n = s.pos.len();
    let cells = grid.cells();
    grid.cell_start.clear();
    grid.cell_start.resize(cells + 1, 0);
    for &k in &s.key {
        grid.cell_start[k as usize + 1] += 1;
    }
    for c in 0..cells {
        grid.cell_start[c + 1] += grid.cell_start[c];
    }
    grid.builds += 1;
    let t = &mut *table;
    t.entity.resize(n, Entity::PLACEHOLDER);
    t.role.resize(n, Role::Ghost);
    t.level.resize(n, 0);
    t.pos.resize(n, DVec2::ZERO);
    t.vel.resize(n, DVec2::ZERO);
    t.cell.resize(n, 0);
    t.slot_of_query.resize(n, 0);
    // `order` holds the next free slot of each cell.
    s.order.clear();
    s.order.extend_from_slice(&grid.cell_start[..cells]);
    for q in 0..n {
        let c = s.key[q] as usize;
        let slot = s.order[c] as usize;
        s.order[c] += 1;
        t.entity[slot] = s.entity[q];
        t.role[slot] = s.role[q];
        t.level[slot] = s.level[q];
        t.pos[slot] = s.pos[q];
        t.vel[slot] = s.vel[q];
        t.cell[slot] = c as u32;
        t.slot_of_query[q] = slot as u32;
    }
    t.binned_at.clone_from(&t.pos);
    if grid.levels.len() > 1 {
        grid.build_counts();
    }
    t.n.resize(n, 0.0);
    t.p.resize(n, 0.0);
    t.free_surface.resize(n, false);
    t.grad_p.resize(n, DVec2::ZERO);
}

/// End of stage 2: bins again if the prediction moved a particle more than half the skin
/// since binning, so that the cell scans still find every pair closer than `re`.
pub fn guard_skin(params: Res<MpsParams>, mut table: ResMut<ParticleTable>, mut grid: ResMut<CellGrid>, mut scratch: ResMut<SortScratch>) {
    use rayon::prelude::*;
    let limit = 0.5 * SKIN * params.re;
    let moved = table.pos.par_iter().zip(table.binned_at.par_iter()).map(|(p, b)| (*p - *b).length_squared()).reduce(|| 0.0, f64::max);
    if moved > limit * limit {
        sort_by_cell(&mut table, &mut grid, &mut scratch.order);
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::scene::{Scene, tests_support::SMALL};
    use bevy_ecs::system::RunSystemOnce;

    #[test]
    fn guard_skin_bins_again_when_a_particle_moved_past_half_the_skin() {
        let mut sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 1).unwrap();
        let re = sim.params().re;
        let w = sim.world_mut();
        let builds = w.resource::<CellGrid>().builds;
        // A small move (a quarter of the skin) keeps the bins.
        let slot = {
            let mut t = w.resource_mut::<ParticleTable>();
            let s = (0..t.len()).find(|&i| t.role[i] == Role::Fluid).unwrap();
            t.pos[s].x += 0.25 * SKIN * re;
            s
        };
        w.run_system_once(guard_skin).unwrap();
        assert_eq!(w.resource::<CellGrid>().builds, builds);
        // Past half the skin: the table is sorted again and every slot sits in its cell.
        {
            let mut t = w.resource_mut::<ParticleTable>();
            t.pos[slot].x += 0.5 * re;
        }
        w.run_system_once(guard_skin).unwrap();
        assert_eq!(w.resource::<CellGrid>().builds, builds + 1);
        let grid = w.resource::<CellGrid>();
        let t = w.resource::<ParticleTable>();
        for s in 0..t.len() {
            let c = grid.index_in(t.level[s] as usize, t.pos[s]) as usize;
            assert_eq!(t.cell[s] as usize, c);
            assert!((grid.cell_start[c] as usize..grid.cell_start[c + 1] as usize).contains(&s));
            assert_eq!(t.binned_at[s], t.pos[s]);
        }
    }
}
