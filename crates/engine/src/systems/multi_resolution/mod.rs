//! Multi-resolution interactions (paper sec. 3, Eqs. 9-16): number density and pressure
//! gradient between particles of different sizes, by splitting the larger particle of a pair
//! into fictitious particles of the smaller size.
//!
//! A particle of spacing `s` split to spacing `s_f` (`alpha = s / s_f`, an integer) stands for
//! `alpha^2` fictitious particles at offsets `((k + 1/2) - alpha/2) s_f` in x and in y around it:
//! the fine lattice that it covers. They carry the host's state and are never stored.
//!
//! For a reference particle `i` of spacing `s_i`:
//!
//! - **`s_f(i)`** is the smallest spacing among `i` and the finer particles within `i`'s own
//!   kernel radius `re_i` (the paper's "neighbours"), or within `re_f + (s_i - s_f)/sqrt(2)`,
//!   the largest host distance at which a fictitious particle of `i` is within the finer
//!   kernel, where that is larger. With `coarse_split: Always` it is the finest spacing for
//!   every particle.
//! - **Not split** (`s_f = s_i`): a neighbour of the same size interacts through the standard
//!   kernel (scenarios 1 and 2, Eqs. 13 and 14); a larger neighbour `j` through the **sum** over
//!   its fictitious particles, `w3 = sum_m w(|r_m - r_i|, re_i)` (scenario 3, Eq. 9; Eq. 12).
//! - **Split** (`s_f < s_i`, scenario 4): `i` is split to `s_f` and so is every neighbour larger
//!   than `s_f`; a pair term is the **mean** over `i`'s fictitious particles of the sum over the
//!   neighbour's, `w4 = (1/alpha_i^2) sum_k sum_m w(|r_m - r_k|, re_f)` (Eq. 10 for a small
//!   neighbour, Eq. 11 for a large one), and `n_i` adds the self term of Eq. 16,
//!   `(1/alpha_i^2) sum_k sum_{m != k} w(|r_m - r_k|, re_f)` (Eq. 15).
//! - The **pressure gradient** (sec. 3.3) multiplies each kernel term by its own
//!   `(r_m - r_k) / |r_m - r_k|^2` and by the pair's pressure factor (`P_j - Phat_i` or
//!   `P_i + P_j`, with the hosts' pressures), with the same `d / n0`. The geometric part
//!   `g_ij = (1/alpha_i^2) sum r_mk w / r_mk^2` is stored with the pair; the self term's
//!   gradient vanishes by symmetry.
//!
//! - **Gradient correction** (`GradientCorrection::Coarse`, not in the paper): the gain of a
//!   particle's gradient on a linear field, `B_i = (d/n0) sum r_mk (x) r_mk w / r_mk^2` over the
//!   same fictitious pairs (with Eq. 16's self pairs, so that `B_i = I` on any lattice), is
//!   accumulated with the pair terms; a coarse fluid particle away from the free surface
//!   multiplies its side of every pair term by `C_i = B_i^-1` ([`gradient_correction_matrix`]),
//!   `(P_i C_i + P_j C_j) g_ij` in the symmetric form, so that pair forces stay equal and
//!   opposite.
//!
//! With more than two levels, each pair interacts at the scale `s_f(i)`, so a level meets a
//! level two steps finer through the splitting to the finer one, as two levels do. Wall and
//! ghost particles are on the finest level unless `tank.coarse_walls` puts them on a coarser
//! one; they take part in the pair terms as fluid particles of their level do.
//!
//! **Evaluation** (issue 13; the sums above, bitwise as they were): the split decisions are
//! taken in one pass before the pair terms ([`Scan::decide`]); a block of cells with no
//! particle of a level is skipped after four look-ups in the grid's per-level summed-area
//! table ([`CellGrid::any_in_block`]), so that a coarse particle far from finer ones does not
//! scan for them; two unsplit particles of one scale take the standard kernel straight into
//! the pair arrays, and a slot whose neighbourhood holds nothing else takes it in a loop of its
//! own ([`Scan::plain`]), which also says whether the balancing of interface forces can skip
//! it (`ParticleTable::single_scale`); the constants of each route are computed once per
//! step. With per-level time steps ([`crate::systems::per_level`]) the slots that hold their
//! terms this step are skipped.
//!
//! Files, one algorithm each: `pair_terms.rs` (the sums of one pair, Eqs. 9-16),
//! `split_rule.rs` (who is split, and the per-level limiter's marks), `evaluation.rs` (the pair
//! terms of every slot: route constants, plain loop, general route, [`number_density_mr`]),
//! `interface_forces.rs` ([`symmetrize_pair_forces`]), `correction.rs`
//! ([`gradient_correction_matrix`]), `gradient.rs` ([`pressure_gradient_mr`]); the tests here.

use crate::components::{FictitiousLayout, Role};
use crate::kernel::weight;
use crate::neighbours::{BLOCK, CellGrid, PairBlock, PairList, ParticleTable, SKIN, walk_in_binning_order};
use crate::operators::{gradient_prefactor, pressure_offset};
use crate::params::MpsParams;
use crate::params::SimClock;
use crate::scene::{CoarseSplit, FictitiousPressure, GradientCorrection, MAX_LEVELS, PressureGradientForm, TimeStepping};
use bevy_ecs::prelude::*;
use glam::{DMat2, DVec2, DVec3};
use rayon::prelude::*;

mod correction;
mod evaluation;
mod gradient;
mod interface_forces;
mod pair_terms;
mod split_rule;

pub use correction::*;
use evaluation::Scan;
pub use evaluation::*;
pub use gradient::*;
pub use interface_forces::*;
use pair_terms::outer;
pub use pair_terms::*;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::kernel::lattice_constants;
    use crate::scene::Scene;
    use bevy_ecs::system::RunSystemOnce;

    /// A 96 x 60-spacing tank full of water, fine on the left half and `alpha` times coarser on
    /// the right half; the interface at x = 0.48 m.
    fn interface_scene(alpha: u32) -> Scene {
        let text = format!(
            r#"Scene(
                name: "interface",
                numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                           sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0,
                           pressure_gradient: MinimumPressure),
                end_time_s: 0.1,
                tank: (width_m: 0.96, height_m: 0.6),
                levels: [(spacing_ratio: {alpha})],
                fluid: [
                    (min_m: (0.0, 0.0), max_m: (0.48, 0.6)),
                    (min_m: (0.48, 0.0), max_m: (0.96, 0.6), level: 1),
                ],
            )"#
        );
        let s = Scene::from_ron(&text).unwrap();
        s.validate().unwrap();
        s
    }

    /// The pair scan of the step's table, as `number_density_mr` builds it, without the
    /// hydrostatic terms.
    fn scan_of<'a>(p: MpsParams, grid: &'a CellGrid, selfs: &'a SelfTerms, t: &'a ParticleTable) -> Scan<'a> {
        let margin = SKIN * p.re;
        Scan {
            p,
            ratio: p.re / p.l0,
            margin,
            ghat: DVec2::ZERO,
            hydrostatic: false,
            grid,
            pos: &t.pos,
            cell: &t.cell,
            binned: &t.binned_at,
            role: &t.role,
            level: &t.level,
            layout: &t.layout,
            selfs,
            scales: route_scales(&p, grid, margin),
        }
    }

    /// Slots of fluid particles with `y` in [0.2, 0.4] (away from the bottom and the surface)
    /// and `|x - 0.48| < band`.
    fn band(t: &ParticleTable, band: f64) -> Vec<usize> {
        (0..t.len()).filter(|&i| t.role[i] == Role::Fluid && (0.2..=0.4).contains(&t.pos[i].y) && (t.pos[i].x - 0.48).abs() < band).collect()
    }

    #[test]
    fn each_slot_takes_the_layout_of_its_particle() {
        // The layout is data on the particle: the evaluation reads it from the table, which
        // takes it from each particle's component whatever the cell order.
        let scene = interface_scene(2);
        assert!(scene.levels.iter().all(|l| l.layout == FictitiousLayout::Square));
        let mut sim = Simulation::new(&scene, 1).unwrap();
        sim.step().unwrap();
        let world = sim.world_mut();
        let mut q = world.query::<(Entity, &FictitiousLayout)>();
        let of: std::collections::HashMap<Entity, FictitiousLayout> = q.iter(world).map(|(e, l)| (e, *l)).collect();
        let t = world.resource::<ParticleTable>();
        assert_eq!(t.layout.len(), t.len());
        assert!((0..t.len()).all(|i| t.layout[i] == of[&t.entity[i]]));
        // A particle despawned after the binning (a plugin's system, say): the look-up by slot
        // passes over its slot instead of failing.
        let gone = t.entity[t.len() / 2];
        world.run_system_once(crate::neighbours::bin_particles).unwrap();
        world.despawn(gone);
        world.run_system_once(gather_layouts).unwrap();
        let t = world.resource::<ParticleTable>();
        assert!((0..t.len()).filter(|&i| t.entity[i] != gone).all(|i| t.layout[i] == of[&t.entity[i]]));
        let bad =
            Scene::from_ron(&crate::scene::tests_support::SMALL.replace("end_time_s", "levels: [(spacing_ratio: 2, layout: Hexagonal)], end_time_s"));
        assert!(bad.unwrap_err().to_string().contains("Hexagonal"));
    }

    #[test]
    fn split_route_reproduces_n0_and_the_identity_gain_inside_a_coarse_lattice() {
        // Bound: round-off (1e-12). The alpha^2 fictitious particles of every coarse particle
        // tile the fine lattice, so Eqs. 11 + 16 sum the fine lattice exactly; so do the gain
        // tensor's pair terms plus the self pairs (`self_gain`), and the fine lattice's gain
        // `(d/n0) sum r (x) r w / r^2` is the identity by its square symmetry.
        for alpha in [2u32, 3, 4] {
            let n0 = lattice_constants(2.0).n0;
            let s = alpha as f64 * 0.01;
            let (re_f, s_f) = (0.02, 0.01);
            let centre = DVec2::ZERO;
            let mut split = self_number_density(FictitiousLayout::Square, alpha, 2.0);
            let mut gain = DVec3::new(self_gain(FictitiousLayout::Square, alpha, 2.0), 0.0, self_gain(FictitiousLayout::Square, alpha, 2.0));
            let mut standard = 0.0;
            for ix in -4i32..=4 {
                for iy in -4i32..=4 {
                    if ix == 0 && iy == 0 {
                        continue;
                    }
                    let xj = DVec2::new(ix as f64 * s, iy as f64 * s);
                    let t = pair_term(centre, (FictitiousLayout::Square, alpha), xj, (FictitiousLayout::Square, alpha), s_f, re_f, DVec2::ZERO, true);
                    split += t.w;
                    gain += t.b;
                    standard += pair_term(centre, (FictitiousLayout::Square, 1), xj, (FictitiousLayout::Square, 1), s, 2.0 * s, DVec2::ZERO, false).w;
                }
            }
            assert!((standard / n0 - 1.0).abs() < 1e-12, "alpha {alpha}: scenario 1 gives {}", standard / n0);
            assert!((split / n0 - 1.0).abs() < 1e-12, "alpha {alpha}: split route gives {}", split / n0);
            let gain = gain * (2.0 / n0);
            assert!((gain - DVec3::new(1.0, 0.0, 1.0)).abs().max_element() < 1e-12, "alpha {alpha}: split-route gain {gain}");
        }
    }

    #[test]
    fn number_density_at_a_fine_coarse_interface() {
        // At the initial offset (alpha + 1)/2 l0 every particle within 3 coarse spacings of the
        // interface has n = n0 to round-off, for alpha = 2, 3 and 4 (measured max |n/n0 - 1|:
        // 7e-15 on both sides): fine particles sum the coarse particles' fictitious particles,
        // which tile the fine lattice (Eq. 9); coarse particles within reach of a fine one are
        // split (Eqs. 10, 11, 16); the next coarse particles see only coarse neighbours within
        // their kernel (scenario 1). Bound: round-off, 1e-12.
        for alpha in [2u32, 3, 4] {
            let scene = interface_scene(alpha);
            let sim = Simulation::new(&scene, 1).unwrap();
            let t = sim.world().resource::<ParticleTable>();
            let n0 = sim.params().n0;
            let slots = band(t, 3.0 * alpha as f64 * 0.01);
            let (mut fine, mut coarse) = (0.0f64, 0.0f64);
            for &i in &slots {
                let e = (t.n[i] / n0 - 1.0).abs();
                if t.level[i] == 0 { fine = fine.max(e) } else { coarse = coarse.max(e) }
            }
            println!("alpha {alpha}: interface max |n/n0 - 1|: fine {fine:.1e}, coarse {coarse:.1e}");
            assert!(slots.iter().any(|&i| t.level[i] == 1) && slots.iter().any(|&i| t.level[i] == 0));
            assert!(fine < 1e-12 && coarse < 1e-12, "alpha {alpha}: fine {fine}, coarse {coarse}");
        }
    }

    #[test]
    fn gradient_of_a_linear_pressure_across_the_interface() {
        // P = 1000 + 5000 x Pa on every particle, Eq. 4 (MinimumPressure). Away from the
        // interface the gradient is exact (round-off). Within reach of the interface it is not:
        // a fictitious particle carries its host's pressure but sits up to (alpha - 1)/2 l0
        // from it, so the pressure differences that Eq. 9 and Eq. 10 see across the interface
        // are those of the hosts over the fictitious distances. The largest relative errors
        // have closed forms (docs/method-choices.md): (alpha - 1)/4 on the fine side and
        // (alpha - 1)/(4 alpha) on the coarse side (alpha = 2: 0.25, 0.125; 3: 0.5, 0.1667;
        // 4: 0.75, 0.1875; printed). Bound: those to round-off (1e-9), so that any change of
        // the scheme's interface treatment shows.
        for alpha in [2u32, 3, 4] {
            let a = alpha as f64;
            let (fine_exact, coarse_exact) = ((a - 1.0) / 4.0, (a - 1.0) / (4.0 * a));
            let mut sim = Simulation::new(&interface_scene(alpha), 1).unwrap();
            let world = sim.world_mut();
            {
                let mut t = world.resource_mut::<ParticleTable>();
                let t = &mut *t;
                for (p, x) in t.p.iter_mut().zip(&t.pos) {
                    *p = 1000.0 + 5000.0 * x.x;
                }
            }
            // As the step runs them (the correction is the identity on this initial lattice).
            world.run_system_once(gradient_correction_matrix).unwrap();
            world.run_system_once(pressure_gradient_mr).unwrap();
            let t = world.resource::<ParticleTable>();
            let exact = DVec2::new(5000.0, 0.0);
            let reach = 2.0 * 0.01 * (alpha as f64 + 1.0) + 0.01 * alpha as f64 * 2.0;
            let (mut fine, mut coarse, mut far) = (0.0f64, 0.0f64, 0.0f64);
            for i in band(t, 0.4) {
                let e = (t.grad_p[i] - exact).length() / exact.length();
                if (t.pos[i].x - 0.48).abs() > reach && (t.pos[i].x > 0.1 && t.pos[i].x < 0.86) {
                    far = far.max(e);
                } else if t.level[i] == 0 {
                    fine = fine.max(e);
                } else {
                    coarse = coarse.max(e);
                }
            }
            println!("alpha {alpha}: linear-pressure gradient error: fine {fine:.12}, coarse {coarse:.12}, far from the interface {far:.1e}");
            assert!(far < 1e-9, "alpha {alpha}: far {far}");
            assert!((fine - fine_exact).abs() < 1e-9, "alpha {alpha}: fine {fine} vs (alpha - 1)/4 = {fine_exact}");
            assert!((coarse - coarse_exact).abs() < 1e-9, "alpha {alpha}: coarse {coarse} vs (alpha - 1)/(4 alpha) = {coarse_exact}");
        }
    }

    #[test]
    fn gradient_gain_is_the_identity_at_a_fine_coarse_interface() {
        // At the initial offset the fictitious particles tile the fine lattice, so the gain
        // of every coarse fluid particle within 3 coarse spacings of the interface (split,
        // blended or not) is the identity, as its n is n0 (measured largest deviation
        // printed). Bound: round-off, 1e-12. So the correction does nothing on the initial
        // lattice. (The gain is summed for coarse fluid only: the finest level is not
        // corrected.)
        for alpha in [2u32, 3, 4] {
            let sim = Simulation::new(&interface_scene(alpha), 1).unwrap();
            let t = sim.world().resource::<ParticleTable>();
            let scale = 2.0 / sim.params().n0;
            let slots: Vec<usize> = band(t, 3.0 * alpha as f64 * 0.01).into_iter().filter(|&i| t.level[i] > 0).collect();
            assert!(slots.len() >= 15, "{} coarse slots", slots.len());
            let worst = slots.iter().map(|&i| (t.gradient_gain[i] * scale - DVec3::new(1.0, 0.0, 1.0)).abs().max_element()).fold(0.0, f64::max);
            println!("alpha {alpha}: interface gain, largest deviation from the identity {worst:.1e}");
            assert!(worst < 1e-12, "alpha {alpha}: {worst}");
        }
    }

    #[test]
    fn plain_loop_gives_the_general_route_bit_for_bit() {
        // Every slot that evaluates at its own scale (most of them take `Scan::plain`) has the
        // number density, pair list, gradient factors and gain tensor that the general route
        // computes for it, bit for bit, on a jittered interface (alpha = 2 and 3: particles
        // off the lattice, split, blended and unsplit coarse ones, fine ones near and far from
        // the interface). And a single-scale slot's non-ghost neighbours all evaluate as it
        // does, which is what lets the balancing of interface forces skip it.
        for alpha in [2u32, 3] {
            let mut sim = Simulation::new(&interface_scene(alpha), 1).unwrap();
            let world = sim.world_mut();
            let mut seed = 0x2545_F491_4F6C_DD1Du64;
            for (mut x, role) in world.query::<(&mut crate::components::Position, &Role)>().iter_mut(world) {
                if *role == Role::Fluid {
                    let mut jitter = || {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        0.002 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
                    };
                    x.0 += DVec2::new(jitter(), jitter());
                }
            }
            world.run_system_once(crate::neighbours::bin_particles).unwrap();
            world.run_system_once(gather_layouts).unwrap();
            world.run_system_once(number_density_mr).unwrap();
            let p = *world.resource::<MpsParams>();
            let (grid, selfs, t, pairs) =
                (world.resource::<CellGrid>(), world.resource::<SelfTerms>(), world.resource::<ParticleTable>(), world.resource::<PairList>());
            let scan = scan_of(p, grid, selfs, t);
            let corrected = p.gradient_correction != GradientCorrection::Off;
            let (mut checked, mut single) = (0, 0);
            for i in (0..t.len()).filter(|&i| !t.role[i].is_ghost() && t.own_scale[i]) {
                let li = t.level[i] as usize;
                let (mut blk, mut gain) = (PairBlock::default(), DVec3::ZERO);
                let wants_gain = corrected && li > 0 && t.role[i] == Role::Fluid;
                let mut fill = evaluation::BlockFill::new(&mut blk, i, false);
                let n = 0.0 + scan.route(i, li, li, 1.0, None, &mut fill, 0, wants_gain.then_some(&mut gain));
                fill.finish(false);
                let (kb, k) = (&pairs.blocks[i / BLOCK], i % BLOCK);
                let (a, b) = (kb.offsets[k] as usize, kb.offsets[k + 1] as usize);
                assert_eq!(n.to_bits(), t.n[i].to_bits(), "alpha {alpha}, slot {i}: n");
                assert_eq!(blk.j, kb.j[a..b], "alpha {alpha}, slot {i}: neighbours");
                assert!(blk.w.iter().zip(&kb.w[a..b]).all(|(x, y)| x.to_bits() == y.to_bits()), "alpha {alpha}, slot {i}: weights");
                assert!(blk.g.iter().zip(&kb.g[a..b]).all(|(x, y)| x == y), "alpha {alpha}, slot {i}: factors");
                assert_eq!(gain, t.gradient_gain[i], "alpha {alpha}, slot {i}: gain");
                if t.single_scale[i] {
                    single += 1;
                    let own = (t.split_weight[i], t.scale_level[i], t.blend_base[i]);
                    for &j in &kb.j[a..b] {
                        let j = j as usize;
                        assert!(
                            t.role[j].is_ghost() || (t.split_weight[j], t.scale_level[j], t.blend_base[j]) == own,
                            "alpha {alpha}, slot {i}: neighbour {j}"
                        );
                    }
                }
                checked += 1;
            }
            // The scene has both kinds, and most slots are single-scale.
            let others = (0..t.len()).filter(|&i| !t.role[i].is_ghost() && !t.own_scale[i]).count();
            println!("alpha {alpha}: {checked} own-scale slots checked ({single} single-scale), {others} split or blended");
            assert!(others > 50 && single > checked / 2, "alpha {alpha}: {checked} checked, {single} single, {others} others");
        }
    }

    #[test]
    fn runs_of_coarse_slots_far_from_finer_ones_are_given_what_decide_gives() {
        // A long coarse region beside a narrow fine one: the split decisions' runs that lie
        // clear of every finer particle are passed over whole (`Scan::block_far_from_finer`),
        // and every coarse slot, passed over or not, has the decision `Scan::decide` gives it
        // (split ones near the interface among them). Fails if a run near a finer particle
        // is passed over (its split or blended slots would read unsplit).
        for alpha in [2u32, 4] {
            let text = format!(
                r#"Scene(
                    name: "long_coarse",
                    numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                               sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0),
                    end_time_s: 0.1,
                    tank: (width_m: 2.4, height_m: 0.6),
                    levels: [(spacing_ratio: {alpha})],
                    fluid: [
                        (min_m: (0.0, 0.0), max_m: (0.24, 0.6)),
                        (min_m: (0.24, 0.0), max_m: (2.4, 0.6), level: 1),
                    ],
                )"#
            );
            let scene = Scene::from_ron(&text).unwrap();
            scene.validate().unwrap();
            let mut sim = Simulation::new(&scene, 1).unwrap();
            sim.step().unwrap();
            let world = sim.world_mut();
            world.run_system_once(crate::neighbours::bin_particles).unwrap();
            world.run_system_once(gather_layouts).unwrap();
            world.run_system_once(number_density_mr).unwrap();
            let p = *world.resource::<MpsParams>();
            let (grid, selfs, t) = (world.resource::<CellGrid>(), world.resource::<SelfTerms>(), world.resource::<ParticleTable>());
            let scan = scan_of(p, grid, selfs, t);
            let coarse = |i: usize| t.level[i] > 0 && !t.role[i].is_ghost();
            let (mut runs, mut passed, mut split) = (0, 0, 0);
            for start in (0..t.len()).step_by(evaluation::FAR_RUN) {
                let run = start..(start + evaluation::FAR_RUN).min(t.len());
                if !run.clone().any(coarse) {
                    continue;
                }
                runs += 1;
                passed += scan.block_far_from_finer(run) as usize;
            }
            for i in (0..t.len()).filter(|&i| coarse(i)) {
                let (lf, lambda, base) = scan.decide(i);
                assert_eq!((t.scale_level[i], t.split_weight[i].to_bits(), t.blend_base[i]), (lf, lambda.to_bits(), base), "alpha {alpha}, slot {i}");
                split += (lambda > 0.0) as usize;
            }
            println!("alpha {alpha}: {passed} of {runs} runs of coarse slots passed over, {split} coarse slots split or blended");
            assert!(passed > 0 && passed < runs && split > 20, "alpha {alpha}: {passed} of {runs} runs, {split} split");
        }
    }

    #[test]
    fn hydrostatic_fictitious_pressures_run_with_every_gradient_form() {
        // still_water_mr.ron (hydrostatic fictitious pressures, the symmetric form with the
        // coarse correction: both hydrostatic parts kept) with the forms that keep one part
        // only: before the pair blocks were filled in place these stopped at the first step
        // (the kept part's array fell out of step with the pairs: an index out of bounds).
        // Each runs 60 steps, and every block's hydrostatic terms are one per pair, as the
        // gradient reads them.
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/still_water_mr.ron")).unwrap();
        let base = Scene::from_ron(&text).unwrap();
        assert_eq!(base.numerics.fictitious_pressure, FictitiousPressure::Hydrostatic);
        for (form, correction) in [
            (PressureGradientForm::Symmetric, GradientCorrection::Off),
            (PressureGradientForm::MinimumPressure, GradientCorrection::Coarse),
            (PressureGradientForm::MinimumPressure, GradientCorrection::Off),
        ] {
            let mut scene = base.clone();
            (scene.numerics.pressure_gradient, scene.numerics.gradient_correction) = (form, correction);
            let mut sim = Simulation::new(&scene, 2).unwrap();
            for _ in 0..60 {
                sim.step().unwrap_or_else(|b| panic!("{form:?}, {correction:?}: {b}"));
            }
            let pairs = sim.world().resource::<PairList>();
            assert!(pairs.blocks.iter().all(|b| b.h.len() == b.j.len() && b.hj.is_empty()), "{form:?}, {correction:?}");
        }
    }

    #[test]
    fn corrected_gradient_is_exact_on_a_sheared_coarse_lattice() {
        // Coarse water (alpha = 2, fine walls) whose rows are sheared: x += 0.3 (y - 0.3 m), a
        // lattice of parallelograms, on which sum g_ij = 0 but the gain is not the identity.
        // P = 1000 + 3000 x + 5000 y Pa. Far from the walls (and not split), the symmetric form
        // without the correction is off by the gain (measured largest relative error 0.060,
        // printed); with it, exact to round-off (8e-13). Bounds: uncorrected above 0.03, half
        // the measured value (so that the test sees a shear that matters), corrected 1e-9.
        let scene = |correction: &str| {
            let text = format!(
                r#"Scene(
                    name: "sheared",
                    numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                               sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0,
                               gradient_correction: {correction}),
                    end_time_s: 0.1,
                    tank: (width_m: 0.96, height_m: 0.6),
                    levels: [(spacing_ratio: 2)],
                    fluid: [(min_m: (0.0, 0.0), max_m: (0.96, 0.6), level: 1)],
                )"#
            );
            Scene::from_ron(&text).unwrap()
        };
        let exact = DVec2::new(3000.0, 5000.0);
        let mut errors = Vec::new();
        for correction in ["Off", "Coarse"] {
            let mut sim = Simulation::new(&scene(correction), 1).unwrap();
            let world = sim.world_mut();
            for (mut x, role) in world.query::<(&mut crate::components::Position, &Role)>().iter_mut(world) {
                if *role == Role::Fluid {
                    x.0.x += 0.3 * (x.0.y - 0.3);
                }
            }
            world.run_system_once(crate::neighbours::bin_particles).unwrap();
            world.run_system_once(gather_layouts).unwrap();
            world.run_system_once(number_density_mr).unwrap();
            world.run_system_once(crate::systems::free_surface::free_surface_eq8).unwrap();
            {
                let mut t = world.resource_mut::<ParticleTable>();
                let t = &mut *t;
                for (p, x) in t.p.iter_mut().zip(&t.pos) {
                    *p = 1000.0 + exact.dot(*x);
                }
            }
            if correction == "Coarse" {
                world.run_system_once(gradient_correction_matrix).unwrap();
            }
            world.run_system_once(pressure_gradient_mr).unwrap();
            let t = world.resource::<ParticleTable>();
            let inner: Vec<usize> = (0..t.len())
                .filter(|&i| t.role[i] == Role::Fluid && (0.2..=0.4).contains(&t.pos[i].y) && (0.3..=0.66).contains(&t.pos[i].x))
                .collect();
            assert!(inner.len() > 100 && inner.iter().all(|&i| t.split_weight[i] == 0.0));
            errors.push(inner.iter().map(|&i| (t.grad_p[i] - exact).length() / exact.length()).fold(0.0, f64::max));
        }
        println!("sheared coarse lattice, linear pressure: gradient error {:.3} without the correction, {:.1e} with", errors[0], errors[1]);
        assert!(errors[0] > 0.03, "uncorrected error {}", errors[0]);
        assert!(errors[1] < 1e-9, "corrected error {}", errors[1]);
    }
}
