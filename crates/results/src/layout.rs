//! Every file name of a results folder, and the phases whose evaluations it holds.
//!
//! ```text
//! results/<study>/
//!   manifest.json                 what the folder holds (Manifest)
//!   configs/part-*.parquet        the grid or samples: one row per configuration
//!   ranks.parquet                 every configuration's rank in each ranking
//!   sensitivity-evaluations/part-*.parquet   the [sensitivity] design's evaluations
//!   sensitivity.parquet           the indices or elasticities computed from them
//!   optimize-evaluations/part-*.parquet      every evaluation of [optimize]'s searches
//!   optimum.parquet               the optimum of each search, and of each front point
//!   cases/part-*.parquet          with [robust] keep_cases: every case of every configuration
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
/// The optima of `[optimize]`.
pub const OPTIMUM: &str = "optimum.parquet";
/// Measured against predicted weighted rms, per record or spectrum channel.
pub const MEASUREMENTS: &str = "measurements.parquet";
/// Every compared point of every measurement, measured beside the model's.
pub const FIT: &str = "fit.parquet";
/// The calibrated parameters' estimates and intervals.
pub const CALIBRATION: &str = "calibration.parquet";
/// The estimates as a `[model.params]` block, for the next study.
pub const FITTED: &str = "fitted.toml";
/// The plots folder.
pub const PLOTS: &str = "plots";
/// The report: one self-contained HTML page of the folder.
pub const REPORT: &str = "report.html";
/// The lock file of the process writing the folder.
pub const LOCK: &str = ".lock";

/// The tables written from the parts, whose digests the manifest records.
pub const TABLES: [&str; 7] = [RANKS, CURVES, SENSITIVITY, OPTIMUM, MEASUREMENTS, FIT, CALIBRATION];

/// Every file written from the parts whose digest the manifest records
/// (`Manifest::tables`) and through which it is read: the [`TABLES`] and the
/// summary. (The report and the plots are drawn from these.)
pub const DIGESTED: [&str; 9] =
    [RANKS, CURVES, SENSITIVITY, OPTIMUM, MEASUREMENTS, FIT, CALIBRATION, FITTED, SUMMARY];

/// A set of evaluations that a study asks for, each numbered `0..n` by its design and
/// stored as Parquet parts in a folder of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The grid points or samples of the study's axes.
    Configs,
    /// The evaluations of the `[sensitivity]` design (Saltelli rows, +-step points).
    Sensitivity,
    /// The evaluations of `[optimize]`'s local searches: one part per search, its
    /// ids `search * stride + iteration` (a search ends when it ends, so they do not
    /// tile their slice; each is listed as its search ends, and a finish run again
    /// replays the listed ones).
    Optimize,
    /// The `[robust]` cases of the configurations (`keep_cases`): case `k` of
    /// configuration `c` is id `c * K + k` (`K` cases each), written beside the
    /// configurations part that holds `c`, one part for one.
    Cases,
}

impl Phase {
    /// The phases the driver evaluates, in the order they run: their parts tile their
    /// slices.
    pub const ALL: [Phase; 2] = [Phase::Configs, Phase::Sensitivity];

    /// Every phase whose parts a folder holds.
    pub const EVERY: [Phase; 4] =
        [Phase::Configs, Phase::Sensitivity, Phase::Optimize, Phase::Cases];

    /// The folder of its parts.
    pub fn dir(self) -> &'static str {
        match self {
            Phase::Configs => "configs",
            Phase::Sensitivity => "sensitivity-evaluations",
            Phase::Optimize => "optimize-evaluations",
            Phase::Cases => "cases",
        }
    }

    /// The name of the column that numbers its rows.
    pub fn id_column(self) -> &'static str {
        match self {
            Phase::Configs => "config_id",
            Phase::Sensitivity | Phase::Optimize => "eval_id",
            Phase::Cases => "case_id",
        }
    }

    /// What one of its evaluations is called in messages.
    pub fn noun(self) -> &'static str {
        match self {
            Phase::Configs => "configurations",
            Phase::Sensitivity => "sensitivity evaluations",
            Phase::Optimize => "optimisation evaluations",
            Phase::Cases => "robust cases",
        }
    }
}

/// Everything a results folder may hold besides the lock: what `--force` replaces.
pub fn entries() -> [&'static str; 16] {
    [
        MANIFEST,
        MEASUREMENTS,
        FIT,
        CALIBRATION,
        FITTED,
        Phase::Configs.dir(),
        RANKS,
        Phase::Sensitivity.dir(),
        CURVES,
        SUMMARY,
        SENSITIVITY,
        Phase::Optimize.dir(),
        OPTIMUM,
        Phase::Cases.dir(),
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

/// Whether `name` is a part's file name ([`part_file`] of some id).
pub fn is_part_file(name: &str) -> bool {
    name.strip_prefix("part-")
        .and_then(|r| r.strip_suffix(".parquet"))
        .and_then(|id| id.parse::<u64>().ok())
        .is_some_and(|id| part_file(id) == name)
}

/// The temporary name under which this process writes `name`: hidden, with the pid,
/// `.partial`; a figure's name keeps its extension after that (the image encoder
/// goes by it): `.summary.json.4242.partial`, `.seat-response.4242.partial.png`.
pub fn partial_name(name: &str) -> String {
    let pid = std::process::id();
    match name.rsplit_once('.') {
        Some((stem, ext @ ("svg" | "png"))) => format!(".{stem}.{pid}.partial.{ext}"),
        _ => format!(".{name}.{pid}.partial"),
    }
}

/// Whether `name`, a file in folder `sub` of a results folder (`""` for the folder
/// itself, [`Phase::dir`], [`PLOTS`]), is one that cabsweep writes there: its own
/// files, parts, figures, and the temporary names of those ([`partial_name`]).
pub fn is_ours(sub: &str, name: &str) -> bool {
    let own = |n: &str| match sub {
        "" => [
            MANIFEST,
            RANKS,
            CURVES,
            SUMMARY,
            SENSITIVITY,
            OPTIMUM,
            MEASUREMENTS,
            FIT,
            CALIBRATION,
            FITTED,
            REPORT,
            LOCK,
        ]
        .contains(&n),
        PLOTS => n.rsplit_once('.').is_some_and(|(stem, ext)| {
            matches!(ext, "svg" | "png") && crate::figures::Figure::of_stem(stem).is_some()
        }),
        _ if Phase::EVERY.iter().any(|p| p.dir() == sub) => is_part_file(n),
        _ => false,
    };
    own(name) || partial_of(name).is_some_and(|n| own(&n))
}

/// The name that `name` is the temporary of ([`partial_name`]), if it is one.
fn partial_of(name: &str) -> Option<String> {
    let rest = name.strip_prefix('.')?;
    let (inner, ext) = match rest.rsplit_once(".partial") {
        Some((inner, "")) => (inner, None),
        Some((inner, ext @ (".svg" | ".png"))) => (inner, Some(ext)),
        _ => return None,
    };
    let (stem, pid) = inner.rsplit_once('.')?;
    pid.parse::<u32>().ok()?;
    Some(match ext {
        Some(ext) => format!("{stem}{ext}"),
        None => stem.to_owned(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_are_known_as_ours_and_a_users_files_are_not() {
        for (sub, name) in [
            ("", SUMMARY),
            ("", REPORT),
            ("configs", "part-000000008192.parquet"),
            ("plots", "heatmap-a8.svg"),
            ("plots", "seat-response.png"),
        ] {
            assert!(is_ours(sub, name), "{sub}/{name}");
            assert!(is_ours(sub, &partial_name(name)), "{sub}/{}", partial_name(name));
        }
        for (sub, name) in [
            ("", "notes.partial"),
            ("", ".notes.txt.12.partial"),
            ("", "notes.txt"),
            ("configs", "settings.yaml"),
            ("configs", "part-1.parquet"),
            ("plots", "mine.svg"),
            ("plots", ".mine.12.partial.svg"),
            ("elsewhere", SUMMARY),
        ] {
            assert!(!is_ours(sub, name), "{sub}/{name}");
        }
    }
}
