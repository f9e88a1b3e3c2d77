//! `cargo xtask report`: speed against error. A sweep of the dam break (single resolution at
//! 4, 2 and 1 times the paper's spacing; multi-resolution with the paper's coarse rectangle, a
//! lower one, and `alpha = 3`) and of the landslide (SR and MR), run one after the other in this
//! process on 2 threads. For each configuration: particles, steps, wall time, particle-steps per
//! second, the front's RMS against Martin & Moyce (dam break) and the largest deviation from the
//! finest single-resolution run (dam break: `max |Z - Z_SR|` over the run; landslide: the largest
//! free-surface difference over the profiles). Writes `docs/report/report.csv`,
//! `docs/report/report.md`, `docs/report/error_vs_wall_time.png` and `docs/report/front.png`.

use crate::validate::{A, G, T_MAX, front_series};
use mrmps_engine::scene::{FluidBlock, LevelSpec, Scene};
use mrmps_engine::validation::{front_dimensionless, interpolate, landslide_run, profile_difference, read_xy_csv, rms_against};
use std::fmt::Write as _;

/// One row of the report.
struct Row {
    case: &'static str,
    config: String,
    particles: usize,
    steps: u64,
    wall_s: f64,
    rms_mm: Option<f64>,
    deviation: f64,
}

/// The dam break with the bottom-left `nx x ny` fine spacings made of particles `ratio` times
/// larger (the rest of the column fine, walls fine).
fn dam_break_mr(mr: &Scene, ratio: u32, nx: u32, ny: u32) -> Scene {
    let mut s = mr.clone();
    let l0 = s.numerics.spacing_m;
    let (w, h) = (80.0 * l0, 160.0 * l0);
    let (cx, cy) = (nx as f64 * l0, ny as f64 * l0);
    s.name = format!("dam_break_mr_a{ratio}_{nx}x{ny}");
    s.levels = vec![LevelSpec { spacing_ratio: ratio, layout: Default::default() }];
    s.fluid = vec![
        FluidBlock { min_m: (0.0, 0.0), max_m: (cx, cy), level: 1 },
        FluidBlock { min_m: (cx, 0.0), max_m: (w, cy), level: 0 },
        FluidBlock { min_m: (0.0, cy), max_m: (w, h), level: 0 },
    ];
    s
}

pub fn run(_args: &[String]) -> Result<(), String> {
    let root = crate::root();
    let load = |name: &str| Scene::load(&root.join("scenes").join(name)).map_err(|e| e.to_string());
    let (sr, mr) = (load("dam_break.ron")?, load("dam_break_mr.ron")?);
    let mm = read_xy_csv(&std::fs::read_to_string(root.join("assets/martin_moyce_1952_n2_2_front.csv")).map_err(|e| e.to_string())?)?;
    let ko = read_xy_csv(&std::fs::read_to_string(root.join("assets/koshizuka_oka_1996_front_experiment.csv")).map_err(|e| e.to_string())?)?;
    let mut configs: Vec<(String, Scene)> = Vec::new();
    for f in [4.0, 2.0] {
        let mut s = sr.clone();
        s.numerics.spacing_m *= f;
        configs.push((format!("SR {f} l0"), s));
    }
    configs.push(("SR l0 (paper)".into(), sr.clone()));
    configs.push(("MR a=2, 64x120 (paper)".into(), mr.clone()));
    configs.push(("MR a=2, 64x80".into(), dam_break_mr(&mr, 2, 64, 80)));
    configs.push(("MR a=3, 63x120".into(), dam_break_mr(&mr, 3, 63, 120)));
    let mut rows = Vec::new();
    let mut fronts: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut reference: Option<Vec<(f64, f64)>> = None;
    println!("dam break, T <= {T_MAX}:");
    for (name, scene) in &configs {
        scene.validate().map_err(|e| format!("{name}: {e}"))?;
        let (front, steps, particles, wall) = front_series(scene, 2)?;
        let zt = front_dimensionless(&front, A, G);
        let (rms, _) = rms_against(&zt, &mm, T_MAX)?;
        if name.starts_with("SR l0") {
            reference = Some(zt.clone());
        }
        println!("  {name}: {particles} particles, {steps} steps, {wall:.1} s, RMS vs M&M {rms:.3}");
        rows.push(Row { case: "dam break", config: name.clone(), particles, steps, wall_s: wall, rms_mm: Some(rms), deviation: f64::NAN });
        fronts.push((name.clone(), zt));
    }
    let reference = reference.ok_or("no reference run")?;
    for (row, (_, zt)) in rows.iter_mut().zip(&fronts) {
        row.deviation =
            zt.iter().filter(|(t, _)| *t <= T_MAX).filter_map(|(t, z)| interpolate(&reference, *t).map(|r| (z - r).abs())).fold(0.0, f64::max);
    }
    // The landslide: SR is the reference.
    let (ls, ls_mr) = (load("landslide.ron")?, load("landslide_mr.ron")?);
    let a = landslide_run(&ls, 2, ls.end_time_s)?;
    let b = landslide_run(&ls_mr, 2, ls_mr.end_time_s)?;
    let mut worst = 0.0f64;
    for (p, q) in a.profiles.iter().zip(&b.profiles) {
        worst = worst.max(profile_difference(&p.1, &q.1)?.1);
    }
    println!("landslide: SR {:.1} s, MR {:.1} s, largest profile difference {worst:.3} m", a.wall_s, b.wall_s);
    rows.push(Row {
        case: "landslide",
        config: "SR (paper)".into(),
        particles: a.particles,
        steps: a.steps,
        wall_s: a.wall_s,
        rms_mm: None,
        deviation: 0.0,
    });
    rows.push(Row {
        case: "landslide",
        config: "MR a=2 (paper)".into(),
        particles: b.particles,
        steps: b.steps,
        wall_s: b.wall_s,
        rms_mm: None,
        deviation: worst,
    });

    let dir = root.join("docs/report");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let mut csv = String::from("case,config,particles,steps,wall_s,particle_steps_per_s,rms_z_vs_martin_moyce,max_deviation_from_finest_sr\n");
    let mut md = String::from(
        "| case | configuration | particles | steps | wall [s] | particle-steps/s | RMS Z vs M&M | largest deviation from finest SR |\n|---|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &rows {
        let rate = r.particles as f64 * r.steps as f64 / r.wall_s;
        let rms = r.rms_mm.map_or(String::new(), |v| format!("{v:.4}"));
        let _ = writeln!(csv, "{},{},{},{},{:.3},{:.4e},{},{:.4}", r.case, r.config, r.particles, r.steps, r.wall_s, rate, rms, r.deviation);
        let unit = if r.case == "landslide" { " m" } else { " (Z)" };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.1} | {:.2e} | {} | {:.3}{unit} |",
            r.case,
            r.config,
            r.particles,
            r.steps,
            r.wall_s,
            rate,
            if rms.is_empty() { "-".into() } else { rms },
            r.deviation
        );
    }
    std::fs::write(dir.join("report.csv"), csv).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("report.md"), &md).map_err(|e| e.to_string())?;
    print!("{md}");
    let points: Vec<(String, f64, f64)> = rows.iter().filter_map(|r| r.rms_mm.map(|e| (r.config.clone(), r.wall_s, e))).collect();
    crate::chart::labelled_scatter(
        &dir.join("error_vs_wall_time.png"),
        "Dam break: front error against wall time (2 threads, T <= 3)",
        "wall time [s]",
        "RMS of Z against Martin & Moyce",
        &points,
    )?;
    let pick =
        |name: &str| fronts.iter().find(|(n, _)| n == name).map(|(n, v)| (n.clone(), v.iter().copied().filter(|p| p.0 <= T_MAX + 0.2).collect()));
    let lines: Vec<(String, Vec<(f64, f64)>)> = ["SR l0 (paper)", "MR a=2, 64x120 (paper)", "SR 4 l0"].iter().filter_map(|n| pick(n)).collect();
    crate::chart::lines_and_markers(
        &dir.join("front.png"),
        "Dam-break surge front",
        "T = t sqrt(2g/a)",
        "Z = x/a",
        &lines,
        &[
            ("Martin & Moyce 1952 (n^2 = 2)".into(), mm.into_iter().filter(|p| p.0 <= T_MAX + 0.2).collect()),
            ("Koshizuka & Oka 1996".into(), ko.into_iter().filter(|p| p.0 <= T_MAX + 0.2).collect()),
        ],
    )?;
    println!("written: docs/report/report.csv, report.md, error_vs_wall_time.png, front.png");
    Ok(())
}
