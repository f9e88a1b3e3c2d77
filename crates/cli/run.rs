//! `mrmps check` and `mrmps run`.

use crate::Failure;
use crate::json::{self, Value};
use crate::progress::Progress;
use mrmps_engine::Simulation;
use mrmps_engine::build::{self, RoleCounts};
use mrmps_engine::params::MpsParams;
use mrmps_engine::scene::{Probe, Scene};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn load(path: &Path) -> Result<Scene, Failure> {
    Scene::load(path).map_err(|e| Failure::input(e.to_string()))
}

fn counts_line(c: &RoleCounts) -> String {
    format!("particles: {} (fluid {}, wall {}, ghost {})", c.total(), c.fluid, c.wall, c.ghost)
}

/// `mrmps check SCENE`.
pub fn check(path: &Path) -> Result<(), Failure> {
    let scene = load(path)?;
    let particles = build::particles(&scene);
    let counts = RoleCounts::of(&particles);
    let p = MpsParams::from_scene(&scene);
    println!("{}: scene {:?} is valid", path.display(), scene.name);
    println!("{}", counts_line(&counts));
    if p.levels > 1 {
        let per_level: Vec<String> = (0..p.levels)
            .map(|l| {
                let n = particles.iter().filter(|b| b.level.0 as usize == l).count();
                format!("level {l} ({} m): {n}", p.spacing(l as u8))
            })
            .collect();
        println!("resolution levels: {}", per_level.join(", "));
    }
    println!(
        "l0 = {} m, re = {} m, n0 = {:.6}, c = {} m/s, dt = {:.4e} s, end time {} s",
        p.l0,
        p.re,
        p.n0,
        p.sound_speed,
        p.time_step(0.0),
        scene.end_time_s
    );
    Ok(())
}

/// Creates the output folder and checks that a file can be written in it.
fn prepare_out(out: &Path) -> Result<(), Failure> {
    let fail = |e: std::io::Error| Failure::input(format!("cannot write to output folder {}: {e}", out.display()));
    fs::create_dir_all(out).map_err(fail)?;
    let probe = out.join(".mrmps-write-test");
    File::create(&probe).map_err(fail)?;
    let _ = fs::remove_file(probe);
    Ok(())
}

/// Writes `text` to `path` through a temporary file and a rename, so that the file is either
/// complete or absent.
fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, text)?;
    fs::rename(tmp, path)
}

struct ProbeFiles {
    out: PathBuf,
    /// Per probe: its open time-series file (none for a profile, whose files are written whole).
    files: Vec<Option<(PathBuf, BufWriter<File>)>>,
    names: Vec<String>,
}

impl ProbeFiles {
    fn create(out: &Path, sim: &Simulation) -> Result<Self, Failure> {
        let mut files = Vec::new();
        for ch in &sim.probes().channels {
            if matches!(ch.probe, Probe::Profile { .. }) {
                files.push(None);
                continue;
            }
            let path = out.join(format!("{}.csv", ch.probe.name()));
            let f = File::create(&path).map_err(|e| Failure::input(format!("cannot create {}: {e}", path.display())))?;
            let mut w = BufWriter::new(f);
            writeln!(w, "{}", ch.header()).map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
            files.push(Some((path, w)));
        }
        let names = sim.probes().channels.iter().map(|c| c.probe.name().to_string()).collect();
        Ok(Self { out: out.to_path_buf(), files, names })
    }

    /// Appends the samples and the profiles taken since the last call.
    fn write(&mut self, sim: &mut Simulation) -> Result<(), Failure> {
        let mut touched = vec![false; self.files.len()];
        for (k, t, v) in sim.drain_probe_samples() {
            if let Some((path, w)) = &mut self.files[k] {
                writeln!(w, "{t},{v}").map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
                touched[k] = true;
            }
        }
        for (k, file) in self.files.iter_mut().enumerate() {
            if let Some((path, w)) = file
                && touched[k]
            {
                w.flush().map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
            }
        }
        for (k, time, points) in sim.drain_profiles() {
            let path = self.out.join(format!("{}_t{time:?}.csv", self.names[k]));
            let mut text = String::from("x_m,eta_m\n");
            for (x, eta) in points {
                text.push_str(&format!("{x},{eta}\n"));
            }
            write_atomic(&path, &text).map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
        }
        Ok(())
    }
}

/// `mrmps run SCENE --out DIR [--until S] [--threads N]`.
pub fn run(path: &Path, out: &Path, until: Option<f64>, threads: Option<usize>) -> Result<(), Failure> {
    let scene = load(path)?;
    let until = until.unwrap_or(scene.end_time_s);
    if !(until.is_finite() && until > 0.0) {
        return Err(Failure::input(format!("--until must be a time > 0 s (got {until})")));
    }
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 {
        return Err(Failure::input("--threads must be at least 1"));
    }
    prepare_out(out)?;
    let mut sim = Simulation::new(&scene, threads).map_err(Failure::run)?;
    let mut probes = ProbeFiles::create(out, &sim)?;
    probes.write(&mut sim)?;
    let particles = sim.counts().total();
    let mut progress = Progress::new(particles, until);
    let start = Instant::now();
    let mut stopped = None;
    // Stop at the first step that reaches `until` (within round-off).
    while sim.time() < until - 1e-12 {
        if let Err(b) = sim.step() {
            stopped = Some(b.to_string());
            break;
        }
        probes.write(&mut sim)?;
        progress.update(sim.time(), sim.steps());
    }
    let wall = start.elapsed().as_secs_f64();
    progress.finish();
    probes.write(&mut sim)?;
    let rate = particles as f64 * sim.steps() as f64 / wall.max(1e-9);
    let summary = summary_json(&scene, &sim, wall, rate, stopped.as_deref());
    write_atomic(&out.join("summary.json"), &json::to_string(&summary))
        .map_err(|e| Failure::run(format!("cannot write {}: {e}", out.join("summary.json").display())))?;
    if let Some(msg) = stopped {
        return Err(Failure::run(format!("{msg} (outputs up to the last good step are in {})", out.display())));
    }
    println!(
        "{}: {} particles ({} fluid), {} steps to t = {:.4} s in {:.1} s: {:.2} M particle-steps/s on {} threads -> {}",
        scene.name,
        particles,
        sim.counts().fluid,
        sim.steps(),
        sim.time(),
        wall,
        rate / 1e6,
        sim.threads(),
        out.display()
    );
    Ok(())
}

fn summary_json(scene: &Scene, sim: &Simulation, wall: f64, rate: f64, stopped: Option<&str>) -> Value {
    let c = sim.counts();
    let stats = sim.stats();
    let stages = sim.stage_seconds().into_iter().map(|(s, t)| (s.name().to_string(), Value::Num(t))).collect();
    let p = sim.params();
    Value::Obj(vec![
        ("scene".into(), Value::Str(scene.name.clone())),
        ("status".into(), Value::Str(if stopped.is_some() { "stopped" } else { "completed" }.into())),
        ("message".into(), Value::Str(stopped.unwrap_or("").into())),
        ("particles".into(), Value::Int(c.total() as u64)),
        ("fluid_particles".into(), Value::Int(c.fluid as u64)),
        ("wall_particles".into(), Value::Int(c.wall as u64)),
        ("ghost_particles".into(), Value::Int(c.ghost as u64)),
        ("steps".into(), Value::Int(sim.steps())),
        ("sim_time_s".into(), Value::Num(sim.time())),
        ("dt_s".into(), Value::Num(p.time_step(0.0))),
        ("last_dt_s".into(), Value::Num(sim.dt())),
        ("wall_s".into(), Value::Num(wall)),
        ("particle_steps_per_s".into(), Value::Num(rate)),
        ("threads".into(), Value::Int(sim.threads() as u64)),
        ("max_speed_m_s".into(), Value::Num(stats.max_speed)),
        ("max_mach".into(), Value::Num(stats.max_speed / p.sound_speed)),
        ("min_n_over_n0".into(), Value::Num(stats.min_n_ratio)),
        ("max_n_over_n0".into(), Value::Num(stats.max_n_ratio)),
        ("stage_s".into(), Value::Obj(stages)),
    ])
}
