//! Live logging to a Rerun viewer (`mrmps run --rerun ...`), with the `rerun` crate (SDK only).
//!
//! Entity paths (all in metres and seconds, on the `sim_time` timeline, with `step` as a second
//! timeline):
//!
//! - `world`: a static transform that mirrors y, so that the 2D view, which draws y downwards
//!   (its view coordinates are not applied, rerun-io/rerun#1387), shows gravity pointing down
//!   the screen; everything drawn in the flow's frame lies under it, with its own coordinates
//!   (a particle's position reads as it is in the scene);
//! - `world/tank`: the inner faces of the walls and the slope (static line strip);
//! - `world/bodies/<name>`: each rigid body's outline where it is;
//! - `world/particles/<role>/level<k>`: 2D points per role (`fluid`, `wall`, `ghost`,
//!   `moving_wall`, `moving_ghost`) and resolution level, radius half the level's spacing,
//!   coloured by the chosen field (`--color-by`: pressure, speed, n, level, free-surface), each
//!   point carrying its values (`id`, `pressure_pa`, `speed_m_s`, `n_over_n0`, `level`,
//!   `role`, `free_surface`), shown when it is hovered or selected;
//! - `world/legend/scale`, `world/legend/labels`: the colour scale beside the tank, labelled
//!   with its field, unit and range;
//! - `probes/<name>`: every probe sample (front position, gauges, pressure, run-up);
//! - `stats/max_speed_m_s`, `stats/dt_us` (the time step in microseconds), `stats/n_over_n0_min`,
//!   `stats/n_over_n0_max`;
//! - `energy/kinetic_j_per_m`, `energy/potential_j_per_m` (fluid, per metre of depth, potential
//!   measured from the bottom).
//!
//! The recording carries its blueprint (the viewer's layout): the particles large on the left;
//! on the right the energy, the health series (time step, largest speed, `n/n0` range, one tab
//! each) and the probes; the time panel follows the newest frame.
//!
//! Frames are logged every K steps (`output.rerun_every_steps`, or `--rerun-every K`) and at the
//! end; probe samples whenever they are taken.

use mrmps_engine::Simulation;
use mrmps_engine::components::Role;
use mrmps_engine::scene::Scene;
use mrmps_engine::sim::ParticleRow;
use std::path::PathBuf;

/// Where the log goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// Start a local viewer (the `rerun` program on the PATH).
    Spawn,
    /// A running viewer at this gRPC URL (default `rerun+http://127.0.0.1:9876/proxy`).
    Connect(Option<String>),
    /// An `.rrd` file.
    Save(PathBuf),
}

impl Target {
    /// Parses `spawn`, `connect`, `connect=URL` or `save=FILE.rrd`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.split_once('=') {
            None if s == "spawn" => Ok(Target::Spawn),
            None if s == "connect" => Ok(Target::Connect(None)),
            Some(("connect", url)) if !url.is_empty() => Ok(Target::Connect(Some(url.to_string()))),
            Some(("save", file)) if !file.is_empty() => Ok(Target::Save(PathBuf::from(file))),
            _ => Err(format!("--rerun takes spawn, connect, connect=URL or save=FILE.rrd (got {s:?})")),
        }
    }
}

/// The field the particles are coloured by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ColorBy {
    /// Pressure, 0 to `rho0 g` times the initial water depth.
    Pressure,
    /// Speed, 0 to `2 sqrt(g H)`.
    Speed,
    /// `n / n0`, 0.9 to 1.1.
    N,
    /// Resolution level.
    Level,
    /// Free-surface flag.
    FreeSurface,
}

/// The scales of a scene's colour maps: `rho0 g H` and `2 sqrt(g H)`, with `H` the highest top
/// of its water blocks (the initial depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// Hydrostatic pressure at the bottom of the initial water, Pa.
    pub pressure_pa: f64,
    /// Twice the shallow-water wave speed of the initial depth, m/s.
    pub speed_m_s: f64,
    /// Magnitude of gravity, m/s^2.
    pub g: f64,
}

impl Scales {
    /// The scales of `scene`.
    pub fn of(scene: &Scene) -> Self {
        let n = &scene.numerics;
        let g = (n.gravity_m_s2.0.powi(2) + n.gravity_m_s2.1.powi(2)).sqrt();
        let depth = scene.fluid_top_m();
        Self { pressure_pa: (n.density_kg_m3 * g * depth).max(1e-9), speed_m_s: (2.0 * (g * depth).sqrt()).max(1e-9), g }
    }
}

/// The points of one role and level: positions, colours and the values each point carries.
#[derive(Default)]
struct PointGroup {
    points: Vec<(f32, f32)>,
    colours: Vec<rerun::Color>,
    id: Vec<u32>,
    pressure: Vec<f64>,
    speed: Vec<f64>,
    n: Vec<f64>,
    free_surface: Vec<bool>,
}

/// An open recording.
pub struct Viewer {
    rec: rerun::RecordingStream,
    every: u64,
    color_by: ColorBy,
    scene: Scene,
    scales: Scales,
    /// Whether the groups' ids (the same at every frame: a particle's role and level never
    /// change, nor its place in the world's order) have been logged, once, as static data.
    ids_logged: std::cell::Cell<bool>,
}

fn rr_err(e: impl std::fmt::Display) -> String {
    format!("rerun: {e}")
}

/// The entity under which everything is drawn in the flow's frame (y up on the screen).
const WORLD: &str = "world";

impl Viewer {
    /// Opens the recording with its blueprint and logs the static parts: the mirror of y, the
    /// tank and the colour legend.
    pub fn open(target: &Target, scene: &Scene, every: u64, color_by: ColorBy) -> Result<Self, String> {
        let builder = rerun::RecordingStreamBuilder::new("mrmps").with_blueprint(blueprint(scene));
        let rec = match target {
            Target::Spawn => builder.spawn().map_err(|e| {
                // The SDK's message goes on for lines (install hints, the whole PATH): keep its first.
                let first = e.to_string().lines().next().unwrap_or_default().to_string();
                format!("cannot start the Rerun viewer: {first} (install it with `pip install rerun-sdk==0.36.3`)")
            })?,
            Target::Connect(None) => builder.connect_grpc().map_err(rr_err)?,
            Target::Connect(Some(url)) => builder.connect_grpc_opts(url.clone()).map_err(rr_err)?,
            Target::Save(path) => builder.save(path).map_err(|e| format!("cannot write {}: {e}", path.display()))?,
        };
        let v = Self { rec, every, color_by, scene: scene.clone(), scales: Scales::of(scene), ids_logged: std::cell::Cell::new(false) };
        v.rec.log_static(WORLD, &rerun::Transform3D::from_scale((1.0, -1.0, 1.0))).map_err(rr_err)?;
        v.rec
            .log_static(format!("{WORLD}/tank"), &rerun::LineStrips2D::new([tank_outline(scene)]).with_colors([rerun::Color::from_rgb(60, 60, 60)]))
            .map_err(rr_err)?;
        let (scale, labels) = v.legend();
        v.rec.log_static(format!("{WORLD}/legend/scale"), &scale).map_err(rr_err)?;
        v.rec.log_static(format!("{WORLD}/legend/labels"), &labels).map_err(rr_err)?;
        Ok(v)
    }

    /// Whether step `step` gets a frame.
    pub fn due(&self, step: u64) -> bool {
        step.is_multiple_of(self.every)
    }

    /// Logs probe samples `(probe index, t_s, value)`.
    pub fn probes(&self, sim: &Simulation, samples: &[(usize, f64, f64)]) -> Result<(), String> {
        for (k, t, v) in samples {
            self.rec.set_duration_secs("sim_time", *t);
            let name = sim.probes().channels[*k].probe.name();
            self.rec.log(format!("probes/{name}"), &rerun::Scalars::new([*v])).map_err(rr_err)?;
        }
        Ok(())
    }

    /// Logs the particles (`rows`, the current state, in the world's order: a row's index is
    /// the particle's id), the bodies and the health and energy series.
    pub fn frame(&self, sim: &Simulation, rows: &[ParticleRow]) -> Result<(), String> {
        let t = sim.time();
        self.rec.set_time_sequence("step", sim.steps() as i64);
        self.rec.set_duration_secs("sim_time", t);
        let params = sim.params();
        let stats = sim.stats();
        let mut groups: Vec<((Role, u8), PointGroup)> = Vec::new();
        let (mut kinetic, mut potential) = (0.0, 0.0);
        for (id, r) in rows.iter().enumerate() {
            if r.role == Role::Fluid {
                let m = params.rho0 * params.spacing(r.level).powi(2);
                kinetic += 0.5 * m * r.velocity.length_squared();
                potential += m * self.scales.g * r.position.y;
            }
            let colour = self.colour(r, params.n0);
            let key = (r.role, r.level);
            let g = match groups.iter().position(|(k, _)| *k == key) {
                Some(k) => &mut groups[k].1,
                None => {
                    groups.push((key, PointGroup::default()));
                    &mut groups.last_mut().unwrap().1
                }
            };
            g.points.push((r.position.x as f32, r.position.y as f32));
            g.colours.push(colour);
            g.id.push(id as u32);
            g.pressure.push(r.pressure);
            g.speed.push(r.velocity.length());
            g.n.push(r.number_density / params.n0);
            g.free_surface.push(r.free_surface);
        }
        for ((role, level), g) in groups {
            let radius = 0.5 * params.spacing(level) as f32;
            let path = format!("{WORLD}/particles/{}/level{level}", role.name());
            self.rec.log(path.as_str(), &rerun::Points2D::new(g.points).with_radii([radius]).with_colors(g.colours)).map_err(rr_err)?;
            if !self.ids_logged.get() {
                self.rec.log_static(path.as_str(), &group_values(g.id, level, role)).map_err(rr_err)?;
            }
            self.rec.log(path.as_str(), &particle_values(g.pressure, g.speed, g.n, g.free_surface)).map_err(rr_err)?;
        }
        self.ids_logged.set(true);
        let bodies = sim.world().resource::<mrmps_engine::systems::rigid_motion::RigidBodies>();
        for (k, body) in self.scene.bodies.iter().enumerate() {
            let d = bodies.kinematics(k).displacement(t);
            let mut outline: Vec<(f32, f32)> = body.vertices_m.iter().map(|v| ((v.0 + d.x) as f32, (v.1 + d.y) as f32)).collect();
            outline.push(outline[0]);
            self.rec.log(format!("{WORLD}/bodies/{}", body.name), &rerun::LineStrips2D::new([outline])).map_err(rr_err)?;
        }
        for (path, v) in [
            ("stats/max_speed_m_s", stats.max_speed),
            ("stats/dt_us", sim.dt() * 1e6),
            ("stats/n_over_n0_min", stats.min_n_ratio),
            ("stats/n_over_n0_max", stats.max_n_ratio),
            ("energy/kinetic_j_per_m", kinetic),
            ("energy/potential_j_per_m", potential),
        ] {
            self.rec.log(path, &rerun::Scalars::new([v])).map_err(rr_err)?;
        }
        Ok(())
    }

    /// The colour scale as boxes beside the tank, bottom to top, its ends and middle labelled
    /// (field, unit and range); for the level and the free-surface flag, one box per value.
    fn legend(&self) -> (rerun::Boxes2D, rerun::Points2D) {
        // Beside the right wall, clear of its ghost layers; the labels (centred on their
        // points, their width in screen units) about a label's width further right.
        let t = &self.scene.tank;
        let span = t.width_m.max(t.height_m);
        let h = 0.6 * t.height_m;
        let (x, w) = (t.width_m + 0.05 * span, 0.03 * span);
        let kpa = |v: f64| if v >= 1000.0 { format!("{:.1} kPa", v / 1000.0) } else { format!("{v:.0} Pa") };
        // (colour, label) from the bottom up.
        let cells: Vec<(rerun::Color, String)> = match self.color_by {
            ColorBy::Level => (0..=self.scene.levels.len() as u8)
                .map(|l| {
                    (viridis(f64::from(l) / 3.0), format!("level {l}, {} m", self.scene.numerics.spacing_m * f64::from(self.scene.spacing_ratio(l))))
                })
                .collect(),
            ColorBy::FreeSurface => vec![(FS_INSIDE, "inside".to_string()), (FS_SURFACE, "free surface".to_string())],
            field => {
                const CELLS: usize = 9;
                let (lo, hi, name) = match field {
                    ColorBy::Pressure => (0.0, self.scales.pressure_pa, "pressure"),
                    ColorBy::Speed => (0.0, self.scales.speed_m_s, "speed"),
                    _ => (0.9, 1.1, "n/n0"),
                };
                let fmt = |v: f64| match field {
                    ColorBy::Pressure => kpa(v),
                    ColorBy::Speed => format!("{v:.2} m/s"),
                    _ => format!("{v:.2}"),
                };
                (0..CELLS)
                    .map(|k| {
                        let f = k as f64 / (CELLS - 1) as f64;
                        let label = match k {
                            0 => format!("{} or less", fmt(lo)),
                            k if k == CELLS / 2 => format!("{name}, {}", fmt(lo + f * (hi - lo))),
                            k if k == CELLS - 1 => format!("{} or more", fmt(hi)),
                            _ => String::new(),
                        };
                        (viridis(f), label)
                    })
                    .collect()
            }
        };
        // Each cell a box whose outline is half its height thick, so that it reads filled
        // (2D boxes are drawn as outlines); the labels on points to the right of the scale.
        let dy = h / cells.len() as f64;
        let centre = |k: usize| ((k as f64 + 0.5) * dy) as f32;
        let scale = rerun::Boxes2D::from_centers_and_half_sizes(
            (0..cells.len()).map(|k| ((x + 0.5 * w) as f32, centre(k))),
            // One half-size per box: it is the archetype's required component, so it sets the count.
            vec![((0.5 * w - 0.25 * dy).max(0.0) as f32, (0.25 * dy) as f32); cells.len()],
        )
        .with_colors(cells.iter().map(|c| c.0))
        .with_radii([rerun::Radius::new_scene_units((0.25 * dy) as f32)]);
        let labelled: Vec<usize> = (0..cells.len()).filter(|&k| !cells[k].1.is_empty()).collect();
        let labels = rerun::Points2D::new(labelled.iter().map(|&k| ((x + w + 0.1 * span) as f32, centre(k))))
            .with_radii([rerun::Radius::new_ui_points(1.0)])
            .with_colors([rerun::Color::from_rgb(200, 200, 200)])
            .with_labels(labelled.iter().map(|&k| cells[k].1.clone()))
            .with_show_labels(true);
        (scale, labels)
    }

    fn colour(&self, r: &ParticleRow, n0: f64) -> rerun::Color {
        if !matches!(r.role, Role::Fluid) {
            return match r.role {
                Role::Wall => rerun::Color::from_rgb(40, 40, 40),
                Role::MovingWall => rerun::Color::from_rgb(200, 60, 40),
                Role::MovingGhost => rerun::Color::from_rgb(240, 160, 150),
                _ => rerun::Color::from_rgb(160, 160, 160),
            };
        }
        let x = match self.color_by {
            ColorBy::Pressure => r.pressure / self.scales.pressure_pa,
            ColorBy::Speed => r.velocity.length() / self.scales.speed_m_s,
            ColorBy::N => (r.number_density / n0 - 0.9) / 0.2,
            ColorBy::Level => f64::from(r.level) / 3.0,
            ColorBy::FreeSurface => return if r.free_surface { FS_SURFACE } else { FS_INSIDE },
        };
        viridis(x)
    }

    /// Sends everything logged so far.
    pub fn finish(self) -> Result<(), String> {
        self.rec.flush_blocking().map_err(rr_err)
    }
}

/// Colours of the free-surface flag.
const FS_SURFACE: rerun::Color = rerun::Color(rerun::datatypes::Rgba32(0xfac8_1eff));
const FS_INSIDE: rerun::Color = rerun::Color(rerun::datatypes::Rgba32(0x1e64_c8ff));

/// The values each point of a group carries at a frame, one per point, in `f32` as the
/// positions are (the viewer's precision).
fn particle_values(pressure: Vec<f64>, speed: Vec<f64>, n: Vec<f64>, free_surface: Vec<bool>) -> rerun::AnyValues {
    use rerun::external::arrow::array::{BooleanArray, Float32Array};
    use std::sync::Arc;
    let f32s = |v: Vec<f64>| Arc::new(Float32Array::from(v.into_iter().map(|x| x as f32).collect::<Vec<f32>>()));
    rerun::AnyValues::default()
        .with_component_from_data("pressure_pa", f32s(pressure))
        .with_component_from_data("speed_m_s", f32s(speed))
        .with_component_from_data("n_over_n0", f32s(n))
        .with_component_from_data("free_surface", Arc::new(BooleanArray::from(free_surface)))
}

/// What a group's points carry at every frame, logged once: their ids, one per point, and the
/// group's `level` and `role`, once for all of them.
fn group_values(id: Vec<u32>, level: u8, role: Role) -> rerun::AnyValues {
    use rerun::external::arrow::array::{StringArray, UInt8Array, UInt32Array};
    use std::sync::Arc;
    rerun::AnyValues::default()
        .with_component_from_data("id", Arc::new(UInt32Array::from(id)))
        .with_component_from_data("level", Arc::new(UInt8Array::from(vec![level])))
        .with_component_from_data("role", Arc::new(StringArray::from(vec![role.name()])))
}

/// The layout: the particles large on the left; the energy, the health series (one tab each)
/// and the probes on the right; the time panel on `sim_time`, following the newest frame.
fn blueprint(scene: &Scene) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::components::{PanelState, PlayState};
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView, Tabs, TimePanel, TimeSeriesView, Vertical,
    };
    // Origin at the root, so that the mirror at `world` applies (a view's own origin has none).
    let particles = Spatial2DView::new("particles (y up)").with_origin("/").with_contents([format!("/{WORLD}/**")]);
    let health = Tabs::new([
        TimeSeriesView::new("time step, µs").with_origin("/stats").with_contents(["/stats/dt_us"]).into(),
        TimeSeriesView::new("largest speed, m/s").with_origin("/stats").with_contents(["/stats/max_speed_m_s"]).into(),
        TimeSeriesView::new("n/n0, smallest and largest")
            .with_origin("/stats")
            .with_contents(["/stats/n_over_n0_min", "/stats/n_over_n0_max"])
            .into(),
    ]);
    let mut plots: Vec<ContainerLike> = vec![TimeSeriesView::new("energy, J/m").with_origin("/energy").into(), health.into()];
    if !scene.probes.is_empty() {
        plots.push(TimeSeriesView::new("probes").with_origin("/probes").into());
    }
    Blueprint::new(Horizontal::new([particles.into(), Vertical::new(plots).into()]).with_column_shares([2.0, 1.0]))
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Expanded))
        .with_time_panel(TimePanel::new().with_timeline("sim_time").with_play_state(PlayState::Following))
}

/// The inner faces: left wall, bottom, slope or right wall.
fn tank_outline(scene: &Scene) -> Vec<(f32, f32)> {
    let t = &scene.tank;
    let (w, h) = (t.width_m as f32, t.height_m as f32);
    match t.slope {
        Some(s) => {
            let run = t.height_m / s.angle_deg.to_radians().tan();
            let top = (s.toe_x_m + run).min(t.width_m);
            let y_top = ((top - s.toe_x_m) * s.angle_deg.to_radians().tan()) as f32;
            vec![(0.0, h), (0.0, 0.0), (s.toe_x_m as f32, 0.0), (top as f32, y_top)]
        }
        None => vec![(0.0, h), (0.0, 0.0), (w, 0.0), (w, h)],
    }
}

/// A perceptual colour map (viridis, five anchors, linear between them) for `x` in [0, 1].
fn viridis(x: f64) -> rerun::Color {
    const A: [(f64, f64, f64); 5] = [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 } * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    rerun::Color::from_rgb(mix(A[k].0, A[k + 1].0), mix(A[k].1, A[k + 1].1), mix(A[k].2, A[k + 1].2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse() {
        assert_eq!(Target::parse("spawn"), Ok(Target::Spawn));
        assert_eq!(Target::parse("connect"), Ok(Target::Connect(None)));
        assert_eq!(Target::parse("connect=rerun+http://h:1/proxy"), Ok(Target::Connect(Some("rerun+http://h:1/proxy".into()))));
        assert_eq!(Target::parse("save=a.rrd"), Ok(Target::Save("a.rrd".into())));
        assert!(Target::parse("save=").is_err() && Target::parse("open").is_err());
    }
}
