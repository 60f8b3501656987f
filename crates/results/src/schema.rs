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

use polars::prelude::{
    Column, DataFrame, Float64Chunked, IntoColumn, NewChunkedArray, PlSmallStr, PolarsResult,
    UInt64Chunked,
};
use solver_core::modes::Mode;
use solver_core::{Dof, Fallbacks, Param, Params};
use study_spec::{Bound, Study};

use crate::error::Result;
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
    /// The design's columns: the axes, or the varied parameters (Float64), after
    /// the first [`Schema::ids`], which are indices (UInt64: a case's `config_id`,
    /// `scenario` and `draw`, a search's `start` and `iteration`).
    pub design: Vec<String>,
    /// How many of the design's first columns are indices, stored as UInt64.
    pub ids: usize,
    /// Whether the 37 parameters and the modes are stored.
    pub params_and_modes: bool,
    /// The metric columns (Float64, null when absent or failed).
    pub metrics: Vec<MetricColumn>,
    /// The study's bounds and where each finds its value in a record: they decide
    /// the `feasible` and `violations` columns of a configurations table.
    pub bounds: Vec<(Bound, Place)>,
    /// The bounds' names, as the `violations` column lists them.
    bound_names: Vec<String>,
}

/// Where a numeric column's value is in a [`Record`] (a bound's, an objective's):
/// found once by [`Schema::source`], read by [`Schema::at`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Place {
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

/// Rows of a table of one [`Schema`], as the sweep fills them and
/// [`Schema::frame_of`] makes a table of them: each row's Float64 values side by
/// side in one buffer (the table's Float64 columns in order: the design's, the
/// parameters, each stored mode's frequency and damping ratio, the metrics; NaN where
/// absent), and the rest of the row beside. The workers fill the rows in place
/// ([`Rows::slots`], [`Schema::fill`]), each row on the thread that computed it,
/// while its record is in the cache; nothing is allocated per row but a failure's
/// reason and a violating row's bounds.
#[derive(Clone, Debug)]
pub struct Rows {
    width: usize,
    numbers: Vec<f64>,
    rest: Vec<RowRest>,
}

/// What a row holds besides its Float64 values.
#[derive(Clone, Debug, Default)]
pub struct RowRest {
    id: u64,
    /// Why it could not be evaluated (`None`: [`OK`]).
    failed: Option<String>,
    /// The Float64 columns where its value is absent (a null).
    absent: Vec<u32>,
    /// Each stored mode's dominant coordinate.
    dofs: [Option<&'static str>; MODE_COLUMNS],
    /// The `feasible` and `violations` columns (configurations only).
    feasible: bool,
    violations: String,
    /// The fallbacks the fast route took in this row (for the manifest, not stored).
    fallbacks: Fallbacks,
}

impl Rows {
    /// The number of rows.
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// The rows' slots, for [`Schema::fill`]: row `k`'s Float64 values are
    /// `numbers[k * width..(k + 1) * width]` (`width` at least 1), its rest `rest[k]`.
    pub fn slots(&mut self) -> (usize, &mut [f64], &mut [RowRest]) {
        (self.width, &mut self.numbers, &mut self.rest)
    }

    /// Makes these `n` rows, to be filled again (each slot keeps what it held, and
    /// [`Schema::fill`] overwrites all of it): a buffer used for chunk after chunk
    /// is allocated, and its pages touched, once.
    pub fn resize(&mut self, n: usize) {
        self.numbers.resize(n * self.width, 0.0);
        self.rest.resize_with(n, RowRest::default);
    }

    /// The fallbacks of all the rows, summed.
    pub fn fallbacks(&self) -> Fallbacks {
        let mut total = Fallbacks::default();
        for r in &self.rest {
            total += r.fallbacks;
        }
        total
    }
}

impl Schema {
    /// The configurations table of `study`.
    pub fn configs(study: &Study) -> Self {
        Self {
            phase: Phase::Configs,
            design: study.axes.iter().map(|a| a.name.clone()).collect(),
            ids: 0,
            params_and_modes: true,
            metrics: metric_columns(study),
            bounds: Vec::new(),
            bound_names: Vec::new(),
        }
        .with_bounds(&study.constraints)
    }

    /// A record's design values past its indices: an `[optimize]` evaluation's
    /// point (its variables' values, in order), a case's or a configuration's axis
    /// values.
    pub fn point<'r>(&self, r: &'r Record) -> &'r [f64] {
        &r.design_values[self.ids..]
    }

    /// The evaluations of `[optimize]`'s searches (and `optimum.parquet`): `start`,
    /// `iteration` and the `variables` as design columns, then as the configurations
    /// (the parameters, modes, every metric column, `feasible` and `violations`
    /// under the study's bounds).
    pub fn optimize(study: &Study, variables: &[String]) -> Self {
        let mut design = vec!["start".to_owned(), "iteration".to_owned()];
        design.extend(variables.iter().cloned());
        Self {
            phase: Phase::Optimize,
            design,
            ids: 2,
            params_and_modes: true,
            metrics: metric_columns(study),
            bounds: Vec::new(),
            bound_names: Vec::new(),
        }
        .with_bounds(&study.constraints)
    }

    /// The `[robust]` cases kept (`cases/`): `case_id`, `config_id`, `scenario` (its
    /// index in the study's scenarios, 0 without), `draw` (null for a scenario's own
    /// evaluation), then as a configuration: every parameter as drawn, the modes, the
    /// metric columns of one evaluation (not `[robust]`'s).
    pub fn cases(study: &Study) -> Self {
        let metrics = metric_columns(study)
            .into_iter()
            .filter(|c| !matches!(c.metric, study_spec::Metric::Robust(_)))
            .collect();
        Self {
            phase: Phase::Cases,
            design: ["config_id", "scenario", "draw"].map(str::to_owned).to_vec(),
            ids: 3,
            params_and_modes: true,
            metrics,
            bounds: Vec::new(),
            bound_names: Vec::new(),
        }
    }

    /// The value of bound `k`'s column in record `r` (`None`: absent).
    pub fn bound_value(&self, r: &Record, k: usize) -> Option<f64> {
        Self::at(r, self.bounds[k].1)
    }

    /// Where numeric column `name` is in this schema's records: a design column, a
    /// parameter, a mode's frequency or damping ratio, a metric column (`None`: no
    /// column of this schema). Looked up once (a bound's, an objective's), read by
    /// [`Schema::at`] at every evaluation.
    pub fn source(&self, name: &str) -> Option<Place> {
        if let Some(k) = self.design.iter().position(|d| d == name) {
            return Some(Place::Design(k));
        }
        if let Some(p) = Param::from_name(name) {
            return Some(Place::Param(p));
        }
        for k in 0..MODE_COLUMNS {
            let [hz, zeta, _] = study_spec::columns::mode_columns(k + 1);
            if name == hz {
                return Some(Place::ModeHz(k));
            }
            if name == zeta {
                return Some(Place::ModeZeta(k));
            }
        }
        self.metrics.iter().position(|m| m.name == name).map(Place::Metric)
    }

    /// The value at `source` in record `r` (`None`: absent).
    pub fn at(r: &Record, source: Place) -> Option<f64> {
        match source {
            Place::Design(j) => r.design_values.get(j).copied(),
            Place::Param(p) => Some(r.params.get(p)),
            Place::ModeHz(j) => r.modes.get(j).map(|m| m.natural_hz),
            Place::ModeZeta(j) => r.modes.get(j).map(|m| m.zeta),
            Place::Metric(j) => r.values[j],
        }
    }

    /// Where each of `bounds`' columns is in this schema's records (each must be one
    /// of the study's numeric columns, as validation ensures).
    pub fn places(&self, bounds: &[Bound]) -> Vec<Place> {
        let place = |b: &Bound| {
            self.source(&b.column).expect("a bound's column is a numeric column of the study")
        };
        bounds.iter().map(place).collect()
    }

    /// The schema with `bounds` in place of its own (each column must be one of the
    /// study's numeric columns, as validation ensures).
    pub fn with_bounds(mut self, bounds: &[Bound]) -> Self {
        let places = self.places(bounds);
        self.bounds = bounds.iter().cloned().zip(places).collect();
        self.bound_names = bounds.iter().map(Bound::name).collect();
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
        !self.bounds[k].0.admits(self.bound_value(r, k))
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
            ids: 0,
            params_and_modes: false,
            metrics,
            bounds: Vec::new(),
            bound_names: Vec::new(),
        }
    }

    /// The rows of `records`, in their order.
    pub fn frame(&self, records: &[Record]) -> PolarsResult<DataFrame> {
        let mut rows = self.rows(records.len());
        let (width, numbers, rest) = rows.slots();
        for ((r, numbers), rest) in records.iter().zip(numbers.chunks_exact_mut(width)).zip(rest) {
            self.fill(r, numbers, rest);
        }
        self.frame_of(&rows)
    }

    /// `n` rows of this schema, each to be filled once ([`Schema::fill`]).
    pub fn rows(&self, n: usize) -> Rows {
        let width = self.float_columns().max(1);
        Rows { width, numbers: vec![0.0; n * width], rest: vec![RowRest::default(); n] }
    }

    /// The number of Float64 columns: design, parameters, modes, metrics.
    fn float_columns(&self) -> usize {
        self.design.len()
            + self.stored_params().len()
            + 2 * self.stored_modes()
            + self.metrics.len()
    }

    /// The parameters a table of this schema stores: all or none.
    fn stored_params(&self) -> &'static [Param] {
        if self.params_and_modes { &Param::ALL } else { &[] }
    }

    /// The modes a table of this schema stores: [`MODE_COLUMNS`] or none.
    fn stored_modes(&self) -> usize {
        if self.params_and_modes { MODE_COLUMNS } else { 0 }
    }

    /// Writes record `r` into a row's slot ([`Rows::slots`]): its Float64 `numbers`
    /// and the `rest`.
    pub fn fill(&self, r: &Record, numbers: &mut [f64], rest: &mut RowRest) {
        rest.id = r.id;
        let absent = &mut rest.absent;
        absent.clear();
        let (design, numbers) = numbers.split_at_mut(self.design.len());
        for (j, (slot, &v)) in design.iter_mut().zip(&r.design_values).enumerate() {
            *slot = v;
            // A design value that is not there (a case's draw, for a scenario's own
            // evaluation) is a null.
            if v.is_nan() {
                absent.push(j as u32);
            }
        }
        let (params, numbers) = numbers.split_at_mut(self.stored_params().len());
        if self.params_and_modes {
            params.copy_from_slice(&r.params.values());
        }
        let (modes, metrics) = numbers.split_at_mut(2 * self.stored_modes());
        let first = (design.len() + params.len()) as u32;
        for (k, (slot, dof)) in modes.chunks_exact_mut(2).zip(&mut rest.dofs).enumerate() {
            let mode = r.modes.get(k);
            slot[0] = mode.map_or(f64::NAN, |m| m.natural_hz);
            slot[1] = mode.map_or(f64::NAN, |m| m.zeta);
            *dof = mode.map(|m| m.dominant.name());
            if mode.is_none() {
                absent.extend([first + 2 * k as u32, first + 2 * k as u32 + 1]);
            }
        }
        let first = first + modes.len() as u32;
        for (j, (slot, v)) in metrics.iter_mut().zip(&r.values).enumerate() {
            *slot = v.unwrap_or(f64::NAN);
            if v.is_none() {
                absent.push(first + j as u32);
            }
        }
        let ok = r.is_ok();
        rest.failed = (!ok).then(|| r.status.clone());
        if self.params_and_modes {
            let names = &mut rest.violations;
            names.clear();
            for k in (0..self.bounds.len()).filter(|&k| ok && self.violates(r, k)) {
                if !names.is_empty() {
                    names.push(',');
                }
                names.push_str(&self.bound_names[k]);
            }
            rest.feasible = ok && names.is_empty();
        }
        rest.fallbacks = r.fallbacks;
    }

    /// The table of `rows` (of this schema), in their order.
    pub fn frame_of(&self, rows: &Rows) -> PolarsResult<DataFrame> {
        let Rows { width, numbers, rest } = rows;
        let (width, n) = (*width, rest.len());
        // Column by column, a block of rows at a time, so that the block being read
        // stays in the cache while every column takes its share.
        const BLOCK: usize = 64;
        let mut columns: Vec<Vec<f64>> =
            (0..self.float_columns()).map(|_| Vec::with_capacity(n)).collect();
        for block in numbers.chunks(width * BLOCK) {
            for (c, column) in columns.iter_mut().enumerate() {
                column.extend(block[c..].iter().step_by(width));
            }
        }
        let mut nulls: Vec<Vec<usize>> = vec![Vec::new(); columns.len()];
        for (row, r) in rest.iter().enumerate() {
            r.absent.iter().for_each(|&c| nulls[c as usize].push(row));
        }
        let mut floats = columns.into_iter().zip(nulls).map(|(values, nulls)| {
            if nulls.is_empty() {
                Float64Chunked::from_vec(PlSmallStr::EMPTY, values)
            } else {
                // Nulls where a value is absent (rare: failed configurations).
                let mut options: Vec<Option<f64>> = values.into_iter().map(Some).collect();
                nulls.into_iter().for_each(|row| options[row] = None);
                Float64Chunked::from_iter_options(PlSmallStr::EMPTY, options.into_iter())
            }
        });
        let mut float = |name: &str| -> Column {
            floats
                .next()
                .expect("a Float64 column of the schema")
                .with_name(name.into())
                .into_column()
        };
        // An index is an integer below 2^53, held exactly in the row's Float64s.
        let index = |c: Column| -> PolarsResult<Column> {
            let ids: UInt64Chunked = c.f64()?.iter().map(|v| v.map(|x| x as u64)).collect();
            Ok(ids.with_name(c.name().clone()).into_column())
        };
        let (params, modes) = (self.stored_params(), self.stored_modes());
        let mut cols: Vec<Column> = Vec::with_capacity(self.float_columns() + modes + 4);
        let ids: Vec<u64> = rest.iter().map(|r| r.id).collect();
        cols.push(UInt64Chunked::from_vec(self.phase.id_column().into(), ids).into_column());
        for (j, name) in self.design.iter().enumerate() {
            let c = float(name);
            cols.push(if j < self.ids { index(c)? } else { c });
        }
        cols.extend(params.iter().map(|p| float(p.name())));
        let status: Vec<&str> = rest.iter().map(|r| r.failed.as_deref().unwrap_or(OK)).collect();
        cols.push(Column::new("status".into(), status));
        for k in 0..modes {
            let [hz_name, zeta_name, dof_name] = study_spec::columns::mode_columns(k + 1);
            cols.push(float(&hz_name));
            cols.push(float(&zeta_name));
            let dofs: Vec<Option<&str>> = rest.iter().map(|r| r.dofs[k]).collect();
            cols.push(Column::new(dof_name.into(), dofs));
        }
        cols.extend(self.metrics.iter().map(|c| float(&c.name)));
        if self.params_and_modes {
            let feasible: Vec<bool> = rest.iter().map(|r| r.feasible).collect();
            cols.push(Column::new(FEASIBLE.into(), feasible));
            let violations: Vec<&str> = rest.iter().map(|r| r.violations.as_str()).collect();
            cols.push(Column::new(VIOLATIONS.into(), violations));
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
                .enumerate()
                .map(|(j, a)| {
                    let v = if j < self.ids {
                        df.column(a)?.u64()?.get(row).map(|i| i as f64)
                    } else {
                        f(a)?
                    };
                    Ok(v.unwrap_or(f64::NAN))
                })
                .collect::<Result<_>>()?,
            params,
            status: df.column("status")?.str()?.get(row).unwrap_or("").to_owned(),
            modes,
            values: self.metrics.iter().map(|c| f(&c.name)).collect::<Result<_>>()?,
            fallbacks: Fallbacks::default(),
        })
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
    fn a_case_s_indices_are_integers_and_read_back_as_written() {
        // cases/ joins configs/ on config_id (UInt64): its indices are UInt64 too, a
        // scenario's own evaluation a null draw; and read back as the record held them.
        let s = paper();
        let schema = Schema::cases(&s);
        let c = s.config(1);
        let record = |design_values: Vec<f64>| Record {
            id: 7,
            design_values,
            params: c.params,
            status: OK.to_owned(),
            modes: Vec::new(),
            values: vec![Some(1.0); schema.metrics.len()],
            fallbacks: Fallbacks::default(),
        };
        let records = [record(vec![1.0, 2.0, f64::NAN]), record(vec![1.0, 2.0, 3.0])];
        let df = schema.frame(&records).unwrap();
        for name in ["config_id", "scenario", "draw"] {
            assert_eq!(df.column(name).unwrap().dtype(), &polars::prelude::DataType::UInt64);
        }
        let draw: Vec<Option<u64>> = df.column("draw").unwrap().u64().unwrap().iter().collect();
        assert_eq!(draw, [None, Some(3)]);
        for (k, r) in records.iter().enumerate() {
            let back = schema.record(&df, k, &Params::REFERENCE).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back.design_values), bits(&r.design_values), "row {k}");
        }
        let opt = Schema::optimize(&s, &["alpha".to_owned()]);
        let df = opt.frame(&[Record { design_values: vec![4.0, 9.0, 1.25], ..record(vec![]) }]);
        let df = df.unwrap();
        assert_eq!(df.column("iteration").unwrap().u64().unwrap().get(0), Some(9));
        assert_eq!(df.column("alpha").unwrap().f64().unwrap().get(0), Some(1.25));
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

    #[test]
    fn rows_filled_again_hold_the_new_records_alone() {
        // A buffer whose rows held a failure, absent values, a violated bound and
        // fallbacks, made smaller and filled again, gives the table of the new records:
        // nothing of the old rows is left (each slot is overwritten whole).
        let s = paper();
        let m = metric_columns(&s).len();
        let first = metric_columns(&s)[0].name.clone();
        let bound = Bound { column: first, side: study_spec::Side::Max, value: 50.0 };
        let schema = Schema::configs(&s).with_bounds(&[bound]);
        let record = |k: u64, status: &str, values: Vec<Option<f64>>, fallbacks: Fallbacks| {
            let c = s.config(k);
            let modes = vec![Mode {
                natural_hz: 1.0 + k as f64,
                zeta: 0.2,
                overdamped: false,
                dominant: Dof::Cab,
                dominant_share: 0.5,
            }];
            let modes = if status == OK { modes } else { Vec::new() };
            Record {
                id: c.id,
                design_values: c.axis_values.clone(),
                params: c.params,
                status: status.to_owned(),
                modes,
                values,
                fallbacks,
            }
        };
        let some = Fallbacks { pivoted_lanes: 3, ..Fallbacks::default() };
        let old = [
            record(0, "failed: not finite", vec![None; m], some),
            record(1, OK, (0..m).map(|j| (j % 2 == 0).then_some(100.0)).collect(), some),
            record(2, OK, vec![Some(100.0); m], some),
        ];
        let new = [
            record(3, OK, vec![Some(1.0); m], Fallbacks::default()),
            record(4, OK, vec![Some(2.0); m], Fallbacks::default()),
        ];
        let mut rows = schema.rows(old.len());
        let fill = |rows: &mut Rows, records: &[Record]| {
            let (width, numbers, rest) = rows.slots();
            for ((r, numbers), rest) in
                records.iter().zip(numbers.chunks_exact_mut(width)).zip(rest)
            {
                schema.fill(r, numbers, rest);
            }
        };
        fill(&mut rows, &old);
        let df = schema.frame_of(&rows).unwrap();
        assert_eq!(df.column("status").unwrap().str().unwrap().get(0), Some("failed: not finite"));
        assert_eq!(df.column(VIOLATIONS).unwrap().str().unwrap().get(2), Some("seat_peak_hz<=50"));
        assert_eq!(rows.fallbacks().pivoted_lanes, 9);
        rows.resize(new.len());
        fill(&mut rows, &new);
        let again = schema.frame_of(&rows).unwrap();
        assert!(again.equals_missing(&schema.frame(&new).unwrap()));
        assert_eq!(again.height(), 2);
        // One mode each: mode2..5 are null, everything else is present.
        let one_mode: Vec<String> =
            (2..=MODE_COLUMNS).flat_map(study_spec::columns::mode_columns).collect();
        for c in again.columns().iter().filter(|c| !one_mode.contains(&c.name().to_string())) {
            assert_eq!(c.null_count(), 0, "{}", c.name());
        }
        let violations = again.column(VIOLATIONS).unwrap().str().unwrap();
        assert_eq!((violations.get(0), violations.get(1)), (Some(""), Some("")));
        assert_eq!(rows.fallbacks(), Fallbacks::default());
        for (row, r) in new.iter().enumerate() {
            let back = schema.record(&again, row, &Params::REFERENCE).unwrap();
            assert_eq!(
                Record { modes: Vec::new(), fallbacks: Fallbacks::default(), ..back },
                Record { modes: Vec::new(), ..r.clone() }
            );
        }
    }
}
