//! Per-particle components. Every particle is one entity with all of these; its [`Role`] and
//! [`Level`] (and [`FictitiousLayout`]) are set at spawn and never change, so the archetype stays the same all run long
//! (no markers added or removed per step).
//!
//! The components are the state a step starts from. What a step computes from it (the number
//! density `n*`, the pressure and the free-surface flag) lives in the cell-sorted table
//! ([`crate::neighbours::ParticleTable`]), where every later term reads it, and a program reads
//! it per particle with [`crate::Simulation::particle_rows`] (copying it back into components
//! at every step was a tenth of the paper dam break's serial part; issue 17). Only per-level
//! time steps keep some of it between steps, in [`HeldTerms`].

use bevy_ecs::prelude::*;
use glam::DVec2;

/// Position of the particle centre, m.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
#[component(summary_tick)]
pub struct Position(pub DVec2);

/// Velocity, m/s.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
#[component(summary_tick)]
pub struct Velocity(pub DVec2);

/// Resolution level: 0 is the finest spacing `l0`. Multi-resolution scenes (issue 3) add
/// coarser levels; a single-resolution scene has every particle on level 0.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
#[component(summary_tick)]
pub struct Level(pub u8);

/// How a particle is split into fictitious particles when it meets finer ones: the
/// host/fictitious layout (paper sec. 3). Set at spawn from its level's `layout` in the scene
/// and never changed. The multi-resolution pair terms read it per particle
/// ([`crate::systems::multi_resolution`]): another pattern is a new variant with its offsets
/// ([`FictitiousLayout::offsets`]) and its reach ([`FictitiousLayout::extent`]); the self terms
/// of Eq. 16 follow from the offsets, and the one shortcut of the pair sums that relies on the
/// square lattice is kept to it.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Deserialize, serde::Serialize)]
pub enum FictitiousLayout {
    /// The paper's: a host `alpha s_f` wide stands for the `alpha x alpha` fictitious particles
    /// of spacing `s_f` of the fine lattice it covers, at offsets `((k + 1/2) - alpha/2) s_f` in
    /// x and in y (Fig. 2).
    #[default]
    Square,
}

impl FictitiousLayout {
    /// Every layout (the self terms are tabulated for each).
    pub const ALL: [FictitiousLayout; 1] = [FictitiousLayout::Square];

    /// Offsets from the host of the fictitious particles of spacing `s_f` of a host `alpha
    /// s_f` wide (`alpha^2` of them for the square).
    #[inline]
    pub fn offsets(self, alpha: u32, s_f: f64) -> impl Iterator<Item = DVec2> {
        match self {
            FictitiousLayout::Square => {
                let half = 0.5 * alpha as f64;
                (0..alpha).flat_map(move |ky| (0..alpha).map(move |kx| DVec2::new((kx as f64 + 0.5 - half) * s_f, (ky as f64 + 0.5 - half) * s_f)))
            }
        }
    }

    /// Distance from a host of spacing `s_host` to its farthest fictitious particle of spacing
    /// `s_f`, m: for the square, half its diagonal less half a fictitious spacing's,
    /// `(s_host - s_f) / sqrt(2)`.
    #[inline]
    pub fn extent(self, s_host: f64, s_f: f64) -> f64 {
        match self {
            FictitiousLayout::Square => (s_host - s_f) * std::f64::consts::FRAC_1_SQRT_2,
        }
    }

    /// The largest [`FictitiousLayout::extent`] of any layout: the reach the split rule and the
    /// candidate search allow for, whatever the layouts of the particles met.
    #[inline]
    pub fn widest_extent(s_host: f64, s_f: f64) -> f64 {
        Self::ALL.iter().map(|l| l.extent(s_host, s_f)).fold(0.0, f64::max)
    }
}

/// What a particle does in the step (paper sec. 2.5).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[component(summary_tick)]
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

/// Density evolved by the continuity equation, kg/m^3 (`DensityModel::Continuity`; only those
/// scenes' particles have it, ghosts included, whose value is never read).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Density(pub f64);

/// What a particle keeps between the evaluations of its level with per-level time steps
/// (`TimeStepping::PerLevel`; only those scenes' particles have it): its pressure gradient,
/// Pa/m, applied again on the steps it does not evaluate, its gradient-correction matrix,
/// which its neighbours' pair terms use, and the number density, pressure and free-surface
/// flag of that evaluation, which its neighbours read on the steps it holds.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct HeldTerms {
    /// Pressure gradient of the last evaluation, Pa/m.
    pub grad_p: DVec2,
    /// Gradient-correction matrix of the last evaluation (identity where not corrected).
    pub correction: glam::DMat2,
    /// Number density `n*` of the last evaluation.
    pub n: f64,
    /// Pressure of the last evaluation, Pa.
    pub p: f64,
    /// Free-surface flag of the last evaluation.
    pub free_surface: bool,
}

impl Default for HeldTerms {
    fn default() -> Self {
        Self { grad_p: DVec2::ZERO, correction: glam::DMat2::IDENTITY, n: 0.0, p: 0.0, free_surface: false }
    }
}

/// Everything a particle is spawned with.
#[derive(Bundle, Clone, Copy, Debug)]
pub struct ParticleBundle {
    /// Position, m.
    pub position: Position,
    /// Velocity, m/s.
    pub velocity: Velocity,
    /// Resolution level.
    pub level: Level,
    /// How it is split into fictitious particles.
    pub layout: FictitiousLayout,
    /// Role in the step.
    pub role: Role,
}

impl ParticleBundle {
    /// A particle at rest at `position` with `role`, on level 0.
    pub fn at_rest(position: DVec2, role: Role) -> Self {
        Self { position: Position(position), velocity: Velocity(DVec2::ZERO), level: Level(0), layout: FictitiousLayout::Square, role }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layout_centres_its_fictitious_particles_on_the_host_within_its_extent() {
        // Bound: round-off. The split rule and the candidate search trust `extent` as the
        // farthest fictitious particle (a smaller value would lose pairs), and Eqs. 9-16 put
        // the host at the fictitious particles' centroid.
        for layout in FictitiousLayout::ALL {
            for alpha in 2..=6u32 {
                let s_f = 0.01;
                let offs: Vec<DVec2> = layout.offsets(alpha, s_f).collect();
                assert_eq!(offs.len(), (alpha * alpha) as usize, "{layout:?} alpha {alpha}");
                let centroid = offs.iter().copied().sum::<DVec2>() / offs.len() as f64;
                assert!(centroid.length() < 1e-15, "{layout:?} alpha {alpha}: centroid {centroid}");
                let far = offs.iter().map(|o| o.length()).fold(0.0, f64::max);
                let extent = layout.extent(alpha as f64 * s_f, s_f);
                assert!((far - extent).abs() < 1e-15, "{layout:?} alpha {alpha}: farthest {far}, extent {extent}");
                assert!(FictitiousLayout::widest_extent(alpha as f64 * s_f, s_f) >= extent);
            }
        }
    }
}
