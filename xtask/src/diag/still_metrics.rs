//! The still-water figures of tests/still_water.rs for any scene file (a debugging aid):
//! `still_metrics SCENE`: probe error over the last 0.5 s, worst surface level, largest speed
//! after 1 s.
use mrmps_engine::validation;
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    match validation::still_water(&scene, 2) {
        Ok(f) => println!(
            "probe {:+.2} %, surface {:.2} l0, speed after 1 s {:.3} m/s",
            100.0 * f.probe_error(),
            f.worst_level_m / scene.numerics.spacing_m,
            f.max_speed_after_1s
        ),
        Err(e) => println!("{e}"),
    }
}
