//! Plugins written outside the engine, with its public API only: how to add a force (or a
//! probe, a body motion) to mrmps without touching the core loop. `mrmps` compiles these in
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
pub static ALL: [&(dyn Plugin + 'static); 1] = [&HorizontalAcceleration];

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
