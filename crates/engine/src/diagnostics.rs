//! Stage 9 (`MpsStep::Diagnostics`): the clock, the next time step, the run's health numbers and its guards.

use crate::components::Role;
use crate::neighbours::ParticleTable;
use crate::params::{Domain, MpsParams, SimClock};
use crate::systems::rigid_motion::{RigidBodies, clear_of_boxes};
use bevy_ecs::prelude::*;
use std::fmt;

/// Health numbers of the last step (fluid particles).
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Largest fluid speed, m/s.
    pub max_speed: f64,
    /// Smallest `n*/n0` of a fluid particle.
    pub min_n_ratio: f64,
    /// Largest `n*/n0` of a fluid particle.
    pub max_n_ratio: f64,
    /// Largest fluid pressure, Pa.
    pub max_pressure: f64,
}

/// Extremes of the health numbers over every step this simulation has taken (a resumed run:
/// since its checkpoint), so that a summary reports the run's worst moment, not its last step.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct RunExtremes {
    /// Largest fluid speed of any step, m/s.
    pub max_speed: f64,
    /// Smallest `n*/n0` of a fluid particle in any step.
    pub min_n_ratio: f64,
    /// Largest `n*/n0` of a fluid particle in any step.
    pub max_n_ratio: f64,
    /// Largest fluid pressure of any step, Pa.
    pub max_pressure: f64,
    /// Simulated time at the end of the step of the largest speed, s.
    pub max_speed_at_s: f64,
    /// Simulated time at the end of the step of the largest `n*/n0`, s.
    pub max_n_ratio_at_s: f64,
}

impl Default for RunExtremes {
    /// No step yet: the identities of max and min.
    fn default() -> Self {
        Self { max_speed: 0.0, min_n_ratio: f64::INFINITY, max_n_ratio: 0.0, max_pressure: 0.0, max_speed_at_s: 0.0, max_n_ratio_at_s: 0.0 }
    }
}

impl RunExtremes {
    /// Takes in the numbers of the step that ended at `time` (a NaN is kept, so that a run
    /// that went bad says so).
    pub fn absorb(&mut self, s: &StepStats, time: f64) {
        let exceeds = |b: f64, a: f64| b.is_nan() || b > a;
        if exceeds(s.max_speed, self.max_speed) {
            (self.max_speed, self.max_speed_at_s) = (s.max_speed, time);
        }
        if exceeds(s.max_n_ratio, self.max_n_ratio) {
            (self.max_n_ratio, self.max_n_ratio_at_s) = (s.max_n_ratio, time);
        }
        if exceeds(s.max_pressure, self.max_pressure) {
            self.max_pressure = s.max_pressure;
        }
        if s.min_n_ratio.is_nan() || s.min_n_ratio < self.min_n_ratio {
            self.min_n_ratio = s.min_n_ratio;
        }
    }
}

/// Why a run had to stop.
#[derive(Clone, Debug, PartialEq)]
pub struct Blowup {
    /// Step at which it was detected (1-based: the step that produced the bad state).
    pub step: u64,
    /// Simulated time at the end of that step, s.
    pub time: f64,
    /// Entity index of the offending particle.
    pub particle: u32,
    /// The field that went bad.
    pub field: &'static str,
    /// What happened, with the value.
    pub what: String,
}

impl fmt::Display for Blowup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "run stopped at step {} (t = {:.6} s): particle {} {}: {}", self.step, self.time, self.particle, self.field, self.what)
    }
}

/// The first problem found, if any; the driver stops the run on it.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Health(pub Option<Blowup>);

/// Stage 9: advances the clock, picks the next time step from the largest fluid speed, and
/// stops the run on the first fluid particle in a bad state ([`Health`]), from one walk over
/// the table ([`survey`]).
pub fn advance_clock(
    (params, domain, bodies): (Res<MpsParams>, Res<Domain>, Res<RigidBodies>),
    table: Res<ParticleTable>,
    mut clock: ResMut<SimClock>,
    mut stats: ResMut<StepStats>,
    mut extremes: ResMut<RunExtremes>,
    mut health: ResMut<Health>,
) {
    let time = clock.time + clock.dt;
    let bad;
    (*stats, bad) = survey(&table, &params, &domain, &bodies, time);
    clock.time = time;
    extremes.absorb(&stats, clock.time);
    clock.step += 1;
    if stats.max_speed.is_finite() {
        clock.dt = params.time_step(stats.max_speed);
    }
    if let (None, Some(i)) = (&health.0, bad) {
        health.0 = Some(blowup(&table, &params, &domain, &bodies, &clock, i));
    }
}

/// The slots `0..len` in runs of [`crate::neighbours::PASS_RUN`] (the walk here is a plain
/// loop, a few flops per slot), in parallel.
fn chunks(len: usize) -> impl rayon::iter::IndexedParallelIterator<Item = std::ops::Range<usize>> {
    use crate::neighbours::PASS_RUN;
    use rayon::prelude::*;
    (0..len.div_ceil(PASS_RUN)).into_par_iter().map(move |c| c * PASS_RUN..((c + 1) * PASS_RUN).min(len))
}

/// `n / n0` beyond which a fluid particle counts as crushed (a weakly compressible run stays
/// within a few per cent of 1).
pub const CRUSHED_N_RATIO: f64 = 1.5;

/// The health numbers of the fluid in `table` and the lowest fluid slot at fault, if any, in
/// one walk (at the end of a step that ends at `time`, s). A slot is at fault with a
/// non-finite value, outside the domain or more than one spacing past a wall's inner face
/// (through the wall) or a body's face (inside the body, where it is at `time`), faster than
/// the sound speed, or with `n / n0` above [`CRUSHED_N_RATIO`]. The numbers are extremes and
/// the slot the lowest, exact in any order, so the parallel walk gives the serial loop's
/// results (the same message on any thread count).
pub fn survey(table: &ParticleTable, params: &MpsParams, domain: &Domain, bodies: &RigidBodies, time: f64) -> (StepStats, Option<usize>) {
    use rayon::prelude::*;
    // Largest speed squared, smallest and largest n/n0, largest pressure, lowest slot at fault.
    type Survey = (f64, f64, f64, f64, Option<usize>);
    let inv_n0 = 1.0 / params.n0;
    let c2 = params.sound_speed * params.sound_speed;
    let crushed = CRUSHED_N_RATIO * params.n0;
    let shift = bodies.displacements(time);
    let boxes = bodies.boxes(&shift);
    let none: Survey = (0.0, f64::INFINITY, 0.0, 0.0, None);
    let join = |a: Survey, b: Survey| {
        let bad = match (a.4, b.4) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        };
        (a.0.max(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3), bad)
    };
    // The quick tests of one slot (position, velocity squared, pressure, number density), each
    // without a branch (`&`): in a run that goes well every fluid slot passes them, and its
    // chunk needs no exact test. Near a body (in its bounding box) or below the slope's face by
    // more than the tolerance the exact test decides (without those two, every fluid slot of
    // the landslide took the exact test: 7-9 % of its step).
    let quick = |x: glam::DVec2, u2: f64, p: f64, n: f64| {
        x.is_finite()
            & u2.is_finite()
            & p.is_finite()
            & domain.contains(x)
            & (u2 <= c2)
            & (n <= crushed)
            & clear_of_boxes(&boxes, x)
            & domain.clear_of_walls(x)
    };
    // The exact test of one fluid slot.
    let bad_at = |i: usize| {
        let (x, u) = (table.pos[i], table.vel[i]);
        !(x.is_finite()
            && u.is_finite()
            && table.p[i].is_finite()
            && domain.contains(x)
            && domain.through_wall(x).is_none()
            && bodies.inside(x, &shift, domain.wall_tolerance).is_none()
            && u.length_squared() <= c2
            && table.n[i] <= crushed)
    };
    // Without a slope or a body (the dam break), the domain and the walls' faces are two boxes
    // of the same test: one box, their intersection, and no option or body list to look at per
    // slot (the same verdict for every position, NaN and infinities included). With the walk
    // over zipped columns (no bounds checks): the diagnostics stage of the paper dam break
    // 134-141 -> 79-92 us a step, one thread. The box and `c2` are finite, so their comparisons
    // are false for a NaN or an infinite position or speed, which therefore need no test of
    // their own (the same verdict with four tests fewer a slot).
    let lo = glam::DVec2::new(domain.min.x.max(-domain.wall_tolerance), domain.min.y.max(-domain.wall_tolerance));
    let hi = glam::DVec2::new(domain.max.x.min(domain.inner_width + domain.wall_tolerance), domain.max.y);
    debug_assert!(lo.is_finite() && hi.is_finite() && c2.is_finite());
    let quick_box = |x: glam::DVec2, u2: f64, p: f64, n: f64| {
        (x.x >= lo.x) & (x.x <= hi.x) & (x.y >= lo.y) & (x.y <= hi.y) & (u2 <= c2) & p.is_finite() & (n <= crushed)
    };
    let plain = domain.slope.is_none() && boxes.is_empty();
    let (speed2, n_min, n_max, p_max, bad) = chunks(table.len())
        .map(|slots| {
            let (speed2, n_min, n_max, p_max, suspect) =
                if plain { walk(table, slots.clone(), inv_n0, quick_box) } else { walk(table, slots.clone(), inv_n0, quick) };
            // The exact test only where the quick ones did not pass.
            let passes = |i: usize| quick(table.pos[i], table.vel[i].length_squared(), table.p[i], table.n[i]);
            let bad = if suspect { slots.into_iter().find(|&i| table.role[i] == Role::Fluid && !passes(i) && bad_at(i)) } else { None };
            (speed2, n_min, n_max, p_max, bad)
        })
        .reduce(|| none, join);
    (StepStats { max_speed: speed2.sqrt(), min_n_ratio: n_min, max_n_ratio: n_max, max_pressure: p_max }, bad)
}

/// One run of [`survey`]'s slots: the fluid's largest speed squared, smallest and largest
/// `n / n0`, largest pressure, and whether any fluid slot fails `quick` (a generic, so that
/// each form of the quick test is its own loop).
fn walk(
    table: &ParticleTable,
    slots: std::ops::Range<usize>,
    inv_n0: f64,
    quick: impl Fn(glam::DVec2, f64, f64, f64) -> bool,
) -> (f64, f64, f64, f64, bool) {
    let (mut speed2, mut n_min, mut n_max, mut p_max) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
    let mut suspect = false;
    let t = table;
    let rows = t.role[slots.clone()].iter().zip(&t.pos[slots.clone()]).zip(&t.vel[slots.clone()]).zip(&t.p[slots.clone()]).zip(&t.n[slots]);
    for ((((role, &x), u), &p), &n) in rows {
        // Walls and fluid alternate along the cell order: the slot's role selects, without a
        // branch, whether its values count (a wall's are replaced by values that cannot win,
        // then every comparison is taken: 76-80 -> 50-65 us a walk of the paper dam break at
        // t = 0.1 s, one thread, with the box test below, against `fluid && v > a` in each).
        let fluid = *role == Role::Fluid;
        let (r, u2) = (n * inv_n0, u.length_squared());
        let (u2, r_lo, r_hi, p) = if fluid { (u2, r, r, p) } else { (0.0, f64::INFINITY, 0.0, 0.0) };
        // Plain comparisons: a NaN never wins them, as with `f64::max` and `min` (the exact
        // test reports it).
        (speed2, n_min, n_max, p_max) = (
            if u2 > speed2 { u2 } else { speed2 },
            if r_lo < n_min { r_lo } else { n_min },
            if r_hi > n_max { r_hi } else { n_max },
            if p > p_max { p } else { p_max },
        );
        suspect |= fluid & !quick(x, u2, p, n);
    }
    (speed2, n_min, n_max, p_max, suspect)
}

/// Why slot `i` is at fault ([`survey`]), as the run's stop.
fn blowup(table: &ParticleTable, params: &MpsParams, domain: &Domain, bodies: &RigidBodies, clock: &SimClock, i: usize) -> Blowup {
    let shift = bodies.displacements(clock.time);
    let (x, u) = (table.pos[i], table.vel[i]);
    // A non-finite value spreads down the step (pressure -> velocity -> position): the
    // message names the first field of that chain that went bad, where it started.
    let (field, what) = if !table.p[i].is_finite() {
        ("pressure", format!("is not finite ({})", table.p[i]))
    } else if !u.is_finite() {
        ("velocity", format!("is not finite ({u})"))
    } else if !x.is_finite() {
        ("position", format!("is not finite ({x})"))
    } else if !domain.contains(x) {
        (
            "position",
            format!(
                "({:.4}, {:.4}) m left the domain [{:.4}, {:.4}] x [{:.4}, {:.4}] m",
                x.x, x.y, domain.min.x, domain.max.x, domain.min.y, domain.max.y
            ),
        )
    } else if let Some(wall) = domain.through_wall(x) {
        ("position", format!("({:.4}, {:.4}) m is through the {wall} (more than one spacing past its inner face)", x.x, x.y))
    } else if let Some(body) = bodies.inside(x, &shift, domain.wall_tolerance) {
        ("position", format!("({:.4}, {:.4}) m is inside the body {body:?} (more than one spacing past its faces)", x.x, x.y))
    } else if u.length_squared() > params.sound_speed * params.sound_speed {
        ("velocity", format!("{:.3} m/s exceeds the sound speed {} m/s", u.length(), params.sound_speed))
    } else {
        ("number density", format!("n/n0 = {:.3} is above {CRUSHED_N_RATIO}", table.n[i] / params.n0))
    };
    Blowup { step: clock.step, time: clock.time, particle: table.entity[i].index_u32(), field, what }
}

#[cfg(test)]
mod tests {
    use crate::Simulation;
    use crate::components::{Role, Velocity};
    use crate::scene::{Scene, tests_support::SMALL};

    #[test]
    fn a_non_finite_velocity_stops_the_run_naming_step_particle_and_velocity() {
        // The NaN velocity also makes the position NaN when the step moves the particle: the
        // message names the velocity, where the chain started.
        let scene = Scene::from_ron(SMALL).unwrap();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        sim.step().unwrap();
        let w = sim.world_mut();
        let mut q = w.query::<(bevy_ecs::entity::Entity, &Role, &mut Velocity)>();
        let (e, _, mut v) = q.iter_mut(w).find(|(_, r, _)| **r == Role::Fluid).unwrap();
        v.0.x = f64::NAN;
        let id = e.index_u32();
        let b = sim.step().unwrap_err();
        assert_eq!(b.step, 2);
        assert_eq!(b.particle, id);
        assert_eq!(b.field, "velocity");
        let msg = b.to_string();
        assert!(msg.contains("step 2") && msg.contains("velocity: is not finite"), "{msg}");
        // The position did go bad too.
        let t = sim.world().resource::<crate::neighbours::ParticleTable>();
        assert!(t.entity.iter().zip(&t.pos).any(|(e, x)| e.index_u32() == id && !x.is_finite()));
    }

    #[test]
    fn run_extremes_are_the_extremes_over_every_step_not_the_last() {
        // The water block of SMALL falls and spreads: its largest speed grows and its n/n0
        // varies from step to step. The run's extremes must equal the extremes of the steps'.
        let mut sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 1).unwrap();
        let (mut speed, mut n_min, mut n_max, mut p_max) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
        for _ in 0..60 {
            sim.step().unwrap();
            let s = sim.stats();
            (speed, n_min, n_max, p_max) = (speed.max(s.max_speed), n_min.min(s.min_n_ratio), n_max.max(s.max_n_ratio), p_max.max(s.max_pressure));
        }
        let e = sim.extremes();
        assert_eq!((e.max_speed, e.min_n_ratio, e.max_n_ratio, e.max_pressure), (speed, n_min, n_max, p_max));
        // And they are not simply the last step's.
        let last = sim.stats();
        assert!(e.max_n_ratio > last.max_n_ratio || e.min_n_ratio < last.min_n_ratio || e.max_pressure > last.max_pressure, "{e:?} vs {last:?}");
    }

    #[test]
    fn a_particle_faster_than_sound_stops_the_run_naming_velocity() {
        use bevy_ecs::system::RunSystemOnce;
        let scene = Scene::from_ron(SMALL).unwrap();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        sim.step().unwrap();
        let c = sim.params().sound_speed;
        let w = sim.world_mut();
        let i = {
            let mut t = w.resource_mut::<crate::neighbours::ParticleTable>();
            let i = (0..t.len()).find(|&i| t.role[i] == Role::Fluid).unwrap();
            t.vel[i] = glam::DVec2::new(0.0, -1.01 * c);
            i
        };
        // The diagnostics stage on the table as it is.
        w.run_system_once(super::advance_clock).unwrap();
        let b = w.resource::<super::Health>().0.clone().expect("not stopped");
        assert_eq!(b.field, "velocity");
        assert_eq!(b.particle, w.resource::<crate::neighbours::ParticleTable>().entity[i].index_u32());
        assert!(b.what.contains("exceeds the sound speed"), "{b}");
    }

    /// Runs `text` for one step, puts a fluid particle at `at` and returns the stop of the next
    /// step, after checking that it names that particle's position at step 2.
    fn stop_with_a_fluid_particle_at(text: &str, at: glam::DVec2) -> super::Blowup {
        let scene = Scene::from_ron(text).unwrap();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        sim.step().unwrap();
        let w = sim.world_mut();
        let mut q = w.query::<(bevy_ecs::entity::Entity, &Role, &mut crate::components::Position)>();
        let (e, _, mut x) = q.iter_mut(w).find(|(_, r, _)| **r == Role::Fluid).unwrap();
        x.0 = at;
        let id = e.index_u32();
        let b = sim.step().unwrap_err();
        assert_eq!((b.step, b.particle, b.field), (2, id, "position"));
        b
    }

    #[test]
    fn a_fluid_particle_inside_a_body_stops_the_run_naming_the_body() {
        let text = SMALL.replace(
            "probes: [",
            r#"bodies: [(name: "block", vertices_m: [(0.14, 0.0), (0.18, 0.0), (0.18, 0.04), (0.14, 0.04)], motion: Fixed)], probes: ["#,
        );
        let b = stop_with_a_fluid_particle_at(&text, glam::DVec2::new(0.16, 0.02));
        assert!(b.to_string().contains("inside the body \"block\""), "{b}");
    }

    #[test]
    fn a_fluid_particle_through_a_wall_or_out_of_the_domain_stops_the_run_naming_it() {
        // The tank of SMALL without a slope or a body (the survey's one-box quick test): two
        // spacings (the tolerance is one) past each inner face, and far outside the domain.
        for (at, what) in [
            ((-0.02, 0.05), "through the left wall"),
            ((0.22, 0.05), "through the right wall"),
            ((0.1, -0.02), "through the bottom"),
            ((-1.0, 0.05), "left the domain"),
        ] {
            let b = stop_with_a_fluid_particle_at(SMALL, glam::DVec2::new(at.0, at.1));
            assert!(b.to_string().contains(what), "{what}: {b}");
        }
    }

    #[test]
    fn a_fluid_particle_through_the_slope_stops_the_run_naming_the_slope() {
        // A 45-degree slope from x = 0.145 m (between two diagonal rows of the lattice); the
        // water block ends before its toe. A fluid particle put two spacings below the face
        // (the tolerance is one), inside the slope's solid.
        let text = SMALL
            .replace("tank: (width_m: 0.2, height_m: 0.2)", "tank: (width_m: 0.2, height_m: 0.2, slope: Some((toe_x_m: 0.145, angle_deg: 45.0)))");
        let b = stop_with_a_fluid_particle_at(&text, glam::DVec2::new(0.18, 0.035 - 0.02 * 2f64.sqrt()));
        assert!(b.to_string().contains("through the slope"), "{b}");
    }
}
