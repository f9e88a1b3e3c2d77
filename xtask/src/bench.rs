//! `cargo xtask bench`: throughput of the paper-resolution dam break on 1 and 2 threads.

use mrmps_engine::Simulation;
use mrmps_engine::scene::Scene;
use std::time::Instant;

struct Result {
    threads: usize,
    steps: u64,
    particles: usize,
    wall: f64,
    stages: Vec<(&'static str, f64)>,
}

fn measure(scene: &Scene, threads: usize, steps: u64) -> std::result::Result<Result, String> {
    let mut sim = Simulation::new(scene, threads)?;
    // Warm-up: a few steps so that allocations and caches settle; timers restart after.
    for _ in 0..50 {
        sim.step().map_err(|b| b.to_string())?;
    }
    let before: Vec<f64> = sim.stage_seconds().iter().map(|(_, t)| *t).collect();
    let start = Instant::now();
    for _ in 0..steps {
        sim.step().map_err(|b| b.to_string())?;
    }
    let wall = start.elapsed().as_secs_f64();
    let stages = sim.stage_seconds().iter().zip(before).map(|((s, t), b)| (s.name(), t - b)).collect();
    Ok(Result { threads, steps, particles: sim.counts().total(), wall, stages })
}

fn steps_arg(args: &[String], default: u64) -> std::result::Result<u64, String> {
    let mut steps = default;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--steps" => steps = it.next().and_then(|s| s.parse().ok()).ok_or("--steps takes a number")?,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(steps)
}

/// `cargo xtask bench-mr`: `dam_break`, `dam_break_mr` and `dam_break_mr` without the coarse
/// gradient correction (`gradient_correction: Off`, what it costs) for the same steps on 2
/// threads, side by side in this process.
pub fn run_mr(args: &[String]) -> std::result::Result<(), String> {
    let steps = steps_arg(args, 1000)?;
    let load = |name: &str| Scene::load(&crate::root().join("scenes").join(name)).map_err(|e| e.to_string());
    let (sr, mr) = (load("dam_break.ron")?, load("dam_break_mr.ron")?);
    let mut mr_off = mr.clone();
    mr_off.numerics.gradient_correction = mrmps_engine::scene::GradientCorrection::Off;
    println!("dam_break vs dam_break_mr, {steps} steps after 50 warm-up steps, 2 threads, release build");
    let results = [("dam_break", measure(&sr, 2, steps)?), ("dam_break_mr", measure(&mr, 2, steps)?), ("mr, no corr.", measure(&mr_off, 2, steps)?)];
    println!("{:>14} {:>10} {:>10} {:>22}", "scene", "particles", "wall [s]", "particle-steps/s");
    for (name, r) in &results {
        println!("{:>14} {:>10} {:>10.2} {:>22.3e}", name, r.particles, r.wall, r.particles as f64 * r.steps as f64 / r.wall);
    }
    println!("wall-time saving of dam_break_mr: {:.1} %", 100.0 * (1.0 - results[1].1.wall / results[0].1.wall));
    println!("wall-time saving without the coarse gradient correction: {:.1} %", 100.0 * (1.0 - results[2].1.wall / results[0].1.wall));
    println!("\nseconds per stage:{:>13} {:>12} {:>12}", "dam_break", "dam_break_mr", "no corr.");
    for (k, (stage, t_sr)) in results[0].1.stages.iter().enumerate() {
        println!("{:>20} {:>10.3} {:>12.3} {:>12.3}", stage, t_sr, results[1].1.stages[k].1, results[2].1.stages[k].1);
    }
    Ok(())
}

pub fn run(args: &[String]) -> std::result::Result<(), String> {
    let steps = steps_arg(args, 3000)?;
    let path = crate::root().join("scenes/dam_break.ron");
    let scene = Scene::load(&path).map_err(|e| e.to_string())?;
    println!("dam_break (paper resolution), {steps} steps after 50 warm-up steps, release build");
    let results = [measure(&scene, 1, steps)?, measure(&scene, 2, steps)?];
    println!("{:>8} {:>10} {:>9} {:>10} {:>22}", "threads", "particles", "steps", "wall [s]", "particle-steps/s");
    for r in &results {
        let rate = r.particles as f64 * r.steps as f64 / r.wall;
        println!("{:>8} {:>10} {:>9} {:>10.2} {:>22.3e}", r.threads, r.particles, r.steps, r.wall, rate);
    }
    println!("speed-up 2 threads / 1 thread: {:.2}", results[0].wall / results[1].wall);
    println!("\nper-stage share of the step time:");
    println!("{:>20} {:>12} {:>12}", "stage", "1 thread", "2 threads");
    let tot: Vec<f64> = results.iter().map(|r| r.stages.iter().map(|(_, t)| t).sum()).collect();
    for (k, (name, t1)) in results[0].stages.iter().enumerate() {
        let t2 = results[1].stages[k].1;
        println!("{:>20} {:>11.1}% {:>11.1}%", name, 100.0 * t1 / tot[0], 100.0 * t2 / tot[1]);
    }
    Ok(())
}
