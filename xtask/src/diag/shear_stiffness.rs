//! How strongly a square lattice under uniform pressure is pushed further along when every
//! other row slides sideways (a debugging aid): `shear_stiffness [KERNEL_RATIO]`. With the
//! symmetric form and a uniform `P` the force on a particle is `-(2P/rho)(d/n0) sum_j g_ij`; a
//! slide of `delta` spacings of the odd rows leaves every particle the same neighbourhood, so
//! `P` stays uniform, and the printed `(d/n0) sum_j g_ij . x / delta` (per coarse spacing) says
//! which way the force goes: negative, the slide grows. Printed for the standard kernel
//! (`alpha = 1`) and for the split route of Eq. 11 (`alpha` = 2, 3, 4: both hosts split to
//! the fine scale, as at every coarse-coarse pair of a split particle).
use glam::DVec2;
use mrmps_engine::components::FictitiousLayout;
use mrmps_engine::kernel::lattice_constants;
use mrmps_engine::systems::multi_resolution::pair_term;

pub fn main(args: &[String]) {
    let ratio: f64 = args.get(1).map_or(2.0, |s| s.parse().expect("KERNEL_RATIO"));
    let n0 = lattice_constants(ratio).n0;
    let delta = 0.05;
    println!("kernel ratio {ratio}, odd rows slid by {delta} spacings:");
    for alpha in [1u32, 2, 3, 4] {
        let (s, s_f) = (1.0, 1.0 / alpha as f64);
        let reach = (ratio + 2.0).ceil() as i32;
        let mut sum = DVec2::ZERO;
        for iy in -reach..=reach {
            for ix in -reach..=reach {
                if ix == 0 && iy == 0 {
                    continue;
                }
                let shift = if iy % 2 != 0 { -delta } else { 0.0 };
                let xj = DVec2::new((ix as f64 + shift) * s, iy as f64 * s);
                sum += pair_term(
                    DVec2::ZERO,
                    (FictitiousLayout::Square, alpha),
                    xj,
                    (FictitiousLayout::Square, alpha),
                    s_f,
                    ratio * s_f,
                    DVec2::ZERO,
                    false,
                )
                .g;
            }
        }
        let stiffness = 2.0 / n0 * sum.x / delta;
        println!(
            "  alpha {alpha}: (d/n0) sum g_x / delta = {stiffness:+.3} per spacing ({})",
            if stiffness < 0.0 { "the slide grows" } else { "restoring" }
        );
    }
}
