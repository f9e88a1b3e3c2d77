//! Prints, every N steps, the closest host distance of each pair of levels over the pair list,
//! in finest spacings (a debugging aid): `closest SCENE TIME [EVERY]`.
use mrmps_engine::{
    Simulation,
    components::Role,
    neighbours::{PairList, ParticleTable},
};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let until: f64 = args[2].parse().unwrap();
    let every: u64 = args.get(3).map_or(200, |s| s.parse().unwrap());
    let mut sim = Simulation::new(&scene, 2).unwrap();
    while sim.time() < until {
        if let Err(b) = sim.step() {
            println!("{b}");
            break;
        }
        if !sim.steps().is_multiple_of(every) {
            continue;
        }
        let l0 = sim.params().l0;
        let t = sim.world().resource::<ParticleTable>();
        let pairs = sim.world().resource::<PairList>();
        let mut best = [[f64::INFINITY; 2]; 2];
        for i in 0..t.len() {
            if t.role[i] != Role::Fluid {
                continue;
            }
            for &j in pairs.of(i).0 {
                let j = j as usize;
                if t.role[j] != Role::Fluid {
                    continue;
                }
                let d = (t.pos[j] - t.pos[i]).length() / l0;
                let (a, b) = (t.level[i].min(1) as usize, t.level[j].min(1) as usize);
                best[a][b] = best[a][b].min(d);
            }
        }
        println!(
            "t={:.4} fine-fine {:.2} fine-coarse {:.2} coarse-coarse {:.2} umax {:.2}",
            sim.time(),
            best[0][0],
            best[0][1].min(best[1][0]),
            best[1][1],
            sim.stats().max_speed
        );
    }
}
