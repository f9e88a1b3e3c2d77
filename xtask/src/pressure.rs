//! `cargo xtask pressure [--only still|dam|impact] [--model paper|continuity] [--set PATH=VALUE
//! ...] [--members K]` (the overrides on every scene it runs, to measure an option): how far
//! the pressure field can be trusted (issue 16), measured on the shipped scenes as they are
//! (`paper`: the number-density pressure of Eq. 7) and with the continuity density
//! ([`CONTINUITY`]: the scene overrides that switch it on), side by side.
//!
//! `--members K` (default 1) runs every case (the still water, the dam break and the impact)
//! `K` times: member 0 the
//! scene as it is, member `m` the same particles spawned in another order (the largest fluid
//! block cut in two at the lattice line nearest `m / K` of its width, [`member`]), so that the
//! same sums are taken in another order: the runs differ by round-off alone, which these
//! flows amplify (docs/method-choices.md, "How far one run's figures can be trusted"). The
//! spread over the members is what a figure is worth.
//!
//! - **Still water** (`still_water`, `still_water_mr`, `still_water_3level`, to their end time,
//!   2 s): the fluid in the middle half of the tank, in bands one finest spacing high; the
//!   band-mean pressure against hydrostatics `rho g (h - y)` (`h` the initial depth, `y` the
//!   band's mean height), RMS over the bands in % of `rho g h` (the profile), and the same over
//!   the particles themselves (the scatter about it).
//! - **Dam break** (`dam_break`, the paper's, to 0.35 s): a `Pressure` probe on the far wall
//!   3 mm above the floor (at (0.584, 0.003) m, fluid within `re`), sampled every step. The
//!   noise ratio is the largest raw sample over the largest of its 5 ms moving median (centred
//!   window); the peak and its time; the same at 0.5 ms sampling (every 0.5 ms from the
//!   start, as the issue measured it). The series goes to `docs/validation/pressure_wall.csv`
//!   and `.png` (in `rho g H`, `H` = 0.292 m). At t = 0.3 s, the share of interior fluid
//!   particles with `P = 0`: interior meaning a fluid or wall (any boundary role) particle in
//!   each of the eight 45-degree sectors around it within 2 `l0`.
//! - **Impact on a wall** (`dam_break_impact`, Zhou, De Kat & Buchner 1999 / Buchner 2002, to
//!   T = t sqrt(g/H) = 7.3): sensors P1 and P2 on the right wall, sampled every step, against
//!   the measured series (`assets/buchner_2002_pressure_p{1,2}.csv`): the first impact's peak
//!   (T < 4) and the later one (T > 5), raw and 5 ms median, against the measured ones; the RMS
//!   of the 5 ms median against the data over the measured times; the noise ratio.
//!   `docs/validation/pressure_impact.png`.

use mrmps_engine::Simulation;
use mrmps_engine::components::Role;
use mrmps_engine::overrides::Override;
use mrmps_engine::scene::Scene;
use mrmps_engine::sim::ParticleRow;
use std::fmt::Write as _;
use std::time::Instant;

/// Gravity, m/s^2.
const G: f64 = 9.81;

/// The overrides of the `continuity` model (how they were chosen: docs/method-choices.md).
pub use mrmps_engine::validation::CONTINUITY_MODEL as CONTINUITY;

/// A way of computing the pressure, measured side by side.
#[derive(Clone, Copy, PartialEq)]
enum Model {
    /// The shipped scenes as they are.
    Paper,
    /// With [`CONTINUITY`].
    Continuity,
}

impl Model {
    fn name(self) -> &'static str {
        match self {
            Model::Paper => "paper",
            Model::Continuity => "continuity",
        }
    }
    fn overrides(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Model::Paper => &[],
            Model::Continuity => &CONTINUITY,
        }
    }
}

/// `scene` as member `m` of `k` (`--members`): for `m > 0` its largest fluid block cut in two
/// side by side at the lattice line nearest `m / k` of its width. The particles are the same
/// (a level-0 block's sites are computed from the global lattice index; a coarser block's from
/// its corner, so to round-off); only their spawn order, and so the order of every sum, changes.
pub fn member(scene: &Scene, m: usize, k: usize) -> Scene {
    let mut s = scene.clone();
    if m == 0 {
        return s;
    }
    let area = |b: &mrmps_engine::scene::FluidBlock| (b.max_m.0 - b.min_m.0) * (b.max_m.1 - b.min_m.1);
    let Some(big) = (0..s.fluid.len()).max_by(|&a, &b| area(&s.fluid[a]).total_cmp(&area(&s.fluid[b]))) else { return s };
    let block = s.fluid[big].clone();
    let spacing = s.numerics.spacing_m * s.spacing_ratio(block.level) as f64;
    let cells = ((block.max_m.0 - block.min_m.0) / spacing).round() as usize;
    let cut = ((m * cells) as f64 / k as f64).round().clamp(1.0, (cells.max(2) - 1) as f64);
    let x = block.min_m.0 + cut * spacing;
    s.fluid[big].max_m.0 = x;
    s.fluid.push(mrmps_engine::scene::FluidBlock { min_m: (x, block.min_m.1), ..block });
    s
}

pub fn run(args: &[String]) -> Result<(), String> {
    let only = crate::flag_value(args, "--only");
    if !matches!(only, None | Some("still") | Some("dam") | Some("impact")) {
        return Err("usage: cargo xtask pressure [--only still|dam|impact] [--model paper|continuity] [--set PATH=VALUE ...] [--members K]".into());
    }
    let members = match crate::flag_value(args, "--members") {
        None => 1,
        Some(k) => k.parse::<usize>().ok().filter(|k| *k >= 1).ok_or(format!("--members {k}: a whole number >= 1"))?,
    };
    let models = match crate::flag_value(args, "--model") {
        None => vec![Model::Paper, Model::Continuity],
        Some("paper") => vec![Model::Paper],
        Some("continuity") => vec![Model::Continuity],
        Some(m) => return Err(format!("--model {m}: paper or continuity")),
    };
    for (path, value) in CONTINUITY {
        println!("model continuity: {path}={value}");
    }
    // Overrides applied to every scene measured (an option on and off, side by side).
    let sets = crate::set_overrides(args)?;
    for o in &sets {
        println!("override on every scene: {o}");
    }
    // The files in docs/ are written only for the shipped scenes as they are, with both models.
    let write = sets.is_empty() && models.len() == 2;
    if only.is_none() || only == Some("still") {
        still_water(&sets, &models, members)?;
    }
    if only.is_none() || only == Some("dam") {
        dam_break(&sets, &models, write, members)?;
    }
    if only.is_none() || only == Some("impact") {
        impact(&sets, &models, write, members)?;
    }
    Ok(())
}

/// The shipped scene `name` with the `model`'s overrides, the command line's `sets`, then the
/// measurement's own `extra` ones (`(path, value)`), parsed and validated once.
fn load(name: &str, model: Model, sets: &[Override], extra: &[(&str, &str)]) -> Result<Scene, String> {
    let pairs = |v: &[(&str, &str)]| v.iter().map(|(path, value)| Override { path: path.to_string(), value: value.to_string() }).collect::<Vec<_>>();
    let overrides: Vec<Override> = pairs(model.overrides()).into_iter().chain(sets.iter().cloned()).chain(pairs(extra)).collect();
    Scene::load_with(&crate::root().join("scenes").join(name), &overrides).map(|(scene, _)| scene).map_err(|e| e.to_string())
}

/// The largest sample of `series` (`(t, value)`) and its time, among those with `t` in
/// `range`: `(t, value)`, `(NaN, -inf)` for none.
fn peak(series: &[(f64, f64)], range: std::ops::Range<f64>) -> (f64, f64) {
    series.iter().filter(|p| range.contains(&p.0)).fold((f64::NAN, f64::NEG_INFINITY), |a, &p| if p.1 > a.1 { p } else { a })
}

/// Over the whole series.
const ALL_TIMES: std::ops::Range<f64> = f64::NEG_INFINITY..f64::INFINITY;

fn still_water(sets: &[Override], models: &[Model], members: usize) -> Result<(), String> {
    println!("still water at the end of the run: pressure against rho g (h - y), middle half of the tank");
    println!(
        "{:>20} {:>11} {:>6} {:>9} {:>7} {:>9} {:>22} {:>24}",
        "scene", "model", "member", "particles", "t [s]", "wall [s]", "profile RMS [% rho g h]", "particles RMS [% rho g h]"
    );
    let mut spreads = Vec::new();
    for (name, &model) in ["still_water.ron", "still_water_mr.ron", "still_water_3level.ron"].iter().flat_map(|n| models.iter().map(move |m| (n, m)))
    {
        let mut profiles = Vec::new();
        for m in 0..members {
            let scene = member(&load(name, model, sets, &[])?, m, members);
            let start = Instant::now();
            let mut sim = Simulation::new(&scene, 2)?;
            while sim.time() < scene.end_time_s - 1e-12 {
                sim.step().map_err(|b| format!("{name}: {b}"))?;
            }
            let wall = start.elapsed().as_secs_f64();
            let h = scene.fluid_top_m();
            let width = scene.tank.width_m;
            let p = sim.params();
            let rho_g_h = p.rho0 * G * h;
            let rows = sim.particle_rows();
            let middle: Vec<&ParticleRow> =
                rows.iter().filter(|r| r.role == Role::Fluid && (0.25 * width..=0.75 * width).contains(&r.position.x)).collect();
            let (profile, scatter) = mrmps_engine::validation::hydrostatic_rms(middle.iter().map(|r| (r.position, r.pressure)), h, p.l0, p.rho0 * G);
            println!(
                "{:>20} {:>11} {m:>6} {:>9} {:>7.3} {:>9.1} {:>22.3} {:>24.3}",
                scene.name,
                model.name(),
                sim.counts().total(),
                sim.time(),
                wall,
                100.0 * profile / rho_g_h,
                100.0 * scatter / rho_g_h
            );
            profiles.push(100.0 * profile / rho_g_h);
        }
        spreads.push(format!(
            "{} {}: profile RMS over {members} members {}",
            name.trim_end_matches(".ron"),
            model.name(),
            spread(&profiles, 3, " %")
        ));
    }
    if members > 1 {
        for line in &spreads {
            println!("{line}");
        }
    }
    Ok(())
}

/// `"LOW to HIGH{unit} (mean MEAN)"` of `v`, with `digits` decimals.
fn spread(v: &[f64], digits: usize, unit: &str) -> String {
    let low = v.iter().copied().fold(f64::INFINITY, f64::min);
    let high = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    format!("{low:.digits$} to {high:.digits$}{unit} (mean {mean:.digits$})")
}

fn dam_break(sets: &[Override], models: &[Model], write: bool, members: usize) -> Result<(), String> {
    let mut runs = Vec::new();
    for &model in models {
        let mut figures = Vec::new();
        for m in 0..members {
            let run = dam_break_run(model, sets, m, members)?;
            figures.push(run.figures);
            if m == 0 {
                runs.push((model, run.series, run.median, run.rho_g_h));
            }
        }
        if members > 1 {
            let col = |k: usize, digits: usize, unit: &str| spread(&figures.iter().map(|f| f[k]).collect::<Vec<f64>>(), digits, unit);
            println!(
                "dam break, model {}, over {members} members: interior P = 0 {}; noise ratio every step {}, every 0.5 ms {}",
                model.name(),
                col(0, 1, " %"),
                col(1, 2, ""),
                col(2, 2, "")
            );
        }
    }
    if !write {
        return Ok(());
    }
    let dir = crate::root().join("docs/validation");
    let mut csv = String::from("model,t_s,p_pa,p_over_rho_g_h,median_5ms_over_rho_g_h\n");
    let mut lines = Vec::new();
    for (model, series, median, rho_g_h) in &runs {
        for (k, &(t, p)) in series.iter().enumerate() {
            let _ = writeln!(csv, "{},{t},{p},{},{}", model.name(), p / rho_g_h, median[k] / rho_g_h);
        }
        let norm: Vec<(f64, f64)> = series.iter().map(|&(t, p)| (t, p / rho_g_h)).collect();
        let med: Vec<(f64, f64)> = series.iter().zip(median).map(|(&(t, _), &m)| (t, m / rho_g_h)).collect();
        lines.push((format!("{}, every step", model.name()), norm));
        lines.push((format!("{}, 5 ms moving median", model.name()), med));
    }
    std::fs::write(dir.join("pressure_wall.csv"), csv).map_err(|e| e.to_string())?;
    crate::chart::lines_and_markers(
        &dir.join("pressure_wall.png"),
        "Dam break: pressure on the far wall 3 mm above the floor",
        "t [s]",
        "P / (rho g H)",
        &lines,
        &[],
    )?;
    println!("wrote docs/validation/pressure_wall.csv and pressure_wall.png");
    Ok(())
}

/// One dam-break run: the wall sensor's series `(t, P Pa)`, its 5 ms moving median, `rho g H`
/// (Pa) and the figures `[interior P = 0 %, noise ratio every step, every 0.5 ms]`.
struct DamRun {
    series: Vec<(f64, f64)>,
    median: Vec<f64>,
    rho_g_h: f64,
    figures: [f64; 3],
}

/// One dam-break run of `model`, member `m` of `members`, printing its figures.
fn dam_break_run(model: Model, sets: &[Override], m: usize, members: usize) -> Result<DamRun, String> {
    let scene = load(
        "dam_break.ron",
        model,
        sets,
        &[
            ("probes", "[SurgeFront(name: \"front\"), Pressure(name: \"wall\", at_m: (0.584, 0.003))]"),
            // Shorter than any time step: a sample every step.
            ("output.every_s", "1e-7"),
        ],
    )?;
    let scene = member(&scene, m, members);
    let wall_probe = scene.probes.iter().position(|p| p.name() == "wall").expect("set above");
    let height = scene.fluid_top_m();
    let start = Instant::now();
    let mut sim = Simulation::new(&scene, 2)?;
    let rho_g_h = sim.params().rho0 * G * height;
    let (mut series, mut at_03) = (Vec::new(), None);
    while sim.time() < 0.35 - 1e-12 {
        sim.step().map_err(|b| format!("dam_break ({}): {b}", model.name()))?;
        series.extend(sim.drain_probe_samples().into_iter().filter(|s| s.0 == wall_probe && s.2.is_finite()).map(|s| (s.1, s.2)));
        if at_03.is_none() && sim.time() >= 0.3 - 1e-12 {
            at_03 = Some((sim.time(), sim.particle_rows()));
        }
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "dam break, model {}{} (paper, {} particles, {} steps to {:.3} s in {wall:.0} s): wall sensor at (0.584, 0.003) m, in rho g H = {rho_g_h:.1} Pa",
        model.name(),
        if members > 1 { format!(", member {m}") } else { String::new() },
        sim.counts().total(),
        sim.steps(),
        sim.time()
    );
    let median = moving_median(&series, 0.005);
    let every = noise(&series, &median);
    // The sampling: the first sample at or after each multiple of 0.5 ms.
    let mut coarse = Vec::new();
    for &(t, p) in &series {
        if coarse.last().is_none_or(|&(tl, _): &(f64, f64)| (t / 5e-4 + 1e-9).floor() > (tl / 5e-4 + 1e-9).floor()) {
            coarse.push((t, p));
        }
    }
    let half_ms = noise(&coarse, &moving_median(&coarse, 0.005));
    println!("{:>22} {:>8} {:>14} {:>10} {:>20} {:>12}", "sampling", "samples", "peak [rho g H]", "at t [s]", "median peak [rho g H]", "noise ratio");
    for (label, n, r) in [("every step", series.len(), every), ("every 0.5 ms", coarse.len(), half_ms)] {
        println!(
            "{label:>22} {n:>8} {:>14.2} {:>10.4} {:>20.2} {:>12.2}",
            r.peak / rho_g_h,
            r.peak_t,
            r.median_peak / rho_g_h,
            r.peak / r.median_peak
        );
    }
    let (t03, rows) = at_03.ok_or("the run did not reach 0.3 s")?;
    let l0 = sim.params().l0;
    let mut i = interior_pressure(&rows, l0);
    println!(
        "at t = {t03:.4} s: {} of {} interior fluid particles have P = 0 ({:.1} %; {} of them flagged free surface)",
        i.zero,
        i.count,
        100.0 * i.zero as f64 / i.count as f64,
        i.zero_flagged
    );
    if !i.negative.is_empty() {
        // Tension kept inside the fluid (NegativePressure::Interior or Keep): how much.
        i.negative.sort_by(f64::total_cmp);
        let q = |f: f64| i.negative[((f * i.negative.len() as f64) as usize).min(i.negative.len() - 1)];
        println!(
            "                 {} have P < 0 ({:.1} %): median {:.0} Pa, 1st percentile {:.0} Pa ({:.2} rho g H), lowest {:.0} Pa",
            i.negative.len(),
            100.0 * i.negative.len() as f64 / i.count as f64,
            q(0.5),
            q(0.01),
            q(0.01) / rho_g_h,
            i.negative[0]
        );
    }
    let figures = [100.0 * i.zero as f64 / i.count as f64, every.peak / every.median_peak, half_ms.peak / half_ms.median_peak];
    Ok(DamRun { series, median, rho_g_h, figures })
}

/// The largest sample and its time, and the largest value of the moving median.
#[derive(Clone, Copy)]
struct Noise {
    peak: f64,
    peak_t: f64,
    median_peak: f64,
}

/// Of `series` and its moving `median` (one value per sample).
fn noise(series: &[(f64, f64)], median: &[f64]) -> Noise {
    let (peak_t, peak) = peak(series, ALL_TIMES);
    let median_peak = median.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Noise { peak, peak_t, median_peak }
}

/// The median of the samples within `window / 2` of each sample's time.
fn moving_median(series: &[(f64, f64)], window: f64) -> Vec<f64> {
    let (mut lo, mut hi) = (0, 0);
    let mut out = Vec::with_capacity(series.len());
    let mut buf = Vec::new();
    for &(t, _) in series {
        while series[lo].0 < t - 0.5 * window {
            lo += 1;
        }
        while hi < series.len() && series[hi].0 <= t + 0.5 * window {
            hi += 1;
        }
        buf.clear();
        buf.extend(series[lo..hi].iter().map(|s| s.1));
        buf.sort_by(f64::total_cmp);
        let m = buf.len();
        out.push(if m % 2 == 1 { buf[m / 2] } else { 0.5 * (buf[m / 2 - 1] + buf[m / 2]) });
    }
    out
}

/// The pressure of the interior fluid particles: interior meaning a fluid or boundary
/// particle in each of the eight 45-degree sectors around it within `2 l0`.
struct Interior {
    /// Interior fluid particles.
    count: usize,
    /// Of them, with `P = 0`.
    zero: usize,
    /// Of the zeros, flagged free surface.
    zero_flagged: usize,
    /// Their pressures below 0 (a scene that keeps tension inside the fluid), Pa.
    negative: Vec<f64>,
}

fn interior_pressure(rows: &[ParticleRow], l0: f64) -> Interior {
    let reach = 2.0 * l0;
    let cell = |p: glam::DVec2| ((p.x / reach).floor() as i64, (p.y / reach).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, r) in rows.iter().enumerate() {
        grid.entry(cell(r.position)).or_default().push(k);
    }
    let mut out = Interior { count: 0, zero: 0, zero_flagged: 0, negative: Vec::new() };
    for r in rows.iter().filter(|r| r.role == Role::Fluid) {
        let (cx, cy) = cell(r.position);
        let mut sectors = 0u8;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.get(&(cx + dx, cy + dy)).map_or(&[][..], |v| v.as_slice()) {
                    let d = rows[j].position - r.position;
                    let d2 = d.length_squared();
                    if d2 > 0.0 && d2 < reach * reach {
                        let a = d.y.atan2(d.x).rem_euclid(std::f64::consts::TAU);
                        sectors |= 1 << ((a / std::f64::consts::FRAC_PI_4) as u32).min(7);
                    }
                }
            }
        }
        if sectors == 0xff {
            out.count += 1;
            if r.pressure == 0.0 {
                out.zero += 1;
                out.zero_flagged += usize::from(r.free_surface);
            } else if r.pressure < 0.0 {
                out.negative.push(r.pressure);
            }
        }
    }
    out
}

fn impact(sets: &[Override], models: &[Model], write: bool, members: usize) -> Result<(), String> {
    let root = crate::root();
    let data: Vec<Vec<(f64, f64)>> = (1..=2)
        .map(|k| {
            let file = format!("buchner_2002_pressure_p{k}.csv");
            mrmps_engine::validation::read_xy_csv(&std::fs::read_to_string(root.join("assets").join(&file)).map_err(|e| format!("{file}: {e}"))?)
        })
        .collect::<Result<_, String>>()?;
    let mut lines = Vec::new();
    let mut csv = String::from("model,T,p1_over_rho_g_h,p2_over_rho_g_h\n");
    for &model in models {
        let mut figures = Vec::new();
        for m in 0..members {
            let run = impact_run(model, sets, &data, m, members)?;
            figures.push(run.figures);
            if m > 0 {
                continue;
            }
            for (a, b) in run.series[0].iter().zip(&run.series[1]) {
                let _ = writeln!(csv, "{},{},{},{}", model.name(), a.0, a.1, b.1);
            }
            for (k, med) in run.medians.into_iter().enumerate() {
                lines.push((format!("P{}, {}, 5 ms median", k + 1, model.name()), med));
            }
        }
        if members > 1 {
            let col = |k: usize, digits: usize| spread(&figures.iter().map(|f| f[k]).collect::<Vec<f64>>(), digits, "");
            for (s, name) in ["P1", "P2"].iter().enumerate() {
                let at = 5 * s;
                println!(
                    "dam break on a wall, model {}, {name} over {members} members: 5 ms median first peak {}, later peak {}; RMS of the median {}; noise ratio {}; raw first peak {}",
                    model.name(),
                    col(at + 1, 3),
                    col(at + 2, 3),
                    col(at + 3, 3),
                    col(at + 4, 2),
                    col(at, 3)
                );
            }
        }
    }
    if !write {
        return Ok(());
    }
    let markers: Vec<(String, Vec<(f64, f64)>)> = data.into_iter().enumerate().map(|(k, d)| (format!("P{}, Buchner (2002)", k + 1), d)).collect();
    let dir = root.join("docs/validation");
    std::fs::write(dir.join("pressure_impact.csv"), csv).map_err(|e| e.to_string())?;
    crate::chart::lines_and_markers(
        &dir.join("pressure_impact.png"),
        "Dam break on a wall: sensors P1 and P2 against Buchner (2002)",
        "T = t sqrt(g/H)",
        "P / (rho g H)",
        &lines,
        &markers,
    )?;
    println!("wrote docs/validation/pressure_impact.csv and pressure_impact.png");
    Ok(())
}

/// A sampled series, `(time, value)`.
type Series = Vec<(f64, f64)>;

/// One run of the impact case: the sensors' series `(T, P / rho g H)` (P1, P2), their 5 ms
/// moving medians `(T, median)`, and per sensor the figures `[raw first peak, median first
/// peak, median later peak, RMS of the median against the data, noise ratio]`, P1's then P2's.
struct ImpactRun {
    series: Vec<Series>,
    medians: Vec<Series>,
    figures: [f64; 10],
}

/// One run of the impact case with `model`, member `m` of `members`, printing its figures
/// against `data` (P1, P2).
fn impact_run(model: Model, sets: &[Override], data: &[Series], m: usize, members: usize) -> Result<ImpactRun, String> {
    // Shorter than any time step: a sample every step.
    let scene = load("dam_break_impact.ron", model, sets, &[("output.every_s", "1e-7")])?;
    let scene = member(&scene, m, members);
    let height = scene.fluid_top_m();
    let time_scale = (G / height).sqrt();
    let probes: Vec<usize> = ["p1", "p2"].iter().map(|n| scene.probes.iter().position(|p| p.name() == *n).expect("the scene's sensors")).collect();
    let start = Instant::now();
    let mut sim = Simulation::new(&scene, 2)?;
    let rho_g_h = sim.params().rho0 * G * height;
    let mut series = vec![Vec::new(); probes.len()];
    while sim.time() < scene.end_time_s - 1e-12 {
        sim.step().map_err(|b| format!("dam_break_impact ({}): {b}", model.name()))?;
        for (k, t, p) in sim.drain_probe_samples() {
            if let Some(s) = probes.iter().position(|&q| q == k) {
                // No fluid near the sensor yet: zero, as a dry gauge reads.
                series[s].push((t * time_scale, if p.is_finite() { p / rho_g_h } else { 0.0 }));
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "dam break on a wall, model {}{} (Zhou et al. 1999 / Buchner 2002; {} particles, l0 = H/{:.0}, {} steps to T = {:.2} in {wall:.0} s), pressure in rho g H = {rho_g_h:.0} Pa",
        model.name(),
        if members > 1 { format!(", member {m}") } else { String::new() },
        sim.counts().total(),
        height / sim.params().l0,
        sim.steps(),
        sim.time() * time_scale
    );
    println!(
        "{:>7} {:>22} {:>26} {:>22} {:>24} {:>16} {:>12}",
        "sensor",
        "first peak, exp (T)",
        "first peak, raw / median",
        "later peak, exp (T)",
        "later peak, raw / median",
        "RMS of median",
        "noise ratio"
    );
    let (mut medians, mut figures) = (Vec::new(), [0.0; 10]);
    for (k, name) in ["P1", "P2"].iter().enumerate() {
        let (data, s) = (&data[k], &series[k]);
        // The moving median over 5 ms of simulated time, in T.
        let median = moving_median(s, 0.005 * time_scale);
        let med: Vec<(f64, f64)> = s.iter().zip(&median).map(|(&(t, _), &m)| (t, m)).collect();
        // P1's two events: the front's impact (T < 4) and the plunging wave falling back (T > 5).
        let (first, later) = (0.0..4.0, 5.0..99.0);
        let (e1, e2) = (peak(data, first.clone()), peak(data, later.clone()));
        let (r1, r2) = (peak(s, first.clone()), peak(s, later.clone()));
        let (m1, m2) = (peak(&med, first), peak(&med, later));
        let rms = {
            let d: Vec<f64> = data.iter().filter_map(|&(t, p)| mrmps_engine::validation::interpolate(&med, t).map(|m| (m - p).powi(2))).collect();
            (d.iter().sum::<f64>() / d.len().max(1) as f64).sqrt()
        };
        let n = noise(s, &median);
        let ratio = n.peak / n.median_peak;
        println!(
            "{name:>7} {:>14.3} ({:>5.2}) {:>15.3} / {:<8.3} {:>14.3} ({:>5.2}) {:>13.3} / {:<8.3} {rms:>16.3} {ratio:>12.2}",
            e1.1, e1.0, r1.1, m1.1, e2.1, e2.0, r2.1, m2.1
        );
        figures[5 * k..5 * k + 5].copy_from_slice(&[r1.1, m1.1, m2.1, rms, ratio]);
        medians.push(med);
    }
    Ok(ImpactRun { series, medians, figures })
}
