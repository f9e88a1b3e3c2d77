//! `cargo xtask stress`: the hard cases of issue 6, one line each with its figures and whether
//! they hold their bounds. Exits with an error if any case is out of bounds.
//!
//! - still water 10 s, single and multi-resolution: hydrostatic probe within 3 %, surface and
//!   wave gauges within one spacing, no particle out (the still-water bounds of issue 2), with
//!   the largest speed after 1 s and the fluid momentum;
//! - the paper dam break to t = 1.5 s (the impact on the far wall, the jet, its plunge and the
//!   sloshing back), in a tank four times as high as the paper's (whose walls the jet tops);
//! - multi-resolution dam breaks to 0.4 s (past the impact), in a tank twice as high: `alpha` =
//!   3 and 4, three levels (1, 2, 4), a coarse region up to the free surface, and a coarse
//!   region at the front that is carried into the splash on the far wall;
//! - the landslide to 2.5 s, which must also end with the slide at rest, its tip on the toe;
//! - the Courant limit: the dam break at the largest Courant number `check` accepts
//!   (`scene::MAX_COURANT`, 0.5, the paper's) to 0.3 s, and a larger one is refused naming the field.
//!
//! Each run holds the hard-case bounds of `validation::HardRun::check` (the same as
//! `tests/hard_cases.rs`): it completes with every health guard on (no non-finite value, no
//! particle out of the domain or through a wall, none faster than sound or crushed), no fluid
//! particle is outside the tank at the end, and in no step is a fluid particle faster than
//! `validation::HARD_MAX_MACH` times the sound speed or compressed beyond
//! `validation::HARD_MAX_N_RATIO`; the line gives those figures and the highest the water got.
//!
//! A sound speed too low for stability is rejected by `check` (unit tests in `scene/`); it is
//! not a run. `--only TEXT` runs the cases whose name
//! contains TEXT.

use mrmps_engine::build;
use mrmps_engine::scene::{MAX_COURANT, Motion, Scene};
use mrmps_engine::validation;

/// Runs `scene` to `until` with every guard on ([`validation::hard_run`] on 2 threads) and holds
/// it to the hard-case bounds (`HardRun::check`); returns the run and what is out of bounds.
fn complete(scene: &Scene, until: f64) -> Result<(validation::HardRun, Option<String>), String> {
    scene.validate().map_err(|e| e.to_string())?;
    let run = validation::hard_run(scene, 2, until)?;
    let bad = run.check().err();
    Ok((run, bad))
}

/// What follows a case's figures: `": <what is out of bounds>"`, or nothing.
fn out_of_bounds(bad: &Option<String>) -> String {
    bad.as_ref().map_or(String::new(), |e| format!(": {e}"))
}

pub fn run(args: &[String]) -> Result<(), String> {
    let root = crate::root();
    // `--only TEXT`: just the cases whose name contains TEXT.
    let only = crate::flag_value(args, "--only");
    let wanted = |case: &str| only.is_none_or(|o| case.contains(o));
    let load = |name: &str| Scene::load(&root.join("scenes").join(name)).map_err(|e| e.to_string());
    let mut failed = Vec::new();
    let mut report = |case: &str, ok: bool, figures: String| {
        println!("{} {case}: {figures}", if ok { "ok  " } else { "FAIL" });
        if !ok {
            failed.push(case.to_string());
        }
    };
    // Still water, 10 s.
    for name in ["still_water.ron", "still_water_mr.ron"] {
        if !wanted(&format!("still water 10 s ({name})")) {
            continue;
        }
        let mut s = load(name)?;
        s.end_time_s = 10.0;
        let l0 = s.numerics.spacing_m;
        match validation::still_water(&s, 2) {
            Ok(f) => {
                let gauge = f.worst_gauge_m.unwrap_or(f64::NAN);
                let ok = f.probe_error().abs() < 0.03 && f.worst_level_m < l0 && gauge < l0 && f.worst_escape_m == 0.0;
                report(
                    &format!("still water 10 s ({name})"),
                    ok,
                    format!(
                        "probe {:+.2} % (bound 3 %), surface {:.2} l0 and gauges {:.2} l0 (bound 1), {} out, largest speed after 1 s {:.3} m/s, momentum ({:.3}, {:.3}) kg m/s per m",
                        100.0 * f.probe_error(),
                        f.worst_level_m / l0,
                        gauge / l0,
                        f.most_outside,
                        f.max_speed_after_1s,
                        f.momentum.x,
                        f.momentum.y
                    ),
                );
            }
            Err(e) => report(&format!("still water 10 s ({name})"), false, e),
        }
    }
    // The paper dam break to 1.5 s, in a tank four times as high (the paper's walls are as
    // high as the column, 29.2 cm; the jet up the far wall tops them: "highest fluid").
    let mut db = load("dam_break.ron")?;
    db.tank.height_m *= 4.0;
    if wanted("dam break to 1.5 s") {
        match complete(&db, 1.5) {
            Ok((r, bad)) => report("dam break to 1.5 s", bad.is_none(), format!("{}{}", r.figures(), out_of_bounds(&bad))),
            Err(e) => report("dam break to 1.5 s", false, e),
        }
    }
    // Multi-resolution variants to 0.4 s (the column is 80 x 160 fine spacings).
    let mut mr = load("dam_break_mr.ron")?;
    mr.tank.height_m *= 2.0;
    let layouts = validation::hard_dam_break_layouts(&mr, 80, 160);
    for s in layouts.iter().filter(|s| wanted(&format!("multi-resolution dam break to 0.4 s, {}", s.name))) {
        let case = format!("multi-resolution dam break to 0.4 s, {}", s.name);
        match complete(s, 0.4) {
            Ok((r, bad)) => report(&case, bad.is_none(), format!("{}{}", r.figures(), out_of_bounds(&bad))),
            Err(e) => report(&case, false, e),
        }
    }
    // The landslide to 2.5 s: the slide stops with its tip on the toe.
    for name in ["landslide.ron", "landslide_mr.ron"].into_iter().filter(|n| wanted(&format!("landslide to 2.5 s ({n})"))) {
        let s = load(name)?;
        let case = format!("landslide to 2.5 s ({name})");
        let (r, bad) = match complete(&s, s.end_time_s) {
            Ok(v) => v,
            Err(e) => {
                report(&case, false, e);
                continue;
            }
        };
        // Where the body's lowest particle started, from the build, and how far it should drop.
        let start = build::body_particles(&s).iter().map(|(p, _)| p.position.0.y).fold(f64::INFINITY, f64::min);
        let stop = match s.bodies.first().map(|b| b.motion) {
            Some(Motion::Landslide(m)) => m.stop_drop_m,
            _ => f64::NAN,
        };
        let drop = start - r.lowest_body_m;
        let ok = bad.is_none() && (drop - stop).abs() < 1e-9;
        report(
            &case,
            ok,
            format!("{}, the slide's particles dropped {drop:.4} m (stop at {stop:.4} m: tip on the toe){}", r.figures(), out_of_bounds(&bad)),
        );
    }
    // The Courant limit: the paper dam break at the largest accepted Courant number completes
    // 0.3 s (past the impact on the far wall), and `check` refuses a larger one, naming it.
    if wanted("Courant number at the limit") {
        let mut at = load("dam_break.ron")?;
        at.numerics.courant = MAX_COURANT;
        let mut above = at.clone();
        above.numerics.courant = MAX_COURANT + 0.05;
        let refused = above.validate().err().map(|e| e.to_string());
        let case = format!("Courant number at the limit ({MAX_COURANT}), dam break to 0.3 s");
        match complete(&at, 0.3) {
            Ok((r, bad)) => {
                let ok = bad.is_none() && refused.as_ref().is_some_and(|e| e.contains("numerics.courant"));
                report(
                    &case,
                    ok,
                    format!(
                        "{}{}; Cr = {:.2} refused: {}",
                        r.figures(),
                        out_of_bounds(&bad),
                        MAX_COURANT + 0.05,
                        refused.unwrap_or_else(|| "NOT refused".into())
                    ),
                );
            }
            Err(e) => report(&case, false, e),
        }
    }
    if failed.is_empty() { Ok(()) } else { Err(format!("{} case(s) out of bounds: {}", failed.len(), failed.join("; "))) }
}
