//! How often a scene completes at a Courant number, over sound speeds that differ from its own
//! by round-off-sized amounts (physically the same run, numerically a different sample of
//! the same chaotic impact): `courant_samples SCENE CR N STEP [EveryStep|WhenSkinSpent]
//! [UNTIL_S]`. Run k of N (k = 1..N) is SCENE at Courant number CR with the sound speed `c +
//! (k - (N + 1) / 2) STEP` written to seven decimals (as `mrmps run --set
//! numerics.sound_speed_m_s=...` was given it), 2 threads, to UNTIL_S (default 0.3 s) with
//! every health guard on; one line a run (completed, or where and why it stopped), then the
//! count. The binning is the scene's unless named. CR may exceed `scene::MAX_COURANT` (which
//! these samples set, and which `check` holds every run to): the run is built at the limit and
//! its Courant number then set to CR.
use mrmps_engine::Simulation;
use mrmps_engine::params::{MpsParams, SimClock};
use mrmps_engine::scene::MAX_COURANT;
use mrmps_engine::validation::round_off_sound_speeds;
pub fn main(args: &[String]) {
    let mut scene = super::scene(&args[1]);
    let courant: f64 = args[2].parse().unwrap();
    let n: usize = args[3].parse().unwrap();
    let step: f64 = args[4].parse().unwrap();
    if let Some(b) = super::binning(args.get(5)) {
        scene.numerics.binning = b;
    }
    let until: f64 = args.get(6).map_or(0.3, |s| s.parse().unwrap());
    let c0 = scene.numerics.sound_speed_m_s;
    println!(
        "{}: Courant {courant}, {:?}, {n} sound speeds c0 + (k - {}) {step:e} m/s (c0 = {c0}), to {until} s, 2 threads",
        scene.name,
        scene.numerics.binning,
        (n as f64 + 1.0) / 2.0
    );
    let mut completed = 0;
    for c in round_off_sound_speeds(c0, n, step) {
        let mut s = scene.clone();
        s.numerics.sound_speed_m_s = c;
        // Built at a Courant number `check` accepts, then set to CR: the tool looks past the
        // limit that these samples set (`scene::MAX_COURANT`), which `check` enforces.
        s.numerics.courant = courant.min(MAX_COURANT);
        let mut sim = Simulation::new(&s, 2).unwrap();
        sim.world_mut().resource_mut::<MpsParams>().courant = courant;
        let dt = sim.world().resource::<MpsParams>().time_step(0.0);
        sim.world_mut().resource_mut::<SimClock>().dt = dt;
        let mut stop = None;
        while sim.time() < until - 1e-12 {
            if let Err(b) = sim.step() {
                stop = Some(b.to_string());
                break;
            }
        }
        match stop {
            None => {
                completed += 1;
                println!("  c = {c:.7} m/s: completed, {} steps", sim.steps());
            }
            Some(why) => println!("  c = {c:.7} m/s: {why}"),
        }
    }
    println!("completed {completed} of {n}");
}
