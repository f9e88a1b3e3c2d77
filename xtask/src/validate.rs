//! `cargo xtask validate [--only continuity] [--set PATH=VALUE ...]`: the dam-break surge front
//! against the published experiments (`--only continuity`: the continuity model's part alone,
//! with the overrides on its runs).

use mrmps_engine::scene::Scene;
use mrmps_engine::validation::{
    best_time_shift, first_probe_series, front_dimensionless, interpolate, largest_front_distance, read_xy_csv, rms_against,
};
use std::fmt::Write as _;

/// Water column width `a`, m (METHOD.md sec. 3).
pub const A: f64 = 0.146;
/// Gravity, m/s^2.
pub const G: f64 = 9.81;
/// The comparison window, `T <= 3` (issue 2): the front reaches the far wall at `Z = 4` soon after.
pub const T_MAX: f64 = 3.0;

/// A front series with the run's steps, particle count and wall time.
pub type FrontRun = (Vec<(f64, f64)>, u64, usize, f64);

/// Runs `scene` until `T = T_MAX` is covered and returns the `(t_s, x_m)` front series.
pub fn front_series(scene: &Scene, threads: usize) -> Result<FrontRun, String> {
    let until = T_MAX / (2.0 * G / A).sqrt() + 2.0 * scene.output.every_s;
    let r = first_probe_series(scene, threads, until)?;
    Ok((r.series, r.steps, r.particles, r.wall_s))
}

/// Smallest and largest lead `Z_sim - Z_data` of the simulated front over the data points with
/// `from <= T <= T_MAX`.
fn lead_range(sim: &[(f64, f64)], data: &[(f64, f64)], from: f64) -> (f64, f64) {
    data.iter()
        .filter(|(t, _)| (from..=T_MAX).contains(t))
        .filter_map(|&(t, z)| interpolate(sim, t).map(|zs| zs - z))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(d), hi.max(d)))
}

pub fn run(args: &[String]) -> Result<(), String> {
    let root = crate::root();
    let only = crate::flag_value(args, "--only");
    if !matches!(only, None | Some("continuity")) {
        return Err("usage: cargo xtask validate [--only continuity] [--set PATH=VALUE ...]".into());
    }
    // Overrides on the continuity model's runs (an option of it measured on and off).
    let sets = crate::set_overrides(args)?;
    let read = |name: &str| -> Result<Vec<(f64, f64)>, String> {
        read_xy_csv(&std::fs::read_to_string(root.join("assets").join(name)).map_err(|e| e.to_string())?)
    };
    // The experiments: Martin & Moyce's and Koshizuka & Oka's fronts.
    let data = (read("martin_moyce_1952_n2_2_front.csv")?, read("koshizuka_oka_1996_front_experiment.csv")?);
    if only.is_none() {
        paper_and_multi_resolution(&root, &data)?;
    }
    continuity(&root, &data, &sets)
}

/// Martin & Moyce's front and Koshizuka & Oka's, `(T, Z)`.
type Experiments = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// The fronts of the shipped scenes at three resolutions, and of the multi-resolution ones.
fn paper_and_multi_resolution(root: &std::path::Path, (mm, ko): &Experiments) -> Result<(), String> {
    let scene = Scene::load(&root.join("scenes/dam_break.ron")).map_err(|e| e.to_string())?;
    println!("dam break surge front, RMS of Z = x/a over the data points with T <= {T_MAX}");
    println!(
        "{:>10} {:>10} {:>8} {:>9} {:>14} {:>14} {:>22} {:>22} {:>22}",
        "l0 [mm]",
        "particles",
        "steps",
        "wall [s]",
        "RMS vs M&M",
        "RMS vs K&O",
        "Z lead on M&M, T>=0.8",
        "M&M: shift, RMS after",
        "K&O: shift, RMS after"
    );
    // The single-resolution fronts at 2 l0 and l0, which the multi-resolution runs are compared with.
    let mut sr_fronts = Vec::new();
    for factor in [4.0, 2.0, 1.0] {
        let mut s = scene.clone();
        s.numerics.spacing_m *= factor;
        s.validate().map_err(|e| e.to_string())?;
        let (front, steps, particles, wall) = front_series(&s, 2)?;
        if factor <= 2.0 {
            sr_fronts.push(front.clone());
        }
        let zt = front_dimensionless(&front, A, G);
        let (rm, nm) = rms_against(&zt, mm, T_MAX)?;
        let (rk, nk) = rms_against(&zt, ko, T_MAX)?;
        let (lo, hi) = lead_range(&zt, mm, 0.8);
        // The experiments' time origin includes the gate's opening: the constant delay that
        // aligns the simulated front best, and the RMS after it (issue 16).
        let (sm, am) = best_time_shift(&zt, mm, T_MAX, 1.0);
        let (sk, ak) = best_time_shift(&zt, ko, T_MAX, 1.0);
        println!(
            "{:>10.4} {:>10} {:>8} {:>9.1} {:>9.3} ({:>2}) {:>9.3} ({:>2}) {:>13.3} to {:.3} {:>14.3}, {:.3} {:>16.3}, {:.3}",
            s.numerics.spacing_m * 1e3,
            particles,
            steps,
            wall,
            rm,
            nm,
            rk,
            nk,
            lo,
            hi,
            sm,
            am,
            sk,
            ak
        );
        if factor == 1.0 {
            let mut csv = String::from("t_s,x_m,T,Z\n");
            for ((t, x), (tt, z)) in front.iter().zip(&zt) {
                let _ = writeln!(csv, "{t},{x},{tt},{z}");
            }
            let dir = root.join("docs/validation");
            std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
            std::fs::write(dir.join("dam_break_front.csv"), csv).map_err(|e| e.to_string())?;
        }
    }
    println!("paper-resolution front written to docs/validation/dam_break_front.csv");

    // Multi-resolution: the same comparison, and the largest distance from the single-resolution
    // front at the same resolution.
    for (name, per_level) in [("dam_break_mr", false), ("dam_break_mr", true), ("dam_break_mr_walls", false), ("dam_break_mr_walls", true)] {
        let mut mr = Scene::load(&root.join(format!("scenes/{name}.ron"))).map_err(|e| e.to_string())?;
        if per_level {
            mr.numerics.time_stepping = mrmps_engine::scene::TimeStepping::PerLevel;
        }
        let label = if per_level { format!("{name} with time_stepping: PerLevel") } else { name.to_string() };
        println!("\n{label} (alpha = 2) against dam_break at the same spacing:");
        println!(
            "{:>10} {:>10} {:>8} {:>9} {:>14} {:>14} {:>16}",
            "l0 [mm]", "particles", "steps", "wall [s]", "RMS vs M&M", "RMS vs K&O", "max |Z_MR-Z_SR|"
        );
        for (factor, front_sr) in [2.0, 1.0].into_iter().zip(&sr_fronts) {
            let mut s_mr = mr.clone();
            s_mr.numerics.spacing_m *= factor;
            s_mr.validate().map_err(|e| e.to_string())?;
            let (front, steps, particles, wall) = front_series(&s_mr, 2)?;
            let zt = front_dimensionless(&front, A, G);
            let (rm, _) = rms_against(&zt, mm, T_MAX)?;
            let (rk, _) = rms_against(&zt, ko, T_MAX)?;
            let dev = largest_front_distance(&front, front_sr, A);
            println!("{:>10.4} {:>10} {:>8} {:>9.1} {:>14.3} {:>14.3} {:>16.3}", s_mr.numerics.spacing_m * 1e3, particles, steps, wall, rm, rk, dev);
        }
    }
    Ok(())
}

/// The fronts with the continuity model, and `sets` after it.
fn continuity(root: &std::path::Path, (mm, ko): &Experiments, sets: &[mrmps_engine::overrides::Override]) -> Result<(), String> {
    // The continuity model of `cargo xtask pressure` (issue 16): the front must not pay for the
    // smoother pressure.
    let mut overrides = mrmps_engine::validation::continuity_overrides();
    overrides.extend(sets.iter().cloned());
    println!("\nwith the continuity model ({}), paper resolution:", overrides.iter().map(|o| o.to_string()).collect::<Vec<_>>().join(", "));
    println!(
        "{:>20} {:>10} {:>8} {:>9} {:>14} {:>14} {:>22} {:>16}",
        "scene", "particles", "steps", "wall [s]", "RMS vs M&M", "RMS vs K&O", "M&M: shift, RMS after", "max |Z_MR-Z_SR|"
    );
    let mut sr = None;
    for name in ["dam_break", "dam_break_mr", "dam_break_mr_walls"] {
        let (s, _) = Scene::load_with(&root.join(format!("scenes/{name}.ron")), &overrides).map_err(|e| e.to_string())?;
        let (front, steps, particles, wall) = front_series(&s, 2)?;
        let zt = front_dimensionless(&front, A, G);
        let (rm, _) = rms_against(&zt, mm, T_MAX)?;
        let (rk, _) = rms_against(&zt, ko, T_MAX)?;
        let (sm, am) = best_time_shift(&zt, mm, T_MAX, 1.0);
        let dev = match &sr {
            None => {
                sr = Some(front.clone());
                "-".to_string()
            }
            Some(f) => {
                format!("{:.3}", largest_front_distance(&front, f, A))
            }
        };
        println!("{name:>20} {particles:>10} {steps:>8} {wall:>9.1} {rm:>14.3} {rk:>14.3} {:>14.3}, {am:.3} {dev:>16}", sm);
    }
    Ok(())
}
