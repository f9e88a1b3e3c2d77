//! `mrmps`: check and run MR-WC-MPS scenes. A thin shell over the `mrmps` library
//! (crates/cli/lib.rs): the arguments, the plugins the program knows, the exit status.
//!
//! Every failure is one line on stderr starting with `error:` and a non-zero exit status:
//! 2 for bad input (scene or arguments), 1 for a run that had to stop. A run interrupted by
//! Ctrl-C or SIGTERM prints one `interrupted by ...` line and exits with 130.

use clap::{Parser, Subcommand};
use mrmps::{interrupt, run, viewer};
use mrmps_engine::overrides::Override;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "mrmps", version, about = "Multi-resolution weakly compressible MPS simulations of free-surface flows")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print its particle counts by role, without running it.
    Check {
        /// Scene file (RON).
        scene: PathBuf,
        /// Override a value of the scene: PATH=VALUE, the path as in the file (e.g.
        /// numerics.spacing_m=0.00365, fluid[0].max_m=(0.2,0.4)), the value in RON; repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE", value_parser = Override::parse)]
        set: Vec<Override>,
        #[command(flatten)]
        memory: MemoryArgs,
    },
    /// Run a scene, writing probes (CSV) and summary.json into the output folder.
    Run {
        /// Scene file (RON).
        scene: PathBuf,
        /// Override a value of the scene: PATH=VALUE, the path as in the file (e.g.
        /// numerics.spacing_m=0.00365, end_time_s=0.5), the value in RON; repeatable. Recorded
        /// in summary.json; checkpoints hold the overridden scene.
        #[arg(long = "set", value_name = "PATH=VALUE", value_parser = Override::parse)]
        set: Vec<Override>,
        #[command(flatten)]
        args: RunArgs,
        #[command(flatten)]
        memory: MemoryArgs,
    },
    /// Continue a run from a checkpoint (bit for bit the same as the uninterrupted run); the
    /// outputs in the folder start at the checkpoint's time.
    Resume {
        /// Checkpoint file (DIR/checkpoint.mrmps of an earlier run).
        checkpoint: PathBuf,
        #[command(flatten)]
        args: RunArgs,
    },
}

/// The memory guard of `check` and `run`: a scene whose particles would not fit is refused
/// before it is built.
#[derive(clap::Args)]
struct MemoryArgs {
    /// Build the particles even if they may not fit in memory.
    #[arg(long)]
    allow_large: bool,
    /// Memory the run may use, GiB (default: what the machine has available, MemAvailable);
    /// for a machine shared with other jobs, or a container whose limit the kernel's figure
    /// does not show.
    #[arg(long, value_name = "GIB")]
    memory_limit: Option<f64>,
}

impl MemoryArgs {
    fn guard(&self) -> run::MemoryGuard {
        run::MemoryGuard { allow_large: self.allow_large, limit_gib: self.memory_limit }
    }
}

/// What `run` and `resume` share: where the outputs go and what they hold.
#[derive(clap::Args)]
struct RunArgs {
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Simulated end time, s (default: the scene's end_time_s).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    until: Option<f64>,
    /// Threads of the pair loops (default: all cores).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Log to Rerun: spawn (a local viewer), connect[=URL] (a running one) or
    /// save=FILE.rrd. Without it nothing of Rerun runs.
    #[arg(long, value_name = "TARGET", value_parser = viewer::Target::parse)]
    rerun: Option<viewer::Target>,
    /// Steps between two Rerun frames (default: the scene's output.rerun_every_steps, 50).
    #[arg(long, value_name = "K")]
    rerun_every: Option<u64>,
    /// Field the fluid particles are coloured by in Rerun.
    #[arg(long, value_enum, default_value_t = viewer::ColorBy::Pressure)]
    color_by: viewer::ColorBy,
    /// Write ParaView frames (DIR/vtk/*.vtp and DIR/particles.pvd) every EVERY steps and of
    /// the final state.
    #[arg(long, value_name = "EVERY")]
    vtk: Option<u64>,
    /// Replace another run's outputs in the output folder.
    #[arg(long)]
    force: bool,
    /// Write the full state to DIR/checkpoint.mrmps every SECONDS of simulated time and at
    /// the end (for `mrmps resume`).
    #[arg(long, value_name = "SECONDS")]
    checkpoint_every: Option<f64>,
}

impl RunArgs {
    fn options(self, memory: run::MemoryGuard, overrides: Vec<Override>) -> (PathBuf, run::RunOptions) {
        let RunArgs { out, until, threads, rerun, rerun_every, color_by, vtk, force, checkpoint_every } = self;
        let plugins = PLUGINS.to_vec();
        let opt = run::RunOptions {
            until,
            threads,
            rerun,
            rerun_every,
            color_by,
            vtk_every: vtk,
            force,
            checkpoint_every,
            memory,
            overrides,
            plugins,
            progress: true,
        };
        (out, opt)
    }
}

/// The plugins a scene run by `mrmps` may name (`plugins: [(name: ..., params: ...)]`): add
/// yours here to have the program know it.
pub static PLUGINS: &[&(dyn mrmps_engine::plugin::Plugin + 'static)] = &mrmps_example_plugins::ALL;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // clap's message spans several lines (usage, tips): keep the first, which says
            // what is wrong, and point to --help.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("invalid arguments").trim_start_matches("error: ");
            eprintln!("error: {first} (see mrmps --help)");
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Check { scene, set, memory } => run::check(&scene, &set, &memory.guard(), PLUGINS),
        Command::Run { scene, set, args, memory } => {
            let (out, opt) = args.options(memory.guard(), set);
            run::run(&scene, &out, &opt).map(|r| println!("{r}"))
        }
        Command::Resume { checkpoint, args } => {
            // The checkpoint's particles were built once already.
            let (out, opt) = args.options(run::MemoryGuard { allow_large: true, limit_gib: None }, Vec::new());
            run::resume(&checkpoint, &out, &opt).map(|r| println!("{r}"))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            // An interruption is the user's doing, not an error: its line says what it is.
            let prefix = if f.code == interrupt::EXIT_STATUS { "" } else { "error: " };
            eprintln!("{prefix}{}", f.message.replace('\n', " "));
            ExitCode::from(f.code)
        }
    }
}
