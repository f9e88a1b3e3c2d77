//! Prints the health numbers of a scene every N steps (a debugging aid).
use mrmps_engine::Simulation;
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let until: f64 = args[2].parse().unwrap();
    let every: u64 = args.get(3).map_or(500, |s| s.parse().unwrap());
    let mut sim = Simulation::new(&scene, 2).unwrap();
    while sim.time() < until {
        if let Err(b) = sim.step() {
            println!("{b}");
            break;
        }
        if sim.steps().is_multiple_of(every) {
            let s = sim.stats();
            println!(
                "t={:.4} step={} umax={:.4} n/n0=[{:.4},{:.4}] pmax={:.1}",
                sim.time(),
                sim.steps(),
                s.max_speed,
                s.min_n_ratio,
                s.max_n_ratio,
                s.max_pressure
            );
        }
    }
}
