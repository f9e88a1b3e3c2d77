//! Multi-resolution interactions (paper sec. 3, Eqs. 9-16): number density and pressure
//! gradient between particles of different sizes, by splitting the larger particle of a pair
//! into fictitious particles of the smaller size.
//!
//! A particle of spacing `s` split to spacing `s_f` (`alpha = s / s_f`, an integer) stands for
//! `alpha^2` fictitious particles at offsets `((k + 1/2) - alpha/2) s_f` in x and in y around it:
//! the fine lattice that it covers. They carry the host's state and are never stored.
//!
//! For a reference particle `i` of spacing `s_i`:
//!
//! - **`s_f(i)`** is the smallest spacing among `i` and the finer particles within `i`'s own
//!   kernel radius `re_i` (the paper's "neighbours"), or within `re_f + (s_i - s_f)/sqrt(2)`,
//!   the largest host distance at which a fictitious particle of `i` is within the finer
//!   kernel, where that is larger. With `coarse_split: Always` it is the finest spacing for
//!   every particle.
//! - **Not split** (`s_f = s_i`): a neighbour of the same size interacts through the standard
//!   kernel (scenarios 1 and 2, Eqs. 13 and 14); a larger neighbour `j` through the **sum** over
//!   its fictitious particles, `w3 = sum_m w(|r_m - r_i|, re_i)` (scenario 3, Eq. 9; Eq. 12).
//! - **Split** (`s_f < s_i`, scenario 4): `i` is split to `s_f` and so is every neighbour larger
//!   than `s_f`; a pair term is the **mean** over `i`'s fictitious particles of the sum over the
//!   neighbour's, `w4 = (1/alpha_i^2) sum_k sum_m w(|r_m - r_k|, re_f)` (Eq. 10 for a small
//!   neighbour, Eq. 11 for a large one), and `n_i` adds the self term of Eq. 16,
//!   `(1/alpha_i^2) sum_k sum_{m != k} w(|r_m - r_k|, re_f)` (Eq. 15).
//! - The **pressure gradient** (sec. 3.3) multiplies each kernel term by its own
//!   `(r_m - r_k) / |r_m - r_k|^2` and by the pair's pressure factor (`P_j - Phat_i` or
//!   `P_i + P_j`, with the hosts' pressures), with the same `d / n0`. The geometric part
//!   `g_ij = (1/alpha_i^2) sum r_mk w / r_mk^2` is stored with the pair; the self term's
//!   gradient vanishes by symmetry.
//!
//! - **Gradient correction** (`GradientCorrection::Coarse`, not in the paper): the gain of a
//!   particle's gradient on a linear field, `B_i = (d/n0) sum r_mk (x) r_mk w / r_mk^2` over the
//!   same fictitious pairs (with Eq. 16's self pairs, so that `B_i = I` on any lattice), is
//!   accumulated with the pair terms; a coarse fluid particle away from the free surface
//!   multiplies its side of every pair term by `C_i = B_i^-1` ([`gradient_correction_matrix`]),
//!   `(P_i C_i + P_j C_j) g_ij` in the symmetric form, so that pair forces stay equal and
//!   opposite.
//!
//! With more than two levels, each pair interacts at the scale `s_f(i)`, so a level meets a
//! level two steps finer through the splitting to the finer one, as two levels do. Wall and
//! ghost particles are on the finest level unless `tank.coarse_walls` puts them on a coarser
//! one; they take part in the pair terms as fluid particles of their level do.
//!
//! **Evaluation** (issue 13; the sums above, bitwise as they were): the split decisions are
//! taken in one pass before the pair terms ([`Scan::decide`]); a block of cells with no
//! particle of a level is skipped after four look-ups in the grid's per-level summed-area
//! table ([`CellGrid::any_in_block`]), so that a coarse particle far from finer ones does not
//! scan for them; two unsplit particles of one scale take the standard kernel straight into
//! the pair arrays, and a slot whose neighbourhood holds nothing else takes it in a loop of its
//! own ([`Scan::plain`]), which also says whether the balancing of interface forces can skip
//! it (`ParticleTable::single_scale`); the constants of each route are computed once per
//! step. With per-level time steps ([`crate::systems::per_level`]) the slots that hold their
//! terms this step are skipped.

use crate::components::Role;
use crate::kernel::weight;
use crate::neighbours::{BLOCK, CellGrid, PairBlock, PairList, ParticleTable, SKIN};
use crate::operators::{gradient_prefactor, pressure_offset};
use crate::params::MpsParams;
use crate::params::SimClock;
use crate::scene::{CoarseSplit, FictitiousPressure, GradientCorrection, MAX_LEVELS, PressureGradientForm, TimeStepping};
use bevy_ecs::prelude::*;
use glam::{DMat2, DVec2, DVec3};
use rayon::prelude::*;
use std::f64::consts::FRAC_1_SQRT_2;

/// Offsets of the `alpha^2` fictitious particles of spacing `s` of a host `alpha s` wide.
#[inline]
pub fn fictitious_offsets(alpha: u32, s: f64) -> impl Iterator<Item = DVec2> {
    let half = 0.5 * alpha as f64;
    (0..alpha).flat_map(move |ky| (0..alpha).map(move |kx| DVec2::new((kx as f64 + 0.5 - half) * s, (ky as f64 + 0.5 - half) * s)))
}

/// The self term of Eq. 16 for a host split into `alpha^2` fictitious particles, with the
/// kernel radius `kernel_ratio` fictitious spacings: `(1/alpha^2) sum_k sum_{m != k} w`.
pub fn self_number_density(alpha: u32, kernel_ratio: f64) -> f64 {
    self_pair_mean(alpha, |r| weight(r.length(), kernel_ratio))
}

/// `(1/alpha^2) sum_k sum_{m != k} f(r_mk)` over the self pairs of a host split into `alpha^2`
/// fictitious particles of unit spacing, `r_mk = o_m - o_k`.
fn self_pair_mean(alpha: u32, f: impl Fn(DVec2) -> f64) -> f64 {
    let offs: Vec<DVec2> = fictitious_offsets(alpha, 1.0).collect();
    let mut sum = 0.0;
    for (k, a) in offs.iter().enumerate() {
        for (m, b) in offs.iter().enumerate() {
            if k != m {
                sum += f(*b - *a);
            }
        }
    }
    sum / (alpha * alpha) as f64
}

/// One pair's terms: number density `w`, gradient factor `g` (see the module docs), `b` the
/// gain tensor `(1/alpha_i^2) sum r_mk (x) r_mk w / r_mk^2` as (xx, xy, yy) (only when asked
/// for), and `h`,
/// the pressure-gradient term of the fictitious particles' hydrostatic offsets
/// `(1/alpha_i^2) sum (ghat . o_k + ghat . o_m) r_mk w / r_mk^2` (`o` the fictitious offsets,
/// `ghat = rho0 g`), used only with `FictitiousPressure::Hydrostatic`; `hm` the same with
/// `ghat . o_m` alone, for the minimum-pressure form.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairTerm {
    /// Number density contribution.
    pub w: f64,
    /// Gradient factor.
    pub g: DVec2,
    /// Hydrostatic term for the symmetric form, Pa/m.
    pub h: DVec2,
    /// Hydrostatic term for the minimum-pressure form, Pa/m.
    pub hm: DVec2,
    /// Gain tensor (xx, xy, yy), dimensionless.
    pub b: DVec3,
}

/// `r (x) g` for `g` parallel to `r`, as (xx, xy, yy).
#[inline]
fn outer(r: DVec2, g: DVec2) -> DVec3 {
    DVec3::new(r.x * g.x, r.x * g.y, r.y * g.y)
}

/// The terms of one pair: reference at `xi` split into `alpha_i^2` (1: not split) fictitious
/// particles of spacing `s_f`, neighbour at `xj` split into `alpha_j^2`, kernel radius `re_f`;
/// `ghat = rho0 g`, Pa/m, for the hydrostatic terms `h` and `hm`, or zero when they are not
/// wanted (then two hosts split alike take a faster route with the same sums); `gain`: whether
/// to sum the gain tensor `b`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn pair_term(xi: DVec2, alpha_i: u32, xj: DVec2, alpha_j: u32, s_f: f64, re_f: f64, ghat: DVec2, gain: bool) -> PairTerm {
    if alpha_i == 1 && alpha_j == 1 {
        let r = xj - xi;
        let r2 = r.length_squared();
        let w = weight(r2.sqrt(), re_f);
        let g = if w > 0.0 { r * (w / r2) } else { DVec2::ZERO };
        return PairTerm { w, g, b: if gain { outer(r, g) } else { DVec3::ZERO }, ..Default::default() };
    }
    let mut t = PairTerm::default();
    if alpha_i == alpha_j && ghat == DVec2::ZERO {
        // Both split alike: the alpha^4 fictitious pairs depend only on the difference of
        // their offsets, (2 alpha - 1)^2 distinct values with multiplicities
        // (alpha - |dx|)(alpha - |dy|): 9 kernel evaluations instead of 16 for alpha = 2.
        let a = alpha_i as i32;
        let d = xj - xi;
        for dy in 1 - a..a {
            for dx in 1 - a..a {
                let r = d + DVec2::new(dx as f64 * s_f, dy as f64 * s_f);
                let r2 = r.length_squared();
                if r2 > 0.0 && r2 < re_f * re_f {
                    let m = ((a - dx.abs()) * (a - dy.abs())) as f64;
                    let w = weight(r2.sqrt(), re_f) * m;
                    let gr = r * (w / r2);
                    t.w += w;
                    t.g += gr;
                    if gain {
                        t.b += outer(r, gr);
                    }
                }
            }
        }
        let mean = 1.0 / (alpha_i * alpha_i) as f64;
        return PairTerm { w: t.w * mean, g: t.g * mean, b: t.b * mean, ..Default::default() };
    }
    let hydrostatic = ghat != DVec2::ZERO;
    for ok in fictitious_offsets(alpha_i, s_f) {
        let xk = xi + ok;
        for om in fictitious_offsets(alpha_j, s_f) {
            let r = xj + om - xk;
            let r2 = r.length_squared();
            if r2 > 0.0 && r2 < re_f * re_f {
                let w = weight(r2.sqrt(), re_f);
                let gr = r * (w / r2);
                t.w += w;
                t.g += gr;
                if gain {
                    t.b += outer(r, gr);
                }
                if hydrostatic {
                    t.h += gr * (ghat.dot(ok) + ghat.dot(om));
                    t.hm += gr * ghat.dot(om);
                }
            }
        }
    }
    let mean = 1.0 / (alpha_i * alpha_i) as f64;
    PairTerm { w: t.w * mean, g: t.g * mean, h: t.h * mean, hm: t.hm * mean, b: t.b * mean }
}

/// The self pairs' part of the gain tensor of a host split into `alpha^2` fictitious particles,
/// `(1/alpha^2) sum_k sum_{m != k} (r_mk (x) r_mk) w / r_mk^2`: by the square's symmetry a
/// multiple of the identity, returned as its diagonal value. In the symmetric form these pairs
/// add nothing to the gradient directly (their terms cancel), but the missing own fictitious
/// neighbours leave `2 P_k sum_m g_mk` on each fictitious particle, which carries this gain.
pub fn self_gain(alpha: u32, kernel_ratio: f64) -> f64 {
    self_pair_mean(alpha, |r| {
        let r2 = r.length_squared();
        r.x * r.x / r2 * weight(r2.sqrt(), kernel_ratio)
    })
}

/// Eq. 16's self terms for every possible split ratio, and the kernel ratio.
#[derive(Resource, Clone, Debug)]
pub struct SelfTerms {
    /// `self_n[alpha]`, for alpha up to 16.
    pub self_n: Vec<f64>,
    /// `self_b[alpha]`: [`self_gain`], for alpha up to 16.
    pub self_b: Vec<f64>,
}

impl SelfTerms {
    /// Self terms for a kernel radius of `kernel_ratio` spacings.
    pub fn new(kernel_ratio: f64) -> Self {
        let of = |f: fn(u32, f64) -> f64| (0..=16).map(|a| if a < 2 { 0.0 } else { f(a, kernel_ratio) }).collect();
        Self { self_n: of(self_number_density), self_b: of(self_gain) }
    }
}

/// Rounded ratio of two levels' spacings, `alpha` (an integer by validation).
#[inline]
fn level_ratio(p: &MpsParams, coarse: usize, fine: usize) -> u32 {
    let (c, f) = (p.spacing_ratio[coarse], p.spacing_ratio[fine]);
    (2 * c + f) / (2 * f)
}

/// The constants of one route, reference level `li` split to `lf`, neighbours on `lj`.
#[derive(Clone, Copy, Debug, Default)]
struct RouteScale {
    /// Fictitious particles per side of the reference (1: not split).
    alpha_i: u32,
    /// Fictitious particles per side of the neighbour.
    alpha_j: u32,
    /// Spacing the pair is evaluated at, m.
    s_f: f64,
    /// Kernel radius at that spacing, m.
    re_f: f64,
    /// Largest host distance at which the pair's (fictitious) particles meet, m.
    reach_r: f64,
    /// Cells of level `lj`'s grid to scan on each side.
    cells: u32,
}

/// [`RouteScale`] of every `(li, lf, lj)` with `lf <= li` and `lf <= lj`, indexed `[li][lf][lj]`.
type RouteScales = [[[RouteScale; MAX_LEVELS]; MAX_LEVELS]; MAX_LEVELS];

#[allow(clippy::needless_range_loop, reason = "the three indices are levels, used as values too")]
fn route_scales(p: &MpsParams, grid: &CellGrid, margin: f64) -> RouteScales {
    let mut out = RouteScales::default();
    let ratio = p.re / p.l0;
    for li in 0..p.levels {
        for lf in 0..=li {
            for lj in lf..p.levels {
                let (si, sj, s_f) = (p.spacing(li as u8), p.spacing(lj as u8), p.spacing(lf as u8));
                let re_f = ratio * s_f;
                let reach_r = re_f + ((si - s_f) + (sj - s_f)) * FRAC_1_SQRT_2;
                let cells = ((reach_r + margin) / grid.levels[lj].cell).ceil() as u32;
                out[li][lf][lj] = RouteScale { alpha_i: level_ratio(p, li, lf), alpha_j: level_ratio(p, lj, lf), s_f, re_f, reach_r, cells };
            }
        }
    }
    out
}

/// The standard kernel's terms of two unsplit particles of one scale, `r = r_j - r_i`:
/// `(w, r w / r^2)` where `w > 0` within `re_f` (`re2 = re_f^2`), `None` beyond. The one
/// arithmetic of [`Scan::plain`] and of the same-scale pairs of [`Scan::route`], so that the
/// two give the same bits.
#[inline]
fn standard_term(r: DVec2, re_f: f64, re2: f64) -> Option<(f64, DVec2)> {
    let r2 = r.length_squared();
    if r2 >= re2 {
        return None;
    }
    let w = weight(r2.sqrt(), re_f);
    (w > 0.0).then(|| (w, r * (w / r2)))
}

/// Appends one pair's terms to a block: neighbour `j`, weight `w`, gradient factor `g`, and with
/// the hydrostatic terms `(h, hm)` (`hm` kept in `hj` until the caller sorts them out).
#[inline]
fn push_pair(out: &mut PairBlock, j: usize, w: f64, g: DVec2, hydrostatic: Option<(DVec2, DVec2)>) {
    out.j.push(j as u32);
    out.w.push(w);
    out.g.push(g);
    if let Some((h, hm)) = hydrostatic {
        out.h.push(h);
        out.hj.push(hm);
    }
}

/// What one reference particle's pair scan needs.
struct Scan<'a> {
    p: MpsParams,
    ratio: f64,
    margin: f64,
    ghat: DVec2,
    /// Whether the hydrostatic terms are kept (`FictitiousPressure::Hydrostatic`).
    hydrostatic: bool,
    grid: &'a CellGrid,
    pos: &'a [DVec2],
    binned: &'a [DVec2],
    role: &'a [Role],
    level: &'a [u8],
    selfs: &'a SelfTerms,
    scales: RouteScales,
}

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
    fn decide(&self, i: usize) -> (u8, f64, u8) {
        let (p, pos, grid, ratio, margin) = (&self.p, self.pos, self.grid, self.ratio, self.margin);
        let (li, xi, bi) = (self.level[i] as usize, pos[i], self.binned[i]);
        let si = p.spacing(li as u8);
        let blend = if p.coarse_split == CoarseSplit::Blended { si } else { 0.0 };
        let finest_to_search = if p.coarse_split == CoarseSplit::Always { 0 } else { li };
        // Split radius towards level lj, and the squared distance to its nearest particle
        // among those within `reach` (exact beyond the split radius; nearer than it, only
        // known to be nearer: fully split whatever the exact distance).
        let split_radius = |lj: usize| {
            let sj = p.spacing(lj as u8);
            (ratio * si).max(ratio * sj + (si - sj) * FRAC_1_SQRT_2)
        };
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

    /// Collects in `active` every non-ghost slot of the levels from 1 to `k`'s own that lies
    /// within the reach of its own-scale pair terms from slot `k` (`re_j + (s_k - s_j)/sqrt 2`): the
    /// unsplit particles that have `k`, evaluated at another scale, among their neighbours.
    fn mark_neighbours(&self, k: usize, active: &mut Vec<u32>) {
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

    /// The pair terms of a reference `i` of level `li` that evaluates at its own scale
    /// (`own_scale`) and has no coarser particle near it, without hydrostatic terms, with the
    /// gain tensor added to `gain` if `GAIN`: the standard kernel only, as [`Scan::route`]
    /// computes them (bitwise), in a loop of its own (most particles take it; through `route`
    /// they cost about half as much again). Returns the number density and whether every
    /// neighbour evaluates at its own scale too; `None` if a coarser level has a particle near
    /// `i` (then `route` it is).
    #[inline]
    fn plain<const GAIN: bool>(&self, i: usize, li: usize, out: &mut PairBlock, gain: &mut DVec3, own_scale: &[bool]) -> Option<(f64, bool)> {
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
        let RouteScale { re_f, cells, .. } = self.scales[li][li][li];
        let re2 = re_f * re_f;
        let xi = pos[i];
        // Summed in locals (the caller's gain is zero on entry: the same bits).
        let (mut sum, mut b, mut single) = (0.0, DVec3::ZERO, true);
        let role = self.role;
        self.grid.for_each_on_level_near(li, bi, cells, |j| {
            let r = pos[j] - xi;
            if j != i
                && let Some((w, g)) = standard_term(r, re_f, re2)
            {
                sum += w;
                if GAIN && !role[j].is_ghost() {
                    b += outer(r, g);
                }
                single &= own_scale[j];
                out.j.push(j as u32);
                out.w.push(w);
                out.g.push(g);
            }
        });
        if GAIN {
            *gain += b;
        }
        Some((sum, single))
    }

    /// Adds `scale` times the pair terms of reference `i` (level `li`, split to level `lf`;
    /// not split when `lf == li`) to `out`, merging with terms already there for the same
    /// neighbour when `merge`, and, if given, `scale` times its gain tensor over pressured
    /// neighbours (self pairs included) to `gain`; returns `scale` times its number density
    /// (self term included). The terms go straight into the block `out`, the reference's
    /// from `start` on; with the hydrostatic terms asked for, `h` into `out.h` and `hm` into
    /// `out.hj` (sorted out by the caller).
    #[allow(clippy::too_many_arguments)]
    fn route(&self, i: usize, li: usize, lf: usize, scale: f64, merge: bool, out: &mut PairBlock, start: usize, mut gain: Option<&mut DVec3>) -> f64 {
        let (p, pos) = (&self.p, self.pos);
        let xi = pos[i];
        let hydrostatic = self.hydrostatic;
        let mut sum = 0.0;
        let alpha_i = self.scales[li][lf][lf].alpha_i;
        for lj in lf..p.levels {
            let RouteScale { alpha_j, s_f, re_f, reach_r, cells, .. } = self.scales[li][lf][lj];
            // No candidate of that level anywhere near (four look-ups).
            if !self.grid.any_in_block(lj, self.binned[i], cells) {
                continue;
            }
            if alpha_i == 1 && alpha_j == 1 && !merge {
                // Two unsplit particles of one scale (most pairs): the standard kernel, the
                // same arithmetic as `pair_term`'s, written straight into the arrays.
                let re2 = re_f * re_f;
                self.grid.for_each_on_level_near(lj, self.binned[i], cells, |j| {
                    let r = pos[j] - xi;
                    if j != i
                        && let Some((w, g)) = standard_term(r, re_f, re2)
                    {
                        sum += w;
                        if let Some(b) = gain.as_deref_mut()
                            && !self.role[j].is_ghost()
                        {
                            *b += outer(r, g) * scale;
                        }
                        push_pair(out, j, w * scale, g * scale, hydrostatic.then_some((DVec2::ZERO, DVec2::ZERO)));
                    }
                });
                continue;
            }
            self.grid.for_each_on_level_near(lj, self.binned[i], cells, |j| {
                if j == i || (pos[j] - xi).length_squared() >= reach_r * reach_r {
                    return;
                }
                let t = pair_term(xi, alpha_i, pos[j], alpha_j, s_f, re_f, self.ghat, gain.is_some());
                if t.w > 0.0 {
                    sum += t.w;
                    if let Some(b) = gain.as_deref_mut()
                        && !self.role[j].is_ghost()
                    {
                        *b += t.b * scale;
                    }
                    let existing = if merge { out.j[start..].iter().position(|&k| k as usize == j).map(|e| start + e) } else { None };
                    match existing {
                        Some(e) => {
                            out.w[e] += t.w * scale;
                            out.g[e] += t.g * scale;
                            if hydrostatic {
                                out.h[e] += t.h * scale;
                                out.hj[e] += t.hm * scale;
                            }
                        }
                        None => push_pair(out, j, t.w * scale, t.g * scale, hydrostatic.then(|| (t.h * scale, t.hm * scale))),
                    }
                }
            });
        }
        if alpha_i > 1 {
            sum += self.selfs.self_n[alpha_i as usize];
            if let Some(b) = gain {
                let s = self.selfs.self_b[alpha_i as usize] * scale;
                *b += DVec3::new(s, 0.0, s);
            }
        }
        sum * scale
    }
}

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
    let corrected = p.gradient_correction == GradientCorrection::Coarse;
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
    let (pos, role, level, binned) = (&t.pos, &t.role, &t.level, &t.binned_at);
    let ghat = if hydrostatic { p.gravity * p.rho0 } else { DVec2::ZERO };
    let scales = route_scales(&p, &grid, margin);
    let scan = Scan { p, ratio, margin, ghat, hydrostatic, grid: &grid, pos, binned, role, level, selfs: &selfs, scales };
    // Who is split, and how: one pass over the slots (it reads positions only).
    let decisions = t.scale_level.par_chunks_mut(BLOCK).zip(t.split_weight.par_chunks_mut(BLOCK)).zip(t.blend_base.par_chunks_mut(BLOCK));
    decisions.zip(t.own_scale.par_chunks_mut(BLOCK)).enumerate().for_each(|(b, (((scale_out, weight_out), base_out), own_out))| {
        for k in 0..scale_out.len() {
            let i = b * BLOCK + k;
            let l = level[i];
            (scale_out[k], weight_out[k], base_out[k]) = if role[i].is_ghost() { (l, 1.0, l) } else { scan.decide(i) };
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
        blk.first = b * BLOCK;
        blk.offsets.clear();
        blk.j.clear();
        blk.w.clear();
        blk.g.clear();
        blk.h.clear();
        blk.hj.clear();
        blk.offsets.push(0);
        for (k, n_i) in n_out.iter_mut().enumerate() {
            let i = blk.first + k;
            single_out[k] = false;
            if !active.is_empty() && !active[i] {
                // Held: `per_level::restore_held_terms` gives it its last evaluation's terms.
                blk.offsets.push(blk.j.len() as u32);
                continue;
            }
            *n_i = 0.0;
            if role[i].is_ghost() {
                blk.offsets.push(blk.j.len() as u32);
                continue;
            }
            let li = level[i] as usize;
            let (lf, lambda, base) = (scale_level[i] as usize, split_weight[i], blend_base[i] as usize);
            let start = blk.j.len();
            let mut n = 0.0;
            // The gain is needed only where the correction can apply: coarse fluid.
            let mut gain = DVec3::ZERO;
            let wants_gain = corrected && li > 0 && role[i] == Role::Fluid;
            let plain = match (own_scale[i] && !hydrostatic, wants_gain) {
                (false, _) => None,
                (true, false) => scan.plain::<false>(i, li, blk, &mut gain, own_scale),
                (true, true) => scan.plain::<true>(i, li, blk, &mut gain, own_scale),
            };
            if let Some((sum, single)) = plain {
                n = sum;
                single_out[k] = single;
            } else if lambda < 1.0 {
                n += scan.route(i, li, base, 1.0 - lambda, false, blk, start, wants_gain.then_some(&mut gain));
            }
            if lambda > 0.0 {
                n += scan.route(i, li, lf, lambda, lambda < 1.0, blk, start, wants_gain.then_some(&mut gain));
            }
            *n_i = n;
            gain_out[k] = gain;
            // h and hm as the pressure gradient wants them: both parts apart (`split_h`:
            // the reference's offsets' part in `h`, the neighbour's in `hj`), or the form's one.
            if split_h {
                for e in start..blk.j.len() {
                    blk.h[e] -= blk.hj[e];
                }
            } else if hydrostatic {
                if p.pressure_gradient == PressureGradientForm::MinimumPressure {
                    blk.h[start..].copy_from_slice(&blk.hj[start..]);
                }
                blk.hj.truncate(start);
            }
            blk.offsets.push(blk.j.len() as u32);
        }
    });
}

/// Makes the gradient's pair factors momentum-conserving where the two particles of a pair
/// evaluate it at different scales (a split coarse particle and an unsplit one of the same
/// level: Eq. 11 on one side, scenario 1 on the other). There the paper's pair forces are not
/// equal and opposite (10 % apart on the axis of a 2 l0 pair) and still water gains energy at
/// the boundary between split and unsplit particles. Both sides get the mass-weighted
/// antisymmetric part, `g_ij <- (g_ij - (m_j/m_i) g_ji) / 2`, masses going as spacing^2. Pairs
/// evaluated at the same scale on both sides (every fine-coarse pair: Eqs. 9 and 10 sum the
/// same fictitious pairs) already balance and are left alone. Scheduled unless the scene asks
/// for `interface_forces: Paper` (see docs/method-choices.md).
pub fn symmetrize_pair_forces(params: Res<MpsParams>, mut pairs: ResMut<PairList>, table: Res<ParticleTable>) {
    let p = *params;
    let t = &*table;
    // How each slot evaluated its pair terms.
    let scale_of = |i: usize| (t.split_weight[i], t.scale_level[i], t.blend_base[i]);
    let snapshot = &*pairs;
    // Only the pairs evaluated differently on the two sides change: collect them, then write.
    let updates: Vec<Vec<(u32, DVec2)>> = snapshot
        .blocks
        .par_iter()
        .map(|blk| {
            let mut changed = Vec::new();
            for k in 0..blk.offsets.len() - 1 {
                let i = blk.first + k;
                // Most slots: every neighbour evaluated alike, at the slot's own scale.
                if t.single_scale[i] {
                    continue;
                }
                let own = scale_of(i);
                for e in blk.offsets[k] as usize..blk.offsets[k + 1] as usize {
                    let j = blk.j[e] as usize;
                    // Ghost pairs take no part in the gradient (sec. 2.5): their factor is
                    // never read, so it is left as it is.
                    if t.role[j].is_ghost() || scale_of(j) == own {
                        continue;
                    }
                    let mass_ratio = (p.spacing(t.level[j]) / p.spacing(t.level[i])).powi(2);
                    let jb = &snapshot.blocks[j / BLOCK];
                    let jk = j % BLOCK;
                    let (a, b) = (jb.offsets[jk] as usize, jb.offsets[jk + 1] as usize);
                    let g_ji = jb.j[a..b].iter().position(|&x| x as usize == i).map_or(DVec2::ZERO, |q| jb.g[a + q]);
                    changed.push((e as u32, 0.5 * (blk.g[e] - g_ji * mass_ratio)));
                }
            }
            changed
        })
        .collect();
    for (blk, changed) in pairs.blocks.iter_mut().zip(updates) {
        for (e, g) in changed {
            blk.g[e as usize] = g;
        }
    }
}

/// Smallest eigenvalue of the gain matrix below which a coarse particle's gradient is left
/// uncorrected: its neighbourhood is cut (a wall's ghost layers, which take no part in the
/// gradient, or a free surface nearby), and there the symmetric form's one-sided sum is what
/// keeps particles off the wall and the surface.
pub const CORRECTION_FROM: f64 = 0.5;
/// Smallest eigenvalue from which the correction is applied in full; between the two it is
/// blended in by a smoothstep, so that a particle's force does not jump as its neighbourhood
/// fills. Coarse particles inside still water have 0.79-0.96 (still_water_mr.ron at 2 s).
pub const CORRECTION_FULL: f64 = 0.8;

/// The correction matrix of every slot (`GradientCorrection::Coarse`): for a fluid particle
/// of a coarser level, not on the free surface, `C = I + s (B^-1 - I)` with `B` its gain matrix
/// (`(d/n0) * ParticleTable::gradient_gain`) and `s` a smoothstep of `B`'s smallest eigenvalue
/// from [`CORRECTION_FROM`] to [`CORRECTION_FULL`]; the identity elsewhere.
pub fn gradient_correction_matrix(params: Res<MpsParams>, mut table: ResMut<ParticleTable>) {
    let scale = gradient_prefactor(params.n0);
    let t = &mut *table;
    t.gradient_correction.resize(t.len(), DMat2::IDENTITY);
    let (role, level, surface, gain, active) = (&t.role, &t.level, &t.free_surface, &t.gradient_gain, &t.active);
    t.gradient_correction.par_chunks_mut(BLOCK).enumerate().for_each(|(b, out)| {
        for (k, c) in out.iter_mut().enumerate() {
            let i = b * BLOCK + k;
            if !active.is_empty() && !active[i] {
                // Held (per-level time steps): the matrix of its last evaluation.
                continue;
            }
            *c = DMat2::IDENTITY;
            if role[i] != Role::Fluid || level[i] == 0 || surface[i] {
                continue;
            }
            let g = gain[i] * scale;
            let (xx, xy, yy) = (g.x, g.y, g.z);
            let lambda_min = 0.5 * (xx + yy) - (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt();
            let x = ((lambda_min - CORRECTION_FROM) / (CORRECTION_FULL - CORRECTION_FROM)).clamp(0.0, 1.0);
            let s = x * x * (3.0 - 2.0 * x);
            if s > 0.0 {
                let inverse = DMat2::from_cols(DVec2::new(xx, xy), DVec2::new(xy, yy)).inverse();
                *c = DMat2::IDENTITY + (inverse - DMat2::IDENTITY) * s;
            }
        }
    });
}

/// Pressure gradient of every fluid particle with the multi-resolution pair terms, and with
/// the coarse levels' correction where it is computed (`C_i` on the reference's side of each
/// pair term, `C_j` on the neighbour's).
pub fn pressure_gradient_mr(params: Res<MpsParams>, pairs: Res<PairList>, mut table: ResMut<ParticleTable>) {
    let scale = gradient_prefactor(params.n0);
    let form = params.pressure_gradient;
    let t = &mut *table;
    let (p, role, level, active) = (&t.p, &t.role, &t.level, &t.active);
    let corr = (params.gradient_correction == GradientCorrection::Coarse).then_some(&t.gradient_correction);
    t.grad_p.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, grad) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            if !active.is_empty() && !active[i] {
                // Held (per-level time steps): the gradient of its last evaluation.
                continue;
            }
            *grad = DVec2::ZERO;
            if role[i] != Role::Fluid {
                continue;
            }
            let (a, b) = (blk.offsets[k] as usize, blk.offsets[k + 1] as usize);
            let (js, gs) = (&blk.j[a..b], &blk.g[a..b]);
            let pressured = || js.iter().zip(gs).filter(|(j, _)| !role[**j as usize].is_ghost());
            let offset = pressure_offset(form, p[i], pressured().map(|(j, _)| p[*j as usize]));
            // The paper's pair terms: sum_j (P_j - offset) g_ij + h_ij.
            let uncorrected = || {
                let mut sum = DVec2::ZERO;
                for (j, g) in pressured() {
                    sum += *g * (p[*j as usize] - offset);
                }
                if !blk.h.is_empty() {
                    for (j, h) in js.iter().zip(&blk.h[a..b]) {
                        if !role[*j as usize].is_ghost() {
                            sum += *h;
                        }
                    }
                }
                sum
            };
            let sum = match (corr, form) {
                (None, _) => uncorrected(),
                // Eq. 4 corrected: C_i sum_j ((P_j - Phat_i) g_ij + h_ij).
                (Some(c), PressureGradientForm::MinimumPressure) => c[i] * uncorrected(),
                (Some(c), PressureGradientForm::Symmetric) => {
                    // sum_j C_i (P_i g_ij + h_ij) + C_j (P_j g_ij + hj_ij): the pair's two
                    // sides, each with its particle's correction (the identity on the finest
                    // level, so not multiplied there).
                    let (mut own, mut sum, hydrostatic) = (DVec2::ZERO, DVec2::ZERO, !blk.h.is_empty());
                    for e in a..b {
                        let j = blk.j[e] as usize;
                        if role[j].is_ghost() {
                            continue;
                        }
                        let g = blk.g[e];
                        let (hi, hj) = if hydrostatic { (blk.h[e], blk.hj[e]) } else { (DVec2::ZERO, DVec2::ZERO) };
                        own += g * p[i] + hi;
                        let theirs = g * p[j] + hj;
                        sum += if level[j] == 0 { theirs } else { c[j] * theirs };
                    }
                    sum + if level[i] == 0 { own } else { c[i] * own }
                }
            };
            *grad = sum * scale;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::kernel::lattice_constants;
    use crate::scene::Scene;
    use bevy_ecs::system::RunSystemOnce;

    /// A 96 x 60-spacing tank full of water, fine on the left half and `alpha` times coarser on
    /// the right half; the interface at x = 0.48 m.
    fn interface_scene(alpha: u32) -> Scene {
        let text = format!(
            r#"Scene(
                name: "interface",
                numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                           sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0,
                           pressure_gradient: MinimumPressure),
                end_time_s: 0.1,
                tank: (width_m: 0.96, height_m: 0.6),
                levels: [(spacing_ratio: {alpha})],
                fluid: [
                    (min_m: (0.0, 0.0), max_m: (0.48, 0.6)),
                    (min_m: (0.48, 0.0), max_m: (0.96, 0.6), level: 1),
                ],
            )"#
        );
        let s = Scene::from_ron(&text).unwrap();
        s.validate().unwrap();
        s
    }

    /// Slots of fluid particles with `y` in [0.2, 0.4] (away from the bottom and the surface)
    /// and `|x - 0.48| < band`.
    fn band(t: &ParticleTable, band: f64) -> Vec<usize> {
        (0..t.len()).filter(|&i| t.role[i] == Role::Fluid && (0.2..=0.4).contains(&t.pos[i].y) && (t.pos[i].x - 0.48).abs() < band).collect()
    }

    #[test]
    fn split_route_reproduces_n0_and_the_identity_gain_inside_a_coarse_lattice() {
        // Bound: round-off (1e-12). The alpha^2 fictitious particles of every coarse particle
        // tile the fine lattice, so Eqs. 11 + 16 sum the fine lattice exactly; so do the gain
        // tensor's pair terms plus the self pairs (`self_gain`), and the fine lattice's gain
        // `(d/n0) sum r (x) r w / r^2` is the identity by its square symmetry.
        for alpha in [2u32, 3, 4] {
            let n0 = lattice_constants(2.0).n0;
            let s = alpha as f64 * 0.01;
            let (re_f, s_f) = (0.02, 0.01);
            let centre = DVec2::ZERO;
            let mut split = self_number_density(alpha, 2.0);
            let mut gain = DVec3::new(self_gain(alpha, 2.0), 0.0, self_gain(alpha, 2.0));
            let mut standard = 0.0;
            for ix in -4i32..=4 {
                for iy in -4i32..=4 {
                    if ix == 0 && iy == 0 {
                        continue;
                    }
                    let xj = DVec2::new(ix as f64 * s, iy as f64 * s);
                    let t = pair_term(centre, alpha, xj, alpha, s_f, re_f, DVec2::ZERO, true);
                    split += t.w;
                    gain += t.b;
                    standard += pair_term(centre, 1, xj, 1, s, 2.0 * s, DVec2::ZERO, false).w;
                }
            }
            assert!((standard / n0 - 1.0).abs() < 1e-12, "alpha {alpha}: scenario 1 gives {}", standard / n0);
            assert!((split / n0 - 1.0).abs() < 1e-12, "alpha {alpha}: split route gives {}", split / n0);
            let gain = gain * (2.0 / n0);
            assert!((gain - DVec3::new(1.0, 0.0, 1.0)).abs().max_element() < 1e-12, "alpha {alpha}: split-route gain {gain}");
        }
    }

    #[test]
    fn number_density_at_a_fine_coarse_interface() {
        // At the initial offset (alpha + 1)/2 l0 every particle within 3 coarse spacings of the
        // interface has n = n0 to round-off, for alpha = 2, 3 and 4 (measured max |n/n0 - 1|:
        // 7e-15 on both sides): fine particles sum the coarse particles' fictitious particles,
        // which tile the fine lattice (Eq. 9); coarse particles within reach of a fine one are
        // split (Eqs. 10, 11, 16); the next coarse particles see only coarse neighbours within
        // their kernel (scenario 1). Bound: round-off, 1e-12.
        for alpha in [2u32, 3, 4] {
            let scene = interface_scene(alpha);
            let sim = Simulation::new(&scene, 1).unwrap();
            let t = sim.world().resource::<ParticleTable>();
            let n0 = sim.params().n0;
            let slots = band(t, 3.0 * alpha as f64 * 0.01);
            let (mut fine, mut coarse) = (0.0f64, 0.0f64);
            for &i in &slots {
                let e = (t.n[i] / n0 - 1.0).abs();
                if t.level[i] == 0 { fine = fine.max(e) } else { coarse = coarse.max(e) }
            }
            println!("alpha {alpha}: interface max |n/n0 - 1|: fine {fine:.1e}, coarse {coarse:.1e}");
            assert!(slots.iter().any(|&i| t.level[i] == 1) && slots.iter().any(|&i| t.level[i] == 0));
            assert!(fine < 1e-12 && coarse < 1e-12, "alpha {alpha}: fine {fine}, coarse {coarse}");
        }
    }

    #[test]
    fn gradient_of_a_linear_pressure_across_the_interface() {
        // P = 1000 + 5000 x Pa on every particle, Eq. 4 (MinimumPressure). Away from the
        // interface the gradient is exact (round-off). Within reach of the interface it is not:
        // a fictitious particle carries its host's pressure but sits up to (alpha - 1)/2 l0
        // from it, so the pressure differences that Eq. 9 and Eq. 10 see across the interface
        // are those of the hosts over the fictitious distances. The largest relative errors
        // have closed forms (docs/method-choices.md): (alpha - 1)/4 on the fine side and
        // (alpha - 1)/(4 alpha) on the coarse side (alpha = 2: 0.25, 0.125; 3: 0.5, 0.1667;
        // 4: 0.75, 0.1875; printed). Bound: those to round-off (1e-9), so that any change of
        // the scheme's interface treatment shows.
        for alpha in [2u32, 3, 4] {
            let a = alpha as f64;
            let (fine_exact, coarse_exact) = ((a - 1.0) / 4.0, (a - 1.0) / (4.0 * a));
            let mut sim = Simulation::new(&interface_scene(alpha), 1).unwrap();
            let world = sim.world_mut();
            {
                let mut t = world.resource_mut::<ParticleTable>();
                let t = &mut *t;
                for (p, x) in t.p.iter_mut().zip(&t.pos) {
                    *p = 1000.0 + 5000.0 * x.x;
                }
            }
            // As the step runs them (the correction is the identity on this initial lattice).
            world.run_system_once(gradient_correction_matrix).unwrap();
            world.run_system_once(pressure_gradient_mr).unwrap();
            let t = world.resource::<ParticleTable>();
            let exact = DVec2::new(5000.0, 0.0);
            let reach = 2.0 * 0.01 * (alpha as f64 + 1.0) + 0.01 * alpha as f64 * 2.0;
            let (mut fine, mut coarse, mut far) = (0.0f64, 0.0f64, 0.0f64);
            for i in band(t, 0.4) {
                let e = (t.grad_p[i] - exact).length() / exact.length();
                if (t.pos[i].x - 0.48).abs() > reach && (t.pos[i].x > 0.1 && t.pos[i].x < 0.86) {
                    far = far.max(e);
                } else if t.level[i] == 0 {
                    fine = fine.max(e);
                } else {
                    coarse = coarse.max(e);
                }
            }
            println!("alpha {alpha}: linear-pressure gradient error: fine {fine:.12}, coarse {coarse:.12}, far from the interface {far:.1e}");
            assert!(far < 1e-9, "alpha {alpha}: far {far}");
            assert!((fine - fine_exact).abs() < 1e-9, "alpha {alpha}: fine {fine} vs (alpha - 1)/4 = {fine_exact}");
            assert!((coarse - coarse_exact).abs() < 1e-9, "alpha {alpha}: coarse {coarse} vs (alpha - 1)/(4 alpha) = {coarse_exact}");
        }
    }

    #[test]
    fn gradient_gain_is_the_identity_at_a_fine_coarse_interface() {
        // At the initial offset the fictitious particles tile the fine lattice, so the gain
        // of every coarse fluid particle within 3 coarse spacings of the interface (split,
        // blended or not) is the identity, as its n is n0 (measured largest deviation
        // printed). Bound: round-off, 1e-12. So the correction does nothing on the initial
        // lattice. (The gain is summed for coarse fluid only: the finest level is not
        // corrected.)
        for alpha in [2u32, 3, 4] {
            let sim = Simulation::new(&interface_scene(alpha), 1).unwrap();
            let t = sim.world().resource::<ParticleTable>();
            let scale = 2.0 / sim.params().n0;
            let slots: Vec<usize> = band(t, 3.0 * alpha as f64 * 0.01).into_iter().filter(|&i| t.level[i] > 0).collect();
            assert!(slots.len() >= 15, "{} coarse slots", slots.len());
            let worst = slots.iter().map(|&i| (t.gradient_gain[i] * scale - DVec3::new(1.0, 0.0, 1.0)).abs().max_element()).fold(0.0, f64::max);
            println!("alpha {alpha}: interface gain, largest deviation from the identity {worst:.1e}");
            assert!(worst < 1e-12, "alpha {alpha}: {worst}");
        }
    }

    #[test]
    fn plain_loop_gives_the_general_route_bit_for_bit() {
        // Every slot that evaluates at its own scale (most of them take `Scan::plain`) has the
        // number density, pair list, gradient factors and gain tensor that the general route
        // computes for it, bit for bit, on a jittered interface (alpha = 2 and 3: particles
        // off the lattice, split, blended and unsplit coarse ones, fine ones near and far from
        // the interface). And a single-scale slot's non-ghost neighbours all evaluate as it
        // does, which is what lets the balancing of interface forces skip it.
        for alpha in [2u32, 3] {
            let mut sim = Simulation::new(&interface_scene(alpha), 1).unwrap();
            let world = sim.world_mut();
            let mut seed = 0x2545_F491_4F6C_DD1Du64;
            for (mut x, role) in world.query::<(&mut crate::components::Position, &Role)>().iter_mut(world) {
                if *role == Role::Fluid {
                    let mut jitter = || {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        0.002 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
                    };
                    x.0 += DVec2::new(jitter(), jitter());
                }
            }
            world.run_system_once(crate::neighbours::bin_particles).unwrap();
            world.run_system_once(number_density_mr).unwrap();
            let p = *world.resource::<MpsParams>();
            let (grid, selfs, t, pairs) =
                (world.resource::<CellGrid>(), world.resource::<SelfTerms>(), world.resource::<ParticleTable>(), world.resource::<PairList>());
            let margin = SKIN * p.re;
            let scan = Scan {
                p,
                ratio: p.re / p.l0,
                margin,
                ghat: DVec2::ZERO,
                hydrostatic: false,
                grid,
                pos: &t.pos,
                binned: &t.binned_at,
                role: &t.role,
                level: &t.level,
                selfs,
                scales: route_scales(&p, grid, margin),
            };
            let corrected = p.gradient_correction == GradientCorrection::Coarse;
            let (mut checked, mut single) = (0, 0);
            for i in (0..t.len()).filter(|&i| !t.role[i].is_ghost() && t.own_scale[i]) {
                let li = t.level[i] as usize;
                let (mut blk, mut gain) = (PairBlock::default(), DVec3::ZERO);
                let wants_gain = corrected && li > 0 && t.role[i] == Role::Fluid;
                let n = 0.0 + scan.route(i, li, li, 1.0, false, &mut blk, 0, wants_gain.then_some(&mut gain));
                let (kb, k) = (&pairs.blocks[i / BLOCK], i % BLOCK);
                let (a, b) = (kb.offsets[k] as usize, kb.offsets[k + 1] as usize);
                assert_eq!(n.to_bits(), t.n[i].to_bits(), "alpha {alpha}, slot {i}: n");
                assert_eq!(blk.j, kb.j[a..b], "alpha {alpha}, slot {i}: neighbours");
                assert!(blk.w.iter().zip(&kb.w[a..b]).all(|(x, y)| x.to_bits() == y.to_bits()), "alpha {alpha}, slot {i}: weights");
                assert!(blk.g.iter().zip(&kb.g[a..b]).all(|(x, y)| x == y), "alpha {alpha}, slot {i}: factors");
                assert_eq!(gain, t.gradient_gain[i], "alpha {alpha}, slot {i}: gain");
                if t.single_scale[i] {
                    single += 1;
                    let own = (t.split_weight[i], t.scale_level[i], t.blend_base[i]);
                    for &j in &kb.j[a..b] {
                        let j = j as usize;
                        assert!(
                            t.role[j].is_ghost() || (t.split_weight[j], t.scale_level[j], t.blend_base[j]) == own,
                            "alpha {alpha}, slot {i}: neighbour {j}"
                        );
                    }
                }
                checked += 1;
            }
            // The scene has both kinds, and most slots are single-scale.
            let others = (0..t.len()).filter(|&i| !t.role[i].is_ghost() && !t.own_scale[i]).count();
            println!("alpha {alpha}: {checked} own-scale slots checked ({single} single-scale), {others} split or blended");
            assert!(others > 50 && single > checked / 2, "alpha {alpha}: {checked} checked, {single} single, {others} others");
        }
    }

    #[test]
    fn corrected_gradient_is_exact_on_a_sheared_coarse_lattice() {
        // Coarse water (alpha = 2, fine walls) whose rows are sheared: x += 0.3 (y - 0.3 m), a
        // lattice of parallelograms, on which sum g_ij = 0 but the gain is not the identity.
        // P = 1000 + 3000 x + 5000 y Pa. Far from the walls (and not split), the symmetric form
        // without the correction is off by the gain (measured largest relative error 0.060,
        // printed); with it, exact to round-off (8e-13). Bounds: uncorrected above 0.03, half
        // the measured value (so that the test sees a shear that matters), corrected 1e-9.
        let scene = |correction: &str| {
            let text = format!(
                r#"Scene(
                    name: "sheared",
                    numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                               sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0,
                               gradient_correction: {correction}),
                    end_time_s: 0.1,
                    tank: (width_m: 0.96, height_m: 0.6),
                    levels: [(spacing_ratio: 2)],
                    fluid: [(min_m: (0.0, 0.0), max_m: (0.96, 0.6), level: 1)],
                )"#
            );
            Scene::from_ron(&text).unwrap()
        };
        let exact = DVec2::new(3000.0, 5000.0);
        let mut errors = Vec::new();
        for correction in ["Off", "Coarse"] {
            let mut sim = Simulation::new(&scene(correction), 1).unwrap();
            let world = sim.world_mut();
            for (mut x, role) in world.query::<(&mut crate::components::Position, &Role)>().iter_mut(world) {
                if *role == Role::Fluid {
                    x.0.x += 0.3 * (x.0.y - 0.3);
                }
            }
            world.run_system_once(crate::neighbours::bin_particles).unwrap();
            world.run_system_once(number_density_mr).unwrap();
            world.run_system_once(crate::systems::free_surface::free_surface_eq8).unwrap();
            {
                let mut t = world.resource_mut::<ParticleTable>();
                let t = &mut *t;
                for (p, x) in t.p.iter_mut().zip(&t.pos) {
                    *p = 1000.0 + exact.dot(*x);
                }
            }
            if correction == "Coarse" {
                world.run_system_once(gradient_correction_matrix).unwrap();
            }
            world.run_system_once(pressure_gradient_mr).unwrap();
            let t = world.resource::<ParticleTable>();
            let inner: Vec<usize> = (0..t.len())
                .filter(|&i| t.role[i] == Role::Fluid && (0.2..=0.4).contains(&t.pos[i].y) && (0.3..=0.66).contains(&t.pos[i].x))
                .collect();
            assert!(inner.len() > 100 && inner.iter().all(|&i| t.split_weight[i] == 0.0));
            errors.push(inner.iter().map(|&i| (t.grad_p[i] - exact).length() / exact.length()).fold(0.0, f64::max));
        }
        println!("sheared coarse lattice, linear pressure: gradient error {:.3} without the correction, {:.1e} with", errors[0], errors[1]);
        assert!(errors[0] > 0.03, "uncorrected error {}", errors[0]);
        assert!(errors[1] < 1e-9, "corrected error {}", errors[1]);
    }
}
