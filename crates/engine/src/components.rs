//! Per-particle components. Every particle is one entity with all of these; its [`Role`] and
//! [`Level`] are set at spawn and never change, so the archetype stays the same all run long
//! (no markers added or removed per step).

use bevy_ecs::prelude::*;
use glam::DVec2;

/// Position of the particle centre, m.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Position(pub DVec2);

/// Velocity, m/s.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Velocity(pub DVec2);

/// Pressure from the equation of state, Pa (0 on free-surface particles).
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Pressure(pub f64);

/// Particle number density `n*` of the last step (paper Eq. 3), dimensionless.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct NumberDensity(pub f64);

/// Free-surface flag of the last step (paper Eq. 8).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FreeSurface(pub bool);

/// Resolution level: 0 is the finest spacing `l0`. Multi-resolution scenes (issue 3) add
/// coarser levels; a single-resolution scene has every particle on level 0.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Level(pub u8);

/// What a particle does in the step (paper sec. 2.5).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// Moves with the flow; has pressure and takes part in every term.
    Fluid,
    /// First layer of a fixed wall: its pressure comes from the same equation of state and
    /// pushes the fluid back; it does not move.
    Wall,
    /// Outer layers of a fixed wall: take part in number density only, so that a fluid particle
    /// at the wall is not mistaken for a free-surface one.
    Ghost,
    /// First layer of a moving rigid body (issue 4): like [`Role::Wall`], but moves with the
    /// body's prescribed velocity.
    MovingWall,
    /// Outer layers of a moving rigid body, like [`Role::Ghost`].
    MovingGhost,
}

impl Role {
    /// All roles, in the order counts are reported.
    pub const ALL: [Role; 5] = [Role::Fluid, Role::Wall, Role::Ghost, Role::MovingWall, Role::MovingGhost];

    /// The role's number in files (checkpoints, VTK's `role` field): its place in [`Role::ALL`],
    /// 0 fluid, 1 wall, 2 ghost, 3 moving wall, 4 moving ghost.
    pub fn code(self) -> u8 {
        match self {
            Role::Fluid => 0,
            Role::Wall => 1,
            Role::Ghost => 2,
            Role::MovingWall => 3,
            Role::MovingGhost => 4,
        }
    }

    /// Whether the particle has a pressure (fluid and first wall layer).
    #[inline]
    pub fn has_pressure(self) -> bool {
        matches!(self, Role::Fluid | Role::Wall | Role::MovingWall)
    }

    /// Whether the particle is a ghost (number density only).
    #[inline]
    pub fn is_ghost(self) -> bool {
        matches!(self, Role::Ghost | Role::MovingGhost)
    }

    /// Lower-case name, as used in reports and files.
    pub fn name(self) -> &'static str {
        match self {
            Role::Fluid => "fluid",
            Role::Wall => "wall",
            Role::Ghost => "ghost",
            Role::MovingWall => "moving_wall",
            Role::MovingGhost => "moving_ghost",
        }
    }
}

/// What a particle keeps between the evaluations of its level with per-level time steps
/// (`TimeStepping::PerLevel`; only those scenes' particles have it): its pressure gradient,
/// Pa/m, applied again on the steps it does not evaluate, and its gradient-correction matrix,
/// which its neighbours' pair terms use.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct HeldTerms {
    /// Pressure gradient of the last evaluation, Pa/m.
    pub grad_p: DVec2,
    /// Gradient-correction matrix of the last evaluation (identity where not corrected).
    pub correction: glam::DMat2,
}

impl Default for HeldTerms {
    fn default() -> Self {
        Self { grad_p: DVec2::ZERO, correction: glam::DMat2::IDENTITY }
    }
}

/// Everything a particle is spawned with.
#[derive(Bundle, Clone, Copy, Debug)]
pub struct ParticleBundle {
    /// Position, m.
    pub position: Position,
    /// Velocity, m/s.
    pub velocity: Velocity,
    /// Pressure, Pa.
    pub pressure: Pressure,
    /// Number density.
    pub number_density: NumberDensity,
    /// Free-surface flag.
    pub free_surface: FreeSurface,
    /// Resolution level.
    pub level: Level,
    /// Role in the step.
    pub role: Role,
}

impl ParticleBundle {
    /// A particle at rest at `position` with `role`, on level 0.
    pub fn at_rest(position: DVec2, role: Role) -> Self {
        Self {
            position: Position(position),
            velocity: Velocity(DVec2::ZERO),
            pressure: Pressure(0.0),
            number_density: NumberDensity(0.0),
            free_surface: FreeSurface(false),
            level: Level(0),
            role,
        }
    }
}
