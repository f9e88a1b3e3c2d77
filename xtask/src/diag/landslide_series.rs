//! Prints the slope force series of a landslide scene (a debugging aid): `landslide_series SCENE`.
use mrmps_engine::validation::landslide_run;
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let r = landslide_run(&scene, 2, scene.end_time_s).unwrap();
    for (t, f) in r.slope_force.iter().step_by(5) {
        print!("{t:.2} {f:.0}; ");
    }
    println!();
}
