//! The folder's tables besides the parts: `curves.parquet` ([`CurvesTable`]) and
//! `sensitivity.parquet` ([`SensitivityTable`]), each defined once, for writing and
//! reading. (The parts' layout is [`crate::schema`]; `ranks.parquet`'s,
//! [`crate::ranking`].)

use std::path::Path;

use polars::prelude::{Column, DataFrame};
use solver_core::peaks::Band;
use solver_core::{Dof, Input};
use study_spec::Study;

use crate::error::{Error, Result};
use crate::layout::{CURVES, SENSITIVITY};
use crate::manifest::Manifest;
use crate::store::read_table;

/// Frequencies per curve of `curves.parquet`.
pub const CURVE_POINTS: usize = 300;

/// Upper end of the drum's curves, Hz.
pub const DRUM_CURVE_MAX_HZ: f64 = 60.0;

/// `curves.parquet`, in long format: per configuration (the baseline's `config_id`
/// null), per input (`road`, `drum`) and output coordinate, [`CURVE_POINTS`]
/// frequencies ([`CurvesTable::road_band`], [`CurvesTable::drum_band`]) with
/// `acc_per_unit = w^2 |H|` and `re`, `im` of H.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurvesTable {
    /// The curves, in the table's order.
    pub curves: Vec<Curve>,
}

/// One curve of [`CurvesTable`]: one configuration, input and output.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The configuration (`None`: the baseline).
    pub config_id: Option<u64>,
    /// The input.
    pub input: Input,
    /// The output coordinate.
    pub output: Dof,
    /// Frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// `w^2 |H|` at each: the acceleration per unit input amplitude.
    pub acc_per_unit: Vec<f64>,
    /// `Re H`.
    pub re: Vec<f64>,
    /// `Im H`.
    pub im: Vec<f64>,
}

impl Curve {
    /// `|H|` at each frequency.
    pub fn magnitude(&self) -> Vec<f64> {
        self.re.iter().zip(&self.im).map(|(r, i)| r.hypot(*i)).collect()
    }
}

impl CurvesTable {
    /// The road's curves: over the study's road band.
    pub fn road_band(study: &Study) -> Band {
        study.excitation.band
    }

    /// The drum's curves: from the road band's lower edge (0.1 Hz at the most) to
    /// [`DRUM_CURVE_MAX_HZ`].
    pub fn drum_band(study: &Study) -> Band {
        Band { lo_hz: study.excitation.band.lo_hz.min(0.1), hi_hz: DRUM_CURVE_MAX_HZ }
    }

    /// The frequencies of `input`'s curves.
    pub fn frequencies(study: &Study, input: Input) -> Vec<f64> {
        match input {
            Input::Road => Self::road_band(study),
            Input::Drum => Self::drum_band(study),
        }
        .log_grid(CURVE_POINTS)
    }

    /// The table.
    pub fn frame(&self) -> Result<DataFrame> {
        let (mut id, mut input, mut output) = (Vec::new(), Vec::new(), Vec::new());
        let (mut freq, mut acc, mut re, mut im) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for c in &self.curves {
            let n = c.freq_hz.len();
            id.extend(std::iter::repeat_n(c.config_id, n));
            input.extend(std::iter::repeat_n(c.input.name(), n));
            output.extend(std::iter::repeat_n(c.output.name(), n));
            freq.extend_from_slice(&c.freq_hz);
            acc.extend_from_slice(&c.acc_per_unit);
            re.extend_from_slice(&c.re);
            im.extend_from_slice(&c.im);
        }
        let n = id.len();
        Ok(DataFrame::new(
            n,
            vec![
                Column::new("config_id".into(), id),
                Column::new("input".into(), input),
                Column::new("output".into(), output),
                Column::new("freq_hz".into(), freq),
                Column::new("acc_per_unit".into(), acc),
                Column::new("re".into(), re),
                Column::new("im".into(), im),
            ],
        )?)
    }

    /// The curves of results folder `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(CURVES);
        let df = read_table(dir, &Manifest::read(dir)?, CURVES)?;
        let bad = |what: String| Error::damaged_file(&path, what);
        let ids = df.column("config_id")?.u64()?;
        let (inputs, outputs) = (df.column("input")?.str()?, df.column("output")?.str()?);
        let floats = |name: &str| -> Result<Vec<f64>> {
            Ok(df.column(name)?.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
        };
        let (freq, acc, re, im) =
            (floats("freq_hz")?, floats("acc_per_unit")?, floats("re")?, floats("im")?);
        let mut curves: Vec<Curve> = Vec::new();
        for i in 0..df.height() {
            let (id, input, output) = (ids.get(i), inputs.get(i), outputs.get(i));
            let input = [Input::Road, Input::Drum]
                .into_iter()
                .find(|x| Some(x.name()) == input)
                .ok_or_else(|| bad(format!("row {i}: input {input:?}")))?;
            let output = Dof::ALL
                .into_iter()
                .find(|d| Some(d.name()) == output)
                .ok_or_else(|| bad(format!("row {i}: output {output:?}")))?;
            let same = curves
                .last()
                .is_some_and(|c| c.config_id == id && c.input == input && c.output == output);
            if !same {
                curves.push(Curve {
                    config_id: id,
                    input,
                    output,
                    freq_hz: Vec::new(),
                    acc_per_unit: Vec::new(),
                    re: Vec::new(),
                    im: Vec::new(),
                });
            }
            let c = curves.last_mut().expect("just pushed");
            c.freq_hz.push(freq[i]);
            c.acc_per_unit.push(acc[i]);
            c.re.push(re[i]);
            c.im.push(im[i]);
        }
        Ok(Self { curves })
    }

    /// The curve of configuration `id` (`None`: the baseline), `input` and `output`.
    pub fn curve(&self, id: Option<u64>, input: Input, output: Dof) -> Option<&Curve> {
        self.curves.iter().find(|c| c.config_id == id && c.input == input && c.output == output)
    }
}

/// `sensitivity.parquet`: one row per (metric column, parameter).
#[derive(Clone, Debug, PartialEq)]
pub enum SensitivityTable {
    /// Elasticities at the baseline.
    Oat(Vec<OatRow>),
    /// First-order and total Sobol indices.
    Sobol(Vec<SobolRow>),
}

/// A row of a one-at-a-time analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct OatRow {
    /// The metric column.
    pub metric: String,
    /// The parameter.
    pub param: String,
    /// The metric at the baseline.
    pub baseline: Option<f64>,
    /// At the parameter times `1 + step`.
    pub value_plus: Option<f64>,
    /// At the parameter times `1 - step`.
    pub value_minus: Option<f64>,
    /// `d ln(metric) / d ln(param)` (`None`: a value missing).
    pub elasticity: Option<f64>,
    /// The relative step.
    pub step: f64,
}

/// A row of a Sobol analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct SobolRow {
    /// The metric column.
    pub metric: String,
    /// The parameter.
    pub param: String,
    /// The lower end of its range.
    pub range_lo: f64,
    /// The upper end.
    pub range_hi: f64,
    /// `[s1, s1_lo, s1_hi, st, st_lo, st_hi]`: the first-order index and its
    /// interval, the total index and its interval (`None`: no estimate).
    pub indices: Option<[f64; 6]>,
    /// Design rows used.
    pub rows_used: u64,
    /// Design rows dropped.
    pub rows_dropped: u64,
    /// Base samples.
    pub samples: u64,
    /// Confidence of the intervals.
    pub confidence: f64,
}

/// The names of [`SobolRow::indices`]' columns.
const SOBOL_INDICES: [&str; 6] = ["s1", "s1_lo", "s1_hi", "st", "st_lo", "st_hi"];

impl SensitivityTable {
    /// The table.
    pub fn frame(&self) -> Result<DataFrame> {
        Ok(match self {
            SensitivityTable::Oat(rows) => {
                let opt = |f: fn(&OatRow) -> Option<f64>| rows.iter().map(f).collect::<Vec<_>>();
                DataFrame::new(
                    rows.len(),
                    vec![
                        Column::new("metric".into(), strings(rows.iter().map(|r| &r.metric))),
                        Column::new("param".into(), strings(rows.iter().map(|r| &r.param))),
                        Column::new("baseline".into(), opt(|r| r.baseline)),
                        Column::new("value_plus".into(), opt(|r| r.value_plus)),
                        Column::new("value_minus".into(), opt(|r| r.value_minus)),
                        Column::new("elasticity".into(), opt(|r| r.elasticity)),
                        Column::new("step".into(), rows.iter().map(|r| r.step).collect::<Vec<_>>()),
                    ],
                )?
            }
            SensitivityTable::Sobol(rows) => {
                let mut cols = vec![
                    Column::new("metric".into(), strings(rows.iter().map(|r| &r.metric))),
                    Column::new("param".into(), strings(rows.iter().map(|r| &r.param))),
                    Column::new(
                        "range_lo".into(),
                        rows.iter().map(|r| r.range_lo).collect::<Vec<_>>(),
                    ),
                    Column::new(
                        "range_hi".into(),
                        rows.iter().map(|r| r.range_hi).collect::<Vec<_>>(),
                    ),
                ];
                for (k, name) in SOBOL_INDICES.iter().enumerate() {
                    let v: Vec<Option<f64>> =
                        rows.iter().map(|r| r.indices.map(|x| x[k])).collect();
                    cols.push(Column::new((*name).into(), v));
                }
                cols.push(Column::new(
                    "rows_used".into(),
                    rows.iter().map(|r| r.rows_used).collect::<Vec<_>>(),
                ));
                cols.push(Column::new(
                    "rows_dropped".into(),
                    rows.iter().map(|r| r.rows_dropped).collect::<Vec<_>>(),
                ));
                cols.push(Column::new(
                    "samples".into(),
                    rows.iter().map(|r| r.samples).collect::<Vec<_>>(),
                ));
                cols.push(Column::new(
                    "confidence".into(),
                    rows.iter().map(|r| r.confidence).collect::<Vec<_>>(),
                ));
                DataFrame::new(rows.len(), cols)?
            }
        })
    }

    /// The table of results folder `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let df = read_table(dir, &Manifest::read(dir)?, SENSITIVITY)?;
        let text = |name: &str| -> Result<Vec<String>> {
            Ok(df.column(name)?.str()?.iter().map(|v| v.unwrap_or("").to_owned()).collect())
        };
        let opt = |name: &str| -> Result<Vec<Option<f64>>> {
            Ok(df.column(name)?.f64()?.iter().collect())
        };
        let float = |name: &str| -> Result<Vec<f64>> {
            Ok(opt(name)?.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
        };
        let count = |name: &str| -> Result<Vec<u64>> {
            Ok(df.column(name)?.u64()?.iter().map(|v| v.unwrap_or(0)).collect())
        };
        let (metric, param) = (text("metric")?, text("param")?);
        if df.schema().contains("elasticity") {
            let (b, p, m, e) =
                (opt("baseline")?, opt("value_plus")?, opt("value_minus")?, opt("elasticity")?);
            let step = float("step")?;
            let rows = (0..df.height())
                .map(|i| OatRow {
                    metric: metric[i].clone(),
                    param: param[i].clone(),
                    baseline: b[i],
                    value_plus: p[i],
                    value_minus: m[i],
                    elasticity: e[i],
                    step: step[i],
                })
                .collect();
            return Ok(SensitivityTable::Oat(rows));
        }
        let (lo, hi) = (float("range_lo")?, float("range_hi")?);
        let indices: Vec<Vec<Option<f64>>> =
            SOBOL_INDICES.iter().map(|n| opt(n)).collect::<Result<_>>()?;
        let (used, dropped, samples) =
            (count("rows_used")?, count("rows_dropped")?, count("samples")?);
        let confidence = float("confidence")?;
        let rows = (0..df.height())
            .map(|i| SobolRow {
                metric: metric[i].clone(),
                param: param[i].clone(),
                range_lo: lo[i],
                range_hi: hi[i],
                indices: (0..6)
                    .map(|k| indices[k][i])
                    .collect::<Option<Vec<f64>>>()
                    .map(|v| std::array::from_fn(|k| v[k])),
                rows_used: used[i],
                rows_dropped: dropped[i],
                samples: samples[i],
                confidence: confidence[i],
            })
            .collect();
        Ok(SensitivityTable::Sobol(rows))
    }
}

/// `values` as a column's strings.
fn strings<'a>(values: impl Iterator<Item = &'a String>) -> Vec<&'a str> {
    values.map(String::as_str).collect()
}
