//! Plugins: systems a scene adds to the step without touching the engine, in the spirit of
//! bevy's plugins. A plugin has a name, reads its parameters from the scene's `plugins` block,
//! and adds its systems to the stages of [`crate::schedule::MpsStep`] and its resources to the
//! world. A scene names the plugins it uses:
//!
//! ```ron
//! plugins: [(name: "horizontal_acceleration", params: (a_m_s2: 1.962, ramp_s: 0.5))],
//! ```
//!
//! and a program passes the plugins it knows to [`crate::Simulation::with_plugins`] (and to
//! [`crate::Simulation::resume_with_plugins`], so that a resumed run has them too: a checkpoint
//! holds the scene, whose block names them). A scene that names a plugin the program does not
//! have is an error listing the known ones. The schedule is built with ambiguity detection at
//! error level, so a plugin system that touches what another system touches must say which
//! runs first (`.before(...)` / `.after(...)`).
//!
//! `crates/example-plugins` holds an example written with the public API only.

use crate::scene::{PluginUse, Scene};
use bevy_ecs::prelude::*;
use serde::de::DeserializeOwned;

/// What a plugin gets to add itself to a simulation.
pub struct PluginContext<'a> {
    /// The world: insert resources here.
    pub world: &'a mut World,
    /// The step schedule: add systems to its [`crate::schedule::MpsStep`] stages.
    pub step: &'a mut Schedule,
    /// The schedule that evaluates the initial state before the first step (the same stages,
    /// without the motion): add a system here too if it must see `t = 0`.
    pub initial: &'a mut Schedule,
    /// What the scene needs scheduled (its levels, optional terms, moving bodies): a plugin may
    /// choose its systems by it.
    pub features: crate::schedule::Features,
    /// The scene being built.
    pub scene: &'a Scene,
}

/// A set of systems and resources a scene can name.
pub trait Plugin: Sync {
    /// The name scenes use in their `plugins` block.
    fn name(&self) -> &'static str;
    /// Checks the parameters; returns a one-line description of what the plugin will do with
    /// them (units included), for `mrmps check`.
    fn describe(&self, params: &ron::Value) -> Result<String, String>;
    /// Adds the plugin's systems and resources.
    fn build(&self, params: &ron::Value, ctx: &mut PluginContext<'_>) -> Result<(), String>;
}

/// The parameters of a plugin as its own type (a struct read from the RON of the block).
pub fn params<T: DeserializeOwned>(plugin: &str, value: &ron::Value) -> Result<T, String> {
    value.clone().into_rust::<T>().map_err(|e| format!("plugin {plugin:?}: params: {e}"))
}

/// The plugin of `registry` that scene entry `used` names, or an error listing the known ones.
pub fn find<'a>(registry: &[&'a dyn Plugin], used: &PluginUse) -> Result<&'a dyn Plugin, String> {
    registry.iter().copied().find(|p| p.name() == used.name).ok_or_else(|| {
        let known: Vec<&str> = registry.iter().map(|p| p.name()).collect();
        format!("unknown plugin {:?} (known: {})", used.name, if known.is_empty() { "none".to_string() } else { known.join(", ") })
    })
}

/// One line per plugin the scene uses: its name and description; errors name the entry.
pub fn describe_all(registry: &[&dyn Plugin], scene: &Scene) -> Result<Vec<String>, String> {
    scene
        .plugins
        .iter()
        .enumerate()
        .map(|(k, used)| {
            let p = find(registry, used).map_err(|e| format!("plugins[{k}]: {e}"))?;
            p.describe(&used.params).map(|d| format!("{}: {d}", p.name())).map_err(|e| format!("plugins[{k}]: {e}"))
        })
        .collect()
}
