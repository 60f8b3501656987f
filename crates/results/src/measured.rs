//! The model against the user's measurements (docs/model.md section 15): the
//! tables `measurements.parquet` ([`MeasurementsTable`]), `fit.parquet`
//! ([`FitTable`]) and `calibration.parquet` ([`CalibrationTable`]), and the
//! summary's `measurements` and `calibration` sections.

use std::collections::BTreeMap;

use polars::prelude::{Column, DataFrame};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// `measurements.parquet`: per record or spectrum channel, its measured weighted
/// rms (and a record's VDV) beside the model's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeasurementsTable {
    /// The rows, in the study's order of measurements and their channels.
    pub rows: Vec<ChannelRow>,
}

/// One row of [`MeasurementsTable`] (and of the summary's `measurements.channels`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelRow {
    /// The measurement.
    pub measurement: String,
    /// The channel (`seat_z`, `seat_x`, `cab_pitch`).
    pub channel: String,
    /// The operation it was taken in.
    pub operation: String,
    /// Its weighted rms, m/s^2 (rad/s^2 for the pitch).
    pub measured_aw: f64,
    /// A record's VDV over its own duration, m/s^1.75 (none for a spectrum).
    pub measured_vdv: Option<f64>,
    /// Section 13's weighted rms of the baseline under the operation.
    pub predicted_aw_baseline: f64,
    /// The same of the fitted roller (none without a fit).
    pub predicted_aw_fitted: Option<f64>,
}

impl MeasurementsTable {
    /// The table.
    pub fn frame(&self) -> Result<DataFrame> {
        let r = &self.rows;
        let text = |f: fn(&ChannelRow) -> &str| r.iter().map(f).collect::<Vec<&str>>();
        let cols = vec![
            Column::new("measurement".into(), text(|x| &x.measurement)),
            Column::new("channel".into(), text(|x| &x.channel)),
            Column::new("operation".into(), text(|x| &x.operation)),
            Column::new(
                "measured_aw".into(),
                r.iter().map(|x| x.measured_aw).collect::<Vec<f64>>(),
            ),
            Column::new(
                "measured_vdv".into(),
                r.iter().map(|x| x.measured_vdv).collect::<Vec<Option<f64>>>(),
            ),
            Column::new(
                "predicted_aw_baseline".into(),
                r.iter().map(|x| x.predicted_aw_baseline).collect::<Vec<f64>>(),
            ),
            Column::new(
                "predicted_aw_fitted".into(),
                r.iter().map(|x| x.predicted_aw_fitted).collect::<Vec<Option<f64>>>(),
            ),
        ];
        Ok(DataFrame::new(r.len(), cols)?)
    }
}

/// `fit.parquet`, in long format: every point of every measurement compared, with
/// the model's value at it for the baseline and the fitted roller: what a plot of
/// model against measurement needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FitTable {
    /// The series, in the study's order of measurements.
    pub series: Vec<FitSeries>,
}

/// One measurement's (or record channel's) points of [`FitTable`].
#[derive(Clone, Debug, PartialEq)]
pub struct FitSeries {
    /// The measurement.
    pub measurement: String,
    /// The channel (none for a transmissibility or modes).
    pub channel: Option<String>,
    /// `psd`, `magnitude`, `natural_hz` or `zeta`.
    pub quantity: &'static str,
    /// Hz, or a mode's dominant coordinate index.
    pub x: Vec<f64>,
    /// The measured value (a record's: its Welch PSD).
    pub measured: Vec<f64>,
    /// The baseline's prediction.
    pub baseline: Vec<f64>,
    /// The fitted roller's (none without a fit).
    pub fitted: Option<Vec<f64>>,
    /// Whether the point is a residual of the fit (in the band, away from a running
    /// drum's line, measured above 0).
    pub used: Vec<bool>,
}

impl FitTable {
    /// The `fit.parquet` of results folder `dir` (its series in order), read through
    /// its digest; `None` for a folder without.
    pub fn read(dir: &std::path::Path) -> Result<Option<Self>> {
        let m = crate::manifest::Manifest::read(dir)?;
        if !m.tables.contains_key(crate::layout::FIT) {
            return Ok(None);
        }
        let df = crate::store::read_table(dir, &m, crate::layout::FIT)?;
        let text = |name: &str| -> Result<Vec<Option<String>>> {
            Ok(df.column(name)?.str()?.iter().map(|v| v.map(str::to_owned)).collect())
        };
        let float = |name: &str| -> Result<Vec<Option<f64>>> {
            Ok(df.column(name)?.f64()?.iter().collect())
        };
        let (meas, chan, quantity) = (text("measurement")?, text("channel")?, text("quantity")?);
        let (x, measured, baseline, fitted) =
            (float("x")?, float("measured")?, float("baseline")?, float("fitted")?);
        let used: Vec<bool> =
            df.column("used")?.bool()?.iter().map(|v| v.unwrap_or(false)).collect();
        let mut series: Vec<FitSeries> = Vec::new();
        for i in 0..df.height() {
            let q = match quantity[i].as_deref() {
                Some("psd") => "psd",
                Some("magnitude") => "magnitude",
                Some("natural_hz") => "natural_hz",
                _ => "zeta",
            };
            let same = series.last().is_some_and(|s| {
                Some(&s.measurement) == meas[i].as_ref() && s.channel == chan[i] && s.quantity == q
            });
            if !same {
                series.push(FitSeries {
                    measurement: meas[i].clone().unwrap_or_default(),
                    channel: chan[i].clone(),
                    quantity: q,
                    x: Vec::new(),
                    measured: Vec::new(),
                    baseline: Vec::new(),
                    fitted: fitted[i].map(|_| Vec::new()),
                    used: Vec::new(),
                });
            }
            let s = series.last_mut().expect("pushed above");
            s.x.push(x[i].unwrap_or(f64::NAN));
            s.measured.push(measured[i].unwrap_or(f64::NAN));
            s.baseline.push(baseline[i].unwrap_or(f64::NAN));
            if let Some(f) = s.fitted.as_mut() {
                f.push(fitted[i].unwrap_or(f64::NAN));
            }
            s.used.push(used[i]);
        }
        Ok(Some(Self { series }))
    }

    /// The table.
    pub fn frame(&self) -> Result<DataFrame> {
        let (mut m, mut c, mut q) = (Vec::new(), Vec::new(), Vec::new());
        let (mut x, mut meas, mut base, mut fit, mut used) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for s in &self.series {
            let n = s.x.len();
            m.extend(std::iter::repeat_n(s.measurement.as_str(), n));
            c.extend(std::iter::repeat_n(s.channel.as_deref(), n));
            q.extend(std::iter::repeat_n(s.quantity, n));
            x.extend_from_slice(&s.x);
            meas.extend_from_slice(&s.measured);
            base.extend_from_slice(&s.baseline);
            match &s.fitted {
                Some(f) => fit.extend(f.iter().map(|&v| Some(v))),
                None => fit.extend(std::iter::repeat_n(None, n)),
            }
            used.extend_from_slice(&s.used);
        }
        let rows = x.len();
        let cols = vec![
            Column::new("measurement".into(), m),
            Column::new("channel".into(), c),
            Column::new("quantity".into(), q),
            Column::new("x".into(), x),
            Column::new("measured".into(), meas),
            Column::new("baseline".into(), base),
            Column::new("fitted".into(), fit),
            Column::new("used".into(), used),
        ];
        Ok(DataFrame::new(rows, cols)?)
    }
}

/// `calibration.parquet`: per calibrated parameter, its range, start, estimate and
/// interval (and the summary's `calibration.parameters`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CalibrationTable {
    /// The rows, in `[calibrate]`'s order.
    pub rows: Vec<Estimate>,
}

/// One calibrated parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimate {
    /// The parameter.
    pub parameter: String,
    /// Its range's bottom.
    pub lo: f64,
    /// Its range's top.
    pub hi: f64,
    /// Varied in `ln`.
    pub log: bool,
    /// The start the estimate came from (the baseline's value for start 0).
    pub start: f64,
    /// The estimate.
    pub estimate: f64,
    /// Its standard error in `u` (relative for a log parameter; none at a bound or
    /// where the measurements do not determine it).
    pub sigma: Option<f64>,
    /// The 95 % interval's bottom.
    pub ci_low: Option<f64>,
    /// Its top.
    pub ci_high: Option<f64>,
    /// Within 1e-6 of an end of its range (in `u`).
    pub at_bound: bool,
    /// Whether the measurements determine it (none at a bound).
    pub identifiable: Option<bool>,
}

impl CalibrationTable {
    /// The table.
    pub fn frame(&self) -> Result<DataFrame> {
        let r = &self.rows;
        let f = |g: fn(&Estimate) -> f64| r.iter().map(g).collect::<Vec<f64>>();
        let o = |g: fn(&Estimate) -> Option<f64>| r.iter().map(g).collect::<Vec<Option<f64>>>();
        let cols = vec![
            Column::new(
                "parameter".into(),
                r.iter().map(|x| x.parameter.as_str()).collect::<Vec<_>>(),
            ),
            Column::new("lo".into(), f(|x| x.lo)),
            Column::new("hi".into(), f(|x| x.hi)),
            Column::new("start".into(), f(|x| x.start)),
            Column::new("estimate".into(), f(|x| x.estimate)),
            Column::new("sigma".into(), o(|x| x.sigma)),
            Column::new("ci_low".into(), o(|x| x.ci_low)),
            Column::new("ci_high".into(), o(|x| x.ci_high)),
            Column::new("at_bound".into(), r.iter().map(|x| x.at_bound).collect::<Vec<bool>>()),
            Column::new(
                "identifiable".into(),
                r.iter().map(|x| x.identifiable).collect::<Vec<Option<bool>>>(),
            ),
        ];
        Ok(DataFrame::new(r.len(), cols)?)
    }
}

/// A driver's day formed from weighted rms values (section 13).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Day {
    /// `A_z(8)`, m/s^2.
    pub a8_z: f64,
    /// `A_x(8)`, m/s^2.
    pub a8_x: f64,
    /// `A(8)`, m/s^2.
    pub a8: f64,
    /// The estimated VDV of the vertical, m/s^1.75.
    pub vdv_z: f64,
    /// The same fore and aft.
    pub vdv_x: f64,
}

/// The summary's `measurements` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementsSummary {
    /// How each is compared, in words.
    pub definition: String,
    /// Per measurement: its name, kind, file and the points compared (residuals).
    pub measurements: Vec<MeasurementEntry>,
    /// Per record or spectrum channel: measured and predicted weighted rms.
    pub channels: Vec<ChannelRow>,
    /// The measured day, from the records' a_w and their operations' hours, when
    /// every operation has a record of `seat_z` and `seat_x`.
    pub measured_day: Option<Day>,
    /// The operations that have no such record (the day is then not formed).
    pub operations_without_records: Vec<String>,
    /// The baseline's predicted day.
    pub predicted_day_baseline: Option<Day>,
    /// The fitted roller's (none without a fit).
    pub predicted_day_fitted: Option<Day>,
    /// Each measured mode beside the model's mode it is paired with.
    #[serde(default)]
    pub modes: Vec<ModePair>,
}

/// A measured mode and the model's it is paired with (docs/model.md section 15.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModePair {
    /// The measurement.
    pub measurement: String,
    /// Its dominant coordinate, as measured.
    pub dominant: String,
    /// Measured natural frequency, Hz.
    pub measured_hz: f64,
    /// The baseline's paired mode, Hz.
    pub baseline_hz: f64,
    /// The fitted roller's (none without a fit).
    pub fitted_hz: Option<f64>,
    /// Measured damping ratio, if measured.
    pub measured_zeta: Option<f64>,
    /// The baseline's.
    pub baseline_zeta: Option<f64>,
    /// The fitted roller's.
    pub fitted_zeta: Option<f64>,
}

/// One measurement as the summary lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementEntry {
    /// Its name.
    pub name: String,
    /// `record`, `spectrum`, `transmissibility` or `modes`.
    pub kind: String,
    /// Its file as the study names it.
    pub file: String,
    /// The digest of the file's bytes.
    pub digest: String,
    /// Its points that are residuals of a fit.
    pub residuals: u64,
    /// The rms of its residuals `ln measured - ln predicted` (unweighted) for the
    /// baseline (none where a prediction is not above 0).
    pub rms_log_error_baseline: Option<f64>,
    /// The same for the fitted roller.
    pub rms_log_error_fitted: Option<f64>,
}

/// The summary's `calibration` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSummary {
    /// The method and the uncertainty, in words.
    pub definition: String,
    /// `Phi` at the baseline (none where the baseline cannot be compared).
    pub phi_start: Option<f64>,
    /// `Phi` at the estimate.
    pub phi: f64,
    /// `N`, the residuals.
    pub residuals: u64,
    /// Evaluations of the residuals over every start and the uncertainty's Jacobian.
    pub evaluations: u64,
    /// Whether the start of least `Phi` stopped on a convergence test.
    pub converged: bool,
    /// The starts: where each began and ended (in the parameters' values), its
    /// `Phi` and whether it converged.
    pub starts: Vec<Start>,
    /// The estimates.
    pub parameters: Vec<Estimate>,
    /// `rho_ij` by name (none where either has no sigma).
    pub correlation: BTreeMap<String, BTreeMap<String, Option<f64>>>,
    /// The parameters (or pairs of them) these measurements do not determine.
    pub not_identifiable: Vec<Vec<String>>,
    /// The same in words.
    pub words: String,
    /// The largest deviation of the reference route's residuals from the sweep's at
    /// the estimate, relative to the largest residual (none where the reference
    /// route cannot evaluate it).
    pub reference_deviation: Option<f64>,
}

/// One start of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Where it began, by parameter.
    pub from: Vec<f64>,
    /// Where it ended.
    pub to: Vec<f64>,
    /// `Phi` at the end (none where the start cannot be evaluated).
    pub phi: Option<f64>,
    /// Evaluations it took.
    pub evaluations: u64,
    /// Whether it converged, and why it stopped.
    pub converged: bool,
    /// Why it stopped, in words.
    pub stopped: String,
}
