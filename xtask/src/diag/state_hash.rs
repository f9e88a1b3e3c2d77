//! Runs a scene for a number of steps and prints a hash of the particle state, to compare two
//! builds or two thread counts bit for bit: `state_hash SCENE STEPS [THREADS]`.
use mrmps_engine::{Simulation, components::*};
use std::hash::{Hash, Hasher};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let steps: u64 = args[2].parse().unwrap();
    let threads: usize = args.get(3).map_or(2, |s| s.parse().unwrap());
    let mut sim = Simulation::new(&scene, threads).unwrap();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|b| panic!("{b}"));
    }
    let w = sim.world_mut();
    let mut q = w.query::<(&Position, &Velocity, &Pressure)>();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for (p, v, pr) in q.iter(w) {
        for x in [p.0.x, p.0.y, v.0.x, v.0.y, pr.0] {
            x.to_bits().hash(&mut h);
        }
    }
    println!("{:016x} after {} steps, t = {}", h.finish(), sim.steps(), sim.time());
}
