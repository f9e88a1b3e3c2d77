//! [`Simulation`]: a world of particles, the step schedule and the thread pool that runs it.

use crate::build::{self, RoleCounts};
use crate::components::{Density, HeldTerms};
use crate::diagnostics::{Blowup, Health, RunExtremes, StepStats};
use crate::neighbours::{CellGrid, PairList, ParticleTable, SortScratch};
use crate::params::{MpsParams, SimClock};
use crate::probes::Probes;
use crate::scene::{Scene, TimeStepping};
use crate::schedule::{Features, MpsStep, build_schedules};
use crate::systems::continuity;
use crate::systems::rigid_motion::RigidBodies;
use crate::timers::StageTimers;
use bevy_ecs::prelude::*;

/// One particle as a program reads it between steps: its state (the components) and what the
/// last step computed for it (the table's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleRow {
    /// Position, m.
    pub position: glam::DVec2,
    /// Velocity, m/s.
    pub velocity: glam::DVec2,
    /// Pressure of the last step, Pa (0 for a particle spawned since).
    pub pressure: f64,
    /// Number density of the last step (0 for a particle spawned since).
    pub number_density: f64,
    /// Free-surface flag of the last step (false for a particle spawned since).
    pub free_surface: bool,
    /// Resolution level.
    pub level: u8,
    /// Role.
    pub role: crate::components::Role,
}

/// A profile taken: `(probe index, requested time s, (x_m, eta_m) points)`.
pub type ProfileSample = (usize, f64, Vec<(f64, f64)>);

/// A running simulation of one scene.
pub struct Simulation {
    world: World,
    step: Schedule,
    pool: rayon::ThreadPool,
    counts: RoleCounts,
}

impl Simulation {
    /// Validates `scene`, builds its particles and evaluates the initial state. `threads` is
    /// the size of the rayon pool that runs the pair loops (0: all cores). A scene that does not
    /// pass [`Scene::validate`] is an error (the message names the field), not a panic.
    pub fn new(scene: &Scene, threads: usize) -> Result<Self, String> {
        Self::with_plugins(scene, threads, &[])
    }

    /// [`Simulation::new`] with the plugins of `registry` that the scene's `plugins` block
    /// names, each built with its parameters after the engine's systems ([`crate::plugin`]).
    /// A scene that names a plugin `registry` does not have is an error listing the known ones.
    pub fn with_plugins(scene: &Scene, threads: usize, registry: &[&dyn crate::plugin::Plugin]) -> Result<Self, String> {
        scene.validate().map_err(|e| format!("invalid scene: {e}"))?;
        let plugins = scene
            .plugins
            .iter()
            .enumerate()
            .map(|(k, used)| crate::plugin::find(registry, used).map(|p| (p, &used.params)).map_err(|e| format!("plugins[{k}]: {e}")))
            .collect::<Result<Vec<_>, String>>()?;
        let particles = build::fixed_particles(scene);
        let bodies = build::body_particles(scene);
        // Counted from what is spawned, without building the particles a second time.
        let counts = RoleCounts::of_roles(particles.iter().map(|p| p.role).chain(bodies.iter().map(|(p, _)| p.role)));
        let params = MpsParams::from_scene(scene);
        let domain = build::domain(scene);
        let mut world = World::new();
        if let crate::scene::DensityModel::Continuity { .. } = params.density {
            // Spawned with their starting density (hydrostatic), so that every query walks the
            // particles in the same order as without it.
            let rho = |p: &crate::components::ParticleBundle| Density(continuity::initial_density(scene, &params, p.position.0));
            world.spawn_batch(particles.into_iter().map(|p| (rho(&p), p)).collect::<Vec<_>>());
            world.spawn_batch(bodies.into_iter().map(|(p, b)| (rho(&p), p, b)).collect::<Vec<_>>());
        } else if params.time_stepping == TimeStepping::PerLevel {
            // Spawned with the held terms, so that every query walks the particles in the same
            // order as without them.
            world.spawn_batch(particles.into_iter().map(|p| (p, HeldTerms::default())));
            world.spawn_batch(bodies.into_iter().map(|(p, b)| (p, b, HeldTerms::default())));
        } else {
            world.spawn_batch(particles);
            world.spawn_batch(bodies);
        }
        world.insert_resource(RigidBodies::of(scene));
        world.insert_resource(params);
        world.insert_resource(domain);
        world.insert_resource(CellGrid::for_domain(&domain, &params.kernel_radii()));
        world.insert_resource(SimClock { time: 0.0, dt: params.time_step(0.0), step: 0 });
        world.insert_resource(Probes::new(&scene.probes, scene.output.every_s));
        world.init_resource::<ParticleTable>();
        world.init_resource::<PairList>();
        world.init_resource::<SortScratch>();
        world.init_resource::<StepStats>();
        world.init_resource::<RunExtremes>();
        world.init_resource::<Health>();
        world.init_resource::<StageTimers>();
        world.init_resource::<crate::timers::EcsCopyTimes>();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| format!("cannot start {threads} threads: {e}"))?;
        let features = Features::of(scene, &params);
        let (mut init, mut step) = build_schedules(&mut world, scene, features, &plugins)?;
        let unmoved = world.resource::<RigidBodies>().unmoved_external();
        if !unmoved.is_empty() {
            return Err(format!("body {:?} has motion External but none of the scene's plugins moves it", unmoved[0]));
        }
        // Built now, so that a schedule with ambiguous system order is an error here.
        init.initialize(&mut world).map_err(|e| format!("the initial schedule: {}", e.to_string(init.graph(), &world)))?;
        step.initialize(&mut world).map_err(|e| format!("the step schedule: {}", e.to_string(step.graph(), &world)))?;
        pool.install(|| with_workers_awake(|| init.run(&mut world)));
        Ok(Self { world, step, pool, counts })
    }

    /// Advances one time step. On a blow-up the state is left as the bad step made it.
    pub fn step(&mut self) -> Result<(), Blowup> {
        let (world, schedule) = (&mut self.world, &mut self.step);
        self.pool.install(|| with_workers_awake(|| schedule.run(world)));
        match &self.world.resource::<Health>().0 {
            Some(b) => Err(b.clone()),
            None => Ok(()),
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world.resource::<SimClock>().time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.world.resource::<SimClock>().step
    }

    /// Time step of the next step, s.
    pub fn dt(&self) -> f64 {
        self.world.resource::<SimClock>().dt
    }

    /// Particle counts by role.
    pub fn counts(&self) -> RoleCounts {
        self.counts
    }

    /// Threads of the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Seconds spent in each stage so far, with the stage.
    pub fn stage_seconds(&self) -> Vec<(MpsStep, f64)> {
        let t = self.world.resource::<StageTimers>();
        MpsStep::ALL.iter().copied().zip(t.seconds.iter().copied()).collect()
    }

    /// Seconds spent copying between the components and the cell-sorted table so far, in and
    /// out (parts of the neighbour-search and correction stages: the cost of keeping the
    /// particles as entities).
    pub fn ecs_copy_seconds(&self) -> (f64, f64) {
        let t = self.world.resource::<crate::timers::EcsCopyTimes>();
        (t.copy_in_s, t.copy_out_s)
    }

    /// Health numbers of the last step.
    pub fn stats(&self) -> StepStats {
        *self.world.resource::<StepStats>()
    }

    /// Extremes of the health numbers over the steps taken (since the start, or since the
    /// checkpoint a resumed run started from).
    pub fn extremes(&self) -> RunExtremes {
        *self.world.resource::<RunExtremes>()
    }

    /// The method's parameters.
    pub fn params(&self) -> MpsParams {
        *self.world.resource::<MpsParams>()
    }

    /// Takes the probe samples taken since the last call: `(probe index, t_s, value)`.
    pub fn drain_probe_samples(&mut self) -> Vec<(usize, f64, f64)> {
        let mut probes = self.world.resource_mut::<Probes>();
        let mut out = Vec::new();
        for (k, ch) in probes.channels.iter_mut().enumerate() {
            out.extend(ch.pending.drain(..).map(|(t, v)| (k, t, v)));
        }
        out
    }

    /// Takes the free-surface profiles taken since the last call: `(probe index, requested
    /// time, (x_m, eta_m) points)`.
    pub fn drain_profiles(&mut self) -> Vec<ProfileSample> {
        let mut probes = self.world.resource_mut::<Probes>();
        let mut out = Vec::new();
        for (k, ch) in probes.channels.iter_mut().enumerate() {
            out.extend(ch.profiles.drain(..).map(|(t, v)| (k, t, v)));
        }
        out
    }

    /// The probes and their CSV headers.
    pub fn probes(&self) -> &Probes {
        self.world.resource::<Probes>()
    }

    /// Every particle's state and the last step's number density, pressure and free-surface
    /// flag, in the world's (fixed) iteration order.
    pub fn particle_rows(&mut self) -> Vec<ParticleRow> {
        use crate::components::{Level, Position, Role, Velocity};
        let mut q = self.world.query::<(Entity, &Position, &Velocity, &Level, &Role)>();
        let (entities, mut rows): (Vec<Entity>, Vec<ParticleRow>) = q
            .iter(&self.world)
            .map(|(e, x, u, l, r)| {
                let row = ParticleRow { position: x.0, velocity: u.0, pressure: 0.0, number_density: 0.0, free_surface: false, level: l.0, role: *r };
                (e, row)
            })
            .unzip();
        let results = self.world.resource::<ParticleTable>().results_in_query_order(&entities);
        for (row, (n, p, fs)) in rows.iter_mut().zip(results) {
            (row.number_density, row.pressure, row.free_surface) = (n, p, fs);
        }
        rows
    }

    /// The world, to read particles and resources.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, to change it between steps.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The step schedule, to add a system to a [`MpsStep`] stage.
    pub fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.step
    }
}

/// Runs `work` on the current rayon worker while the pool's other worker polls for the jobs
/// that `work`'s parallel loops hand out, instead of going to sleep between them. A step runs
/// some thirty parallel loops, many of a few microseconds, with serial code between them; a
/// sleeping worker is woken for each (a futex and, on a virtual machine, the idle core's wake),
/// which measured 20-40 us a loop here, more than many loops' own work (docs/method-choices.md,
/// "Second round"). Polling costs the second core for the step's serial parts, which it would
/// not use anyway. With one thread `work` just runs; with more than two, one worker polls and
/// the others sleep as before. Bitwise neutral: which core runs a job does not change what it
/// computes (tests/determinism.rs).
///
/// No deadlock: the poller is `join`'s second job, the oldest in this worker's deque, so a
/// thief takes it before any job of `work`'s loops, and this worker pops it back only once
/// `work` has returned (the poll then ends at once).
fn with_workers_awake<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    use std::sync::atomic::{AtomicBool, Ordering};
    if rayon::current_num_threads() < 2 {
        return work();
    }
    /// Ends the polling however `work` ends (a panic included: no worker left polling).
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    let done = AtomicBool::new(false);
    let (out, ()) = rayon::join(
        || {
            let _done = Done(&done);
            work()
        },
        || {
            while !done.load(Ordering::Acquire) {
                if rayon::yield_now() == Some(rayon::Yield::Idle) {
                    // Lets any other runnable thread (another simulation, a test) have the
                    // core; returns at once when there is none.
                    std::thread::yield_now();
                }
            }
        },
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_scene_is_an_error_not_a_panic() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/still_water.ron")).unwrap();
        let mut scene = Scene::from_ron(&text).unwrap();
        assert!(Simulation::new(&scene, 1).is_ok());
        for bad in [-1.0, 0.0, f64::NAN] {
            scene.numerics.spacing_m = bad;
            let e = Simulation::new(&scene, 1).err().expect("an invalid scene was accepted");
            assert!(e.contains("numerics.spacing_m"), "{e}");
        }
    }

    #[test]
    fn the_polling_worker_runs_the_loops_and_stops_however_the_work_ends() {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        // Loops inside give what they give without the poller, many times over.
        for _ in 0..200 {
            let sum: u64 = pool.install(|| with_workers_awake(|| (0..10_000u64).into_par_iter().map(|k| k * k).sum()));
            assert_eq!(sum, (0..10_000u64).map(|k| k * k).sum());
        }
        // A panic in the work reaches the caller (the poll does not spin on), and the pool
        // still runs work after it.
        let caught = pool.install(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| with_workers_awake(|| panic!("in the step")))));
        assert!(caught.is_err());
        assert_eq!(pool.install(|| with_workers_awake(|| (0..100u32).into_par_iter().sum::<u32>())), 4950);
    }
}
