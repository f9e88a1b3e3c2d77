//! Issue 15: a run with all its outputs is a library call (`mrmps::run::run`), and so is its
//! resumption (`mrmps::run::resume`); the `mrmps` program is a shell over them. The coarse dam
//! break (`--set numerics.spacing_m=0.00365`, 4,178 particles) to 0.02 s with VTK frames and a
//! checkpoint, then resumed to 0.03 s: every file the program writes is there, the report
//! says what was run, and the resumed run's final particles are bit for bit those of a run
//! straight to 0.03 s.

mod common;

use mrmps::run::{RunOptions, resume, run};
use mrmps_engine::overrides::Override;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mrmps-lib-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn options(until: f64) -> RunOptions {
    RunOptions {
        until: Some(until),
        threads: Some(2),
        vtk_every: Some(200),
        checkpoint_every: Some(0.01),
        force: true,
        overrides: vec![Override::parse("numerics.spacing_m=0.00365").unwrap()],
        ..Default::default()
    }
}

#[test]
fn a_run_with_all_its_outputs_is_a_library_call() {
    let scene = common::root().join("scenes/dam_break.ron");
    let tmp = temp_dir("library");
    let (part, whole) = (tmp.join("part"), tmp.join("whole"));
    let report = run(&scene, &part, &options(0.02)).map_err(|f| f.message).unwrap();
    println!("{report}");
    assert_eq!((report.scene.as_str(), report.particles, report.fluid), ("dam_break", 4178, 3200));
    assert!(report.time_s >= 0.02 - 1e-12 && report.time_s < 0.0201, "stopped at t = {}", report.time_s);
    for name in ["summary.json", "final_particles.csv", "front.csv", "particles.pvd", "checkpoint.mrmps", "vtk"] {
        assert!(part.join(name).exists(), "{name} missing after the library run");
    }
    let resumed = resume(&part.join("checkpoint.mrmps"), &part.join("resumed"), &RunOptions { until: Some(0.03), ..options(0.03) })
        .map_err(|f| f.message)
        .unwrap();
    assert!(resumed.steps > report.steps, "the resumed run took no step");
    let straight = run(&scene, &whole, &options(0.03)).map_err(|f| f.message).unwrap();
    assert_eq!(straight.steps, resumed.steps);
    let read = |p: &Path| std::fs::read_to_string(p.join("final_particles.csv")).unwrap();
    assert!(read(&part.join("resumed")) == read(&whole), "the resumed run's final particles differ from the straight run's");
    // An error is a `Failure` with the program's one-line message and exit status.
    let bad = RunOptions { until: Some(-1.0), ..Default::default() };
    let f = run(&scene, &tmp.join("bad"), &bad).expect_err("a negative end time was accepted");
    assert_eq!((f.code, f.message.as_str()), (2, "--until must be a time > 0 s (got -1)"));
}
