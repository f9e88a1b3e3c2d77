//! Plugins written outside the engine, with its public API only: how to add a force
//! ([`HorizontalAcceleration`]), a probe ([`FluidEnergy`]) or a kind of body motion
//! ([`Piston`]) to mrmps without touching the core loop. `mrmps` compiles these in
//! ([`ALL`]); a program driving a [`mrmps_engine::Simulation`] passes the ones it wants to
//! `Simulation::with_plugins`.
//!
//! How a plugin is written (see [`HorizontalAcceleration`]):
//! 1. a parameter struct that serde reads from the scene's `params` (unknown fields refused,
//!    units in the names);
//! 2. `describe`: check the parameters, say in one line what the plugin will do;
//! 3. `build`: insert the parameters as a resource and add the system to a stage of
//!    [`MpsStep`], ordered against the engine's systems that touch the same data (the schedule
//!    refuses an ambiguous order).

use bevy_ecs::prelude::*;
use glam::DVec2;
use mrmps_engine::prelude::*;
use serde::Deserialize;

/// The plugins of this crate.
pub static ALL: [&(dyn Plugin + 'static); 3] = [&HorizontalAcceleration, &FluidEnergy, &Piston];

/// A uniform horizontal body force on the fluid: every fluid particle is accelerated by `a`
/// (m/s^2, along +x) on top of gravity, ramped in from 0 over `ramp_s` as a smoothstep (so
/// that the water is not set sloshing). It is what the water in a tank feels in the tank's frame
/// when the tank accelerates at `-a`: at rest, its free surface is a plane of slope `a / g`,
/// rising towards +x (tests/plugins.rs checks that).
///
/// In a scene: `plugins: [(name: "horizontal_acceleration", params: (a_m_s2: 1.962, ramp_s: 0.5))]`.
pub struct HorizontalAcceleration;

/// [`HorizontalAcceleration`]'s parameters.
#[derive(Clone, Copy, Debug, Deserialize, Resource)]
#[serde(deny_unknown_fields)]
pub struct HorizontalAccelerationParams {
    /// Acceleration along +x, m/s^2.
    pub a_m_s2: f64,
    /// Time over which it ramps in from 0, s (default 0: at once).
    #[serde(default)]
    pub ramp_s: f64,
}

impl HorizontalAccelerationParams {
    /// The acceleration at time `t`, m/s^2.
    pub fn at(&self, t: f64) -> f64 {
        if self.ramp_s <= 0.0 || t >= self.ramp_s {
            return self.a_m_s2;
        }
        let x = (t / self.ramp_s).clamp(0.0, 1.0);
        self.a_m_s2 * x * x * (3.0 - 2.0 * x)
    }
}

impl HorizontalAcceleration {
    fn read(&self, value: &ron::Value) -> Result<HorizontalAccelerationParams, String> {
        let p: HorizontalAccelerationParams = params(self.name(), value)?;
        if !p.a_m_s2.is_finite() {
            return Err(format!("a_m_s2 must be a finite number (got {})", p.a_m_s2));
        }
        if !(p.ramp_s.is_finite() && p.ramp_s >= 0.0) {
            return Err(format!("ramp_s must be a time >= 0 s (got {})", p.ramp_s));
        }
        Ok(p)
    }
}

impl Plugin for HorizontalAcceleration {
    fn name(&self) -> &'static str {
        "horizontal_acceleration"
    }

    fn describe(&self, value: &ron::Value) -> Result<String, String> {
        let p = self.read(value)?;
        Ok(format!("fluid accelerated by {} m/s^2 along +x, ramped in over {} s", p.a_m_s2, p.ramp_s))
    }

    fn build(&self, value: &ron::Value, ctx: &mut PluginContext<'_>) -> Result<(), String> {
        ctx.world.insert_resource(self.read(value)?);
        // Before gravity's prediction, which also changes the velocities (and moves the
        // particles with them): the two forces enter the same predicted velocity.
        ctx.step.add_systems(horizontal_acceleration.in_set(MpsStep::Prediction).before(predict_with_gravity));
        Ok(())
    }
}

/// Adds `a(t) dt` along +x to the velocity of every fluid particle.
pub fn horizontal_acceleration(p: Res<HorizontalAccelerationParams>, clock: Res<SimClock>, mut table: ResMut<ParticleTable>) {
    let dv = DVec2::new(p.at(clock.time) * clock.dt, 0.0);
    let t = &mut *table;
    for (u, role) in t.vel.iter_mut().zip(&t.role) {
        if *role == Role::Fluid {
            *u += dv;
        }
    }
}

/// A custom probe: the fluid's kinetic and potential energy and its centre of mass, every
/// `every_s` of simulated time from `t = 0`, kept in the [`FluidEnergySeries`] resource for
/// the program driving the simulation to read (`sim.world().resource::<FluidEnergySeries>()`).
/// Energies are per metre of depth (2D: a particle of spacing `s` has mass `rho0 s^2` per
/// metre), the potential one `m g y` above `y = 0`.
///
/// In a scene: `plugins: [(name: "fluid_energy", params: (every_s: 0.01))]`.
///
/// How a probe is written: a system in the `Output` stage that reads the cell-sorted table
/// (positions and velocities of the step just taken) and writes only its own resource, so that
/// it needs no order against the engine's probes (two readers of the table do not conflict);
/// added to the initial schedule as well, so that `t = 0` is sampled.
pub struct FluidEnergy;

/// [`FluidEnergy`]'s parameters.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidEnergyParams {
    /// Simulated time between two samples, s.
    pub every_s: f64,
}

/// One sample of [`FluidEnergy`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergySample {
    /// Simulated time, s.
    pub t_s: f64,
    /// Kinetic energy of the fluid, J per metre of depth.
    pub kinetic_j_m: f64,
    /// Potential energy of the fluid above `y = 0`, J per metre of depth.
    pub potential_j_m: f64,
    /// Centre of mass of the fluid, m.
    pub centre_m: DVec2,
}

/// The samples of [`FluidEnergy`], oldest first.
#[derive(Resource, Clone, Debug, Default)]
pub struct FluidEnergySeries {
    /// Time between samples, s.
    pub every_s: f64,
    /// Samples taken.
    pub samples: Vec<EnergySample>,
    next_due: f64,
}

impl FluidEnergy {
    fn read(&self, value: &ron::Value) -> Result<FluidEnergyParams, String> {
        let p: FluidEnergyParams = params(self.name(), value)?;
        if !(p.every_s.is_finite() && p.every_s > 0.0) {
            return Err(format!("every_s must be a time > 0 s (got {})", p.every_s));
        }
        Ok(p)
    }
}

impl Plugin for FluidEnergy {
    fn name(&self) -> &'static str {
        "fluid_energy"
    }

    fn describe(&self, value: &ron::Value) -> Result<String, String> {
        let p = self.read(value)?;
        Ok(format!("fluid kinetic and potential energy and centre of mass every {} s", p.every_s))
    }

    fn build(&self, value: &ron::Value, ctx: &mut PluginContext<'_>) -> Result<(), String> {
        let p = self.read(value)?;
        ctx.world.insert_resource(FluidEnergySeries { every_s: p.every_s, ..Default::default() });
        ctx.initial.add_systems(sample_fluid_energy.in_set(MpsStep::Output));
        ctx.step.add_systems(sample_fluid_energy.in_set(MpsStep::Output));
        Ok(())
    }
}

/// Takes a [`FluidEnergy`] sample when one is due.
pub fn sample_fluid_energy(params: Res<MpsParams>, clock: Res<SimClock>, table: Res<ParticleTable>, mut series: ResMut<FluidEnergySeries>) {
    if clock.time + 1e-12 < series.next_due {
        return;
    }
    let (mut kinetic, mut potential, mut mass, mut moment) = (0.0, 0.0, 0.0, DVec2::ZERO);
    for i in 0..table.len() {
        if table.role[i] != Role::Fluid {
            continue;
        }
        let s = params.spacing(table.level[i]);
        let m = params.rho0 * s * s;
        kinetic += 0.5 * m * table.vel[i].length_squared();
        potential -= m * params.gravity.dot(table.pos[i]);
        mass += m;
        moment += m * table.pos[i];
    }
    let centre_m = if mass > 0.0 { moment / mass } else { DVec2::ZERO };
    series.samples.push(EnergySample { t_s: clock.time, kinetic_j_m: kinetic, potential_j_m: potential, centre_m });
    series.next_due = mrmps_engine::probes::next_sample_time(clock.time, series.every_s);
}

/// A new kind of motion: a piston wave maker. The scene's body `body` (whose motion must be
/// `External`) moves along x as `x(t) = (stroke_m / 2) r(t) sin(2 pi t / period_s)`, `r` a
/// smoothstep from 0 to 1 over `ramp_s` (so that the water starts at rest), with the velocity
/// `x'(t)`; the engine's rigid-motion system puts its particles there every step.
///
/// In a scene: a body with `motion: External` and
/// `plugins: [(name: "piston", params: (body: "paddle", stroke_m: 0.02, period_s: 0.8, ramp_s: 0.8))]`.
///
/// How a motion is written: a [`Kinematics`] (displacement and velocity for a time) handed to
/// the body in `build` with [`RigidBodies::set_kinematics`]; no system of its own.
pub struct Piston;

/// [`Piston`]'s parameters and its kinematics.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PistonParams {
    /// The body it moves (its motion `External`).
    pub body: String,
    /// Full stroke, m (the body moves `stroke_m / 2` either side of its rest position).
    pub stroke_m: f64,
    /// Period, s.
    pub period_s: f64,
    /// Time over which the stroke ramps in from 0, s (default 0: at once).
    #[serde(default)]
    pub ramp_s: f64,
}

impl PistonParams {
    /// The amplitude of the paddle's speed once ramped in, `(stroke_m / 2) 2 pi / period_s`, m/s.
    pub fn speed_amplitude(&self) -> f64 {
        0.5 * self.stroke_m * std::f64::consts::TAU / self.period_s
    }

    /// The ramp `r(t)` and its derivative, 1/s.
    fn ramp(&self, t: f64) -> (f64, f64) {
        if self.ramp_s <= 0.0 || t >= self.ramp_s {
            return (1.0, 0.0);
        }
        let x = (t / self.ramp_s).clamp(0.0, 1.0);
        (x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x) / self.ramp_s)
    }
}

impl Kinematics for PistonParams {
    fn displacement(&self, t: f64) -> DVec2 {
        let w = std::f64::consts::TAU / self.period_s;
        DVec2::new(0.5 * self.stroke_m * self.ramp(t).0 * (w * t).sin(), 0.0)
    }

    fn velocity(&self, t: f64) -> DVec2 {
        let w = std::f64::consts::TAU / self.period_s;
        let (r, dr) = self.ramp(t);
        DVec2::new(0.5 * self.stroke_m * (dr * (w * t).sin() + r * w * (w * t).cos()), 0.0)
    }
}

impl Piston {
    fn read(&self, value: &ron::Value) -> Result<PistonParams, String> {
        let p: PistonParams = params(self.name(), value)?;
        for (name, v) in [("stroke_m", p.stroke_m), ("period_s", p.period_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a finite number > 0 (got {v})"));
            }
        }
        if !(p.ramp_s.is_finite() && p.ramp_s >= 0.0) {
            return Err(format!("ramp_s must be a time >= 0 s (got {})", p.ramp_s));
        }
        Ok(p)
    }
}

impl Plugin for Piston {
    fn name(&self) -> &'static str {
        "piston"
    }

    fn describe(&self, value: &ron::Value) -> Result<String, String> {
        let p = self.read(value)?;
        let speed = p.speed_amplitude();
        Ok(format!(
            "body {:?} moved along x with a {} m stroke every {} s (speed amplitude {speed:.3} m/s), ramped in over {} s",
            p.body, p.stroke_m, p.period_s, p.ramp_s
        ))
    }

    fn build(&self, value: &ron::Value, ctx: &mut PluginContext<'_>) -> Result<(), String> {
        let p = self.read(value)?;
        // The weakly compressible method holds for Mach numbers up to about 0.1 (METHOD.md):
        // a paddle faster than that is refused, as the scene's own bodies are.
        let speed = p.speed_amplitude();
        let c = ctx.scene.numerics.sound_speed_m_s;
        if speed > 0.1 * c {
            return Err(format!("the paddle's speed amplitude {speed:.3} m/s is above 0.1 of the sound speed {c} m/s"));
        }
        let name = p.body.clone();
        ctx.world.resource_mut::<RigidBodies>().set_kinematics(&name, std::sync::Arc::new(p))
    }
}
