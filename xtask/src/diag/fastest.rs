//! Prints the fastest fluid particles of a scene at a time (a debugging aid):
//! `fastest SCENE TIME [COUNT]`.
use mrmps_engine::{Simulation, neighbours::ParticleTable};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let until: f64 = args[2].parse().unwrap();
    let count: usize = args.get(3).map_or(15, |s| s.parse().unwrap());
    let mut sim = Simulation::new(&scene, 2).unwrap();
    while sim.time() < until {
        if let Err(b) = sim.step() {
            println!("{b}");
            break;
        }
    }
    let n0 = sim.params().n0;
    let t = sim.world().resource::<ParticleTable>();
    let only: Option<u8> = args.get(4).map(|s| s.parse().unwrap());
    let mut v: Vec<usize> =
        (0..t.len()).filter(|&i| t.role[i] == mrmps_engine::components::Role::Fluid && only.is_none_or(|l| t.level[i] == l)).collect();
    v.sort_by(|a, b| t.vel[*b].length().total_cmp(&t.vel[*a].length()));
    for &i in v.iter().take(count) {
        println!(
            "level {} x=({:.4},{:.4}) u=({:+.3},{:+.3}) p={:.0} n/n0={:.4} fs={}",
            t.level[i],
            t.pos[i].x,
            t.pos[i].y,
            t.vel[i].x,
            t.vel[i].y,
            t.p[i],
            t.n[i] / n0,
            t.free_surface[i]
        );
    }
}
