//! Scene files: what a user writes by hand, in RON, in SI units.
//!
//! The format is documented in `docs/scene-format.md`; every field is named and unknown fields
//! are rejected. [`Scene::from_ron`] parses, [`Scene::validate`] checks ranges and geometry, and
//! both return a [`SceneError`] whose `Display` is one line naming the file position or field.

use serde::Deserialize;
use std::fmt;
use std::path::Path;

/// A whole scene.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name used in reports.
    pub name: String,
    /// Numerical parameters of the method.
    pub numerics: Numerics,
    /// Simulated end time, s (the CLI's `--until` overrides it).
    pub end_time_s: f64,
    /// The tank: an open-topped box of fixed walls.
    pub tank: Tank,
    /// Coarser resolution levels (multi-resolution, paper sec. 3): entry `k` is level `k + 1`.
    /// Empty (the default): one level, spacing `l0`, and the single-resolution code path.
    #[serde(default)]
    pub levels: Vec<LevelSpec>,
    /// Rectangular blocks of fluid, initially at rest on the lattice of their level.
    pub fluid: Vec<FluidBlock>,
    /// Output cadence.
    #[serde(default)]
    pub output: Output,
    /// Probes sampled at the output cadence.
    #[serde(default)]
    pub probes: Vec<Probe>,
    /// Rigid bodies of wall and ghost particles with a prescribed motion (default none: no
    /// rigid-motion system is scheduled).
    #[serde(default)]
    pub bodies: Vec<Body>,
    /// Plugins the scene uses, each with its parameters ([`crate::plugin`]; default none).
    #[serde(default)]
    pub plugins: Vec<PluginUse>,
}

/// A plugin a scene uses: `(name: "horizontal_acceleration", params: (a_m_s2: 1.0))`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PluginUse {
    /// The plugin's name ([`crate::plugin::Plugin::name`]).
    pub name: String,
    /// Its parameters, RON read by the plugin (default `()`).
    #[serde(default = "no_params")]
    pub params: ron::Value,
}

fn no_params() -> ron::Value {
    ron::Value::Unit
}

/// The largest Courant number a scene may ask for (`dt = Cr l0 / c`). Measured 2026-12-14 on
/// the shipped scenes: the dam break (to 0.3 s) and the still water (2 s) complete at 0.6 and
/// 0.7; at 0.8 the dam break stops at 0.27 s (a particle faster than sound), at 0.9 both stop
/// (0.22 s and 0.59 s), at 1.0 within 0.004 s and 0.07 s. `cargo xtask stress` runs the dam
/// break at this limit.
pub const MAX_COURANT: f64 = 0.7;

/// Numerical parameters (paper sec. 2 and METHOD.md sec. 1).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Initial particle spacing `l0`, m.
    pub spacing_m: f64,
    /// Kernel radius over spacing, `re / l0` (> 1; the paper uses 2).
    pub kernel_ratio: f64,
    /// Free-surface parameter `beta` of Eq. 8, in (0, 1] (the paper uses 0.99).
    pub free_surface_beta: f64,
    /// Courant number `Cr` of the time step, in (0, 1] (the paper uses 0.5).
    pub courant: f64,
    /// Numerical sound speed `c`, m/s: at least ten times the largest fluid speed.
    pub sound_speed_m_s: f64,
    /// Gravity, m/s^2, as (x, y).
    pub gravity_m_s2: (f64, f64),
    /// Reference density `rho0`, kg/m^3.
    pub density_kg_m3: f64,
    /// Kinematic viscosity `nu`, m^2/s. 0 (the default) schedules no viscosity term.
    #[serde(default)]
    pub kinematic_viscosity_m2_s: f64,
    /// What the equation of state does with `n* < n0` (default `Clamp`).
    #[serde(default)]
    pub negative_pressure: NegativePressure,
    /// Form of the pressure gradient (default `Symmetric`; see docs/method-choices.md).
    #[serde(default)]
    pub pressure_gradient: PressureGradientForm,
    /// Time over which gravity is turned on smoothly from 0, s (default 0: at once). For a
    /// tank starting at rest: the lattice starts without the compression that the equation of
    /// state needs to carry the weight, and a sudden load sets it ringing.
    #[serde(default)]
    pub gravity_ramp_s: f64,
    /// Inelastic particle collisions (default none: no collision system is scheduled).
    #[serde(default)]
    pub collision: Option<Collision>,
    /// Pressure of fictitious particles in multi-resolution scenes (default `Host`).
    #[serde(default)]
    pub fictitious_pressure: FictitiousPressure,
    /// Pair forces between scales in multi-resolution scenes (default `Balanced`).
    #[serde(default)]
    pub interface_forces: InterfaceForces,
    /// When coarse particles are split in multi-resolution scenes (default `Blended`).
    #[serde(default)]
    pub coarse_split: CoarseSplit,
    /// Correction of the coarse levels' pressure gradient in multi-resolution scenes (default
    /// `Coarse`).
    #[serde(default)]
    pub gradient_correction: GradientCorrection,
    /// How the levels of a multi-resolution scene share the time step (default `Global`).
    #[serde(default)]
    pub time_stepping: TimeStepping,
}

/// How the resolution levels advance in time (multi-resolution scenes; docs/method-choices.md,
/// "Per-level time steps"). Not in the paper, whose step comes from the smallest spacing for
/// every particle (sec. 3).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum TimeStepping {
    /// Every particle evaluates its number density and pressure gradient every step (the paper).
    #[default]
    Global,
    /// A particle of a level whose spacing is `r` times the finest evaluates them every `r`-th
    /// step and holds its pressure gradient in between (gravity and the move still act every
    /// step), the acoustic and Courant limits scaling with the spacing. A coarse particle that
    /// is split or blended, or has a neighbour that is, evaluates every step (the limiter), so
    /// that every pair between levels, and every pair that the balancing of the interface
    /// forces touches, is evaluated on both sides at the same step.
    PerLevel,
}

/// Whether the pressure gradient of coarse particles is corrected for the arrangement of their
/// neighbours (multi-resolution scenes; docs/method-choices.md, "Gradient correction on the
/// coarse levels").
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum GradientCorrection {
    /// The paper's gradient on every level.
    Off,
    /// Fluid particles of the coarser levels, away from the free surface, multiply their side
    /// of every pair term by the inverse of their gradient's gain matrix
    /// `B_i = (d/n0) sum r (x) r w / r^2` (over the fictitious pairs, Eq. 16's self pairs
    /// included), so that the gradient stays exact for a linear field when their lattice
    /// shears; the finest level is left as it is. The default: without it the coarse rows of
    /// still water slide towards a staggered arrangement on which the gradient's vertical gain
    /// is 0.94, and the coarse layer carries its weight with a pressure 4 % too high.
    #[default]
    Coarse,
}

/// The pressure a fictitious particle carries (multi-resolution scenes).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum FictitiousPressure {
    /// Its host's pressure (the paper, sec. 3.3).
    #[default]
    Host,
    /// Its host's pressure plus the hydrostatic difference across the host,
    /// `P_host + rho0 g . o` for a fictitious particle at offset `o` from its host.
    Hydrostatic,
}

/// When a particle of a coarser level is split into fictitious particles (scenario 4).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum CoarseSplit {
    /// When a finer particle is within its kernel (the paper's scenarios: a large particle with
    /// a small neighbour is split, one without is not), switching at once.
    WithFinerNeighbours,
    /// Always, to the finest level: no particle ever switches between the two routes, whose
    /// number densities differ on a disordered arrangement (docs/method-choices.md).
    Always,
    /// As `WithFinerNeighbours`, with the two routes blended smoothly (smoothstep) over one
    /// coarse spacing beyond the split radius, so that n and the forces change continuously
    /// as a finer particle approaches. The default: switching at once stopped the
    /// multi-resolution dam break at 0.09 s.
    #[default]
    Blended,
}

/// How the pressure-gradient pair forces between particles of different scales are taken.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum InterfaceForces {
    /// Equal and opposite (mass-weighted) where the two particles of a pair evaluate it at
    /// different scales (`multi_resolution::symmetrize_pair_forces`).
    #[default]
    Balanced,
    /// Each particle's own pair terms, as the paper's Eqs. 9-16 give them.
    Paper,
}

/// The pair term of the pressure gradient.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum PressureGradientForm {
    /// `(P_i + P_j)`: antisymmetric between a pair, so momentum is conserved; only
    /// repulsive with clamped pressures. Stable at rest (see docs/method-choices.md).
    #[default]
    Symmetric,
    /// `(P_j - Phat_i)` with `Phat_i` the smallest pressure around `i`: the paper's Eq. 4,
    /// exact for linear fields on a lattice, but unstable at rest in weakly compressible form.
    MinimumPressure,
}

/// Inelastic collision of approaching particles (Koshizuka et al. 1998): a fluid particle
/// closer than `distance_ratio * l0` to a neighbour and moving towards it loses its normal
/// relative velocity, which comes back reduced by the `restitution` coefficient.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Collision {
    /// Collision distance over spacing, in (0, 1] (MPS codes use 0.5).
    pub distance_ratio: f64,
    /// Coefficient of restitution, in [0, 1] (MPS codes use 0.2).
    pub restitution: f64,
}

/// Treatment of the negative pressures that Eq. 7 gives where `n* < n0`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum NegativePressure {
    /// `P = max(P, 0)`: no tension, the usual WC-MPS choice against tensile instability.
    #[default]
    Clamp,
    /// Keep the negative value of Eq. 7.
    Keep,
}

/// An open-topped rectangular tank. The origin is the inner bottom-left corner; the inner faces
/// of the walls are at `x = 0`, `x = width_m` and `y = 0`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    /// Inner width, m (a whole number of spacings).
    pub width_m: f64,
    /// Height of the side walls above the bottom, m (a whole number of spacings).
    pub height_m: f64,
    /// Layers of wall particles (pressure-carrying), default 1.
    #[serde(default = "one")]
    pub wall_layers: u32,
    /// Layers of ghost particles outside the wall layer, default 2.
    #[serde(default = "two")]
    pub ghost_layers: u32,
    /// Room above the walls that particles may fly through before the run is stopped as having
    /// left the domain, m. Default: the wall height.
    #[serde(default)]
    pub headroom_m: Option<f64>,
    /// A plane slope rising from the bottom to the right (default none). Fluid blocks are
    /// clipped by it; its wall and ghost layers are cut from the same lattice as the rest of
    /// the tank (see `build`).
    #[serde(default)]
    pub slope: Option<Slope>,
    /// Parts of the wall and ghost layers built at a coarser level (default none: every wall
    /// on the finest level, the paper's layout). Where coarse fluid lies along a wall, a wall
    /// of its own size needs no split (docs/method-choices.md, "Walls at the coarse level").
    #[serde(default)]
    pub coarse_walls: Vec<WallRegion>,
}

/// A box of the tank's wall and ghost layers built at `level`: the tank's layers are cut
/// from that level's lattice (spacing `s`, cell corners on whole multiples of `s` from the
/// tank's inner bottom-left corner; `wall_layers` wall and `ghost_layers` ghost layers of
/// `s`), keeping the points inside the box; the finest lattice's wall and ghost points inside
/// it are left out. The box's corners lie on whole multiples of `s` so that the two lattices'
/// cells tile the wall without gaps or overlaps.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallRegion {
    /// Lower-left corner, m (usually outside the tank, beyond the wall layers).
    pub min_m: (f64, f64),
    /// Upper-right corner, m.
    pub max_m: (f64, f64),
    /// Resolution level of the walls in the box (1 or more; `k` refers to `levels[k - 1]`).
    pub level: u8,
}

impl WallRegion {
    /// Whether `(x, y)` lies inside the box (lattice points never lie on its edges).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x > self.min_m.0 && x < self.max_m.0 && y > self.min_m.1 && y < self.max_m.1
    }
}

/// A plane slope: its face rises from `(toe_x_m, 0)` at `angle_deg` to the right, and the
/// solid lies below it. The face must not pass through a lattice point (for 45 degrees: the
/// toe at a whole number of spacings plus one half), so that every lattice point is clearly
/// fluid or solid.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Slope {
    /// Where the face meets the bottom, m from the inner face of the left wall.
    pub toe_x_m: f64,
    /// Angle of the face above the horizontal, degrees, in [5, 85].
    pub angle_deg: f64,
}

impl Slope {
    /// Signed distance of `(x, y)` below the face, m (positive in the solid).
    pub fn depth_below(&self, x: f64, y: f64) -> f64 {
        self.depth_below_with(self.sin_cos(), x, y)
    }

    /// `(sin, cos)` of the face's angle, for [`Slope::depth_below_with`] in loops.
    pub fn sin_cos(&self) -> (f64, f64) {
        self.angle_deg.to_radians().sin_cos()
    }

    /// [`Slope::depth_below`] with the angle's `(sin, cos)` computed once by the caller.
    #[inline]
    pub fn depth_below_with(&self, (s, c): (f64, f64), x: f64, y: f64) -> f64 {
        (x - self.toe_x_m) * s - y * c
    }
}

/// A rigid body: a convex polygon of wall and ghost particles cut from the lattice (layer `k`
/// holds the lattice points `k` to `k + 1` spacings inside its edges), moving as a whole.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Name used in reports.
    pub name: String,
    /// Corners of a convex polygon, m, in order around it (either sense). No lattice point
    /// may lie on an edge.
    pub vertices_m: Vec<(f64, f64)>,
    /// Its motion.
    pub motion: Motion,
}

/// Prescribed motion of a rigid body. A new kind of motion (a piston, a wave maker) is a new
/// variant here and in `systems::rigid_motion::Kinematics`; nothing else changes.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub enum Motion {
    /// Does not move (an obstacle).
    Fixed,
    /// The landslide law of the paper's Eq. 17 (after Grilli & Watts 1999).
    Landslide(LandslideMotion),
}

/// Paper Eq. 17: vertical speed `V(t) = c1 tanh(c2 t)` up to `accel_time_s`, then
/// `terminal_m_s`, along `direction` (scaled so that its vertical part is `V`), until the body
/// has dropped `stop_drop_m`; then at rest. The paper prints `c2 = 0.0175 1/s`, which cannot
/// give its 0.6 m/s at 0.4 s; `c2 = atanh(0.6 / 0.86) / 0.4 = 2.157 1/s` (continuous speed at
/// 0.4 s) is a reconstruction (docs/method-choices.md).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LandslideMotion {
    /// `c1`, m/s.
    pub c1_m_s: f64,
    /// `c2`, 1/s.
    pub c2_per_s: f64,
    /// Length of the acceleration phase, s.
    pub accel_time_s: f64,
    /// Vertical speed after it, m/s.
    pub terminal_m_s: f64,
    /// Direction of travel, (x, y), pointing down (y < 0); its length does not matter.
    pub direction: (f64, f64),
    /// Vertical drop at which the body stops, m.
    pub stop_drop_m: f64,
}

fn one() -> u32 {
    1
}
fn two() -> u32 {
    2
}

/// A coarser resolution level.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct LevelSpec {
    /// Spacing of the level over `l0`: an integer >= 2, a multiple of every finer level's.
    pub spacing_ratio: u32,
}

/// A rectangle of fluid, filled with particles on the lattice of its level whose cells lie in
/// it. Corners must lie on the finest lattice (whole numbers of `l0` from the origin) and the
/// sides must be whole numbers of the level's spacing, so that a coarse block's fictitious
/// particles fall on the fine lattice and fine and coarse particles on either side of a shared
/// edge start `(alpha + 1)/2 l0` apart.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// Lower-left corner, m.
    pub min_m: (f64, f64),
    /// Upper-right corner, m.
    pub max_m: (f64, f64),
    /// Resolution level (default 0, the finest; `k` refers to `levels[k - 1]`).
    #[serde(default)]
    pub level: u8,
}

/// When probes are sampled.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Probe sampling interval in simulated time, s (default 0.005).
    #[serde(default = "default_every")]
    pub every_s: f64,
    /// Steps between two frames logged to a Rerun viewer (`mrmps run --rerun`; default 50).
    #[serde(default = "default_rerun_every")]
    pub rerun_every_steps: u64,
}

fn default_every() -> f64 {
    0.005
}

fn default_rerun_every() -> u64 {
    50
}

impl Default for Output {
    fn default() -> Self {
        Self { every_s: default_every(), rerun_every_steps: default_rerun_every() }
    }
}

/// A probe: something measured at the output cadence and written to `DIR/<name>.csv`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Probe {
    /// Dam-break surge front along the bottom: header `t_s,x_m`. The front is the right edge
    /// (`x + l0/2`) of the right-most fluid particle of the largest connected body of fluid,
    /// two fluid particles being connected when closer than `re`. Measured from the inner face
    /// of the left wall (`x = 0`).
    SurgeFront {
        /// File stem.
        name: String,
    },
    /// Pressure at a point: header `t_s,p_pa`, the kernel-weighted mean of the pressure of the
    /// fluid particles within `radius_m` of the point (Shepard average with the weight of
    /// Eq. 2 stretched to that radius).
    Pressure {
        /// File stem.
        name: String,
        /// The point, m.
        at_m: (f64, f64),
        /// Averaging radius, m (default: the kernel radius `re`). A pressure gauge in a particle
        /// code reads the particles near it; a wider one reads less of their jitter.
        #[serde(default)]
        radius_m: Option<f64>,
    },
    /// Wave gauge: header `t_s,eta_m`, the free-surface elevation above `still_level_m` at
    /// `x_m` (`probes::surface_elevation`: the mean over the wet columns of width `l0` in a
    /// window `window_m` wide of the top edge of each column's highest fluid particle; NaN
    /// when the whole window is dry).
    Gauge {
        /// File stem.
        name: String,
        /// Where, m.
        x_m: f64,
        /// Still-water level, m, in `[0, tank height)`: 0 reads the water depth above the floor.
        still_level_m: f64,
        /// Window width, m (default `4 l0`).
        #[serde(default)]
        window_m: Option<f64>,
    },
    /// Run-up on the slope: header `t_s,y_m`, the height of the highest fluid particle within
    /// `1.5 l0` of the slope's face (where the water line on the slope is). Needs a slope.
    Runup {
        /// File stem.
        name: String,
    },
    /// Free-surface profile: at each of `times_s` (the first step end at or after it) one file
    /// `DIR/<name>_t<time>.csv` with header `x_m,eta_m`, the gauge's elevation above
    /// `still_level_m` every `step_m` from `x_min_m` to `x_max_m`.
    Profile {
        /// File stem.
        name: String,
        /// First point, m.
        x_min_m: f64,
        /// Last point, m.
        x_max_m: f64,
        /// Distance between points, m (default `l0`).
        #[serde(default)]
        step_m: Option<f64>,
        /// Times, s.
        times_s: Vec<f64>,
        /// Still-water level, m, in `[0, tank height)` (0: the water depth above the floor).
        still_level_m: f64,
        /// Window width of each point, m (default `4 l0`).
        #[serde(default)]
        window_m: Option<f64>,
    },
}

impl Probe {
    /// The probe's name (its file stem).
    pub fn name(&self) -> &str {
        match self {
            Probe::SurgeFront { name }
            | Probe::Runup { name }
            | Probe::Pressure { name, .. }
            | Probe::Gauge { name, .. }
            | Probe::Profile { name, .. } => name,
        }
    }
}

/// A bad scene: one line, naming where (file position or field) and what.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneError {
    /// Where: `line:col` for syntax errors, a field path such as `numerics.spacing_m` otherwise.
    pub place: String,
    /// What is wrong.
    pub message: String,
}

impl SceneError {
    fn field(place: impl Into<String>, message: impl Into<String>) -> Self {
        Self { place: place.into(), message: message.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.place.is_empty() { write!(f, "{}", self.message) } else { write!(f, "{}: {}", self.place, self.message) }
    }
}

impl std::error::Error for SceneError {}

/// Most resolution levels a scene may have (the finest included).
pub const MAX_LEVELS: usize = 4;

/// Relative tolerance for "a whole number of spacings".
const LATTICE_TOL: f64 = 1e-6;

/// `x / l0` rounded, if `x` is a whole number of spacings.
pub fn whole_spacings(x: f64, l0: f64) -> Option<i64> {
    let k = x / l0;
    let r = k.round();
    ((k - r).abs() <= LATTICE_TOL * r.abs().max(1.0)).then_some(r as i64)
}

impl Scene {
    /// Parses RON text. Syntax errors and unknown or missing fields come back with their
    /// `line:col`.
    pub fn from_ron(text: &str) -> Result<Scene, SceneError> {
        ron::Options::default()
            .from_str::<Scene>(text)
            .map_err(|e| SceneError { place: format!("{}:{}", e.span.start.line, e.span.start.col), message: e.code.to_string() })
    }

    /// Reads, parses and validates a scene file; errors name the file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Scene::load_with(path, &[]).map(|(scene, _)| scene)
    }

    /// Reads a scene file, applies `overrides` to its text in order ([`crate::overrides`]),
    /// parses and validates the result; returns the scene and the text it was parsed from (what
    /// a checkpoint stores). Errors name the file, and the override when the file alone is
    /// valid and the overridden text is not.
    pub fn load_with(path: &Path, overrides: &[crate::overrides::Override]) -> Result<(Scene, String), SceneError> {
        let shown = path.display().to_string();
        let mut text =
            std::fs::read_to_string(path).map_err(|e| SceneError { place: shown.clone(), message: format!("cannot read scene file: {e}") })?;
        let scene = Scene::from_ron(&text).map_err(|e| SceneError { place: format!("{shown}:{}", e.place), ..e })?;
        if overrides.is_empty() {
            scene.validate().map_err(|e| SceneError { place: format!("{shown}: {}", e.place), ..e })?;
            return Ok((scene, text));
        }
        for o in overrides {
            text = crate::overrides::apply(&text, o).map_err(|message| SceneError { place: shown.clone(), message })?;
            // Parsed after each, so that a failure names the override that caused it.
            Scene::from_ron(&text).map_err(|e| SceneError { place: format!("{shown}: --set {o}"), message: e.message })?;
        }
        let scene = Scene::from_ron(&text).map_err(|e| SceneError { place: format!("{shown}: --set"), message: e.message })?;
        let named = |place: &str| {
            overrides
                .iter()
                .rev()
                .find(|o| place == o.path || place.starts_with(&format!("{}.", o.path)) || place.starts_with(&format!("{}[", o.path)))
        };
        scene.validate().map_err(|e| match named(&e.place) {
            Some(o) => SceneError { place: format!("{shown}: --set {o}: {}", e.place), ..e },
            None => SceneError {
                place: format!("{shown} with --set {}: {}", overrides.iter().map(|o| o.to_string()).collect::<Vec<_>>().join(" "), e.place),
                ..e
            },
        })?;
        Ok((scene, text))
    }

    /// An upper estimate of the particles the scene builds, without building them: the fluid
    /// blocks' cells at their level's spacing, and the boundary layers around the tank's
    /// perimeter (bottom and both sides, slope included, at the finest spacing) and bodies.
    pub fn estimated_particles(&self) -> f64 {
        let l0 = self.numerics.spacing_m;
        let fluid: f64 = self
            .fluid
            .iter()
            .map(|b| {
                let s = l0 * self.spacing_ratio(b.level.min(self.levels.len() as u8)) as f64;
                ((b.max_m.0 - b.min_m.0) / s).abs().ceil() * ((b.max_m.1 - b.min_m.1) / s).abs().ceil()
            })
            .sum();
        let t = &self.tank;
        let layers = (t.wall_layers + t.ghost_layers) as f64;
        let slope = t.slope.map_or(0.0, |s| t.height_m / s.angle_deg.to_radians().sin().max(1e-3));
        let boundary = layers * ((t.width_m + 2.0 * t.height_m + slope) / l0 + 2.0 * layers);
        let bodies: f64 = self
            .bodies
            .iter()
            .map(|b| ConvexPolygon::new(&b.vertices_m).map_or(0.0, |p| ((p.max.0 - p.min.0) / l0 + 2.0) * ((p.max.1 - p.min.1) / l0 + 2.0)))
            .sum();
        fluid + boundary + bodies
    }

    /// Kernel radius `re` of the finest level, m.
    pub fn kernel_radius(&self) -> f64 {
        self.numerics.spacing_m * self.numerics.kernel_ratio
    }

    /// Spacing of `level` over `l0` (1 for level 0).
    pub fn spacing_ratio(&self, level: u8) -> u32 {
        if level == 0 { 1 } else { self.levels[level as usize - 1].spacing_ratio }
    }

    /// Checks ranges, geometry and probes. Returns the first problem found.
    pub fn validate(&self) -> Result<(), SceneError> {
        let n = &self.numerics;
        let finite_pos = |place: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(SceneError::field(place, format!("must be a finite number > 0 (got {v})"))) }
        };
        finite_pos("numerics.spacing_m", n.spacing_m)?;
        if !(n.kernel_ratio.is_finite() && n.kernel_ratio > 1.0) {
            return Err(SceneError::field(
                "numerics.kernel_ratio",
                format!("must be > 1 (the kernel must reach past the nearest neighbour; got {})", n.kernel_ratio),
            ));
        }
        if n.kernel_ratio > 8.0 {
            return Err(SceneError::field("numerics.kernel_ratio", format!("must be at most 8 (got {}; MPS uses 2 to 4)", n.kernel_ratio)));
        }
        if !(n.free_surface_beta > 0.0 && n.free_surface_beta <= 1.0) {
            return Err(SceneError::field("numerics.free_surface_beta", format!("must be in (0, 1] (got {})", n.free_surface_beta)));
        }
        if !(n.courant > 0.0 && n.courant <= MAX_COURANT) {
            return Err(SceneError::field(
                "numerics.courant",
                format!("must be in (0, {MAX_COURANT}] (got {}): above {MAX_COURANT} the explicit step is unstable", n.courant),
            ));
        }
        finite_pos("numerics.sound_speed_m_s", n.sound_speed_m_s)?;
        finite_pos("numerics.density_kg_m3", n.density_kg_m3)?;
        if !(n.gravity_m_s2.0.is_finite() && n.gravity_m_s2.1.is_finite()) {
            return Err(SceneError::field("numerics.gravity_m_s2", "must be finite"));
        }
        if !(n.kinematic_viscosity_m2_s.is_finite() && n.kinematic_viscosity_m2_s >= 0.0) {
            return Err(SceneError::field("numerics.kinematic_viscosity_m2_s", format!("must be >= 0 (got {})", n.kinematic_viscosity_m2_s)));
        }
        if !(n.gravity_ramp_s.is_finite() && n.gravity_ramp_s >= 0.0) {
            return Err(SceneError::field("numerics.gravity_ramp_s", format!("must be >= 0 (got {})", n.gravity_ramp_s)));
        }
        if let Some(c) = &n.collision {
            if !(c.distance_ratio > 0.0 && c.distance_ratio <= 1.0) {
                return Err(SceneError::field("numerics.collision.distance_ratio", format!("must be in (0, 1] (got {})", c.distance_ratio)));
            }
            if !(c.restitution >= 0.0 && c.restitution <= 1.0) {
                return Err(SceneError::field("numerics.collision.restitution", format!("must be in [0, 1] (got {})", c.restitution)));
            }
        }
        finite_pos("end_time_s", self.end_time_s)?;
        finite_pos("output.every_s", self.output.every_s)?;
        if self.output.rerun_every_steps == 0 {
            return Err(SceneError::field("output.rerun_every_steps", "must be at least 1"));
        }

        let l0 = n.spacing_m;
        let t = &self.tank;
        finite_pos("tank.width_m", t.width_m)?;
        finite_pos("tank.height_m", t.height_m)?;
        let nx = whole_spacings(t.width_m, l0)
            .ok_or_else(|| SceneError::field("tank.width_m", format!("{} m is not a whole number of spacings ({:.4})", t.width_m, t.width_m / l0)))?;
        let ny = whole_spacings(t.height_m, l0).ok_or_else(|| {
            SceneError::field("tank.height_m", format!("{} m is not a whole number of spacings ({:.4})", t.height_m, t.height_m / l0))
        })?;
        if nx < 2 || ny < 2 {
            return Err(SceneError::field("tank", "must be at least two spacings wide and high"));
        }
        if t.wall_layers == 0 {
            return Err(SceneError::field("tank.wall_layers", "must be at least 1"));
        }
        // The kernel of a fluid particle half a spacing from the wall face reaches
        // `kernel_ratio` spacings; boundary layer k sits k + 1 spacings from it.
        let needed = (n.kernel_ratio - 1.0).ceil() as u32;
        if t.wall_layers + t.ghost_layers < needed {
            return Err(SceneError::field(
                "tank.ghost_layers",
                format!(
                    "{} wall + {} ghost layers do not cover the kernel (re = {} l0 needs {} layers)",
                    t.wall_layers, t.ghost_layers, n.kernel_ratio, needed
                ),
            ));
        }
        if let Some(h) = t.headroom_m
            && !(h.is_finite() && h >= 0.0)
        {
            return Err(SceneError::field("tank.headroom_m", format!("must be >= 0 (got {h})")));
        }
        let cells = (nx as f64) * (ny as f64 + 3.0 * t.height_m.max(0.0) / l0);
        if cells > 2.0e8 {
            return Err(SceneError::field("tank", format!("would need {cells:.3e} lattice cells: spacing too small for the tank")));
        }

        if self.levels.len() > MAX_LEVELS - 1 {
            return Err(SceneError::field("levels", format!("at most {} coarser levels (got {})", MAX_LEVELS - 1, self.levels.len())));
        }
        let mut finer = vec![1u32];
        for (k, lv) in self.levels.iter().enumerate() {
            let place = format!("levels[{k}].spacing_ratio");
            let r = lv.spacing_ratio;
            if !(2..=16).contains(&r) {
                return Err(SceneError::field(&place, format!("must be an integer from 2 to 16 (got {r})")));
            }
            if let Some(f) = finer.iter().find(|f| r <= **f || r % **f != 0) {
                return Err(SceneError::field(&place, format!("{r} must be larger than and a multiple of every finer level's ratio ({f})")));
            }
            finer.push(r);
        }
        if !self.levels.is_empty() && n.kinematic_viscosity_m2_s > 0.0 {
            return Err(SceneError::field("numerics.kinematic_viscosity_m2_s", "viscosity is not implemented for several resolution levels yet"));
        }
        if self.fluid.is_empty() {
            return Err(SceneError::field("fluid", "needs at least one block"));
        }
        for (k, b) in self.fluid.iter().enumerate() {
            let place = format!("fluid[{k}]");
            for (name, v) in [("min_m.x", b.min_m.0), ("min_m.y", b.min_m.1), ("max_m.x", b.max_m.0), ("max_m.y", b.max_m.1)] {
                if !v.is_finite() {
                    return Err(SceneError::field(format!("{place}.{name}"), "must be finite"));
                }
                if whole_spacings(v, l0).is_none() {
                    return Err(SceneError::field(
                        format!("{place}.{name}"),
                        format!("{v} m is not on the lattice (a whole number of spacings {l0} m; got {:.4})", v / l0),
                    ));
                }
            }
            if !(b.max_m.0 > b.min_m.0 && b.max_m.1 > b.min_m.1) {
                return Err(SceneError::field(&place, "max_m must be above and to the right of min_m"));
            }
            if b.level as usize > self.levels.len() {
                return Err(SceneError::field(
                    format!("{place}.level"),
                    format!("level {} is not declared ({} coarser levels in `levels`)", b.level, self.levels.len()),
                ));
            }
            let s = l0 * self.spacing_ratio(b.level) as f64;
            for (name, v) in [("width", b.max_m.0 - b.min_m.0), ("height", b.max_m.1 - b.min_m.1)] {
                if whole_spacings(v, s).is_none() {
                    return Err(SceneError::field(&place, format!("{name} {v} m is not a whole number of the level's spacing {s} m ({:.4})", v / s)));
                }
            }
            let eps = LATTICE_TOL * l0;
            if b.min_m.0 < -eps || b.min_m.1 < -eps || b.max_m.0 > t.width_m + eps || b.max_m.1 > t.height_m + eps {
                return Err(SceneError::field(
                    &place,
                    format!(
                        "lies outside the tank [0, {}] x [0, {}] m: ({}, {}) to ({}, {})",
                        t.width_m, t.height_m, b.min_m.0, b.min_m.1, b.max_m.0, b.max_m.1
                    ),
                ));
            }
            for (m, o) in self.fluid.iter().enumerate().take(k) {
                let overlap_x = b.min_m.0.max(o.min_m.0) < b.max_m.0.min(o.max_m.0) - eps;
                let overlap_y = b.min_m.1.max(o.min_m.1) < b.max_m.1.min(o.max_m.1) - eps;
                if overlap_x && overlap_y {
                    return Err(SceneError::field(&place, format!("overlaps fluid[{m}]")));
                }
            }
        }

        self.validate_slope_and_bodies()?;
        self.validate_coarse_walls()?;
        self.validate_time_stepping()?;

        let mut names: Vec<&str> = Vec::new();
        for (k, p) in self.probes.iter().enumerate() {
            let place = format!("probes[{k}]");
            let name = p.name();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.') || name.starts_with('.') {
                return Err(SceneError::field(format!("{place}.name"), format!("{name:?} is not a file name (letters, digits, '_', '-', '.')")));
            }
            if names.contains(&name) {
                return Err(SceneError::field(format!("{place}.name"), format!("{name:?} is used by another probe")));
            }
            if name == "summary" {
                return Err(SceneError::field(format!("{place}.name"), "\"summary\" is reserved for summary.json"));
            }
            names.push(name);
            if let Probe::Pressure { at_m, radius_m, .. } = p {
                if !(at_m.0 > 0.0 && at_m.0 < t.width_m && at_m.1 > 0.0 && at_m.1 < t.height_m) {
                    return Err(SceneError::field(format!("{place}.at_m"), format!("{at_m:?} is not inside the tank")));
                }
                if let Some(r) = radius_m
                    && !(r.is_finite() && *r > 0.0 && *r <= 4.0 * self.kernel_radius())
                {
                    return Err(SceneError::field(
                        format!("{place}.radius_m"),
                        format!("must be in (0, 4 re] = (0, {}] m (got {r})", 4.0 * self.kernel_radius()),
                    ));
                }
            }
            let inside_x = |field: &str, x: f64| -> Result<(), SceneError> {
                if x.is_finite() && x > 0.0 && x < t.width_m {
                    Ok(())
                } else {
                    Err(SceneError::field(format!("{place}.{field}"), format!("{x} m is not inside the tank (0, {}) m", t.width_m)))
                }
            };
            let level_and_window = |still: f64, window: Option<f64>| -> Result<(), SceneError> {
                // 0 is allowed: the elevation above the floor is the water depth itself.
                if !(still.is_finite() && still >= 0.0 && still < t.height_m) {
                    return Err(SceneError::field(format!("{place}.still_level_m"), format!("must be in [0, {}) m (got {still})", t.height_m)));
                }
                if let Some(w) = window
                    && !(w.is_finite() && w >= l0 && w <= 0.25 * t.width_m)
                {
                    return Err(SceneError::field(
                        format!("{place}.window_m"),
                        format!("must be from one spacing ({l0} m) to a quarter of the tank ({} m) (got {w})", 0.25 * t.width_m),
                    ));
                }
                Ok(())
            };
            match p {
                Probe::Runup { .. } if t.slope.is_none() => {
                    return Err(SceneError::field(place.clone(), "a Runup probe needs a slope (tank.slope)"));
                }
                Probe::Gauge { x_m, still_level_m, window_m, .. } => {
                    inside_x("x_m", *x_m)?;
                    level_and_window(*still_level_m, *window_m)?;
                }
                Probe::Profile { x_min_m, x_max_m, step_m, times_s, still_level_m, window_m, .. } => {
                    inside_x("x_min_m", *x_min_m)?;
                    inside_x("x_max_m", *x_max_m)?;
                    if x_max_m <= x_min_m {
                        return Err(SceneError::field(format!("{place}.x_max_m"), "must be larger than x_min_m"));
                    }
                    let step = step_m.unwrap_or(l0);
                    if !(step.is_finite() && step >= 0.1 * l0) {
                        return Err(SceneError::field(format!("{place}.step_m"), format!("must be at least a tenth of a spacing (got {step})")));
                    }
                    if times_s.is_empty() {
                        return Err(SceneError::field(format!("{place}.times_s"), "needs at least one time"));
                    }
                    for (m, &time) in times_s.iter().enumerate() {
                        if !(time.is_finite() && time >= 0.0) || (m > 0 && time <= times_s[m - 1]) {
                            return Err(SceneError::field(
                                format!("{place}.times_s[{m}]"),
                                format!("times must be >= 0 and increasing (got {time})"),
                            ));
                        }
                    }
                    level_and_window(*still_level_m, *window_m)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Stability and cost of the time stepping. `dt = Cr l0 / max(c, u_max)` follows from the
    /// Courant number (at most 1, checked above) and the sound speed, so a large `c` only makes
    /// the step smaller; what can break a run is a sound speed so low that the water's own
    /// speeds approach it (weak compressibility no longer holds and the pressure waves steepen),
    /// or one so high that the run would take forever. Limits: `c >= 2 sqrt(2 g H)` (Mach 0.5
    /// for water falling the height `H` of the highest fluid block; the shipped scenes have 4 to
    /// 15 times that speed) and at most 1e9 steps to `end_time_s`.
    fn validate_time_stepping(&self) -> Result<(), SceneError> {
        let n = &self.numerics;
        if n.time_stepping == TimeStepping::PerLevel && self.levels.is_empty() {
            return Err(SceneError::field("numerics.time_stepping", "PerLevel needs several resolution levels (`levels`)"));
        }
        let g = n.gravity_m_s2.0.hypot(n.gravity_m_s2.1);
        let h = self.fluid.iter().map(|b| b.max_m.1).fold(0.0, f64::max);
        let slide = self
            .bodies
            .iter()
            .map(|b| match b.motion {
                Motion::Fixed => 0.0,
                Motion::Landslide(m) => m.c1_m_s.max(m.terminal_m_s) * (m.direction.0.hypot(m.direction.1) / -m.direction.1),
            })
            .fold(0.0, f64::max);
        let fastest = (2.0 * g * h).sqrt().max(slide);
        if n.sound_speed_m_s < 2.0 * fastest {
            return Err(SceneError::field(
                "numerics.sound_speed_m_s",
                format!(
                    "{} m/s is too low for stability: at least 2 x {fastest:.3} m/s = {:.3} m/s (Mach 0.5 for the fastest the water or a body can move: sqrt(2 g H) with H = {h} m, or the slide's speed)",
                    n.sound_speed_m_s,
                    2.0 * fastest
                ),
            ));
        }
        let steps = self.end_time_s * n.sound_speed_m_s / (n.courant * n.spacing_m);
        if steps > 1e9 {
            return Err(SceneError::field(
                "numerics.sound_speed_m_s",
                format!(
                    "with c = {} m/s, Cr = {} and l0 = {} m the run to {} s would take {steps:.2e} steps (at most 1e9)",
                    n.sound_speed_m_s, n.courant, n.spacing_m, self.end_time_s
                ),
            ));
        }
        Ok(())
    }

    /// The slope and the bodies: ranges, convexity, no lattice point on a face, bodies inside
    /// the water's region, coarse blocks clear of both.
    fn validate_coarse_walls(&self) -> Result<(), SceneError> {
        let t = &self.tank;
        let l0 = self.numerics.spacing_m;
        for (k, w) in t.coarse_walls.iter().enumerate() {
            let place = format!("tank.coarse_walls[{k}]");
            if w.level == 0 || w.level as usize > self.levels.len() {
                return Err(SceneError::field(
                    format!("{place}.level"),
                    format!("must be a declared coarser level, 1 to {} (got {})", self.levels.len(), w.level),
                ));
            }
            let s = l0 * self.spacing_ratio(w.level) as f64;
            // The coarse lattice's right wall and top need the tank to be whole coarse
            // spacings wide and high; a box that stays inside them does not.
            for (name, v, edge) in [("tank.width_m", t.width_m, w.max_m.0), ("tank.height_m", t.height_m, w.max_m.1)] {
                if whole_spacings(v, s).is_none() && edge > v + LATTICE_TOL * l0 {
                    return Err(SceneError::field(
                        &place,
                        format!("reaches past {name} = {v} m, which is not a whole number of the level's spacing {s} m"),
                    ));
                }
            }
            for (name, v) in [("min_m.x", w.min_m.0), ("min_m.y", w.min_m.1), ("max_m.x", w.max_m.0), ("max_m.y", w.max_m.1)] {
                if !v.is_finite() || whole_spacings(v, s).is_none() {
                    return Err(SceneError::field(
                        format!("{place}.{name}"),
                        format!("{v} m is not a whole number of the level's spacing {s} m (so that its wall cells tile with the finer ones)"),
                    ));
                }
            }
            if !(w.max_m.0 > w.min_m.0 && w.max_m.1 > w.min_m.1) {
                return Err(SceneError::field(&place, "max_m must be above and to the right of min_m"));
            }
            for (m, o) in t.coarse_walls.iter().enumerate().take(k) {
                if w.min_m.0.max(o.min_m.0) < w.max_m.0.min(o.max_m.0) && w.min_m.1.max(o.min_m.1) < w.max_m.1.min(o.max_m.1) {
                    return Err(SceneError::field(&place, format!("overlaps tank.coarse_walls[{m}]")));
                }
            }
            let coarse = crate::build::tank_points(self, w.level);
            if !coarse.iter().any(|(c, _)| w.contains(c.x, c.y)) {
                return Err(SceneError::field(&place, "holds no wall or ghost particle of the tank"));
            }
            if let Some(sl) = &t.slope {
                let fine = crate::build::tank_points(self, 0);
                if coarse.iter().chain(&fine).any(|(c, _)| w.contains(c.x, c.y) && sl.depth_below(c.x, c.y) > 0.0) {
                    return Err(SceneError::field(&place, "reaches the slope's layers: coarse walls are not implemented on a slope yet"));
                }
            }
        }
        Ok(())
    }

    fn validate_slope_and_bodies(&self) -> Result<(), SceneError> {
        let l0 = self.numerics.spacing_m;
        let t = &self.tank;
        let tol = 1e-6 * l0;
        let (nx, ny) = (whole_spacings(t.width_m, l0).unwrap_or(0), whole_spacings(t.height_m, l0).unwrap_or(0));
        let centre = |i: i64, j: i64| ((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0);
        if let Some(sl) = &t.slope {
            if !(sl.angle_deg.is_finite() && (5.0..=85.0).contains(&sl.angle_deg)) {
                return Err(SceneError::field("tank.slope.angle_deg", format!("must be from 5 to 85 degrees (got {})", sl.angle_deg)));
            }
            if !(sl.toe_x_m.is_finite() && sl.toe_x_m > 2.0 * l0 && sl.toe_x_m < t.width_m) {
                return Err(SceneError::field(
                    "tank.slope.toe_x_m",
                    format!("must be inside the tank, at least two spacings from the left wall (got {})", sl.toe_x_m),
                ));
            }
            for i in 0..nx {
                for j in 0..ny {
                    let (x, y) = centre(i, j);
                    if sl.depth_below(x, y).abs() < tol {
                        return Err(SceneError::field(
                            "tank.slope.toe_x_m",
                            format!("the face passes through the lattice point ({x:.6}, {y:.6}) m; move the toe by half a spacing ({} m)", 0.5 * l0),
                        ));
                    }
                }
            }
        }
        for (b, body) in self.bodies.iter().enumerate() {
            let place = format!("bodies[{b}]");
            let v = &body.vertices_m;
            if v.len() < 3 || v.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
                return Err(SceneError::field(format!("{place}.vertices_m"), "needs at least three finite corners"));
            }
            let Some(poly) = ConvexPolygon::new(v) else {
                return Err(SceneError::field(format!("{place}.vertices_m"), "is not a convex polygon with corners in order"));
            };
            for (k, p) in v.iter().enumerate() {
                let below = t.slope.map_or(f64::NEG_INFINITY, |sl| sl.depth_below(p.0, p.1));
                if p.0 < -tol || p.0 > t.width_m + tol || p.1 < -tol || p.1 > t.height_m + tol || below > tol {
                    return Err(SceneError::field(format!("{place}.vertices_m[{k}]"), format!("{p:?} is not inside the tank above the slope")));
                }
            }
            for i in 0..nx {
                for j in 0..ny {
                    let (x, y) = centre(i, j);
                    if poly.on_edge(x, y, tol) {
                        return Err(SceneError::field(
                            format!("{place}.vertices_m"),
                            format!("an edge passes through the lattice point ({x:.6}, {y:.6}) m; move it by half a spacing"),
                        ));
                    }
                }
            }
            match body.motion {
                Motion::Fixed => {}
                Motion::Landslide(m) => {
                    let mp = format!("{place}.motion");
                    for (name, val) in [("c1_m_s", m.c1_m_s), ("c2_per_s", m.c2_per_s), ("accel_time_s", m.accel_time_s)] {
                        if !(val.is_finite() && val > 0.0) {
                            return Err(SceneError::field(format!("{mp}.{name}"), format!("must be a finite number > 0 (got {val})")));
                        }
                    }
                    for (name, val) in [("terminal_m_s", m.terminal_m_s), ("stop_drop_m", m.stop_drop_m)] {
                        if !(val.is_finite() && val >= 0.0) {
                            return Err(SceneError::field(format!("{mp}.{name}"), format!("must be >= 0 (got {val})")));
                        }
                    }
                    if !(m.direction.0.is_finite() && m.direction.1.is_finite() && m.direction.1 < 0.0) {
                        return Err(SceneError::field(format!("{mp}.direction"), format!("must point down, y < 0 (got {:?})", m.direction)));
                    }
                    let lowest = v.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
                    if m.stop_drop_m > lowest + tol {
                        return Err(SceneError::field(
                            format!("{mp}.stop_drop_m"),
                            format!("{} m would take the body through the bottom (lowest corner {lowest} m up)", m.stop_drop_m),
                        ));
                    }
                }
            }
        }
        // Coarse blocks must not be cut by the slope or a body.
        for (k, b) in self.fluid.iter().enumerate().filter(|(_, b)| b.level > 0) {
            let corners = [(b.min_m.0, b.min_m.1), (b.max_m.0, b.min_m.1), (b.min_m.0, b.max_m.1), (b.max_m.0, b.max_m.1)];
            let cut_by_slope = t.slope.is_some_and(|sl| corners.iter().any(|c| sl.depth_below(c.0, c.1) > -tol));
            let cut_by_body = self.bodies.iter().any(|body| {
                ConvexPolygon::new(&body.vertices_m).is_some_and(|poly| {
                    let (x0, x1) = (poly.min.0.max(b.min_m.0), poly.max.0.min(b.max_m.0));
                    let (y0, y1) = (poly.min.1.max(b.min_m.1), poly.max.1.min(b.max_m.1));
                    x0 < x1 && y0 < y1
                })
            });
            if cut_by_slope || cut_by_body {
                return Err(SceneError::field(format!("fluid[{k}]"), "a coarse block must lie clear of the slope and of the bodies' bounding boxes"));
            }
        }
        Ok(())
    }
}

/// One edge of a [`ConvexPolygon`]: start corner, unit direction (inside on its left), length.
type Edge = ((f64, f64), (f64, f64), f64);

/// A convex polygon with its edges as inward half-planes.
#[derive(Clone, Debug)]
pub struct ConvexPolygon {
    /// The edges, counter-clockwise.
    edges: Vec<Edge>,
    /// Bounding box, m.
    pub min: (f64, f64),
    /// Bounding box, m.
    pub max: (f64, f64),
}

impl ConvexPolygon {
    /// The polygon of `corners` in order (either sense); `None` if it is not convex or has a
    /// zero-length edge.
    pub fn new(corners: &[(f64, f64)]) -> Option<Self> {
        let n = corners.len();
        if n < 3 {
            return None;
        }
        let area2: f64 = (0..n)
            .map(|k| {
                let (a, b) = (corners[k], corners[(k + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        let sense = area2.signum();
        if area2.abs() < 1e-15 {
            return None;
        }
        let mut edges = Vec::with_capacity(n);
        for k in 0..n {
            let (a, b, c) = (corners[k], corners[(k + 1) % n], corners[(k + 2) % n]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = dx.hypot(dy);
            if len < 1e-12 {
                return None;
            }
            let cross = dx * (c.1 - b.1) - dy * (c.0 - b.0);
            if cross * sense < -1e-12 {
                return None;
            }
            // Counter-clockwise order keeps the inside on the left.
            let (start, dir) = if sense > 0.0 { (a, (dx / len, dy / len)) } else { (b, (-dx / len, -dy / len)) };
            edges.push((start, dir, len));
        }
        let min = corners.iter().fold((f64::INFINITY, f64::INFINITY), |m, p| (m.0.min(p.0), m.1.min(p.1)));
        let max = corners.iter().fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |m, p| (m.0.max(p.0), m.1.max(p.1)));
        Some(Self { edges, min, max })
    }

    /// Smallest distance of `(x, y)` inside the edges' lines, m: positive inside the polygon,
    /// negative outside.
    pub fn depth_inside(&self, x: f64, y: f64) -> f64 {
        self.edges.iter().map(|((ax, ay), (ux, uy), _)| ux * (y - ay) - uy * (x - ax)).fold(f64::INFINITY, f64::min)
    }

    /// Whether `(x, y)` is within `tol` of an edge segment.
    pub fn on_edge(&self, x: f64, y: f64, tol: f64) -> bool {
        self.edges.iter().any(|((ax, ay), (ux, uy), len)| {
            let along = ux * (x - ax) + uy * (y - ay);
            let across = ux * (y - ay) - uy * (x - ax);
            across.abs() < tol && along > -tol && along < len + tol
        })
    }
}

/// Scenes shared by the unit tests of several modules.
#[cfg(test)]
pub(crate) mod tests_support {
    /// A 20 cm tank with a 10 cm block of water, 1 cm spacing.
    pub(crate) const SMALL: &str = r#"
        Scene(
            name: "small",
            numerics: (
                spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0,
            ),
            end_time_s: 0.1,
            tank: (width_m: 0.2, height_m: 0.2),
            fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1))],
            probes: [SurgeFront(name: "front"), Pressure(name: "bottom", at_m: (0.05, 0.01))],
        )"#;
}

#[cfg(test)]
mod tests {
    use super::tests_support::SMALL;
    use super::*;

    #[test]
    fn a_small_scene_parses_with_defaults_and_validates() {
        let s = Scene::from_ron(SMALL).unwrap();
        assert_eq!(s.tank.wall_layers, 1);
        assert_eq!(s.tank.ghost_layers, 2);
        assert_eq!(s.numerics.negative_pressure, NegativePressure::Clamp);
        assert_eq!(s.output.every_s, 0.005);
        s.validate().unwrap();
    }

    #[test]
    fn unknown_field_is_rejected_with_its_position() {
        let text = SMALL.replace("end_time_s: 0.1,", "end_time_s: 0.1, colour: 3,");
        let e = Scene::from_ron(&text).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        assert!(e.place.contains(':'), "{e}");
    }

    #[test]
    fn missing_field_is_named() {
        let text = SMALL.replace("courant: 0.5,", "");
        let e = Scene::from_ron(&text).unwrap_err();
        assert!(e.to_string().contains("courant"), "{e}");
    }

    fn invalid(from: &str, to: &str, field: &str) {
        let text = SMALL.replace(from, to);
        assert_ne!(text, SMALL, "replacement {from:?} did not apply");
        let e = Scene::from_ron(&text).unwrap().validate().unwrap_err();
        assert!(e.to_string().contains(field), "expected {field} in: {e}");
    }

    #[test]
    fn out_of_range_values_name_their_field() {
        invalid("spacing_m: 0.01", "spacing_m: -0.01", "numerics.spacing_m");
        invalid("spacing_m: 0.01", "spacing_m: 0.0", "numerics.spacing_m");
        invalid("kernel_ratio: 2.0", "kernel_ratio: 1.0", "numerics.kernel_ratio");
        invalid("free_surface_beta: 0.99", "free_surface_beta: 1.5", "numerics.free_surface_beta");
        invalid("free_surface_beta: 0.99", "free_surface_beta: 0.0", "numerics.free_surface_beta");
        invalid("courant: 0.5", "courant: 0.0", "numerics.courant");
        invalid("courant: 0.5", "courant: 1.01", "numerics.courant");
        invalid("courant: 0.5", "courant: 0.75", "numerics.courant");
        invalid("max_m: (0.1, 0.1)", "max_m: (0.3, 0.1)", "outside the tank");
        invalid("max_m: (0.1, 0.1)", "max_m: (0.105, 0.1)", "not on the lattice");
        invalid("width_m: 0.2", "width_m: 0.2055", "tank.width_m");
        invalid(
            "fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1))]",
            "fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1)), (min_m: (0.05, 0.05), max_m: (0.15, 0.15))]",
            "overlaps fluid[0]",
        );
        invalid("at_m: (0.05, 0.01)", "at_m: (0.5, 0.01)", "probes[1].at_m");
        // Too slow a sound speed for the water's own fall (2 sqrt(2 g 0.1) = 2.8 m/s), and one
        // so fast that the run would never end.
        invalid("sound_speed_m_s: 10.0", "sound_speed_m_s: 2.0", "too low for stability");
        invalid("sound_speed_m_s: 10.0", "sound_speed_m_s: 1e12", "would take");
        invalid("name: \"bottom\"", "name: \"front\"", "probes[1].name");
        invalid("name: \"bottom\"", "name: \"../x\"", "probes[1].name");
    }

    #[test]
    fn a_gauge_may_read_from_the_floor_but_not_from_outside_the_tank() {
        // Issue 12: `still_level_m: 0.0` makes a gauge report the water depth itself.
        let gauge = |level: &str| SMALL.replace("probes: [", &format!("probes: [Gauge(name: \"depth\", x_m: 0.05, still_level_m: {level}), "));
        Scene::from_ron(&gauge("0.0")).unwrap().validate().unwrap();
        for bad in ["-0.01", "0.2", "0.3"] {
            let e = Scene::from_ron(&gauge(bad)).unwrap().validate().unwrap_err();
            assert!(e.to_string().contains("probes[0].still_level_m"), "{bad}: {e}");
        }
    }

    #[test]
    fn touching_blocks_do_not_overlap() {
        let text = SMALL.replace(
            "fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1))]",
            "fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1)), (min_m: (0.1, 0.0), max_m: (0.15, 0.05))]",
        );
        Scene::from_ron(&text).unwrap().validate().unwrap();
    }
}
