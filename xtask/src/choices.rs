//! `cargo xtask choices`: the numerical choices the paper leaves open, measured side by side
//! (docs/method-choices.md): the pressure-gradient form, negative pressures, the collision
//! model and the gravity ramp, on still water (2 s) and on the paper-resolution dam break.

use crate::validate::{A, G, T_MAX, front_series};
use mrmps_engine::scene::{Collision, NegativePressure, PressureGradientForm, Scene};
use mrmps_engine::validation::{self, front_dimensionless, read_xy_csv, rms_against};

/// Still-water figures: probe error, worst surface deviation in spacings, max speed at the
/// end, most fluid particles outside the tank; or the reason the run stopped.
fn still_water(scene: &Scene) -> String {
    match validation::still_water(scene, 2) {
        Ok(f) => format!(
            "probe {:+.2} %, surface within {:.2} l0, max speed at 2 s {:.3} m/s, {} outside",
            100.0 * f.probe_error(),
            f.worst_level_m / scene.numerics.spacing_m,
            f.final_max_speed,
            f.most_outside
        ),
        Err(e) => format!("stopped: {e}"),
    }
}

fn dam_break(scene: &Scene, mm: &[(f64, f64)]) -> String {
    match front_series(scene, 2) {
        Ok((front, steps, _, wall)) => match rms_against(&front_dimensionless(&front, A, G), mm, T_MAX) {
            Ok((rms, _)) => format!("front RMS vs Martin & Moyce {rms:.3}, {steps} steps in {wall:.1} s"),
            Err(e) => e,
        },
        Err(e) => format!("stopped: {e}"),
    }
}

pub fn run(_args: &[String]) -> Result<(), String> {
    let root = crate::root();
    let sw = Scene::load(&root.join("scenes/still_water.ron")).map_err(|e| e.to_string())?;
    let db = Scene::load(&root.join("scenes/dam_break.ron")).map_err(|e| e.to_string())?;
    let mm = read_xy_csv(&std::fs::read_to_string(root.join("assets/martin_moyce_1952_n2_2_front.csv")).map_err(|e| e.to_string())?)?;
    type Edit = fn(&mut Scene);
    let still: [(&str, Edit); 7] = [
        ("shipped (Symmetric, Clamp, ramp 0.2 s)", |_| {}),
        ("MinimumPressure (Eq. 4)", |s| s.numerics.pressure_gradient = PressureGradientForm::MinimumPressure),
        ("negative pressure Keep", |s| s.numerics.negative_pressure = NegativePressure::Keep),
        ("no gravity ramp", |s| s.numerics.gravity_ramp_s = 0.0),
        ("gravity ramp 0.4 s", |s| s.numerics.gravity_ramp_s = 0.4),
        ("gravity ramp 0.6 s", |s| s.numerics.gravity_ramp_s = 0.6),
        ("collisions 0.5 l0, e = 0.2", |s| s.numerics.collision = Some(Collision { distance_ratio: 0.5, restitution: 0.2 })),
    ];
    println!("still water, 2 s:");
    for (name, edit) in still {
        let mut s = sw.clone();
        edit(&mut s);
        println!("  {name:<42} {}", still_water(&s));
    }
    let dams: [(&str, Edit); 3] = [
        ("shipped (Symmetric, collisions 0.5 l0, e = 0.2)", |_| {}),
        ("MinimumPressure (Eq. 4)", |s| s.numerics.pressure_gradient = PressureGradientForm::MinimumPressure),
        ("no collision model", |s| s.numerics.collision = None),
    ];
    println!("dam break, paper resolution, T <= {T_MAX}:");
    for (name, edit) in dams {
        let mut s = db.clone();
        edit(&mut s);
        println!("  {name:<50} {}", dam_break(&s, &mm));
    }
    Ok(())
}
