//! Issue 6, short versions of `cargo xtask stress`: the multi-resolution dam-break layouts of
//! the hard cases (`alpha` = 3 and 4, three levels, coarse up to the free surface, coarse at
//! the front carried into the splash) at twice the paper's spacing, to t = 0.4 s (past the
//! impact on the far wall, about 0.3 s), in a tank twice as high as the paper's. Bounds
//! (`validation::HardRun::check`, the same as `cargo xtask stress`): each run completes with
//! every health guard of the engine on (no non-finite value, no fluid particle out of the
//! domain, through a wall, faster than sound or crushed), every fluid particle is inside the
//! tank at the end, no fluid particle in any step is faster than
//! `HARD_MAX_MACH` times the sound speed or compressed beyond `HARD_MAX_N_RATIO` (where those come
//! from is said at the constants). The `check` limits on sound speed and Courant number are
//! unit-tested in `scene/`.

mod common;

use mrmps_engine::validation::{hard_run, hard_test_layouts};

/// Runs layout `k` of `validation::hard_test_layouts` (twice the paper's spacing) to 0.4 s and
/// holds it to the hard-case bounds (`validation::HARD_MAX_MACH`, `HARD_MAX_N_RATIO`).
fn layout(k: usize) {
    layout_with(k, &[]);
}

/// [`layout`] with `overrides` applied to `scenes/dam_break_mr.ron` first.
fn layout_with(k: usize, overrides: &[mrmps_engine::overrides::Override]) {
    let (mr, _) = mrmps_engine::scene::Scene::load_with(&common::root().join("scenes/dam_break_mr.ron"), overrides).unwrap_or_else(|e| panic!("{e}"));
    // Twice the spacing, walls twice the paper's height: the jet up the far wall tops the
    // paper's at about 0.4 s.
    let scene = hard_test_layouts(&mr).swap_remove(k);
    scene.validate().unwrap_or_else(|e| panic!("{}: {e}", scene.name));
    let run = hard_run(&scene, 2, 0.4).unwrap();
    println!("{}: {}", scene.name, run.figures());
    if let Err(e) = run.check() {
        panic!("{}: {e}", scene.name);
    }
}

#[test]
fn alpha_3_completes_past_the_impact() {
    layout(0);
}

#[test]
fn alpha_4_completes_past_the_impact() {
    layout(1);
}

/// Before the blend base (multi_resolution.rs) this stopped at t = 0.086 s with a particle
/// faster than sound: a level-2 particle blended towards level 0 left out its level-1
/// neighbours in the rest of its terms.
#[test]
fn three_levels_complete_past_the_impact() {
    layout(2);
}

#[test]
fn coarse_up_to_the_free_surface_completes_past_the_impact() {
    layout(3);
}

/// One draw of a rare event: with the sound speed moved by round-off-sized steps (`cargo
/// xtask diag hard_samples 4 12 2.3e-6`, 2026-12-23) 1 of 12 runs splashes at Mach 0.430 and
/// `n/n0` 1.244, past both bounds (the others 0.138-0.247); so a change that is not bitwise may
/// fail here by chance. The bounds stay.
#[test]
fn coarse_front_carried_into_the_splash_completes_past_the_impact() {
    layout(4);
}

/// Issue 16: every layout with the continuity model (`validation::CONTINUITY_MODEL`), held to
/// the same bounds.
#[test]
fn every_layout_completes_past_the_impact_with_the_continuity_model() {
    for k in 0..5 {
        layout_with(k, &mrmps_engine::validation::continuity_overrides());
    }
}
