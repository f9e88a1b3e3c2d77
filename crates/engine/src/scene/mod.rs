//! Scene files: what a user writes by hand, in RON, in SI units.
//!
//! The format is documented in `docs/scene-format.md`; every field is named and unknown fields
//! are rejected. [`Scene::from_ron`] parses, [`Scene::validate`] checks ranges and geometry, and
//! both return a [`SceneError`] whose `Display` is one line naming the file position or field.
//!
//! This file is the format (every struct a user writes) and loading; `validate.rs` the checks;
//! `geometry.rs` the convex polygons of rigid bodies.

use serde::Deserialize;
use std::fmt;
use std::path::Path;

mod geometry;
mod validate;

pub use geometry::ConvexPolygon;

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

/// The largest Courant number a scene may ask for (`dt = Cr l0 / c`), the paper's. A run of the
/// paper dam break to 0.3 s is one sample of a chaotic impact on the far wall, so the limit
/// is set on many: over sound speeds within 5e-5 m/s of the scene's 35 m/s (`cargo xtask diag
/// courant_samples scenes/dam_break.ron CR N STEP`, 2026-12-23) it completes in 12 of 12 runs
/// at 0.5, 11 of 12 at 0.6 and 21 of 30 at 0.7 (the others stop at the impact, a particle
/// faster than sound or through the wall), with either binning. Until then the limit was 0.7,
/// set on one run each of the dam break and the still water (2026-12-14; at 0.8 the dam break
/// stopped at 0.27 s, at 0.9 both). `cargo xtask stress` runs the dam break at this limit.
pub const MAX_COURANT: f64 = 0.5;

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
    /// The neighbours' arrangement in the free-surface test (default 0: Eq. 8 alone). With
    /// `a > 0` a particle with `n* < beta n0` is on the free surface only if its neighbours lie
    /// to one side: `d s |sum_j g_ij| >= a n*`, the MPS gradient of a uniform field against its
    /// number density (0 inside a uniformly stretched bulk, 0.74 on a flat surface of the
    /// lattice and 1.41 at its corner, with `re = 2 l0`); dimensionless, in [0, 1).
    #[serde(default)]
    pub free_surface_asymmetry: f64,
    /// Courant number `Cr` of the time step, in (0, [`MAX_COURANT`]] (the paper uses 0.5).
    pub courant: f64,
    /// Numerical sound speed `c`, m/s: usually ten times the largest fluid speed (Mach 0.1);
    /// a scene with less than twice `sqrt(2 g H)` (Mach 0.5, `H` the top of the highest fluid
    /// block) is refused.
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
    /// Where the pressure comes from (default `NumberDensity`, the paper's Eq. 7 on `n*`).
    #[serde(default)]
    pub density: DensityModel,
    /// When the particles are sorted into the cell grid again (default `EveryStep`).
    #[serde(default)]
    pub binning: Binning,
}

/// When the neighbour search sorts the particles into its cell grid again (issue 17;
/// docs/method-choices.md, "Sorting only when the skin is spent"). Not in the paper: a
/// question of speed, which changes the results only by the order of the pair sums.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum Binning {
    /// Every step, at the particles' positions of the step (the sums' order is a function of
    /// the positions of the step).
    #[default]
    EveryStep,
    /// Only when the coming step could take a particle more than half the grid's skin (`SKIN
    /// re / 2`) from where it was sorted, foreseen from `r + dt (u + dt |g|)`: in between, the
    /// particles keep their slots and only what something outside the step wrote into their
    /// components since (change ticks) is copied in. Every pair loop still measures distances
    /// at the current positions; the cells are wide enough for it.
    WhenSkinSpent,
}

/// What the equation of state reads (docs/method-choices.md, "Pressure quality").
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Default)]
pub enum DensityModel {
    /// The paper: `P` from the number density `n*` of the step's positions (Eq. 7), 0 on the
    /// free surface (Eq. 8).
    #[default]
    NumberDensity,
    /// Not in the paper: each particle carries a density `rho`, starting hydrostatic and
    /// evolved by the continuity equation `d rho_i / dt = -rho_i div(u)_i + delta c s_i
    /// lap(rho - rho_H)_i` (the MPS divergence and Laplacian over the step's pairs; the
    /// diffusive term of delta-SPH, Molteni & Colagrossi 2009, on the departure from
    /// hydrostatics, Fourtakis et al.), and `P` comes from `rho / rho0` by the Tait law of Eq.
    /// 7, with no free-surface zero (a surface particle keeps `rho` near `rho0` by itself);
    /// walls take the pressure of the fluid beside them plus the hydrostatic difference
    /// (Adami, Hu & Adams 2012). Where particles crowd (`n* > (1 + clump_margin) n0`) the
    /// pressure is at least Eq. 7's for `n* - clump_margin n0`, which keeps clumps apart as
    /// the paper's `n*` does. `systems::continuity`.
    Continuity {
        /// The diffusive coefficient `delta`, dimensionless, in [0, 0.5] (delta-SPH uses 0.1;
        /// the explicit term is unstable at Courant 0.5 from about 1).
        diffusion: f64,
        /// How far above `n0`, as a fraction of it, the number density may rise before it
        /// sets a floor under the pressure, >= 0 (default 0.1: with 0.15 the hard cases of
        /// `tests/hard_cases.rs` crowd to `n/n0` = 1.20, above their bound of 1.15; with 0.1
        /// to 1.14 at most, while in settled still water 99 % of the particles are within
        /// 0.07 of their carried density; with tension inside the fluid,
        /// `NegativePressure::Interior`, 0.1 let a hard case crowd to 1.19 and 0.07 holds
        /// 1.14, and 0.05 moved still water past 1 % of `rho g h`).
        #[serde(default = "default_clump_margin")]
        clump_margin: f64,
        /// The artificial viscosity coefficient `alpha`, dimensionless, >= 0 (default 0.02;
        /// delta-SPH uses 0.01 to 0.05), on the compression of pairs: it damps the acoustic
        /// waves, which the carried density keeps (`systems::continuity::artificial_viscosity`;
        /// its length is `l0` on every level).
        #[serde(default = "default_continuity_viscosity")]
        viscosity: f64,
    },
}

fn default_clump_margin() -> f64 {
    0.1
}

fn default_continuity_viscosity() -> f64 {
    0.02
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
    /// As `Coarse`, on every level, the finest (and a single-resolution scene's) included
    /// (Khayyer & Gotoh's corrective matrix, CMPS 2011): a settled lattice of one level also
    /// slides towards a staggered arrangement, on which the uncorrected gradient carries the
    /// column's weight with a pressure 2-3 % too low (docs/method-choices.md, "Pressure quality").
    All,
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
    /// Keep it inside the fluid, clamp it on particles flagged free surface: tension in the
    /// bulk (a stretching layer's pressure passes smoothly through 0 instead of being cut to
    /// it), none at the surface, where a pulling surface particle would clump.
    Interior,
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

/// Prescribed motion of a rigid body. A new kind of motion (a piston, a wave maker) is either
/// a plugin that moves an `External` body (`crates/example-plugins`: `piston`), or a new
/// variant here with its `systems::rigid_motion::Kinematics`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub enum Motion {
    /// Does not move (an obstacle).
    Fixed,
    /// Moved by a plugin of the scene, which gives the body its kinematics when it is built
    /// (`RigidBodies::set_kinematics`); its particles are moving walls. A scene with an
    /// `External` body that none of its plugins moves is an error at `Simulation::new`.
    External,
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
    /// How its particles are split into fictitious particles when they meet finer ones
    /// (default `Square`, the paper's `alpha x alpha` pattern).
    #[serde(default)]
    pub layout: crate::components::FictitiousLayout,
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
        /// The point, m: inside the tank or on one of its inner faces (a wall sensor sits on
        /// the face, `x = tank.width_m` for the right wall).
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
        let mut scene = scene;
        for o in overrides {
            text = crate::overrides::apply(&text, o).map_err(|message| SceneError { place: shown.clone(), message })?;
            // Parsed after each, so that a failure names the override that caused it.
            scene = Scene::from_ron(&text).map_err(|e| SceneError { place: format!("{shown}: --set {o}"), message: e.message })?;
        }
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

    /// The fictitious layout of `level`'s particles (level 0, never split: `Square`).
    pub fn layout(&self, level: u8) -> crate::components::FictitiousLayout {
        if level == 0 { Default::default() } else { self.levels[level as usize - 1].layout }
    }

    /// Top of the highest fluid block, m (0 without fluid): the water's depth or column
    /// height `H` of the shipped scenes.
    pub fn fluid_top_m(&self) -> f64 {
        self.fluid.iter().map(|b| b.max_m.1).fold(0.0, f64::max)
    }

    /// Spacing of `level` over `l0` (1 for level 0).
    pub fn spacing_ratio(&self, level: u8) -> u32 {
        if level == 0 { 1 } else { self.levels[level as usize - 1].spacing_ratio }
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
        invalid("free_surface_beta: 0.99", "free_surface_beta: 0.99, free_surface_asymmetry: 1.0", "numerics.free_surface_asymmetry");
        invalid("free_surface_beta: 0.99", "free_surface_beta: 0.99, free_surface_asymmetry: -0.1", "numerics.free_surface_asymmetry");
        invalid("courant: 0.5", "courant: 0.0", "numerics.courant");
        invalid("courant: 0.5", "courant: 1.01", "numerics.courant");
        invalid("courant: 0.5", "courant: 0.55", "numerics.courant");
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
