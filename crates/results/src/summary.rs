//! `summary.json`: what a finished results folder found, as one type.
//!
//! [`Summary`] is written by the end of a run or a merge (`runner::finish`) and read
//! by everything that reports on a folder (the printed summary, `report.html`, the
//! plots). Each section is a type of its own; a field renamed here is renamed for
//! every reader, or fails to compile. Reading a summary of another [`FORMAT`] is
//! refused with what to do.
//!
//! Numbers that may be absent are `Option`s (`null` in the file), never NaN: JSON
//! has no NaN, and a summary must read back as the value it was written from.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use solver_core::exposure::Verdict;

use crate::error::{Error, Result};
use crate::layout::SUMMARY;
use crate::schema::{MODE_COLUMNS, OK, Record, Schema};

/// Format of `summary.json` (what changed from one to the next: CHANGELOG.md).
pub const FORMAT: u32 = 3;

/// The summary of a finished results folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// [`FORMAT`].
    pub format: u32,
    /// The study's name.
    pub study: String,
    /// The study's description.
    pub description: Option<String>,
    /// `Study::hash` of the resolved study.
    pub study_hash: String,
    /// The cabsweep version that wrote the summary.
    pub cabsweep_version: String,
    /// How many configurations were evaluated and how many failed.
    pub counts: Counts,
    /// The first failed configurations (all are counted in `counts`).
    pub failures: Vec<Failure>,
    /// What the computing took.
    pub compute: Compute,
    /// The study's axes.
    pub axes: Vec<Axis>,
    /// The study's `[sampling]`, if it samples instead of a grid.
    pub sampling: Option<Sampling>,
    /// The harmonic road.
    pub excitation: Excitation,
    /// The day's operations and the Directive's values, if the study has operations.
    pub exposure: Option<Exposure>,
    /// The study's bounds and what they removed.
    pub constraints: Constraints,
    /// The study's `[rank]`.
    pub rank: Rank,
    /// One per ranking: its best configurations.
    pub rankings: Vec<Ranking>,
    /// The study's baseline roller, evaluated as a configuration (`config_id` null).
    pub baseline: Configuration,
    /// The configurations whose curves `curves.parquet` holds, in its order: the
    /// baseline first, then the best of each ranking (`[output] curves_top`).
    pub curves: Vec<Configuration>,
    /// The fast route checked against the reference route.
    pub verification: Verification,
    /// How often the fast route fell back to a safer computation.
    pub fallbacks: Fallbacks,
    /// The Pareto fronts of `[rank] pareto` (none without it).
    pub pareto: Vec<Front>,
    /// The sensitivity analysis, if the study has one (and the folder is no shard).
    pub sensitivity: Option<SensitivitySummary>,
    /// The optimisation, if the study has `[optimize]` (and the folder is no shard).
    #[serde(default)]
    pub optimize: Option<OptimizeSummary>,
    /// `[robust]`: the cases each configuration was evaluated in, if the study has it.
    #[serde(default)]
    pub robust: Option<RobustSummary>,
    /// The model against the study's measurements, if it has any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurements: Option<crate::measured::MeasurementsSummary>,
    /// `[calibrate]`'s fit, if the study has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<crate::measured::CalibrationSummary>,
}

impl Summary {
    /// Reads the summary of results folder `dir`, checked against the digest its
    /// manifest records (a summary whose bytes changed since it was written is
    /// refused: [`Error::DamagedFile`]).
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(SUMMARY);
        let m = crate::manifest::Manifest::read(dir)?;
        let bytes = crate::store::read_file(dir, &m, SUMMARY)?;
        let value: serde_json::Value =
            serde_json::from_slice(&bytes).map_err(|e| Error::json(&path, e))?;
        let format = value.get("format").and_then(serde_json::Value::as_u64);
        if format != Some(u64::from(FORMAT)) {
            return Err(Error::Format {
                path,
                found: format.map_or_else(|| "1".to_owned(), |f| f.to_string()),
                expected: FORMAT,
                fix: format!(
                    "write it again with `cabsweep run STUDY --resume --out {}`",
                    dir.display()
                ),
            });
        }
        serde_json::from_value(value).map_err(|e| Error::json(&path, e))
    }

    /// The ranking whose rank column is `rank_column`.
    pub fn ranking(&self, rank_column: &str) -> Option<&Ranking> {
        self.rankings.iter().find(|r| r.rank_column == rank_column)
    }

    /// The listed configuration `id` (a ranking's best or a curve's), if any.
    pub fn configuration(&self, id: u64) -> Option<&Configuration> {
        let best = self.rankings.iter().flat_map(|r| &r.best);
        self.curves.iter().chain(best).find(|c| c.config_id == Some(id))
    }
}

/// How many configurations there are.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Counts {
    /// In the folder's slice.
    pub configurations: u64,
    /// Evaluated.
    pub ok: u64,
    /// That could not be evaluated (their reason is in the `status` column).
    pub failed: u64,
}

/// A failed configuration.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// The configuration.
    pub config_id: u64,
    /// Why it failed.
    pub status: String,
}

/// What the computing took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compute {
    /// Wall time of the sessions that evaluated, s (of a merge: the longest shard's).
    pub wall_time_s: f64,
    /// Worker threads (of a merge: the shards' sum).
    pub threads: usize,
    /// The host of the last session.
    pub host: String,
    /// Of a merge: each shard's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shards: Vec<ShardCompute>,
    /// Of a merge: its own wall time, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merge_wall_time_s: Option<f64>,
}

/// What one shard's computing took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardCompute {
    /// `I/N`.
    pub shard: String,
    /// Its results folder.
    pub folder: String,
    /// Its wall time, s.
    pub wall_time_s: f64,
    /// Its worker threads.
    pub threads: usize,
    /// Its host.
    pub host: String,
}

/// An axis of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Its name (a column of the configurations).
    pub name: String,
    /// Its values (of a sampled study: the range's ends).
    pub values: Vec<f64>,
    /// What it does to the parameters, in words.
    pub effect: String,
}

/// The study's `[sampling]`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    /// `lhs` or `sobol`.
    pub method: study_spec::SamplingMethod,
    /// Samples.
    pub samples: u64,
    /// Seed.
    pub seed: u64,
}

/// The harmonic road of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Excitation {
    /// Amplitude, m.
    pub road_amplitude_m: f64,
    /// The band searched for resonant peaks, Hz.
    pub road_band_hz: [f64; 2],
}

/// A drum operating point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrumPoint {
    /// Its tag in column names (`28hz`).
    pub tag: String,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Displacement amplitude, m.
    pub amplitude_m: f64,
}

/// The day's operations and the Directive's values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Exposure {
    /// The operations of the day.
    pub operations: Vec<Operation>,
    /// Directive 2002/44/EC's daily exposure action value, m/s^2.
    pub action_value_m_s2: f64,
    /// Its daily exposure limit value, m/s^2.
    pub limit_value_m_s2: f64,
    /// Its VDV action value, m/s^1.75.
    pub vdv_action_value_m_s1_75: f64,
    /// Its VDV limit value, m/s^1.75.
    pub vdv_limit_value_m_s1_75: f64,
    /// What `a8_verdict` says.
    pub verdicts: String,
}

/// One operation of the day.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operation {
    /// Its name (in its columns: `op_{name}_...`).
    pub name: String,
    /// Travel speed, km/h.
    pub speed_kmh: f64,
    /// The road's `G_d(n0)`, m^3.
    pub gd0_m3: f64,
    /// The road's waviness.
    pub waviness: f64,
    /// `forward` or `reverse`.
    pub direction: String,
    /// The drum's frequency while it runs, Hz (`None`: off).
    pub drum_hz: Option<f64>,
    /// Hours of the day.
    pub hours: f64,
}

/// The study's bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// The rule, in words.
    pub rule: String,
    /// Each bound and how many evaluated configurations it removed.
    pub bounds: Vec<BoundSummary>,
    /// Evaluated configurations that meet every bound.
    pub feasible: u64,
    /// Evaluated configurations that break one or more.
    pub infeasible: u64,
}

/// A bound and what it removed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundSummary {
    /// As the `violations` column names it (`sag_c1<=0.06`).
    pub name: String,
    /// The bounded column.
    pub column: String,
    /// The lower bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// The upper bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Evaluated configurations that break it (one that breaks two bounds counts for
    /// both).
    pub removed: u64,
}

/// The study's `[rank]`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rank {
    /// The metric ranked by.
    pub by: String,
    /// `asc` (lowest first) or `desc`.
    pub order: study_spec::Order,
    /// Configurations listed per ranking.
    pub top: usize,
    /// The metric's unit.
    pub unit: String,
}

/// One ranking and its best configurations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ranking {
    /// Its column in `ranks.parquet` (`rank_28hz`, `rank_a8`).
    pub rank_column: String,
    /// The metric column it ranks by.
    pub metric_column: String,
    /// The drum point, for a metric that depends on it.
    pub drum: Option<DrumPoint>,
    /// The best feasible configurations, in rank order (`[rank] top` at most).
    pub best: Vec<Configuration>,
    /// When no configuration is feasible: how close they come.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nearest_misses: Option<NearestMisses>,
}

/// How close a ranking's configurations come to meeting every bound, when none does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearestMisses {
    /// How the misses are ordered.
    pub rule: String,
    /// The nearest, nearest first.
    pub misses: Vec<Miss>,
    /// Per bound, the best value any evaluated configuration reaches.
    pub reach: Vec<Reach>,
}

impl NearestMisses {
    /// The misses as a table, one row each, nearest first: `config_id`, its axis
    /// values (`axes`, in that order), the ranking's `metric`, each other bounded
    /// column (by name), `breaks` (the bounds it breaks, comma-separated)
    /// and `violation_pct` (its relative violations summed, in percent): what `rank
    /// --format csv` or `json` prints.
    pub fn frame(
        &self,
        axes: &[String],
        metric: &str,
    ) -> crate::error::Result<polars::prelude::DataFrame> {
        use polars::prelude::{Column, DataFrame};
        let ids: Vec<u64> = self.misses.iter().map(|m| m.config_id).collect();
        let mut columns = vec![Column::new("config_id".into(), ids)];
        let values = |name: &str, get: &dyn Fn(&Miss) -> Option<f64>| {
            Column::new(name.into(), self.misses.iter().map(get).collect::<Vec<_>>())
        };
        for a in axes {
            columns.push(values(a, &|m| m.axes.get(a).copied()));
        }
        columns.push(values(metric, &|m| m.metric));
        let bounded: Vec<&String> =
            self.misses.first().map(|m| m.values.keys().collect()).unwrap_or_default();
        for c in bounded.into_iter().filter(|c| c.as_str() != metric) {
            columns.push(values(c, &|m| m.values.get(c).copied().flatten()));
        }
        let breaks: Vec<String> = self.misses.iter().map(|m| m.violated.join(", ")).collect();
        columns.push(Column::new("breaks".into(), breaks));
        columns.push(values("violation_pct", &|m| Some(m.violation * 100.0)));
        Ok(DataFrame::new(self.misses.len(), columns)?)
    }
}

/// One configuration that breaks a bound, and by how much.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Miss {
    /// Its id.
    pub config_id: u64,
    /// Its axis values.
    pub axes: BTreeMap<String, f64>,
    /// Its value of the ranking's metric.
    pub metric: Option<f64>,
    /// The bounds it breaks.
    pub violated: Vec<String>,
    /// Their relative violations summed.
    pub violation: f64,
    /// Each bounded column's value.
    pub values: BTreeMap<String, Option<f64>>,
}

/// The best value one bound's column reaches over the evaluated configurations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reach {
    /// The bound (`sag_c1<=0.05`).
    pub bound: String,
    /// Its column.
    pub column: String,
    /// Its limit.
    pub limit: f64,
    /// The best value (the smallest under a `max`, the largest over a `min`).
    pub best: Option<f64>,
    /// The configuration that has it.
    pub config_id: Option<u64>,
    /// That configuration's value of each bounded column: what reaching the best
    /// costs the other bounds.
    #[serde(default)]
    pub values: BTreeMap<String, Option<f64>>,
}

/// A configuration as the summary lists it: the baseline, a ranking's best, a
/// curve's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Configuration {
    /// Its id (`None`: the study's baseline, no point of the design).
    pub config_id: Option<u64>,
    /// Its rank in the ranking that lists it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rank: Option<u64>,
    /// `ok`, or why it could not be evaluated.
    pub status: String,
    /// Its axis values (none for the baseline).
    pub axes: BTreeMap<String, f64>,
    /// Every metric column (`None`: absent, or failed).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Its first modes.
    pub modes: Vec<ModeSummary>,
    /// Its daily exposure A(8), m/s^2, with operations.
    pub a8: Option<f64>,
    /// Where A(8) stands against Directive 2002/44/EC.
    #[serde(with = "verdict_name")]
    pub a8_verdict: Option<Verdict>,
    /// The verdict of the ranking (or optimisation) that lists it, on the quantity
    /// that ranking judges (`None`: the baseline and the curves' configurations,
    /// whose verdict is `a8_verdict`, or a study without an exposure).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Judgement>,
}

/// A verdict that names what it judges: the column a ranking ranks by where that is
/// an exposure (A(8), one of its axes, or a `[robust]` statistic of one), else the
/// configuration's own (nominal) A(8), named as such.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Judgement {
    /// The column judged (`a8`, `a8_q95`, `sc_heavy_a8`).
    pub column: String,
    /// Its value, m/s^2.
    pub value: f64,
    /// Where the value stands against Directive 2002/44/EC (`None` for a share of
    /// the cases, `a8_p_exceed`, which has no verdict of its own).
    #[serde(with = "verdict_name")]
    pub verdict: Option<Verdict>,
    /// The verdict in words, naming the quantity: `the 95th percentile of the cases'
    /// A(8), a8_q95 = 0.47 m/s², below the action value 0.5`.
    pub words: String,
    /// The verdict in a table cell: `passes`, `q95: passes`, `nominal: passes`.
    pub short: String,
}

impl Configuration {
    /// Record `r` of a configurations table of `schema` as the summary lists it: its
    /// id, status, axis values, every metric column, its modes, `rank` when given,
    /// and its A(8) with the verdict where the study has operations. `id` is `None` for the baseline (its
    /// axes are left out: it is no point of the grid).
    pub fn of(schema: &Schema, r: &Record, id: Option<u64>, rank: Option<u64>) -> Self {
        let axes = match id {
            Some(_) => schema.design.iter().cloned().zip(r.design_values.iter().copied()).collect(),
            None => Default::default(),
        };
        // JSON has no infinity: a value that is not finite is written as absent.
        let finite = |v: &Option<f64>| v.filter(|x| x.is_finite());
        let metrics = schema
            .metrics
            .iter()
            .map(|c| c.name.clone())
            .zip(r.values.iter().map(finite))
            .collect();
        let modes = r
            .modes
            .iter()
            .take(MODE_COLUMNS)
            .map(|m| ModeSummary {
                natural_hz: m.natural_hz,
                zeta: m.zeta,
                dominant: m.dominant.name().to_owned(),
            })
            .collect();
        let a8 = schema
            .metrics
            .iter()
            .position(|c| c.metric == study_spec::Metric::A8)
            .and_then(|j| finite(&r.values[j]));
        Self {
            config_id: id,
            rank,
            status: r.status.clone(),
            axes,
            metrics,
            modes,
            a8,
            a8_verdict: a8.map(solver_core::exposure::Verdict::of),
            verdict: None,
        }
    }

    /// Its value of numeric column `column`: a metric, an axis, or a mode's
    /// `mode{k}_hz` / `mode{k}_zeta`; `None` when it holds none.
    pub fn value(&self, column: &str) -> Option<f64> {
        if let Some(v) = self.metrics.get(column) {
            return *v;
        }
        if let Some(v) = self.axes.get(column) {
            return Some(*v);
        }
        let rest = column.strip_prefix("mode")?;
        let (k, what) = rest.split_once('_')?;
        let mode = self.modes.get(k.parse::<usize>().ok()?.checked_sub(1)?)?;
        match what {
            "hz" => Some(mode.natural_hz),
            "zeta" => Some(mode.zeta),
            _ => None,
        }
    }

    /// Whether it was evaluated.
    pub fn is_ok(&self) -> bool {
        self.status == OK
    }
}

/// A mode as the summary lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeSummary {
    /// Natural frequency, Hz (`mode{k}_hz`).
    pub natural_hz: f64,
    /// Damping ratio (`mode{k}_zeta`).
    pub zeta: f64,
    /// The coordinate with the largest share of its kinetic energy (`mode{k}_dof`).
    pub dominant: String,
}

/// The verification at run time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Verification {
    /// The relative deviation above which the reference route's numbers are used.
    pub tolerance: f64,
    /// What is checked and how, in words.
    pub rule: String,
    /// The fraction of ids sampled beyond one per block (`--verify`).
    pub fraction: f64,
    /// Configurations checked.
    pub checked: u64,
    /// Of those, sampled.
    pub sampled: u64,
    /// The `[robust]` cases of the configurations reported evaluated by both routes
    /// (each configuration's all, or a keyed sample of them: see `rule`).
    #[serde(default)]
    pub robust_cases: u64,
    /// Per quantity (metric column, `mode{k}_hz`, `mode{k}_zeta`), the largest
    /// relative deviation found.
    pub max_relative_deviation: BTreeMap<String, Deviation>,
    /// The largest deviation of all (`None`: nothing checked).
    pub worst: Option<Worst>,
    /// Configurations whose numbers were replaced by the reference route's.
    pub replaced: u64,
    /// The first of them.
    pub replaced_ids: Vec<u64>,
}

/// The largest deviation the verification found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Worst {
    /// Where.
    pub config_id: u64,
    /// In which quantity.
    pub quantity: String,
    /// How large.
    pub relative_deviation: Deviation,
    /// What double precision resolves of that quantity on that configuration,
    /// relative (see the verification's rule): a deviation below it is rounding of
    /// both routes (0: not recorded, a summary of an earlier build).
    #[serde(default)]
    pub resolution: f64,
    /// Whether it deviates (it holds the reference route's numbers).
    #[serde(default)]
    pub replaced: bool,
}

/// A relative deviation `|fast - reference| / |reference|`: a number, or infinite
/// (one route gave no value where the other did), written `"inf"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deviation(pub f64);

impl Serialize for Deviation {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        if self.0.is_finite() { s.serialize_f64(self.0) } else { s.serialize_str("inf") }
    }
}

impl<'de> Deserialize<'de> for Deviation {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(x) => Ok(Deviation(x)),
            Raw::Text(t) if t == "inf" => Ok(Deviation(f64::INFINITY)),
            Raw::Text(t) => Err(serde::de::Error::custom(format!(
                "a relative deviation is a number or \"inf\", not {t:?}"
            ))),
        }
    }
}

/// How often the fast route fell back to a safer computation, per phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fallbacks {
    /// What each count is, in words.
    pub definition: String,
    /// Over the configurations.
    pub configs: FallbackCounts,
    /// Over the sensitivity evaluations, if the study has them.
    pub sensitivity: Option<FallbackCounts>,
}

/// The fallbacks of a phase's evaluations (`solver_core::Fallbacks`, summed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FallbackCounts {
    /// Frequencies whose `L D L^T` failed its pivot test, solved by the pivoted LU.
    pub pivoted_lanes: u64,
    /// Spectra computed by Francis QR.
    pub qr_spectra: u64,
    /// Spectra handed on from QR to faer.
    pub faer_spectra: u64,
    /// Peak refinements stopped at the iteration limit.
    pub unconverged_refinements: u64,
    /// Days whose integrals stopped at the panel limit.
    pub unconverged_integrals: u64,
    /// Days with a closed form that the quadrature took instead: their sums would have
    /// lost more than 1e-9 (absent from summaries written before it was counted).
    #[serde(default)]
    pub quadrature_days: u64,
}

impl From<solver_core::Fallbacks> for FallbackCounts {
    fn from(f: solver_core::Fallbacks) -> Self {
        let solver_core::Fallbacks {
            pivoted_lanes,
            qr_spectra,
            faer_spectra,
            unconverged_refinements,
            unconverged_integrals,
            quadrature_days,
        } = f;
        Self {
            pivoted_lanes,
            qr_spectra,
            faer_spectra,
            unconverged_refinements,
            unconverged_integrals,
            quadrature_days,
        }
    }
}

impl FallbackCounts {
    /// The counts by name, as the manifest's parts record them ([`Self::named`]): a
    /// name this build does not know is refused.
    pub fn from_named(named: &BTreeMap<String, u64>) -> std::result::Result<Self, String> {
        let mut f = Self::default();
        for (k, &v) in named {
            let slot = match k.as_str() {
                "pivoted_lanes" => &mut f.pivoted_lanes,
                "qr_spectra" => &mut f.qr_spectra,
                "faer_spectra" => &mut f.faer_spectra,
                "unconverged_refinements" => &mut f.unconverged_refinements,
                "unconverged_integrals" => &mut f.unconverged_integrals,
                "quadrature_days" => &mut f.quadrature_days,
                other => return Err(format!("unknown fallback count `{other}`")),
            };
            *slot = v;
        }
        Ok(f)
    }

    /// `(name, count)`, the names as the results write them (the fields' names).
    pub fn named(&self) -> [(&'static str, u64); 6] {
        [
            ("pivoted_lanes", self.pivoted_lanes),
            ("qr_spectra", self.qr_spectra),
            ("faer_spectra", self.faer_spectra),
            ("unconverged_refinements", self.unconverged_refinements),
            ("unconverged_integrals", self.unconverged_integrals),
            ("quadrature_days", self.quadrature_days),
        ]
    }
}

/// `[robust]`: the cases each configuration was evaluated in and how the statistics
/// were taken over them (their values are result columns of every configuration).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSummary {
    /// The metric columns summarised.
    pub metrics: Vec<String>,
    /// The quantiles reported (`{metric}_q{100 q}`).
    pub quantiles: Vec<f64>,
    /// Per metric of `exceed`, the value whose exceedance share `{metric}_p_exceed` is.
    pub exceed: BTreeMap<String, f64>,
    /// The scenarios, in the order of the cases' `scenario` index.
    pub scenarios: Vec<ScenarioSummary>,
    /// The production tolerances drawn in each scenario.
    pub tolerances: Vec<ToleranceSummary>,
    /// The calibrated parameters drawn from the fit's distribution in each
    /// scenario (`from = "calibration"`), after the tolerances.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub from_calibration: Vec<String>,
    /// Tolerance draws per scenario.
    pub samples: u64,
    /// The draws' seed.
    pub seed: u64,
    /// How the draws are made.
    pub sampler: String,
    /// What the statistics are taken over.
    pub rule: String,
    /// Evaluations of each configuration besides its own (its cases).
    pub cases_per_configuration: u64,
    /// Of those, the cases the statistics are taken over.
    pub statistics_over: u64,
    /// Cases evaluated in all (those of the configurations that were evaluated).
    pub cases: u64,
    /// Cases of the statistics that could not be evaluated (each configuration's
    /// statistics are over its `robust_cases`).
    pub failed_cases: u64,
    /// Whether every case is a row of `cases/`.
    pub kept: bool,
    /// The robust result columns.
    pub columns: Vec<String>,
}

/// One `[[robust.scenario]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSummary {
    /// Its name.
    pub name: String,
    /// Parameters set to a value.
    pub set: BTreeMap<String, f64>,
    /// Parameters multiplied by a factor.
    pub factor: BTreeMap<String, f64>,
}

/// One `[[robust.tolerance]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToleranceSummary {
    /// Its parameters, multiplied by one draw `1 + u`.
    pub params: Vec<String>,
    /// The half-width (uniform) or standard deviation (normal) of `u`.
    pub relative: f64,
    /// `uniform` or `normal`.
    pub distribution: study_spec::robust::Distribution,
}

/// `[optimize]`: the best design between the grid points under the study's bounds,
/// what relaxing each binding bound buys, and the trade-off along a bound.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSummary {
    /// What was searched and how, in words.
    pub definition: String,
    /// The objective's column.
    pub objective: String,
    /// `asc` (minimised) or `desc`.
    pub order: study_spec::Order,
    /// The variables, each continuous over its range (`values`: its ends).
    pub variables: Vec<Axis>,
    /// Local searches run (of the problem, its relaxations and the front).
    pub searches: u64,
    /// Evaluations in all (`optimize-evaluations/`).
    pub evaluations: u64,
    /// Searches that stopped at `max_evaluations` (or that COBYLA gave up) before
    /// their tolerance.
    pub unconverged: u64,
    /// Wall time of the searches, s.
    pub wall_time_s: f64,
    /// The best optimum of the problem's searches (`None`: nothing evaluated).
    pub best: Option<Optimum>,
    /// The best feasible configuration of the design by the objective, to set the
    /// optimum against (`None`: none is feasible).
    pub grid_best: Option<Configuration>,
    /// Per bound the best optimum binds (within 1e-4 of its limit): what relaxing it
    /// by 10 % buys, re-optimised.
    pub relaxations: Vec<Relaxation>,
    /// The trade-off along `[optimize.front]`'s bound.
    pub front: Option<TradeOff>,
}

/// One optimum: the best point of a search (or of the searches of a front point).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optimum {
    /// The search it is of (the `start` column of its evaluations).
    pub search: u64,
    /// Its evaluation (`eval_id`).
    pub eval_id: u64,
    /// The variables' values.
    pub variables: BTreeMap<String, f64>,
    /// Its evaluation, as a configuration is listed (`config_id` null).
    pub configuration: Configuration,
    /// Whether it meets every bound by the reference route too (the run-time
    /// verification: only such an optimum is feasible).
    pub feasible: bool,
    /// Whether its search met the tolerance.
    pub converged: bool,
    /// Its search's evaluations.
    pub evaluations: u64,
    /// The bounds it binds: within 1e-4 of their limits (relative).
    pub binding: Vec<String>,
    /// The bounds it breaks, each with its column's value there (by the route whose
    /// numbers it holds): why an infeasible optimum is infeasible.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub broken: Vec<Broken>,
    /// The reference route's largest relative deviation from it.
    pub deviation: Deviation,
    /// Whether it holds the reference route's numbers (off by more than the
    /// verification's tolerance).
    pub replaced: bool,
}

/// A bound a configuration breaks, and its column's value there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Broken {
    /// The bound (`sag_c1<=0.03`).
    pub bound: String,
    /// Its column.
    pub column: String,
    /// The column's value, in its unit.
    pub value: f64,
}

/// What relaxing one binding bound buys.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relaxation {
    /// The bound, as the `violations` column names it.
    pub bound: String,
    /// Its column.
    pub column: String,
    /// Its limit.
    pub limit: f64,
    /// The limit relaxed by 10 % of itself.
    pub relaxed: f64,
    /// The objective re-optimised under the relaxed bound (`None`: nothing feasible).
    pub objective: Option<f64>,
    /// Its change from the optimum's.
    pub change: Option<f64>,
}

/// The optimum as one bound (one value on several columns) takes each value of
/// `[optimize.front]`, by epsilon-constraint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TradeOff {
    /// The bounded columns.
    pub columns: Vec<String>,
    /// `max` or `min`: which side the values bound.
    pub side: study_spec::Side,
    /// One per value, increasing.
    pub points: Vec<FrontPoint>,
    /// Whether the objective improves (or holds, within the tolerance) as the bound
    /// relaxes.
    pub monotone: bool,
    /// For an exposure: where the front reaches the action value.
    pub target: Option<Target>,
}

/// One point of a trade-off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontPoint {
    /// The bound's value.
    pub value: f64,
    /// The best optimum under it (`None`: nothing evaluated). The front's searches
    /// hold every bound of the study but those on the objective's own column (a bound
    /// on what the front traces would cut the front, not shape it), so `feasible` is
    /// under the front's bound and the study's other bounds.
    pub optimum: Option<Optimum>,
    /// The objective of the design's best configuration under the same bounds
    /// (`None`: none is feasible).
    pub grid_best: Option<f64>,
    /// The study's bounds on the objective's column that the optimum breaks (empty:
    /// it meets every bound of the study at this value of the front).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub breaks_objective_bounds: Vec<String>,
}

/// Where a trade-off reaches a value of its objective.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// The objective's value (the action value 0.5 of an exposure).
    pub objective: f64,
    /// What it is, in words.
    pub what: String,
    /// The bound's value at which the front reaches it: linear between the two
    /// front points around it, or the tightest value where that already does;
    /// `None`: no crossing is known (see `reached_by`).
    pub reached_at: Option<f64>,
    /// Where the front reaches it but the tighter point beside has no feasible
    /// design to interpolate from: the first value that reaches it (the crossing
    /// lies between the value before and this one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reached_by: Option<f64>,
}

/// A Pareto front of `[rank] pareto`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Front {
    /// The drum point, when an objective depends on it.
    pub drum: Option<DrumPoint>,
    /// The objectives' columns, all minimised.
    pub objectives: Vec<String>,
    /// The members, by the first objective.
    pub front: Vec<FrontMember>,
}

/// A member of a Pareto front.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontMember {
    /// The configuration.
    pub config_id: u64,
    /// Its axis values.
    pub axes: BTreeMap<String, f64>,
    /// Its objectives' values, by column.
    pub objectives: BTreeMap<String, Option<f64>>,
}

/// The sensitivity analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase", deny_unknown_fields)]
pub enum SensitivitySummary {
    /// One at a time: elasticities at the baseline.
    Oat(OatSummary),
    /// First-order and total Sobol indices.
    Sobol(SobolSummary),
}

impl SensitivitySummary {
    /// Its evaluations.
    pub fn evaluations(&self) -> u64 {
        match self {
            SensitivitySummary::Oat(o) => o.evaluations,
            SensitivitySummary::Sobol(s) => s.evaluations,
        }
    }

    /// Its failed evaluations.
    pub fn failed(&self) -> u64 {
        match self {
            SensitivitySummary::Oat(o) => o.failed,
            SensitivitySummary::Sobol(s) => s.failed,
        }
    }

    /// What its numbers are, in words.
    pub fn definition(&self) -> &str {
        match self {
            SensitivitySummary::Oat(o) => &o.definition,
            SensitivitySummary::Sobol(s) => &s.definition,
        }
    }
}

/// A one-at-a-time analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OatSummary {
    /// What an elasticity is, in words.
    pub definition: String,
    /// The relative step.
    pub step: f64,
    /// Evaluations (the baseline and two per parameter).
    pub evaluations: u64,
    /// Of those, failed.
    pub failed: u64,
    /// The first failed evaluations.
    pub failures: Vec<EvaluationFailure>,
    /// Per metric column, per parameter, the elasticity (`None`: a value missing).
    pub elasticities: BTreeMap<String, BTreeMap<String, Option<f64>>>,
}

/// A Sobol analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SobolSummary {
    /// What the indices and intervals are, in words.
    pub definition: String,
    /// Base samples.
    pub samples: u64,
    /// Evaluations.
    pub evaluations: u64,
    /// Bootstrap resamples.
    pub bootstrap: u64,
    /// Confidence of the intervals.
    pub confidence: f64,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Per parameter, the range it is uniform over.
    pub ranges: BTreeMap<String, [f64; 2]>,
    /// Failed evaluations.
    pub failed: u64,
    /// The first of them.
    pub failures: Vec<EvaluationFailure>,
    /// Per metric column.
    pub indices: BTreeMap<String, SobolMetric>,
}

/// The Sobol indices of one metric column.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SobolMetric {
    /// Design rows used.
    pub rows_used: u64,
    /// Design rows dropped (a failed or missing value in the row).
    pub rows_dropped: u64,
    /// The metric's variance (`None`: it could not be estimated).
    pub variance: Option<f64>,
    /// Per parameter (`None`: no estimate, or none finite: a metric of no variance).
    pub indices: BTreeMap<String, Option<SobolIndex>>,
}

/// One parameter's indices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SobolIndex {
    /// First-order index S1.
    pub first: f64,
    /// Its interval.
    pub first_ci: [f64; 2],
    /// Total index ST.
    pub total: f64,
    /// Its interval.
    pub total_ci: [f64; 2],
}

/// A failed sensitivity evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvaluationFailure {
    /// Its id.
    pub eval_id: u64,
    /// Which evaluation of the design it is, in words.
    pub evaluation: String,
    /// The varied parameters' values.
    pub params: BTreeMap<String, f64>,
    /// Why it failed.
    pub status: String,
}

/// A verdict as the results write it ([`Verdict::name`]).
mod verdict_name {
    use serde::{Deserialize, Deserializer, Serializer};
    use solver_core::exposure::Verdict;

    pub fn serialize<S: Serializer>(v: &Option<Verdict>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.serialize_str(v.name()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Verdict>, D::Error> {
        match Option::<String>::deserialize(d)? {
            None => Ok(None),
            Some(name) => Verdict::from_name(&name)
                .map(Some)
                .ok_or_else(|| serde::de::Error::custom(format!("unknown verdict {name:?}"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_misses_table_has_a_row_per_miss_and_the_violation_in_percent() {
        // Two misses of `sag_c1<=0.05` ranked by a8: the table's columns in the
        // documented order (the ranking's metric once, though it is bounded too), the
        // breaks joined, and 0.25 of relative violation as 25 %.
        let miss = |id: u64, scale: f64, sag: f64, a8: f64, breaks: &[&str], violation: f64| Miss {
            config_id: id,
            axes: BTreeMap::from([("mount_scale".to_owned(), scale)]),
            metric: Some(a8),
            violated: breaks.iter().map(|b| (*b).to_owned()).collect(),
            violation,
            values: BTreeMap::from([("a8".to_owned(), Some(a8)), ("sag_c1".to_owned(), Some(sag))]),
        };
        let m = NearestMisses {
            rule: String::new(),
            misses: vec![
                miss(4, 0.8, 0.0625, 0.6, &["sag_c1<=0.05"], 0.25),
                miss(9, 0.6, 0.08, 0.7, &["sag_c1<=0.05", "a8<=0.5"], 0.6 + 0.4),
            ],
            reach: Vec::new(),
        };
        let df = m.frame(&["mount_scale".to_owned()], "a8").unwrap();
        let names: Vec<&str> = df.get_column_names().iter().map(|n| n.as_str()).collect();
        assert_eq!(names, ["config_id", "mount_scale", "a8", "sag_c1", "breaks", "violation_pct"]);
        let f =
            |c: &str| -> Vec<Option<f64>> { df.column(c).unwrap().f64().unwrap().iter().collect() };
        assert_eq!(f("sag_c1"), [Some(0.0625), Some(0.08)]);
        assert_eq!(f("violation_pct"), [Some(25.0), Some(100.0)]);
        let breaks: Vec<Option<&str>> =
            df.column("breaks").unwrap().str().unwrap().iter().collect();
        assert_eq!(breaks, [Some("sag_c1<=0.05"), Some("sag_c1<=0.05, a8<=0.5")]);
    }
}
