//! `mrmps check`, `mrmps run` and `mrmps resume`, as library calls.

use crate::interrupt::{self, Interrupt};
use crate::json::{self, Value};
use crate::progress::Progress;
use crate::{Failure, viewer, vtk};
use mrmps_engine::Simulation;
use mrmps_engine::build::{self, RoleCounts};
use mrmps_engine::overrides::Override;
use mrmps_engine::params::MpsParams;
use mrmps_engine::plugin::Plugin;
use mrmps_engine::scene::{Probe, Scene};
use mrmps_engine::sim::ParticleRow;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The scene of `path` with `overrides`, and its text.
fn load(path: &Path, overrides: &[Override]) -> Result<(Scene, String), Failure> {
    Scene::load_with(path, overrides).map_err(|e| Failure::input(e.to_string()))
}

fn counts_line(c: &RoleCounts) -> String {
    format!("particles: {} (fluid {}, wall {}, ghost {})", c.total(), c.fluid, c.wall, c.ghost)
}

/// `mrmps check SCENE [--set PATH=VALUE ...]`: validates the scene with `overrides` and prints
/// what it holds; `plugins` are the plugins the scene may name.
pub fn check(path: &Path, overrides: &[Override], memory: &MemoryGuard, plugins: &[&dyn Plugin]) -> Result<(), Failure> {
    let (scene, _) = load(path, overrides)?;
    check_memory(&scene, memory)?;
    let particles = build::particles(&scene);
    let counts = RoleCounts::of(&particles);
    let p = MpsParams::from_scene(&scene);
    let plugins = mrmps_engine::plugin::describe_all(plugins, &scene).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    println!("{}: scene {:?} is valid", path.display(), scene.name);
    for o in overrides {
        println!("override: {o}");
    }
    // The engine's own terms the scene uses, built as plugins (mrmps_engine::terms).
    let engine = mrmps_engine::terms::engine_plugins(&mrmps_engine::schedule::Features::of(&scene, &p));
    println!("engine plugins: {}", engine.iter().map(|e| e.name()).collect::<Vec<_>>().join(", "));
    for line in plugins {
        println!("plugin {line}");
    }
    println!("{}", counts_line(&counts));
    if p.levels > 1 {
        let per_level: Vec<String> = (0..p.levels)
            .map(|l| {
                let n = particles.iter().filter(|b| b.level.0 as usize == l).count();
                format!("level {l} ({} m): {n}", p.spacing(l as u8))
            })
            .collect();
        println!("resolution levels: {}", per_level.join(", "));
        // The multi-resolution settings, several of which are not the paper's defaults
        // (docs/method-choices.md): said here so that a run's scheme is visible without the file.
        println!(
            "multi-resolution: coarse_split {:?}, fictitious_pressure {:?}, interface_forces {:?}, gradient_correction {:?}, time_stepping {:?}",
            p.coarse_split, p.fictitious_pressure, p.interface_forces, p.gradient_correction, p.time_stepping
        );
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

/// Files and folders of a run in its output folder: `summary.json`, `final_particles.csv`,
/// `particles.pvd`, `vtk/`, `checkpoint.mrmps`, and every `.csv` and `.partial` file.
fn is_run_output(name: &str) -> bool {
    matches!(name, "summary.json" | "final_particles.csv" | "particles.pvd" | "vtk" | "checkpoint.mrmps")
        || name.ends_with(".csv")
        || name.ends_with(".partial")
}

/// Creates the output folder and checks that a file can be written in it. A folder that holds
/// another run's outputs is refused unless `force`, which removes them first, so that two runs'
/// files never mix.
fn prepare_out(out: &Path, force: bool) -> Result<(), Failure> {
    let fail = |e: std::io::Error| Failure::input(format!("cannot write to output folder {}: {e}", out.display()));
    fs::create_dir_all(out).map_err(fail)?;
    let mut old: Vec<PathBuf> = fs::read_dir(out)
        .map_err(fail)?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_str().is_some_and(is_run_output))
        .map(|e| e.path())
        .collect();
    old.sort();
    if !old.is_empty() {
        if !force {
            let names: Vec<String> = old.iter().take(3).filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())).collect();
            return Err(Failure::input(format!(
                "output folder {} holds another run's files ({}{}); choose another folder or pass --force to replace them",
                out.display(),
                names.join(", "),
                if old.len() > 3 { ", ..." } else { "" }
            )));
        }
        for p in &old {
            let r = if p.is_dir() { fs::remove_dir_all(p) } else { fs::remove_file(p) };
            r.map_err(|e| Failure::input(format!("cannot remove {}: {e}", p.display())))?;
        }
    }
    let probe = out.join(".mrmps-write-test");
    File::create(&probe).map_err(fail)?;
    let _ = fs::remove_file(probe);
    Ok(())
}

/// Writes `contents` to `path` through a temporary file and a rename, so that the file is
/// either complete or absent.
pub fn write_atomic(path: &Path, contents: impl AsRef<[u8]>) -> std::io::Result<()> {
    let tmp = partial(path);
    fs::write(&tmp, contents)?;
    fs::rename(tmp, path)
}

/// The temporary name of `path` while it is being written: `path.partial`.
fn partial(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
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
            let f = File::create(partial(&path)).map_err(|e| Failure::input(format!("cannot create {}: {e}", path.display())))?;
            let mut w = BufWriter::new(f);
            writeln!(w, "{}", ch.header()).map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
            files.push(Some((path, w)));
        }
        let names = sim.probes().channels.iter().map(|c| c.probe.name().to_string()).collect();
        Ok(Self { out: out.to_path_buf(), files, names })
    }

    /// Flushes every series and gives it its final name.
    fn close(self) -> Result<(), Failure> {
        for (path, mut w) in self.files.into_iter().flatten() {
            w.flush().map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
            drop(w);
            fs::rename(partial(&path), &path).map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
        }
        Ok(())
    }

    /// Appends the samples and the profiles taken since the last call (the samples are also
    /// returned, for the viewer).
    fn write(&mut self, sim: &mut Simulation) -> Result<Vec<(usize, f64, f64)>, Failure> {
        let mut touched = vec![false; self.files.len()];
        let samples = sim.drain_probe_samples();
        for &(k, t, v) in &samples {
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
        Ok(samples)
    }
}

/// What a run is asked for besides the scene and the folder. `RunOptions::default()`: to the
/// scene's end time on every core, no viewer, no VTK, no checkpoints, no plugins, no progress
/// line.
pub struct RunOptions {
    /// Simulated end time, s (default: the scene's).
    pub until: Option<f64>,
    /// Threads (default: all cores).
    pub threads: Option<usize>,
    /// Rerun logging, if any.
    pub rerun: Option<viewer::Target>,
    /// Steps between Rerun frames (default: the scene's `output.rerun_every_steps`).
    pub rerun_every: Option<u64>,
    /// Field the particles are coloured by in Rerun.
    pub color_by: viewer::ColorBy,
    /// Steps between VTK frames, if any.
    pub vtk_every: Option<u64>,
    /// Replace another run's outputs in the folder.
    pub force: bool,
    /// Simulated seconds between checkpoints (`DIR/checkpoint.mrmps`), if any.
    pub checkpoint_every: Option<f64>,
    /// The memory guard.
    pub memory: MemoryGuard,
    /// The scene overrides of `run --set` (empty for `resume`: a checkpoint's scene already
    /// holds its run's); listed in summary.json.
    pub overrides: Vec<Override>,
    /// The plugins the scene may name (its `plugins` block says which to build); the `mrmps`
    /// program passes those it is compiled with.
    pub plugins: Vec<&'static dyn Plugin>,
    /// Draw a progress line on stderr (when it is a terminal).
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            until: None,
            threads: None,
            rerun: None,
            rerun_every: None,
            color_by: viewer::ColorBy::Pressure,
            vtk_every: None,
            force: false,
            checkpoint_every: None,
            memory: MemoryGuard { allow_large: false, limit_gib: None },
            overrides: Vec::new(),
            plugins: Vec::new(),
            progress: false,
        }
    }
}

/// What a completed run did (the line `mrmps run` prints at the end, through `Display`).
#[derive(Clone, Debug)]
pub struct RunReport {
    /// The scene's name.
    pub scene: String,
    /// Particles, all roles.
    pub particles: usize,
    /// Fluid particles.
    pub fluid: usize,
    /// Steps taken (since the start of the run, a resumed one included).
    pub steps: u64,
    /// Simulated time reached, s.
    pub time_s: f64,
    /// Wall-clock time of the stepping, s.
    pub wall_s: f64,
    /// Particle-steps per second of wall-clock time.
    pub particle_steps_per_s: f64,
    /// Threads.
    pub threads: usize,
    /// The output folder.
    pub out: PathBuf,
}

impl std::fmt::Display for RunReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} particles ({} fluid), {} steps to t = {:.4} s in {:.1} s: {:.2} M particle-steps/s on {} threads -> {}",
            self.scene,
            self.particles,
            self.fluid,
            self.steps,
            self.time_s,
            self.wall_s,
            self.particle_steps_per_s / 1e6,
            self.threads,
            self.out.display()
        )
    }
}

/// The memory guard: a scene whose particles would need more than the limit is refused before
/// it is built, unless `allow_large`.
#[derive(Clone, Copy, Debug)]
pub struct MemoryGuard {
    /// Build the particles even if they may not fit.
    pub allow_large: bool,
    /// The memory the run may use, GiB (default: the machine's available memory).
    pub limit_gib: Option<f64>,
}

/// Memory a run needs per particle, bytes: the components (about 90), the cell-sorted table
/// (about 150) and the pair list (about 12 neighbours of 28 bytes), rounded up.
pub const BYTES_PER_PARTICLE: f64 = 1024.0;

/// Memory the machine has available, bytes (`MemAvailable` of /proc/meminfo; 8 GiB where that
/// cannot be read).
fn available_memory() -> f64 {
    let kib = fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines().find(|l| l.starts_with("MemAvailable:")).and_then(|l| l.split_whitespace().nth(1)).and_then(|v| v.parse::<f64>().ok())
    });
    kib.map_or(8.0 * 1024.0 * 1024.0 * 1024.0, |k| k * 1024.0)
}

/// Refuses a scene whose particles would not fit in the memory the guard allows, unless it
/// allows large scenes.
fn check_memory(scene: &Scene, guard: &MemoryGuard) -> Result<(), Failure> {
    if let Some(l) = guard.limit_gib
        && !(l.is_finite() && l > 0.0)
    {
        return Err(Failure::input(format!("--memory-limit must be a size > 0 GiB (got {l})")));
    }
    let need = scene.estimated_particles() * BYTES_PER_PARTICLE;
    let have = guard.limit_gib.map_or_else(available_memory, |l| l * 1073741824.0);
    if need > have && !guard.allow_large {
        return Err(Failure::input(format!(
            "scene {:?} would build about {:.3e} particles, needing about {:.1} GiB, more than the {:.1} GiB {}; pass --allow-large to try anyway",
            scene.name,
            scene.estimated_particles(),
            need / 1073741824.0,
            have / 1073741824.0,
            if guard.limit_gib.is_some() { "of --memory-limit" } else { "available" }
        )));
    }
    Ok(())
}

/// `mrmps run SCENE --out DIR [options]`: runs the scene file at `path` (with
/// `opt.overrides`) to `opt.until` or its end time, writing every output into `out`.
pub fn run(path: &Path, out: &Path, opt: &RunOptions) -> Result<RunReport, Failure> {
    let (scene, text) = load(path, &opt.overrides)?;
    // The plugins and their parameters are input: checked before anything is written.
    mrmps_engine::plugin::describe_all(&opt.plugins, &scene).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    check_memory(&scene, &opt.memory)?;
    let threads = check_options(opt)?;
    prepare_out(out, opt.force)?;
    let sim = Simulation::with_plugins(&scene, threads, &opt.plugins).map_err(Failure::run)?;
    drive(&scene, &text, sim, out, opt)
}

/// `mrmps resume CHECKPOINT --out DIR [options]`: continues the run the checkpoint was taken
/// from, bit for bit; the outputs in DIR start at the checkpoint's time.
pub fn resume(checkpoint: &Path, out: &Path, opt: &RunOptions) -> Result<RunReport, Failure> {
    let threads = check_options(opt)?;
    let bytes = fs::read(checkpoint).map_err(|e| Failure::input(format!("{}: cannot read checkpoint: {e}", checkpoint.display())))?;
    let (scene, text, sim) =
        Simulation::resume_with_plugins(&bytes, threads, &opt.plugins).map_err(|e| Failure::input(format!("{}: {e}", checkpoint.display())))?;
    prepare_out(out, opt.force)?;
    drive(&scene, &text, sim, out, opt)
}

/// Checks the options; returns the thread count.
fn check_options(opt: &RunOptions) -> Result<usize, Failure> {
    if let Some(until) = opt.until
        && !(until.is_finite() && until > 0.0)
    {
        return Err(Failure::input(format!("--until must be a time > 0 s (got {until})")));
    }
    let threads = opt.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 {
        return Err(Failure::input("--threads must be at least 1"));
    }
    if opt.rerun_every == Some(0) || opt.vtk_every == Some(0) {
        return Err(Failure::input("--rerun-every and --vtk take a number of steps >= 1"));
    }
    if let Some(c) = opt.checkpoint_every
        && !(c.is_finite() && c > 0.0)
    {
        return Err(Failure::input(format!("--checkpoint-every must be a simulated time > 0 s (got {c})")));
    }
    Ok(threads)
}

/// Steps `sim` to the end time, writing every output into `out`. Ctrl-C or SIGTERM stops it
/// at the end of the current step, with the outputs of that step, a checkpoint and the summary
/// (`status: "interrupted"`) written, and exit status 130.
fn drive(scene: &Scene, scene_text: &str, mut sim: Simulation, out: &Path, opt: &RunOptions) -> Result<RunReport, Failure> {
    let interrupt = Interrupt::install().map_err(Failure::run)?;
    let until = opt.until.unwrap_or(scene.end_time_s);
    let scene = scene.clone();
    let checkpoint_path = out.join("checkpoint.mrmps");
    let mut next_checkpoint = opt.checkpoint_every.map(|c| ((sim.time() / c).floor() + 1.0) * c);
    // A saved recording is written under a temporary name and renamed when complete.
    let rrd = match &opt.rerun {
        Some(viewer::Target::Save(p)) => Some(p.clone()),
        _ => None,
    };
    let target = match &opt.rerun {
        Some(viewer::Target::Save(p)) => Some(viewer::Target::Save(partial(p))),
        other => other.clone(),
    };
    let view = match &target {
        Some(t) => {
            Some(viewer::Viewer::open(t, &scene, opt.rerun_every.unwrap_or(scene.output.rerun_every_steps), opt.color_by).map_err(Failure::input)?)
        }
        None => None,
    };
    let mut vtk = match opt.vtk_every {
        Some(_) => Some(
            vtk::VtkWriter::create(
                out,
                viewer::Scales::of(&scene).pressure_pa,
                &(0..=scene.levels.len() as u8).map(|l| sim.params().spacing(l)).collect::<Vec<_>>(),
            )
            .map_err(|e| Failure::input(format!("cannot write {}: {e}", out.join("vtk").display())))?,
        ),
        None => None,
    };
    let n0 = sim.params().n0;
    let vtk_fail = |e: std::io::Error| Failure::run(format!("cannot write VTK output in {}: {e}", out.display()));
    let rr_fail = |e: String| Failure::run(e);
    let mut probes = ProbeFiles::create(out, &sim)?;
    let first = probes.write(&mut sim)?;
    if view.is_some() || vtk.is_some() {
        let rows = sim.particle_rows();
        if let Some(v) = &view {
            v.probes(&sim, &first).map_err(rr_fail)?;
            v.frame(&sim, &rows).map_err(rr_fail)?;
        }
        if let Some(w) = &mut vtk {
            w.frame(sim.steps(), sim.time(), &rows, n0).map_err(vtk_fail)?;
        }
    }
    let ck_fail = |e: std::io::Error| Failure::run(format!("cannot write {}: {e}", checkpoint_path.display()));
    let particles = sim.counts().total();
    let mut progress = Progress::new(particles, until, opt.progress);
    let start = Instant::now();
    let mut stopped = None;
    let mut interrupted = None;
    // The run as the failed step left it, after a stop (its figures go into the summary).
    let mut failed = None;
    // A copy of the state in memory, every SNAPSHOT_STEPS steps: a run that stops is stepped
    // forward from it to its last good step, which is saved as the checkpoint.
    let mut snapshot = sim.checkpoint(scene_text);
    // Stop at the first step that reaches `until` (within round-off).
    while sim.time() < until - 1e-12 {
        // Here every output of the last step has been written.
        if let Some(signal) = interrupt.received() {
            interrupted = Some(signal);
            break;
        }
        if let Err(b) = sim.step() {
            stopped = Some(b.to_string());
            let good = last_good_step(&mut sim, &snapshot, b.step.saturating_sub(1), out, n0, &opt.plugins)?;
            failed = Some(std::mem::replace(&mut sim, good));
            write_atomic(&checkpoint_path, sim.checkpoint(scene_text)).map_err(ck_fail)?;
            break;
        }
        if sim.steps().is_multiple_of(SNAPSHOT_STEPS) {
            snapshot = sim.checkpoint(scene_text);
        }
        let samples = probes.write(&mut sim)?;
        if let Some(v) = &view {
            v.probes(&sim, &samples).map_err(rr_fail)?;
        }
        // One copy of the particles for whichever frame is due.
        let frame_due = view.as_ref().is_some_and(|v| v.due(sim.steps()));
        let vtk_due = vtk.is_some() && opt.vtk_every.is_some_and(|every| sim.steps().is_multiple_of(every));
        if frame_due || vtk_due {
            let rows = sim.particle_rows();
            if let Some(v) = view.as_ref().filter(|_| frame_due) {
                v.frame(&sim, &rows).map_err(rr_fail)?;
            }
            if let Some(w) = vtk.as_mut().filter(|_| vtk_due) {
                w.frame(sim.steps(), sim.time(), &rows, n0).map_err(vtk_fail)?;
            }
        }
        if let (Some(at), Some(every)) = (next_checkpoint, opt.checkpoint_every)
            && sim.time() >= at - 1e-12
        {
            write_atomic(&checkpoint_path, sim.checkpoint(scene_text)).map_err(ck_fail)?;
            next_checkpoint = Some(((sim.time() / every).floor() + 1.0) * every);
        }
        progress.update(sim.time(), sim.steps());
    }
    let wall = start.elapsed().as_secs_f64();
    progress.finish();
    let samples = probes.write(&mut sim)?;
    probes.close()?;
    // The final state (after a stop, the last good step's; the failed one is in
    // failed_step_particles.csv).
    let rows = sim.particle_rows();
    write_atomic(&out.join("final_particles.csv"), particles_csv(&rows, n0))
        .map_err(|e| Failure::run(format!("cannot write final_particles.csv: {e}")))?;
    if let Some(w) = &mut vtk {
        w.frame(sim.steps(), sim.time(), &rows, n0).map_err(vtk_fail)?;
    }
    if (opt.checkpoint_every.is_some() || interrupted.is_some()) && stopped.is_none() {
        // The final state, to continue the run further with a later --until (or, after an
        // interruption, to the end).
        write_atomic(&checkpoint_path, sim.checkpoint(scene_text)).map_err(ck_fail)?;
    }
    if let Some(v) = view {
        v.probes(&sim, &samples).map_err(rr_fail)?;
        if !v.due(sim.steps()) {
            v.frame(&sim, &rows).map_err(rr_fail)?;
        }
        v.finish().map_err(rr_fail)?;
        if let Some(p) = &rrd {
            fs::rename(partial(p), p).map_err(|e| Failure::run(format!("cannot write {}: {e}", p.display())))?;
        }
    }
    let last = failed.as_ref().unwrap_or(&sim);
    let rate = particles as f64 * last.steps() as f64 / wall.max(1e-9);
    let status = match (&stopped, interrupted) {
        (Some(msg), _) => Status::Stopped(msg.clone()),
        (None, Some(signal)) => Status::Interrupted(format!("interrupted by {signal} at step {} (t = {:.6} s)", sim.steps(), sim.time())),
        (None, None) => Status::Completed,
    };
    let summary = summary_json(&scene, last, wall, rate, &status, &opt.overrides);
    write_atomic(&out.join("summary.json"), json::to_string(&summary))
        .map_err(|e| Failure::run(format!("cannot write {}: {e}", out.join("summary.json").display())))?;
    match status {
        Status::Stopped(msg) => {
            return Err(Failure::run(format!("{msg} (outputs and a checkpoint of the last good step, {}, are in {})", sim.steps(), out.display())));
        }
        Status::Interrupted(msg) => {
            return Err(Failure {
                message: format!(
                    "{msg}: the outputs of that step and a checkpoint are in {0}; continue with: mrmps resume {1} --out DIR",
                    out.display(),
                    checkpoint_path.display()
                ),
                code: interrupt::EXIT_STATUS,
            });
        }
        Status::Completed => {}
    }
    Ok(RunReport {
        scene: scene.name.clone(),
        particles,
        fluid: sim.counts().fluid,
        steps: sim.steps(),
        time_s: sim.time(),
        wall_s: wall,
        particle_steps_per_s: rate,
        threads: sim.threads(),
        out: out.to_path_buf(),
    })
}

/// Steps between the in-memory snapshots of [`drive`]: a snapshot is one copy of the state
/// (less than a step costs); rebuilding the last good step replays at most this many steps.
const SNAPSHOT_STEPS: u64 = 200;

/// After a step that failed the health checks: writes that step's particles to
/// `failed_step_particles.csv` (for the diagnosis) and returns the run as it was at `good`,
/// the step before, rebuilt from `snapshot`.
fn last_good_step(failed: &mut Simulation, snapshot: &[u8], good: u64, out: &Path, n0: f64, plugins: &[&dyn Plugin]) -> Result<Simulation, Failure> {
    write_atomic(&out.join("failed_step_particles.csv"), particles_csv(&failed.particle_rows(), n0))
        .map_err(|e| Failure::run(format!("cannot write failed_step_particles.csv: {e}")))?;
    Simulation::replay_with_plugins(snapshot, failed.threads(), good, plugins)
        .map_err(|e| Failure::run(format!("cannot rebuild the last good step {good}: {e}")))
}

/// The particles as CSV: `id,x_m,y_m,u_m_s,v_m_s,p_pa,n_over_n0,free_surface,level,role`, in
/// the world's order (`id` the row's index in it, the same as VTK's `id` and the viewer's).
fn particles_csv(rows: &[ParticleRow], n0: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("id,x_m,y_m,u_m_s,v_m_s,p_pa,n_over_n0,free_surface,level,role\n");
    for (id, r) in rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "{id},{},{},{},{},{},{},{},{},{}",
            r.position.x,
            r.position.y,
            r.velocity.x,
            r.velocity.y,
            r.pressure,
            r.number_density / n0,
            u8::from(r.free_surface),
            r.level,
            r.role.name()
        );
    }
    s
}

/// How a run ended, for the summary.
enum Status {
    Completed,
    /// A health guard stopped it: the guard's message.
    Stopped(String),
    /// A signal stopped it at the end of a step: what happened.
    Interrupted(String),
}

fn summary_json(scene: &Scene, sim: &Simulation, wall: f64, rate: f64, status: &Status, overrides: &[Override]) -> Value {
    let (status, message) = match status {
        Status::Completed => ("completed", ""),
        Status::Stopped(m) => ("stopped", m.as_str()),
        Status::Interrupted(m) => ("interrupted", m.as_str()),
    };
    let c = sim.counts();
    // Over the whole run, not the last step (a resumed run: since its checkpoint).
    let stats = sim.extremes();
    let stages = sim.stage_seconds().into_iter().map(|(s, t)| (s.name().to_string(), Value::Num(t))).collect();
    let p = sim.params();
    Value::Obj(vec![
        ("scene".into(), Value::Str(scene.name.clone())),
        ("overrides".into(), Value::Arr(overrides.iter().map(|o| Value::Str(o.to_string())).collect())),
        ("status".into(), Value::Str(status.into())),
        ("message".into(), Value::Str(message.into())),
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
        ("max_pressure_pa".into(), Value::Num(stats.max_pressure)),
        ("stage_s".into(), Value::Obj(stages)),
    ])
}
