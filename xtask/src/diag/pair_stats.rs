//! `pair_stats SCENE T1,T2,...` (or `T1 T2 ...`): at each simulated time, the step's pairs
//! (the pair list's entries) per particle, how many of them have a ghost neighbour, and how
//! far apart in the cell-sorted table two particles of consecutive query order are, on
//! average (1 when the query order is the cell order; the copies between the ECS and the
//! table read and write more scattered memory as it grows).
use mrmps_engine::Simulation;
use mrmps_engine::neighbours::{PairList, ParticleTable};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    // The times as one list (`0.1,0.2`) or several arguments (`0.1 0.2`, once silently cut to
    // the first).
    let times: Vec<f64> = args[2..].iter().flat_map(|a| a.split(',')).map(|t| t.parse().expect("times in s, comma- or space-separated")).collect();
    let mut sim = Simulation::new(&scene, 2).unwrap();
    println!("{:>8} {:>10} {:>15} {:>12} {:>16}", "t [s]", "pairs", "per particle", "ghost pairs", "mean slot jump");
    for t in times {
        while sim.time() < t - 1e-12 {
            sim.step().unwrap_or_else(|b| panic!("{b}"));
        }
        let w = sim.world();
        let (pairs, table) = (w.resource::<PairList>(), w.resource::<ParticleTable>());
        let total: usize = pairs.blocks.iter().map(|b| b.j.len()).sum();
        let ghost = pairs.blocks.iter().flat_map(|b| b.j.iter()).filter(|j| table.role[**j as usize].is_ghost()).count();
        let jump = table.slot_of_query.windows(2).map(|s| (s[1] as f64 - s[0] as f64).abs()).sum::<f64>() / (table.len().max(2) - 1) as f64;
        println!("{:>8.3} {total:>10} {:>15.2} {ghost:>12} {jump:>16.1}", sim.time(), total as f64 / table.len() as f64);
    }
}
