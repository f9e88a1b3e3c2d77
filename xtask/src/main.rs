//! Project tasks that are too heavy for `cargo test`: `cargo xtask <task>`.
//!
//! - `bench [--steps N] [--rounds R]`: the paper-resolution dam break for N steps (default 3000)
//!   on 1 and on 2 threads, side by side in this process, R rounds in turn (default 1):
//!   particle-steps per second, the speed-up (its median over the rounds) and the per-stage split.
//!   `bench --scale [--steps N]`: the dam break at l0, l0/2, l0/4 and l0/8 (15 k to 850 k
//!   particles), N steps each (default 200) on 2 threads, each in a process of its own, the
//!   faster of two rounds: particle-steps/s, peak memory per particle, stage shares.
//!   `bench --whole [--rounds N]`: the benchmark's 2,000 steps and the whole `mrmps run` of the
//!   dam break to 0.3 s alternated, N rounds (default 3): each round's ratio and the median.
//! - `bench-kernel [--repeat N] [--mr]`: the number-density pair loop alone, N calls on 1 and 2
//!   threads after 200 steps and at t = 0.1 s (seconds; for judging a change to the hottest
//!   kernel); with `--mr` the multi-resolution number density against it, side by side.
//! - `bench-mr [--repeat N] [--only TEXT]`: the whole dam break to 0.3 s and the whole
//!   landslide to 2.5 s, single against multi-resolution (and each MR option), N rounds
//!   (default 2) in this process: wall times, the better run's ratio MR/SR, stage times.
//! - `validate`: the dam-break surge front at the paper resolution and at 2x and 4x coarser
//!   spacing against Martin & Moyce (1952) and Koshizuka & Oka (1996): RMS of `Z` for
//!   `T <= 3`. Writes the paper-resolution front to `docs/validation/dam_break_front.csv`.
//!   Then the continuity model's fronts (`--only continuity` runs them alone, `--set PATH=VALUE`
//!   changes an option on them).
//! - `choices`: the open numerical choices measured side by side (docs/method-choices.md).
//! - `landslide`: the submarine landslide, single against multi-resolution, with two
//!   single-resolution runs as the yardstick of numerical noise; profile differences and event
//!   times (docs/validation/landslide.md).
//! - `extended-tank [--factors F,F] [--chart-only]`: the landslide tank lengthened on the left
//!   2 to 10 times, SR against four MR variants (paper layout, coarse walls, with per-level
//!   time steps, three levels), wall time for 1 s simulated and the free surface's distance
//!   from SR's; CSV and bar chart in docs/validation/.
//! - `rerun-overhead [--until S]`: the paper dam break with and without Rerun logging.
//! - `report`: speed against error over a sweep of layouts (docs/report/).
//! - `screenshots [--until S]`: the Rerun viewer and ParaView on the paper dam break at t = S,
//!   as PNG files in docs/images/ (the README's pictures).
//! - `stress`: the hard cases (long still water, dam break to 1.5 s, MR variants, landslide).
//! - `pressure [--only still|dam|impact] [--model paper|continuity] [--set PATH=VALUE ...]
//!   [--members K]`: the pressure quality (issue 16): still-water profile against hydrostatics,
//!   the dam break's wall sensor (noise ratio, peak) and its interior particles with zero
//!   pressure at 0.3 s, the impact case against Buchner (2002); `K` round-off members of each.
//! - `diag TOOL ARGS`: the engine developers' debugging aids (`state_hash`, `run_for`,
//!   `split_census`, ...; src/diag/mod.rs lists them).

mod bench;
mod chart;
mod choices;
mod diag;
mod extended_tank;
mod landslide;
mod overhead;
mod pressure;
mod report;
mod screenshots;
mod stress;
mod validate;

use std::path::PathBuf;
use std::process::ExitCode;

/// The repository root (the parent of this crate).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask sits in the repository").to_path_buf()
}

/// Builds the `mrmps` program (release) and gives its path, for the tasks that time or drive
/// whole runs of it.
pub fn build_mrmps() -> Result<PathBuf, String> {
    let root = root();
    let built = std::process::Command::new(env!("CARGO")).args(["build", "--release", "--quiet", "-p", "mrmps"]).current_dir(&root).status();
    if !built.map_err(|e| format!("cargo build -p mrmps: {e}"))?.success() {
        return Err("cargo build -p mrmps failed".into());
    }
    Ok(root.join("target/release/mrmps"))
}

/// The value after the first `flag` (e.g. `--only`) in `args`, if any.
pub fn flag_value<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    args.iter().position(|a| a == flag).and_then(|k| args.get(k + 1)).map(String::as_str)
}

/// Every `--set PATH=VALUE` of `args`, parsed (scene overrides, as `mrmps run --set` takes them).
pub fn set_overrides(args: &[String]) -> Result<Vec<mrmps_engine::overrides::Override>, String> {
    args.iter()
        .enumerate()
        .filter(|(_, a)| *a == "--set")
        .filter_map(|(k, _)| args.get(k + 1))
        .map(|v| mrmps_engine::overrides::Override::parse(v))
        .collect()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("bench") => bench::run(&args[1..]),
        Some("bench-mr") => bench::run_mr(&args[1..]),
        Some("bench-kernel") => bench::run_kernel(&args[1..]),
        Some("validate") => validate::run(&args[1..]),
        Some("choices") => choices::run(&args[1..]),
        Some("landslide") => landslide::run(&args[1..]),
        Some("extended-tank") => extended_tank::run(&args[1..]),
        Some("rerun-overhead") => overhead::run(&args[1..]),
        Some("report") => report::run(&args[1..]),
        Some("screenshots") => screenshots::run(&args[1..]),
        Some("stress") => stress::run(&args[1..]),
        Some("diag") => diag::run(&args[1..]),
        Some("pressure") => pressure::run(&args[1..]),
        _ => Err("usage: cargo xtask <bench [--steps N] [--rounds R] | bench --scale [--steps N] | bench --whole [--rounds N] | bench-kernel [--repeat N] [--mr] | bench-mr [--repeat N] [--only TEXT] | validate [--only continuity] [--set PATH=VALUE] | choices | landslide | extended-tank [--factors 2,10] [--chart-only] | rerun-overhead | report | screenshots [--until S] | stress | pressure [--only still|dam|impact] [--model paper|continuity] [--set PATH=VALUE] [--members K] | diag TOOL ARGS>"
            .to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
