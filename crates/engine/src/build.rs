//! From a scene to particles: the fluid lattice, the tank's wall and ghost layers, the slope
//! and the rigid bodies.
//!
//! One global square lattice of spacing `l0` has its cell corners on whole multiples of `l0`
//! from the tank's inner bottom-left corner; particles sit at cell centres
//! `((i + 1/2) l0, (j + 1/2) l0)`. Every solid is cut from the same lattice, so that fluid next
//! to any wall sees an unbroken lattice (`n = n0`) and no corner has a gap or a doubled
//! particle. A lattice point outside the water's region gets the layer `k = floor(d / l0)`,
//! with `d` the largest of its distances outside the region's faces (the side walls, the
//! bottom, the slope): layer 0 is wall, the next `ghost_layers` are ghost, deeper points are
//! left out. For the box this is the row or column of centres `(k + 1/2) l0` outside a face,
//! with the bottom layers running under the side walls to the outer corners (a corner particle
//! takes the outer of its two layer numbers). A slope at 45 degrees whose face runs between two
//! diagonal rows of the lattice gives straight rows of wall and ghost particles; other angles
//! give the lattice's staircase. A body's particles are the lattice points inside its polygon,
//! layered by their distance inside its edges. The side walls and the slope rise to
//! `tank.height_m`.

use crate::components::{Level, ParticleBundle, Role};
use crate::params::Domain;
use crate::scene::{ConvexPolygon, Scene, whole_spacings};
use crate::systems::rigid_motion::BodyMember;
use glam::DVec2;

/// All particles of a scene, in a fixed order: fluid blocks, the tank (slope included), the
/// bodies.
pub fn particles(scene: &Scene) -> Vec<ParticleBundle> {
    let mut out = fixed_particles(scene);
    out.extend(body_particles(scene).into_iter().map(|(p, _)| p));
    out
}

/// Whether a point is outside the water's region of the tank: below the slope or inside a body.
fn excluded(scene: &Scene, bodies: &[ConvexPolygon], x: f64, y: f64) -> bool {
    scene.tank.slope.is_some_and(|s| s.depth_below(x, y) > 0.0) || bodies.iter().any(|b| b.depth_inside(x, y) > 0.0)
}

/// The bodies' outlines at rest, in scene order (a validated scene: they are convex).
pub(crate) fn polygons(scene: &Scene) -> Vec<ConvexPolygon> {
    scene.bodies.iter().map(|b| ConvexPolygon::new(&b.vertices_m).expect("validated scene")).collect()
}

/// The fluid blocks (clipped by the slope and the bodies) and the tank, in that order.
pub fn fixed_particles(scene: &Scene) -> Vec<ParticleBundle> {
    let l0 = scene.numerics.spacing_m;
    let centre = |i: i64, j: i64| DVec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0);
    let polys = polygons(scene);
    let mut out = Vec::new();
    for b in &scene.fluid {
        let s = l0 * scene.spacing_ratio(b.level) as f64;
        let (nx, ny) = (whole_spacings(b.max_m.0 - b.min_m.0, s).unwrap(), whole_spacings(b.max_m.1 - b.min_m.1, s).unwrap());
        let corner = DVec2::new(b.min_m.0, b.min_m.1);
        for j in 0..ny {
            for i in 0..nx {
                let x = if b.level == 0 {
                    // Same arithmetic as the walls' lattice.
                    let (i0, j0) = (whole_spacings(b.min_m.0, l0).unwrap(), whole_spacings(b.min_m.1, l0).unwrap());
                    centre(i0 + i, j0 + j)
                } else {
                    corner + DVec2::new((i as f64 + 0.5) * s, (j as f64 + 0.5) * s)
                };
                if excluded(scene, &polys, x.x, x.y) {
                    continue;
                }
                let mut p = ParticleBundle::at_rest(x, Role::Fluid);
                p.level = Level(b.level);
                p.layout = scene.layout(b.level);
                out.push(p);
            }
        }
    }
    let boxes = &scene.tank.coarse_walls;
    for (c, role) in tank_points(scene, 0) {
        if !boxes.iter().any(|w| w.contains(c.x, c.y)) {
            out.push(ParticleBundle::at_rest(c, role));
        }
    }
    for w in boxes {
        for (c, role) in tank_points(scene, w.level) {
            if w.contains(c.x, c.y) {
                let mut p = ParticleBundle::at_rest(c, role);
                p.level = Level(w.level);
                p.layout = scene.layout(w.level);
                out.push(p);
            }
        }
    }
    out
}

/// The wall and ghost points of the whole tank (slope included) cut from the lattice of
/// `level` (spacing `s`: cell corners on whole multiples of `s`, layers `s` thick), before the
/// coarse-wall boxes choose between the levels.
pub(crate) fn tank_points(scene: &Scene, level: u8) -> Vec<(DVec2, Role)> {
    let s = scene.numerics.spacing_m * scene.spacing_ratio(level) as f64;
    let centre = |i: i64, j: i64| DVec2::new((i as f64 + 0.5) * s, (j as f64 + 0.5) * s);
    let t = &scene.tank;
    // Whole spacings of the level; where the tank is not (a coarse lattice), the right wall and
    // the top are left where the whole spacings end, and validation keeps the boxes off them.
    let whole = |v: f64| whole_spacings(v, s).unwrap_or((v / s).floor() as i64);
    let (nx, ny) = (whole(t.width_m), whole(t.height_m));
    let layers = (t.wall_layers + t.ghost_layers) as i64;
    let role_of_layer = |k: i64| {
        if k < t.wall_layers as i64 { Role::Wall } else { Role::Ghost }
    };
    // Layer of a cell column/row outside the interior [0, n): -1 inside.
    let layer = |i: i64, n: i64| {
        if i < 0 {
            -1 - i
        } else if i >= n {
            i - n
        } else {
            -1
        }
    };
    let mut out = Vec::new();
    for j in -layers..ny {
        for i in -layers..nx + layers {
            let mut k = layer(i, nx).max(layer(j, ny));
            let c = centre(i, j);
            if let Some(sl) = &t.slope {
                let d = sl.depth_below(c.x, c.y);
                if d > 0.0 {
                    k = k.max((d / s).floor() as i64);
                }
            }
            if k >= 0 && k < layers {
                out.push((c, role_of_layer(k)));
            }
        }
    }
    out
}

/// The particles of the bodies, each with its body and rest position.
pub fn body_particles(scene: &Scene) -> Vec<(ParticleBundle, BodyMember)> {
    let l0 = scene.numerics.spacing_m;
    let t = &scene.tank;
    let layers = (t.wall_layers + t.ghost_layers) as i64;
    let mut out = Vec::new();
    for (b, (body, poly)) in scene.bodies.iter().zip(polygons(scene)).enumerate() {
        let moving = body.motion.moves();
        let (i0, i1) = ((poly.min.0 / l0).floor() as i64 - 1, (poly.max.0 / l0).ceil() as i64 + 1);
        let (j0, j1) = ((poly.min.1 / l0).floor() as i64 - 1, (poly.max.1 / l0).ceil() as i64 + 1);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let c = DVec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0);
                let d = poly.depth_inside(c.x, c.y);
                if d <= 0.0 {
                    continue;
                }
                let k = (d / l0).floor() as i64;
                if k >= layers {
                    continue;
                }
                let role = match (k < t.wall_layers as i64, moving) {
                    (true, true) => Role::MovingWall,
                    (false, true) => Role::MovingGhost,
                    (true, false) => Role::Wall,
                    (false, false) => Role::Ghost,
                };
                out.push((ParticleBundle::at_rest(c, role), BodyMember { body: b as u16, rest: c }));
            }
        }
    }
    out
}

/// The domain of a scene: the tank's outer box, with headroom above the walls.
pub fn domain(scene: &Scene) -> Domain {
    let t = &scene.tank;
    let l0 = scene.numerics.spacing_m;
    // The thickest layers: those of the coarsest walls.
    let coarsest = t.coarse_walls.iter().map(|w| scene.spacing_ratio(w.level)).max().unwrap_or(1);
    let thick = (t.wall_layers + t.ghost_layers) as f64 * l0 * coarsest as f64;
    let headroom = t.headroom_m.unwrap_or(t.height_m);
    Domain {
        min: DVec2::new(-thick, -thick),
        max: DVec2::new(t.width_m + thick, t.height_m + headroom),
        slope: t.slope,
        slope_sin_cos: t.slope.map(|s| s.sin_cos()),
        inner_width: t.width_m,
        wall_height: t.height_m,
        wall_tolerance: l0,
    }
}

/// Particle counts by role.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RoleCounts {
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles (fixed and moving).
    pub wall: usize,
    /// Ghost particles (fixed and moving).
    pub ghost: usize,
}

impl RoleCounts {
    /// Counts the roles of `particles`.
    pub fn of(particles: &[ParticleBundle]) -> Self {
        Self::of_roles(particles.iter().map(|p| p.role))
    }

    /// Counts `roles`.
    pub fn of_roles(roles: impl IntoIterator<Item = Role>) -> Self {
        let mut c = Self::default();
        for role in roles {
            match role {
                Role::Fluid => c.fluid += 1,
                Role::Wall | Role::MovingWall => c.wall += 1,
                Role::Ghost | Role::MovingGhost => c.ghost += 1,
            }
        }
        c
    }

    /// All particles.
    pub fn total(&self) -> usize {
        self.fluid + self.wall + self.ghost
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn tank_layers_have_no_gaps_or_doubles() {
        let mut s = Scene::from_ron(crate::scene::tests_support::SMALL).unwrap();
        s.tank.width_m = 0.05;
        s.tank.height_m = 0.03;
        s.fluid[0].max_m = (0.02, 0.02);
        let ps = particles(&s);
        let c = RoleCounts::of(&ps);
        // 5 x 3 interior; 3 layers: bottom 3 rows of 5 + 6 = 11, sides 2 x 3 columns of 3.
        assert_eq!(c.wall, 5 + 2 * 3 + 2);
        assert_eq!(c.wall + c.ghost, 3 * 11 + 2 * 3 * 3);
        assert_eq!(c.fluid, 4);
        let mut keys: Vec<(i64, i64)> = ps.iter().map(|p| ((p.position.0.x / 0.01).floor() as i64, (p.position.0.y / 0.01).floor() as i64)).collect();
        keys.sort();
        let before = keys.len();
        keys.dedup();
        // Fluid sits inside the tank, so only the boundary must be unique; they are disjoint.
        assert_eq!(keys.len(), before);
    }

    /// Still water 20 cm deep in a 40 cm tank at 1 cm spacing, coarse (2 cm) on the left half,
    /// with the walls along the coarse water at the coarse level: the left wall up to 10 cm and
    /// the bottom up to x = 20 cm.
    const COARSE_WALLS: &str = r#"
        Scene(
            name: "coarse_walls",
            numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                       sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0),
            end_time_s: 0.1,
            tank: (width_m: 0.4, height_m: 0.3,
                   coarse_walls: [(min_m: (-0.06, -0.06), max_m: (0.2, 0.1), level: 1)]),
            levels: [(spacing_ratio: 2)],
            fluid: [
                (min_m: (0.0, 0.0), max_m: (0.2, 0.2), level: 1),
                (min_m: (0.2, 0.0), max_m: (0.4, 0.2)),
            ],
        )"#;

    /// Asserts that `base` with `from` replaced by `to` is rejected with an error naming `field`.
    fn assert_rejected(base: &str, from: &str, to: &str, field: &str) {
        let text = base.replace(from, to);
        assert_ne!(text, base, "{from:?} not found");
        let e = Scene::from_ron(&text).unwrap().validate().unwrap_err().to_string();
        assert!(e.contains(field), "expected {field:?} in: {e}");
    }

    #[test]
    fn coarse_walls_tile_the_tank_with_the_fine_ones() {
        // The wall and ghost cells of both lattices cover the tank's layers once: every fine
        // lattice cell of the layers (3 spacings deep) lies in exactly one particle's cell
        // (a fine cell, or one of the four fine cells of a coarse one); the coarse layers
        // reach 6 fine spacings deep inside the box. Counts: the fine tank has
        // 3 x (40 + 6) + 2 x 3 x 30 = 318 points; the box holds, at 1 cm, the bottom's 3 rows
        // x 23 columns (x < 0.2) and the left wall's 3 columns x 10 rows (y < 0.1): 99 fine
        // points, replaced by the coarse lattice's points in the box: 3 rows x 13 columns and
        // 3 columns x 5 rows, 54.
        let s = Scene::from_ron(COARSE_WALLS).unwrap();
        s.validate().unwrap();
        let ps = fixed_particles(&s);
        let walls: Vec<&ParticleBundle> = ps.iter().filter(|p| p.role != Role::Fluid).collect();
        let (fine, coarse) = (walls.iter().filter(|p| p.level.0 == 0).count(), walls.iter().filter(|p| p.level.0 == 1).count());
        assert_eq!((fine, coarse), (318 - 99, 54));
        let mut cells: Vec<(i64, i64)> = Vec::new();
        for p in &walls {
            let x = p.position.0 / 0.01;
            let k = if p.level.0 == 0 { 1 } else { 2 };
            let corner = ((x.x - 0.5 * k as f64).round() as i64, (x.y - 0.5 * k as f64).round() as i64);
            for dy in 0..k {
                for dx in 0..k {
                    cells.push((corner.0 + dx, corner.1 + dy));
                }
            }
        }
        let before = cells.len();
        cells.sort();
        cells.dedup();
        assert_eq!(cells.len(), before, "overlapping wall cells");
        // Every fine cell of the fine layers is covered.
        for p in tank_points(&s, 0) {
            let c = ((p.0.x / 0.01 - 0.5).round() as i64, (p.0.y / 0.01 - 0.5).round() as i64);
            assert!(cells.binary_search(&c).is_ok(), "fine wall cell {c:?} not covered");
        }
        // The domain reaches the coarse layers.
        assert!(domain(&s).min.x <= -0.06 + 1e-12 && domain(&s).min.y <= -0.06 + 1e-12);
    }

    #[test]
    fn fluid_next_to_coarse_walls_starts_at_n0() {
        // Coarse water on coarse walls (scenario 1), fine water on fine walls, and the fine
        // water and fine walls next to the coarse walls' corner (Eq. 9 over the coarse walls'
        // fictitious particles, which tile the fine lattice): every fluid particle more than
        // two coarse kernels below the surface starts at n = n0 to round-off (1e-12), as do
        // the wall particles beside the water.
        let s = Scene::from_ron(COARSE_WALLS).unwrap();
        let sim = crate::Simulation::new(&s, 1).unwrap();
        let t = sim.world().resource::<crate::neighbours::ParticleTable>();
        let n0 = sim.params().n0;
        let (mut checked, mut walls) = (0, 0);
        for i in 0..t.len() {
            let x = t.pos[i];
            let below = x.y < 0.2 - 0.1 && x.x < 0.4 && x.x > 0.0;
            if (t.role[i] == Role::Fluid && below) || (t.role[i] == Role::Wall && x.y < 0.1 && x.x > -0.01 && x.x < 0.4) {
                assert!((t.n[i] / n0 - 1.0).abs() < 1e-12, "{:?} at {x} (level {}): n/n0 = {}", t.role[i], t.level[i], t.n[i] / n0);
                if t.role[i] == Role::Fluid { checked += 1 } else { walls += 1 }
            }
        }
        assert!(checked > 100 && walls > 20, "{checked} fluid, {walls} wall particles checked");
    }

    #[test]
    fn coarse_wall_boxes_are_validated() {
        let bad = |from: &str, to: &str, field: &str| assert_rejected(COARSE_WALLS, from, to, field);
        bad("max_m: (0.2, 0.1), level: 1", "max_m: (0.2, 0.1), level: 0", "tank.coarse_walls[0].level");
        bad("max_m: (0.2, 0.1), level: 1", "max_m: (0.2, 0.1), level: 2", "tank.coarse_walls[0].level");
        bad("max_m: (0.2, 0.1)", "max_m: (0.21, 0.1)", "tank.coarse_walls[0].max_m.x");
        // A tank that is not whole coarse spacings wide: boxes must stay inside it.
        let narrow = COARSE_WALLS.replace("width_m: 0.4,", "width_m: 0.41,");
        Scene::from_ron(&narrow).unwrap().validate().unwrap();
        assert_rejected(&narrow, "max_m: (0.2, 0.1)", "max_m: (0.46, 0.1)", "reaches past tank.width_m");
        bad(
            "max_m: (0.2, 0.1), level: 1)]",
            "max_m: (0.2, 0.1), level: 1), (min_m: (0.1, -0.06), max_m: (0.3, 0.0), level: 1)]",
            "overlaps tank.coarse_walls[0]",
        );
        bad("(min_m: (-0.06, -0.06), max_m: (0.2, 0.1)", "(min_m: (0.1, 0.1), max_m: (0.2, 0.2)", "holds no wall or ghost particle");
        let sloped = COARSE_WALLS.replace("height_m: 0.3,", "height_m: 0.3, slope: Some((toe_x_m: 0.325, angle_deg: 45.0)),");
        assert_rejected(&sloped, "max_m: (0.2, 0.1)", "max_m: (0.4, 0.1)", "reaches the slope's layers");
        // A box clear of the slope is fine.
        let text = COARSE_WALLS
            .replace("height_m: 0.3,", "height_m: 0.3, slope: Some((toe_x_m: 0.325, angle_deg: 45.0)),")
            .replace("max_m: (0.4, 0.2))", "max_m: (0.32, 0.2))");
        Scene::from_ron(&text).unwrap().validate().unwrap();
    }

    /// A 2 m x 1 m tank at 5 cm spacing with a 45 degree slope from x = 1.025 m, water 0.5 m
    /// deep and a wedge on the slope, its top one spacing below the surface.
    pub(crate) const SLOPED: &str = r#"
        Scene(
            name: "sloped",
            numerics: (spacing_m: 0.05, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
                       sound_speed_m_s: 10.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0),
            end_time_s: 0.1,
            tank: (width_m: 2.0, height_m: 1.0, slope: Some((toe_x_m: 1.025, angle_deg: 45.0))),
            fluid: [(min_m: (0.0, 0.0), max_m: (2.0, 0.5))],
            bodies: [(name: "slide", vertices_m: [(1.2, 0.45), (1.475, 0.45), (1.2, 0.175)],
                      motion: Landslide((c1_m_s: 0.86, c2_per_s: 2.157, accel_time_s: 0.4,
                                         terminal_m_s: 0.6, direction: (-1.0, -1.0), stop_drop_m: 0.175)))],
        )"#;

    #[test]
    fn slope_and_body_are_cut_from_one_lattice_without_gaps_or_doubles() {
        // Every particle sits on the global lattice, once; the fluid next to the slope, at the
        // toe and next to the wedge starts at n = n0 to round-off (1e-12): a gap in the wall
        // would lower n, a doubled particle raise it. Free-surface rows are left out (the
        // surface is a true gap) by taking fluid more than 2 spacings below the surface.
        let s = Scene::from_ron(SLOPED).unwrap();
        s.validate().unwrap();
        let ps = particles(&s);
        let mut keys: Vec<(i64, i64)> = ps.iter().map(|p| ((p.position.0.x / 0.05).floor() as i64, (p.position.0.y / 0.05).floor() as i64)).collect();
        for p in &ps {
            let f = p.position.0 / 0.05 - DVec2::splat(0.5);
            assert!((f - f.round()).abs().max_element() < 1e-9, "off the lattice: {:?}", p.position.0);
        }
        keys.sort();
        let before = keys.len();
        keys.dedup();
        assert_eq!(keys.len(), before, "doubled particles");
        let c = RoleCounts::of(&ps);
        assert!(ps.iter().any(|p| p.role == Role::MovingWall) && ps.iter().any(|p| p.role == Role::MovingGhost));
        let sim = crate::Simulation::new(&s, 1).unwrap();
        let t = sim.world().resource::<crate::neighbours::ParticleTable>();
        let n0 = sim.params().n0;
        let slope = s.tank.slope.unwrap();
        let mut checked = 0;
        for i in 0..t.len() {
            let x = t.pos[i];
            let near_slope = slope.depth_below(x.x, x.y) > -3.0 * 0.05;
            if t.role[i] == Role::Fluid && x.y < 0.5 - 2.0 * 0.05 && (near_slope || x.x > 1.15) {
                assert!((t.n[i] / n0 - 1.0).abs() < 1e-12, "n/n0 = {} at {x}", t.n[i] / n0);
                checked += 1;
            }
        }
        assert!(checked > 20, "{checked} fluid particles checked ({c:?})");
    }

    #[test]
    fn slope_and_body_geometry_is_validated() {
        let bad = |from: &str, to: &str, field: &str| assert_rejected(SLOPED, from, to, field);
        bad("toe_x_m: 1.025", "toe_x_m: 1.0", "passes through the lattice point");
        bad("angle_deg: 45.0", "angle_deg: 90.0", "tank.slope.angle_deg");
        bad("(1.2, 0.45), (1.475, 0.45), (1.2, 0.175)", "(1.2, 0.45), (1.2, 0.175), (1.475, 0.45), (1.4, 0.4)", "convex");
        bad("(1.2, 0.45), (1.475, 0.45), (1.2, 0.175)", "(1.225, 0.45), (1.475, 0.45), (1.225, 0.2)", "edge passes through");
        bad("(1.2, 0.45), (1.475, 0.45), (1.2, 0.175)", "(1.2, 0.45), (1.6, 0.45), (1.2, 0.05)", "above the slope");
        bad("stop_drop_m: 0.175", "stop_drop_m: 0.2", "through the bottom");
        bad("direction: (-1.0, -1.0)", "direction: (-1.0, 1.0)", "must point down");
        bad("c2_per_s: 2.157", "c2_per_s: 0.0", "c2_per_s");
        bad(
            "fluid: [(min_m: (0.0, 0.0), max_m: (2.0, 0.5))]",
            "levels: [(spacing_ratio: 2)], fluid: [(min_m: (0.0, 0.0), max_m: (1.2, 0.2), level: 1)]",
            "clear of the slope",
        );
    }
}
