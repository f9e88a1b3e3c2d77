//! `cargo xtask bench`: throughput of the paper-resolution dam break on 1 and 2 threads.

use mrmps_engine::Simulation;
use mrmps_engine::scene::Scene;
use std::time::Instant;

/// A timed stretch of a run: threads, steps taken in it, particles, wall time of the stepping
/// and seconds per stage.
struct Timing {
    threads: usize,
    steps: u64,
    particles: usize,
    wall: f64,
    stages: Vec<(&'static str, f64)>,
    /// Seconds copying components to the table and back (parts of two stages).
    ecs: (f64, f64),
}

/// Steps `sim` while `more(sim)` and times those steps (wall time and the stage timers' growth).
fn timed(sim: &mut Simulation, more: impl Fn(&Simulation) -> bool) -> std::result::Result<Timing, String> {
    let (before, first, ecs_before) = (sim.stage_seconds(), sim.steps(), sim.ecs_copy_seconds());
    let start = Instant::now();
    while more(sim) {
        sim.step().map_err(|b| b.to_string())?;
    }
    let wall = start.elapsed().as_secs_f64();
    let stages = sim.stage_seconds().iter().zip(before).map(|((s, t), (_, b))| (s.name(), t - b)).collect();
    let ecs_now = sim.ecs_copy_seconds();
    let ecs = (ecs_now.0 - ecs_before.0, ecs_now.1 - ecs_before.1);
    Ok(Timing { threads: sim.threads(), steps: sim.steps() - first, particles: sim.counts().total(), wall, stages, ecs })
}

/// `steps` steps of `scene` on `threads` threads, after 50 warm-up steps (so that allocations and
/// caches settle).
fn measure(scene: &Scene, threads: usize, steps: u64) -> std::result::Result<Timing, String> {
    let mut sim = Simulation::new(scene, threads)?;
    timed(&mut sim, |s| s.steps() < 50)?;
    timed(&mut sim, |s| s.steps() < 50 + steps)
}

/// The `--steps N` and `--rounds R` flags of the `bench` forms: `steps` and `rounds` are the
/// defaults, `None` for a flag the form does not take (then an unknown argument, as any other).
fn bench_args(args: &[String], steps: Option<u64>, rounds: Option<usize>) -> std::result::Result<(u64, usize), String> {
    let (mut s, mut r) = (steps.unwrap_or(0), rounds.unwrap_or(1));
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--steps" if steps.is_some() => s = it.next().and_then(|s| s.parse().ok()).ok_or("--steps takes a number")?,
            "--rounds" if rounds.is_some() => r = it.next().and_then(|s| s.parse().ok()).filter(|n| *n > 0).ok_or("--rounds takes a number >= 1")?,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok((s, r))
}

/// Runs `scene` from its start to `until` on `threads` threads (the build and the initial state
/// not timed: they are the same work in both resolutions and a small part of a run).
fn whole_run(scene: &Scene, threads: usize, until: f64) -> std::result::Result<Timing, String> {
    let mut sim = Simulation::new(scene, threads)?;
    timed(&mut sim, |s| s.time() < until - 1e-12).map_err(|e| format!("{}: {e}", scene.name))
}

/// `cargo xtask bench-mr [--repeat N] [--only TEXT]`: the whole paper cases, single against
/// multi-resolution, in this process on 2 threads: the dam break to 0.3 s (`dam_break` against
/// `dam_break_mr`, `dam_break_mr` without the coarse gradient correction, what it costs, and
/// `dam_break_mr_walls`, the same with the walls beside the large particles at their level, and
/// both with per-level time steps) and the landslide to 2.5 s (`landslide` against
/// `landslide_mr`, with per-level time steps, with its coarse block's walls at its level, and
/// with both). Every scene runs N times (default
/// 2), the rounds one after the other so that a slow spell of the shared machine hits all of
/// them; the table gives each run's wall time, the better of them and its ratio to the
/// single-resolution run's better one, then the seconds per stage of each scene's better run.
pub fn run_mr(args: &[String]) -> std::result::Result<(), String> {
    let (mut repeat, mut only) = (2usize, None::<String>);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--repeat" => repeat = it.next().and_then(|s| s.parse().ok()).filter(|n| *n > 0).ok_or("--repeat takes a number >= 1")?,
            "--only" => only = Some(it.next().ok_or("--only takes a text")?.clone()),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    let load = |name: &str| Scene::load(&crate::root().join("scenes").join(name)).map_err(|e| e.to_string());
    use mrmps_engine::scene::{GradientCorrection, TimeStepping, WallRegion};
    let mut mr_off = load("dam_break_mr.ron")?;
    mr_off.numerics.gradient_correction = GradientCorrection::Off;
    let per_level = |mut s: Scene| {
        s.numerics.time_stepping = TimeStepping::PerLevel;
        s
    };
    // landslide_mr with the walls beside its coarse block at its level: the left wall and the
    // bottom up to 0.1 m short of the block's end (clear of the slope's layers at the toe).
    let mut slide_walls = load("landslide_mr.ron")?;
    slide_walls.tank.coarse_walls = vec![WallRegion { min_m: (-0.15, -0.15), max_m: (2.8, 1.5), level: 1 }];
    // (case, until s, single-resolution scene, multi-resolution variants)
    let cases: Vec<(&str, f64, (String, Scene), Vec<(String, Scene)>)> = vec![
        (
            "dam break to 0.3 s",
            0.3,
            ("dam_break".into(), load("dam_break.ron")?),
            vec![
                ("dam_break_mr".into(), load("dam_break_mr.ron")?),
                ("dam_break_mr, correction Off".into(), mr_off),
                ("dam_break_mr, PerLevel".into(), per_level(load("dam_break_mr.ron")?)),
                ("dam_break_mr_walls".into(), load("dam_break_mr_walls.ron")?),
                ("dam_break_mr_walls, PerLevel".into(), per_level(load("dam_break_mr_walls.ron")?)),
            ],
        ),
        (
            "landslide to 2.5 s",
            2.5,
            ("landslide".into(), load("landslide.ron")?),
            vec![
                ("landslide_mr".into(), load("landslide_mr.ron")?),
                ("landslide_mr, PerLevel".into(), per_level(load("landslide_mr.ron")?)),
                ("landslide_mr, coarse walls".into(), slide_walls.clone()),
                ("landslide_mr, coarse walls, PerLevel".into(), per_level(slide_walls)),
            ],
        ),
    ];
    let cases: Vec<_> = cases.into_iter().filter(|c| only.as_ref().is_none_or(|o| c.0.contains(o.as_str()))).collect();
    println!("whole runs, single against multi-resolution, 2 threads, release build, {repeat} rounds");
    // results[case][scene][round]
    let mut results: Vec<Vec<Vec<Timing>>> = cases.iter().map(|c| (0..=c.3.len()).map(|_| Vec::new()).collect()).collect();
    for _ in 0..repeat {
        for (k, (_, until, sr, mrs)) in cases.iter().enumerate() {
            for (j, (_, scene)) in std::iter::once(sr).chain(mrs.iter()).enumerate() {
                results[k][j].push(whole_run(scene, 2, *until)?);
            }
        }
    }
    let walls = |runs: &[Timing]| runs.iter().map(|r| format!("{:.2}", r.wall)).collect::<Vec<_>>().join(" / ");
    println!("\n{:<20} {:<38} {:>9} {:>7} {:>22} {:>8} {:>8}", "case", "scene", "particles", "steps", "wall [s] per round", "best", "vs SR");
    for (k, (case, _, sr, mrs)) in cases.iter().enumerate() {
        let sr_best = results[k][0].iter().map(|r| r.wall).fold(f64::INFINITY, f64::min);
        for (j, (name, _)) in std::iter::once(sr).chain(mrs.iter()).enumerate() {
            let runs = &results[k][j];
            let b = runs.iter().map(|r| r.wall).fold(f64::INFINITY, f64::min);
            println!(
                "{:<20} {:<38} {:>9} {:>7} {:>22} {:>8.2} {:>7.2}x",
                if j == 0 { *case } else { "" },
                name,
                runs[0].particles,
                runs[0].steps,
                walls(runs),
                b,
                b / sr_best
            );
        }
    }
    println!("\nseconds per stage of each scene's better run:");
    for (k, (case, _, sr, mrs)) in cases.iter().enumerate() {
        let names: Vec<&String> = std::iter::once(&sr.0).chain(mrs.iter().map(|m| &m.0)).collect();
        let bests: Vec<&Timing> = results[k].iter().map(|runs| runs.iter().min_by(|a, b| a.wall.total_cmp(&b.wall)).unwrap()).collect();
        print!("{case:<20} {:>18}", "stage");
        for n in &names {
            print!(" {:>38}", n);
        }
        println!();
        for (i, (stage, _)) in bests[0].stages.iter().enumerate() {
            print!("{:<20} {stage:>18}", "");
            for b in &bests {
                print!(" {:>38.3}", b.stages[i].1);
            }
            println!();
        }
    }
    Ok(())
}

/// `cargo xtask bench --whole [--rounds N]`: issue 17's whole run against the benchmark, side by
/// side: in each round (default 3) the benchmark's 2,000 steps on 2 threads, then `mrmps run
/// scenes/dam_break.ron --until 0.3 --threads 2` (the program, with its outputs); each round's
/// ratio of the two rates and their median, and the ratio of the fastest round of each.
/// Alternating them spreads the machine's drift over both, which two commands run minutes
/// apart do not.
fn run_whole(args: &[String]) -> std::result::Result<(), String> {
    let (_, rounds) = bench_args(args, None, Some(3))?;
    let root = crate::root();
    let mrmps = crate::build_mrmps()?;
    let scene = Scene::load(&root.join("scenes/dam_break.ron")).map_err(|e| e.to_string())?;
    let out = std::env::temp_dir().join(format!("mrmps-bench-whole-{}", std::process::id()));
    println!("dam_break: the benchmark (2000 steps after 50, 2 threads) and the whole run to 0.3 s (mrmps run, 2 threads), alternated");
    println!("{:>6} {:>22} {:>22} {:>8}", "round", "bench [p-steps/s]", "whole run [p-steps/s]", "ratio");
    let (mut ratios, mut fastest) = (Vec::new(), (0.0f64, 0.0f64));
    for k in 1..=rounds {
        let b = measure(&scene, 2, 2000)?;
        let bench = b.particles as f64 * b.steps as f64 / b.wall;
        let o = std::process::Command::new(&mrmps)
            .args(["run", "scenes/dam_break.ron", "--threads", "2", "--force", "--until", "0.3"])
            .arg("--out")
            .arg(&out)
            .env("CI", "1")
            .current_dir(&root)
            .output()
            .map_err(|e| e.to_string())?;
        if !o.status.success() {
            return Err(String::from_utf8_lossy(&o.stderr).into_owned());
        }
        let whole = crate::overhead::summary_number(&out.join("summary.json"), "particle_steps_per_s")?;
        println!("{k:>6} {bench:>22.3e} {whole:>22.3e} {:>8.3}", whole / bench);
        ratios.push(whole / bench);
        fastest = (fastest.0.max(bench), fastest.1.max(whole));
    }
    let _ = std::fs::remove_dir_all(&out);
    ratios.sort_by(f64::total_cmp);
    println!("median ratio whole run / benchmark: {:.3} (issue 17 asks for at least 0.9)", ratios[ratios.len() / 2]);
    // The machine's slow spells only ever slow a run down, and a 2 s benchmark round can fall
    // in a quick spell that a 20 s whole run averages away: the fastest round of each is the
    // other reading of the same rounds.
    println!("fastest round of each: benchmark {:.3e}, whole run {:.3e} p-steps/s, ratio {:.3}", fastest.0, fastest.1, fastest.1 / fastest.0);
    Ok(())
}

/// `cargo xtask bench [--steps N] [--rounds R]`: the paper dam break, N steps (default 3,000)
/// after 50 warm-up steps on 1 and then 2 threads, R times (default 1) in turn: each run's
/// rate, the speed-up of each round and (R > 1) their median, and the stages' shares of the
/// step over all rounds together (issue 17's figures: the partly serial stages and the copies
/// between the components and the table). With several rounds the machine's drifts, which move
/// one round's speed-up by tens of per cent, show in the spread and weigh less in the median.
pub fn run(args: &[String]) -> std::result::Result<(), String> {
    if args.first().map(String::as_str) == Some("--whole") {
        return run_whole(&args[1..]);
    }
    if args.first().map(String::as_str) == Some("--scale") {
        return run_scale(&args[1..]);
    }
    if args.first().map(String::as_str) == Some("--scale-case") {
        return run_scale_case(&args[1..]);
    }
    let (steps, rounds) = bench_args(args, Some(3000), Some(1))?;
    let path = crate::root().join("scenes/dam_break.ron");
    let scene = Scene::load(&path).map_err(|e| e.to_string())?;
    println!("dam_break (paper resolution), {steps} steps after 50 warm-up steps, release build, {rounds} round(s) of 1 then 2 threads");
    // results[round] = [1 thread, 2 threads]: the rounds alternate the two so that the shared
    // machine's drifts fall on both.
    let mut results = Vec::new();
    for _ in 0..rounds {
        results.push([measure(&scene, 1, steps)?, measure(&scene, 2, steps)?]);
    }
    println!("{:>6} {:>8} {:>10} {:>9} {:>10} {:>22}", "round", "threads", "particles", "steps", "wall [s]", "particle-steps/s");
    for (k, round) in results.iter().enumerate() {
        for r in round {
            let rate = r.particles as f64 * r.steps as f64 / r.wall;
            println!("{:>6} {:>8} {:>10} {:>9} {:>10.2} {:>22.3e}", k + 1, r.threads, r.particles, r.steps, r.wall, rate);
        }
    }
    let mut speedups: Vec<f64> = results.iter().map(|[one, two]| one.wall / two.wall).collect();
    if rounds == 1 {
        println!("speed-up 2 threads / 1 thread: {:.2}", speedups[0]);
    } else {
        println!("speed-up 2 threads / 1 thread per round: {}", speedups.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(" / "));
        speedups.sort_by(f64::total_cmp);
        println!("median speed-up 2 threads / 1 thread: {:.2}", speedups[rounds / 2]);
    }
    // The shares over all rounds together: each stage's seconds summed over the rounds, over
    // the summed step time.
    let sum = |threads: usize, f: &dyn Fn(&Timing) -> f64| results.iter().map(|r| f(&r[threads])).sum::<f64>();
    let tot: Vec<f64> = (0..2).map(|k| sum(k, &|r| r.stages.iter().map(|(_, t)| t).sum())).collect();
    println!("\nper-stage share of the step time{}:", if rounds > 1 { ", all rounds together" } else { "" });
    println!("{:>20} {:>12} {:>12}", "stage", "1 thread", "2 threads");
    for (k, (name, _)) in results[0][0].stages.iter().enumerate() {
        let stage = |r: &Timing| r.stages[k].1;
        println!("{:>20} {:>11.1}% {:>11.1}%", name, 100.0 * sum(0, &stage) / tot[0], 100.0 * sum(1, &stage) / tot[1]);
    }
    // Issue 17's figures: the stages that are (partly) serial, and the copies between the
    // components and the table within them.
    let share = |k: usize, f: &dyn Fn(&Timing) -> f64| 100.0 * sum(k, f) / tot[k];
    let serial =
        |r: &Timing| r.stages.iter().filter(|(n, _)| matches!(*n, "neighbour_search" | "correction" | "diagnostics")).map(|(_, t)| t).sum::<f64>();
    println!("{:>20} {:>11.1}% {:>11.1}%", "search+corr.+diag.", share(0, &serial), share(1, &serial));
    println!("{:>20} {:>11.1}% {:>11.1}%", "ECS copy in", share(0, &|r| r.ecs.0), share(1, &|r| r.ecs.0));
    println!("{:>20} {:>11.1}% {:>11.1}%", "ECS copy out", share(0, &|r| r.ecs.1), share(1, &|r| r.ecs.1));
    Ok(())
}

/// `cargo xtask bench-kernel [--repeat N]`: the number-density pair loop alone (Eq. 3,
/// `number_density_eq3`, the hottest kernel: it also fills the step's pair list), on the paper
/// dam break's state after 200 steps and again at t = 0.1 s, N calls (default 200) each on 1
/// and on 2 threads: the fastest and the median call and the fastest per particle. A few seconds, so that a change to the
/// loop is judged at once (the whole step is `bench`). The calls are idempotent (positions do
/// not move): the number densities after them are checked to equal the first call's, bit for
/// bit, on either thread count.
///
/// With `--mr`: the multi-resolution number density (`number_density_mr`, Eqs. 9-16, with its
/// split decisions and pair list) at t = 0.1 s on dam_break_mr, on a copy of dam_break.ron
/// with a second level declared and no coarse particle (every pair plain: what the
/// multi-resolution bookkeeping costs by itself), and `number_density_eq3` on dam_break at
/// the same time, for the cost per particle side by side (issue 13).
pub fn run_kernel(args: &[String]) -> std::result::Result<(), String> {
    let mut repeat = 200usize;
    let mut mr = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--repeat" => repeat = it.next().and_then(|s| s.parse().ok()).filter(|n| *n > 0).ok_or("--repeat takes a number >= 1")?,
            "--mr" => mr = true,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if mr {
        return run_kernel_mr(repeat);
    }
    let scene = Scene::load(&crate::root().join("scenes/dam_break.ron")).map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(&scene, 2)?;
    while sim.steps() < 200 {
        sim.step().map_err(|b| b.to_string())?;
    }
    kernel_calls(&mut sim, repeat, "after 200 steps (the initial lattice barely moved)")?;
    // The loop's cost depends on how disordered the particles are (its candidates within `re`
    // and outside it interleave): the same again once the column has collapsed.
    while sim.time() < 0.1 {
        sim.step().map_err(|b| b.to_string())?;
    }
    let state = format!("at t = 0.1 s (step {}, the column collapsed)", sim.steps());
    kernel_calls(&mut sim, repeat, &state)
}

/// `repeat` calls of `number_density_eq3` on the state of `sim` on 1 and 2 threads, timed.
fn kernel_calls(sim: &mut Simulation, repeat: usize, state: &str) -> std::result::Result<(), String> {
    use mrmps_engine::systems::number_density::number_density_eq3;
    let particles = sim.counts().total();
    println!("number_density_eq3 on dam_break (paper resolution, {particles} particles) {state}, {repeat} calls");
    println!("{:>8} {:>14} {:>14} {:>22}", "threads", "fastest [ms]", "median [ms]", "fastest per particle");
    for (threads, fastest, median) in time_calls(sim, repeat, number_density_eq3)? {
        println!("{threads:>8} {:>14.3} {:>14.3} {:>19.1} ns", fastest * 1e3, median * 1e3, fastest / particles as f64 * 1e9);
    }
    Ok(())
}

/// `repeat` calls of `system` on the state of `sim`, on 1 and on 2 threads: `(threads, fastest
/// call, median call)` in s. See [`timed_calls`].
fn time_calls<M>(
    sim: &mut Simulation,
    repeat: usize,
    system: impl bevy_ecs::system::IntoSystem<(), (), M> + Copy + Send + Sync,
) -> std::result::Result<Vec<(usize, f64, f64)>, String> {
    let mut calls = [|w: &mut bevy_ecs::world::World| bevy_ecs::system::RunSystemOnce::run_system_once(w, system).map_err(|e| e.to_string())];
    timed_calls(&mut [sim], &mut calls, repeat).map(|t| t.into_iter().map(|(threads, cases)| (threads, cases[0].0, cases[0].1)).collect())
}

/// `repeat` rounds of one call of `calls[k]` on the world of `sims[k]` for every `k` in turn
/// (so that cases compared are timed side by side, through the machine's drifts), on 1 and on
/// 2 threads: per thread count, each case's `(fastest call, median call)` in s. One call of
/// each first (the table's positions are the step's end ones, not the predicted ones its
/// number densities were taken at); the calls must leave the number densities as that one
/// did, bit for bit, or the kernel is not what the step ran.
#[allow(clippy::type_complexity, reason = "one private helper of the benchmark")]
fn timed_calls<F>(sims: &mut [&mut Simulation], calls: &mut [F], repeat: usize) -> std::result::Result<Vec<(usize, Vec<(f64, f64)>)>, String>
where
    F: FnMut(&mut bevy_ecs::world::World) -> std::result::Result<(), String> + Send,
{
    use mrmps_engine::neighbours::ParticleTable;
    let bits = |sim: &Simulation| -> Vec<u64> { sim.world().resource::<ParticleTable>().n.iter().map(|n| n.to_bits()).collect() };
    let mut before = Vec::new();
    for (sim, call) in sims.iter_mut().zip(calls.iter_mut()) {
        call(sim.world_mut())?;
        before.push(bits(sim));
    }
    let mut out = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
        let mut times = vec![Vec::with_capacity(repeat); sims.len()];
        for _ in 0..repeat {
            for ((sim, call), t) in sims.iter_mut().zip(calls.iter_mut()).zip(&mut times) {
                let world = sim.world_mut();
                let start = Instant::now();
                pool.install(|| call(world))?;
                t.push(start.elapsed().as_secs_f64());
            }
        }
        let stats = times
            .iter_mut()
            .map(|t| {
                t.sort_by(f64::total_cmp);
                (t[0], t[repeat / 2])
            })
            .collect();
        out.push((threads, stats));
    }
    for (sim, b) in sims.iter().zip(&before) {
        if bits(sim) != *b {
            return Err("the repeated calls changed the number densities: the kernel is not what the step ran".into());
        }
    }
    Ok(out)
}

/// One timed call of a kernel on a world.
type KernelCall = dyn FnMut(&mut bevy_ecs::world::World) -> std::result::Result<(), String> + Send;

/// `bench-kernel --mr`: see [`run_kernel`].
fn run_kernel_mr(repeat: usize) -> std::result::Result<(), String> {
    use bevy_ecs::system::RunSystemOnce;
    use mrmps_engine::systems::multi_resolution::{gather_layouts, number_density_mr};
    use mrmps_engine::systems::number_density::number_density_eq3;
    let load = |name: &str| Scene::load(&crate::root().join("scenes").join(name)).map_err(|e| e.to_string());
    let single = load("dam_break.ron")?;
    let mut plain_only = single.clone();
    plain_only.name = "dam_break, a 2nd level, no coarse particle".into();
    plain_only.levels.push(mrmps_engine::scene::LevelSpec { spacing_ratio: 2, layout: Default::default() });
    let scenes = [single, plain_only, load("dam_break_mr.ron")?];
    let mut sims = Vec::new();
    for scene in &scenes {
        let mut sim = Simulation::new(scene, 2)?;
        while sim.time() < 0.1 {
            sim.step().map_err(|b| b.to_string())?;
        }
        if !scene.levels.is_empty() {
            // The layouts are gathered by the step before the number density; they do not change.
            sim.world_mut().run_system_once(gather_layouts).map_err(|e| e.to_string())?;
        }
        sims.push(sim);
    }
    let sr = |w: &mut bevy_ecs::world::World| w.run_system_once(number_density_eq3).map_err(|e| e.to_string());
    let mr = |w: &mut bevy_ecs::world::World| w.run_system_once(number_density_mr).map_err(|e| e.to_string());
    let mut calls: Vec<Box<KernelCall>> = vec![Box::new(sr), Box::new(mr), Box::new(mr)];
    let particles: Vec<usize> = sims.iter().map(|s| s.counts().total()).collect();
    let mut refs: Vec<&mut Simulation> = sims.iter_mut().collect();
    let results = timed_calls(&mut refs, &mut calls, repeat)?;
    println!("number density at t = 0.1 s, {repeat} rounds of one call of each case in turn, on 1 and 2 threads");
    println!(
        "{:>44} {:>10} {:>8} {:>13} {:>12} {:>10} {:>12}",
        "scene (system)", "particles", "threads", "fastest [ms]", "median [ms]", "ns/part.", "x SR/part."
    );
    for (threads, stats) in &results {
        let per: Vec<f64> = stats.iter().zip(&particles).map(|((f, _), n)| f / *n as f64 * 1e9).collect();
        for (k, scene) in scenes.iter().enumerate() {
            let system = if k == 0 { "eq3" } else { "mr" };
            println!(
                "{:>44} {:>10} {:>8} {:>13.3} {:>12.3} {:>10.1} {:>11.2}x",
                format!("{} ({system})", scene.name),
                particles[k],
                threads,
                stats[k].0 * 1e3,
                stats[k].1 * 1e3,
                per[k],
                per[k] / per[0]
            );
        }
    }
    Ok(())
}

/// The spacing divisors of `bench --scale`: the dam break at `l0`, `l0/2`, `l0/4`, `l0/8`.
const SCALES: [u32; 4] = [1, 2, 4, 8];

/// `cargo xtask bench --scale [--steps N]`: the paper dam break at `l0`, `l0/2`, `l0/4` and
/// `l0/8` (about 15 k, 55 k, 210 k and 850 k particles), N steps each (default 200) after 20
/// warm-up steps, on 2 threads: particle-steps/s, its ratio to the `l0` case's, the peak
/// resident memory per particle, and the stage shares. Each case runs in a process of its own
/// (this program again, `--scale-case`), so that its peak memory is its own, twice (the two
/// rounds one after the other); the table gives the faster of each case's two runs.
fn run_scale(args: &[String]) -> std::result::Result<(), String> {
    let (steps, _) = bench_args(args, Some(200), None)?;
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    println!("dam_break at l0/k, {steps} steps after 20 warm-up steps, 2 threads, each case in its own process, the faster of two rounds");
    let num = |r: &Vec<String>, i: usize| r[i].parse::<f64>().unwrap_or(f64::NAN);
    let mut rows: Vec<Vec<String>> = Vec::new();
    for round in 0..2 {
        for (c, k) in SCALES.iter().enumerate() {
            let out = std::process::Command::new(&exe)
                .args(["bench", "--scale-case", &k.to_string(), "--steps", &steps.to_string()])
                .output()
                .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
            let text = String::from_utf8_lossy(&out.stdout);
            if !out.status.success() {
                return Err(format!("l0/{k}: {}{}", text, String::from_utf8_lossy(&out.stderr)));
            }
            let line = text.lines().find_map(|l| l.strip_prefix("case ")).ok_or_else(|| format!("l0/{k}: no result in {text}"))?;
            let row: Vec<String> = line.split_whitespace().map(str::to_owned).collect();
            if round == 0 {
                rows.push(row);
            } else if num(&row, 3) > num(&rows[c], 3) {
                rows[c] = row;
            }
        }
    }
    let base = num(&rows[0], 3);
    println!(
        "{:>6} {:>10} {:>9} {:>10} {:>18} {:>10} {:>12} {:>14}",
        "l0/k", "particles", "steps", "wall [s]", "particle-steps/s", "vs l0", "peak [MB]", "bytes/particle"
    );
    for r in &rows {
        let (particles, peak_kb) = (num(r, 1), num(r, 4));
        println!(
            "{:>6} {:>10} {:>9} {:>10.2} {:>18.3e} {:>10.2} {:>12.0} {:>14.0}",
            format!("1/{}", r[0]),
            r[1],
            r[2],
            num(r, 5),
            num(r, 3),
            num(r, 3) / base,
            peak_kb / 1024.0,
            peak_kb * 1024.0 / particles
        );
    }
    println!("\nper-stage share of the step time:");
    print!("{:>20}", "stage");
    for k in SCALES {
        print!(" {:>9}", format!("l0/{k}"));
    }
    println!();
    for (s, stage) in mrmps_engine::schedule::MpsStep::ALL.iter().enumerate() {
        print!("{:>20}", stage.name());
        for r in &rows {
            print!(" {:>8.1}%", num(r, 6 + s));
        }
        println!();
    }
    Ok(())
}

/// One case of [`run_scale`]: prints `case K PARTICLES STEPS RATE PEAK_KB WALL SHARES...`.
fn run_scale_case(args: &[String]) -> std::result::Result<(), String> {
    let k: u32 = args.first().and_then(|s| s.parse().ok()).filter(|k| *k >= 1).ok_or("--scale-case takes a divisor >= 1")?;
    let (steps, _) = bench_args(&args[1..], Some(200), None)?;
    let mut scene = Scene::load(&crate::root().join("scenes/dam_break.ron")).map_err(|e| e.to_string())?;
    scene.numerics.spacing_m /= k as f64;
    let mut sim = Simulation::new(&scene, 2)?;
    timed(&mut sim, |s| s.steps() < 20)?;
    let r = timed(&mut sim, |s| s.steps() < 20 + steps)?;
    let rate = r.particles as f64 * r.steps as f64 / r.wall;
    let total: f64 = r.stages.iter().map(|(_, t)| t).sum();
    print!("case {k} {} {} {rate} {} {}", r.particles, r.steps, peak_resident_kb().unwrap_or(f64::NAN), r.wall);
    for (_, t) in &r.stages {
        print!(" {}", 100.0 * t / total);
    }
    println!();
    Ok(())
}

/// The process's peak resident memory, kB (Linux: `VmHWM` in /proc/self/status).
fn peak_resident_kb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}
