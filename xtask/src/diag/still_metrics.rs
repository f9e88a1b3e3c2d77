//! The still-water figures of tests/still_water.rs for any scene file (a debugging aid):
//! `still_metrics SCENE [N STEP [EveryStep|WhenSkinSpent]]`: probe error over the last 0.5 s,
//! worst surface level, largest speed after 1 s, fluid momentum at 2 s. With N and STEP, N
//! runs at the sound speeds `c + (k - (N + 1) / 2) STEP` (`validation::round_off_sound_speeds`,
//! physically the same run), one line each, and how many keep the surface within one spacing
//! (the test's bound); the binning is the scene's unless named.
use mrmps_engine::validation;
pub fn main(args: &[String]) {
    let mut scene = super::scene(&args[1]);
    if let Some(b) = super::binning(args.get(4)) {
        scene.numerics.binning = b;
    }
    let speeds = match (args.get(2), args.get(3)) {
        (Some(n), Some(step)) => validation::round_off_sound_speeds(scene.numerics.sound_speed_m_s, n.parse().unwrap(), step.parse().unwrap()),
        _ => vec![scene.numerics.sound_speed_m_s],
    };
    let mut within = 0;
    for &c in &speeds {
        let mut s = scene.clone();
        s.numerics.sound_speed_m_s = c;
        match validation::still_water(&s, 2) {
            Ok(f) => {
                let level = f.worst_level_m / s.numerics.spacing_m;
                within += usize::from(level < 1.0);
                println!(
                    "c = {c:.7} m/s, {:?}: probe {:+.2} %, surface {level:.2} l0 (worst at {:.2} s), speed after 1 s {:.3} m/s, momentum at 2 s ({:.2e}, {:.2e}) kg m/s per m",
                    s.numerics.binning,
                    100.0 * f.probe_error(),
                    f.worst_level_at_s,
                    f.max_speed_after_1s,
                    f.momentum.x,
                    f.momentum.y
                )
            }
            Err(e) => println!("c = {c:.7} m/s: {e}"),
        }
    }
    println!("{within} of {} keep the surface within one spacing", speeds.len());
}
