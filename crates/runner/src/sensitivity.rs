//! `[sensitivity]`: the design of a one-at-a-time or Sobol analysis (evaluated by
//! the driver like any other phase, into `sensitivity-evaluations/`), and the
//! streaming pass over those parts that gives the `sensitivity.parquet` table and
//! the summary section. The pass reads one part at a time, in evaluation order, so
//! its memory does not depend on the number of evaluations, and its result does not
//! depend on how they were chunked, sharded or threaded.

use crate::error::{Context, Result, fail};
use polars::prelude::DataFrame;
use rayon::prelude::*;
use results::schema::{MetricColumn, OK, Record, Schema, metric_columns};
use results::store::{Source, check_tiling, read_source};
use results::summary::{
    EvaluationFailure, OatSummary, SensitivitySummary, SobolIndex, SobolMetric, SobolSummary,
};
use results::tables::{OatRow, SensitivityTable, SobolRow};
use solver_core::Param;
use std::collections::BTreeMap;
use study_spec::{Sensitivity, SobolInput, Study};

use crate::design::{Design, OatDesign, SaltelliDesign};

/// Failed evaluations listed in the summary (all are counted).
const FAILURES_LISTED: usize = 10;

/// The evaluations a study's analysis needs, and the table they are stored in.
pub struct Plan {
    /// The design.
    pub design: Box<dyn Design>,
    /// The layout of its parts.
    pub schema: Schema,
}

/// The plan of the study's `[sensitivity]`, if it has one.
pub fn plan(study: &Study) -> Result<Option<Plan>> {
    Ok(match &study.sensitivity {
        None => None,
        Some(Sensitivity::Oat { step, params }) => Some(Plan {
            design: Box::new(OatDesign::new(study.base, params, *step)),
            schema: Schema::sensitivity(params, metric_columns(study)),
        }),
        Some(Sensitivity::Sobol { inputs, metrics, samples, .. }) => {
            let cols: Vec<MetricColumn> =
                metric_columns(study).into_iter().filter(|c| metrics.contains(&c.metric)).collect();
            let varied: Vec<Param> = inputs.iter().map(|i| i.param).collect();
            Some(Plan {
                design: Box::new(SaltelliDesign::new(study.base, inputs, *samples)?),
                schema: Schema::sensitivity(&varied, cols),
            })
        }
    })
}

/// The outcome of an analysis: the table for `sensitivity.parquet` and the summary.
pub struct Analysis {
    /// One row per (metric column, parameter).
    pub table: SensitivityTable,
    /// The `sensitivity` section of `summary.json`.
    pub summary: SensitivitySummary,
    /// Evaluations that failed.
    pub failed: u64,
}

/// The failed evaluations: how many, and the first [`FAILURES_LISTED`] as summary
/// entries.
#[derive(Default)]
struct Failures {
    count: u64,
    listed: Vec<EvaluationFailure>,
}

impl Failures {
    fn note(&mut self, schema: &Schema, r: &Record, what: impl FnOnce() -> String) {
        if r.is_ok() {
            return;
        }
        self.count += 1;
        if self.listed.len() < FAILURES_LISTED {
            let params =
                schema.design.iter().cloned().zip(r.design_values.iter().copied()).collect();
            self.listed.push(EvaluationFailure {
                eval_id: r.id,
                evaluation: what(),
                params,
                status: r.status.clone(),
            });
        }
    }
}

/// Runs the streaming pass of the study's analysis over its evaluations `sources`
/// (in id order, covering the whole design); `None` when it has no `[sensitivity]`.
pub fn analyse(
    study: &Study,
    sources: &[Source],
    pool: &rayon::ThreadPool,
) -> Result<Option<Analysis>> {
    let Some(plan) = plan(study)? else { return Ok(None) };
    let analysis = match study.sensitivity.as_ref().expect("a plan means an analysis") {
        Sensitivity::Oat { step, params } => oat(study, &plan.schema, sources, *step, params)?,
        Sensitivity::Sobol { inputs, samples, bootstrap, confidence, seed, .. } => {
            let o = SobolOptions {
                samples: *samples,
                bootstrap: *bootstrap as u64,
                confidence: *confidence,
                seed: *seed,
            };
            sobol(study, &plan.schema, sources, inputs, o, pool)?
        }
    };
    Ok(Some(analysis))
}

/// Reads `sources` part by part, in id order, checking that they are consecutive
/// from 0 and number `total`; `columns`: the columns to read (all when `None`).
fn for_each_part(
    sources: &[Source],
    total: u64,
    columns: Option<Vec<String>>,
    mut each: impl FnMut(&Source, DataFrame) -> Result<()>,
) -> Result<()> {
    check_tiling(sources, 0..total, "sensitivity evaluations")?;
    for s in sources {
        let df = read_source(s, columns.clone())?;
        if df.height() as u64 != s.part.rows {
            fail!(
                Inconsistent,
                "{}: {} rows, the manifest says {}",
                s.path.display(),
                df.height(),
                s.part.rows
            );
        }
        each(s, df).with_context(|| format!("reading {}", s.path.display()))?;
    }
    Ok(())
}

/// Elasticities of every metric column to each of `params` at the baseline.
fn oat(
    study: &Study,
    schema: &Schema,
    sources: &[Source],
    step: f64,
    params: &[Param],
) -> Result<Analysis> {
    // 1 + 2 p evaluations (45 at most): the pass keeps them all.
    let mut records = Vec::new();
    let total = 1 + 2 * params.len() as u64;
    for_each_part(sources, total, None, |_, df| {
        for i in 0..df.height() {
            records.push(schema.record(&df, i, &study.base)?);
        }
        Ok(())
    })?;
    let columns = &schema.metrics;
    let (base, varied) = records.split_first().expect("the baseline is evaluated");
    let mut rows = Vec::new();
    let mut elasticities = BTreeMap::new();
    for (j, c) in columns.iter().enumerate() {
        let mut by_param = BTreeMap::new();
        for (k, &p) in params.iter().enumerate() {
            let (rp, rm) = (&varied[2 * k], &varied[2 * k + 1]);
            let (f0, fp, fm) = (base.values[j], rp.values[j], rm.values[j]);
            let e = match (f0, fp, fm) {
                (Some(f0), Some(fp), Some(fm)) => analysis::oat::elasticity(fp, fm, f0, step),
                _ => None,
            };
            rows.push(OatRow {
                metric: c.name.clone(),
                param: p.name().to_owned(),
                baseline: f0,
                value_plus: fp,
                value_minus: fm,
                elasticity: e,
                step,
            });
            by_param.insert(p.name().to_owned(), e.filter(|e| e.is_finite()));
        }
        elasticities.insert(c.name.clone(), by_param);
    }
    let what = |k: usize| {
        if k == 0 {
            "baseline".to_owned()
        } else {
            let sign = if k % 2 == 1 { '+' } else { '-' };
            format!("{} x (1 {sign} {step})", params[(k - 1) / 2].name())
        }
    };
    let mut failures = Failures::default();
    for (k, r) in records.iter().enumerate() {
        failures.note(schema, r, || what(k));
    }
    let (failed, listed) = (failures.count, failures.listed);
    let summary = SensitivitySummary::Oat(OatSummary {
        definition: "elasticity d ln(metric) / d ln(param) at the baseline, central differences: (ln f(p (1 + step)) - ln f(p (1 - step))) / (ln(1 + step) - ln(1 - step))".to_owned(),
        step,
        evaluations: records.len() as u64,
        failed,
        failures: listed,
        elasticities,
    });
    Ok(Analysis { table: SensitivityTable::Oat(rows), summary, failed })
}

/// Settings of a Sobol analysis.
#[derive(Clone, Copy)]
struct SobolOptions {
    samples: u64,
    bootstrap: u64,
    confidence: f64,
    seed: u64,
}

/// First-order and total indices of the schema's metric columns over `inputs`, by
/// Jansen's estimators with a Poisson bootstrap, accumulated row by row; the
/// resamples are shared among the pool's threads (each resample summed in row order,
/// so the result does not depend on the thread count).
fn sobol(
    study: &Study,
    schema: &Schema,
    sources: &[Source],
    inputs: &[SobolInput],
    o: SobolOptions,
    pool: &rayon::ThreadPool,
) -> Result<Analysis> {
    let (d, columns) = (inputs.len(), &schema.metrics);
    let (w, outputs) = (d + 2, columns.len());
    let threads = pool.current_num_threads().max(1) as u64;
    let mut accs: Vec<analysis::Jansen> = (0..threads)
        .map(|t| {
            let range = o.bootstrap * t / threads..o.bootstrap * (t + 1) / threads;
            analysis::Jansen::with_resamples(d, outputs, t == 0, range, o.seed)
        })
        .collect();
    let mut failures = Failures::default();
    // The row being filled (its values output-major, NaN for a failure) and the
    // complete rows of the current part.
    let mut row = vec![f64::NAN; outputs * w];
    let mut rows: Vec<(u64, Vec<f64>)> = Vec::new();
    // Only the ids, statuses and analysed metrics are read; a failed evaluation's
    // row is read whole, for the summary.
    let mut wanted = vec!["eval_id".to_owned(), "status".to_owned()];
    wanted.extend(columns.iter().map(|c| c.name.clone()));
    for_each_part(sources, o.samples * w as u64, Some(wanted), |source, df| {
        let ids = df.column("eval_id")?.u64()?;
        let status = df.column("status")?.str()?;
        let values = columns
            .iter()
            .map(|c| Ok(df.column(&c.name)?.f64()?.clone()))
            .collect::<Result<Vec<_>>>()?;
        let mut whole: Option<DataFrame> = None;
        for i in 0..df.height() {
            let id = ids.get(i).unwrap_or(u64::MAX);
            let (j, slot) = (id / w as u64, (id % w as u64) as usize);
            if status.get(i) != Some(OK) {
                if failures.listed.len() < FAILURES_LISTED {
                    if whole.is_none() {
                        whole = Some(read_source(source, None)?);
                    }
                    let df = whole.as_ref().expect("just read");
                    let r = schema.record(df, i, &study.base)?;
                    failures.note(schema, &r, || format!("design row {j} slot {slot}"));
                } else {
                    failures.count += 1;
                }
            }
            for (k, v) in values.iter().enumerate() {
                row[k * w + slot] = v.get(i).unwrap_or(f64::NAN);
            }
            if slot == w - 1 {
                rows.push((j, std::mem::replace(&mut row, vec![f64::NAN; outputs * w])));
            }
        }
        pool.install(|| {
            accs.par_iter_mut().for_each(|acc| {
                for (j, v) in &rows {
                    acc.push(*j, v);
                }
            });
        });
        rows.clear();
        Ok(())
    })?;
    let estimates = analysis::Jansen::estimate(&accs, o.confidence);

    let mut rows = Vec::new();
    let mut by_metric = BTreeMap::new();
    for (k, (c, e)) in columns.iter().zip(&estimates).enumerate() {
        let (rows_used, rows_dropped) = accs[0].rows(k);
        let mut entries = BTreeMap::new();
        for (i, input) in inputs.iter().enumerate() {
            let v = e.as_ref().map(|e| {
                [
                    e.first[i],
                    e.first_ci[i].0,
                    e.first_ci[i].1,
                    e.total[i],
                    e.total_ci[i].0,
                    e.total_ci[i].1,
                ]
            });
            rows.push(SobolRow {
                metric: c.name.clone(),
                param: input.param.name().to_owned(),
                range_lo: input.lo,
                range_hi: input.hi,
                indices: v,
                rows_used,
                rows_dropped,
                samples: o.samples,
                confidence: o.confidence,
            });
            // JSON has no NaN: a metric without variance has no indices.
            let index = v.filter(|v| v.iter().all(|x| x.is_finite())).map(|v| SobolIndex {
                first: v[0],
                first_ci: [v[1], v[2]],
                total: v[3],
                total_ci: [v[4], v[5]],
            });
            entries.insert(input.param.name().to_owned(), index);
        }
        by_metric.insert(
            c.name.clone(),
            SobolMetric {
                rows_used,
                rows_dropped,
                variance: e.as_ref().map(|e| e.variance).filter(|v| v.is_finite()),
                indices: entries,
            },
        );
    }
    let ranges = inputs.iter().map(|i| (i.param.name().to_owned(), [i.lo, i.hi])).collect();
    let summary = SensitivitySummary::Sobol(SobolSummary {
        definition: "first-order and total Sobol indices, Jansen estimators over a Saltelli design from a Sobol sequence; percentile intervals from a Poisson bootstrap over the design rows (each row weighted by a Poisson(1) count drawn from the seed, the row and the resample)".to_owned(),
        samples: o.samples,
        evaluations: o.samples * w as u64,
        bootstrap: o.bootstrap,
        confidence: o.confidence,
        seed: o.seed,
        ranges,
        failed: failures.count,
        failures: failures.listed,
        indices: by_metric,
    });
    Ok(Analysis { table: SensitivityTable::Sobol(rows), summary, failed: failures.count })
}
