//! The MPS differential operators (paper Eqs. 4 and 5) for one reference particle, written
//! over an iterator of neighbours so that the systems and the unit tests share them.

use glam::DVec2;

/// Sum of Eq. 4 without its prefactor: `sum_j (phi_j - phihat_i) / r_ij^2 (r_j - r_i) w_ij`.
/// Multiply by `d / n0` for the gradient. `neighbours` yields `(r_j - r_i, phi_j, w_ij)`.
#[inline]
pub fn gradient_sum(phihat: f64, neighbours: impl Iterator<Item = (DVec2, f64, f64)>) -> DVec2 {
    let mut sum = DVec2::ZERO;
    for (rij, phij, w) in neighbours {
        sum += rij * ((phij - phihat) * w / rij.length_squared());
    }
    sum
}

/// Sum of Eq. 5 without its prefactor: `sum_j (phi_j - phi_i) w_ij`, for a scalar or vector
/// field. Multiply by `2 d / (lambda n0)` for the Laplacian (see [`laplacian_prefactor`]).
#[inline]
pub fn laplacian_sum<T>(phi_i: T, neighbours: impl Iterator<Item = (T, f64)>) -> T
where
    T: Copy + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T> + Default,
{
    let mut sum = T::default();
    for (phij, w) in neighbours {
        sum = sum + (phij - phi_i) * w;
    }
    sum
}

/// The value that the pressure gradient's pair term subtracts from `P_j`: `Phat_i`, the smallest
/// of `p_i` and the neighbours' pressures, for Eq. 4; `-P_i` for the symmetric form, whose pair
/// term is `P_i + P_j`.
#[inline]
pub fn pressure_offset(form: crate::scene::PressureGradientForm, p_i: f64, neighbours: impl Iterator<Item = f64>) -> f64 {
    match form {
        crate::scene::PressureGradientForm::MinimumPressure => neighbours.fold(p_i, f64::min),
        crate::scene::PressureGradientForm::Symmetric => -p_i,
    }
}

/// Prefactor of the gradient, `d / n0`.
#[inline]
pub fn gradient_prefactor(n0: f64) -> f64 {
    crate::params::DIM / n0
}

/// Prefactor of the Laplacian, `2 d / (lambda n0)`. The paper's Eq. 5 prints `2d / n0`: that is
/// not dimensionally a Laplacian (it lacks 1/length^2) and on the lattice it is off by the
/// factor `lambda`; the classic MPS form with `lambda` is exact for quadratic fields on the
/// lattice (tested below), so that is what this code uses.
#[inline]
pub fn laplacian_prefactor(n0: f64, lambda: f64) -> f64 {
    2.0 * crate::params::DIM / (lambda * n0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{lattice_constants, weight};

    /// Lattice points around the origin within `re` of it, with jitter `jitter * l0` from a
    /// fixed pseudo-random sequence.
    fn neighbourhood(l0: f64, ratio: f64, jitter: f64, centre: DVec2) -> Vec<DVec2> {
        jittered_neighbourhood(l0, ratio, jitter, centre, 0x9E37_79B9_7F4A_7C15)
    }

    /// [`neighbourhood`] with the jitter drawn from the sequence started at `seed` (not 0).
    fn jittered_neighbourhood(l0: f64, ratio: f64, jitter: f64, centre: DVec2, seed: u64) -> Vec<DVec2> {
        let reach = ratio.ceil() as i64 + 1;
        let mut seed = seed;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out = Vec::new();
        for ix in -reach..=reach {
            for iy in -reach..=reach {
                if ix == 0 && iy == 0 {
                    continue;
                }
                let p = DVec2::new(ix as f64 + jitter * 2.0 * rnd(), iy as f64 + jitter * 2.0 * rnd()) * l0;
                if p.length() < ratio * l0 {
                    out.push(centre + p);
                }
            }
        }
        out
    }

    fn gradient_at(centre: DVec2, pts: &[DVec2], f: impl Fn(DVec2) -> f64, l0: f64, ratio: f64, with_min: bool) -> DVec2 {
        let re = ratio * l0;
        let n0 = lattice_constants(ratio).n0;
        let fi = f(centre);
        let phihat = if with_min { pts.iter().map(|p| f(*p)).fold(fi, f64::min) } else { fi };
        let sum = gradient_sum(phihat, pts.iter().map(|p| (*p - centre, f(*p), weight((*p - centre).length(), re))));
        sum * gradient_prefactor(n0)
    }

    #[test]
    fn gradient_of_linear_and_quadratic_fields_is_exact_on_the_lattice() {
        // Bound: round-off only (1e-9 relative); the lattice's symmetry makes Eq. 4 exact for
        // fields up to second order, with or without the minimum `phihat`.
        for ratio in [2.0, 2.1, 3.0, 4.0] {
            let l0 = 0.01;
            let c = DVec2::new(0.3, -0.2);
            let pts = neighbourhood(l0, ratio, 0.0, c);
            let g = DVec2::new(1200.0, -9810.0);
            for with_min in [false, true] {
                let lin = gradient_at(c, &pts, |p| 5.0 + g.dot(p), l0, ratio, with_min);
                assert!((lin - g).length() < 1e-9 * g.length(), "ratio {ratio}: {lin} vs {g}");
                let quad = gradient_at(c, &pts, |p| p.x * p.x + 3.0 * p.y * p.y, l0, ratio, with_min);
                let exact = DVec2::new(2.0 * c.x, 6.0 * c.y);
                assert!((quad - exact).length() < 1e-9 * exact.length(), "ratio {ratio}: {quad} vs {exact}");
            }
        }
    }

    #[test]
    fn gradient_error_on_a_jittered_lattice_is_first_order_in_the_jitter() {
        // Eq. 4 is not first-order consistent on an irregular cloud: for a linear field its
        // relative error is proportional to the disorder (the sums of r (x) r w / r^2 that
        // should be n0/d I move by O(jitter)). Over 400 neighbourhoods of independent jitter:
        // the mean error at +-5 % of l0 and the ratio of the mean errors at 5 % and 2.5 % (2 for
        // a first-order error). Measured (printed, 2026-12-16): mean 0.0522, largest 0.1385,
        // ratio 2.00. Bounds: the mean within 20 % of the measured, the ratio within [1.8, 2.2]
        // (a zeroth-order error, e.g. a wrong prefactor, gives a ratio near 1; the mean would
        // also fail), the largest below 1.2 times the measured, 0.166. (The test this replaces
        // drew one neighbourhood and allowed 10 %: below the worst of these 400.)
        let l0 = 0.01;
        let g = DVec2::new(0.0, -9810.0);
        let errors = |jitter: f64| -> Vec<f64> {
            (1..=400u64)
                .map(|k| {
                    let pts = jittered_neighbourhood(l0, 2.0, jitter, DVec2::ZERO, k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
                    (gradient_at(DVec2::ZERO, &pts, |p| g.dot(p), l0, 2.0, false) - g).length() / g.length()
                })
                .collect()
        };
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
        let (e5, e25) = (errors(0.05), errors(0.025));
        let (m5, m25) = (mean(&e5), mean(&e25));
        let worst = e5.iter().copied().fold(0.0, f64::max);
        println!("jittered lattice (+-5 % l0): mean error {m5:.4}, largest {worst:.4}; mean at 2.5 %: {m25:.4}, ratio {:.2}", m5 / m25);
        assert!((m5 / 0.0522 - 1.0).abs() < 0.2, "mean error {m5}");
        assert!((1.8..=2.2).contains(&(m5 / m25)), "ratio {}", m5 / m25);
        assert!(worst < 0.166, "largest error {worst}");
    }

    #[test]
    fn laplacian_of_a_quadratic_field_is_exact_on_the_lattice_with_lambda() {
        // Bound: round-off (1e-9); lap(x^2 + y^2) = 4 in 2D. The paper's printed prefactor
        // 2d/n0 would give 4 lambda instead.
        for ratio in [2.0, 3.0, 4.0] {
            let l0 = 0.02;
            let c = DVec2::new(0.1, 0.7);
            let pts = neighbourhood(l0, ratio, 0.0, c);
            let lat = lattice_constants(ratio);
            let lambda = lat.lambda_over_l0_sq * l0 * l0;
            let f = |p: DVec2| p.length_squared();
            let sum = laplacian_sum(f(c), pts.iter().map(|p| (f(*p), weight((*p - c).length(), ratio * l0))));
            let lap = sum * laplacian_prefactor(lat.n0, lambda);
            assert!((lap - 4.0).abs() < 1e-9, "ratio {ratio}: {lap}");
            let lap_paper = sum * 2.0 * crate::params::DIM / lat.n0;
            assert!((lap_paper - 4.0 * lambda).abs() < 1e-9 * lambda);
        }
    }

    #[test]
    fn laplacian_of_a_vector_field_works_componentwise() {
        let l0 = 0.01;
        let c = DVec2::new(0.05, 0.05);
        let pts = neighbourhood(l0, 2.0, 0.0, c);
        let lat = lattice_constants(2.0);
        let lambda = lat.lambda_over_l0_sq * l0 * l0;
        let u = |p: DVec2| DVec2::new(p.x * p.x, -2.0 * p.y * p.y);
        let sum = laplacian_sum(u(c), pts.iter().map(|p| (u(*p), weight((*p - c).length(), 2.0 * l0))));
        let lap = sum * laplacian_prefactor(lat.n0, lambda);
        // lap(x^2) = 2 but the lattice Laplacian of x^2 alone is 2 * (2 sum dx^2 w)/(lambda n0)
        // = 2 exactly only for isotropic sums, which the square lattice has: sum dx^2 w = sum dy^2 w.
        assert!((lap - DVec2::new(2.0, -4.0)).length() < 1e-9, "{lap}");
    }
}
