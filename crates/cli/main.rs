//! `mrmps`: check and run MR-WC-MPS scenes.
//!
//! Every failure is one line on stderr starting with `error:` and a non-zero exit status:
//! 2 for bad input (scene or arguments), 1 for a run that had to stop.

mod json;
mod progress;
mod run;

use clap::{Parser, Subcommand};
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
    },
    /// Run a scene, writing probes (CSV) and summary.json into the output folder.
    Run {
        /// Scene file (RON).
        scene: PathBuf,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Simulated end time, s (default: the scene's end_time_s).
        #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
        until: Option<f64>,
        /// Threads of the pair loops (default: all cores).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
    },
}

/// A failure of the program: what to print and the exit status.
pub struct Failure {
    /// One line, printed after `error: `.
    pub message: String,
    /// Exit status.
    pub code: u8,
}

impl Failure {
    /// Bad input: exit status 2.
    pub fn input(message: impl Into<String>) -> Self {
        Self { message: message.into(), code: 2 }
    }
    /// A run that had to stop: exit status 1.
    pub fn run(message: impl Into<String>) -> Self {
        Self { message: message.into(), code: 1 }
    }
}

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
        Command::Check { scene } => run::check(&scene),
        Command::Run { scene, out, until, threads } => run::run(&scene, &out, until, threads),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message.replace('\n', " "));
            ExitCode::from(f.code)
        }
    }
}
