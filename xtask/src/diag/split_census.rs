//! Counts the coarse particles of a multi-resolution scene by route after a number of steps
//! (split, blended, unsplit) and the pair-list entries per particle of each kind (a debugging
//! aid for the cost of the interface): `split_census SCENE STEPS`.
use mrmps_engine::{
    Simulation,
    components::Role,
    neighbours::{BLOCK, PairList, ParticleTable},
};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let steps: u64 = args[2].parse().unwrap();
    let mut sim = Simulation::new(&scene, 2).unwrap();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|b| panic!("{b}"));
    }
    let t = sim.world().resource::<ParticleTable>();
    let pairs = sim.world().resource::<PairList>();
    // (count, pair entries) for: fine non-ghost, coarse unsplit, coarse blended, coarse split.
    let mut c = [(0usize, 0usize); 4];
    for i in 0..t.len() {
        if t.role[i] == Role::Ghost || t.role[i] == Role::MovingGhost {
            continue;
        }
        let blk = &pairs.blocks[i / BLOCK];
        let k = i % BLOCK;
        let entries = (blk.offsets[k + 1] - blk.offsets[k]) as usize;
        let kind = if t.level[i] == 0 {
            0
        } else if t.scale_level[i] == t.level[i] {
            1
        } else if t.split_weight[i] < 1.0 {
            2
        } else {
            3
        };
        c[kind].0 += 1;
        c[kind].1 += entries;
    }
    for (name, (n, e)) in ["finest level", "coarse, unsplit", "coarse, blended", "coarse, split"].iter().zip(c) {
        println!("{name:>16}: {n:>6} particles, {:.1} pairs each", e as f64 / n.max(1) as f64);
    }
    if !t.active.is_empty() {
        // Per-level time steps: the slots that held their terms at the last step.
        let held = (0..t.len()).filter(|&i| !t.active[i]).count();
        println!("  held last step: {held:>6} particles (per-level time steps, step {})", sim.steps() - 1);
    }
}
