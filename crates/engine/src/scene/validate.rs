//! Scene validation: ranges, geometry and probes, each problem one [`SceneError`] naming its
//! field (`numerics.spacing_m: must be ...`).

use super::*;

impl Scene {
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
        if !(0.0..1.0).contains(&n.free_surface_asymmetry) {
            return Err(SceneError::field(
                "numerics.free_surface_asymmetry",
                format!("must be in [0, 1) (got {}; a flat surface reads 0.74)", n.free_surface_asymmetry),
            ));
        }
        if !(n.courant > 0.0 && n.courant <= MAX_COURANT) {
            return Err(SceneError::field(
                "numerics.courant",
                format!(
                    "must be in (0, {MAX_COURANT}] (got {}): above {MAX_COURANT} the explicit step is not reliably stable (docs/method-choices.md, \"Time step\")",
                    n.courant
                ),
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
        self.validate_density()?;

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
                // On an inner face counts as inside: a wall sensor sits there.
                if !(at_m.0 >= 0.0 && at_m.0 <= t.width_m && at_m.1 >= 0.0 && at_m.1 <= t.height_m) {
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

    /// `numerics.density`: the continuity model's coefficients, and what it does not combine with.
    fn validate_density(&self) -> Result<(), SceneError> {
        let n = &self.numerics;
        if let DensityModel::Continuity { diffusion, clump_margin, viscosity } = n.density {
            if !(viscosity.is_finite() && (0.0..=1.0).contains(&viscosity)) {
                return Err(SceneError::field("numerics.density", format!("viscosity must be in [0, 1] (got {viscosity})")));
            }
            if !(0.0..=0.5).contains(&diffusion) {
                return Err(SceneError::field("numerics.density", format!("diffusion must be in [0, 0.5] (got {diffusion})")));
            }
            if !(clump_margin.is_finite() && clump_margin >= 0.0) {
                return Err(SceneError::field("numerics.density", format!("clump_margin must be >= 0 (got {clump_margin})")));
            }
            if n.time_stepping == TimeStepping::PerLevel {
                return Err(SceneError::field("numerics.density", "Continuity is not available with per-level time steps (time_stepping: PerLevel)"));
            }
        }
        Ok(())
    }

    /// Stability and cost of the time stepping. `dt = Cr l0 / max(c, u_max)` follows from the
    /// Courant number (at most [`MAX_COURANT`], checked above) and the sound speed, so a large `c` only makes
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
        let h = self.fluid_top_m();
        let slide = self
            .bodies
            .iter()
            .map(|b| match b.motion {
                // A plugin's motion: the plugin checks its own speeds.
                Motion::Fixed | Motion::External => 0.0,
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
                Motion::Fixed | Motion::External => {}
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
