//! `cargo xtask extended-tank`: the landslide tank lengthened on the left (paper sec. 4.3,
//! Fig. 14). For each factor `f` in 2, 4, 6, 8, 10 the flat bottom (2.9625 m to the toe) becomes
//! `f` times as long, the extension added on the left, filled with water to the same depth; it
//! is fine in the single-resolution run and coarse (the level of `landslide_mr`'s coarse
//! region) in the multi-resolution one. Each pair runs 1 s of simulated time side by side in
//! this process on 2 threads. Writes `docs/validation/extended_tank.csv` and
//! `docs/validation/extended_tank.png`.

use mrmps_engine::Simulation;
use mrmps_engine::scene::{FluidBlock, Probe, Scene};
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

/// Draws the bar chart from the CSV rows.
fn chart(rows: &[(u32, usize, usize, f64, f64)]) -> Result<(), String> {
    let labels: Vec<String> = rows.iter().map(|r| format!("x{}\n{} / {}", r.0, r.1, r.2)).collect();
    crate::chart::grouped_bars(
        &crate::root().join("docs/validation/extended_tank.png"),
        &format!("Extended landslide tank: wall time of {SIM_TIME_S} s simulated (2 threads; particles SR / MR)"),
        "wall time [s]",
        &labels,
        &[("WC-MPS (single resolution)", rows.iter().map(|r| r.3).collect()), ("MR-WC-MPS", rows.iter().map(|r| r.4).collect())],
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
            rows.push((num(0)? as u32, num(2)? as usize, num(3)? as usize, num(4)?, num(5)?));
        }
        return chart(&rows);
    }
    let sr = Scene::load(&root.join("scenes/landslide.ron")).map_err(|e| e.to_string())?;
    let mr = Scene::load(&root.join("scenes/landslide_mr.ron")).map_err(|e| e.to_string())?;
    let coarse = mr.fluid.iter().map(|b| b.level).max().unwrap_or(0);
    let coarse_spacing = mr.numerics.spacing_m * mr.spacing_ratio(coarse) as f64;
    let flat = sr.tank.slope.ok_or("landslide.ron has no slope")?.toe_x_m;
    println!("extended tank, {SIM_TIME_S} s simulated per run, 2 threads");
    println!(
        "{:>6} {:>10} {:>12} {:>12} {:>12} {:>12} {:>10}",
        "factor", "added [m]", "particles SR", "particles MR", "wall SR [s]", "wall MR [s]", "saving"
    );
    let mut csv = String::from("factor,added_m,particles_sr,particles_mr,wall_sr_s,wall_mr_s,saving\n");
    let mut rows = Vec::new();
    for f in FACTORS {
        // A whole number of coarse spacings, so that the coarse lattice stays aligned.
        let dx = ((f - 1) as f64 * flat / coarse_spacing).round() * coarse_spacing;
        let (n_sr, w_sr) = timed(&extended_left(&sr, dx, 0))?;
        let (n_mr, w_mr) = timed(&extended_left(&mr, dx, coarse))?;
        let saving = 1.0 - w_mr / w_sr;
        println!("{f:>6} {dx:>10.2} {n_sr:>12} {n_mr:>12} {w_sr:>12.1} {w_mr:>12.1} {:>9.1} %", 100.0 * saving);
        let _ = writeln!(csv, "{f},{dx:.3},{n_sr},{n_mr},{w_sr:.3},{w_mr:.3},{saving:.4}");
        rows.push((f, n_sr, n_mr, w_sr, w_mr));
    }
    let dir = root.join("docs/validation");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("extended_tank.csv"), csv).map_err(|e| e.to_string())?;
    chart(&rows)?;
    println!("written: docs/validation/extended_tank.csv, docs/validation/extended_tank.png");
    Ok(())
}
