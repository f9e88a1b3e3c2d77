//! Issue 6: checkpoint and restart. A run interrupted by a checkpoint and resumed from it ends
//! bit for bit where the uninterrupted run ends (positions, velocities, pressures, the clock),
//! for the multi-resolution dam break (collisions, two levels) and the landslide (a moving
//! body, profiles due after the restart). A property of the whole state, so the bound is
//! equality.

mod common;

use mrmps_engine::Simulation;

fn state(sim: &mut Simulation) -> (Vec<u64>, f64, f64, u64) {
    let bits = sim
        .particle_rows()
        .iter()
        .flat_map(|r| [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.pressure, r.number_density])
        .map(f64::to_bits)
        .collect();
    (bits, sim.time(), sim.dt(), sim.steps())
}

fn check(name: &str, first: u64, total: u64) {
    check_text(name, &std::fs::read_to_string(common::root().join("scenes").join(name)).unwrap(), first, total);
}

fn check_text(name: &str, text: &str, first: u64, total: u64) {
    let scene = mrmps_engine::scene::Scene::from_ron(text).unwrap();
    scene.validate().unwrap();
    let mut straight = Simulation::new(&scene, 2).unwrap();
    for _ in 0..total {
        straight.step().unwrap();
    }
    let mut before = Simulation::new(&scene, 2).unwrap();
    for _ in 0..first {
        before.step().unwrap();
    }
    let bytes = before.checkpoint(text);
    let at_checkpoint = state(&mut before);
    drop(before);
    let (_, _, mut resumed) = Simulation::resume(&bytes, 1).unwrap();
    assert_eq!(resumed.steps(), first);
    // Before any step, the resumed run reads what the checkpointed one did (the last step's
    // pressure and number density come from the checkpoint, not from the table's start).
    assert!(state(&mut resumed) == at_checkpoint, "{name}: the resumed run's rows before its first step differ from the checkpointed run's");
    for _ in first..total {
        resumed.step().unwrap();
    }
    let (a, b) = (state(&mut straight), state(&mut resumed));
    assert_eq!(a.1.to_bits(), b.1.to_bits(), "{name}: time");
    assert_eq!(a.2.to_bits(), b.2.to_bits(), "{name}: dt");
    assert_eq!(a.3, b.3, "{name}: steps");
    let differing = a.0.iter().zip(&b.0).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "{name}: {differing} of {} values differ after the restart", a.0.len());
    println!("{name}: {} values equal after {total} steps with a restart at step {first} (resumed on 1 thread, run on 2)", a.0.len());
}

#[test]
fn a_resumed_run_ends_bitwise_where_the_uninterrupted_one_ends() {
    check("dam_break_mr.ron", 120, 240);
    check("landslide.ron", 300, 760);
}

/// With per-level time steps the held coarse particles carry their pressure gradient and
/// correction matrix across the checkpoint (version 3): restarted at an odd step, when the
/// coarse particles away from the interface hold their terms.
#[test]
fn a_resumed_run_with_per_level_time_steps_ends_bitwise_where_the_uninterrupted_one_ends() {
    let text = std::fs::read_to_string(common::root().join("scenes/dam_break_mr.ron")).unwrap();
    let text = text.replacen("numerics: (", "numerics: (\n        time_stepping: PerLevel,", 1);
    assert!(text.contains("PerLevel"));
    check_text("dam_break_mr.ron with time_stepping: PerLevel", &text, 121, 240);
}

/// With the continuity model each particle's carried density is state of its own (checkpoint
/// version 4): the multi-resolution dam break and the landslide (a moving body, whose wall
/// particles take the fluid's pressure) resume bit for bit.
#[test]
fn a_resumed_run_with_the_continuity_model_ends_bitwise_where_the_uninterrupted_one_ends() {
    for (name, first, total) in [("dam_break_mr.ron", 120, 240), ("landslide.ron", 300, 760)] {
        let (_, text) =
            mrmps_engine::scene::Scene::load_with(&common::root().join("scenes").join(name), &mrmps_engine::validation::continuity_overrides())
                .unwrap();
        assert!(text.contains("Continuity"));
        check_text(&format!("{name}, continuity"), &text, first, total);
    }
}
