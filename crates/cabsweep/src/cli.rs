//! Command-line arguments (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Explore the design space of a vibratory roller's cab isolation.
///
/// cabsweep solves the 5-DOF roller model (seat, cab, cab pitch, body, body pitch;
/// docs/model.md) in the frequency domain for every configuration of a study,
/// finds the resonant peaks under road excitation, adds the drum's response at its
/// operating points, ranks the configurations and writes Parquet and JSON.
#[derive(Debug, Parser)]
#[command(name = "cabsweep", version, about, long_about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate every configuration of a study and write its results folder.
    ///
    /// Every evaluation the study asks for (its grid or samples, then the design of
    /// its [sensitivity] analysis) is computed in chunks, each saved as a Parquet part
    /// as soon as it is done: configs/ (one row per configuration, grid order) and
    /// sensitivity-evaluations/. Then the configurations are ranked and
    /// sensitivity.parquet, curves.parquet, summary.json, plots/ and report.html written, into
    /// `--out`, the study's `[output] dir`, or results/<study name>. One process at a
    /// time writes a folder (a second is refused, naming the first). Exit codes:
    /// 0 success, 1 error, 2 invalid study or arguments, 3 completed with failed
    /// configurations (recorded in the `status` column), 4 completed, but the
    /// verification found the fast route off by more than 1e-6 somewhere (those
    /// configurations hold the reference route's numbers; summary.json lists them),
    /// 130 interrupted (Ctrl-C or SIGTERM: the run stops after the chunk in flight,
    /// every finished chunk is saved; `--resume` continues).
    Run(RunArgs),
    /// Join the results folders of a sharded run into one.
    ///
    /// Checks that the shards come from the same study, were computed by the same
    /// numbers (cabsweep version and numerics fingerprint) and together cover every
    /// phase exactly once, then writes one results folder with the ranks, the
    /// sensitivity analysis, the summary and the plots computed over the whole study.
    Merge(MergeArgs),
    /// Check whether two results folders hold the same results.
    ///
    /// Compares, in this order, every table of the two folders, value for value
    /// (every column, of the same type; floats by their bits, nulls equal nulls):
    /// the configurations (configs/), ranks.parquet, the sensitivity evaluations
    /// (sensitivity-evaluations/), the optimisation evaluations
    /// (optimize-evaluations/), the robust cases kept (cases/), sensitivity.parquet,
    /// optimum.parquet, curves.parquet, and the model against the measurements
    /// (measurements.parquet, fit.parquet, calibration.parquet). Every file is read
    /// through the digest its manifest records, and summary.json is checked against
    /// its digest too, but not compared (it holds the runs' timings, thread counts
    /// and hosts); nor are the plots or report.html. Exit code 0 when they are the same, 1 when they differ
    /// (the first difference is printed: the table, the column, the row and its id,
    /// both values), 2 when a folder cannot be read as finished results (a damaged
    /// file, named; a manifest whose study text does not hash to its study hash).
    Compare(CompareArgs),
    /// Check a study file and show what it describes, without computing.
    Validate(ValidateArgs),
    /// Re-rank an existing results folder by any metric, without recomputing.
    Rank(RankArgs),
    /// Draw the plots of an existing results folder into its plots/ folder.
    ///
    /// SVG and PNG: the seat and cab-pitch acceleration responses of the study's
    /// configurations (every one for a small study, else the baseline and the best),
    /// road only and with the drum's response at each operating point; the drum
    /// transmissibility from 0.1 to 60 Hz; for a grid of two or more axes, a heat map
    /// of the ranking metric per drum point with the best configuration marked; with
    /// operations, the day's spectra and the A(8) bars; with [sensitivity], the
    /// indices (or elasticities) per metric; with [rank] pareto, the front among all
    /// configurations.
    Plot(PlotArgs),
    /// Write report.html, one self-contained page of a results folder for a review.
    ///
    /// The study, the run's counts, failures and verification, the best
    /// configurations of each ranking beside the baseline (what changed, A(8) and its
    /// verdict, sags and strokes against the bounds), the sensitivity sentence and
    /// chart, the Pareto front and every plot of plots/, inlined. The page makes no
    /// request: it opens offline, from a mail attachment, and prints. `run` and
    /// `merge` write it unless `--no-report`; after `cabsweep plot`, run this again to
    /// take the new plots in.
    Report(ReportArgs),
    /// Measure the speed of the FRF kernel and of the sweep on this machine.
    ///
    /// Reports ns per frequency point of the FRF kernel (one thread) and
    /// configurations per second for the full metric set on one thread and on all.
    Bench(BenchArgs),
    /// Print the modes and resonant peaks of the reference roller at a few alphas.
    ///
    /// alpha is the paper's mass-stiffness distribution factor (docs/model.md section 7):
    /// cab mount stiffnesses times alpha, cab mass divided by alpha. The road is
    /// 0.01 m over 0.1 to 10 Hz; the drum runs at 28 Hz (1.9 mm) and 35 Hz (0.9 mm).
    Inspect(InspectArgs),
}

/// Arguments of `cabsweep run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The study file (TOML; see docs/study-format.md).
    pub study: PathBuf,
    /// Results folder (default: the study's `[output] dir`, else results/<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Overwrite results already in the results folder.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Finish an interrupted run: compute only the chunks that are missing or damaged.
    /// Refused when the study, the shard or the numbers (cabsweep version, numerics
    /// fingerprint) changed since; `--force` starts over.
    #[arg(long)]
    pub resume: bool,
    /// Evaluate one contiguous slice of every phase: `I/N` (0 <= I < N), or `slurm` to
    /// take I and N from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT. The default
    /// results folder gets the suffix `-shard-I-of-N`; join shards with `cabsweep
    /// merge`, which ranks, analyses and plots. Shards draw no plots.
    #[arg(long, value_name = "I/N|slurm")]
    pub shard: Option<String>,
    /// Evaluations per chunk (default 8192): each finished chunk is saved as one
    /// Parquet part. A resumed run keeps the chunk size it started with.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub chunk_size: Option<u64>,
    /// Do not draw the plots (plots/ of the results folder; `cabsweep plot` draws them later).
    #[arg(long)]
    pub no_plots: bool,
    /// Do not write report.html (`cabsweep report` writes it later).
    #[arg(long)]
    pub no_report: bool,
    /// The verification of the run.
    #[command(flatten)]
    pub verify: VerifyArgs,
    /// How the study file is read.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// How a study file named on the command line is read.
#[derive(Debug, Args)]
pub struct ReadArgs {
    /// Accept values outside what any roller has (a sag bound above 1 m, a stroke
    /// bound above 0.5 m, a bound on a parameter outside its range; docs/study-format.md,
    /// Validation) instead of refusing them (exit 2): in a study file as warnings, in a
    /// `rank --constraint` as given. A results folder's own study is always read so,
    /// since it was accepted when its run started (rank, plot, report, merge, and
    /// `run --resume` of the same study).
    #[arg(long)]
    pub allow_implausible: bool,
}

impl ReadArgs {
    /// study-spec's options.
    pub fn options(&self) -> study_spec::LoadOptions {
        study_spec::LoadOptions { allow_implausible: self.allow_implausible }
    }
}

/// How a run or merge checks its numbers by the reference route.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Check this fraction of the configurations (0 to 1) by the reference route too,
    /// besides the best of each ranking and one in every 8192 (which are always
    /// checked). A configuration whose fast-route numbers are off by more than 1e-6
    /// gets the reference route's, is reported, and the exit code is 4.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.0, value_parser = fraction)]
    pub verify: f64,
    /// The relative deviation above which a checked configuration takes the reference
    /// route's numbers (default 1e-6; lower only to exercise the replacement).
    #[arg(long, hide = true, default_value_t = runner::verify::TOLERANCE)]
    pub verify_tolerance: f64,
}

impl VerifyArgs {
    /// The runner's settings.
    pub fn settings(&self) -> runner::verify::Settings {
        runner::verify::Settings { fraction: self.verify, tolerance: self.verify_tolerance }
    }
}

/// A fraction in [0, 1].
fn fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("{s:?} is not a number"))?;
    if (0.0..=1.0).contains(&v) { Ok(v) } else { Err(format!("{v} is not in [0, 1]")) }
}

/// Arguments of `cabsweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' results folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Results folder to write (default: the study's `[output] dir`, else results/<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite results already in the output folder.
    #[arg(long)]
    pub force: bool,
    /// Worker threads for the ranking and sensitivity passes (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// No progress messages.
    #[arg(long, short)]
    pub quiet: bool,
    /// Do not draw the plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Do not write report.html.
    #[arg(long)]
    pub no_report: bool,
    /// The verification of the run.
    #[command(flatten)]
    pub verify: VerifyArgs,
}

/// Arguments of `cabsweep compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A results folder.
    pub a: PathBuf,
    /// The other.
    pub b: PathBuf,
    /// Two floats are the same also where both are finite and within this of each
    /// other, relative to the larger (default 0: by their bits alone). Other
    /// columns are compared as they are; the exit codes are the same.
    #[arg(long, default_value_t = 0.0, value_name = "REL")]
    pub tolerance: f64,
}

/// Arguments of `cabsweep validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The study file.
    pub study: PathBuf,
    /// Treat a warning (a value that is valid but almost certainly not meant, or one
    /// that --allow-implausible accepts) as an error: exit 2.
    #[arg(long)]
    pub strict: bool,
    /// How the study file is read.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Ranking order.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum OrderArg {
    /// Smallest first.
    Asc,
    /// Largest first.
    Desc,
}

/// Arguments of `cabsweep rank`.
#[derive(Debug, Args)]
pub struct RankArgs {
    /// A results folder written by `cabsweep run`.
    pub results: PathBuf,
    /// Metric to rank by, without the drum tag (default: the study's `[rank] by`),
    /// e.g. seat_combined_peak, cab_pitch_aw, seat_peak_acc.
    #[arg(long)]
    pub by: Option<String>,
    /// Drum point tag (e.g. 28hz); default: every drum point.
    #[arg(long)]
    pub drum: Option<String>,
    /// How many to list (default: the study's `[rank] top`); every one is printed.
    #[arg(long, conflicts_with = "all")]
    pub top: Option<usize>,
    /// List every configuration (of those within the bounds in force).
    #[arg(long)]
    pub all: bool,
    /// How to print: an aligned table (default), or csv or json for scripts (one
    /// ranking: name `--drum` for a metric that depends on the drum point; every number
    /// to the digits that read back to the same value).
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Order (default: the study's `[rank] order`).
    #[arg(long, value_enum)]
    pub order: Option<OrderArg>,
    /// List the Pareto front instead: the configurations that no other beats on every
    /// one of these metrics at once (all minimised), e.g.
    /// `--pareto seat_combined_peak,cab_pitch_combined_peak --drum 28hz`. A metric
    /// that depends on the drum point is taken at `--drum` (default: each in turn).
    #[arg(long, value_delimiter = ',', num_args = 1.., conflicts_with_all = ["by", "order"])]
    pub pareto: Option<Vec<String>>,
    /// Rank under this bound too, beside the study's `[constraints]`: `column<=value`
    /// or `column>=value` on any numeric column, e.g. --constraint 'sag_c1<=0.04'
    /// (repeat for several; with --replace-constraints, in place of the study's).
    /// Nothing is recomputed.
    #[arg(long = "constraint", value_name = "BOUND")]
    pub constraints: Vec<String>,
    /// Take the --constraint bounds alone, without the study's `[constraints]`.
    #[arg(long)]
    pub replace_constraints: bool,
    /// Rank every evaluated configuration, ignoring every bound.
    #[arg(long, conflicts_with_all = ["constraints", "replace_constraints"])]
    pub unconstrained: bool,
    /// How the --constraint bounds are read: a bound outside what any roller has
    /// (--constraint 'sag_c1<=5', cm meant) is refused as in a study file, unless
    /// --allow-implausible.
    #[command(flatten)]
    pub read: ReadArgs,
    /// List the optima of `[optimize]` instead (optimum.parquet): each search's best
    /// and each front point's, with the variables, the objective, whether it is
    /// feasible and which bounds it binds.
    #[arg(long, conflicts_with_all = ["by", "order", "pareto", "constraints", "unconstrained"])]
    pub optimum: bool,
}

/// How `cabsweep rank` prints its tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// An aligned text table, every row asked for.
    Table,
    /// Comma-separated values with a header row.
    Csv,
    /// A JSON array of objects, one per row.
    Json,
    /// The first row (the best configuration, or with `--optimum` the optimum) as a
    /// `[model.params]` block for a study on the reference roller: every parameter
    /// that differs from it, to the digits that read back to the same value.
    Toml,
}

/// Arguments of `cabsweep plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A results folder written by `cabsweep run`.
    pub results: PathBuf,
    /// The two axes of the heat map (default: the two over which the ranking metric
    /// varies most), e.g. `--axes alpha,mount_scale`.
    #[arg(long, value_delimiter = ',')]
    pub axes: Option<Vec<String>>,
}

/// Arguments of `cabsweep report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A complete results folder (written by `cabsweep run` or `merge`).
    pub results: PathBuf,
}

/// Arguments of `cabsweep bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The study whose grid is evaluated (nothing is written); default: the shipped
    /// design-grid study (alpha x mount stiffness x cab mass, 9261 configurations),
    /// built into the binary.
    pub study: Option<PathBuf>,
    /// Evaluate only the first N configurations of the grid.
    #[arg(long)]
    pub limit: Option<u64>,
    /// Times the sweep is repeated on each thread count; the median is reported.
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// Time only the study as written, not also with rubber element laws, a
    /// driver's day, and both (which cost up to 8x as much).
    #[arg(long)]
    pub plain: bool,
    /// How the study file is read.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Arguments of `cabsweep inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Values of alpha, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.5,1.0,1.5")]
    pub alpha: Vec<f64>,
    /// A measured record (CSV: `t`, then channels `seat_z`, `seat_x`, `cab_pitch`,
    /// SI units) to read as a meter would: each channel's weighted rms and VDV
    /// (ISO 2631-1, docs/model.md section 15.1) and its Welch spectrum, without a
    /// study.
    #[arg(long, value_name = "FILE")]
    pub record: Option<std::path::PathBuf>,
    /// The Welch resolution of `--record`'s spectrum, Hz.
    #[arg(long, default_value_t = 0.05, requires = "record")]
    pub resolution: f64,
    /// Print `--record`'s whole Welch spectrum (f, then a PSD column per channel)
    /// instead of its 1/3-octave summary.
    #[arg(long, requires = "record")]
    pub spectrum: bool,
}
