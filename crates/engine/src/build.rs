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
                out.push(p);
            }
        }
    }
    let t = &scene.tank;
    let nx = whole_spacings(t.width_m, l0).unwrap();
    let ny = whole_spacings(t.height_m, l0).unwrap();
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
    for j in -layers..ny {
        for i in -layers..nx + layers {
            let mut k = layer(i, nx).max(layer(j, ny));
            let c = centre(i, j);
            if let Some(s) = &t.slope {
                let d = s.depth_below(c.x, c.y);
                if d > 0.0 {
                    k = k.max((d / l0).floor() as i64);
                }
            }
            if k >= 0 && k < layers {
                out.push(ParticleBundle::at_rest(c, role_of_layer(k)));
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
    let thick = (t.wall_layers + t.ghost_layers) as f64 * l0;
    let headroom = t.headroom_m.unwrap_or(t.height_m);
    Domain {
        min: DVec2::new(-thick, -thick),
        max: DVec2::new(t.width_m + thick, t.height_m + headroom),
        slope: t.slope,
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
        let bad = |from: &str, to: &str, field: &str| {
            let text = SLOPED.replace(from, to);
            assert_ne!(text, SLOPED, "{from:?} not found");
            let e = Scene::from_ron(&text).unwrap().validate().unwrap_err().to_string();
            assert!(e.contains(field), "expected {field} in: {e}");
        };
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
