//! The columns of the results tables, and the mapping between a [`Record`] (one
//! evaluated configuration) and a row: one definition, used to write the parts and
//! to read them back.
//!
//! A configurations part (`configs/`) has, in order: `config_id`; one column per
//! axis; the 37 parameters; `status`; `mode{k}_hz`, `mode{k}_zeta`, `mode{k}_dof`
//! for k = 1..5; every metric column ([`metric_columns`]); `feasible` and
//! `violations` (the study's bounds, [`Schema::violations`]). The ranks are not in
//! the parts but in `ranks.parquet` ([`crate::ranking`]). A sensitivity part
//! (`sensitivity-evaluations/`) has `eval_id`, one column per parameter the analysis
//! varies, `status` and the metric columns it analyses.

use anyhow::Result;
use polars::prelude::{Column, DataFrame, PolarsResult};
use serde_json::{Value, json};
use solver_core::modes::Mode;
use solver_core::{Dof, Fallbacks, Param, Params};
use study_spec::{Bound, Study};

use crate::layout::Phase;

pub use study_spec::columns::{
    MODE_COLUMNS, MetricColumn, RankColumn, column_name, metric_columns, rankings,
};

/// The `status` of an evaluated configuration.
pub const OK: &str = "ok";

/// The outcome of one evaluation, as stored in a row.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Its id in the phase's design (`config_id`, `eval_id`).
    pub id: u64,
    /// The values of the design's columns (the axes, or the varied parameters).
    pub design_values: Vec<f64>,
    /// The parameters used (all 37; read back only from tables that store them).
    pub params: Params,
    /// [`OK`], or why the configuration could not be evaluated.
    pub status: String,
    /// The first [`MODE_COLUMNS`] modes (fewer on failure; read back without their
    /// `dominant_share`, which is not stored).
    pub modes: Vec<Mode>,
    /// One value per metric column (`None`: absent, or failed).
    pub values: Vec<Option<f64>>,
    /// The fallbacks the fast route took (counted per part in the manifest, not
    /// stored in the rows; zero when read back).
    pub fallbacks: Fallbacks,
}

impl Record {
    /// Whether the configuration was evaluated.
    pub fn is_ok(&self) -> bool {
        self.status == OK
    }
}

/// The layout of one phase's parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Schema {
    /// The phase whose parts these are.
    pub phase: Phase,
    /// The design's columns (Float64): the axes, or the varied parameters.
    pub design: Vec<String>,
    /// Whether the 37 parameters and the modes are stored.
    pub params_and_modes: bool,
    /// The metric columns (Float64, null when absent or failed).
    pub metrics: Vec<MetricColumn>,
    /// The study's bounds and where each finds its value in a record: they decide
    /// the `feasible` and `violations` columns of a configurations table.
    pub bounds: Vec<(Bound, Source)>,
}

/// Where a bound finds its column's value in a [`Record`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// A design column (an axis).
    Design(usize),
    /// A parameter.
    Param(Param),
    /// `mode{k+1}_hz`.
    ModeHz(usize),
    /// `mode{k+1}_zeta`.
    ModeZeta(usize),
    /// A metric column.
    Metric(usize),
}

/// The column that says whether a configuration meets every bound.
pub const FEASIBLE: &str = "feasible";

/// The column that names the bounds a configuration violates, comma-separated.
pub const VIOLATIONS: &str = "violations";

impl Schema {
    /// The configurations table of `study`.
    pub fn configs(study: &Study) -> Self {
        Self {
            phase: Phase::Configs,
            design: study.axes.iter().map(|a| a.name.clone()).collect(),
            params_and_modes: true,
            metrics: metric_columns(study),
            bounds: Vec::new(),
        }
        .with_bounds(&study.constraints)
    }

    /// The schema with `bounds` in place of its own (each column must be one of the
    /// study's numeric columns, as validation ensures).
    pub fn with_bounds(mut self, bounds: &[Bound]) -> Self {
        let source = |c: &str| -> Source {
            if let Some(k) = self.design.iter().position(|d| d == c) {
                return Source::Design(k);
            }
            if let Some(p) = Param::from_name(c) {
                return Source::Param(p);
            }
            for k in 0..MODE_COLUMNS {
                let [hz, zeta, _] = study_spec::columns::mode_columns(k + 1);
                if c == hz {
                    return Source::ModeHz(k);
                }
                if c == zeta {
                    return Source::ModeZeta(k);
                }
            }
            let j = self.metrics.iter().position(|m| m.name == c);
            Source::Metric(j.expect("a bound's column is a numeric column of the study"))
        };
        self.bounds = bounds.iter().map(|b| (b.clone(), source(&b.column))).collect();
        self
    }

    /// The indices of the bounds an evaluated configuration violates (a missing
    /// value violates its bound); none for a failed one, which is not feasible
    /// either.
    pub fn violations(&self, r: &Record) -> Vec<usize> {
        if !r.is_ok() {
            return Vec::new();
        }
        (0..self.bounds.len()).filter(|&k| self.violates(r, k)).collect()
    }

    /// Whether configuration `r`, if evaluated, violates bound `k` (see
    /// [`Schema::violations`]; the caller asks whether it was evaluated, once).
    fn violates(&self, r: &Record, k: usize) -> bool {
        let (bound, source) = &self.bounds[k];
        let value = match *source {
            Source::Design(k) => r.design_values.get(k).copied(),
            Source::Param(p) => Some(r.params.get(p)),
            Source::ModeHz(k) => r.modes.get(k).map(|m| m.natural_hz),
            Source::ModeZeta(k) => r.modes.get(k).map(|m| m.zeta),
            Source::Metric(j) => r.values[j],
        };
        !bound.admits(value)
    }

    /// Whether a configuration was evaluated and meets every bound.
    pub fn feasible(&self, r: &Record) -> bool {
        r.is_ok() && self.violations(r).is_empty()
    }

    /// The sensitivity evaluations table: `varied` parameters, `metrics` analysed.
    pub fn sensitivity(varied: &[Param], metrics: Vec<MetricColumn>) -> Self {
        Self {
            phase: Phase::Sensitivity,
            design: varied.iter().map(|p| p.name().to_owned()).collect(),
            params_and_modes: false,
            metrics,
            bounds: Vec::new(),
        }
    }

    /// The rows of `records`, in their order.
    pub fn frame(&self, records: &[Record]) -> PolarsResult<DataFrame> {
        let n = records.len();
        let mut cols: Vec<Column> = Vec::new();
        let ids: Vec<u64> = records.iter().map(|r| r.id).collect();
        cols.push(Column::new(self.phase.id_column().into(), ids));
        // The design values, parameters and metrics in one pass over the records,
        // each record's values read once and in order (a pass per column would fetch
        // every record's heap vectors again for each of a hundred columns).
        let params: &[Param] = if self.params_and_modes { &Param::ALL } else { &[] };
        let (d, m) = (self.design.len(), self.metrics.len());
        let mut numbers: Vec<Vec<f64>> =
            (0..d + params.len() + m).map(|_| Vec::with_capacity(n)).collect();
        let mut missing = vec![false; m];
        for r in records {
            let (design, rest) = numbers.split_at_mut(d);
            let (by_param, metrics) = rest.split_at_mut(params.len());
            for (col, &v) in design.iter_mut().zip(&r.design_values) {
                col.push(v);
            }
            for (col, &p) in by_param.iter_mut().zip(params) {
                col.push(r.params.get(p));
            }
            for ((col, v), gap) in metrics.iter_mut().zip(&r.values).zip(&mut missing) {
                *gap |= v.is_none();
                col.push(v.unwrap_or(f64::NAN));
            }
        }
        let mut numbers = numbers.into_iter();
        for name in &self.design {
            cols.push(Column::new(name.as_str().into(), numbers.next().expect("a design column")));
        }
        for p in params {
            cols.push(Column::new(p.name().into(), numbers.next().expect("a parameter column")));
        }
        let status: Vec<&str> = records.iter().map(|r| r.status.as_str()).collect();
        cols.push(Column::new("status".into(), status));
        if self.params_and_modes {
            for k in 0..MODE_COLUMNS {
                let mode = |r: &Record| r.modes.get(k).copied();
                let dof: Vec<Option<&str>> =
                    records.iter().map(|r| mode(r).map(|m| m.dominant.name())).collect();
                let [hz_name, zeta_name, dof_name] = study_spec::columns::mode_columns(k + 1);
                cols.push(floats(&hz_name, records.iter().map(|r| mode(r).map(|m| m.natural_hz))));
                cols.push(floats(&zeta_name, records.iter().map(|r| mode(r).map(|m| m.zeta))));
                cols.push(Column::new(dof_name.into(), dof));
            }
        }
        for ((j, c), plain) in self.metrics.iter().enumerate().zip(numbers) {
            cols.push(if missing[j] {
                // Nulls where a value is absent: a second pass, only for such columns.
                floats(&c.name, records.iter().map(|r| r.values[j]))
            } else {
                Column::new(c.name.as_str().into(), plain)
            });
        }
        if self.params_and_modes {
            // One judgement per record, for both columns; the bounds' names once.
            let bound_names: Vec<String> = self.bounds.iter().map(|b| b.0.name()).collect();
            let (feasible, names): (Vec<bool>, Vec<String>) = records
                .iter()
                .map(|r| {
                    let ok = r.is_ok();
                    let mut names = String::new();
                    for k in (0..self.bounds.len()).filter(|&k| ok && self.violates(r, k)) {
                        if !names.is_empty() {
                            names.push(',');
                        }
                        names.push_str(&bound_names[k]);
                    }
                    (ok && names.is_empty(), names)
                })
                .unzip();
            cols.push(Column::new(FEASIBLE.into(), feasible));
            cols.push(Column::new(VIOLATIONS.into(), names));
        }
        DataFrame::new(n, cols)
    }

    /// `df` (a table of this schema) with row `row` holding `record` instead.
    pub fn with_row(&self, df: &DataFrame, row: usize, record: &Record) -> PolarsResult<DataFrame> {
        let one = self.frame(std::slice::from_ref(record))?;
        let n = df.height();
        let mut out = df.slice(0, row);
        out.vstack_mut(&one)?;
        out.vstack_mut(&df.slice(row as i64 + 1, n - row - 1))?;
        out.rechunk_mut();
        Ok(out)
    }

    /// The record of row `row` of a table of this schema (without modes; the
    /// parameters are those of `base` where the table does not store them).
    pub fn record(&self, df: &DataFrame, row: usize, base: &Params) -> Result<Record> {
        let f = |name: &str| -> Result<Option<f64>> { Ok(df.column(name)?.f64()?.get(row)) };
        let mut params = *base;
        if self.params_and_modes {
            for p in Param::ALL {
                params.set(p, f(p.name())?.unwrap_or(f64::NAN));
            }
        }
        // The modes as stored: frequency, damping ratio and dominant coordinate (its
        // share of the kinetic energy is not stored: NaN; a real eigenvalue is the
        // one of damping ratio 1).
        let mut modes = Vec::new();
        if self.params_and_modes {
            for k in 0..MODE_COLUMNS {
                let [hz, zeta, dof] = study_spec::columns::mode_columns(k + 1);
                let (Some(natural_hz), Some(zeta)) = (f(&hz)?, f(&zeta)?) else { break };
                let dof = df.column(&dof)?.str()?.get(row).unwrap_or("");
                let dominant = Dof::ALL.into_iter().find(|d| d.name() == dof).unwrap_or(Dof::Seat);
                let overdamped = zeta >= 1.0;
                modes.push(Mode {
                    natural_hz,
                    zeta,
                    overdamped,
                    dominant,
                    dominant_share: f64::NAN,
                });
            }
        }
        Ok(Record {
            id: df.column(self.phase.id_column())?.u64()?.get(row).unwrap_or(u64::MAX),
            design_values: self
                .design
                .iter()
                .map(|a| f(a).map(|v| v.unwrap_or(f64::NAN)))
                .collect::<Result<_>>()?,
            params,
            status: df.column("status")?.str()?.get(row).unwrap_or("").to_owned(),
            modes,
            values: self.metrics.iter().map(|c| f(&c.name)).collect::<Result<_>>()?,
            fallbacks: Fallbacks::default(),
        })
    }

    /// A record as JSON: its id, status, design values and metric columns (those of
    /// drum point `drum` and those that do not depend on it, when given), `rank`, and
    /// for the configurations its modes under their column names (`mode1_hz`, ...).
    pub fn record_json(&self, r: &Record, rank: Option<u64>, drum: Option<usize>) -> Value {
        let design: serde_json::Map<String, Value> =
            self.design.iter().zip(&r.design_values).map(|(a, v)| (a.clone(), json!(v))).collect();
        let metrics: serde_json::Map<String, Value> = self
            .metrics
            .iter()
            .zip(&r.values)
            .filter(|(c, _)| drum.is_none_or(|d| !c.metric.per_drum() || c.drum == d))
            .map(|(c, v)| (c.name.clone(), json!(v)))
            .collect();
        let key = if self.phase == Phase::Configs { "axes" } else { "params" };
        let mut o = json!({
            self.phase.id_column(): r.id, "status": r.status, key: design, "metrics": metrics
        });
        if self.params_and_modes {
            let mut modes = serde_json::Map::new();
            for (k, m) in r.modes.iter().enumerate().take(MODE_COLUMNS) {
                let [hz, zeta, dof] = study_spec::columns::mode_columns(k + 1);
                modes.insert(hz, json!(m.natural_hz));
                modes.insert(zeta, json!(m.zeta));
                modes.insert(dof, json!(m.dominant.name()));
            }
            o["modes"] = Value::Object(modes);
        }
        if let Some(rank) = rank {
            o["rank"] = json!(rank);
        }
        o
    }
}

/// A Float64 column of `values`, a null for each `None`. A column with no null (the
/// common case: every configuration evaluated) is built from its values at once,
/// not value by value as polars builds a column of options.
fn floats(name: &str, values: impl Iterator<Item = Option<f64>> + Clone) -> Column {
    let all: Option<Vec<f64>> = values.clone().collect();
    match all {
        Some(plain) => Column::new(name.into(), plain),
        None => Column::new(name.into(), values.collect::<Vec<Option<f64>>>()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Study {
        let text = include_str!("../../../studies/paper-alpha.toml");
        Study::from_toml(text, "paper-alpha.toml").unwrap()
    }

    #[test]
    fn columns_cover_every_metric_at_every_drum_point_once() {
        let cols = metric_columns(&paper());
        // 5 outputs x (3 + 2 drums x 3) + 2 weighted x 2 drums + 3 isolators x (sag,
        // road stroke, 2 drum strokes).
        assert_eq!(cols.len(), 5 * 9 + 4 + 3 * 4);
        let mut names: Vec<_> = cols.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            &names[..6],
            [
                "seat_peak_hz",
                "seat_peak_acc",
                "seat_band_max_acc",
                "seat_drum_acc_28hz",
                "seat_combined_peak_28hz",
                "seat_combined_rms_28hz"
            ]
        );
        assert!(
            names.contains(&"cab_pitch_aw_35hz") && names.contains(&"body_pitch_combined_rms_35hz")
        );
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), cols.len());
    }

    #[test]
    fn a_record_written_and_read_back_is_the_same_record() {
        // The writer and the reader share this schema; a record survives the trip
        // through a frame bit for bit (modes are not read back, by design).
        let s = paper();
        let schema = Schema::configs(&s);
        let c = s.config(2);
        let values: Vec<Option<f64>> = (0..schema.metrics.len())
            .map(|j| if j % 5 == 3 { None } else { Some(0.1 + j as f64 / 7.0) })
            .collect();
        let mode = Mode {
            natural_hz: 2.5,
            zeta: 0.1,
            overdamped: false,
            dominant: Dof::Seat,
            dominant_share: 0.9,
        };
        let r = Record {
            id: c.id,
            design_values: c.axis_values.clone(),
            params: c.params,
            status: OK.to_owned(),
            modes: vec![mode],
            values,
            fallbacks: Fallbacks { qr_spectra: 1, ..Fallbacks::default() },
        };
        let df = schema.frame(std::slice::from_ref(&r)).unwrap();
        assert_eq!(df.column("mode1_hz").unwrap().f64().unwrap().get(0), Some(2.5));
        let back = schema.record(&df, 0, &Params::REFERENCE).unwrap();
        // The mode's share of kinetic energy is not stored (NaN when read back).
        assert!(back.modes.len() == 1 && back.modes[0].dominant_share.is_nan());
        let modes = vec![Mode { dominant_share: f64::NAN, ..mode }];
        let expected = Record { modes: Vec::new(), fallbacks: Fallbacks::default(), ..r };
        assert_eq!(Record { modes: Vec::new(), ..back.clone() }, expected);
        assert_eq!(format!("{:?}", back.modes), format!("{modes:?}"));
    }

    #[test]
    fn each_record_of_a_frame_keeps_its_row_with_nulls_only_where_values_are_absent() {
        // Three records: every value present; every other value absent; failed, none
        // present. Each is read back from its own row, and a metric column holds
        // exactly as many nulls as records lack its value.
        let s = paper();
        let schema = Schema::configs(&s);
        let m = schema.metrics.len();
        let record = |k: u64, status: &str, values: Vec<Option<f64>>| {
            let c = s.config(k);
            Record {
                id: c.id,
                design_values: c.axis_values.clone(),
                params: c.params,
                status: status.to_owned(),
                modes: Vec::new(),
                values,
                fallbacks: Fallbacks::default(),
            }
        };
        let records = [
            record(0, OK, (0..m).map(|j| Some(j as f64)).collect()),
            record(1, OK, (0..m).map(|j| (j % 2 == 0).then_some(100.0 + j as f64)).collect()),
            record(2, "failed: not finite", vec![None; m]),
        ];
        let df = schema.frame(&records).unwrap();
        for (row, r) in records.iter().enumerate() {
            assert_eq!(&schema.record(&df, row, &Params::REFERENCE).unwrap(), r, "row {row}");
        }
        for (j, c) in schema.metrics.iter().enumerate() {
            let nulls = df.column(&c.name).unwrap().null_count();
            assert_eq!(nulls, 1 + j % 2, "{}", c.name);
        }
        let feasible = df.column(FEASIBLE).unwrap().bool().unwrap();
        let feasible: Vec<Option<bool>> = (0..3).map(|row| feasible.get(row)).collect();
        assert_eq!(feasible, [Some(true), Some(true), Some(false)]);
    }
}
