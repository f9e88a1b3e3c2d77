//! Density by the continuity equation (`DensityModel::Continuity`, not in the paper): each
//! particle carries a density `rho_i` (the [`Density`] component; walls and ghosts keep their
//! starting one, which nothing reads), a fluid particle's advanced every step by
//!
//! `d rho_i / dt = -rho_i div(u)_i + delta c s_i lap(rho - rho_H)_i`
//!
//! - `div(u)_i = d/n0 sum_j (u_j - u_i) . g_ij`, the MPS divergence with the gradient's pair
//!   factor `g_ij` (`r_ij w_ij / r_ij^2`, or the multi-resolution pair's sum over its fictitious
//!   particles), over every neighbour, ghosts included (they move with their wall);
//! - the diffusive term of delta-SPH (Molteni & Colagrossi 2009), written with the MPS
//!   Laplacian `2d/(lambda_s n0) sum_j (.) w_ij` at the pair's scale `s_i` (`lambda` scales
//!   with `s^2`), on the departure from the hydrostatic difference `rho0 g . (r_j - r_i) / c^2`
//!   (Fourtakis et al., the "DDT" of DualSPHysics), so that a column at rest is not diffused
//!   towards uniform density; between fluid particles only.
//!
//! The update runs after the pressure correction, with `u^{n+1}`: a particle's whole move of
//! the step is `dt u^{n+1}`, and the density follows it. (With the predicted `u*` instead, a
//! column at rest compresses its bottom row every step by the free fall of the prediction,
//! and settles 24 % over hydrostatics there.) The equation of state then reads `rho / rho0`
//! where the paper reads `n* / n0` ([`crate::systems::equation_of_state`]); walls take their
//! pressure from the fluid beside them ([`wall_pressure_from_fluid`]). The number density `n*`
//! is still computed: it gives the pair list, the split decisions, the free-surface flag and
//! the clump floor of the pressure. Why and what it measures: docs/method-choices.md,
//! "Pressure quality".

use crate::components::{Density, Role};
use crate::neighbours::{BLOCK, PairBlock, PairList, ParticleTable, walk_in_binning_order};
use crate::params::{DIM, MpsParams, SimClock};
use crate::scene::{DensityModel, Scene};
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// Per-slot density of the step's end and velocity change of the artificial viscosity, reused
/// between steps.
#[derive(Resource, Default)]
pub struct ContinuityScratch(Vec<f64>, Vec<DVec2>);

/// Stage 1, after the binning: the particles' densities into the table, in slot order.
pub fn gather_density(particles: Query<(Entity, &Density)>, mut table: ResMut<ParticleTable>) {
    let t = &mut *table;
    let n = t.len();
    t.rho.resize(n, 0.0);
    let mut rho = std::mem::take(&mut t.rho);
    if !walk_in_binning_order(&t.slot_of_query, &t.entity_of_query, particles.iter().map(|(e, d)| (e, d.0)), |s, d| rho[s] = d) {
        for (r, e) in rho.iter_mut().zip(&t.entity) {
            *r = particles.get(*e).map_or(0.0, |(_, d)| d.0);
        }
    }
    t.rho = rho;
}

/// Stage 7, after the write-back: the advanced densities back into the components.
pub fn write_back_density(table: Res<ParticleTable>, mut particles: Query<(Entity, &mut Density)>) {
    if !walk_in_binning_order(&table.slot_of_query, &table.entity_of_query, particles.iter_mut(), |s, mut d| {
        d.bypass_change_detection().0 = table.rho[s]
    }) {
        for s in 0..table.len() {
            if let Ok((_, mut d)) = particles.get_mut(table.entity[s]) {
                d.0 = table.rho[s];
            }
        }
    }
}

/// The gradient's pair factor `g_ij` of pair entry `e` of `blk` for the slot at `xi`: the stored
/// one in a multi-resolution scene, `r_ij w_ij / r_ij^2` otherwise.
#[inline]
pub(crate) fn pair_factor(blk: &PairBlock, e: usize, pos: &[DVec2], xi: DVec2, multi: bool) -> DVec2 {
    if multi {
        blk.g[e]
    } else {
        let r = pos[blk.j[e] as usize] - xi;
        r * (blk.w[e] / r.length_squared())
    }
}

/// The spacing slot `i`'s pair terms were evaluated at this step, m: `l0`, or its scale
/// level's in a multi-resolution scene.
#[inline]
fn pair_spacing(params: &MpsParams, t: &ParticleTable, i: usize, multi: bool) -> f64 {
    if multi { params.spacing(t.scale_level[i]) } else { params.l0 }
}

/// Advances every fluid slot's density over the step's `dt` (module docs). Walls and ghosts
/// keep theirs: a wall's pressure comes from its fluid ([`wall_pressure_from_fluid`]), and
/// the diffusive term is between fluid particles, so no one reads it.
pub fn continuity_density(
    params: Res<MpsParams>,
    clock: Res<SimClock>,
    pairs: Res<PairList>,
    mut scratch: ResMut<ContinuityScratch>,
    mut table: ResMut<ParticleTable>,
) {
    let DensityModel::Continuity { diffusion, .. } = params.density else { return };
    let dt = clock.dt;
    let c = params.sound_speed;
    let div_scale = DIM / params.n0;
    // The hydrostatic density difference per metre along r_j - r_i: rho0 g / c^2.
    let hydro = params.gravity_at(clock.time) * (params.rho0 / (c * c));
    let t = &*table;
    let (pos, vel, role, rho) = (&t.pos, &t.vel, &t.role, &t.rho);
    let multi = !t.scale_level.is_empty();
    let out = &mut scratch.0;
    out.resize(t.len(), 0.0);
    out.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, r_new) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            if role[i] != Role::Fluid {
                *r_new = rho[i];
                continue;
            }
            let (a, b) = (blk.offsets[k] as usize, blk.offsets[k + 1] as usize);
            let (xi, ui) = (pos[i], vel[i]);
            let mut div = 0.0;
            let mut lap = 0.0;
            for e in a..b {
                let j = blk.j[e] as usize;
                div += (vel[j] - ui).dot(pair_factor(blk, e, pos, xi, multi));
                if role[j] == Role::Fluid {
                    lap += (rho[j] - rho[i] - hydro.dot(pos[j] - xi)) * blk.w[e];
                }
            }
            div *= div_scale;
            let s = pair_spacing(&params, t, i, multi);
            let lambda = params.lambda * (s / params.l0).powi(2);
            let diffusive = diffusion * c * s * 2.0 * DIM / (lambda * params.n0) * lap;
            *r_new = rho[i] + dt * (-rho[i] * div + diffusive);
        }
    });
    let t = &mut *table;
    t.rho.copy_from_slice(out);
}

/// The density a particle at `x` starts with: hydrostatic under the gravity of `t = 0` (none
/// with a gravity ramp), `rho0 (1 + rho0 |g| depth / B)^(1/gamma)`, `B = rho0 c^2 / gamma`, for
/// the depth below the top of the fluid blocks within a kernel radius of it (0 for a particle
/// with none: it starts at `rho0`).
pub fn initial_density(scene: &Scene, params: &MpsParams, x: DVec2) -> f64 {
    let g = params.gravity_at(0.0).length();
    let re = params.kernel_radii().last().copied().unwrap_or(params.re);
    let depth = scene
        .fluid
        .iter()
        .filter(|b| {
            let (lo, hi) = (DVec2::new(b.min_m.0, b.min_m.1), DVec2::new(b.max_m.0, b.max_m.1));
            (x.clamp(lo, hi) - x).length() <= re
        })
        .map(|b| b.max_m.1 - x.y)
        .fold(0.0, f64::max);
    let b = params.rho0 * params.sound_speed * params.sound_speed / crate::params::GAMMA;
    params.rho0 * (1.0 + params.rho0 * g * depth / b).powf(1.0 / crate::params::GAMMA)
}

/// Wall pressure from the fluid beside it (Adami, Hu & Adams 2012, as in their SPH walls):
/// `P_w = sum_f (P_f + rho0 g . (r_w - r_f)) w_wf / sum_f w_wf` over the wall particle's fluid
/// neighbours (0 with none; not below 0 unless `NegativePressure::Keep`), so that the wall
/// continues the fluid's pressure field instead of reading a density of its own, which in
/// still water stands the first fluid row off the wall by a third of a spacing and loads it
/// 5 % above hydrostatics (docs/method-choices.md, "Pressure quality"). A moving body's
/// acceleration is not added to `g` (the landslide's is a small fraction of it).
pub fn wall_pressure_from_fluid(params: Res<MpsParams>, clock: Res<SimClock>, pairs: Res<PairList>, mut table: ResMut<ParticleTable>) {
    let g = params.gravity_at(clock.time) * params.rho0;
    // No tension at walls unless the scene keeps it everywhere.
    let clamp = params.negative_pressure != crate::scene::NegativePressure::Keep;
    let t = &mut *table;
    let (pos, role) = (&t.pos, &t.role);
    let p_fluid = &t.p;
    let walls: Vec<(usize, f64)> = pairs
        .blocks
        .par_iter()
        .flat_map_iter(|blk| {
            (0..blk.offsets.len() - 1).filter_map(move |k| {
                let i = blk.first + k;
                if !matches!(role[i], Role::Wall | Role::MovingWall) {
                    return None;
                }
                let (js, ws) = blk.of(k);
                let (mut sum, mut weight) = (0.0, 0.0);
                for (j, w) in js.iter().zip(ws) {
                    let j = *j as usize;
                    if role[j] == Role::Fluid {
                        sum += (p_fluid[j] + g.dot(pos[i] - pos[j])) * w;
                        weight += w;
                    }
                }
                let p = if weight > 0.0 { sum / weight } else { 0.0 };
                Some((i, if clamp { p.max(0.0) } else { p }))
            })
        })
        .collect();
    for (i, p) in walls {
        t.p[i] = p;
    }
}

/// Artificial viscosity on the compression of pairs (the momentum part of delta-SPH,
/// Monaghan's form, Antuono et al. 2010): `du_i/dt = alpha c l0 d/n0 sum_j pi_ij g_ij`,
/// `pi_ij = (u_j - u_i) . r_ij / r_ij^2`, over the pressured neighbours, after the pressure
/// correction, moving the particle as the correction does (`r += dt du`). It damps the
/// acoustic waves that the carried density no longer forgets from step to step (the
/// number-density pressure is rebuilt from the positions every step): without it still water
/// rings at +-5 % of `rho g h` for the whole run. A pair that approaches is pushed apart, one
/// that separates held together, equally and oppositely in momentum (`g_ji = -g_ij` in one
/// level; across scales `m_i g_ij = -m_j g_ji` with the balanced interface forces).
///
/// The length is the finest spacing `l0` on every level (a choice of ours: the paper has no
/// such term). The viscosity it models, about `alpha c l0`, is a numerical one that vanishes
/// as the spacing does; with each pair's own spacing a coarse level carried 2 or 4 times the
/// single-resolution run's, and the paper dam break's multi-resolution front fell behind
/// single resolution's steadily as the coarse block collapsed (0.070 in `Z` at 0.26 s, 0.059
/// with `l0`; docs/method-choices.md, "Pressure quality"). It is the same on both sides of a
/// pair, as momentum asks. (The diffusive term keeps each particle's own scale: with `l0`
/// there too, a level four times coarser blew up at the impact, tests/hard_cases.rs.)
pub fn artificial_viscosity(
    params: Res<MpsParams>,
    clock: Res<SimClock>,
    pairs: Res<PairList>,
    mut scratch: ResMut<ContinuityScratch>,
    mut table: ResMut<ParticleTable>,
) {
    let DensityModel::Continuity { viscosity, .. } = params.density else { return };
    if viscosity == 0.0 {
        return;
    }
    let dt = clock.dt;
    // `... / n0 * l0`: one level's figures the same bits as with the spacing applied last.
    let scale = viscosity * params.sound_speed * DIM / params.n0 * params.l0;
    let t = &*table;
    let (pos, vel, role) = (&t.pos, &t.vel, &t.role);
    let multi = !t.scale_level.is_empty();
    let dv = &mut scratch.1;
    dv.resize(t.len(), DVec2::ZERO);
    dv.par_chunks_mut(BLOCK).zip(pairs.blocks.par_iter()).for_each(|(out, blk)| {
        for (k, o) in out.iter_mut().enumerate() {
            let i = blk.first + k;
            *o = DVec2::ZERO;
            if role[i] != Role::Fluid {
                continue;
            }
            let (a, b) = (blk.offsets[k] as usize, blk.offsets[k + 1] as usize);
            let (xi, ui) = (pos[i], vel[i]);
            // The wall's normal as the particle sees it: the weighted direction of its wall
            // neighbours (zero away from walls; its sign does not matter below).
            let mut towards_wall = DVec2::ZERO;
            for e in a..b {
                let j = blk.j[e] as usize;
                if matches!(role[j], Role::Wall | Role::MovingWall) {
                    towards_wall += (pos[j] - xi) * blk.w[e];
                }
            }
            let normal = towards_wall.normalize_or_zero();
            let mut sum = DVec2::ZERO;
            for e in a..b {
                let j = blk.j[e] as usize;
                if role[j].is_ghost() {
                    continue;
                }
                let r = pos[j] - xi;
                let g = pair_factor(blk, e, pos, xi, multi);
                let du = vel[j] - ui;
                // A wall pair damps the motion across the wall only: sliding along it is free
                // (with the whole relative velocity the floor drags the front back, 0.28 in Z
                // at 0.25 s of the paper dam break).
                let du = if role[j] == Role::Fluid { du } else { normal * du.dot(normal) };
                sum += g * (du.dot(r) / r.length_squared());
            }
            *o = sum * (scale * dt);
        }
    });
    let t = &mut *table;
    for ((u, x), d) in t.vel.iter_mut().zip(t.pos.iter_mut()).zip(dv.iter()) {
        *u += *d;
        *x += *d * dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::scene::tests_support::SMALL;

    fn continuity_small() -> Scene {
        let text = SMALL.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, density: Continuity(diffusion: 0.1),");
        let s = Scene::from_ron(&text).unwrap();
        s.validate().unwrap();
        s
    }

    #[test]
    fn the_start_is_hydrostatic_and_the_walls_continue_it() {
        // SMALL: a 10 cm block in a 20 cm tank, c = 10 m/s. A fluid particle's density is the
        // Tait law's for rho0 g (h - y); a wall particle's pressure is the fluid's beside it
        // plus rho0 g across the gap, i.e. hydrostatic at its own height, to the accuracy of the
        // linear extrapolation over one spacing.
        let scene = continuity_small();
        let sim = Simulation::new(&scene, 1).unwrap();
        let p = sim.params();
        let rho_g = p.rho0 * 9.81;
        let t = sim.world().resource::<ParticleTable>();
        let mut walls = 0;
        for i in 0..t.len() {
            let (x, depth) = (t.pos[i], 0.1 - t.pos[i].y);
            match t.role[i] {
                Role::Fluid => {
                    assert!((t.p[i] - rho_g * depth).abs() < 1e-9 * rho_g, "fluid at {x}: {} Pa against {}", t.p[i], rho_g * depth);
                }
                // The floor under the block, away from its open side.
                Role::Wall if x.y < 0.0 && x.x > 0.0 && x.x < 0.08 => {
                    let p_h = rho_g * depth;
                    assert!((t.p[i] / p_h - 1.0).abs() < 0.01, "floor at {x}: {} Pa against {p_h}", t.p[i]);
                    walls += 1;
                }
                _ => {}
            }
        }
        assert!(walls >= 7);
        // No fluid block near it: a particle starts at rho0.
        assert_eq!(initial_density(&scene, &p, DVec2::new(0.19, 0.15)), p.rho0);
    }

    #[test]
    fn the_water_away_from_the_open_side_stays_hydrostatic_in_its_first_step() {
        // One step from the hydrostatic start. SMALL's block stands free on its right side,
        // which starts to fall; the water in the block's lower-left quarter, beyond the reach
        // of that side's first step, does not move, and its density changes only by the
        // round-off and gravity's one-step fall against the floor: far below the 1 % that the
        // paper's n* ripples by.
        use crate::components::Position;
        let scene = continuity_small();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        let sample = |sim: &mut Simulation| -> Vec<f64> {
            let w = sim.world_mut();
            w.query::<(&Density, &Position, &Role)>()
                .iter(w)
                .filter(|(_, x, r)| **r == Role::Fluid && x.0.x < 0.05 && x.0.y < 0.05)
                .map(|(d, _, _)| d.0)
                .collect()
        };
        let before = sample(&mut sim);
        sim.step().unwrap();
        let after = sample(&mut sim);
        assert_eq!(before.len(), 25);
        let rho0 = sim.params().rho0;
        let worst = before.iter().zip(&after).map(|(a, b)| (a - b).abs() / rho0).fold(0.0, f64::max);
        assert!(worst < 1e-5, "density changed by {worst} of rho0 in one step");
    }

    /// A fine left half and a coarse right half of one tank (alpha = 2, blended splits,
    /// balanced interface forces, the continuity model with a strong viscosity), one step in,
    /// so that the pair list holds every kind of pair across the interface.
    fn two_halves_after_one_step() -> Simulation {
        let text = r#"Scene(
            name: "viscosity_interface",
            numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                       sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0,
                       density: Continuity(diffusion: 0.1, viscosity: 0.5), gradient_correction: All,
                       gravity_ramp_s: 0.0, coarse_split: Blended),
            end_time_s: 0.1,
            tank: (width_m: 0.96, height_m: 0.6),
            levels: [(spacing_ratio: 2)],
            fluid: [
                (min_m: (0.0, 0.0), max_m: (0.48, 0.6)),
                (min_m: (0.48, 0.0), max_m: (0.96, 0.6), level: 1),
            ],
        )"#;
        let scene = Scene::from_ron(text).unwrap();
        scene.validate().unwrap();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        sim.step().unwrap();
        sim
    }

    #[test]
    fn the_viscosity_conserves_momentum_across_scales() {
        // `two_halves_after_one_step`: every kind of pair across the interface (fine-coarse,
        // split-unsplit, blended) is in the pair list. The fluid away from the walls
        // (and within 0.2 m of the interface) is given a velocity field and the rest none, so
        // that no wall pair acts; the viscosity's velocity changes, weighted by the particles'
        // masses (spacing^2), must then sum to zero: to round-off, 1e-12 of their sum of
        // magnitudes. (With each side's own spacing as the viscosity's length instead of one
        // for the pair, the split and unsplit coarse particles exchanged unequal momenta: 6e-4
        // of it, measured; the length is now `l0` for every pair.)
        use bevy_ecs::system::RunSystemOnce;
        let mut sim = two_halves_after_one_step();
        let p = sim.params();
        let world = sim.world_mut();
        let moving = |x: DVec2| (x.x - 0.48).abs() < 0.2 && (0.15..=0.45).contains(&x.y);
        let before: Vec<DVec2> = {
            let mut t = world.resource_mut::<ParticleTable>();
            for i in 0..t.len() {
                let x = t.pos[i];
                t.vel[i] = if t.role[i] == Role::Fluid && moving(x) { DVec2::new((20.0 * x.y).sin(), (17.0 * x.x).cos()) * 0.3 } else { DVec2::ZERO };
            }
            t.vel.clone()
        };
        world.run_system_once(artificial_viscosity).unwrap();
        let t = world.resource::<ParticleTable>();
        let (mut total, mut magnitude, mut across) = (DVec2::ZERO, 0.0, 0);
        for i in 0..t.len() {
            if t.role[i] != Role::Fluid {
                assert_eq!(t.vel[i], before[i]);
                continue;
            }
            let m = p.spacing(t.level[i]).powi(2);
            let dm = (t.vel[i] - before[i]) * m;
            total += dm;
            magnitude += dm.length();
            across += usize::from(!t.single_scale[i]);
        }
        assert!(magnitude > 0.0 && across > 20, "the field must act across the interface ({across} slots)");
        println!("momentum change {:.1e} of its sum of magnitudes", total.length() / magnitude);
        assert!(total.length() < 1e-12 * magnitude, "momentum change {total} against {magnitude}");
    }

    /// The viscosity's length is `l0` on every level, so that a coarse level carries the
    /// viscosity of the fine one (about `alpha c l0`), not twice it: in a shear `u = (k y^2, 0)`,
    /// whose viscous acceleration `nu d2u/dy2` is the same everywhere, the interior coarse
    /// particles (twice the spacing) are accelerated as much as the fine ones. With each
    /// pair's own spacing as the length the ratio was 2 (the multi-resolution dam break's
    /// front then lagged single resolution's, docs/method-choices.md).
    #[test]
    fn the_viscosity_is_the_same_on_every_level() {
        use bevy_ecs::system::RunSystemOnce;
        let mut sim = two_halves_after_one_step();
        let world = sim.world_mut();
        let shear = |x: DVec2| DVec2::new(10.0 * (x.y - 0.3).powi(2), 0.0);
        let before: Vec<DVec2> = {
            let mut t = world.resource_mut::<ParticleTable>();
            for i in 0..t.len() {
                t.vel[i] = if t.role[i] == Role::Fluid { shear(t.pos[i]) } else { DVec2::ZERO };
            }
            t.vel.clone()
        };
        world.run_system_once(artificial_viscosity).unwrap();
        let t = world.resource::<ParticleTable>();
        // Mean change of u_x over the interior of each half: away from the walls, the
        // surface and the interface (each side's kernel off it), all of one scale.
        let mean = |xs: std::ops::Range<f64>, level: u8| {
            let du: Vec<f64> = (0..t.len())
                .filter(|&i| t.role[i] == Role::Fluid && t.level[i] == level && t.single_scale[i])
                .filter(|&i| xs.contains(&t.pos[i].x) && (0.15..0.45).contains(&t.pos[i].y))
                .map(|i| t.vel[i].x - before[i].x)
                .collect();
            assert!(du.len() > 50, "{} interior particles on level {level}", du.len());
            du.iter().sum::<f64>() / du.len() as f64
        };
        let (fine, coarse) = (mean(0.1..0.34, 0), mean(0.62..0.86, 1));
        println!("mean du_x: fine {fine:.3e}, coarse {coarse:.3e}, ratio {:.3}", coarse / fine);
        assert!(fine > 0.0, "the shear must be damped: {fine}");
        assert!((0.8..1.25).contains(&(coarse / fine)), "coarse / fine {:.3}", coarse / fine);
    }

    #[test]
    fn bad_coefficients_are_refused() {
        for (model, says) in [
            ("Continuity(diffusion: 0.6)", "diffusion"),
            ("Continuity(diffusion: 0.1, clump_margin: -1.0)", "clump_margin"),
            ("Continuity(diffusion: 0.1, viscosity: 2.0)", "viscosity"),
        ] {
            let text = SMALL.replace("density_kg_m3: 1000.0,", &format!("density_kg_m3: 1000.0, density: {model},"));
            let e = Scene::from_ron(&text).unwrap().validate().unwrap_err().to_string();
            assert!(e.contains("numerics.density") && e.contains(says), "{e}");
        }
    }
}
