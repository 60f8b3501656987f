//! The measurements phase (docs/model.md section 15): the model against the
//! study's measurements and, with `[calibrate]`, the fit of its parameters to them,
//! run before anything else, so that the rest of the study runs on the fitted
//! roller.
//!
//! The fit is `analysis::calibrate`'s from the baseline and a keyed Latin
//! hypercube of the box (the starts side by side on the pool, each sequential),
//! every evaluation by the sweep's route; its estimate is evaluated again by the
//! reference route. It writes `measurements.parquet`, `fit.parquet`, and with a fit
//! `calibration.parquet` and `fitted.toml`.

use std::collections::BTreeMap;

use analysis::calibrate::{Local, Uncertainty, fit_from, phi, uncertainty};
use analysis::design::LatinHypercube;
use rayon::prelude::*;
use results::layout::{CALIBRATION, FIT, FITTED, MEASUREMENTS};
use results::measured::{
    CalibrationSummary, CalibrationTable, ChannelRow, Day, Estimate, FitSeries, FitTable,
    MeasurementEntry, MeasurementsSummary, MeasurementsTable, ModePair, Start,
};
use results::writer::ResultsWriter;
use solver_core::Params;
use solver_core::exposure::{OperationRms, operation_rms};
use solver_core::predicted::Route;
use study_spec::Study;
use study_spec::measurement::{Calibrate, Kind};

use crate::error::{Error, Result};
use crate::measured::{Prepared, day_of, predict, residual_count, residuals, rms_log_error};

/// What the phase found and wrote.
pub struct Outcome {
    /// The fitted roller (none without `[calibrate]`).
    pub fitted: Option<Params>,
    /// The summary's `measurements` section.
    pub measurements: MeasurementsSummary,
    /// The summary's `calibration` section.
    pub calibration: Option<CalibrationSummary>,
    /// The files written, by name, with their digests.
    pub tables: BTreeMap<String, String>,
    /// The fit's covariance in `u` (`[calibrate]`'s order; zero rows and columns at
    /// a bound).
    pub covariance: Option<Vec<Vec<f64>>>,
    /// What the caller should say: a tolerance from the calibration that cannot
    /// draw a parameter the fit did not determine.
    pub warnings: Vec<String>,
}

impl Outcome {
    /// `study` as the rest of the run has it: the fitted roller as its baseline,
    /// and `[robust]`'s tolerance from the calibration given the fit's Cholesky
    /// factor.
    pub fn fitted_study(&self, mut study: Study) -> Study {
        if let Some(p) = self.fitted {
            study.base = p;
        }
        if let (Some(c), Some(r)) = (&self.covariance, study.robust.as_mut())
            && let Some(d) = r.calibrated.as_mut()
        {
            d.cholesky = analysis::calibrate::cholesky(c);
        }
        study
    }

    /// The fitted parameters by name, as the manifest keeps them (those
    /// `[calibrate]` names; none without a fit).
    pub fn fitted_by_name(&self) -> Option<BTreeMap<String, f64>> {
        Some(by_name(&self.calibration.as_ref()?.parameters))
    }
}

/// The estimates by name.
fn by_name(parameters: &[Estimate]) -> BTreeMap<String, f64> {
    parameters.iter().map(|e| (e.parameter.clone(), e.estimate)).collect()
}

/// The parameters of `study`'s baseline with the calibrated ones at `u`.
fn params_at(study: &Study, c: &Calibrate, u: &[f64]) -> Params {
    let mut p = study.base;
    for (q, &x) in c.parameters.iter().zip(u) {
        p.set(q.param, q.theta(x));
    }
    p
}

/// Compares `study`'s model with its `prepared` measurements and fits it where the
/// study says, writing the phase's files into `out`; with `earlier` (the fit of the
/// run being resumed), a fit that differs from it is refused before anything is
/// written.
pub fn run(
    study: &Study,
    prepared: &[Prepared],
    out: &ResultsWriter,
    pool: &rayon::ThreadPool,
    earlier: Option<&BTreeMap<String, f64>>,
) -> Result<Outcome> {
    let baseline = predict(study, &study.base, prepared, Route::Direct).map_err(|e| {
        Error::Inconsistent(format!(
            "the baseline roller cannot be compared with the measurements: {e}"
        ))
    })?;
    let fit = match &study.calibrate {
        None => None,
        Some(c) => Some(fit(study, c, prepared, pool)?),
    };
    if let (Some(e), Some(f)) = (earlier, &fit) {
        let now = by_name(&f.summary.parameters);
        let same = e.len() == now.len()
            && e.iter().zip(&now).all(|(a, b)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits());
        if !same {
            return Err(Error::Inconsistent(
                "the fit differs from the one the run being resumed made (a measured file changed?); use --force to start over".into(),
            ));
        }
    }
    let fitted = fit.as_ref().map(|f| f.params);
    let covariance = fit.as_ref().map(|f| f.covariance.clone());
    let fitted_predictions = match &fitted {
        None => None,
        Some(p) => Some(predict(study, p, prepared, Route::Direct).map_err(Error::Inconsistent)?),
    };
    let mut tables = BTreeMap::new();

    // fit.parquet: every compared point.
    let mut series = Vec::new();
    for (k, p) in prepared.iter().enumerate() {
        for (j, s) in p.series.iter().enumerate() {
            series.push(FitSeries {
                measurement: p.spec.name.clone(),
                channel: s.channel.map(|c| c.name().to_owned()),
                quantity: s.quantity.name(),
                x: s.x.clone(),
                measured: s.measured.clone(),
                baseline: baseline[k][j].clone(),
                fitted: fitted_predictions.as_ref().map(|f| f[k][j].clone()),
                used: s.used.clone(),
            });
        }
    }
    tables.insert(FIT.to_owned(), out.parquet(FIT, &mut FitTable { series }.frame()?)?);

    // measurements.parquet and the days.
    let rms_of = |p: &Params| -> Result<Vec<OperationRms>> {
        let model = solver_core::Model::new(*p).map_err(|e| Error::Inconsistent(e.to_string()))?;
        let modes: Vec<f64> = solver_core::modes::modes(&model)
            .map_err(|e| Error::Inconsistent(e.to_string()))?
            .iter()
            .map(|m| m.natural_hz)
            .collect();
        Ok(study
            .excitation
            .operations
            .iter()
            .map(|op| operation_rms(&model, op, p.h_s, &modes))
            .collect())
    };
    let base_rms = rms_of(&study.base)?;
    let fitted_rms = fitted.as_ref().map(rms_of).transpose()?;
    let level = |r: &OperationRms, c: solver_core::predicted::Channel| {
        [r.seat_z, r.seat_x, r.cab_pitch][c.index()]
    };
    let mut rows = Vec::new();
    for p in prepared {
        let Some(op) = p.spec.kind.operation() else { continue };
        for &(c, aw, vdv) in &p.levels {
            rows.push(ChannelRow {
                measurement: p.spec.name.clone(),
                channel: c.name().to_owned(),
                operation: study.operation_names[op].clone(),
                measured_aw: aw,
                measured_vdv: vdv,
                predicted_aw_baseline: level(&base_rms[op], c),
                predicted_aw_fitted: fitted_rms.as_ref().map(|f| level(&f[op], c)),
            });
        }
    }
    tables.insert(
        MEASUREMENTS.to_owned(),
        out.parquet(MEASUREMENTS, &mut MeasurementsTable { rows: rows.clone() }.frame()?)?,
    );
    let (measured_day, operations_without_records) = measured_day(study, prepared);
    let predicted = |r: &[OperationRms]| -> Option<Day> {
        (!r.is_empty())
            .then(|| day_of(study, &r.iter().map(|r| (r.seat_z, r.seat_x)).collect::<Vec<_>>()))
    };
    let measurements = MeasurementsSummary {
        definition: "per record channel: its weighted rms a_w^2 = (2 / N^2) sum over the FFT bins within [0.5, 80] Hz of |W|^2 |X_k|^2 and its VDV over its own duration; per spectrum channel: the trapezoid rule of |W|^2 S over its frequencies within [0.5, 80] Hz; beside section 13's a_w of the baseline (and the fitted roller) under the measurement's operation; a record's spectrum is Welch's (Hann, 50 % overlap, the mean of each segment removed, density) compared with the expectation of Welch's estimate for the model's spectrum, a spectrum with the model's spectrum at its frequencies, a transmissibility with |H_out / H_ref|, modes with the model's modes paired by least total cost |ln f_model - ln f| (+1 where the dominant coordinates differ); the points within 3 frequency steps of a running drum's line and measured values not above 0 are left out; the measured day from the first record of each operation with seat_z and seat_x, and the operations' hours".to_owned(),
        measurements: prepared
            .iter()
            .enumerate()
            .map(|(k, p)| MeasurementEntry {
                name: p.spec.name.clone(),
                kind: p.spec.kind.name().to_owned(),
                file: p.spec.file.display().to_string(),
                digest: p.digest.clone(),
                residuals: p.series.iter().map(|s| s.used.iter().filter(|&&u| u).count() as u64).sum(),
                rms_log_error_baseline: rms_log_error(p, &baseline[k]),
                rms_log_error_fitted: fitted_predictions.as_ref().and_then(|f| rms_log_error(p, &f[k])),
            })
            .collect(),
        channels: rows,
        measured_day,
        operations_without_records,
        predicted_day_baseline: predicted(&base_rms),
        predicted_day_fitted: fitted_rms.as_deref().and_then(predicted),
        modes: mode_pairs(prepared, &baseline, fitted_predictions.as_deref()),
    };

    let calibration = match (fit, &study.calibrate) {
        (Some(f), Some(c)) => {
            let table = CalibrationTable { rows: f.summary.parameters.clone() };
            tables.insert(CALIBRATION.to_owned(), out.parquet(CALIBRATION, &mut table.frame()?)?);
            let toml = fitted_toml(study, c, &f.summary.parameters);
            out.text(FITTED, &toml)?;
            tables.insert(FITTED.to_owned(), results::store::digest(toml.as_bytes()));
            Some(f.summary)
        }
        _ => None,
    };
    let mut warnings = Vec::new();
    if let (Some(c), Some(r)) = (&calibration, &study.robust)
        && r.calibrated.is_some()
    {
        let undrawn: Vec<&str> = c
            .parameters
            .iter()
            .filter(|e| !e.at_bound && e.sigma.is_none())
            .map(|e| e.parameter.as_str())
            .collect();
        if !undrawn.is_empty() {
            warnings.push(format!(
                "[robust]'s tolerance from the calibration does not draw {}: the fit gives no sigma for them ({}), so the statistics do not carry their uncertainty",
                undrawn.join(", "),
                c.words
            ));
        }
    }
    Ok(Outcome { fitted, measurements, calibration, tables, covariance, warnings })
}

/// Each measured mode beside the model's it is paired with, for the baseline and
/// the fitted roller.
fn mode_pairs(
    prepared: &[Prepared],
    baseline: &[Vec<Vec<f64>>],
    fitted: Option<&[Vec<Vec<f64>>]>,
) -> Vec<ModePair> {
    use crate::measured::Quantity;
    let mut out = Vec::new();
    for (k, p) in prepared.iter().enumerate() {
        let Some(hz) = p.series.iter().position(|s| s.quantity == Quantity::NaturalHz) else {
            continue;
        };
        let zeta = p.series.iter().position(|s| s.quantity == Quantity::Zeta);
        let s = &p.series[hz];
        for i in 0..s.x.len() {
            let dominant = solver_core::Dof::ALL[s.x[i] as usize].name().to_owned();
            let z = |v: &[Vec<f64>]| zeta.map(|j| v[j][i]);
            out.push(ModePair {
                measurement: p.spec.name.clone(),
                dominant,
                measured_hz: s.measured[i],
                baseline_hz: baseline[k][hz][i],
                fitted_hz: fitted.map(|f| f[k][hz][i]),
                measured_zeta: zeta.map(|j| p.series[j].measured[i]).filter(|v| v.is_finite()),
                baseline_zeta: z(&baseline[k]),
                fitted_zeta: fitted.and_then(|f| z(&f[k])),
            });
        }
    }
    out
}

/// The measured day: the first record of each operation with `seat_z` and `seat_x`
/// (else the operations without one).
fn measured_day(study: &Study, prepared: &[Prepared]) -> (Option<Day>, Vec<String>) {
    use solver_core::predicted::Channel;
    let per_op: Vec<Option<(f64, f64)>> = (0..study.excitation.operations.len())
        .map(|o| {
            prepared
                .iter()
                .filter(|p| matches!(p.spec.kind, Kind::Record { operation, .. } if operation == o))
                .find_map(|p| {
                    let of = |c: Channel| p.levels.iter().find(|l| l.0 == c).map(|l| l.1);
                    of(Channel::SeatZ).zip(of(Channel::SeatX))
                })
        })
        .collect();
    let without: Vec<String> = per_op
        .iter()
        .zip(&study.operation_names)
        .filter(|(v, _)| v.is_none())
        .map(|(_, n)| n.clone())
        .collect();
    if without.is_empty() && !per_op.is_empty() {
        (Some(day_of(study, &per_op.into_iter().flatten().collect::<Vec<_>>())), without)
    } else {
        (None, without)
    }
}

/// A fit and what the summary says of it.
struct Fit {
    params: Params,
    summary: CalibrationSummary,
    covariance: Vec<Vec<f64>>,
}

/// The fit of `c` to `prepared` (section 15.3).
fn fit(
    study: &Study,
    c: &Calibrate,
    prepared: &[Prepared],
    pool: &rayon::ThreadPool,
) -> Result<Fit> {
    let p = c.parameters.len();
    let bounds: Vec<(f64, f64)> = c.parameters.iter().map(|q| (q.u(q.lo), q.u(q.hi))).collect();
    let n = residual_count(prepared);
    if n <= p {
        return Err(Error::Inconsistent(format!(
            "the measurements give {n} points to fit {p} parameters: a fit needs more points than parameters (widen the bands, add measurements, or fit fewer parameters)"
        )));
    }
    let res = |u: &[f64]| -> Option<Vec<f64>> {
        let params = params_at(study, c, u);
        predict(study, &params, prepared, Route::Direct).ok().map(|pred| residuals(prepared, &pred))
    };
    // The baseline, then the keyed hypercube's points.
    let mut starts: Vec<Vec<f64>> =
        vec![c.parameters.iter().map(|q| q.u(study.base.get(q.param))).collect()];
    if c.starts > 1 {
        let lhs = LatinHypercube::new(c.starts as u64 - 1, p, c.seed)
            .map_err(|e| Error::Inconsistent(e.to_string()))?;
        for i in 0..c.starts as u64 - 1 {
            let mut unit = vec![0.0; p];
            lhs.point(i, &mut unit);
            starts.push(unit.iter().zip(&bounds).map(|(t, (lo, hi))| lo + t * (hi - lo)).collect());
        }
    }
    let locals: Vec<Option<Local>> = pool.install(|| {
        starts.par_iter().map(|s| fit_from(s, &bounds, c.max_evaluations, &res)).collect()
    });
    let best = locals
        .iter()
        .enumerate()
        .filter_map(|(k, l)| l.as_ref().map(|l| (k, l)))
        .min_by(|a, b| a.1.phi.total_cmp(&b.1.phi))
        .ok_or_else(|| Error::Inconsistent("no start of the fit could be evaluated: the roller is no roller anywhere in the ranges".into()))?;
    let (best_k, best) = (best.0, best.1.clone());
    let r = res(&best.u)
        .ok_or_else(|| Error::Inconsistent("the estimate cannot be evaluated".into()))?;
    // Where a step of the Jacobian cannot be evaluated, no sigma (said in words).
    let (unc, jacobian_failed) = match uncertainty(&best.u, &bounds, &r, &res) {
        Some(u) => (u, false),
        None => (Uncertainty::unknown(&best.u, &bounds), true),
    };
    let params = params_at(study, c, &best.u);
    // The estimate by the reference route.
    let reference_deviation =
        predict(study, &params, prepared, Route::StateSpace).ok().and_then(|reference| {
            let r_ref = residuals(prepared, &reference);
            let scale = r.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
            let d = r.iter().zip(&r_ref).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
            d.is_finite().then_some(d)
        });
    let phi_start = locals[0].as_ref().map(|l| l.phi_start);
    let names: Vec<String> = c.parameters.iter().map(|q| q.param.name().to_owned()).collect();
    let parameters = estimates(c, &starts[best_k], &best.u, &unc);
    let (not_identifiable, mut words) = not_identifiable(&names, &unc, c);
    if jacobian_failed {
        words = "the uncertainty could not be computed: a step of its Jacobian gives a roller that cannot be evaluated".to_owned();
    }
    let correlation = names
        .iter()
        .enumerate()
        .map(|(i, a)| {
            (
                a.clone(),
                names.iter().enumerate().map(|(j, b)| (b.clone(), unc.correlation[i][j])).collect(),
            )
        })
        .collect();
    let evaluations = locals.iter().flatten().map(|l| l.evaluations as u64).sum::<u64>()
        + unc.evaluations as u64
        + 1;
    let summary = CalibrationSummary {
        definition: format!(
            "Phi = (1/2) sum r^2 over {} residuals sqrt(w_m) (ln measured - ln predicted), minimised within the ranges by MPFIT's bounded Levenberg-Marquardt method (the rmpfit crate) from the baseline and {} further starts (a Latin hypercube of the box, seed {}), at most {} evaluations a start, each by the sweep's route; the estimate the start of least Phi, evaluated again by the reference route (the state-space transfers, the reference modes); s^2 = 2 Phi / (N - p), C = s^2 (J^T J)^-1 with J by central differences of 1e-5 in u (ln theta for a log parameter), sigma_j = sqrt(C_jj) (relative for a log parameter), 95 % intervals theta exp(+-1.96 sigma) (log) or theta +- 1.96 sigma; a parameter within 1e-6 of an end of its range (in u) is at the bound, with no interval; a pair with |rho| > 0.95, or a parameter with the largest share of an eigenvector of J^T J below 1e-10 of the largest eigenvalue, is not identifiable. The residuals are taken as independent, which a Welch spectrum's neighbouring points are not: treat the intervals as indicative",
            r.len(),
            c.starts - 1,
            c.seed,
            c.max_evaluations
        ),
        phi_start,
        phi: phi(&r),
        residuals: residual_count(prepared) as u64,
        evaluations,
        converged: best.converged,
        starts: locals
            .iter()
            .zip(&starts)
            .map(|(l, s)| {
                let theta = |u: &[f64]| {
                    c.parameters.iter().zip(u).map(|(q, &x)| q.theta(x)).collect::<Vec<f64>>()
                };
                match l {
                    Some(l) => Start {
                        from: theta(&l.start),
                        to: theta(&l.u),
                        phi: Some(l.phi),
                        evaluations: l.evaluations as u64,
                        converged: l.converged,
                        stopped: l.stopped.clone(),
                    },
                    None => Start {
                        from: theta(s),
                        to: theta(s),
                        phi: None,
                        evaluations: 1,
                        converged: false,
                        stopped: "the roller at the start cannot be evaluated".into(),
                    },
                }
            })
            .collect(),
        parameters,
        correlation,
        not_identifiable,
        words,
        reference_deviation,
    };
    Ok(Fit { params, summary, covariance: unc.covariance })
}

/// The rows of `calibration.parquet`.
fn estimates(c: &Calibrate, start: &[f64], u: &[f64], unc: &Uncertainty) -> Vec<Estimate> {
    c.parameters
        .iter()
        .enumerate()
        .map(|(j, q)| {
            let theta = q.theta(u[j]);
            let sigma = unc.sigma[j];
            let ci = sigma.map(|s| {
                if q.log {
                    (theta * (-1.96 * s).exp(), theta * (1.96 * s).exp())
                } else {
                    (theta - 1.96 * s, theta + 1.96 * s)
                }
            });
            Estimate {
                parameter: q.param.name().to_owned(),
                lo: q.lo,
                hi: q.hi,
                log: q.log,
                start: q.theta(start[j].clamp(q.u(q.lo), q.u(q.hi))),
                estimate: theta,
                sigma,
                ci_low: ci.map(|c| c.0),
                ci_high: ci.map(|c| c.1),
                at_bound: unc.at_bound[j],
                identifiable: unc.identifiable(j),
            }
        })
        .collect()
}

/// The parameters and pairs the measurements do not determine, as names and in
/// words ("only k_s / m_s is determined by these measurements").
fn not_identifiable(
    names: &[String],
    unc: &Uncertainty,
    c: &Calibrate,
) -> (Vec<Vec<String>>, String) {
    let mut lists = Vec::new();
    let mut words = Vec::new();
    for &(a, b) in &unc.correlated {
        let rho = unc.correlation[a][b].unwrap_or(0.0);
        let both_log = c.parameters[a].log && c.parameters[b].log;
        let combination = match (both_log, rho > 0.0) {
            (true, true) => format!("{} / {}", names[a], names[b]),
            (true, false) => format!("{} * {}", names[a], names[b]),
            (false, true) => format!("{} - {}", names[a], names[b]),
            (false, false) => format!("{} + {}", names[a], names[b]),
        };
        lists.push(vec![names[a].clone(), names[b].clone()]);
        words.push(format!(
            "only {combination} is determined by these measurements (rho = {rho:.3})"
        ));
    }
    for &j in &unc.weak {
        if !lists.iter().any(|l| l.contains(&names[j])) {
            lists.push(vec![names[j].clone()]);
            words.push(format!(
                "{} is not determined by these measurements (J^T J is singular along it)",
                names[j]
            ));
        }
    }
    let words = if words.is_empty() {
        "every parameter not at a bound is determined by these measurements".to_owned()
    } else {
        words.join("; ")
    };
    (lists, words)
}

/// `fitted.toml`: the estimates as a `[model.params]` block, each with its interval.
fn fitted_toml(study: &Study, c: &Calibrate, rows: &[Estimate]) -> String {
    let mut s = format!(
        "# The parameters cabsweep fitted to the measurements of study {:?} (calibration.parquet),\n# each estimate to every digit, its 95 % interval beside it. For the next study: this\n# block as its [model.params], or these lines added to the one it has (a TOML table\n# appears once).\n[model.params]\n",
        study.name
    );
    for (q, e) in c.parameters.iter().zip(rows) {
        let note = match (e.ci_low, e.ci_high, e.at_bound) {
            (_, _, true) => "at the bound of its range: no interval".to_owned(),
            (Some(lo), Some(hi), _) => format!("95 % interval {lo:.6e} .. {hi:.6e}"),
            _ => "not determined by the measurements: no interval".to_owned(),
        };
        s.push_str(&format!("{} = {:?}   # {note}\n", q.param.name(), e.estimate));
    }
    s
}
