//! Dam break against Martin & Moyce (1952), at a quarter of the paper's resolution.
//!
//! The scene is `scenes/dam_break.ron` with the spacing multiplied by 4 (7.3 mm, 1,298
//! particles). Bound: `cargo xtask validate` measures the RMS of `Z = x/a` against the data for
//! `T <= 3` as 0.236 at the paper resolution, 0.216 at 2x and 0.140 at 4x the spacing (README;
//! this test prints the 4x figure, 0.140 on 2026-12-16). Each case is held to 1.5 times its own
//! figure at its own spacing: a front 50 % worse than today's fails, and so does one that does
//! not move or runs away (a wrong sign or a factor in any term moves Z by far more).

mod common;

use mrmps_engine::validation::{first_probe_series, front_dimensionless, rms_against};

const A: f64 = 0.146;
const G: f64 = 9.81;
/// 1.5 times the RMS of this run (4x the paper's spacing), 0.140.
const BOUND: f64 = 1.5 * 0.140;

#[test]
fn coarse_dam_break_front_follows_martin_and_moyce() {
    let mut scene = common::scene("dam_break.ron");
    scene.numerics.spacing_m *= 4.0;
    scene.validate().unwrap();
    let front = front(&scene);
    // At t = 0 the front is the column's face.
    assert!((front[0].1 - A).abs() < 1e-12, "initial front {}", front[0].1);
    let zt = front_dimensionless(&front, A, G);
    let (rms, n) = rms_against(&zt, &common::asset_xy("martin_moyce_1952_n2_2_front.csv"), 3.0).unwrap();
    println!("coarse dam break: RMS of Z against Martin & Moyce over {n} points: {rms:.3} (bound {BOUND:.3})");
    assert!(n >= 12);
    assert!(rms < BOUND, "RMS {rms} >= {BOUND}");
}

/// Runs a scene to `T = 3` (plus a margin) and returns its `(t_s, x_m)` front.
fn front(scene: &mrmps_engine::scene::Scene) -> Vec<(f64, f64)> {
    let until = 3.0 / (2.0 * G / A).sqrt() + 0.01;
    first_probe_series(scene, 2, until).unwrap_or_else(|e| panic!("{e}")).series
}

/// The multi-resolution dam break (`scenes/dam_break_mr.ron`) at twice the paper's spacing
/// runs to `T = 3` and follows both the data and the single-resolution front at the same
/// spacing. It measures (printed; `cargo xtask validate` prints the same figures in its 3.65 mm
/// row) an RMS against Martin & Moyce of 0.215 and a largest `|Z_MR - Z_SR|` of 0.096
/// (2026-12-16, with the coarse gradient correction; 0.233 and 0.057 at the paper resolution);
/// the single-resolution front at this spacing measures 0.216. Bounds: the RMS no worse than
/// the single-resolution run's at the same spacing plus 0.01 (issue 13's accuracy criterion:
/// multi-resolution must not cost accuracy), and the deviation below 1.5 times its figure,
/// 0.144. (Until 2026-12-16 the bounds were 1.5 times the paper-resolution figures before the
/// correction, 0.297 and 0.233.)
/// Before the blended split (`coarse_split: Blended`) the paper-resolution run stopped at
/// t = 0.09 s.
#[test]
fn coarse_multi_resolution_dam_break_follows_the_single_resolution_front() {
    let (mut mr, mut sr) = (common::scene("dam_break_mr.ron"), common::scene("dam_break.ron"));
    mr.numerics.spacing_m *= 2.0;
    sr.numerics.spacing_m *= 2.0;
    mr.validate().unwrap();
    sr.validate().unwrap();
    let (f_mr, f_sr) = (front(&mr), front(&sr));
    let zt = front_dimensionless(&f_mr, A, G);
    let mm = common::asset_xy("martin_moyce_1952_n2_2_front.csv");
    let (rms, _) = rms_against(&zt, &mm, 3.0).unwrap();
    let (rms_sr, _) = rms_against(&front_dimensionless(&f_sr, A, G), &mm, 3.0).unwrap();
    let dev = f_mr.iter().zip(&f_sr).map(|((_, a), (_, b))| (a - b).abs() / A).fold(0.0, f64::max);
    println!(
        "multi-resolution dam break at 2 l0: RMS vs Martin & Moyce {rms:.3} (single resolution {rms_sr:.3}, bound +0.01), max |Z_MR - Z_SR| {dev:.3} (bound 1.5 x 0.096)"
    );
    assert!(rms < rms_sr + 0.01, "RMS {rms} against the single resolution's {rms_sr}");
    assert!(dev < 1.5 * 0.096, "max |Z_MR - Z_SR| {dev}");
}
