//! Multi-resolution scenes: particle counts and the initial number density.
//!
//! Every fluid particle of the shipped multi-resolution scenes that is more than two of its
//! own kernel radii from a free surface (the top, and a side of the water that is not a wall)
//! starts with `n = n0` to round-off (1e-12): the
//! fictitious particles of every coarse particle tile the finer lattice and the neighbour
//! search finds every pair across two and three levels. A pair missed by the search, a wrong
//! fictitious offset or a wrong mean/sum in Eqs. 9-16 breaks it.

mod common;

use mrmps_engine::Simulation;
use mrmps_engine::components::Role;
use mrmps_engine::neighbours::ParticleTable;

fn initial_n_is_n0_below_the_surface(name: &str) {
    let scene = common::scene(name);
    let top = scene.fluid_top_m();
    // The water's right-hand side, when it is a free surface (the dam break's face).
    let right = scene.fluid.iter().map(|b| b.max_m.0).fold(0.0, f64::max);
    let right = if right < scene.tank.width_m { right } else { f64::INFINITY };
    let sim = Simulation::new(&scene, 1).unwrap();
    let p = sim.params();
    let t = sim.world().resource::<ParticleTable>();
    let (mut checked, mut worst) = (0, 0.0f64);
    for i in 0..t.len() {
        let s = p.spacing(t.level[i]);
        let margin = 2.0 * p.re * s / p.l0 + s;
        if t.role[i] == Role::Fluid && t.pos[i].y < top - margin && t.pos[i].x < right - margin {
            worst = worst.max((t.n[i] / p.n0 - 1.0).abs());
            checked += 1;
        }
    }
    println!("{name}: {checked} fluid particles below the surface layer, max |n/n0 - 1| = {worst:.1e}");
    assert!(checked > 100);
    assert!(worst < 1e-12, "{name}: max |n/n0 - 1| = {worst}");
}

#[test]
fn dam_break_mr_starts_at_n0() {
    initial_n_is_n0_below_the_surface("dam_break_mr.ron");
}

#[test]
fn dam_break_with_coarse_walls_starts_at_n0() {
    initial_n_is_n0_below_the_surface("dam_break_mr_walls.ron");
}

#[test]
fn still_water_mr_starts_at_n0() {
    initial_n_is_n0_below_the_surface("still_water_mr.ron");
}

#[test]
fn three_level_scene_starts_at_n0() {
    initial_n_is_n0_below_the_surface("still_water_3level.ron");
}

/// A scene with one level runs the single-resolution systems only: none of the
/// multi-resolution outputs (split levels and weights, gradient factors per pair) is ever
/// written, while a multi-resolution scene writes them all.
#[test]
fn a_single_level_scene_runs_no_multi_resolution_system() {
    use mrmps_engine::neighbours::PairList;
    for (name, multi) in [("still_water.ron", false), ("dam_break.ron", false), ("still_water_mr.ron", true)] {
        let mut scene = common::scene(name);
        scene.numerics.spacing_m *= if multi { 1.0 } else { 2.0 };
        scene.validate().unwrap();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        for _ in 0..10 {
            sim.step().unwrap();
        }
        let t = sim.world().resource::<ParticleTable>();
        let pairs = sim.world().resource::<PairList>();
        let written = !t.scale_level.is_empty() || !t.split_weight.is_empty() || pairs.blocks.iter().any(|b| !b.g.is_empty());
        assert_eq!(written, multi, "{name}");
    }
}
