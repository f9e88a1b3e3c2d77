//! The same scene gives bitwise the same particle state on 1 and on 2 threads: every parallel
//! loop writes only its own particles' outputs in a fixed neighbour order, and the binning is
//! a stable counting sort. Checked on the dam break (collisions on) and on the
//! multi-resolution dam break, over 150 steps.

mod common;

use mrmps_engine::Simulation;

fn state(name: &str, threads: usize, steps: u64) -> Vec<u64> {
    state_of(common::scene(name), threads, steps)
}

fn state_of(mut scene: mrmps_engine::scene::Scene, threads: usize, steps: u64) -> Vec<u64> {
    scene.numerics.spacing_m *= 2.0;
    scene.validate().unwrap();
    let mut sim = Simulation::new(&scene, threads).unwrap();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|b| panic!("{b}"));
    }
    let rows = sim.particle_rows();
    rows.iter().flat_map(|r| [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.pressure].map(f64::to_bits)).collect()
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    for name in ["dam_break.ron", "dam_break_mr.ron"] {
        let (a, b) = (state(name, 1, 150), state(name, 2, 150));
        assert_eq!(a.len(), b.len());
        let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(differing, 0, "{name}: {differing} values differ between 1 and 2 threads");
    }
}

/// The same with per-level time steps (the coarse particles away from the interface hold their
/// terms on odd steps; 151 steps end on one).
#[test]
fn one_and_two_threads_give_the_same_bits_with_per_level_time_steps() {
    let mut scene = common::scene("dam_break_mr.ron");
    scene.numerics.time_stepping = mrmps_engine::scene::TimeStepping::PerLevel;
    let (a, b) = (state_of(scene.clone(), 1, 151), state_of(scene, 2, 151));
    assert_eq!(a.len(), b.len());
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "per-level time steps: {differing} values differ between 1 and 2 threads");
}

/// The same with the continuity model (`validation::CONTINUITY_MODEL`), whose carried density
/// and wall pressures are parallel loops of their own, single and multi-resolution.
#[test]
fn one_and_two_threads_give_the_same_bits_with_the_continuity_model() {
    for name in ["dam_break.ron", "dam_break_mr.ron"] {
        let (scene, _) =
            mrmps_engine::scene::Scene::load_with(&common::root().join("scenes").join(name), &mrmps_engine::validation::continuity_overrides())
                .unwrap();
        let (a, b) = (state_of(scene.clone(), 1, 150), state_of(scene, 2, 150));
        assert_eq!(a.len(), b.len());
        let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(differing, 0, "{name}, continuity: {differing} values differ between 1 and 2 threads");
    }
}
