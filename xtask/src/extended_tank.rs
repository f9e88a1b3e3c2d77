//! `cargo xtask extended-tank`: the landslide tank lengthened on the left (paper sec. 4.3,
//! Fig. 14). For each factor `f` in 2, 4, 6, 8, 10 the flat bottom (2.9625 m to the toe) becomes
//! `f` times as long, the extension added on the left, filled with water to the same depth; it
//! is fine in the single-resolution run and coarse (the level of `landslide_mr`'s coarse
//! region) in the multi-resolution one. Each pair runs 1 s of simulated time side by side in
//! this process on 2 threads. Writes `docs/validation/extended_tank.csv` and
//! `docs/validation/extended_tank.png`.

use mrmps_engine::Simulation;
use mrmps_engine::scene::{FluidBlock, Probe, Scene, TimeStepping, WallRegion};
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
    let depth = scene.fluid.iter().map(|b| b.max_m.1).fold(0.0, f64::max);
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

/// Particles and wall time of `SIM_TIME_S` of `scene`: the shorter of `REPEATS` runs (the
/// machine is shared; the minimum is the least disturbed).
fn timed(scene: &Scene) -> Result<(usize, f64), String> {
    scene.validate().map_err(|e| format!("{}: {e}", scene.name))?;
    let mut best = (0, f64::INFINITY);
    for _ in 0..REPEATS {
        let mut sim = Simulation::new(scene, 2)?;
        let start = std::time::Instant::now();
        while sim.time() < SIM_TIME_S - 1e-12 {
            sim.step().map_err(|b| format!("{}: {b}", scene.name))?;
        }
        best = (sim.counts().total(), best.1.min(start.elapsed().as_secs_f64()));
    }
    Ok(best)
}

/// Runs of each configuration; the shortest counts.
pub const REPEATS: usize = 2;

/// The multi-resolution variants of the study: the paper's layout (walls fine), the walls
/// beside the coarse water at its level (`tank.coarse_walls`: the floor up to 0.1 m short of
/// where the coarse region ends before the toe, and the left wall to the top), and that with
/// per-level time steps.
pub const VARIANTS: [&str; 3] = ["MR", "MR, coarse walls", "MR, coarse walls, per-level dt"];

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
    }
    if k >= 2 {
        s.numerics.time_stepping = TimeStepping::PerLevel;
    }
    s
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
        &format!("Extended landslide tank, {SIM_TIME_S} s simulated, 2 threads (particles SR / MR / MR walls)"),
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
            let variants = (0..VARIANTS.len()).map(|k| Ok((num(4 + 3 * k)? as usize, num(5 + 3 * k)?))).collect::<Result<Vec<_>, String>>()?;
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
    let sr = Scene::load(&root.join("scenes/landslide.ron")).map_err(|e| e.to_string())?;
    let mr = Scene::load(&root.join("scenes/landslide_mr.ron")).map_err(|e| e.to_string())?;
    let coarse = mr.fluid.iter().map(|b| b.level).max().unwrap_or(0);
    let coarse_spacing = mr.numerics.spacing_m * mr.spacing_ratio(coarse) as f64;
    let flat = sr.tank.slope.ok_or("landslide.ron has no slope")?.toe_x_m;
    println!("extended tank, {SIM_TIME_S} s simulated per run, 2 threads; saving = 1 - wall MR / wall SR");
    print!("{:>6} {:>9} {:>9} {:>9}", "factor", "added [m]", "SR parts", "SR [s]");
    for v in VARIANTS {
        print!(" | {v:>30}");
    }
    println!();
    let mut csv = String::from("factor,added_m,particles_sr,wall_sr_s");
    for k in 0..VARIANTS.len() {
        let _ = write!(csv, ",particles_mr{k},wall_mr{k}_s,saving{k}");
    }
    csv.push('\n');
    let mut rows = Vec::new();
    for f in factors {
        // A whole number of coarse spacings, so that the coarse lattice stays aligned.
        let dx = ((f - 1) as f64 * flat / coarse_spacing).round() * coarse_spacing;
        let (n_sr, w_sr) = timed(&extended_left(&sr, dx, 0))?;
        print!("{f:>6} {dx:>9.2} {n_sr:>9} {w_sr:>9.1}");
        let _ = write!(csv, "{f},{dx:.3},{n_sr},{w_sr:.3}");
        let mut variants = Vec::new();
        for k in 0..VARIANTS.len() {
            let (n_mr, w_mr) = timed(&variant(&mr, dx, coarse, k))?;
            let saving = 1.0 - w_mr / w_sr;
            print!(" | {n_mr:>7} {w_mr:>9.1} s {:>8.1} %", 100.0 * saving);
            let _ = write!(csv, ",{n_mr},{w_mr:.3},{saving:.4}");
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
