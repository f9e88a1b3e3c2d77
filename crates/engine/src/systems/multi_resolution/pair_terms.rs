//! The sums of Eqs. 9-16 for one pair: a host split into fictitious particles at fixed offsets,
//! the pair term over them, and the self terms of Eq. 16.

use super::*;

/// The self term of Eq. 16 for a host split into fictitious particles of `layout` (`alpha^2` of
/// them for the square), with the kernel radius `kernel_ratio` fictitious spacings:
/// `(1/alpha^2) sum_k sum_{m != k} w`.
pub fn self_number_density(layout: FictitiousLayout, alpha: u32, kernel_ratio: f64) -> f64 {
    self_pair_mean(layout, alpha, |r| weight(r.length(), kernel_ratio))
}

/// `(1/alpha^2) sum_k sum_{m != k} f(r_mk)` over the self pairs of a host split into the
/// fictitious particles of `layout` of unit spacing, `r_mk = o_m - o_k`.
fn self_pair_mean(layout: FictitiousLayout, alpha: u32, f: impl Fn(DVec2) -> f64) -> f64 {
    let offs: Vec<DVec2> = layout.offsets(alpha, 1.0).collect();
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
pub(super) fn outer(r: DVec2, g: DVec2) -> DVec3 {
    DVec3::new(r.x * g.x, r.x * g.y, r.y * g.y)
}

/// The terms of one pair: reference at `xi` split into `alpha_i^2` (1: not split) fictitious
/// particles of spacing `s_f` laid out as `layout_i`, neighbour at `xj` split into `alpha_j^2`
/// as `layout_j`, kernel radius `re_f`;
/// `ghat = rho0 g`, Pa/m, for the hydrostatic terms `h` and `hm`, or zero when they are not
/// wanted (then two hosts split alike take a faster route with the same sums); `gain`: whether
/// to sum the gain tensor `b`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn pair_term(
    xi: DVec2,
    (layout_i, alpha_i): (FictitiousLayout, u32),
    xj: DVec2,
    (layout_j, alpha_j): (FictitiousLayout, u32),
    s_f: f64,
    re_f: f64,
    ghat: DVec2,
    gain: bool,
) -> PairTerm {
    if alpha_i == 1 && alpha_j == 1 {
        let r = xj - xi;
        let r2 = r.length_squared();
        let w = weight(r2.sqrt(), re_f);
        let g = if w > 0.0 { r * (w / r2) } else { DVec2::ZERO };
        return PairTerm { w, g, b: if gain { outer(r, g) } else { DVec3::ZERO }, ..Default::default() };
    }
    let mut t = PairTerm::default();
    let square = layout_i == FictitiousLayout::Square && layout_j == FictitiousLayout::Square;
    if square && alpha_i == alpha_j && ghat == DVec2::ZERO {
        // Both split alike on the square lattice: the alpha^4 fictitious pairs depend only on the difference of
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
    for ok in layout_i.offsets(alpha_i, s_f) {
        let xk = xi + ok;
        for om in layout_j.offsets(alpha_j, s_f) {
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
pub fn self_gain(layout: FictitiousLayout, alpha: u32, kernel_ratio: f64) -> f64 {
    self_pair_mean(layout, alpha, |r| {
        let r2 = r.length_squared();
        r.x * r.x / r2 * weight(r2.sqrt(), kernel_ratio)
    })
}

/// Eq. 16's self terms for every layout and every possible split ratio, for the kernel ratio.
#[derive(Resource, Clone, Debug)]
pub struct SelfTerms {
    /// `self_n[layout][alpha]`, for alpha up to 16.
    pub self_n: Vec<Vec<f64>>,
    /// `self_b[layout][alpha]`: [`self_gain`], for alpha up to 16.
    pub self_b: Vec<Vec<f64>>,
}

impl SelfTerms {
    /// Self terms for a kernel radius of `kernel_ratio` spacings.
    pub fn new(kernel_ratio: f64) -> Self {
        let of = |f: fn(FictitiousLayout, u32, f64) -> f64| {
            FictitiousLayout::ALL.iter().map(|&l| (0..=16).map(|a| if a < 2 { 0.0 } else { f(l, a, kernel_ratio) }).collect()).collect()
        };
        Self { self_n: of(self_number_density), self_b: of(self_gain) }
    }
}
