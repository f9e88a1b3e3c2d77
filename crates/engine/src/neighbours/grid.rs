//! The uniform cell grids, one per resolution level, over the cell-sorted table: cell ranges,
//! the scans around a cell, and the per-level summed-area table of particles per cell.

use super::*;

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

/// `2^52`: adding it to a float in `[0, 2^51)` rounds that to a whole number held in the low
/// bits of the sum's mantissa.
const ROUNDING: f64 = 4_503_599_627_370_496.0;

/// `min(trunc(q), last)` for `q` clamped below at 0 (a NaN counting as 0, infinity as `last`):
/// what `(q.max(0.0) as u32).min(last)` gives, in float operations and one integer subtraction
/// that compile to vector instructions, where the saturating cast `as u32` is a scalar
/// sequence per value (the lattice cells of the paper dam break 36 -> 23 us a fit on one
/// thread; issue 17). The clamp to `last` comes first (`last` is whole, so it commutes with
/// the truncation); `q + 2^52` rounds to the nearest whole number, which is one too many when
/// it rounded up.
#[inline]
fn whole_cells(q: f64, last: u32) -> u32 {
    let q = q.max(0.0).min(last as f64);
    let rounded = q + ROUNDING;
    (rounded.to_bits() as u32).wrapping_sub((rounded - ROUNDING > q) as u32)
}

impl GridLevel {
    /// Coordinates of `p` on the domain lattice, clamped to it (particles outside the domain
    /// still bin; the health check stops the run for them).
    #[inline]
    fn lattice_coords(&self, p: DVec2) -> (u32, u32) {
        let q = (p - self.origin) / self.cell;
        (whole_cells(q.x, self.full.0.saturating_sub(1)), whole_cells(q.y, self.full.1.saturating_sub(1)))
    }

    /// Global cell of the domain lattice's cell `(cx, cy)`, clamped to the window.
    #[inline]
    fn global_cell(&self, cx: u32, cy: u32) -> u32 {
        let (x, y) =
            (cx.saturating_sub(self.offset.0).min(self.nx.saturating_sub(1)), cy.saturating_sub(self.offset.1).min(self.ny.saturating_sub(1)));
        // At most the window's last cell, whose number the fit computed with checks: wrapping
        // arithmetic rather than the checked form that the crate's release build gives `+`
        // and `*` (a third of the fit on the paper dam break; issue 17).
        self.first.wrapping_add(y.wrapping_mul(self.nx)).wrapping_add(x)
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
#[derive(Resource, Debug, Default, Clone)]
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
    ///
    /// Leaves each slot's global cell in `keys` (what [`CellGrid::index_in`] gives after the
    /// fit), its lattice cell computed once for both.
    ///
    /// `level` and `pos` are read through `lv` and `xv`: the binning passes the ECS's own
    /// component slices (`Level`, `Position`) as well as plain values.
    pub(super) fn fit<L: Sync, P: Sync>(
        &mut self,
        level: &[L],
        pos: &[P],
        lv: &(impl Fn(&L) -> u8 + Sync),
        xv: &(impl Fn(&P) -> DVec2 + Sync),
        keys: &mut Vec<u32>,
        coords: &mut Vec<(u32, u32)>,
    ) {
        use rayon::prelude::*;
        let run = binning_run(pos.len());
        let n = self.levels.len();
        coords.resize(pos.len(), (0, 0));
        let levels = &self.levels;
        // The lattice cells, then each level's lowest and highest cells in passes of their own:
        // extremes kept per level in the cell pass were a chain through memory from one slot
        // to the next (the level is known only per slot), which cost as much as the divisions
        // (the whole fit 160 -> 72 us on the paper dam break, one thread).
        // In runs of `binning_run` slots in parallel (one run on one thread); the extremes are
        // exact in any order.
        let lattice_cells = |out: &mut [(u32, u32)], ls: &[L], ps: &[P]| {
            if let [g] = levels.as_slice() {
                for (c, p) in out.iter_mut().zip(ps) {
                    *c = g.lattice_coords(xv(p));
                }
            } else {
                for (c, (l, p)) in out.iter_mut().zip(ls.iter().zip(ps)) {
                    *c = levels[lv(l) as usize].lattice_coords(xv(p));
                }
            }
        };
        type Boxes = Vec<((u32, u32), (u32, u32))>;
        let empty = || -> Boxes { vec![((u32::MAX, u32::MAX), (0, 0)); n] };
        let extremes = |cs: &[(u32, u32)], ls: &[L]| -> Boxes {
            (0..n)
                .map(|l| {
                    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
                    let mut take = |(x, y): (u32, u32)| {
                        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                    };
                    if n == 1 {
                        cs.iter().for_each(|c| take(*c));
                    } else {
                        cs.iter().zip(ls).filter(|(_, k)| lv(k) as usize == l).for_each(|(c, _)| take(*c));
                    }
                    ((x0, y0), (x1, y1))
                })
                .collect()
        };
        let merge = |a: Boxes, b: Boxes| -> Boxes {
            a.iter().zip(&b).map(|(a, b)| ((a.0.0.min(b.0.0), a.0.1.min(b.0.1)), (a.1.0.max(b.1.0), a.1.1.max(b.1.1)))).collect()
        };
        let boxes = coords
            .par_chunks_mut(run)
            .zip(level.par_chunks(run).zip(pos.par_chunks(run)))
            .map(|(out, (ls, ps))| {
                lattice_cells(out, ls, ps);
                extremes(out, ls)
            })
            .reduce(empty, merge);
        let (lo, hi): (Vec<_>, Vec<_>) = boxes.into_iter().unzip();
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
        keys.resize(pos.len(), 0);
        let levels = &self.levels;
        let global_cells = |ks: &mut [u32], ls: &[L], cs: &[(u32, u32)]| {
            if let [g] = levels.as_slice() {
                for (k, &(cx, cy)) in ks.iter_mut().zip(cs) {
                    *k = g.global_cell(cx, cy);
                }
            } else {
                for (k, (l, &(cx, cy))) in ks.iter_mut().zip(ls.iter().zip(cs)) {
                    *k = levels[lv(l) as usize].global_cell(cx, cy);
                }
            }
        };
        let runs = keys.par_chunks_mut(run).zip(level.par_chunks(run).zip(coords.par_chunks(run)));
        runs.for_each(|(ks, (ls, cs))| global_cells(ks, ls, cs));
    }

    /// Rebuilds [`CellGrid::counts`] from the cell ranges (multi-resolution scenes only).
    pub(super) fn build_counts(&mut self) {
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
        self.any_in_box(level, p, p, reach)
    }

    /// Whether any slot of `level` is binned in the cells within `reach` cells of the level's
    /// cells that hold the box from `lo` to `hi` (`lo <= hi` componentwise): the union of the
    /// blocks of [`CellGrid::any_in_block`] of every point of the box (the lattice cell of a
    /// coordinate grows with it), so that a false answer stands for all of them.
    #[inline]
    pub fn any_in_box(&self, level: usize, lo: DVec2, hi: DVec2, reach: u32) -> bool {
        let g = &self.levels[level];
        // The block around the box's cells, in window coordinates; none of it in the window
        // (a box far from the level's particles): nothing there.
        let ((ax, ay), (bx, by)) = (g.lattice_coords(lo), g.lattice_coords(hi));
        let (ax, ay) = (ax as i64 - g.offset.0 as i64, ay as i64 - g.offset.1 as i64);
        let (bx, by) = (bx as i64 - g.offset.0 as i64, by as i64 - g.offset.1 as i64);
        let r = reach as i64;
        let (x0, x1) = ((ax - r).max(0), (bx + r).min(g.nx as i64 - 1));
        let (y0, y1) = ((ay - r).max(0), (by + r).min(g.ny as i64 - 1));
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
        let (cx, cy) = g.lattice_coords(p);
        g.global_cell(cx, cy)
    }

    /// Global cell of `p` on the finest level.
    #[inline]
    pub fn index(&self, p: DVec2) -> u32 {
        self.index_in(0, p)
    }

    /// The level of global cell `c` and its window coordinates there.
    #[inline]
    fn local_cell(&self, c: u32) -> (usize, u32, u32) {
        let level = self.levels.iter().rposition(|g| g.first <= c).unwrap_or(0);
        let g = &self.levels[level];
        let local = c - g.first;
        (level, local % g.nx, local / g.nx)
    }

    /// Calls `f(slot)` for every slot binned in the cells within [`REACH`] cells of global cell
    /// `c` on `c`'s own level, row by row (each row's cells are contiguous slots).
    #[inline]
    pub fn for_each_around(&self, c: u32, f: impl FnMut(usize)) {
        let (level, cx, cy) = self.local_cell(c);
        self.scan(level, cx, cy, REACH, f);
    }

    /// The slots that [`CellGrid::for_each_around`] visits, as the ranges of its rows (rows
    /// outside the window are left empty), in the same order, and how many slots they hold in
    /// all: a pair loop can size its output before it scans.
    #[inline]
    pub fn rows_around(&self, c: u32) -> ([std::ops::Range<usize>; 2 * REACH as usize + 1], usize) {
        let (level, cx, cy) = self.local_cell(c);
        let mut rows: [std::ops::Range<usize>; 2 * REACH as usize + 1] = Default::default();
        let (mut k, mut total) = (0, 0);
        self.row_ranges(level, cx, cy, REACH, |row| {
            total += row.len();
            rows[k] = row;
            k += 1;
        });
        (rows, total)
    }

    /// Calls `f(slot)` for every slot binned on `level` within `reach` cells of the level's
    /// cell that holds `p`.
    #[inline]
    pub fn for_each_on_level_near(&self, level: usize, p: DVec2, reach: u32, f: impl FnMut(usize)) {
        let (cx, cy) = self.levels[level].coords(p);
        self.scan(level, cx, cy, reach, f);
    }

    /// The slots that [`CellGrid::for_each_on_level_near`] visits, as one call of `f(slots)`
    /// per row of cells (contiguous slots), in the same order: a pair loop can size its output
    /// per row and write its candidates without a branch per candidate.
    #[inline]
    pub fn rows_on_level_near(&self, level: usize, p: DVec2, reach: u32, f: impl FnMut(std::ops::Range<usize>)) {
        let (cx, cy) = self.levels[level].coords(p);
        self.row_ranges(level, cx, cy, reach, f);
    }

    #[inline]
    fn scan(&self, level: usize, cx: u32, cy: u32, reach: u32, mut f: impl FnMut(usize)) {
        self.row_ranges(level, cx, cy, reach, |row| row.for_each(&mut f));
    }

    /// Calls `f(slots)` for each row of the cells within `reach` cells of window cell
    /// `(cx, cy)` on `level`, bottom to top: a row's cells are contiguous slots.
    #[inline]
    fn row_ranges(&self, level: usize, cx: u32, cy: u32, reach: u32, mut f: impl FnMut(std::ops::Range<usize>)) {
        let g = &self.levels[level];
        let (x0, x1) = (cx.saturating_sub(reach), (cx + reach).min(g.nx - 1));
        let (y0, y1) = (cy.saturating_sub(reach), (cy + reach).min(g.ny - 1));
        // The cell starts of the block's rows, as one slice: row `k`'s cells start at `k nx`
        // and end `w` later, read without each row's global cell number computed again in
        // checked arithmetic (that way the row ranges cost a fifth of the single-resolution
        // number density's instructions, callgrind; 252 -> 183 instructions a call).
        let (nx, w) = (g.nx as usize, (x1 + 1 - x0) as usize);
        let first = (g.first + y0 * g.nx + x0) as usize;
        let starts = &self.cell_start[first..=first + (y1 - y0) as usize * nx + w];
        for a in (0..=(y1 - y0) as usize).map(|k| k * nx) {
            f(starts[a] as usize..starts[a + w] as usize);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of three levels spread over a box, in a deterministic scatter.
    fn scatter(n: usize) -> (Vec<u8>, Vec<DVec2>) {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let l = (next() * 3.0) as u8;
                // Each level in its own part of the box, so that the windows differ.
                let x = 0.1 + 0.3 * next() + 0.2 * l as f64;
                (l, DVec2::new(x, 0.05 + 0.4 * next()))
            })
            .unzip()
    }

    /// A 1 m x 0.5 m box without a slope, for the grids of these tests.
    fn unit_domain() -> Domain {
        Domain {
            min: DVec2::ZERO,
            max: DVec2::new(1.0, 0.5),
            slope: None,
            slope_sin_cos: None,
            inner_width: 1.0,
            wall_height: 0.5,
            wall_tolerance: 0.01,
        }
    }

    /// The lattice coordinate in float operations is the saturating cast's, bit for bit: on
    /// whole numbers and their neighbours either side, halves (where rounding to the nearest
    /// goes up or to even), values past the last cell, below zero, signed zeros, NaN and the
    /// infinities, and a dense sweep.
    #[test]
    fn whole_cells_is_the_clamped_truncation() {
        let cast = |q: f64, last: u32| (q.max(0.0) as u32).min(last);
        let mut values = vec![0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, -0.5, 1e300, -1e300, f64::MIN_POSITIVE];
        for k in 0..300u32 {
            let v = k as f64;
            values.extend([v, v + 0.5, v - 0.5, v + 0.25, v + 0.75, v.next_up(), v.next_down(), (v + 0.5).next_down(), (v + 0.5).next_up()]);
        }
        values.extend((0..100_000).map(|k| k as f64 * 0.003_141_592_653_589_793));
        for last in [0u32, 1, 7, 255, 291, 100_000] {
            for &q in &values {
                assert_eq!(whole_cells(q, last), cast(q, last), "q = {q:e} ({:#x}), last = {last}", q.to_bits());
            }
        }
    }

    #[test]
    fn a_box_holds_a_slot_exactly_when_the_blocks_of_its_cells_do() {
        // `any_in_box` against a brute-force look at every slot's lattice cell, for boxes of
        // every size (points among them, whose answer is `any_in_block`'s) and three reaches,
        // on each of three levels' summed-area tables.
        let domain = unit_domain();
        let (level, pos) = scatter(3_000);
        let mut grid = CellGrid::for_domain(&domain, &[0.004, 0.008, 0.016]);
        let (mut keys, mut coords, mut order) = (Vec::new(), Vec::new(), Vec::new());
        grid.fit(&level, &pos, &|l: &u8| *l, &|x: &DVec2| *x, &mut keys, &mut coords);
        counting_sort(&keys, grid.cells(), &mut grid.cell_start, &mut order);
        grid.build_counts();
        let (_, corners) = scatter(600);
        let (mut held, mut empty) = (0, 0);
        for (k, pair) in corners.chunks(2).enumerate() {
            // Every third box a point, every third a narrow strip.
            let (a, b) = (
                pair[0],
                if k % 3 == 0 {
                    pair[0]
                } else if k % 3 == 1 {
                    DVec2::new(pair[1].x, pair[0].y)
                } else {
                    pair[1]
                },
            );
            let (lo, hi) = (a.min(b), a.max(b));
            for l in 0..3 {
                let g = grid.levels[l];
                let (c0, c1) = (g.lattice_coords(lo), g.lattice_coords(hi));
                for reach in [0u32, 1, 3] {
                    let truth = pos.iter().zip(&level).any(|(x, &xl)| {
                        let c = g.lattice_coords(*x);
                        xl as usize == l && c.0 + reach >= c0.0 && c.0 <= c1.0 + reach && c.1 + reach >= c0.1 && c.1 <= c1.1 + reach
                    });
                    assert_eq!(grid.any_in_box(l, lo, hi, reach), truth, "box {lo} - {hi}, level {l}, reach {reach}");
                    if lo == hi {
                        assert_eq!(grid.any_in_block(l, lo, reach), truth);
                    }
                    (held, empty) = (held + truth as usize, empty + !truth as usize);
                }
            }
        }
        assert!(held > 100 && empty > 100, "{held} boxes hold slots, {empty} none");
    }

    #[test]
    fn the_fit_gives_each_level_the_window_of_its_own_cells_on_both_paths() {
        // Below and above `BINNING_RUN` (in runs merged in parallel wherever the test's pool
        // has two or more threads, as on CI): every level's window is exactly the box of its
        // slots' lattice cells, and every key is the slot's cell in that window.
        let domain = unit_domain();
        // Three levels, and one: inside the domain (a window away from the lattice's edges),
        // and with points outside it (and a NaN) that clamp to its edge cells.
        let three = &[0.004, 0.008, 0.016][..];
        for (n, radii, outside) in
            [(5_000, three, false), (BINNING_RUN + 12_345, three, false), (5_000, &[0.004], false), (BINNING_RUN + 12_345, &[0.004], true)]
        {
            let (mut level, mut pos) = scatter(n);
            if radii.len() == 1 {
                level.fill(0);
            }
            if outside {
                pos[7] = DVec2::new(-0.3, 0.2);
                pos[n / 2] = DVec2::new(1.7, 0.9);
                pos[n - 3] = DVec2::new(f64::NAN, 0.1);
            }
            let mut grid = CellGrid::for_domain(&domain, radii);
            let (mut keys, mut coords) = (Vec::new(), Vec::new());
            grid.fit(&level, &pos, &|l: &u8| *l, &|x: &DVec2| *x, &mut keys, &mut coords);
            assert_eq!(grid.levels[0].offset.0 == 0, outside, "{n} slots, {} level(s)", radii.len());
            for l in 0..radii.len() {
                let g = grid.levels[l];
                let cells: Vec<(u32, u32)> = pos.iter().zip(&level).filter(|(_, k)| **k as usize == l).map(|(p, _)| g.lattice_coords(*p)).collect();
                let lo = cells.iter().fold((u32::MAX, u32::MAX), |a, c| (a.0.min(c.0), a.1.min(c.1)));
                let hi = cells.iter().fold((0, 0), |a, c| (a.0.max(c.0), a.1.max(c.1)));
                assert_eq!((g.offset, g.nx, g.ny), (lo, hi.0 - lo.0 + 1, hi.1 - lo.1 + 1), "level {l}, {n} slots");
            }
            for ((k, p), l) in keys.iter().zip(&pos).zip(&level) {
                assert_eq!(*k, grid.index_in(*l as usize, *p));
            }
        }
    }
}
