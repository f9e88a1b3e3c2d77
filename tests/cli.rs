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

/// The exact particle counts of every shipped scene, as `check` prints them. The builds are
/// deterministic, so any change of a count is a change of the scene or of how walls and
/// lattices are built, and must be seen here (the fluid counts are the blocks' lattices:
/// dam break 80 x 160, still water 80 x 40). Each is also within 1-2 % of the paper's count
/// where the paper gives one (14,734, 8,975, 6,242, 4,242).
#[test]
fn check_reports_the_exact_particle_counts_of_the_shipped_scenes() {
    let cases: &[(&str, &str, Option<&str>, Option<(f64, f64)>)] = &[
        ("dam_break", "particles: 14738 (fluid 12800, wall 642, ghost 1296)", None, Some((14_734.0, 0.01))),
        (
            "dam_break_mr",
            "particles: 8978 (fluid 7040, wall 642, ghost 1296)",
            Some("resolution levels: level 0 (0.001825 m): 7058, level 1 (0.00365 m): 1920"),
            Some((8_975.0, 0.01)),
        ),
        (
            "dam_break_mr_walls",
            "particles: 8702 (fluid 7040, wall 550, ghost 1112)",
            Some("resolution levels: level 0 (0.001825 m): 6497, level 1 (0.00365 m): 2205"),
            None,
        ),
        ("landslide", "particles: 6287 (fluid 5350, wall 294, ghost 643)", None, Some((6_242.0, 0.02))),
        (
            "landslide_mr",
            "particles: 4199 (fluid 3262, wall 294, ghost 643)",
            Some("resolution levels: level 0 (0.025 m): 3503, level 1 (0.05 m): 696"),
            Some((4_242.0, 0.02)),
        ),
        ("still_water", "particles: 3818 (fluid 3200, wall 202, ghost 416)", None, None),
        (
            "still_water_mr",
            "particles: 2858 (fluid 2240, wall 202, ghost 416)",
            Some("resolution levels: level 0 (0.005 m): 2538, level 1 (0.01 m): 320"),
            None,
        ),
        (
            "still_water_3level",
            "particles: 2738 (fluid 2120, wall 202, ghost 416)",
            Some("resolution levels: level 0 (0.005 m): 2538, level 1 (0.01 m): 160, level 2 (0.02 m): 40"),
            None,
        ),
    ];
    for &(name, counts, levels, paper) in cases {
        let (out, total) = check_total(&format!("scenes/{name}.ron"));
        assert!(out.lines().any(|l| l == counts), "{name}: expected {counts:?} in {out}");
        if let Some(levels) = levels {
            assert!(out.lines().any(|l| l == levels), "{name}: expected {levels:?} in {out}");
        }
        if let Some((count, within)) = paper {
            assert!((total / count - 1.0).abs() < within, "{name}: {total} against the paper's {count}");
        }
    }
}

#[test]
fn check_prints_the_multi_resolution_settings() {
    let (out, _) = check_total("scenes/dam_break_mr.ron");
    // The scheme's settings, as the scene file leaves them (the defaults).
    assert!(
        out.contains(
            "multi-resolution: coarse_split Blended, fictitious_pressure Host, interface_forces Balanced, gradient_correction Coarse, time_stepping Global"
        ),
        "{out}"
    );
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
    // 2e-4 m spacing: 2e6 fluid particles, about 1.9 GiB at 1 KiB each, against a stated limit
    // of 1 GiB: refused on any host. (The default limit, the machine's available memory, is
    // the host's own; the shipped scenes need well under 1 GiB, as the last check shows.)
    let dir = temp_dir("large");
    let text = std::fs::read_to_string(common::root().join("scenes/still_water.ron")).unwrap();
    let text = text.replacen("spacing_m: 0.005", "spacing_m: 0.0002", 1).replacen("radius_m: Some(0.02)", "radius_m: Some(0.0008)", 1);
    let path = dir.join("huge.ron");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    rejected(&mrmps(&["check", p, "--memory-limit", "1"]), 2, &["would build about 2.0", "1.0 GiB of --memory-limit", "--allow-large"]);
    rejected(&mrmps(&["run", p, "--memory-limit", "1", "--out", dir.join("o").to_str().unwrap()]), 2, &["would build about", "--allow-large"]);
    assert!(!dir.join("o").exists(), "the refused run created its folder");
    rejected(&mrmps(&["check", p, "--memory-limit", "0"]), 2, &["--memory-limit"]);
    assert!(mrmps(&["check", "scenes/dam_break.ron", "--memory-limit", "1"]).status.success());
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

/// Reads `"key": value` from a summary.json as text.
fn summary_field(summary: &str, key: &str) -> String {
    let at = summary.find(&format!("\"{key}\": ")).unwrap_or_else(|| panic!("{key} missing from {summary}")) + key.len() + 4;
    summary[at..].split([',', '\n']).next().unwrap().trim().trim_matches('"').to_string()
}

/// Starts `mrmps run` on the still water far past its end and sends `signal` once the run is
/// stepping (its pressure series has `samples` rows); returns the output folder and the output.
fn interrupted_run(dir: &Path, name: &str, signal: &str, samples: usize) -> (PathBuf, Output) {
    let out = dir.join(name);
    let mut child = Command::new(env!("CARGO_BIN_EXE_mrmps"))
        .args(["run", "scenes/still_water.ron", "--until", "1000", "--threads", "2", "--vtk", "40", "--out", out.to_str().unwrap()])
        .current_dir(common::root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let series = out.join("bottom_pressure.csv.partial");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&series).map_or(0, |t| t.lines().count()) < 1 + samples {
        assert!(start.elapsed().as_secs() < 300, "the run did not start stepping");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before the signal");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    (out, child.wait_with_output().unwrap())
}

#[test]
fn a_signal_stops_the_run_at_a_step_end_with_every_output_and_resume_continues_bit_for_bit() {
    // Issue 12: Ctrl-C (SIGINT) or SIGTERM stops the run at the end of the step it is in, writes
    // every output of that step and a checkpoint, the summary with status "interrupted", and
    // exits with 130.
    let dir = temp_dir("interrupt");
    for (signal, name) in [("INT", "int"), ("TERM", "term")] {
        let (out, o) = interrupted_run(&dir, name, signal, 5);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {err}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{err}");
        assert!(lines[0].starts_with(&format!("interrupted by SIG{signal} at step ")) && lines[0].contains("mrmps resume"), "{err}");
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert_eq!(summary_field(&summary, "status"), "interrupted", "{summary}");
        for f in ["bottom_pressure.csv", "gauge_x0.2.csv", "final_particles.csv", "checkpoint.mrmps", "particles.pvd"] {
            assert!(out.join(f).exists(), "SIG{signal}: {f} missing");
        }
        let names: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert!(names.iter().all(|n| !n.ends_with(".partial")), "{names:?}");
        // The last VTK frame is the interrupted step's.
        let steps = summary_field(&summary, "steps");
        assert!(out.join("vtk").join(format!("frame_{steps:0>8}.vtp")).exists(), "no VTK frame of step {steps}");
    }
    // The interrupted run's last state is the state of a straight run at the same step, and
    // resuming its checkpoint continues bit for bit.
    let out = dir.join("int");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let t_stop: f64 = summary_field(&summary, "sim_time_s").parse().unwrap();
    let straight = |until: f64, name: &str| {
        let d = dir.join(name);
        let until = format!("{until:?}");
        let o = mrmps(&["run", "scenes/still_water.ron", "--until", &until, "--threads", "1", "--out", d.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        d
    };
    let at_stop = straight(t_stop, "straight_at_stop");
    assert!(
        std::fs::read(out.join("final_particles.csv")).unwrap() == std::fs::read(at_stop.join("final_particles.csv")).unwrap(),
        "the interrupted run's final particles differ from the straight run's at t = {t_stop}"
    );
    let later = t_stop + 0.02;
    let resumed = dir.join("resumed");
    let o = mrmps(&[
        "resume",
        out.join("checkpoint.mrmps").to_str().unwrap(),
        "--until",
        &format!("{later:?}"),
        "--threads",
        "2",
        "--out",
        resumed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let straight_later = straight(later, "straight_later");
    assert!(
        std::fs::read(resumed.join("final_particles.csv")).unwrap() == std::fs::read(straight_later.join("final_particles.csv")).unwrap(),
        "the resumed run differs from the straight run at t = {later}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_damaged_checkpoint_is_refused_in_one_line() {
    // Issue 12: one changed byte anywhere in a checkpoint (scene text, clock, particles, the
    // checksum itself) makes `resume` fail with one `error:` line and exit status 2.
    let dir = temp_dir("damaged");
    let a = dir.join("a");
    let o =
        mrmps(&["run", "scenes/still_water.ron", "--until", "0.01", "--threads", "1", "--checkpoint-every", "0.01", "--out", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(a.join("checkpoint.mrmps")).unwrap();
    let n = bytes.len();
    for at in [20, 200, n / 4, n / 2, 3 * n / 4, n - 9, n - 1] {
        let mut bad = bytes.clone();
        bad[at] ^= 0x10;
        let path = dir.join(format!("bad_{at}.mrmps"));
        std::fs::write(&path, &bad).unwrap();
        let o = mrmps(&["resume", path.to_str().unwrap(), "--out", dir.join(format!("out_{at}")).to_str().unwrap()]);
        rejected(&o, 2, &["checksum"]);
        assert!(!dir.join(format!("out_{at}")).join("summary.json").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn set_overrides_a_scene_value_and_bad_overrides_are_one_error_line() {
    // The paper dam break at twice its spacing: the fluid block of 0.146 x 0.292 m holds a
    // quarter of the particles (40 x 80 instead of 80 x 160).
    let dir = temp_dir("set");
    let out = dir.join("out");
    let o = mrmps(&[
        "run",
        "scenes/dam_break.ron",
        "--set",
        "numerics.spacing_m=0.00365",
        "--until",
        "0.02",
        "--threads",
        "2",
        "--checkpoint-every",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"overrides\": [\"numerics.spacing_m=0.00365\"]"), "{summary}");
    assert!(summary.contains("\"fluid_particles\": 3200,"), "{summary}");
    // The checkpoint holds the overridden scene: the resumed run is the coarser one.
    let again = dir.join("again");
    let o = mrmps(&["resume", out.join("checkpoint.mrmps").to_str().unwrap(), "--until", "0.03", "--out", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(again.join("summary.json")).unwrap().contains("\"fluid_particles\": 3200,"));
    // `check` says what it overrode.
    let o = mrmps(&["check", "scenes/dam_break.ron", "--set", "end_time_s=0.5", "--set", "numerics.time_stepping=Global"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && text.contains("override: end_time_s=0.5") && text.contains("end time 0.5 s"), "{text}{}", stderr(&o));
    for (set, says) in [
        ("numerics.spacing_x=1", &["--set numerics.spacing_x=1", "spacing_x"][..]),
        ("numerics.spacing_m=abc", &["--set numerics.spacing_m=abc", "Expected float"][..]),
        ("numerics.spacing_m=-1", &["--set numerics.spacing_m=-1", "must be a finite number > 0"][..]),
        ("fluid[3].max_m=(1, 1)", &["--set fluid[3].max_m", "fluid has no entry 3"][..]),
        ("numerics.spacing_m", &["--set", "PATH=VALUE"][..]),
    ] {
        rejected(&mrmps(&["check", "scenes/dam_break.ron", "--set", set]), 2, says);
        rejected(&mrmps(&["run", "scenes/dam_break.ron", "--set", set, "--out", dir.join("bad").to_str().unwrap()]), 2, says);
    }
    assert!(!dir.join("bad").exists(), "a refused run wrote its folder");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_scene_names_a_plugin_compiled_into_mrmps() {
    // `check` lists the plugins a scene uses with their parameters; `run` runs it; a plugin the
    // program does not have, or bad parameters, are one error line before anything is written.
    let plugin = |params: &str| format!("plugins=[(name: \"horizontal_acceleration\", params: {params})]");
    let good = plugin("(a_m_s2: 1.962, ramp_s: 0.5)");
    let o = mrmps(&["check", "scenes/still_water.ron", "--set", &good]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(text.contains("plugin horizontal_acceleration: fluid accelerated by 1.962 m/s^2 along +x, ramped in over 0.5 s"), "{text}");
    let dir = temp_dir("plugin");
    let o = mrmps(&["run", "scenes/still_water.ron", "--set", &good, "--until", "0.01", "--out", dir.join("out").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (set, says) in [
        (
            "plugins=[(name: \"nope\")]".to_string(),
            &["plugins[0]: unknown plugin \"nope\" (known: horizontal_acceleration, fluid_energy, piston)"][..],
        ),
        (plugin("(a: 1.0)"), &["plugins[0]", "Unexpected field named `a`"][..]),
        (plugin("(a_m_s2: 1.0, ramp_s: -1.0)"), &["plugins[0]", "ramp_s must be a time >= 0 s"][..]),
    ] {
        rejected(&mrmps(&["check", "scenes/still_water.ron", "--set", &set]), 2, says);
        rejected(&mrmps(&["run", "scenes/still_water.ron", "--set", &set, "--out", dir.join("bad").to_str().unwrap()]), 2, says);
    }
    assert!(!dir.join("bad").exists(), "a refused run wrote its folder");
    let _ = std::fs::remove_dir_all(dir);
}
