//! `cargo xtask landslide`: the submarine landslide in single and multi-resolution (paper
//! sec. 4.2, Fig. 13), the multi-resolution one also with the paper's instant split switch
//! (`coarse_split: WithFinerNeighbours`), and two
//! single-resolution runs that differ only in a numerical
//! parameter (Courant number 0.4 instead of 0.5, sound speed 20 instead of 18 m/s) to show how
//! far the profile moves for reasons that have nothing to do with resolution. Prints the
//! profile differences and the event times; writes the profiles to
//! `docs/validation/landslide_profiles.csv`.

use mrmps_engine::scene::{CoarseSplit, Scene};
use mrmps_engine::validation::{LandslideRun, landslide_run, profile_difference};
use std::fmt::Write as _;

/// The left-wall gauge of the landslide scenes.
pub const LEFT_WALL_GAUGE: &str = "gauge_left_wall";
/// The reflection is looked for after this time, s (before it the left wall only sees the
/// settling of the water under gravity).
pub const REFLECTION_FROM_S: f64 = 0.8;

pub fn run(_args: &[String]) -> Result<(), String> {
    let root = crate::root();
    let sr = Scene::load(&root.join("scenes/landslide.ron")).map_err(|e| e.to_string())?;
    let mr = Scene::load(&root.join("scenes/landslide_mr.ron")).map_err(|e| e.to_string())?;
    let mut switch = mr.clone();
    switch.numerics.coarse_split = CoarseSplit::WithFinerNeighbours;
    let mut cr = sr.clone();
    cr.numerics.courant = 0.4;
    let mut c20 = sr.clone();
    c20.numerics.sound_speed_m_s = 20.0;
    let runs: Vec<(&str, Scene)> = vec![("SR", sr.clone()), ("MR", mr), ("MR, paper switch", switch), ("SR, Cr 0.4", cr), ("SR, c 20 m/s", c20)];
    let mut results: Vec<(&str, LandslideRun)> = Vec::new();
    println!("{:>14} {:>10} {:>7} {:>9} {:>11} {:>22}", "run", "particles", "steps", "wall [s]", "strike [s]", "left-wall peak [s, m]");
    for (name, scene) in runs {
        let r = landslide_run(&scene, 2, scene.end_time_s)?;
        let peak = r.peak(LEFT_WALL_GAUGE, REFLECTION_FROM_S).ok_or("no left-wall gauge")?;
        println!(
            "{name:>14} {:>10} {:>7} {:>9.1} {:>11} {:>14.2}, {:.3}",
            r.particles,
            r.steps,
            r.wall_s,
            r.strike_s.map_or("never".into(), |t| format!("{t:.2}")),
            peak.0,
            peak.1
        );
        results.push((name, r));
    }
    println!("paper: the water strikes the inclined wall at about 0.6 s and reflects from the left wall around 1.5 s");
    println!("\nfree-surface elevation against the single-resolution run, RMS / largest |difference| [m] (at x [m]):");
    let base = &results[0].1;
    print!("{:>6}", "t [s]");
    for (name, _) in &results[1..] {
        print!(" {name:>24}");
    }
    println!(" {:>12}", "SR max|eta|");
    for (k, (t, prof)) in base.profiles.iter().enumerate() {
        print!("{t:>6.1}");
        for (_, r) in &results[1..] {
            let (rms, worst, x) = profile_difference(prof, &r.profiles[k].1)?;
            print!(" {:>24}", format!("{rms:.4} / {worst:.3} ({x:.2})"));
        }
        let amp = prof.iter().filter(|p| p.1.is_finite()).map(|p| p.1.abs()).fold(0.0, f64::max);
        println!(" {amp:>12.3}");
    }
    let mut csv = String::from("t_s,x_m,eta_sr_m,eta_mr_m\n");
    for (k, (t, prof)) in base.profiles.iter().enumerate() {
        for ((x, a), (_, b)) in prof.iter().zip(&results[1].1.profiles[k].1) {
            let _ = writeln!(csv, "{t},{x},{a},{b}");
        }
    }
    let dir = root.join("docs/validation");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("landslide_profiles.csv"), csv).map_err(|e| e.to_string())?;
    println!("profiles written to docs/validation/landslide_profiles.csv");
    Ok(())
}
