//! Still water (`scenes/still_water.ron`, 40 cm x 20 cm, 5 mm spacing) held for 2 s, and the
//! same tank with a coarse bottom layer and with three levels.
//!
//! Bounds (issue 2): the pressure probe 2 cm above the bottom, averaged over the last 0.5 s,
//! within 3 % of `rho g h` (the hydrostatic law, h = 0.18 m below the initial surface); no fluid
//! particle leaves the tank; the free surface (a 4-column gauge, `probes::surface_level`) stays
//! within one spacing of its initial level at x = 0.1, 0.2 and 0.3 m, sampled every 50 steps
//! (`validation::still_water`, shared with `cargo xtask choices`). Issue 4: the scene's wave
//! gauges (`Probe::Gauge`, the free-surface probe of the landslide) read the still level within
//! one spacing at every sample.

mod common;

use mrmps_engine::validation;

#[test]
fn still_water_holds_hydrostatic_pressure_and_level() {
    still_water("still_water.ron");
}

/// Issue 3: the same bounds with a coarse bottom layer (`scenes/still_water_mr.ron`). It holds
/// them with the coarse levels' gradient correction (the default, `GradientCorrection::Coarse`):
/// without it the coarse rows slide sideways while the water settles, the gradient's vertical
/// gain falls to 0.94 and the probe reads +3.9 % (docs/method-choices.md). The shipped scene's
/// surface, 0.96 spacings, is one draw: with the sound speed moved by round-off-sized steps
/// (`cargo xtask diag still_metrics scenes/still_water_mr.ron 6 3.1e-6`) 3 of 6 runs pass
/// and the others reach 1.03-1.15 (2026-12-23), so a change that is not bitwise may fail here
/// by chance; the bound stays.
#[test]
fn still_water_with_a_coarse_bottom_layer_holds_the_same_bounds() {
    still_water("still_water_mr.ron");
}

/// And with three levels (`scenes/still_water_3level.ron`: the bottom 4 cm at 2 cm, the next
/// 4 cm at 1 cm, the rest at 5 mm): level 2 meets level 1 with `alpha = 2` and the walls with
/// `alpha = 4`. Measured 2026-12-14: probe -0.25 %, surface 0.73 l0 (without the coarse gradient
/// correction -0.73 %, 0.80 l0).
#[test]
fn still_water_with_three_levels_holds_the_same_bounds() {
    still_water("still_water_3level.ron");
}

/// Issue 13: the same bounds with per-level time steps (`time_stepping: PerLevel`). In
/// still_water_mr and still_water_3level every coarse particle is split, blended or next to
/// one at every step (the coarse layers lie on the fine bottom), so nothing is held and the
/// results are those of the global step (the held share is printed: 0). With the walls beside
/// the coarse layer at its level (`tank.coarse_walls`) the coarse rows between the bottom and
/// the interface hold their terms on some odd steps (printed share 0.01); that layout is the
/// test of the held path. Without per-level steps it measures a surface 1.09 spacings off at
/// its worst (2026-12-16, `still_metrics` on the same scene; docs/method-choices.md), above
/// the bound, so it is not a shipped scene.
#[test]
fn still_water_with_per_level_time_steps_holds_the_same_bounds() {
    use mrmps_engine::scene::{TimeStepping, WallRegion};
    for name in ["still_water_mr.ron", "still_water_3level.ron"] {
        let mut scene = common::scene(name);
        scene.numerics.time_stepping = TimeStepping::PerLevel;
        check(&format!("{name}, PerLevel"), &scene);
    }
    let mut scene = common::scene("still_water_mr.ron");
    scene.numerics.time_stepping = TimeStepping::PerLevel;
    scene.tank.coarse_walls = vec![WallRegion { min_m: (-0.03, -0.03), max_m: (0.43, 0.08), level: 1 }];
    scene.validate().unwrap();
    check("still_water_mr.ron with coarse walls, PerLevel", &scene);
}

/// Issue 16: the continuity model (`validation::CONTINUITY_MODEL`: the carried density, the
/// corrected gradient on every level, gravity from the start, tension inside the fluid) holds the same bounds in the
/// three tanks, and the pressure profile of the middle half of the tank at the end is within
/// 1 % of `rho g h` (RMS of the band means against `rho g (h - y)`; issue 16's bound; the
/// paper's number-density pressure measures 2.2 %, 3.3 % and 2.6 %, `cargo xtask pressure`).
#[test]
fn still_water_with_the_continuity_model_holds_the_bounds_and_a_hydrostatic_profile() {
    for name in ["still_water.ron", "still_water_mr.ron", "still_water_3level.ron"] {
        let (scene, _) = mrmps_engine::scene::Scene::load_with(&common::root().join("scenes").join(name), &validation::continuity_overrides())
            .unwrap_or_else(|e| panic!("{e}"));
        let f = check(&format!("{name}, continuity"), &scene);
        println!("{name}, continuity: profile {:.3} % of rho g h, particles {:.3} %", 100.0 * f.profile_rms, 100.0 * f.particle_rms);
        assert!(f.profile_rms <= 0.01, "{name}: profile {:.3} % of rho g h", 100.0 * f.profile_rms);
    }
}

fn still_water(name: &str) {
    check(name, &common::scene(name));
}

fn check(name: &str, scene: &mrmps_engine::scene::Scene) -> validation::StillWater {
    let l0 = scene.numerics.spacing_m;
    let f = validation::still_water(scene, 2).unwrap_or_else(|e| panic!("{e}"));
    let err = f.probe_error();
    println!(
        "{name}: probe {:.1} Pa vs rho g h {:.1} Pa ({:+.2} %), surface within {:.2} l0 (worst at t = {:.2} s), largest speed after 1 s {:.3} m/s, at 2 s {:.3} m/s, fluid momentum at 2 s ({:.2e}, {:.2e}) kg m/s per m",
        f.probe_mean_pa,
        f.rho_g_h_pa,
        100.0 * err,
        f.worst_level_m / l0,
        f.worst_level_at_s,
        f.max_speed_after_1s,
        f.final_max_speed,
        f.momentum.x,
        f.momentum.y
    );
    println!(
        "{name}: fluid kinetic energy at 2 s {:.2e} J/m (largest after 1 s {:.2e}), held share of the particle-steps {:.2}",
        f.kinetic_energy, f.max_kinetic_energy_after_1s, f.held_share
    );
    assert!(f.late_samples >= 40, "{} samples in the last 0.5 s", f.late_samples);
    assert!(err.abs() < 0.03, "hydrostatic error {:.2} %", 100.0 * err);
    assert_eq!(f.worst_escape_m, 0.0, "a fluid particle left the tank by {} m", f.worst_escape_m);
    assert!(f.worst_level_m < l0, "free surface moved {:.2} spacings", f.worst_level_m / l0);
    let gauge = f.worst_gauge_m.expect("the still-water scenes have wave gauges");
    println!("{name}: wave gauges within {:.2} l0 of the still level", gauge / l0);
    assert!(gauge < l0, "a wave gauge read {:.2} spacings from the still level", gauge / l0);
    f
}
