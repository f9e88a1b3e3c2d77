//! Runs a scene for a number of steps and prints the per-stage seconds (a profiling aid):
//! `run_for SCENE STEPS [THREADS] [FROM_S]`, timing the steps after the first FROM_S seconds
//! of simulated time (default 0: from the start). SCENE `tank:FACTOR:VARIANT` is a
//! configuration of `cargo xtask extended-tank` (VARIANT `sr` or 0-3; every tool but `near` takes it).
use mrmps_engine::Simulation;
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let steps: u64 = args[2].parse().unwrap();
    let threads: usize = args.get(3).map_or(2, |s| s.parse().unwrap());
    let from_s: f64 = args.get(4).map_or(0.0, |s| s.parse().unwrap());
    let mut sim = Simulation::new(&scene, threads).unwrap();
    while sim.time() < from_s - 1e-12 {
        sim.step().unwrap_or_else(|b| panic!("{b}"));
    }
    let (builds_before, stages_before) = (sim.world().resource::<mrmps_engine::neighbours::CellGrid>().builds, sim.stage_seconds());
    let copies_before = sim.ecs_copy_seconds();
    let start = std::time::Instant::now();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|b| panic!("{b}"));
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{}: {} particles, {steps} steps in {wall:.2} s: {:.2e} particle-steps/s",
        scene.name,
        sim.counts().total(),
        sim.counts().total() as f64 * steps as f64 / wall
    );
    // Binnings: one per step, plus one each time the skin guard sorted again.
    println!("  grid builds {} in {steps} steps", sim.world().resource::<mrmps_engine::neighbours::CellGrid>().builds - builds_before);
    for ((stage, s), (_, before)) in sim.stage_seconds().into_iter().zip(stages_before) {
        println!("  {:>18} {:.3}", stage.name(), s - before);
    }
    let copies = sim.ecs_copy_seconds();
    println!("  {:>18} {:.3}\n  {:>18} {:.3}", "ECS copy in", copies.0 - copies_before.0, "ECS copy out", copies.1 - copies_before.1);
}
