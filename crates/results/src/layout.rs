//! Every file name of a results folder, and the phases whose evaluations it holds.
//!
//! ```text
//! results/<study>/
//!   manifest.json                 what the folder holds (Manifest)
//!   configs/part-*.parquet        the grid or samples: one row per configuration
//!   ranks.parquet                 every configuration's rank in each ranking
//!   sensitivity-evaluations/part-*.parquet   the [sensitivity] design's evaluations
//!   sensitivity.parquet           the indices or elasticities computed from them
//!   curves.parquet                response curves of the baseline and the best
//!   summary.json                  counts, best configurations, fronts, sensitivity
//!   plots/                        SVG and PNG figures
//!   .lock                         held by the one process writing the folder
//! ```

use serde::{Deserialize, Serialize};

/// The manifest.
pub const MANIFEST: &str = "manifest.json";
/// The ranks: `config_id` and one rank column per ranking, in config_id order,
/// written when the sweep is complete (the parts are not rewritten to hold them).
pub const RANKS: &str = "ranks.parquet";
/// The response curves of the baseline and the best configurations.
pub const CURVES: &str = "curves.parquet";
/// The summary.
pub const SUMMARY: &str = "summary.json";
/// The table of sensitivity indices or elasticities.
pub const SENSITIVITY: &str = "sensitivity.parquet";
/// The plots folder.
pub const PLOTS: &str = "plots";
/// The report: one self-contained HTML page of the folder.
pub const REPORT: &str = "report.html";
/// The lock file of the process writing the folder.
pub const LOCK: &str = ".lock";

/// A set of evaluations that a study asks for, each numbered `0..n` by its design and
/// stored as Parquet parts in a folder of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The grid points or samples of the study's axes.
    Configs,
    /// The evaluations of the `[sensitivity]` design (Saltelli rows, +-step points).
    Sensitivity,
}

impl Phase {
    /// Both phases, in the order they run.
    pub const ALL: [Phase; 2] = [Phase::Configs, Phase::Sensitivity];

    /// The folder of its parts.
    pub fn dir(self) -> &'static str {
        match self {
            Phase::Configs => "configs",
            Phase::Sensitivity => "sensitivity-evaluations",
        }
    }

    /// The name of the column that numbers its rows.
    pub fn id_column(self) -> &'static str {
        match self {
            Phase::Configs => "config_id",
            Phase::Sensitivity => "eval_id",
        }
    }

    /// What one of its evaluations is called in messages.
    pub fn noun(self) -> &'static str {
        match self {
            Phase::Configs => "configurations",
            Phase::Sensitivity => "sensitivity evaluations",
        }
    }
}

/// Everything a results folder may hold besides the lock: what `--force` replaces.
pub fn entries() -> [&'static str; 9] {
    [
        MANIFEST,
        Phase::Configs.dir(),
        RANKS,
        Phase::Sensitivity.dir(),
        CURVES,
        SUMMARY,
        SENSITIVITY,
        PLOTS,
        REPORT,
    ]
}

/// The results folder of `study` unless `--out` says otherwise: its `[output] dir`,
/// else `results/<name>`.
pub fn default_dir(study: &study_spec::Study) -> std::path::PathBuf {
    study
        .output_dir
        .as_ref()
        .map_or_else(|| std::path::Path::new("results").join(&study.name), Into::into)
}

/// The file name of the part whose first row is evaluation `first_id`: unique across
/// the shards of a design, and in id order when sorted by name.
pub fn part_file(first_id: u64) -> String {
    format!("part-{first_id:012}.parquet")
}
