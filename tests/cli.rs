//! The `mrmps` command line: `check`, a short `run`, and every kind of bad input, which must
//! end in one `error:` line and a non-zero exit status, never a panic.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mrmps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mrmps")).args(args).current_dir(common::root()).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a clean rejection: exit status `code`, one line on stderr starting with `error:` and
/// containing every one of `needles`.
fn rejected(o: &Output, code: i32, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "expected one line, got: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "expected {n:?} in: {err}");
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mrmps-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a variant of the still-water scene with `from` replaced by `to`.
fn variant(dir: &Path, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(common::root().join("scenes/still_water.ron")).unwrap();
    assert!(text.contains(from), "{from:?} not in the scene");
    let path = dir.join("scene.ron");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path.to_str().unwrap().to_string()
}

/// Runs `mrmps check` on a shipped scene and returns its stdout and the particle total.
fn check_total(scene: &str) -> (String, f64) {
    let o = mrmps(&["check", scene]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let line = out.lines().find(|l| l.starts_with("particles: ")).unwrap().to_string();
    println!("{line}");
    let total = line["particles: ".len()..].split_whitespace().next().unwrap().parse().unwrap();
    (out, total)
}

#[test]
fn check_reports_the_dam_break_count_within_one_percent_of_the_paper() {
    let (out, total) = check_total("scenes/dam_break.ron");
    assert!((total / 14_734.0 - 1.0).abs() < 0.01, "{out}");
    assert!(out.contains("fluid 12800"), "{out}");
}

#[test]
fn check_reports_the_dam_break_mr_count_within_one_percent_of_the_paper() {
    let (out, total) = check_total("scenes/dam_break_mr.ron");
    assert!((total / 8_975.0 - 1.0).abs() < 0.01, "{out}");
    assert!(out.contains("level 1 (0.00365 m): 1920"), "{out}");
    // The scheme's settings, as the scene file leaves them (the defaults).
    assert!(
        out.contains("multi-resolution: coarse_split Blended, fictitious_pressure Host, interface_forces Balanced, gradient_correction Coarse"),
        "{out}"
    );
}

#[test]
fn check_reports_the_landslide_counts_within_two_percent_of_the_paper() {
    // Issue 4: 6,242 (single resolution) and 4,242 (the coarse 292 cm x 60 cm region).
    let (out, total) = check_total("scenes/landslide.ron");
    assert!((total / 6_242.0 - 1.0).abs() < 0.02, "{out}");
    let (out, total) = check_total("scenes/landslide_mr.ron");
    assert!((total / 4_242.0 - 1.0).abs() < 0.02, "{out}");
}

#[test]
fn run_writes_gauges_and_one_profile_file_per_time() {
    let dir = temp_dir("profiles");
    let o = mrmps(&["run", "scenes/landslide.ron", "--out", dir.to_str().unwrap(), "--until", "0.5", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let gauge = std::fs::read_to_string(dir.join("gauge_left_wall.csv")).unwrap();
    assert!(gauge.starts_with("t_s,eta_m\n0,0\n"), "{}", &gauge[..40]);
    let profile = std::fs::read_to_string(dir.join("profile_t0.5.csv")).unwrap();
    let lines: Vec<&str> = profile.lines().collect();
    assert_eq!(lines[0], "x_m,eta_m");
    // 0.05 to 4.3 m every 2.5 cm.
    assert_eq!(lines.len(), 1 + 171);
    // Only the times reached so far.
    assert!(!dir.join("profile_t1.0.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_with_another_runs_outputs_is_refused_unless_forced() {
    let dir = temp_dir("force");
    let out = dir.to_str().unwrap();
    let args = ["run", "scenes/still_water.ron", "--out", out, "--until", "0.002", "--threads", "1"];
    let o = mrmps(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.join("old_probe.csv"), "t_s,x\n").unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    rejected(&mrmps(&args), 2, &["holds another run's files", "--force"]);
    let mut forced = args.to_vec();
    forced.push("--force");
    let o = mrmps(&forced);
    assert!(o.status.success(), "{}", stderr(&o));
    // The old run's files are gone, the user's own file is kept, nothing is left half-written.
    assert!(!dir.join("old_probe.csv").exists() && dir.join("notes.txt").exists() && dir.join("summary.json").exists());
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".partial")), "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_continues_a_run_bit_for_bit() {
    // Issue 6: a run to 0.02 s with checkpoints, resumed to 0.04 s, ends with the same
    // final_particles.csv (every value printed in full) as a run straight to 0.04 s.
    let dir = temp_dir("resume");
    let (a, b, c) = (dir.join("a"), dir.join("b"), dir.join("c"));
    let run = |out: &Path, until: &str, extra: &[&str]| {
        let mut args = vec!["run", "scenes/still_water.ron", "--threads", "2", "--until", until, "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = mrmps(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run(&a, "0.02", &["--checkpoint-every", "0.01"]);
    run(&c, "0.04", &[]);
    let ck = a.join("checkpoint.mrmps");
    let o = mrmps(&["resume", ck.to_str().unwrap(), "--out", b.to_str().unwrap(), "--until", "0.04", "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (fb, fc) = (std::fs::read(b.join("final_particles.csv")).unwrap(), std::fs::read(c.join("final_particles.csv")).unwrap());
    assert!(fb == fc, "resumed and straight runs differ");
    // A file that is not a checkpoint is refused in one line.
    std::fs::write(dir.join("bad.mrmps"), "hello").unwrap();
    rejected(&mrmps(&["resume", dir.join("bad.mrmps").to_str().unwrap(), "--out", dir.join("d").to_str().unwrap()]), 2, &["not an mrmps checkpoint"]);
    rejected(
        &mrmps(&["run", "scenes/still_water.ron", "--out", dir.join("e").to_str().unwrap(), "--checkpoint-every", "0"]),
        2,
        &["--checkpoint-every"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scene_too_large_for_the_memory_is_refused_before_building() {
    // 5e-5 m spacing: 3.2e7 fluid particles, about 30 GiB at 1 KiB each (this machine has 24).
    let dir = temp_dir("large");
    let text = std::fs::read_to_string(common::root().join("scenes/still_water.ron")).unwrap();
    let text = text.replacen("spacing_m: 0.005", "spacing_m: 0.00005", 1).replacen("radius_m: Some(0.02)", "radius_m: Some(0.0001)", 1);
    let path = dir.join("huge.ron");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    rejected(&mrmps(&["check", p]), 2, &["would build about", "--allow-large"]);
    rejected(&mrmps(&["run", p, "--out", dir.join("o").to_str().unwrap()]), 2, &["GiB available"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_viewer_and_vtk_options_are_rejected() {
    let dir = temp_dir("opts");
    let out = dir.to_str().unwrap();
    rejected(&mrmps(&["run", "scenes/still_water.ron", "--out", out, "--rerun", "open"]), 2, &["--rerun"]);
    rejected(&mrmps(&["run", "scenes/still_water.ron", "--out", out, "--vtk", "0"]), 2, &["--vtk"]);
    rejected(&mrmps(&["run", "scenes/still_water.ron", "--out", out, "--color-by", "mood"]), 2, &["--color-by"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_writes_summary_and_front() {
    let dir = temp_dir("run");
    let o = mrmps(&["run", "scenes/dam_break.ron", "--out", dir.to_str().unwrap(), "--until", "0.002", "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    for key in [
        "\"particles\": 14738",
        "\"fluid_particles\": 12800",
        "\"steps\": ",
        "\"sim_time_s\": ",
        "\"dt_s\": ",
        "\"wall_s\": ",
        "\"particle_steps_per_s\": ",
        "\"threads\": 2",
        "\"neighbour_search\": ",
        "\"pressure_gradient\": ",
        "\"status\": \"completed\"",
    ] {
        assert!(summary.contains(key), "{key} missing from {summary}");
    }
    let front = std::fs::read_to_string(dir.join("front.csv")).unwrap();
    let mut lines = front.lines();
    assert_eq!(lines.next(), Some("t_s,x_m"));
    let first: Vec<f64> = lines.next().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(first[0], 0.0);
    assert!((first[1] - 0.146).abs() < 1e-9, "front at t = 0: {}", first[1]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn missing_scene_file() {
    rejected(&mrmps(&["check", "scenes/no_such_scene.ron"]), 2, &["no_such_scene.ron", "cannot read"]);
}

#[test]
fn syntax_error_names_line_and_column() {
    let dir = temp_dir("syntax");
    let path = variant(&dir, "courant: 0.5,", "courant: 0.5 0.6,");
    let o = mrmps(&["check", &path]);
    rejected(&o, 2, &["scene.ron:"]);
    // `file:line:col: message`
    let err = stderr(&o);
    let after = err.split("scene.ron:").nth(1).unwrap();
    let mut parts = after.split(':');
    assert!(parts.next().unwrap().parse::<u32>().is_ok() && parts.next().unwrap().parse::<u32>().is_ok(), "{err}");
}

#[test]
fn unknown_and_missing_fields_are_named() {
    let dir = temp_dir("fields");
    rejected(&mrmps(&["check", &variant(&dir, "courant: 0.5,", "courant: 0.5, curant: 0.5,")]), 2, &["curant"]);
    rejected(&mrmps(&["check", &variant(&dir, "courant: 0.5,", "")]), 2, &["courant"]);
}

#[test]
fn values_out_of_range_are_rejected_with_their_field() {
    let dir = temp_dir("range");
    let cases: &[(&str, &str, &str)] = &[
        ("spacing_m: 0.005", "spacing_m: -0.005", "numerics.spacing_m"),
        ("spacing_m: 0.005", "spacing_m: 0.0", "numerics.spacing_m"),
        ("kernel_ratio: 2.0", "kernel_ratio: 1.0", "numerics.kernel_ratio"),
        ("free_surface_beta: 0.99", "free_surface_beta: 0.0", "numerics.free_surface_beta"),
        ("free_surface_beta: 0.99", "free_surface_beta: 1.2", "numerics.free_surface_beta"),
        ("courant: 0.5", "courant: 0.0", "numerics.courant"),
        ("courant: 0.5", "courant: 1.5", "numerics.courant"),
        ("max_m: (0.4, 0.2)", "max_m: (0.45, 0.2)", "outside the tank"),
        (
            "(min_m: (0.0, 0.0), max_m: (0.4, 0.2)),",
            "(min_m: (0.0, 0.0), max_m: (0.4, 0.2)), (min_m: (0.1, 0.1), max_m: (0.2, 0.25)),",
            "overlaps fluid[0]",
        ),
    ];
    for (from, to, field) in cases {
        rejected(&mrmps(&["check", &variant(&dir, from, to)]), 2, &[field]);
    }
}

#[test]
fn unwritable_output_folder() {
    let dir = temp_dir("out");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    let out = file.join("sub");
    rejected(&mrmps(&["run", "scenes/still_water.ron", "--out", out.to_str().unwrap(), "--until", "0.001"]), 2, &["output folder"]);
}

#[test]
fn bad_arguments_are_rejected() {
    let dir = temp_dir("args");
    let out = dir.to_str().unwrap();
    rejected(&mrmps(&["run", "scenes/still_water.ron", "--out", out, "--until", "-1"]), 2, &["--until"]);
    rejected(&mrmps(&["run", "scenes/still_water.ron", "--out", out, "--threads", "0"]), 2, &["--threads"]);
}

#[test]
fn a_run_that_blows_up_stops_naming_the_step_and_keeps_its_outputs() {
    // Gravity of 10^7 m/s^2 at once crushes the water against the bottom in the first steps
    // (the sound speed raised to what `check` asks for such a gravity, 4,000 m/s).
    let dir = temp_dir("blowup");
    let text = std::fs::read_to_string(common::root().join("scenes/still_water.ron")).unwrap();
    let text = text
        .replacen("gravity_m_s2: (0.0, -9.81)", "gravity_m_s2: (0.0, -1.0e7)", 1)
        .replacen("sound_speed_m_s: 20.0", "sound_speed_m_s: 4000.0", 1)
        .replacen("gravity_ramp_s: 0.2", "gravity_ramp_s: 0.0", 1);
    let scene = dir.join("scene.ron");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let o = mrmps(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--until", "0.002"]);
    rejected(&o, 1, &["run stopped at step", "particle", "n/n0", "above 1.5"]);
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"stopped\""), "{summary}");
    assert!(std::fs::read_to_string(out.join("bottom_pressure.csv")).unwrap().starts_with("t_s,p_pa\n"));
    // Issue 6: the checkpoint holds the last good step (rebuilt from a snapshot), so that a
    // resumed run fails at the same step with the same message, and the failed step's
    // particles are kept for the diagnosis.
    let message = String::from_utf8_lossy(&o.stderr).to_string();
    let at = message.find("run stopped at step").unwrap();
    let stop = message[at..].split(" (").next().unwrap().to_string();
    assert!(out.join("failed_step_particles.csv").exists());
    let again = dir.join("again");
    let r = mrmps(&["resume", out.join("checkpoint.mrmps").to_str().unwrap(), "--out", again.to_str().unwrap(), "--until", "0.002"]);
    rejected(&r, 1, &[&stop]);
    assert_eq!(
        std::fs::read(out.join("final_particles.csv")).unwrap(),
        std::fs::read(again.join("final_particles.csv")).unwrap(),
        "the resumed run's last good step differs from the first run's"
    );
}
