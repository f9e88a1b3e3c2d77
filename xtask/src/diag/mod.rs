//! `cargo xtask diag <tool> ARGS`: the debugging aids of the engine's development, one
//! subcommand each (each file's doc comment says its arguments), out of the way of the
//! learning examples (crates/example-plugins/examples). `args[0]` is the tool's name, its
//! arguments follow, as a program's would. They print what they measure and panic on bad
//! input: tools for the engine's developers, not the user's interface (that is `mrmps`).
//! Every tool's SCENE is a scene file or `tank:FACTOR:VARIANT`, a configuration of `cargo
//! xtask extended-tank` ([`scene`]), except `near`'s: a scene file only, since its `PATH=VALUE`
//! overrides edit the file's text.
//!
//! - `state_hash SCENE STEPS [THREADS]`: a hash of the particle state (two builds bit for bit)
//! - `run_for SCENE STEPS [THREADS] [FROM_S]`: per-stage seconds of a stretch of steps
//! - `pair_stats SCENE T1,T2,...`: pairs per particle and the query order's scatter over a run
//! - `courant_samples SCENE CR N STEP [BINNING] [UNTIL_S]`: how many of N runs complete at a
//!   Courant number, the sound speed varied by round-off-sized steps
//! - `front_samples SCENE[,OTHER] FACTOR N STEP [BINNING]`: the spread of the dam break's front RMS
//!   against Martin & Moyce over N runs whose sound speeds differ by round-off-sized steps
//! - `hard_samples K N STEP [BINNING]`: how many of N round-off runs of tests/hard_cases.rs's
//!   layout K meet the hard-case bounds
//! - `near SCENE X Y T0 T1 [PATH=VALUE ...]`: the fluid particles within `re` of a point every
//!   step (or, with T0 < 0, the pressure probe's sum and weights there every step)
//! - `diag`, `fastest`, `rows`, `snapshot`, `closest`: health numbers, fastest particles, row
//!   speeds, particles as CSV, closest host distances between levels, over a run
//! - `split_census`, `imbalance`, `lattice_gain`, `shear_stiffness`: the multi-resolution
//!   measurements of docs/method-choices.md
//! - `still_metrics`, `landslide_series`: the still-water figures and the landslide's slope
//!   force of any scene file

mod closest;
mod courant_samples;
#[allow(clippy::module_inception, reason = "the tool is called diag, as before")]
mod diag;
mod fastest;
mod front_samples;
mod hard_samples;
mod imbalance;
mod landslide_series;
mod lattice_gain;
mod near;
mod pair_stats;
mod rows;
mod run_for;
mod shear_stiffness;
mod snapshot;
mod split_census;
mod state_hash;
mod still_metrics;

/// The tools, for the usage line.
const TOOLS: [&str; 18] = [
    "closest",
    "courant_samples",
    "diag",
    "fastest",
    "front_samples",
    "hard_samples",
    "imbalance",
    "landslide_series",
    "lattice_gain",
    "near",
    "pair_stats",
    "rows",
    "run_for",
    "shear_stiffness",
    "snapshot",
    "split_census",
    "state_hash",
    "still_metrics",
];

pub fn run(args: &[String]) -> Result<(), String> {
    match args.first().map(String::as_str) {
        Some("closest") => closest::main(args),
        Some("courant_samples") => courant_samples::main(args),
        Some("diag") => diag::main(args),
        Some("fastest") => fastest::main(args),
        Some("front_samples") => front_samples::main(args),
        Some("hard_samples") => hard_samples::main(args),
        Some("imbalance") => imbalance::main(args),
        Some("landslide_series") => landslide_series::main(args),
        Some("lattice_gain") => lattice_gain::main(args),
        Some("near") => near::main(args),
        Some("pair_stats") => pair_stats::main(args),
        Some("rows") => rows::main(args),
        Some("run_for") => run_for::main(args),
        Some("shear_stiffness") => shear_stiffness::main(args),
        Some("snapshot") => snapshot::main(args),
        Some("split_census") => split_census::main(args),
        Some("state_hash") => state_hash::main(args),
        Some("still_metrics") => still_metrics::main(args),
        _ => return Err(format!("usage: cargo xtask diag <{}> ARGS (each tool's arguments: xtask/src/diag/TOOL.rs)", TOOLS.join(" | "))),
    }
    Ok(())
}

/// The scene of a tool's SCENE argument: a scene file, or `tank:FACTOR:VARIANT`, a
/// configuration of `cargo xtask extended-tank` (VARIANT `sr` or an index into its variants).
fn scene(arg: &str) -> mrmps_engine::scene::Scene {
    match arg.strip_prefix("tank:").and_then(|spec| spec.split_once(':')) {
        Some((factor, k)) => crate::extended_tank::study_scene(factor.parse().expect("tank:FACTOR:VARIANT"), k),
        None => mrmps_engine::scene::Scene::load(arg.as_ref()).map_err(|e| e.to_string()),
    }
    .unwrap_or_else(|e| panic!("{e}"))
}

/// A tool's optional BINNING argument (`EveryStep` or `WhenSkinSpent`): `None` keeps the
/// scene's own.
fn binning(arg: Option<&String>) -> Option<mrmps_engine::scene::Binning> {
    use mrmps_engine::scene::Binning;
    match arg.map(String::as_str) {
        None => None,
        Some("EveryStep") => Some(Binning::EveryStep),
        Some("WhenSkinSpent") => Some(Binning::WhenSkinSpent),
        Some(other) => panic!("binning {other}: EveryStep or WhenSkinSpent"),
    }
}
