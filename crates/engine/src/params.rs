//! Resources: the method's parameters, the clock and the domain.

use crate::kernel::lattice_constants;
use crate::scene::{
    CoarseSplit, Collision, DensityModel, FictitiousPressure, GradientCorrection, InterfaceForces, MAX_LEVELS, NegativePressure,
    PressureGradientForm, Scene,
};
use bevy_ecs::prelude::*;
use glam::DVec2;

/// Exponent `gamma` of the equation of state (paper Eq. 7).
pub const GAMMA: f64 = 7.0;

/// Number of space dimensions `d`.
pub const DIM: f64 = 2.0;

/// Explicit viscous time-step limit `dt <= VISCOUS_DT_FACTOR * l0^2 / nu` (the usual bound of
/// explicit particle methods; only used when the scene has viscosity).
pub const VISCOUS_DT_FACTOR: f64 = 0.125;

/// The method's parameters, fixed for a run. Built from the scene by [`MpsParams::from_scene`].
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct MpsParams {
    /// Initial particle spacing `l0`, m (the smallest spacing of the domain).
    pub l0: f64,
    /// Kernel radius `re`, m.
    pub re: f64,
    /// Reference number density `n0` of the square lattice (dimensionless).
    pub n0: f64,
    /// Laplacian constant `lambda`, m^2.
    pub lambda: f64,
    /// Free-surface parameter `beta`.
    pub beta: f64,
    /// The arrangement test of the free surface (`Numerics::free_surface_asymmetry`; 0: off).
    pub asymmetry: f64,
    /// Courant number `Cr`.
    pub courant: f64,
    /// Numerical sound speed `c`, m/s.
    pub sound_speed: f64,
    /// Gravity, m/s^2.
    pub gravity: DVec2,
    /// Reference density `rho0`, kg/m^3.
    pub rho0: f64,
    /// Kinematic viscosity `nu`, m^2/s.
    pub nu: f64,
    /// Negative-pressure treatment of the equation of state.
    pub negative_pressure: NegativePressure,
    /// Pair term of the pressure gradient.
    pub pressure_gradient: PressureGradientForm,
    /// Gravity ramp time, s (0: full gravity from the start).
    pub gravity_ramp: f64,
    /// Collision model, if any.
    pub collision: Option<Collision>,
    /// Pressure of fictitious particles.
    pub fictitious_pressure: FictitiousPressure,
    /// Pair forces between scales.
    pub interface_forces: InterfaceForces,
    /// When coarse particles are split.
    pub coarse_split: CoarseSplit,
    /// Correction of the coarse levels' pressure gradient.
    pub gradient_correction: GradientCorrection,
    /// How the levels share the time step.
    pub time_stepping: crate::scene::TimeStepping,
    /// What the equation of state reads: `n*` (the paper) or a density evolved by continuity.
    pub density: DensityModel,
    /// When the neighbour search sorts the particles again.
    pub binning: crate::scene::Binning,
    /// Number of resolution levels (1: single resolution).
    pub levels: usize,
    /// Spacing of each level over `l0` (entries past `levels` unused).
    pub spacing_ratio: [u32; MAX_LEVELS],
}

impl MpsParams {
    /// Parameters of a (validated) scene.
    pub fn from_scene(scene: &Scene) -> Self {
        let n = &scene.numerics;
        let lattice = lattice_constants(n.kernel_ratio);
        Self {
            l0: n.spacing_m,
            re: n.spacing_m * n.kernel_ratio,
            n0: lattice.n0,
            lambda: lattice.lambda_over_l0_sq * n.spacing_m * n.spacing_m,
            beta: n.free_surface_beta,
            asymmetry: n.free_surface_asymmetry,
            courant: n.courant,
            sound_speed: n.sound_speed_m_s,
            gravity: DVec2::new(n.gravity_m_s2.0, n.gravity_m_s2.1),
            rho0: n.density_kg_m3,
            nu: n.kinematic_viscosity_m2_s,
            negative_pressure: n.negative_pressure,
            pressure_gradient: n.pressure_gradient,
            gravity_ramp: n.gravity_ramp_s,
            collision: n.collision,
            fictitious_pressure: n.fictitious_pressure,
            interface_forces: n.interface_forces,
            coarse_split: n.coarse_split,
            gradient_correction: n.gradient_correction,
            time_stepping: n.time_stepping,
            density: n.density,
            binning: n.binning,
            levels: scene.levels.len() + 1,
            spacing_ratio: std::array::from_fn(|k| if k <= scene.levels.len() { scene.spacing_ratio(k as u8) } else { 0 }),
        }
    }

    /// Spacing of `level`, m.
    #[inline]
    pub fn spacing(&self, level: u8) -> f64 {
        self.l0 * self.spacing_ratio[level as usize] as f64
    }

    /// Kernel radius of every level, m, finest first.
    pub fn kernel_radii(&self) -> Vec<f64> {
        (0..self.levels).map(|k| if k == 0 { self.re } else { self.spacing(k as u8) * self.re / self.l0 }).collect()
    }

    /// Gravity at time `t`: full after the ramp, `g (1 - cos(pi t / T)) / 2` during it (smooth,
    /// so the load rises without a jerk).
    pub fn gravity_at(&self, t: f64) -> DVec2 {
        if t >= self.gravity_ramp { self.gravity } else { self.gravity * (0.5 * (1.0 - (std::f64::consts::PI * t / self.gravity_ramp).cos())) }
    }

    /// Time step for the largest fluid speed `u_max` (METHOD.md sec. 1):
    /// `dt = Cr l0 / max(c, u_max)`, and at most `0.125 l0^2 / nu` with viscosity.
    pub fn time_step(&self, u_max: f64) -> f64 {
        let mut dt = self.courant * self.l0 / self.sound_speed.max(u_max);
        if self.nu > 0.0 {
            dt = dt.min(VISCOUS_DT_FACTOR * self.l0 * self.l0 / self.nu);
        }
        dt
    }
}

/// Simulated time and step counter.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct SimClock {
    /// Simulated time at the start of the next step, s.
    pub time: f64,
    /// Time step of the next step, s.
    pub dt: f64,
    /// Steps completed.
    pub step: u64,
}

/// The box particles must stay in: the tank's outer boundary with headroom above. A fluid
/// particle outside it stops the run.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower-left corner, m.
    pub min: DVec2,
    /// Upper-right corner, m.
    pub max: DVec2,
    /// The tank's slope, if it has one (for the run-up probe and the wall guard).
    pub slope: Option<crate::scene::Slope>,
    /// The slope's `(sin, cos)` of its angle, computed once (the wall guard checks every fluid
    /// particle every step).
    pub slope_sin_cos: Option<(f64, f64)>,
    /// Inner width of the tank, m (the inner faces are `x = 0`, `x = inner_width`, `y = 0`).
    pub inner_width: f64,
    /// Height of the side walls and the slope, m: above it a particle passes over, not through.
    pub wall_height: f64,
    /// How far past an inner face a fluid particle may be before it counts as through the wall,
    /// m (one spacing: the first wall layer sits half a spacing out).
    pub wall_tolerance: f64,
}

impl Domain {
    /// The wall a fluid particle at `p` has passed through, if any.
    pub fn through_wall(&self, p: DVec2) -> Option<&'static str> {
        let tol = self.wall_tolerance;
        let below_top = p.y <= self.wall_height;
        if p.y < -tol && p.x >= -tol && p.x <= self.inner_width + tol {
            Some("bottom")
        } else if p.x < -tol && below_top {
            Some("left wall")
        } else if p.x > self.inner_width + tol && below_top {
            Some("right wall")
        } else if below_top && self.slope.zip(self.slope_sin_cos).is_some_and(|(sl, sc)| sl.depth_below_with(sc, p.x, p.y) > tol) {
            Some("slope")
        } else {
            None
        }
    }

    /// Whether `p` is certainly through no wall: within the inner faces (with the tolerance)
    /// and not more than the tolerance below the slope, if any. A quick test before
    /// [`Domain::through_wall`], which decides for the rest (every point it passes,
    /// `through_wall` passes too: the same comparisons without the wall height's).
    #[inline]
    pub fn clear_of_walls(&self, p: DVec2) -> bool {
        let tol = self.wall_tolerance;
        let above_slope = self.slope.zip(self.slope_sin_cos).is_none_or(|(sl, sc)| sl.depth_below_with(sc, p.x, p.y) <= tol);
        above_slope & (p.x >= -tol) & (p.x <= self.inner_width + tol) & (p.y >= -tol)
    }

    /// Whether `p` is inside (boundary included).
    #[inline]
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
}
