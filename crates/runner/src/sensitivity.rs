//! `[sensitivity]`: the evaluations of a one-at-a-time or Sobol analysis on the
//! rayon pool (solver-core's fast route), the estimators of the analysis crate, and
//! the `sensitivity.parquet` table and summary section they give.

use anyhow::Result;
use polars::prelude::{Column, DataFrame};
use rayon::prelude::*;
use serde_json::{Value, json};
use solver_core::{Param, Params};
use study_spec::{Sensitivity, SobolInput, Study};

use crate::columns::MetricColumn;
use crate::sweep::{Record, Reporter, evaluate_many};

/// File name of the table in a results folder.
pub const SENSITIVITY: &str = "sensitivity.parquet";

/// Failed evaluations listed in the summary (all are counted).
const FAILURES_LISTED: usize = 10;

/// The outcome of an analysis: the table for `sensitivity.parquet` and the summary.
pub struct Analysis {
    /// One row per (metric column, parameter).
    pub table: DataFrame,
    /// The `sensitivity` section of `summary.json`.
    pub summary: Value,
    /// Evaluations that failed.
    pub failed: u64,
}

/// The failed records as summary entries (the first [`FAILURES_LISTED`]), and their count.
fn failures<'a>(records: impl Iterator<Item = (String, &'a Record)>) -> (u64, Vec<Value>) {
    let mut n = 0;
    let mut listed = Vec::new();
    for (what, r) in records.filter(|(_, r)| !r.is_ok()) {
        n += 1;
        if listed.len() < FAILURES_LISTED {
            listed.push(
                json!({ "evaluation": what, "params": params_json(&r.params), "status": r.status }),
            );
        }
    }
    (n, listed)
}

fn params_json(p: &Params) -> Value {
    Param::ALL.iter().map(|&q| (q.name().to_owned(), json!(p.get(q)))).collect()
}

/// How many evaluations the study's analysis needs.
pub fn evaluations(study: &Study) -> u64 {
    match &study.sensitivity {
        None => 0,
        Some(Sensitivity::Oat { params, .. }) => 1 + 2 * params.len() as u64,
        Some(Sensitivity::Sobol { inputs, samples, .. }) => samples * (inputs.len() as u64 + 2),
    }
}

/// Runs the study's `[sensitivity]` analysis; `None` when it has none.
pub fn run(
    study: &Study,
    columns: &[MetricColumn],
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
) -> Result<Option<Analysis>> {
    match &study.sensitivity {
        None => Ok(None),
        Some(Sensitivity::Oat { step, params }) => {
            oat(study, columns, *step, params, pool, reporter).map(Some)
        }
        Some(Sensitivity::Sobol { inputs, metrics, samples, bootstrap, confidence, seed }) => {
            let cols: Vec<MetricColumn> =
                columns.iter().filter(|c| metrics.contains(&c.metric)).cloned().collect();
            let opts = SobolOptions {
                samples: *samples,
                bootstrap: *bootstrap,
                confidence: *confidence,
                seed: *seed,
            };
            sobol(study, &cols, inputs, opts, pool, reporter).map(Some)
        }
    }
}

/// Elasticities of every metric column to each of `params` at the baseline.
fn oat(
    study: &Study,
    columns: &[MetricColumn],
    step: f64,
    params: &[Param],
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
) -> Result<Analysis> {
    let [up, down] = analysis::oat::factors(step);
    let mut sets = vec![study.base];
    for &p in params {
        for f in [up, down] {
            let mut q = study.base;
            q.set(p, q.get(p) * f);
            sets.push(q);
        }
    }
    let at = |k: usize| (k as u64, Vec::new(), sets[k]);
    let records = evaluate_many(study, columns, sets.len(), pool, reporter, at, |r| r);
    let (base, varied) = records.split_first().expect("the baseline is evaluated");
    let (mut metric, mut param) = (Vec::new(), Vec::new());
    let (mut v0, mut vp, mut vm, mut el) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut by_metric = serde_json::Map::new();
    for (j, c) in columns.iter().enumerate() {
        let mut entries = Vec::new();
        for (k, &p) in params.iter().enumerate() {
            let (rp, rm) = (&varied[2 * k], &varied[2 * k + 1]);
            let (f0, fp, fm) = (base.values[j], rp.values[j], rm.values[j]);
            let e = match (f0, fp, fm) {
                (Some(f0), Some(fp), Some(fm)) => analysis::oat::elasticity(fp, fm, f0, step),
                _ => None,
            };
            metric.push(c.name.clone());
            param.push(p.name());
            v0.push(f0);
            vp.push(fp);
            vm.push(fm);
            el.push(e);
            entries.push((p.name(), e));
        }
        entries.sort_by(|a, b| {
            let key = |e: Option<f64>| e.map_or(f64::NEG_INFINITY, f64::abs);
            key(b.1).total_cmp(&key(a.1))
        });
        let listed: serde_json::Map<String, Value> =
            entries.into_iter().map(|(p, e)| (p.to_owned(), json!(e))).collect();
        by_metric.insert(c.name.clone(), Value::Object(listed));
    }
    let n = metric.len();
    let table = DataFrame::new(
        n,
        vec![
            Column::new("metric".into(), metric),
            Column::new("param".into(), param),
            Column::new("baseline".into(), v0),
            Column::new("value_plus".into(), vp),
            Column::new("value_minus".into(), vm),
            Column::new("elasticity".into(), el),
            Column::new("step".into(), vec![step; n]),
        ],
    )?;
    let what = |k: usize| {
        if k == 0 {
            "baseline".to_owned()
        } else {
            let sign = if k % 2 == 1 { '+' } else { '-' };
            format!("{} x (1 {sign} {step})", params[(k - 1) / 2].name())
        }
    };
    let (failed, listed) = failures(records.iter().enumerate().map(|(k, r)| (what(k), r)));
    let summary = json!({
        "method": "oat",
        "definition": "elasticity d ln(metric) / d ln(param) at the baseline, central differences: (ln f(p (1 + step)) - ln f(p (1 - step))) / (ln(1 + step) - ln(1 - step))",
        "step": step,
        "evaluations": records.len(),
        "failed": failed,
        "failures": listed,
        "elasticities": by_metric,
    });
    Ok(Analysis { table, summary, failed })
}

/// Settings of a Sobol analysis.
#[derive(Clone, Copy)]
struct SobolOptions {
    samples: u64,
    bootstrap: usize,
    confidence: f64,
    seed: u64,
}

/// First-order and total indices of `columns` over `inputs`.
fn sobol(
    study: &Study,
    columns: &[MetricColumn],
    inputs: &[SobolInput],
    o: SobolOptions,
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
) -> Result<Analysis> {
    let d = inputs.len();
    let design = analysis::Saltelli::new(o.samples, d)?;
    let n = usize::try_from(design.len())?;
    let at = |k: usize| {
        let (mut buf, mut u) = (vec![0.0; 2 * d], vec![0.0; d]);
        design.point(k as u64, &mut buf, &mut u);
        let mut p = study.base;
        for (i, &t) in inputs.iter().zip(&u) {
            p.set(i.param, i.lo + (i.hi - i.lo) * t);
        }
        p
    };
    // Values only, column-major: a failed or absent value is NaN and drops its row. A
    // failed record is kept (boxed: most are None) to be reported.
    let keep = |r: Record| {
        let v: Vec<f64> = r.values.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        (v, (!r.is_ok()).then(|| Box::new(r)))
    };
    let records =
        evaluate_many(study, columns, n, pool, reporter, |k| (k as u64, Vec::new(), at(k)), keep);
    let (failed, listed) = failures(records.iter().enumerate().filter_map(|(k, (_, r))| {
        r.as_deref().map(|r| (format!("design row {} slot {}", k / (d + 2), k % (d + 2)), r))
    }));
    let values: Vec<Vec<f64>> =
        (0..columns.len()).map(|j| records.iter().map(|(v, _)| v[j]).collect()).collect();
    drop(records);
    let estimates: Vec<Option<analysis::Estimate>> = pool.install(|| {
        values
            .par_iter()
            .enumerate()
            .map(|(j, v)| {
                analysis::sobol_indices::estimate(
                    v,
                    d,
                    o.bootstrap,
                    o.confidence,
                    o.seed + j as u64,
                )
            })
            .collect()
    });

    let mut t = SobolTable::default();
    let mut by_metric = serde_json::Map::new();
    for (c, e) in columns.iter().zip(&estimates) {
        let mut entries = serde_json::Map::new();
        for (i, input) in inputs.iter().enumerate() {
            t.push(c, input, e.as_ref().map(|e| (e, i)));
            entries.insert(
                input.param.name().to_owned(),
                match e {
                    Some(e) => json!({
                        "first": e.first[i], "first_ci": [e.first_ci[i].0, e.first_ci[i].1],
                        "total": e.total[i], "total_ci": [e.total_ci[i].0, e.total_ci[i].1],
                    }),
                    None => Value::Null,
                },
            );
        }
        by_metric.insert(
            c.name.clone(),
            json!({
                "rows_used": e.as_ref().map(|e| e.rows_used),
                "rows_dropped": e.as_ref().map_or(o.samples as usize, |e| e.rows_dropped),
                "variance": e.as_ref().map(|e| e.variance),
                "indices": entries,
            }),
        );
    }
    let ranges: serde_json::Map<String, Value> =
        inputs.iter().map(|i| (i.param.name().to_owned(), json!([i.lo, i.hi]))).collect();
    let summary = json!({
        "method": "sobol",
        "definition": "first-order and total Sobol indices, Jansen estimators over a Saltelli design from a Sobol sequence; percentile bootstrap intervals over the design rows",
        "samples": o.samples,
        "evaluations": n,
        "bootstrap": o.bootstrap,
        "confidence": o.confidence,
        "ranges": ranges,
        "failed": failed,
        "failures": listed,
        "indices": by_metric,
    });
    Ok(Analysis { table: t.frame(o)?, summary, failed })
}

/// The rows of the Sobol table, column by column.
#[derive(Default)]
struct SobolTable {
    metric: Vec<String>,
    param: Vec<&'static str>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    est: [Vec<Option<f64>>; 6],
    used: Vec<Option<u64>>,
    dropped: Vec<Option<u64>>,
}

impl SobolTable {
    fn push(
        &mut self,
        c: &MetricColumn,
        input: &SobolInput,
        e: Option<(&analysis::Estimate, usize)>,
    ) {
        self.metric.push(c.name.clone());
        self.param.push(input.param.name());
        self.lo.push(input.lo);
        self.hi.push(input.hi);
        let v = e.map(|(e, i)| {
            [
                e.first[i],
                e.first_ci[i].0,
                e.first_ci[i].1,
                e.total[i],
                e.total_ci[i].0,
                e.total_ci[i].1,
            ]
        });
        for (k, col) in self.est.iter_mut().enumerate() {
            col.push(v.map(|v| v[k]));
        }
        self.used.push(e.map(|(e, _)| e.rows_used as u64));
        self.dropped.push(e.map(|(e, _)| e.rows_dropped as u64));
    }

    fn frame(self, o: SobolOptions) -> Result<DataFrame> {
        let n = self.metric.len();
        let mut cols = vec![
            Column::new("metric".into(), self.metric),
            Column::new("param".into(), self.param),
            Column::new("range_lo".into(), self.lo),
            Column::new("range_hi".into(), self.hi),
        ];
        let names = ["s1", "s1_lo", "s1_hi", "st", "st_lo", "st_hi"];
        for (name, v) in names.iter().zip(self.est) {
            cols.push(Column::new((*name).into(), v));
        }
        cols.push(Column::new("rows_used".into(), self.used));
        cols.push(Column::new("rows_dropped".into(), self.dropped));
        cols.push(Column::new("samples".into(), vec![o.samples; n]));
        cols.push(Column::new("confidence".into(), vec![o.confidence; n]));
        Ok(DataFrame::new(n, cols)?)
    }
}
