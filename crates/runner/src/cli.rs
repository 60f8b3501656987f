//! Command-line arguments (clap derive).

use clap::{Args, Parser, Subcommand};

/// Explore the design space of a vibratory roller's cab isolation: the 5-DOF
/// roller model of MODEL.md solved in the frequency domain.
#[derive(Debug, Parser)]
#[command(name = "cabsweep", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the modes and resonant peaks of the reference roller at a few alphas.
    ///
    /// alpha is the paper's mass-stiffness distribution factor (MODEL.md section 7):
    /// cab mount stiffnesses times alpha, cab mass divided by alpha. The road is
    /// 0.01 m over 0.1 to 10 Hz; the drum runs at 28 Hz (1.9 mm) and 35 Hz (0.9 mm).
    Inspect(InspectArgs),
}

/// Arguments of `cabsweep inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Values of alpha, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.5,1.0,1.5")]
    pub alpha: Vec<f64>,
}
