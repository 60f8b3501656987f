//! The parallel sweep: every configuration of a study evaluated on a rayon pool,
//! returned in grid order whatever the thread count.

use rayon::prelude::*;
use solver_core::fast::{Scratch, evaluate};
use solver_core::modes::Mode;
use solver_core::{Model, Params};
use study_spec::Study;

use crate::columns::{MODE_COLUMNS, MetricColumn};

/// Observes a sweep's progress. Every method has a no-op default.
pub trait Reporter: Sync {
    /// The sweep starts with `total` configurations.
    fn start(&self, _total: u64) {}
    /// `n` more configurations are done.
    fn advance(&self, _n: u64) {}
    /// The sweep is over.
    fn finish(&self) {}
}

/// A reporter that reports nothing.
pub struct Silent;

impl Reporter for Silent {}

/// The outcome of one configuration, flattened for the results table.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Grid index.
    pub id: u64,
    /// Axis values, in axis order.
    pub axis_values: Vec<f64>,
    /// The parameters used.
    pub params: Params,
    /// `"ok"`, or why the configuration could not be evaluated.
    pub status: String,
    /// The first [`MODE_COLUMNS`] modes (fewer on failure).
    pub modes: Vec<Mode>,
    /// One value per metric column (`None`: absent, or failed).
    pub values: Vec<Option<f64>>,
}

impl Record {
    /// Whether the configuration was evaluated.
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }
}

/// Evaluates one parameter set into a record, by solver-core's fast route, with a
/// thread's reusable `scratch`.
pub fn evaluate_params(
    study: &Study,
    columns: &[MetricColumn],
    id: u64,
    axis_values: Vec<f64>,
    params: Params,
    scratch: &mut Scratch,
) -> Record {
    let outcome = Model::new(params)
        .map_err(|e| e.to_string())
        .and_then(|m| evaluate(&m, &study.excitation, scratch).map_err(|e| e.to_string()));
    match outcome {
        Ok(metrics) => Record {
            id,
            axis_values,
            params,
            status: "ok".to_owned(),
            values: columns.iter().map(|c| metrics.value(c.metric, c.drum)).collect(),
            modes: metrics.modes.into_iter().take(MODE_COLUMNS).collect(),
        },
        Err(reason) => Record {
            id,
            axis_values,
            params,
            status: reason,
            modes: Vec::new(),
            values: vec![None; columns.len()],
        },
    }
}

/// Evaluates `n` parameter sets on `pool`, `at(k)` giving the id, axis values and
/// parameters of the `k`-th, each record turned into what the caller keeps by
/// `keep`; in order whatever the thread count, reporting each as it is done.
pub fn evaluate_many<T: Send>(
    study: &Study,
    columns: &[MetricColumn],
    n: usize,
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
    at: impl Fn(usize) -> (u64, Vec<f64>, Params) + Sync,
    keep: impl Fn(Record) -> T + Sync,
) -> Vec<T> {
    pool.install(|| {
        (0..n)
            .into_par_iter()
            .with_min_len(16)
            .map_init(Scratch::default, |scratch, k| {
                let (id, axis_values, params) = at(k);
                let r = evaluate_params(study, columns, id, axis_values, params, scratch);
                reporter.advance(1);
                keep(r)
            })
            .collect()
    })
}

/// Evaluates the configurations `range` of `study` on `pool`, in grid order whatever
/// the thread count, reporting each as it is done.
pub fn sweep_range(
    study: &Study,
    columns: &[MetricColumn],
    range: std::ops::Range<u64>,
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
) -> Vec<Record> {
    let start = range.start;
    let n = usize::try_from(range.end - start).expect("a chunk fits in memory");
    let at = |k: usize| {
        let c = study.config(start + k as u64);
        (c.id, c.axis_values, c.params)
    };
    evaluate_many(study, columns, n, pool, reporter, at, |r| r)
}
