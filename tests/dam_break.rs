//! Dam break against Martin & Moyce (1952), at a quarter of the paper's resolution.
//!
//! The scene is `scenes/dam_break.ron` with the spacing multiplied by 4 (7.3 mm, 1,298
//! particles). Bound: `cargo xtask validate` measures the RMS of `Z = x/a` against the data for
//! `T <= 3` as 0.236 at the paper resolution, 0.216 at 2x and 0.140 at 4x the spacing (README;
//! this test prints the 4x figure, 0.140 on 2026-12-16). Each case is held to 1.5 times its own
//! figure at its own spacing: a front 50 % worse than today's fails, and so does one that does
//! not move or runs away (a wrong sign or a factor in any term moves Z by far more).

mod common;

use mrmps_engine::validation::{first_probe_series, front_dimensionless, largest_front_distance, mean_series, rms_against, round_off_sound_speeds};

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

/// Runs in each round-off ensemble of the multi-resolution test, and the step between their
/// sound speeds, m/s (`validation::round_off_sound_speeds`: 35 m/s +- 2.3e-5 m/s).
const ENSEMBLE: usize = 16;
const ENSEMBLE_STEP_M_S: f64 = 3.1e-6;

/// The multi-resolution dam break (`scenes/dam_break_mr.ron`) at twice the paper's spacing
/// follows both the data and the single-resolution front at the same spacing, judged on the
/// means of two round-off ensembles: each scene run to `T = 3` at 16 sound speeds that differ
/// by 3.1e-6 m/s (physically the same run; `cargo xtask diag front_samples
/// scenes/dam_break_mr.ron,scenes/dam_break.ron 2 16 3.1e-6` prints every run). One run's
/// figures are samples of a chaotic splash: over these 16 runs the RMS against Martin & Moyce
/// spreads with a standard deviation of 0.0066 (MR) and 0.0106 (SR), 0.183-0.206 and
/// 0.174-0.215, and the largest `|Z_MR - Z_SR|` of run k against run k from 0.052 to 0.149
/// (2026-12-23). The single pair of runs this test compared until then (0.215 against 0.216,
/// and 0.096) is one draw: of the 16 pairs of run k against run k, 5 fail the RMS bound below
/// and 1 the deviation bound of then (0.144), for means of the two fronts that differ by
/// 0.0012 in RMS. The means of 16 runs move about a quarter as much as one run. Bounds, issue 13's accuracy criteria: the mean RMS no worse than
/// the single-resolution mean plus 0.01 (measured 0.1948 against 0.1936), and the mean
/// fronts within 0.06 in `Z` of each other over the run (measured 0.019; the bound until then
/// was 0.144 on one pair of runs).
/// Before the blended split (`coarse_split: Blended`) the paper-resolution run stopped at
/// t = 0.09 s.
#[test]
fn coarse_multi_resolution_dam_break_follows_the_single_resolution_front() {
    let (mut mr, mut sr) = (common::scene("dam_break_mr.ron"), common::scene("dam_break.ron"));
    mr.numerics.spacing_m *= 2.0;
    sr.numerics.spacing_m *= 2.0;
    mr.validate().unwrap();
    sr.validate().unwrap();
    let mm = common::asset_xy("martin_moyce_1952_n2_2_front.csv");
    let ensemble = |scene: &mrmps_engine::scene::Scene| {
        let fronts: Vec<Vec<(f64, f64)>> = round_off_sound_speeds(scene.numerics.sound_speed_m_s, ENSEMBLE, ENSEMBLE_STEP_M_S)
            .into_iter()
            .map(|c| {
                let mut s = scene.clone();
                s.numerics.sound_speed_m_s = c;
                front(&s)
            })
            .collect();
        let rms = fronts.iter().map(|f| rms_against(&front_dimensionless(f, A, G), &mm, 3.0).unwrap().0).sum::<f64>() / ENSEMBLE as f64;
        (mean_series(&fronts), rms)
    };
    let ((f_mr, rms), (f_sr, rms_sr)) = (ensemble(&mr), ensemble(&sr));
    let dev = largest_front_distance(&f_mr, &f_sr, A);
    println!(
        "multi-resolution dam break at 2 l0, means of {ENSEMBLE} runs: RMS vs Martin & Moyce {rms:.4} (single resolution {rms_sr:.4}, bound +0.01), max |Z_MR - Z_SR| {dev:.3} (bound 0.06)"
    );
    assert!(f_mr.len() == f_sr.len() && (f_mr.last().unwrap().0 * (2.0 * G / A).sqrt()) >= 3.0, "fronts to T = 3");
    assert!(rms < rms_sr + 0.01, "mean RMS {rms} against the single resolution's {rms_sr}");
    assert!(dev < 0.06, "max |Z_MR - Z_SR| of the mean fronts {dev}");
}
