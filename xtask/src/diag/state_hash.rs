//! Runs a scene for a number of steps and prints a hash of the particle state, to compare two
//! builds or two thread counts bit for bit: `state_hash SCENE STEPS [THREADS]`.
use mrmps_engine::Simulation;
use std::hash::{Hash, Hasher};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let steps: u64 = args[2].parse().unwrap();
    let threads: usize = args.get(3).map_or(2, |s| s.parse().unwrap());
    let mut sim = Simulation::new(&scene, threads).unwrap();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|b| panic!("{b}"));
    }
    let mut h = std::collections::hash_map::DefaultHasher::new();
    // The pressure is the last step's, from the table (`particle_rows`).
    for r in sim.particle_rows() {
        for x in [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.pressure] {
            x.to_bits().hash(&mut h);
        }
    }
    println!("{:016x} after {} steps, t = {}", h.finish(), sim.steps(), sim.time());
}
