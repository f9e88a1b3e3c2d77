//! Prints the slope force series of a landslide scene (a debugging aid): `landslide_series SCENE`.
use mrmps_engine::{scene::Scene, validation::landslide_run};
pub fn main(args: &[String]) {
    let scene = Scene::load(args[1].as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let r = landslide_run(&scene, 2, scene.end_time_s).unwrap();
    for (t, f) in r.slope_force.iter().step_by(5) {
        print!("{t:.2} {f:.0}; ");
    }
    println!();
}
