//! `cargo xtask rerun-overhead [--until S]`: the cost of logging to Rerun at the default cadence
//! on the paper dam break. Builds `mrmps`, then runs `scenes/dam_break.ron` to `--until`
//! (default 0.1 s) alternately without and with `--rerun save=...` (twice each, the shorter
//! wall time of each kept), and prints both wall times (of the whole `mrmps` process, so that
//! the recording's final flush counts) and the overhead.

use std::path::Path;
use std::process::Command;

/// The number under `key` at the top level of a run's `summary.json`.
pub fn summary_number(summary: &Path, key: &str) -> Result<f64, String> {
    let text = std::fs::read_to_string(summary).map_err(|e| format!("{}: {e}", summary.display()))?;
    let tag = format!("\"{key}\":");
    let at = text.find(&tag).ok_or(format!("no {key} in summary.json"))?;
    let rest = &text[at + tag.len()..];
    let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
    rest[..end].trim().parse().map_err(|e| format!("{key}: {e}"))
}

fn wall_of(summary: &Path) -> Result<f64, String> {
    summary_number(summary, "wall_s")
}

pub fn run(args: &[String]) -> Result<(), String> {
    let until = match args.iter().position(|a| a == "--until") {
        Some(k) => args.get(k + 1).ok_or("--until needs a value")?.parse::<f64>().map_err(|e| e.to_string())?,
        None => 0.1,
    };
    let root = crate::root();
    let exe = crate::build_mrmps()?;
    let dir = std::env::temp_dir().join(format!("mrmps-overhead-{}", std::process::id()));
    let (mut plain, mut logged) = (f64::INFINITY, f64::INFINITY);
    let mut size = 0;
    for _ in 0..2 {
        for with in [false, true] {
            let out = dir.join(if with { "logged" } else { "plain" });
            let rrd = dir.join("run.rrd");
            let mut cmd = Command::new(&exe);
            cmd.args(["run", "scenes/dam_break.ron", "--threads", "2", "--force", "--until", &until.to_string()])
                .arg("--out")
                .arg(&out)
                .env("CI", "1");
            if with {
                cmd.arg(format!("--rerun=save={}", rrd.display()));
            }
            let start = std::time::Instant::now();
            let o = cmd.current_dir(&root).output().map_err(|e| e.to_string())?;
            let w = start.elapsed().as_secs_f64();
            if !o.status.success() {
                return Err(String::from_utf8_lossy(&o.stderr).into_owned());
            }
            // The run itself must have completed.
            wall_of(&out.join("summary.json"))?;
            if with {
                logged = logged.min(w);
                size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
            } else {
                plain = plain.min(w);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("dam_break to t = {until} s, 2 threads, Rerun frames every 50 steps (the default), shorter of two runs each:");
    println!(
        "  without logging {plain:.2} s, with --rerun save {logged:.2} s ({:.1} MB): overhead {:+.1} %",
        size as f64 / 1e6,
        100.0 * (logged / plain - 1.0)
    );
    Ok(())
}
