//! # cabsweep
//!
//! The command line of cabsweep: parses arguments and dispatches to the
//! subcommands, which call study-spec, solver-core and the runner library.
//! A thin layer: no physics here. Maps outcomes to exit codes.

mod cli;
mod cmd_bench;
mod cmd_merge;
mod cmd_plot;
mod cmd_rank;
mod cmd_run;
mod cmd_validate;
mod inspect;
mod progress;

use std::process::ExitCode;

use clap::Parser;

/// Exit code of a run that completed with failed configurations.
const EXIT_FAILED_CONFIGS: u8 = 3;
/// Exit code of an invalid study file.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a sweep stopped by SIGINT or SIGTERM (128 + SIGINT).
const EXIT_INTERRUPTED: u8 = 130;

/// How a successful command ended.
pub enum Outcome {
    /// Everything went well.
    Success,
    /// The sweep completed, but some configurations could not be evaluated.
    FailedConfigs,
    /// The sweep was stopped before the end; what was done is saved.
    Interrupted,
}

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Run(args) => cmd_run::run(&args),
        cli::Command::Merge(args) => cmd_merge::run(&args),
        cli::Command::Validate(args) => cmd_validate::run(&args),
        cli::Command::Rank(args) => cmd_rank::run(&args),
        cli::Command::Inspect(args) => inspect::run(&args),
        cli::Command::Plot(args) => cmd_plot::run(&args),
        cli::Command::Bench(args) => cmd_bench::run(&args),
    };
    match result {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::FailedConfigs) => ExitCode::from(EXIT_FAILED_CONFIGS),
        Ok(Outcome::Interrupted) => ExitCode::from(EXIT_INTERRUPTED),
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<study_spec::StudyError>().is_some() {
                ExitCode::from(EXIT_BAD_INPUT)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
