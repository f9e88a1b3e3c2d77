//! The evaluation of the pair sums over every slot ([`number_density_mr`]): the route constants,
//! the plain loop of slots with one scale around them, the general route, and the step's
//! number density with its pair list.

use super::*;
use crate::neighbours::{REACH, scan_row};

/// Rounded ratio of two levels' spacings, `alpha` (an integer by validation).
#[inline]
pub(super) fn level_ratio(p: &MpsParams, coarse: usize, fine: usize) -> u32 {
    let (c, f) = (p.spacing_ratio[coarse], p.spacing_ratio[fine]);
    (2 * c + f) / (2 * f)
}

/// The constants of one route, reference level `li` split to `lf`, neighbours on `lj`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RouteScale {
    /// Fictitious particles per side of the reference (1: not split).
    pub(super) alpha_i: u32,
    /// Fictitious particles per side of the neighbour.
    pub(super) alpha_j: u32,
    /// Spacing the pair is evaluated at, m.
    pub(super) s_f: f64,
    /// Kernel radius at that spacing, m.
    pub(super) re_f: f64,
    /// Largest host distance at which the pair's (fictitious) particles meet, m.
    pub(super) reach_r: f64,
    /// Cells of level `lj`'s grid to scan on each side.
    pub(super) cells: u32,
    /// `1 / d_c^2` of the pair's hosts' collision distance (`li` with `lj`), 1/m^2, for
    /// `PairBlock::near_min`; 0 without the collision model (every slot then infinite).
    pub(super) inv_dc2: f64,
}

/// [`RouteScale`] of every `(li, lf, lj)` with `lf <= li` and `lf <= lj`, indexed `[li][lf][lj]`.
pub(super) type RouteScales = [[[RouteScale; MAX_LEVELS]; MAX_LEVELS]; MAX_LEVELS];

#[allow(clippy::needless_range_loop, reason = "the three indices are levels, used as values too")]
pub(super) fn route_scales(p: &MpsParams, grid: &CellGrid, margin: f64) -> RouteScales {
    let mut out = RouteScales::default();
    let ratio = p.re / p.l0;
    for li in 0..p.levels {
        for lf in 0..=li {
            for lj in lf..p.levels {
                let (si, sj, s_f) = (p.spacing(li as u8), p.spacing(lj as u8), p.spacing(lf as u8));
                let re_f = ratio * s_f;
                let reach_r = re_f + FictitiousLayout::widest_extent(si, s_f) + FictitiousLayout::widest_extent(sj, s_f);
                let cells = ((reach_r + margin) / grid.levels[lj].cell).ceil() as u32;
                let inv_dc2 = p.collision.map_or(0.0, |c| crate::systems::collision::collision_distance(si, sj, c.distance_ratio).powi(-2));
                let (alpha_i, alpha_j) = (level_ratio(p, li, lf), level_ratio(p, lj, lf));
                out[li][lf][lj] = RouteScale { alpha_i, alpha_j, s_f, re_f, reach_r, cells, inv_dc2 };
            }
        }
    }
    out
}

/// The standard kernel's terms of two unsplit particles of one scale, `r = r_j - r_i` with
/// `r2 = |r|^2 < re_f^2`: the weight `w` ([`standard_weight`]) and the gradient factor `r w /
/// r^2` ([`standard_factor`]). The one arithmetic of [`Scan::plain`] and of the same-scale
/// pairs of [`Scan::route`], so that they give the same bits (`pair_term`'s unsplit pairs
/// compute the same expressions); a pair is kept only if `w > 0` (not so only at `re_f` to
/// round-off). Two functions, so that the weights can be taken in a pass of their own over
/// the contiguous squared distances (as the single-resolution loop does; with the factor in
/// the same loop, its gathers kept the weights from being computed together: the plain-only
/// case of `cargo xtask bench-kernel --mr` 1.92 -> 1.65 times the single-resolution cost).
#[inline]
fn standard_weight(r2: f64, re_f: f64) -> f64 {
    weight(r2.sqrt(), re_f)
}

/// See [`standard_weight`].
#[inline]
fn standard_factor(r: DVec2, r2: f64, w: f64) -> DVec2 {
    r * (w / r2)
}

/// A [`PairBlock`] being filled: its arrays only grow while the block fills (entries from
/// `used` on are scratch) and are cut to `used` at the end ([`BlockFill::finish`]), so that a
/// pair loop writes its candidates and terms in place, as the single-resolution loop does,
/// instead of pushing each entry (with the length and capacity reloaded per entry, the loop
/// kept its sums in memory: `cargo xtask bench-kernel --mr`, docs/method-choices.md).
pub(super) struct BlockFill<'b> {
    pub(super) blk: &'b mut PairBlock,
    /// Entries filled so far.
    pub(super) used: usize,
    /// Whether the hydrostatic terms `h` and `hj` are filled too.
    hydrostatic: bool,
    /// The current slot's smallest `(r / d_c)^2` among its pairs so far
    /// (`PairBlock::near_min`).
    pub(super) slot_near: f64,
}

impl<'b> BlockFill<'b> {
    /// Starts filling `blk` (its slots from `first`) from empty.
    pub(super) fn new(blk: &'b mut PairBlock, first: usize, hydrostatic: bool) -> Self {
        blk.first = first;
        blk.offsets.clear();
        blk.offsets.push(0);
        blk.near_min.clear();
        if hydrostatic {
            // As long as the other arrays (`hj` may have been dropped at the last finish).
            let n = blk.j.len();
            blk.h.resize(n, DVec2::ZERO);
            blk.hj.resize(n, DVec2::ZERO);
        } else {
            blk.h.clear();
            blk.hj.clear();
        }
        Self { blk, used: 0, hydrostatic, slot_near: f64::INFINITY }
    }

    /// Makes room for `n` entries from `used` on.
    #[inline]
    pub(super) fn reserve(&mut self, n: usize) {
        let want = self.used + n;
        if self.blk.j.len() < want {
            // To the size wanted only: the new entries are zeroed (their capacity grows by
            // doubling), so that a block that had its size at the last step zeroes little.
            self.blk.j.resize(want, 0);
            self.blk.w.resize(want, 0.0);
            self.blk.g.resize(want, DVec2::ZERO);
            if self.hydrostatic {
                self.blk.h.resize(want, DVec2::ZERO);
                self.blk.hj.resize(want, DVec2::ZERO);
            }
        }
    }

    /// Appends one pair's terms: neighbour `j`, weight `w`, gradient factor `g`, and with the
    /// hydrostatic terms `(h, hm)` (`hm` kept in `hj` until the caller sorts them out).
    #[inline]
    pub(super) fn push(&mut self, j: usize, w: f64, g: DVec2, hydrostatic: Option<(DVec2, DVec2)>) {
        self.reserve(1);
        let e = self.used;
        (self.blk.j[e], self.blk.w[e], self.blk.g[e]) = (j as u32, w, g);
        if let Some((h, hm)) = hydrostatic {
            (self.blk.h[e], self.blk.hj[e]) = (h, hm);
        }
        self.used += 1;
    }

    /// Ends the current slot's entries.
    #[inline]
    pub(super) fn end_slot(&mut self) {
        self.blk.offsets.push(self.used as u32);
        self.blk.near_min.push(self.slot_near);
        self.slot_near = f64::INFINITY;
    }

    /// Cuts the arrays to the entries filled; `keep_hj`: whether `hj` is kept (the symmetric
    /// form with the correction keeps both hydrostatic parts).
    pub(super) fn finish(self, keep_hj: bool) {
        let used = self.used;
        self.blk.j.truncate(used);
        self.blk.w.truncate(used);
        self.blk.g.truncate(used);
        self.blk.h.truncate(used);
        if keep_hj {
            self.blk.hj.truncate(used);
        } else {
            self.blk.hj.clear();
        }
    }
}

/// What one reference particle's pair scan needs.
pub(super) struct Scan<'a> {
    pub(super) p: MpsParams,
    pub(super) ratio: f64,
    pub(super) margin: f64,
    pub(super) ghat: DVec2,
    /// Whether the hydrostatic terms are kept (`FictitiousPressure::Hydrostatic`).
    pub(super) hydrostatic: bool,
    pub(super) grid: &'a CellGrid,
    pub(super) pos: &'a [DVec2],
    /// Each slot's global cell on its level's grid (from the binning).
    pub(super) cell: &'a [u32],
    pub(super) binned: &'a [DVec2],
    pub(super) role: &'a [Role],
    pub(super) level: &'a [u8],
    /// Each slot's fictitious layout ([`gather_layouts`]).
    pub(super) layout: &'a [FictitiousLayout],
    pub(super) selfs: &'a SelfTerms,
    pub(super) scales: RouteScales,
}

impl Scan<'_> {
    /// The pair terms of a reference `i` of level `li` that evaluates at its own scale
    /// (`own_scale`) and has no coarser particle near it, without hydrostatic terms, with the
    /// gain tensor added to `gain` if `GAIN`: the standard kernel only, as [`Scan::route`]
    /// computes them (bitwise), in a loop of its own (most particles take it; through `route`
    /// they cost about half as much again). Returns the number density and whether every
    /// neighbour evaluates at its own scale too; `None` if a coarser level has a particle near
    /// `i` (then `route` it is).
    #[inline]
    pub(super) fn plain<const GAIN: bool>(
        &self,
        i: usize,
        li: usize,
        out: &mut BlockFill,
        gain: &mut DVec3,
        own_scale: &[bool],
    ) -> Option<(f64, bool)> {
        let (pos, bi) = (self.pos, self.binned[i]);
        for lj in li + 1..self.p.levels {
            // A coarser particle within the reach of a pair term: the general route. (Its
            // block is larger than the reach: most of those near an interface have none.)
            let RouteScale { reach_r, cells, .. } = self.scales[li][li][lj];
            if self.grid.any_in_block(lj, bi, cells) {
                let mut near = false;
                self.grid.for_each_on_level_near(lj, bi, cells, |j| near |= (pos[j] - pos[i]).length_squared() < reach_r * reach_r);
                if near {
                    return None;
                }
            }
        }
        let RouteScale { re_f, cells, inv_dc2, .. } = self.scales[li][li][li];
        let re2 = re_f * re_f;
        let xi = pos[i];
        // Summed in locals (the caller's gain is zero on entry: the same bits).
        let (mut sum, mut b, mut single) = (0.0, DVec3::ZERO, true);
        let role = self.role;
        let start = out.used;
        let m = self.candidates(i, li, cells, re2, out);
        // The terms of the candidates within `re_f`, compacted in place without a branch on
        // `w > 0`.
        let blk = &mut *out.blk;
        let (js, ws, gs) = (&mut blk.j[start..start + m], &mut blk.w[start..start + m], &mut blk.g[start..start + m]);
        // The weights first, in a pass of their own over the contiguous squared distances
        // (`standard_weight`), each distance kept in its entry's factor for the second pass.
        for (w, g) in ws.iter_mut().zip(gs.iter_mut()) {
            g.x = *w;
            *w = standard_weight(*w, re_f);
        }
        for w in ws.iter() {
            sum += *w;
        }
        let mut kept = 0;
        let mut d2 = f64::INFINITY;
        for e in 0..m {
            let (j, r2, w) = (js[e] as usize, gs[e].x, ws[e]);
            let r = pos[j] - xi;
            let g = standard_factor(r, r2, w);
            let within = w > 0.0;
            // Selects and `|`, not `&&` and `||`: no branch per pair (the same values).
            let r2_kept = if within { r2 } else { f64::INFINITY };
            d2 = if r2_kept < d2 { r2_kept } else { d2 };
            if GAIN && within && !role[j].is_ghost() {
                b += outer(r, g);
            }
            single &= own_scale[j] | !within;
            (js[kept], ws[kept], gs[kept]) = (j as u32, w, g);
            kept += within as usize;
        }
        out.used += kept;
        // Every pair here is on the slot's own level: one collision distance.
        out.slot_near = out.slot_near.min(d2 * inv_dc2);
        if GAIN {
            *gain += b;
        }
        Some((sum, single))
    }

    /// Writes the candidates of slot `i` on level `level` (within `cells` cells) whose
    /// current position is within `re2` (squared) of `i`'s, at `out.used` on: their slots in
    /// `j` and squared distances in `w`, in the scan's order, without moving `out.used`.
    /// Returns how many. No branch on the distance: every candidate is written and the end
    /// moves on only if it is within (as in `number_density_eq3`, where the branch, once the
    /// particles are disordered, cost as much as the rest of the loop).
    #[inline]
    fn candidates(&self, i: usize, level: usize, cells: u32, re2: f64, out: &mut BlockFill) -> usize {
        let (pos, xi) = (self.pos, self.pos[i]);
        let start = out.used;
        let mut m = 0;
        if cells <= REACH && self.level[i] as usize == level {
            // The slot's own cell and the 5 x 5 block around it (a wider block than `cells`
            // asks for holds no more candidates within `re2`, in the same order), into one
            // slice of the block sized for all of them, as the single-resolution loop does.
            let (rows, total) = self.grid.rows_around(self.cell[i]);
            out.reserve(total);
            let (js, ws) = (&mut out.blk.j[start..start + total], &mut out.blk.w[start..start + total]);
            for row in rows {
                m = scan_row(pos, i, xi, re2, row, js, ws, m);
            }
        } else {
            self.grid.rows_on_level_near(level, self.binned[i], cells, |row| {
                out.reserve(m + row.len());
                m = scan_row(pos, i, xi, re2, row, &mut out.blk.j[start..], &mut out.blk.w[start..], m);
            });
        }
        m
    }

    /// Adds `scale` times the pair terms of reference `i` (level `li`, split to level `lf`;
    /// not split when `lf == li`) to `out`, merging with terms already there for the same
    /// neighbour when `merge` is `Some((from, end))`: the terms of an earlier route of `i`,
    /// at `start..end`, of neighbours on levels `from` and coarser (a neighbour on a finer
    /// level has none to merge with, and is not looked for), and, if given, `scale` times its gain tensor over pressured
    /// neighbours (self pairs included) to `gain`; returns `scale` times its number density
    /// (self term included). The terms go straight into the block `out`, the reference's
    /// from `start` on; with the hydrostatic terms asked for, `h` into `out.h` and `hm` into
    /// `out.hj` (sorted out by the caller).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn route(
        &self,
        i: usize,
        li: usize,
        lf: usize,
        scale: f64,
        merge: Option<(usize, usize)>,
        out: &mut BlockFill,
        start: usize,
        mut gain: Option<&mut DVec3>,
    ) -> f64 {
        let (p, pos) = (&self.p, self.pos);
        let xi = pos[i];
        let hydrostatic = self.hydrostatic;
        let mut sum = 0.0;
        let alpha_i = self.scales[li][lf][lf].alpha_i;
        let layout_i = self.layout[i];
        for lj in lf..p.levels {
            let RouteScale { alpha_j, s_f, re_f, reach_r, cells, inv_dc2, .. } = self.scales[li][lf][lj];
            // No candidate of that level anywhere near (four look-ups).
            if !self.grid.any_in_block(lj, self.binned[i], cells) {
                continue;
            }
            if alpha_i == 1 && alpha_j == 1 && merge.is_none() {
                // Two unsplit particles of one scale (most pairs): the standard kernel, the
                // same arithmetic as `pair_term`'s; candidates first, then the terms in place
                // (as in `Scan::plain`).
                let re2 = re_f * re_f;
                let first = out.used;
                let m = self.candidates(i, lj, cells, re2, out);
                let blk = &mut *out.blk;
                // The weights first, as in `Scan::plain` (a weight of 0 adds nothing to the sum).
                for (w, g) in blk.w[first..first + m].iter_mut().zip(&mut blk.g[first..first + m]) {
                    g.x = *w;
                    *w = standard_weight(*w, re_f);
                }
                for w in &blk.w[first..first + m] {
                    sum += *w;
                }
                let mut kept = first;
                for e in first..first + m {
                    let (j, r2, w) = (blk.j[e] as usize, blk.g[e].x, blk.w[e]);
                    if w > 0.0 {
                        let r = pos[j] - xi;
                        let g = standard_factor(r, r2, w);
                        out.slot_near = out.slot_near.min(r2 * inv_dc2);
                        if let Some(b) = gain.as_deref_mut()
                            && !self.role[j].is_ghost()
                        {
                            *b += outer(r, g) * scale;
                        }
                        (blk.j[kept], blk.w[kept], blk.g[kept]) = (j as u32, w * scale, g * scale);
                        if hydrostatic {
                            (blk.h[kept], blk.hj[kept]) = (DVec2::ZERO, DVec2::ZERO);
                        }
                        kept += 1;
                    }
                }
                out.used = kept;
                continue;
            }
            // The candidates within the pair's reach first, without a branch per candidate
            // (`Scan::candidates`, at `out.used` on), then the terms of each in the scan's
            // order: an entry pushed goes at or before the candidate being read.
            let first = out.used;
            let m = self.candidates(i, lj, cells, reach_r * reach_r, out);
            for e in first..first + m {
                let (j, r2) = (out.blk.j[e] as usize, out.blk.w[e]);
                let t = pair_term(xi, (layout_i, alpha_i), pos[j], (self.layout[j], alpha_j), s_f, re_f, self.ghat, gain.is_some());
                if t.w > 0.0 {
                    out.slot_near = out.slot_near.min(r2 * inv_dc2);
                    sum += t.w;
                    if let Some(b) = gain.as_deref_mut()
                        && !self.role[j].is_ghost()
                    {
                        *b += t.b * scale;
                    }
                    let existing = match merge {
                        Some((from, end)) if lj >= from => out.blk.j[start..end].iter().position(|&k| k as usize == j).map(|e| start + e),
                        _ => None,
                    };
                    match existing {
                        Some(e) => {
                            let blk = &mut *out.blk;
                            blk.w[e] += t.w * scale;
                            blk.g[e] += t.g * scale;
                            if hydrostatic {
                                blk.h[e] += t.h * scale;
                                blk.hj[e] += t.hm * scale;
                            }
                        }
                        None => out.push(j, t.w * scale, t.g * scale, hydrostatic.then(|| (t.h * scale, t.hm * scale))),
                    }
                }
            }
        }
        if alpha_i > 1 {
            sum += self.selfs.self_n[layout_i as usize][alpha_i as usize];
            if let Some(b) = gain {
                let s = self.selfs.self_b[layout_i as usize][alpha_i as usize] * scale;
                *b += DVec3::new(s, 0.0, s);
            }
        }
        sum * scale
    }
}

/// Before [`number_density_mr`]: each slot's [`FictitiousLayout`], from its particle's
/// component, into `ParticleTable::layout` (the table is rebuilt every step; the walk in
/// binning order looks no particle up).
pub fn gather_layouts(particles: Query<(Entity, &FictitiousLayout)>, mut table: ResMut<ParticleTable>) {
    let t = &mut *table;
    t.layout.clear();
    t.layout.resize(t.len(), FictitiousLayout::Square);
    let (slot_of_query, entity_of_query, entity, out) = (&t.slot_of_query, &t.entity_of_query, &t.entity, &mut t.layout);
    if !walk_in_binning_order(slot_of_query, entity_of_query, particles.iter().map(|(e, l)| (e, *l)), |s, l| out[s] = l) {
        // Only if something changed the particle set within the step: slower but correct (a
        // slot whose particle is gone keeps the default layout; nothing writes it back).
        for (s, e) in entity.iter().enumerate() {
            if let Ok((_, l)) = particles.get(*e) {
                out[s] = *l;
            }
        }
    }
}

/// Slots per run of the split decisions' test of a whole run ([`Scan::block_far_from_finer`]):
/// consecutive slots are a strip of one level's cell rows, and a block's 256 span the width of
/// a level's window (the extended tank's far field: 20 m), so short runs, a metre or two
/// wide there, are the ones that lie clear of the finer levels.
pub(super) const FAR_RUN: usize = 32;

/// Number density of every fluid and wall particle with the multi-resolution pair terms, and
/// the step's pair list with the gradient factors.
pub fn number_density_mr(
    params: Res<MpsParams>,
    clock: Res<SimClock>,
    grid: Res<CellGrid>,
    selfs: Res<SelfTerms>,
    mut pairs: ResMut<PairList>,
    mut table: ResMut<ParticleTable>,
) {
    let p = *params;
    let ratio = p.re / p.l0;
    let margin = SKIN * p.re;
    let hydrostatic = p.fictitious_pressure == FictitiousPressure::Hydrostatic;
    let corrected = p.gradient_correction != GradientCorrection::Off;
    let correct_finest = p.gradient_correction == GradientCorrection::All;
    // The symmetric form with the correction keeps the two sides' hydrostatic terms apart.
    let split_h = corrected && hydrostatic && p.pressure_gradient == PressureGradientForm::Symmetric;
    let t = &mut *table;
    let blocks = t.len().div_ceil(BLOCK);
    pairs.blocks.resize_with(blocks, Default::default);
    t.scale_level.resize(t.len(), 0);
    t.split_weight.resize(t.len(), 0.0);
    t.blend_base.resize(t.len(), 0);
    t.gradient_gain.resize(t.len(), DVec3::ZERO);
    t.own_scale.resize(t.len(), true);
    t.single_scale.resize(t.len(), false);
    let (pos, role, level, binned, layout) = (&t.pos, &t.role, &t.level, &t.binned_at, &t.layout);
    let ghat = if hydrostatic { p.gravity * p.rho0 } else { DVec2::ZERO };
    let scales = route_scales(&p, &grid, margin);
    let scan = Scan { p, ratio, margin, ghat, hydrostatic, grid: &grid, pos, cell: &t.cell, binned, role, level, layout, selfs: &selfs, scales };
    // Who is split, and how: one pass over the slots (it reads positions only).
    let decisions = t.scale_level.par_chunks_mut(BLOCK).zip(t.split_weight.par_chunks_mut(BLOCK)).zip(t.blend_base.par_chunks_mut(BLOCK));
    decisions.zip(t.own_scale.par_chunks_mut(BLOCK)).enumerate().for_each(|(b, (((scale_out, weight_out), base_out), own_out))| {
        let mut far = false;
        for k in 0..scale_out.len() {
            let i = b * BLOCK + k;
            let l = level[i];
            if k % FAR_RUN == 0 {
                // A run of coarse slots far from every finer particle: none split (what
                // `decide` gives each of them, found once for the run).
                far = scan.block_far_from_finer(i..(i + FAR_RUN).min(b * BLOCK + scale_out.len()));
            }
            // The finest level is never split (what `decide` gives it, without its set-up:
            // most slots are fine ones).
            (scale_out[k], weight_out[k], base_out[k]) = if role[i].is_ghost() {
                (l, 1.0, l)
            } else if l == 0 {
                (0, 0.0, 0)
            } else if far {
                (l, 0.0, l)
            } else {
                scan.decide(i)
            };
            own_out[k] = role[i].is_ghost() || (weight_out[k], scale_out[k], base_out[k]) == (0.0, l, l);
        }
    });
    let (scale_level, split_weight, blend_base, own_scale) = (&t.scale_level, &t.split_weight, &t.blend_base, &t.own_scale);
    // Per-level time steps: which slots evaluate this step (`systems::per_level`).
    if p.time_stepping == TimeStepping::PerLevel {
        let step = clock.step;
        t.active.clear();
        t.active.resize(t.len(), false);
        t.active.par_chunks_mut(BLOCK).enumerate().for_each(|(b, out)| {
            for (k, a) in out.iter_mut().enumerate() {
                let i = b * BLOCK + k;
                let li = level[i] as usize;
                // Walls (and ghosts, which only lend number density) are never held: a wall's
                // pressure must answer the water coming at it at once.
                *a = li == 0 || role[i] != Role::Fluid || step.is_multiple_of(p.spacing_ratio[li] as u64) || !own_scale[i];
            }
        });
        // The limiter: the unsplit neighbours of every coarse particle evaluated at another
        // scale (split or blended), and of every coarse wall particle, evaluate too, so that
        // the water next to a wall never holds its terms (nor skips the collision model,
        // whose reference particles are the evaluating ones). Nothing to do on the steps
        // where every level evaluates. The marks are collected in parallel and set after
        // (setting a flag twice is setting it once: the same result in any order).
        let all_evaluate = (1..p.levels).all(|l| step.is_multiple_of(p.spacing_ratio[l] as u64));
        if !all_evaluate {
            let marks: Vec<Vec<u32>> = (0..t.len().div_ceil(BLOCK))
                .into_par_iter()
                .map(|b| {
                    let mut out = Vec::new();
                    for k in b * BLOCK..((b + 1) * BLOCK).min(level.len()) {
                        if level[k] > 0 && !role[k].is_ghost() && (!own_scale[k] || role[k] != Role::Fluid) {
                            scan.mark_neighbours(k, &mut out);
                        }
                    }
                    out
                })
                .collect();
            for j in marks.into_iter().flatten() {
                t.active[j as usize] = true;
            }
        }
    } else {
        t.active.clear();
    }
    let active = &t.active;
    let outputs = t.n.par_chunks_mut(BLOCK).zip(t.gradient_gain.par_chunks_mut(BLOCK)).zip(t.single_scale.par_chunks_mut(BLOCK));
    pairs.blocks.par_iter_mut().zip(outputs).enumerate().for_each(|(b, (blk, ((n_out, gain_out), single_out)))| {
        let mut out = BlockFill::new(blk, b * BLOCK, hydrostatic);
        for (k, n_i) in n_out.iter_mut().enumerate() {
            let i = b * BLOCK + k;
            single_out[k] = false;
            if !active.is_empty() && !active[i] {
                // Held: `per_level::restore_held_terms` gives it its last evaluation's terms.
                out.end_slot();
                continue;
            }
            *n_i = 0.0;
            if role[i].is_ghost() {
                out.end_slot();
                continue;
            }
            let li = level[i] as usize;
            let (lf, lambda, base) = (scale_level[i] as usize, split_weight[i], blend_base[i] as usize);
            let start = out.used;
            let mut n = 0.0;
            // The gain is needed only where the correction can apply: coarse fluid.
            let mut gain = DVec3::ZERO;
            let wants_gain = corrected && (li > 0 || correct_finest) && role[i] == Role::Fluid;
            let plain = match (own_scale[i] && !hydrostatic, wants_gain) {
                (false, _) => None,
                (true, false) => scan.plain::<false>(i, li, &mut out, &mut gain, own_scale),
                (true, true) => scan.plain::<true>(i, li, &mut out, &mut gain, own_scale),
            };
            if let Some((sum, single)) = plain {
                n = sum;
                single_out[k] = single;
            } else if lambda < 1.0 {
                n += scan.route(i, li, base, 1.0 - lambda, None, &mut out, start, wants_gain.then_some(&mut gain));
            }
            if lambda > 0.0 {
                // A blended slot merges its split terms with those of the route just taken
                // (levels `base` and coarser).
                let merge = (lambda < 1.0).then_some((base, out.used));
                n += scan.route(i, li, lf, lambda, merge, &mut out, start, wants_gain.then_some(&mut gain));
            }
            *n_i = n;
            gain_out[k] = gain;
            // h and hm as the pressure gradient wants them: both parts apart (`split_h`:
            // the reference's offsets' part in `h`, the neighbour's in `hj`), or the form's one
            // in `h` (`hj` is then dropped when the block is finished).
            let end = out.used;
            if split_h {
                for e in start..end {
                    out.blk.h[e] -= out.blk.hj[e];
                }
            } else if hydrostatic && p.pressure_gradient == PressureGradientForm::MinimumPressure {
                let blk = &mut *out.blk;
                blk.h[start..end].copy_from_slice(&blk.hj[start..end]);
            }
            out.end_slot();
        }
        out.finish(split_h);
    });
}
