//! `cargo xtask extended-tank`: the landslide tank lengthened on the left (paper sec. 4.3,
//! Fig. 14). For each factor `f` in 2, 4, 6, 8, 10 the flat bottom (2.9625 m to the toe) becomes
//! `f` times as long, the extension added on the left, filled with water to the same depth; it
//! is fine in the single-resolution run and coarse (the level of `landslide_mr`'s coarse
//! region) in the multi-resolution one ([`VARIANTS`]). Each configuration runs 1 s of
//! simulated time, side by side in this process on 2 threads; besides the wall time it prints
//! how far each multi-resolution run's free surface at 1 s lies from the single-resolution
//! one's (mean over 0.1 m bins of the highest particle's top), in the original tank (where the
//! slide's wave is) and over the extension. Writes `docs/validation/extended_tank.csv` and
//! `docs/validation/extended_tank.png`.

use mrmps_engine::Simulation;
use mrmps_engine::components::Role;
use mrmps_engine::neighbours::ParticleTable;
use mrmps_engine::scene::{FluidBlock, LevelSpec, Probe, Scene, TimeStepping, WallRegion};
use std::fmt::Write as _;

/// Simulated time of each run, s (the paper's).
pub const SIM_TIME_S: f64 = 1.0;
/// The factors of the paper.
pub const FACTORS: [u32; 5] = [2, 4, 6, 8, 10];

/// `scene` with `dx` metres of water added on the left at `level` (everything else moved
/// right by `dx`; `dx` a whole number of the level's spacing). Probes are dropped (this is a
/// timing study).
pub fn extended_left(scene: &Scene, dx: f64, level: u8) -> Scene {
    let mut s = scene.clone();
    s.name = format!("{}_extended_{dx:.2}m", scene.name);
    s.tank.width_m += dx;
    if let Some(slope) = &mut s.tank.slope {
        slope.toe_x_m += dx;
    }
    let depth = scene.fluid_top_m();
    for b in &mut s.fluid {
        b.min_m.0 += dx;
        b.max_m.0 += dx;
    }
    s.fluid.insert(0, FluidBlock { min_m: (0.0, 0.0), max_m: (dx, depth), level });
    for body in &mut s.bodies {
        for v in &mut body.vertices_m {
            v.0 += dx;
        }
    }
    s.probes.retain(|p| !matches!(p, Probe::Pressure { .. } | Probe::Gauge { .. } | Probe::Profile { .. } | Probe::Runup { .. }));
    s
}

/// Width of the bins of the free-surface profile compared between runs, m.
const SURFACE_BIN_M: f64 = 0.1;

/// What one configuration gives: particles, wall time (the shorter of `REPEATS` runs: the
/// machine is shared; the minimum is the least disturbed), and the free surface at the end,
/// the highest fluid particle's top (`y + s/2`, `s` its level's spacing, so that levels
/// compare) in each bin of [`SURFACE_BIN_M`] from x = 0.
struct Timed {
    particles: usize,
    wall_s: f64,
    surface_m: Vec<f64>,
}

fn timed(scene: &Scene) -> Result<Timed, String> {
    scene.validate().map_err(|e| format!("{}: {e}", scene.name))?;
    let mut best = Timed { particles: 0, wall_s: f64::INFINITY, surface_m: Vec::new() };
    for _ in 0..REPEATS {
        let mut sim = Simulation::new(scene, 2)?;
        let start = std::time::Instant::now();
        while sim.time() < SIM_TIME_S - 1e-12 {
            sim.step().map_err(|b| format!("{}: {b}", scene.name))?;
        }
        best.wall_s = best.wall_s.min(start.elapsed().as_secs_f64());
        best.particles = sim.counts().total();
        let t = sim.world().resource::<ParticleTable>();
        let bins = (scene.tank.width_m / SURFACE_BIN_M).ceil() as usize;
        best.surface_m = vec![f64::NAN; bins];
        for i in (0..t.len()).filter(|&i| t.role[i] == Role::Fluid) {
            let (x, top) = (t.pos[i].x, t.pos[i].y + 0.5 * scene.numerics.spacing_m * scene.spacing_ratio(t.level[i]) as f64);
            let b = ((x / SURFACE_BIN_M).floor().max(0.0) as usize).min(bins - 1);
            best.surface_m[b] = if best.surface_m[b].is_nan() { top } else { best.surface_m[b].max(top) };
        }
    }
    Ok(best)
}

/// Mean `|z_MR - z_SR|` of two surfaces over the bins `range` where both have water, m.
fn surface_gap(a: &[f64], b: &[f64], range: std::ops::Range<usize>) -> f64 {
    let gaps: Vec<f64> = range.filter_map(|k| Some((a.get(k)? - b.get(k)?).abs())).filter(|d| d.is_finite()).collect();
    gaps.iter().sum::<f64>() / gaps.len().max(1) as f64
}

/// Runs of each configuration; the shortest counts.
pub const REPEATS: usize = 3;

/// The multi-resolution variants of the study: the paper's layout (walls fine), the walls
/// beside the coarse water at its level (`tank.coarse_walls`: the floor up to 0.1 m short of
/// where the coarse region ends before the toe, and the left wall to the top), that with
/// per-level time steps, and (not in the paper) three levels: the extension at a third level
/// twice as coarse again (the part of it that is whole spacings of that level; the rest at
/// the coarse level), with its walls at that level and the coarse walls after it.
pub const VARIANTS: [&str; 4] = ["MR", "MR, coarse walls", "MR, coarse walls, per-level dt", "MR, 3 levels, coarse walls"];

/// The multi-resolution scene of variant `k` for an extension of `dx` m at `level`.
fn variant(mr: &Scene, dx: f64, level: u8, k: usize) -> Scene {
    let mut s = extended_left(mr, dx, level);
    if k >= 1 {
        let spacing = s.numerics.spacing_m * s.spacing_ratio(level) as f64;
        let layers = (s.tank.wall_layers + s.tank.ghost_layers) as f64 * spacing;
        // The coarse region's right edge (the extension plus landslide_mr's coarse block),
        // less 0.1 m so that the box stays clear of the slope's layers under the toe.
        let coarse_end = s.fluid.iter().filter(|b| b.level == level).map(|b| b.max_m.0).fold(0.0, f64::max);
        let end = ((coarse_end - 0.1) / spacing).round() * spacing;
        s.tank.coarse_walls = vec![WallRegion { min_m: (-layers, -layers), max_m: (end, s.tank.height_m), level }];
        if k == 3 {
            // The extension (block 0, from `extended_left`) up to its last whole far spacing
            // goes to the far level; its walls and ghosts there too, three far layers thick.
            let far = level + 1;
            s.levels.push(LevelSpec { spacing_ratio: 2 * s.spacing_ratio(level), layout: Default::default() });
            let far_spacing = 2.0 * spacing;
            let x_far = (s.fluid[0].max_m.0 / far_spacing + 1e-9).floor() * far_spacing;
            let rest = FluidBlock { min_m: (x_far, 0.0), ..s.fluid[0].clone() };
            s.fluid[0].max_m.0 = x_far;
            s.fluid[0].level = far;
            if rest.max_m.0 - rest.min_m.0 > 1e-9 {
                s.fluid.insert(1, rest);
            }
            let far_layers = 2.0 * layers;
            s.tank.coarse_walls = vec![
                WallRegion { min_m: (-far_layers, -far_layers), max_m: (x_far, s.tank.height_m), level: far },
                WallRegion { min_m: (x_far, -layers), max_m: (end, s.tank.height_m), level },
            ];
        }
    }
    if k == 2 {
        s.numerics.time_stepping = TimeStepping::PerLevel;
    }
    s
}

/// The study's two scenes and what the extension's length follows from.
struct Study {
    sr: Scene,
    mr: Scene,
    /// `landslide_mr`'s coarse level (the extension's in the multi-resolution runs).
    coarse: u8,
    coarse_spacing: f64,
    /// Length of the flat bottom, m (to the slope's toe).
    flat: f64,
}

impl Study {
    fn load() -> Result<Self, String> {
        let root = crate::root();
        let sr = Scene::load(&root.join("scenes/landslide.ron")).map_err(|e| e.to_string())?;
        let mr = Scene::load(&root.join("scenes/landslide_mr.ron")).map_err(|e| e.to_string())?;
        let coarse = mr.fluid.iter().map(|b| b.level).max().unwrap_or(0);
        let coarse_spacing = mr.numerics.spacing_m * mr.spacing_ratio(coarse) as f64;
        let flat = sr.tank.slope.ok_or("landslide.ron has no slope")?.toe_x_m;
        Ok(Self { sr, mr, coarse, coarse_spacing, flat })
    }

    /// Metres added on the left for `factor`: a whole number of coarse spacings, so that the
    /// coarse lattice stays aligned.
    fn added_m(&self, factor: u32) -> f64 {
        (factor.saturating_sub(1) as f64 * self.flat / self.coarse_spacing).round() * self.coarse_spacing
    }
}

/// A configuration of the study by name, for the profiling aids (`cargo xtask diag run_for
/// tank:FACTOR:VARIANT ...`): `VARIANT` is `sr` or the index into [`VARIANTS`] (0-3).
pub fn study_scene(factor: u32, variant_name: &str) -> Result<Scene, String> {
    let study = Study::load()?;
    let dx = study.added_m(factor);
    match variant_name {
        "sr" => Ok(extended_left(&study.sr, dx, 0)),
        k => match k.parse::<usize>() {
            Ok(k) if k < VARIANTS.len() => Ok(variant(&study.mr, dx, study.coarse, k)),
            _ => Err(format!("variant {k:?}: sr or 0-{}", VARIANTS.len() - 1)),
        },
    }
}

/// A CSV row: factor, particles SR, wall SR, then (particles, wall) per variant.
type Row = (u32, usize, f64, Vec<(usize, f64)>);

/// Draws the bar chart from the CSV rows.
fn chart(rows: &[Row]) -> Result<(), String> {
    // The particle counts of SR and of the first and last variants (the coarse walls change it).
    let labels: Vec<String> = rows.iter().map(|r| format!("x{}\n{} / {} / {}", r.0, r.1, r.3[0].0, r.3[r.3.len() - 1].0)).collect();
    let mut series = vec![("WC-MPS (single resolution)", rows.iter().map(|r| r.2).collect::<Vec<f64>>())];
    for (k, name) in VARIANTS.iter().enumerate() {
        series.push((name, rows.iter().map(|r| r.3[k].1).collect()));
    }
    crate::chart::grouped_bars(
        &crate::root().join("docs/validation/extended_tank.png"),
        &format!("Extended landslide tank, {SIM_TIME_S} s simulated, 2 threads (particles SR / MR / MR 3 levels)"),
        "wall time [s]",
        &labels,
        &series,
    )
}

pub fn run(args: &[String]) -> Result<(), String> {
    let root = crate::root();
    if args.iter().any(|a| a == "--chart-only") {
        // Redraw the chart from the CSV of the last run.
        let text = std::fs::read_to_string(root.join("docs/validation/extended_tank.csv")).map_err(|e| e.to_string())?;
        let mut rows = Vec::new();
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let num = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok()).ok_or(format!("bad row {line:?}"));
            let variants = (0..VARIANTS.len()).map(|k| Ok((num(4 + 5 * k)? as usize, num(5 + 5 * k)?))).collect::<Result<Vec<_>, String>>()?;
            rows.push((num(0)? as u32, num(2)? as usize, num(3)?, variants));
        }
        return chart(&rows);
    }
    let factors: Vec<u32> = match args.iter().position(|a| a == "--factors") {
        Some(k) => args
            .get(k + 1)
            .ok_or("--factors takes a list, e.g. 2,10")?
            .split(',')
            .map(|v| v.parse().map_err(|_| format!("bad factor {v:?}")))
            .collect::<Result<_, _>>()?,
        None => FACTORS.to_vec(),
    };
    let study = Study::load()?;
    println!("extended tank, {SIM_TIME_S} s simulated per run, 2 threads; saving = 1 - wall MR / wall SR");
    print!("{:>6} {:>9} {:>9} {:>9}", "factor", "added [m]", "SR parts", "SR [s]");
    for v in VARIANTS {
        print!(" | {v:>30}");
    }
    println!();
    print!("{:>36}", "");
    for _ in VARIANTS {
        print!(" | {:>30}", "parts   wall  saving dz cm");
    }
    println!();
    let mut csv = String::from("factor,added_m,particles_sr,wall_sr_s");
    for k in 0..VARIANTS.len() {
        let _ = write!(csv, ",particles_mr{k},wall_mr{k}_s,saving{k},surface_gap_near{k}_m,surface_gap_far{k}_m");
    }
    csv.push('\n');
    let mut rows = Vec::new();
    for f in factors {
        let dx = study.added_m(f);
        let single = timed(&extended_left(&study.sr, dx, 0))?;
        let (n_sr, w_sr) = (single.particles, single.wall_s);
        print!("{f:>6} {dx:>9.2} {n_sr:>9} {w_sr:>9.1}");
        let _ = write!(csv, "{f},{dx:.3},{n_sr},{w_sr:.3}");
        // The original tank (where the slide's wave is after 1 s) and the extension.
        let first_near = (dx / SURFACE_BIN_M).round() as usize;
        let mut variants = Vec::new();
        for k in 0..VARIANTS.len() {
            let multi = timed(&variant(&study.mr, dx, study.coarse, k))?;
            let (n_mr, w_mr) = (multi.particles, multi.wall_s);
            let saving = 1.0 - w_mr / w_sr;
            let near = surface_gap(&multi.surface_m, &single.surface_m, first_near..single.surface_m.len());
            let far = surface_gap(&multi.surface_m, &single.surface_m, 0..first_near);
            print!(" | {n_mr:>7} {w_mr:>5.1} s {:>5.1} % {:>4.1}/{:>4.1}", 100.0 * saving, 100.0 * near, 100.0 * far);
            let _ = write!(csv, ",{n_mr},{w_mr:.3},{saving:.4},{near:.4},{far:.4}");
            variants.push((n_mr, w_mr));
        }
        println!();
        csv.push('\n');
        rows.push((f, n_sr, w_sr, variants));
    }
    let dir = root.join("docs/validation");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("extended_tank.csv"), csv).map_err(|e| e.to_string())?;
    chart(&rows)?;
    println!("written: docs/validation/extended_tank.csv, docs/validation/extended_tank.png");
    Ok(())
}
