//! The MPS weight function (paper Eq. 2) and the lattice constants `n0` and `lambda`.
//!
//! `n0` and `lambda` are computed from the initial square lattice, not from a closed formula,
//! as MPS codes do (METHOD.md sec. 1): they depend only on the ratio `re / l0`.

/// Spiky, singularity-free weight of paper Eq. 2: `w(r) = (1 - r/re)^3` for `r < re`, else 0.
///
/// Written as a select rather than a branch (the cube is computed either way), so that a loop
/// of weights alone runs two at a time in the vector registers: the single-resolution number
/// density takes its weights in a pass of their own and sums them in a second (that stage
/// 1.80-2.02 -> 1.51-1.55 s for 1,000 steps of the paper dam break from t = 0.1 s, one thread;
/// the same bits). (The multi-resolution plain loop, split the same way, gained nothing.)
#[inline]
pub fn weight(r: f64, re: f64) -> f64 {
    let q = 1.0 - r / re;
    if r < re { q * q * q } else { 0.0 }
}

/// Constants of an interior particle of the unperturbed square lattice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeConstants {
    /// Reference number density `n0 = sum_{j != i} w(r_ij)` (dimensionless).
    pub n0: f64,
    /// `lambda / l0^2`, where `lambda = sum r_ij^2 w / sum w` is the MPS Laplacian constant.
    /// Multiply by `l0^2` for the value in m^2.
    pub lambda_over_l0_sq: f64,
}

/// Sums the kernel over the square lattice of unit spacing around the origin, for a kernel
/// radius of `kernel_ratio = re / l0` spacings.
pub fn lattice_constants(kernel_ratio: f64) -> LatticeConstants {
    let reach = kernel_ratio.ceil() as i64;
    let mut n0 = 0.0;
    let mut r2w = 0.0;
    for ix in -reach..=reach {
        for iy in -reach..=reach {
            if ix == 0 && iy == 0 {
                continue;
            }
            let r2 = (ix * ix + iy * iy) as f64;
            let w = weight(r2.sqrt(), kernel_ratio);
            n0 += w;
            r2w += r2 * w;
        }
    }
    LatticeConstants { n0, lambda_over_l0_sq: r2w / n0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_is_one_at_zero_zero_at_and_past_re_and_decreasing() {
        let re = 0.365;
        assert_eq!(weight(0.0, re), 1.0);
        assert_eq!(weight(re, re), 0.0);
        assert_eq!(weight(2.0 * re, re), 0.0);
        let mut last = 1.0;
        for k in 1..100 {
            let w = weight(re * k as f64 / 100.0, re);
            assert!(w < last && w > 0.0);
            last = w;
        }
        // (1 - 1/2)^3 at half the radius.
        assert!((weight(0.5 * re, re) - 0.125).abs() < 1e-15);
    }

    #[test]
    fn n0_for_re_two_spacings_is_the_exact_lattice_sum() {
        // re = 2 l0: four neighbours at distance 1 and four at sqrt(2); those at 2 weigh 0.
        let c = lattice_constants(2.0);
        let exact = 4.0 * 0.5_f64.powi(3) + 4.0 * (1.0 - 0.5 * 2f64.sqrt()).powi(3);
        assert!((c.n0 - exact).abs() < 1e-14, "n0 = {} vs {}", c.n0, exact);
        let exact_lambda = (4.0 * 0.5_f64.powi(3) + 4.0 * 2.0 * (1.0 - 0.5 * 2f64.sqrt()).powi(3)) / exact;
        assert!((c.lambda_over_l0_sq - exact_lambda).abs() < 1e-14);
    }

    #[test]
    fn n0_and_lambda_for_wider_kernels_are_the_exact_lattice_sums() {
        // Written out ring by ring (distance^2 and how many lattice points have it), each
        // ring counted only where it lies strictly inside re. Bound: round-off (1e-13).
        // re = 2.1 l0 takes in the ring at 2 l0, which re = 2 l0 gives weight 0.
        let rings: &[(f64, &[(f64, f64)])] = &[
            (2.1, &[(1.0, 4.0), (2.0, 4.0), (4.0, 4.0)]),
            (3.0, &[(1.0, 4.0), (2.0, 4.0), (4.0, 4.0), (5.0, 8.0), (8.0, 4.0)]),
            (4.0, &[(1.0, 4.0), (2.0, 4.0), (4.0, 4.0), (5.0, 8.0), (8.0, 4.0), (9.0, 4.0), (10.0, 8.0), (13.0, 8.0)]),
        ];
        for &(ratio, ring) in rings {
            let w = |r2: f64| (1.0 - r2.sqrt() / ratio).powi(3);
            let n0: f64 = ring.iter().map(|&(r2, k)| k * w(r2)).sum();
            let lambda = ring.iter().map(|&(r2, k)| k * r2 * w(r2)).sum::<f64>() / n0;
            let c = lattice_constants(ratio);
            assert!((c.n0 - n0).abs() < 1e-13, "ratio {ratio}: n0 = {} vs {n0}", c.n0);
            assert!((c.lambda_over_l0_sq - lambda).abs() < 1e-13, "ratio {ratio}: lambda = {} vs {lambda}", c.lambda_over_l0_sq);
        }
    }
}
