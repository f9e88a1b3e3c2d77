//! Comparison of simulated series with published data, and the validation runs shared by the
//! tests and `cargo xtask`.

use crate::Simulation;
use crate::components::Role;
use crate::neighbours::ParticleTable;
use crate::probes::surface_level;
use crate::scene::{Probe, Scene};
use glam::DVec2;

/// Reads a two-column CSV with one header line (the format of `assets/`): `(x, y)` rows.
pub fn read_xy_csv(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut it = line.split(',');
        let parse = |s: Option<&str>| -> Result<f64, String> {
            s.ok_or_else(|| format!("line {}: expected two columns", k + 1))?.trim().parse::<f64>().map_err(|e| format!("line {}: {e}", k + 1))
        };
        rows.push((parse(it.next())?, parse(it.next())?));
    }
    Ok(rows)
}

/// Linear interpolation of `series` (sorted by x) at `x`; `None` outside its range.
pub fn interpolate(series: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = series.partition_point(|(sx, _)| *sx < x);
    if k == 0 {
        return (series.first()?.0 == x).then(|| series[0].1);
    }
    let (x0, y0) = series[k - 1];
    let (x1, y1) = *series.get(k)?;
    Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0))
}

/// Dam-break surge front in the dimensionless form of Martin & Moyce: `(T, Z)` with
/// `T = t sqrt(2 g / a)` and `Z = x / a`, from `(t_s, x_m)` rows.
pub fn front_dimensionless(front: &[(f64, f64)], a: f64, g: f64) -> Vec<(f64, f64)> {
    let k = (2.0 * g / a).sqrt();
    front.iter().map(|(t, x)| (t * k, x / a)).collect()
}

/// RMS of `Z_sim(T) - Z_data` over the data points with `T <= t_max`, the simulated series
/// interpolated at the data's `T`. Also returns the number of points used. Points beyond the
/// simulated range are an error (the run was too short).
pub fn rms_against(sim: &[(f64, f64)], data: &[(f64, f64)], t_max: f64) -> Result<(f64, usize), String> {
    let mut sum = 0.0;
    let mut n = 0;
    for (t, z) in data.iter().filter(|(t, _)| *t <= t_max) {
        let s = interpolate(sim, *t).ok_or_else(|| format!("T = {t} is outside the simulated series"))?;
        sum += (s - z).powi(2);
        n += 1;
    }
    if n == 0 {
        return Err("no data point in range".into());
    }
    Ok(((sum / n as f64).sqrt(), n))
}

/// The constant delay `tau >= 0` (in the units of `T`) that best aligns the simulated series
/// with the data, `Z_sim(T - tau)` against `Z_data(T)` over the data points with `T <= t_max`,
/// and the RMS at it: `(tau, rms)`. The experiments' time origin includes the opening of the
/// gate, which a simulation started from an instant release does not have, so the data lag
/// by about a constant. Scanned from 0 to `max_tau` in steps of `max_tau / 1000`; points whose
/// shifted time falls before the simulated series starts are left out of that shift's RMS.
pub fn best_time_shift(sim: &[(f64, f64)], data: &[(f64, f64)], t_max: f64, max_tau: f64) -> (f64, f64) {
    let mut best = (0.0, f64::INFINITY);
    for k in 0..=1000 {
        let tau = max_tau * k as f64 / 1000.0;
        let d: Vec<f64> = data.iter().filter(|(t, _)| *t <= t_max).filter_map(|&(t, z)| interpolate(sim, t - tau).map(|s| (s - z).powi(2))).collect();
        if d.is_empty() {
            continue;
        }
        let rms = (d.iter().sum::<f64>() / d.len() as f64).sqrt();
        if rms < best.1 {
            best = (tau, rms);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_time_shift_recovers_a_known_delay() {
        // A front Z = 1 + T^2 / 4 and "data" of the same law 0.3 later: the shift is 0.3
        // (within the scan's step, 0.001) and the RMS after it round-off plus the scan step.
        let sim: Vec<(f64, f64)> = (0..=400).map(|k| k as f64 * 0.01).map(|t| (t, 1.0 + t * t / 4.0)).collect();
        let data: Vec<(f64, f64)> = (4..=30).map(|k| k as f64 * 0.1).map(|t| (t, 1.0 + (t - 0.3).powi(2) / 4.0)).collect();
        let (tau, rms) = best_time_shift(&sim, &data, 3.0, 1.0);
        assert!((tau - 0.3).abs() < 1.5e-3 && rms < 2e-3, "tau {tau}, rms {rms}");
        assert!(rms_against(&sim, &data, 3.0).unwrap().0 > 0.1);
    }

    #[test]
    fn interpolation_and_rms() {
        let s = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)];
        assert_eq!(interpolate(&s, 0.5), Some(1.5));
        assert_eq!(interpolate(&s, 2.0), Some(4.0));
        assert_eq!(interpolate(&s, 0.0), Some(1.0));
        assert_eq!(interpolate(&s, 2.5), None);
        let data = [(0.5, 1.0), (1.5, 3.5), (9.0, 0.0)];
        let (rms, n) = rms_against(&s, &data, 2.0).unwrap();
        assert_eq!(n, 2);
        assert!((rms - ((0.25 + 0.25) / 2.0f64).sqrt()).abs() < 1e-12);
        assert!(rms_against(&s, &data, 10.0).is_err());
    }

    #[test]
    fn csv_with_header() {
        let rows = read_xy_csv("T [-],Z [-]\n0.41,1.11\n 0.84 , 1.22\n\n").unwrap();
        assert_eq!(rows, vec![(0.41, 1.11), (0.84, 1.22)]);
        assert!(read_xy_csv("h\n1\n").is_err());
    }
}

/// A run's first probe series and what the run cost.
#[derive(Clone, Debug)]
pub struct ProbeRun {
    /// `(t_s, value)` samples of the scene's first probe, from `t = 0`.
    pub series: Vec<(f64, f64)>,
    /// Steps taken.
    pub steps: u64,
    /// Particles in the run.
    pub particles: usize,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
}

/// Sound speeds of a round-off ensemble: `c0 + (k - (n + 1) / 2) step` for `k = 1..=n`, each
/// written to seven decimals (as `mrmps run --set numerics.sound_speed_m_s=...` takes them).
/// With `step` of a few `1e-6` m/s the runs are physically the same (the time step moves by
/// parts in `1e7`) and numerically different samples of the same chaotic flow: how far a
/// figure moves across them is how far one run's figure can be trusted.
pub fn round_off_sound_speeds(c0: f64, n: usize, step: f64) -> Vec<f64> {
    (1..=n).map(|k| format!("{:.7}", c0 + (k as f64 - (n as f64 + 1.0) / 2.0) * step).parse().unwrap()).collect()
}

/// The series averaged sample by sample over runs whose probe sampled at the same times (as
/// a scene's runs at round-off-sized different sound speeds do), to the shortest run's length.
pub fn mean_series(runs: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let len = runs.iter().map(Vec::len).min().unwrap_or(0);
    (0..len).map(|i| (runs[0][i].0, runs.iter().map(|r| r[i].1).sum::<f64>() / runs.len() as f64)).collect()
}

/// Largest distance in `Z = x / a` between two front series `(t_s, x_m)` sampled at the same
/// times (as the dam-break scenes' fronts at one spacing are), over the shorter of the two.
pub fn largest_front_distance(front: &[(f64, f64)], other: &[(f64, f64)], a: f64) -> f64 {
    front.iter().zip(other).map(|((_, p), (_, q))| (p - q).abs() / a).fold(0.0, f64::max)
}

/// Runs `scene` on `threads` threads until `until_s` and returns its first probe's series
/// (for the dam-break scenes, the surge front `(t_s, x_m)`). A blow-up is an error.
pub fn first_probe_series(scene: &Scene, threads: usize, until_s: f64) -> Result<ProbeRun, String> {
    let mut sim = Simulation::new(scene, threads)?;
    let mut series = Vec::new();
    let start = std::time::Instant::now();
    let mut take = |sim: &mut Simulation| series.extend(sim.drain_probe_samples().into_iter().filter(|s| s.0 == 0).map(|(_, t, v)| (t, v)));
    take(&mut sim);
    while sim.time() < until_s {
        sim.step().map_err(|b| format!("{}: {b}", scene.name))?;
        take(&mut sim);
    }
    Ok(ProbeRun { series, steps: sim.steps(), particles: sim.counts().total(), wall_s: start.elapsed().as_secs_f64() })
}

/// Speed bound of the hard cases: the largest Mach number `|u|/c` of a fluid particle in any
/// step. The shipped scenes choose `c` for Mach 0.1 at the front's speed (`2 sqrt(g H)`, METHOD.md
/// sec. 1); splashes off the far wall reach Mach 0.16-0.18 (measured 2026-12-16: the five
/// layouts of `tests/hard_cases.rs` 0.13-0.16, `cargo xtask stress` 0.13-0.18). At 0.25 the density errors of weak compressibility (of
/// order Mach^2) reach 6 %: past it the run is no longer the flow the scene models, though the
/// sound-speed guard (Mach 1) would let it go on.
pub const HARD_MAX_MACH: f64 = 0.25;

/// Compression bound of the hard cases: the largest `n/n0` of a fluid particle in any step.
/// Set on 2026-12-16 from `tests/hard_cases.rs` (1.057-1.105, the most with three levels), with
/// half as much again of the excess over 1. In linear-EOS terms 1.15 is a pressure of
/// `0.15 rho0 c^2` (184 kPa at 35 m/s), some 60 times the hydrostatic pressure at the foot of
/// the dam-break column. `cargo xtask stress` then measured 1.05-1.11 on every case but the
/// paper-resolution three-level dam break, 1.197: out of bounds, a finding (issue 12's note),
/// not a reason to move the bound. The crush guard (1.5) only catches a collapse.
pub const HARD_MAX_N_RATIO: f64 = 1.15;

/// What a hard case (issue 6, `cargo xtask stress` and `tests/hard_cases.rs`) measures: a run
/// to a time with every health guard on, the extremes of its fluid over every step and where
/// its fluid is at the end.
#[derive(Clone, Debug)]
pub struct HardRun {
    /// Particles in the run.
    pub particles: usize,
    /// Fluid particles in the run.
    pub fluid: usize,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
    /// Why the run stopped before the time, if it did (a health guard's message).
    pub error: Option<String>,
    /// Sound speed of the scene, m/s.
    pub sound_speed: f64,
    /// Largest fluid speed of any step, m/s.
    pub max_speed: f64,
    /// Largest `n/n0` of a fluid particle in any step.
    pub max_n_ratio: f64,
    /// When the largest speed and the largest `n/n0` were reached, s.
    pub extremes_at: (f64, f64),
    /// Fluid particles at the end outside the tank: more than half a spacing below the floor
    /// or past a side wall's inner face (through it, or over it and beyond). Water in the air
    /// above the tank, inside its walls, is not outside: a jet up a wall tops it.
    pub fluid_outside_tank: usize,
    /// Where the first of those is, m.
    pub first_outside: Option<DVec2>,
    /// Height of the lowest particle of a moving body at the end, m (infinite without one).
    pub lowest_body_m: f64,
    /// Highest fluid particle of any step (the jet up a wall, a splash), m, and when, s.
    pub highest_fluid: (f64, f64),
}

impl HardRun {
    /// Largest Mach number of a fluid particle in any step.
    pub fn max_mach(&self) -> f64 {
        self.max_speed / self.sound_speed
    }

    /// Checks the hard-case bounds: the run completed, no fluid particle left the tank, no
    /// fluid particle in any step was faster than [`HARD_MAX_MACH`] times the sound speed, and
    /// none was compressed beyond [`HARD_MAX_N_RATIO`]. On failure, what is out of bounds.
    pub fn check(&self) -> Result<(), String> {
        let (max_mach, max_n_ratio) = (HARD_MAX_MACH, HARD_MAX_N_RATIO);
        let mut bad = Vec::new();
        if let Some(e) = &self.error {
            bad.push(e.clone());
        }
        if self.fluid_outside_tank > 0 {
            let at = self.first_outside.unwrap_or(DVec2::NAN);
            bad.push(format!("{} fluid particles outside the tank (one at ({:.4}, {:.4}) m)", self.fluid_outside_tank, at.x, at.y));
        }
        if !(self.max_mach() <= max_mach) {
            bad.push(format!("largest Mach number {:.3} above {max_mach}", self.max_mach()));
        }
        if !(self.max_n_ratio <= max_n_ratio) {
            bad.push(format!("largest n/n0 {:.4} above {max_n_ratio}", self.max_n_ratio));
        }
        if bad.is_empty() { Ok(()) } else { Err(bad.join("; ")) }
    }

    /// The figures in one line: particles, steps, wall time, extremes, fluid outside.
    pub fn figures(&self) -> String {
        format!(
            "{} particles, {} steps, {:.0} s, largest speed {:.3} m/s (Mach {:.3}) at {:.3} s, largest n/n0 {:.4} at {:.3} s, highest fluid {:.3} m at {:.3} s, {} of {} fluid particles outside the tank",
            self.particles,
            self.steps,
            self.wall_s,
            self.max_speed,
            self.max_mach(),
            self.extremes_at.0,
            self.max_n_ratio,
            self.extremes_at.1,
            self.highest_fluid.0,
            self.highest_fluid.1,
            self.fluid_outside_tank,
            self.fluid
        )
    }
}

/// Runs `scene` on `threads` threads to `until_s` with every health guard on and measures it
/// ([`HardRun`]). A stop is reported in `error`, not as an `Err`; `Err` is a scene that does
/// not build.
pub fn hard_run(scene: &Scene, threads: usize, until_s: f64) -> Result<HardRun, String> {
    let mut sim = Simulation::new(scene, threads)?;
    let start = std::time::Instant::now();
    let mut error = None;
    let mut highest = (f64::NEG_INFINITY, 0.0);
    while sim.time() < until_s - 1e-12 {
        if let Err(b) = sim.step() {
            error = Some(b.to_string());
            break;
        }
        let t = sim.world().resource::<ParticleTable>();
        let top = t.pos.iter().zip(&t.role).filter(|(_, r)| **r == Role::Fluid).map(|(x, _)| x.y).fold(f64::NEG_INFINITY, f64::max);
        if top > highest.0 {
            highest = (top, sim.time());
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let ext = sim.extremes();
    let (l0, t) = (scene.numerics.spacing_m, &scene.tank);
    let inside = |x: DVec2| x.x >= -0.5 * l0 && x.x <= t.width_m + 0.5 * l0 && x.y >= -0.5 * l0;
    let rows = sim.particle_rows();
    let fluid: Vec<_> = rows.iter().filter(|r| r.role == Role::Fluid).collect();
    let outside: Vec<DVec2> = fluid.iter().map(|r| r.position).filter(|x| !inside(*x)).collect();
    Ok(HardRun {
        particles: rows.len(),
        fluid: fluid.len(),
        steps: sim.steps(),
        wall_s,
        error,
        sound_speed: scene.numerics.sound_speed_m_s,
        max_speed: ext.max_speed,
        max_n_ratio: ext.max_n_ratio,
        extremes_at: (ext.max_speed_at_s, ext.max_n_ratio_at_s),
        fluid_outside_tank: outside.len(),
        first_outside: outside.first().copied(),
        highest_fluid: highest,
        lowest_body_m: rows
            .iter()
            .filter(|r| matches!(r.role, Role::MovingWall | Role::MovingGhost))
            .map(|r| r.position.y)
            .fold(f64::INFINITY, f64::min),
    })
}

/// The still-water figures (issue 2's bounds): the first probe (a pressure probe) against
/// `rho g h`, the free surface, escapes, speeds and momentum.
#[derive(Clone, Debug)]
pub struct StillWater {
    /// Mean of the pressure probe over the last 0.5 s, Pa.
    pub probe_mean_pa: f64,
    /// `rho0 g h` at the probe, `h` its depth below the initial surface, Pa.
    pub rho_g_h_pa: f64,
    /// Probe samples in the last 0.5 s.
    pub late_samples: usize,
    /// Largest distance of the surface level (4-column gauge, [`surface_level`]) from the
    /// initial level at a quarter, half and three quarters of the tank, sampled every 50
    /// steps, m.
    pub worst_level_m: f64,
    /// Time of the sample with that largest distance, s.
    pub worst_level_at_s: f64,
    /// Largest `|eta|` read by the scene's wave gauges (`Probe::Gauge`), m; `None` without
    /// gauges.
    pub worst_gauge_m: Option<f64>,
    /// Largest distance of a fluid particle outside the tank's inner faces, m (0: none left).
    pub worst_escape_m: f64,
    /// Most fluid particles outside the tank's inner faces at one sample.
    pub most_outside: usize,
    /// Largest fluid speed after t = 1 s, m/s.
    pub max_speed_after_1s: f64,
    /// Largest fluid speed at the end, m/s.
    pub final_max_speed: f64,
    /// Total fluid momentum at the end, kg m/s per m of depth (masses `rho0 s^2`).
    pub momentum: DVec2,
    /// Kinetic energy of the fluid at the end, J per m of depth (water at rest has none: it is
    /// the energy the scheme put into spurious motion).
    pub kinetic_energy: f64,
    /// Largest kinetic energy of the fluid after t = 1 s (sampled every 50 steps), J per m.
    pub max_kinetic_energy_after_1s: f64,
    /// Share of the particle-steps in which a particle held its terms instead of evaluating
    /// them (per-level time steps; 0 otherwise).
    pub held_share: f64,
    /// At the end: the band-mean pressure of the fluid in the middle half of the tank against
    /// `rho g (h - y)`, RMS over bands one finest spacing high, as a fraction of `rho g h`
    /// (`h` the initial depth; [`hydrostatic_rms`], issue 16's profile).
    pub profile_rms: f64,
    /// The same over the particles themselves (their scatter about hydrostatics).
    pub particle_rms: f64,
}

/// The scene overrides (`(path, value)`, as `mrmps run --set` takes them) of the continuity
/// model that `cargo xtask pressure` and `validate` measure beside the paper's and the tests
/// hold to the same bounds: the density carried by the continuity equation with its diffusive
/// term and artificial viscosity (`DensityModel::Continuity`), the corrected pressure gradient
/// on every level (`GradientCorrection::All`), and gravity from the start (the carried density
/// starts hydrostatic; under a ramp it would start at `rho0` and the surface row would keep
/// `P = 0` instead of `rho g l0 / 2`), tension kept inside the fluid and the free surface
/// narrowed to where the neighbours lie to one side (`NegativePressure::Interior`,
/// `free_surface_asymmetry`: the stretched bulk of a dam break no longer reads `P = 0`), with
/// the clump floor from 7 % of crowding (`clump_margin` 0.07: with the tension and 0.1 a hard
/// case crowded past its bound). docs/method-choices.md, "Pressure quality", has how these
/// were chosen.
pub const CONTINUITY_MODEL: [(&str, &str); 5] = [
    ("numerics.density", "Continuity(diffusion: 0.2, viscosity: 0.1, clump_margin: 0.07)"),
    ("numerics.gradient_correction", "All"),
    ("numerics.gravity_ramp_s", "0"),
    ("numerics.negative_pressure", "Interior"),
    ("numerics.free_surface_asymmetry", "0.2"),
];

/// [`CONTINUITY_MODEL`] as overrides.
pub fn continuity_overrides() -> Vec<crate::overrides::Override> {
    CONTINUITY_MODEL.iter().map(|(path, value)| crate::overrides::Override { path: path.to_string(), value: value.to_string() }).collect()
}

/// Pressure against hydrostatics over `fluid` (`(position m, pressure Pa)` of fluid
/// particles): the RMS of the band-mean pressure against `rho_g (h - y)` over bands `band`
/// high (`y` the band's mean height), and the RMS of each particle's pressure against it, Pa.
pub fn hydrostatic_rms(fluid: impl Iterator<Item = (DVec2, f64)>, h: f64, band: f64, rho_g: f64) -> (f64, f64) {
    let mut bands: std::collections::BTreeMap<i64, (f64, f64, usize)> = Default::default();
    let (mut scatter, mut count) = (0.0, 0usize);
    for (x, p) in fluid {
        let e = bands.entry((x.y / band).floor() as i64).or_insert((0.0, 0.0, 0));
        e.0 += p;
        e.1 += x.y;
        e.2 += 1;
        scatter += (p - rho_g * (h - x.y)).powi(2);
        count += 1;
    }
    let profile: f64 = bands.values().map(|(p, y, n)| (p / *n as f64 - rho_g * (h - y / *n as f64)).powi(2)).sum();
    ((profile / bands.len().max(1) as f64).sqrt(), (scatter / count.max(1) as f64).sqrt())
}

/// Kinetic energy of the fluid particles of `t`, J per m of depth (masses `rho0 s^2`).
pub fn fluid_kinetic_energy(t: &ParticleTable, p: &crate::params::MpsParams) -> f64 {
    (0..t.len()).filter(|&i| t.role[i] == Role::Fluid).map(|i| 0.5 * p.rho0 * p.spacing(t.level[i]).powi(2) * t.vel[i].length_squared()).sum()
}

impl StillWater {
    /// Relative probe error, `mean / (rho g h) - 1`.
    pub fn probe_error(&self) -> f64 {
        self.probe_mean_pa / self.rho_g_h_pa - 1.0
    }
}

/// Runs a still-water scene (its first probe a pressure probe) to its end time.
pub fn still_water(scene: &Scene, threads: usize) -> Result<StillWater, String> {
    let depth = scene.fluid_top_m();
    let width = scene.tank.width_m;
    let Some(Probe::Pressure { at_m, .. }) = scene.probes.first() else {
        return Err(format!("{}: the first probe must be a pressure probe", scene.name));
    };
    let g = -scene.numerics.gravity_m_s2.1;
    let rho_g_h = scene.numerics.density_kg_m3 * g * (depth - at_m.1);
    let mut sim = Simulation::new(scene, threads)?;
    let end = scene.end_time_s;
    let mut late = Vec::new();
    let (mut level, mut escape, mut outside, mut speed) = (0.0f64, 0.0f64, 0usize, 0.0f64);
    let mut level_at = 0.0;
    let mut max_energy = 0.0f64;
    let (mut held, mut slot_steps) = (0usize, 0usize);
    let is_gauge: Vec<bool> = scene.probes.iter().map(|p| matches!(p, Probe::Gauge { .. })).collect();
    let mut gauge: Option<f64> = None;
    while sim.time() < end - 1e-12 {
        sim.step().map_err(|b| format!("{}: {b}", scene.name))?;
        if sim.time() > 1.0 {
            speed = speed.max(sim.stats().max_speed);
        }
        let active = &sim.world().resource::<ParticleTable>().active;
        held += active.iter().filter(|a| !**a).count();
        slot_steps += sim.counts().total();
        for (k, t, p) in sim.drain_probe_samples() {
            if k == 0 && t >= end - 0.5 - 1e-9 {
                late.push(p);
            }
            if is_gauge[k] {
                // A dry gauge (NaN) is as bad as it gets.
                gauge = Some(if p.is_finite() { gauge.unwrap_or(0.0).max(p.abs()) } else { f64::INFINITY });
            }
        }
        if sim.steps().is_multiple_of(50) {
            let table = sim.world().resource::<ParticleTable>();
            for x in [0.25 * width, 0.5 * width, 0.75 * width] {
                let d = (surface_level(table, &sim.params(), x, 4) - depth).abs();
                if d > level {
                    (level, level_at) = (d, sim.time());
                }
            }
            let mut out_now = 0;
            for (p, r) in table.pos.iter().zip(&table.role) {
                if *r == Role::Fluid {
                    let out = (-p.x).max(p.x - width).max(-p.y);
                    if out > 0.0 {
                        out_now += 1;
                        escape = escape.max(out);
                    }
                }
            }
            outside = outside.max(out_now);
            if sim.time() > 1.0 {
                max_energy = max_energy.max(fluid_kinetic_energy(table, &sim.params()));
            }
        }
    }
    let p = sim.params();
    let t = sim.world().resource::<ParticleTable>();
    let momentum = (0..t.len()).filter(|&i| t.role[i] == Role::Fluid).map(|i| t.vel[i] * p.rho0 * p.spacing(t.level[i]).powi(2)).sum();
    let middle =
        (0..t.len()).filter(|&i| t.role[i] == Role::Fluid && (0.25 * width..=0.75 * width).contains(&t.pos[i].x)).map(|i| (t.pos[i], t.p[i]));
    let (profile, scatter) = hydrostatic_rms(middle, depth, p.l0, p.rho0 * g);
    let rho_g_depth = p.rho0 * g * depth;
    Ok(StillWater {
        profile_rms: profile / rho_g_depth,
        particle_rms: scatter / rho_g_depth,
        probe_mean_pa: late.iter().sum::<f64>() / late.len() as f64,
        rho_g_h_pa: rho_g_h,
        late_samples: late.len(),
        worst_level_m: level,
        worst_level_at_s: level_at,
        worst_gauge_m: gauge,
        worst_escape_m: escape,
        most_outside: outside,
        max_speed_after_1s: speed,
        final_max_speed: sim.stats().max_speed,
        momentum,
        kinetic_energy: fluid_kinetic_energy(t, &p),
        max_kinetic_energy_after_1s: max_energy,
        held_share: held as f64 / slot_steps.max(1) as f64,
    })
}

/// What the landslide comparison (issue 4) needs from one run.
#[derive(Clone, Debug)]
pub struct LandslideRun {
    /// Every gauge's `(t_s, eta_m)` series, by probe name, in scene order.
    pub gauges: Vec<(String, Vec<(f64, f64)>)>,
    /// Every profile, `(requested time, (x_m, eta_m) points)`.
    pub profiles: Vec<(f64, Vec<(f64, f64)>)>,
    /// First output time at which the water strikes the part of the slope that the slide has
    /// uncovered ([`landslide_run`] defines it), s; `None` if it never does.
    pub strike_s: Option<f64>,
    /// `(t_s, N/m)`: the pressure force on the slope's wall particles above the slide's upper
    /// corner (`sum P l0` over them), at the output cadence.
    pub slope_force: Vec<(f64, f64)>,
    /// Steps taken.
    pub steps: u64,
    /// Particles in the run.
    pub particles: usize,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
}

impl LandslideRun {
    /// Time and height of the largest elevation of gauge `name` at or after `from_s`.
    pub fn peak(&self, name: &str, from_s: f64) -> Option<(f64, f64)> {
        let (_, series) = self.gauges.iter().find(|(n, _)| n == name)?;
        series.iter().copied().filter(|(t, e)| *t >= from_s - 1e-9 && e.is_finite()).max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// Differences between two profiles taken at the same points: RMS and largest `|a - b|` over
/// the points wet in both, and the `x` of the largest, m.
pub fn profile_difference(a: &[(f64, f64)], b: &[(f64, f64)]) -> Result<(f64, f64, f64), String> {
    if a.len() != b.len() {
        return Err(format!("profiles of {} and {} points", a.len(), b.len()));
    }
    let d: Vec<(f64, f64)> = a.iter().zip(b).filter(|(p, q)| p.1.is_finite() && q.1.is_finite()).map(|(p, q)| (p.0, p.1 - q.1)).collect();
    if d.is_empty() {
        return Err("no point is wet in both profiles".into());
    }
    let rms = (d.iter().map(|(_, v)| v * v).sum::<f64>() / d.len() as f64).sqrt();
    let (x, worst) = d.iter().copied().max_by(|p, q| p.1.abs().total_cmp(&q.1.abs())).unwrap();
    Ok((rms, worst.abs(), x))
}

/// Runs a landslide scene (a slope and one moving body) to `until_s` and collects its gauges,
/// profiles and the strike time. The strike: the slide uncovers the slope above its upper
/// corner as it goes down, and a film of water one particle thick follows it down the face
/// with no pressure (it is free surface); the water strikes the face when the pressure force on
/// the face's wall particles more than two spacings above the corner first exceeds that of
/// water two spacings deep on two spacings of face, `rho0 g (2 l0)^2` (24.5 N/m at the paper's
/// 2.5 cm). The film alone stays under a third of that.
pub fn landslide_run(scene: &Scene, threads: usize, until_s: f64) -> Result<LandslideRun, String> {
    let slope = scene.tank.slope.ok_or("the scene has no slope")?;
    let body = scene.bodies.first().ok_or("the scene has no body")?;
    let l0 = scene.numerics.spacing_m;
    // The body's upper corner on the face.
    let corner = body
        .vertices_m
        .iter()
        .filter(|v| slope.depth_below(v.0, v.1).abs() < 1e-6 * l0)
        .map(|v| DVec2::new(v.0, v.1))
        .max_by(|a, b| a.y.total_cmp(&b.y))
        .ok_or("the body has no corner on the slope")?;
    let names: Vec<Option<String>> = scene.probes.iter().map(|p| matches!(p, Probe::Gauge { .. }).then(|| p.name().to_string())).collect();
    let mut gauges: Vec<(String, Vec<(f64, f64)>)> = names.iter().flatten().map(|n| (n.clone(), Vec::new())).collect();
    let mut profiles = Vec::new();
    let mut strike = None;
    let mut slope_force = Vec::new();
    let g = (scene.numerics.gravity_m_s2.0.powi(2) + scene.numerics.gravity_m_s2.1.powi(2)).sqrt();
    let threshold = scene.numerics.density_kg_m3 * g * (2.0 * l0) * (2.0 * l0);
    let mut sim = Simulation::new(scene, threads)?;
    let start = std::time::Instant::now();
    let mut take = |sim: &mut Simulation, strike: &mut Option<f64>, slope_force: &mut Vec<(f64, f64)>| {
        let samples = sim.drain_probe_samples();
        let sampled = !samples.is_empty();
        for (k, t, v) in samples {
            if let Some(name) = &names[k] {
                gauges.iter_mut().find(|(n, _)| n == name).unwrap().1.push((t, v));
            }
        }
        profiles.extend(sim.drain_profiles().into_iter().map(|(_, t, v)| (t, v)));
        if sampled {
            let c = corner + body.motion.kinematics().displacement(sim.time());
            let t = sim.world().resource::<ParticleTable>();
            let force: f64 = (0..t.len())
                .filter(|&i| t.role[i] == Role::Wall && slope.depth_below(t.pos[i].x, t.pos[i].y) > 0.0 && t.pos[i].y > c.y + 2.0 * l0)
                .map(|i| t.p[i] * l0)
                .sum();
            slope_force.push((sim.time(), force));
            if strike.is_none() && force > threshold {
                *strike = Some(sim.time());
            }
        }
    };
    take(&mut sim, &mut strike, &mut slope_force);
    while sim.time() < until_s - 1e-12 {
        sim.step().map_err(|b| format!("{}: {b}", scene.name))?;
        take(&mut sim, &mut strike, &mut slope_force);
    }
    Ok(LandslideRun {
        gauges,
        profiles,
        strike_s: strike,
        slope_force,
        steps: sim.steps(),
        particles: sim.counts().total(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// A fluid block in whole spacings `l0`: lower-left corner, upper-right corner, level.
pub type LatticeBlock = ((u32, u32), (u32, u32), u8);

/// `scene` (a dam break) with its fluid replaced by `blocks` (in spacings of its `l0`) and its
/// coarser levels by `levels` (spacing ratios): the multi-resolution layouts of the stress
/// cases and the report.
pub fn with_layout(scene: &Scene, name: &str, levels: &[u32], blocks: &[LatticeBlock]) -> Scene {
    let mut s = scene.clone();
    let l0 = s.numerics.spacing_m;
    s.name = name.to_string();
    s.levels = levels.iter().map(|&r| crate::scene::LevelSpec { spacing_ratio: r, layout: Default::default() }).collect();
    s.fluid = blocks
        .iter()
        .map(|&((x0, y0), (x1, y1), level)| crate::scene::FluidBlock {
            min_m: (x0 as f64 * l0, y0 as f64 * l0),
            max_m: (x1 as f64 * l0, y1 as f64 * l0),
            level,
        })
        .collect();
    s
}

/// The hard-case layouts of tests/hard_cases.rs (and `cargo xtask diag hard_samples`): `mr`
/// (scenes/dam_break_mr.ron) at twice its spacing in a tank twice as high (the jet up the far
/// wall tops the paper's walls at about 0.4 s), a column of 40 x 80 spacings.
pub fn hard_test_layouts(mr: &Scene) -> Vec<Scene> {
    let mut mr = mr.clone();
    mr.numerics.spacing_m *= 2.0;
    mr.tank.height_m *= 2.0;
    hard_dam_break_layouts(&mr, 40, 80)
}

/// The multi-resolution dam-break layouts of the hard cases for a column `w x h` spacings wide
/// and high (80 x 160 at the paper's spacing, where they are 63 x 120 at `alpha` = 3, 64 x 120
/// at `alpha` = 4, 48 x 96 at level 2 inside 64 x 128 at level 1, 64 x 160 up to the surface,
/// and 40 x 40 at the bottom right): `alpha` = 3 and 4, three levels (1, 2, 4), a coarse region
/// up to the free surface, and a coarse region at the front that the surge carries into the
/// splash on the far wall. `w` must be a multiple of 10 and `h` of 20.
pub fn hard_dam_break_layouts(mr: &Scene, w: u32, h: u32) -> Vec<Scene> {
    let down = |v: u32, m: u32| v - v % m;
    let (c, y) = (down(w * 4 / 5, 4), down(h * 3 / 4, 12));
    let (x3, x2, y2, y1) = (down(c, 3), down(w * 3 / 5, 4), down(h * 3 / 5, 4), down(h * 4 / 5, 2));
    vec![
        with_layout(mr, "alpha 3", &[3], &[((0, 0), (x3, y), 1), ((x3, 0), (w, y), 0), ((0, y), (w, h), 0)]),
        with_layout(mr, "alpha 4", &[4], &[((0, 0), (c, y), 1), ((c, 0), (w, y), 0), ((0, y), (w, h), 0)]),
        with_layout(
            mr,
            "three levels 1, 2, 4",
            &[2, 4],
            &[((0, 0), (x2, y2), 2), ((x2, 0), (c, y2), 1), ((0, y2), (c, y1), 1), ((c, 0), (w, y1), 0), ((0, y1), (w, h), 0)],
        ),
        with_layout(mr, "coarse up to the free surface", &[2], &[((0, 0), (c, h), 1), ((c, 0), (w, h), 0)]),
        with_layout(
            mr,
            "coarse front carried into the splash",
            &[2],
            &[((w / 2, 0), (w, w / 2), 1), ((0, 0), (w / 2, w / 2), 0), ((0, w / 2), (w, h), 0)],
        ),
    ]
}
