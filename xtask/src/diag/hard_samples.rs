//! How far the hard cases' figures move with round-off: `hard_samples K N STEP
//! [EveryStep|WhenSkinSpent]`. Layout K of tests/hard_cases.rs
//! (`validation::hard_test_layouts`: scenes/dam_break_mr.ron at twice its spacing in a tank
//! twice as high), run to 0.4 s on 2 threads at N sound speeds
//! `c + (k - (N + 1) / 2) STEP` (`validation::round_off_sound_speeds`, physically the same
//! run); one line a run with its figures and whether it meets the hard-case bounds
//! (`HardRun::check`), then the count that meet them. The binning is the scene's unless named.
use mrmps_engine::scene::Scene;
use mrmps_engine::validation::{hard_run, hard_test_layouts, round_off_sound_speeds};

pub fn main(args: &[String]) {
    let k: usize = args[1].parse().unwrap();
    let n: usize = args[2].parse().unwrap();
    let step: f64 = args[3].parse().unwrap();
    let mut mr = Scene::load("scenes/dam_break_mr.ron".as_ref()).unwrap();
    if let Some(b) = super::binning(args.get(4)) {
        mr.numerics.binning = b;
    }
    let scene = hard_test_layouts(&mr).swap_remove(k);
    scene.validate().unwrap();
    println!(
        "{}, {:?}, {n} sound speeds c0 + (k - {}) {step:e} m/s (c0 = {}), to 0.4 s, 2 threads",
        scene.name,
        scene.numerics.binning,
        (n as f64 + 1.0) / 2.0,
        scene.numerics.sound_speed_m_s
    );
    let mut met = 0;
    for c in round_off_sound_speeds(scene.numerics.sound_speed_m_s, n, step) {
        let mut s = scene.clone();
        s.numerics.sound_speed_m_s = c;
        let run = hard_run(&s, 2, 0.4).unwrap();
        let verdict = run.check().map_or_else(
            |e| format!("FAILS: {e}"),
            |()| {
                met += 1;
                "meets the bounds".to_string()
            },
        );
        println!("  c = {c:.7} m/s: Mach {:.3}, largest n/n0 {:.4}: {verdict}", run.max_mach(), run.max_n_ratio);
    }
    println!("{met} of {n} meet the hard-case bounds");
}
