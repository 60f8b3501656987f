//! # cabsweep
//!
//! The command line of cabsweep: parses arguments and dispatches to the
//! subcommands (one module each), which call study-spec, the runner library and
//! the results crate. A thin layer: no physics and no file format here; the
//! progress bar, the printed report and the exit codes live here.

mod cli;
mod cmd_bench;
mod cmd_compare;
mod cmd_merge;
mod cmd_plot;
mod cmd_rank;
mod cmd_report;
mod cmd_run;
mod cmd_validate;
mod inspect;
mod measurements;
mod progress;
mod report;
mod signals;
mod table;

use std::process::ExitCode;

use clap::Parser;

/// Exit code of an error (IO, existing results, a folder in use, an incompatible
/// resume or merge).
const EXIT_ERROR: u8 = 1;
/// Exit code of an invalid study file or invalid arguments.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run that completed with failed configurations.
const EXIT_FAILED_CONFIGS: u8 = 3;
/// Exit code of a run whose verification found the fast route off somewhere.
const EXIT_VERIFICATION: u8 = 4;
/// Exit code of a run stopped by SIGINT or SIGTERM (128 + SIGINT).
const EXIT_INTERRUPTED: u8 = 130;

/// How a successful command ended.
pub enum Outcome {
    /// Everything went well.
    Success,
    /// The run completed, but some configurations could not be evaluated.
    FailedConfigs,
    /// The run completed, but the verification replaced some configurations' numbers.
    Deviations,
    /// The run was stopped before the end; what was done is saved.
    Interrupted,
    /// A check found a difference (`compare`).
    Differs,
}

impl Outcome {
    /// How a finished run or merge ended: deviations corrected by the verification
    /// first, then failed configurations or evaluations.
    pub fn of(finished: &runner::finish::Finished) -> Self {
        let failed = finished.ranked.failed + finished.analysis.as_ref().map_or(0, |a| a.failed);
        if finished.replaced > 0 {
            Outcome::Deviations
        } else if failed > 0 {
            Outcome::FailedConfigs
        } else {
            Outcome::Success
        }
    }
}

/// An invalid command-line argument (exit code 2), e.g. a `--shard` that is not
/// `I/N`, a drum tag or axis the results do not have.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// A results folder that cannot be read as results, where the command's exit code
/// tells that apart from a difference or a failure (`compare`: exit code 2).
#[derive(Debug)]
pub struct Unreadable(pub results::Error);

impl std::fmt::Display for Unreadable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for Unreadable {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.0)
    }
}

/// A [`Usage`] error saying `message`.
pub fn usage(message: String) -> anyhow::Error {
    anyhow::Error::new(Usage(message))
}

/// Exit code when stdout is closed early (`cabsweep rank ... | head`): 128 + SIGPIPE,
/// what a shell reports for a program the signal ended.
const EXIT_BROKEN_PIPE: i32 = 141;

/// Ends the process quietly with [`EXIT_BROKEN_PIPE`] when printing to stdout panics
/// because the reader has gone (Rust ignores SIGPIPE, so `println!` panics instead);
/// every other panic is reported as usual.
fn quiet_on_broken_pipe() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(EXIT_BROKEN_PIPE);
        }
        report(info);
    }));
}

/// `err` and its causes, each after a colon as `{:#}` writes them, but a cause that
/// the text says already at its end left out: an error whose message includes its
/// source (`creating out: File exists (os error 17)`) says it once.
fn message(err: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if out.is_empty() {
            out = text;
        } else if !out.ends_with(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
    }
    out
}

fn main() -> ExitCode {
    quiet_on_broken_pipe();
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Run(args) => cmd_run::run(&args),
        cli::Command::Merge(args) => cmd_merge::run(&args),
        cli::Command::Validate(args) => cmd_validate::run(&args),
        cli::Command::Rank(args) => cmd_rank::run(&args),
        cli::Command::Compare(args) => cmd_compare::run(&args),
        cli::Command::Inspect(args) => inspect::run(&args),
        cli::Command::Plot(args) => cmd_plot::run(&args),
        cli::Command::Report(args) => cmd_report::run(&args),
        cli::Command::Bench(args) => cmd_bench::run(&args),
    };
    match result {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::FailedConfigs) => ExitCode::from(EXIT_FAILED_CONFIGS),
        Ok(Outcome::Deviations) => ExitCode::from(EXIT_VERIFICATION),
        Ok(Outcome::Interrupted) => ExitCode::from(EXIT_INTERRUPTED),
        Ok(Outcome::Differs) => ExitCode::from(EXIT_ERROR),
        Err(err) => {
            eprintln!("error: {}", message(&err));
            let bad_input = err.downcast_ref::<study_spec::StudyError>().is_some()
                || err.downcast_ref::<Usage>().is_some()
                || err.downcast_ref::<Unreadable>().is_some()
                || err.downcast_ref::<study_spec::measurement::FileError>().is_some();
            ExitCode::from(if bad_input { EXIT_BAD_INPUT } else { EXIT_ERROR })
        }
    }
}
