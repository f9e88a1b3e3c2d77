//! Live logging to a Rerun viewer (`mrmps run --rerun ...`), with the `rerun` crate (SDK only).
//!
//! Entity paths (all in metres and seconds, on the `sim_time` timeline, with `step` as a second
//! timeline):
//!
//! - `tank`: the inner faces of the walls and the slope (static line strip);
//! - `bodies/<name>`: each rigid body's outline where it is;
//! - `particles/<role>/level<k>`: 2D points per role (`fluid`, `wall`, `ghost`,
//!   `moving_wall`, `moving_ghost`) and resolution level, radius half the level's spacing,
//!   coloured by the chosen field (`--color-by`: pressure, speed, n, level, free-surface);
//! - `probes/<name>`: every probe sample (front position, gauges, pressure, run-up);
//! - `stats/max_speed_m_s`, `stats/dt_s`, `stats/n_over_n0_min`, `stats/n_over_n0_max`;
//! - `energy/kinetic_j_per_m`, `energy/potential_j_per_m` (fluid, per metre of depth, potential
//!   measured from the bottom).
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

/// The points of one role and level: positions and colours.
type PointGroup = (Role, u8, Vec<(f32, f32)>, Vec<rerun::Color>);

/// An open recording.
pub struct Viewer {
    rec: rerun::RecordingStream,
    every: u64,
    color_by: ColorBy,
    scene: Scene,
    pressure_scale: f64,
    speed_scale: f64,
    g: f64,
}

fn rr_err(e: impl std::fmt::Display) -> String {
    format!("rerun: {e}")
}

impl Viewer {
    /// Opens the recording and logs the static tank.
    pub fn open(target: &Target, scene: &Scene, every: u64, color_by: ColorBy) -> Result<Self, String> {
        let builder = rerun::RecordingStreamBuilder::new("mrmps");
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
        let n = &scene.numerics;
        let g = (n.gravity_m_s2.0.powi(2) + n.gravity_m_s2.1.powi(2)).sqrt();
        let depth = scene.fluid.iter().map(|b| b.max_m.1).fold(0.0, f64::max);
        let v = Self {
            rec,
            every,
            color_by,
            scene: scene.clone(),
            pressure_scale: (n.density_kg_m3 * g * depth).max(1e-9),
            speed_scale: (2.0 * (g * depth).sqrt()).max(1e-9),
            g,
        };
        v.rec
            .log_static("tank", &rerun::LineStrips2D::new([tank_outline(scene)]).with_colors([rerun::Color::from_rgb(60, 60, 60)]))
            .map_err(rr_err)?;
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

    /// Logs the particles (`rows`, the current state), the bodies and the health and energy
    /// series.
    pub fn frame(&self, sim: &Simulation, rows: &[ParticleRow]) -> Result<(), String> {
        let t = sim.time();
        self.rec.set_time_sequence("step", sim.steps() as i64);
        self.rec.set_duration_secs("sim_time", t);
        let params = sim.params();
        let stats = sim.stats();
        let mut groups: Vec<PointGroup> = Vec::new();
        let (mut kinetic, mut potential) = (0.0, 0.0);
        for r in rows {
            if r.role == Role::Fluid {
                let m = params.rho0 * params.spacing(r.level).powi(2);
                kinetic += 0.5 * m * r.velocity.length_squared();
                potential += m * self.g * r.position.y;
            }
            let colour = self.colour(r, params.n0);
            let g = match groups.iter_mut().position(|(role, level, ..)| *role == r.role && *level == r.level) {
                Some(k) => &mut groups[k],
                None => {
                    groups.push((r.role, r.level, Vec::new(), Vec::new()));
                    groups.last_mut().unwrap()
                }
            };
            g.2.push((r.position.x as f32, r.position.y as f32));
            g.3.push(colour);
        }
        for (role, level, points, colours) in groups {
            let radius = 0.5 * params.spacing(level) as f32;
            self.rec
                .log(format!("particles/{}/level{level}", role.name()), &rerun::Points2D::new(points).with_radii([radius]).with_colors(colours))
                .map_err(rr_err)?;
        }
        for body in &self.scene.bodies {
            let d = body.motion.kinematics().displacement(t);
            let mut outline: Vec<(f32, f32)> = body.vertices_m.iter().map(|v| ((v.0 + d.x) as f32, (v.1 + d.y) as f32)).collect();
            outline.push(outline[0]);
            self.rec.log(format!("bodies/{}", body.name), &rerun::LineStrips2D::new([outline])).map_err(rr_err)?;
        }
        for (path, v) in [
            ("stats/max_speed_m_s", stats.max_speed),
            ("stats/dt_s", sim.dt()),
            ("stats/n_over_n0_min", stats.min_n_ratio),
            ("stats/n_over_n0_max", stats.max_n_ratio),
            ("energy/kinetic_j_per_m", kinetic),
            ("energy/potential_j_per_m", potential),
        ] {
            self.rec.log(path, &rerun::Scalars::new([v])).map_err(rr_err)?;
        }
        Ok(())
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
            ColorBy::Pressure => r.pressure / self.pressure_scale,
            ColorBy::Speed => r.velocity.length() / self.speed_scale,
            ColorBy::N => (r.number_density / n0 - 0.9) / 0.2,
            ColorBy::Level => f64::from(r.level) / 3.0,
            ColorBy::FreeSurface => {
                return if r.free_surface { rerun::Color::from_rgb(250, 200, 30) } else { rerun::Color::from_rgb(30, 100, 200) };
            }
        };
        viridis(x)
    }

    /// Sends everything logged so far.
    pub fn finish(self) -> Result<(), String> {
        self.rec.flush_blocking().map_err(rr_err)
    }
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
