//! Evaluating configurations: one parameter set into a [`Record`] by solver-core's
//! fast route, and a range of a [`Design`] on a rayon pool, in index order whatever
//! the thread count.

use std::ops::Range;

use rayon::prelude::*;
use results::schema::{MODE_COLUMNS, MetricColumn, OK, Record, Rows, Schema};
use solver_core::fast::{Scratch, evaluate};
use solver_core::{EvalError, Excitation, Metrics, Model, Params};

use crate::design::Design;

/// Observes the progress of a run. Every method has a no-op default.
pub trait Reporter: Sync {
    /// The run has `total` evaluations to do.
    fn start(&self, _total: u64) {}
    /// `n` more evaluations are done.
    fn advance(&self, _n: u64) {}
    /// A phase of the run begins (`what`: e.g. "sensitivity evaluations").
    fn phase(&self, _what: &str) {}
    /// The run is over.
    fn finish(&self) {}
}

/// A reporter that reports nothing.
pub struct Silent;

impl Reporter for Silent {}

/// Evaluates one parameter set into a record, by solver-core's fast route, with a
/// thread's reusable `scratch`. A configuration that cannot be evaluated is a record
/// with the reason in `status` and no values.
pub fn evaluate_params(
    excitation: &Excitation,
    columns: &[MetricColumn],
    id: u64,
    design_values: Vec<f64>,
    params: Params,
    scratch: &mut Scratch,
) -> Record {
    let outcome = outcome(params, |m| evaluate(m, excitation, scratch));
    record_of(columns, id, design_values, params, outcome)
}

/// The study's baseline roller as a record of the configurations table (`schema`):
/// what the summary and the plots set the configurations against. Its axis values
/// are NaN (the baseline is no point of the grid).
pub fn baseline_record(study: &study_spec::Study, schema: &results::schema::Schema) -> Record {
    let design = vec![f64::NAN; study.axes.len()];
    let (excitation, columns) = (&study.excitation, &schema.metrics);
    evaluate_params(excitation, columns, 0, design, study.base, &mut Default::default())
}

/// The metrics of `params` by `route` (the fast or the reference route), or why the
/// roller is not physical or could not be evaluated, in words.
pub fn outcome(
    params: Params,
    route: impl FnOnce(&Model) -> Result<Metrics, EvalError>,
) -> Result<Metrics, String> {
    Model::new(params).map_err(|e| e.to_string()).and_then(|m| route(&m).map_err(|e| e.to_string()))
}

/// The record of configuration `id` from the outcome of an evaluation (either route):
/// the metric columns' values and the modes, or the reason it failed in `status`.
pub fn record_of(
    columns: &[MetricColumn],
    id: u64,
    design_values: Vec<f64>,
    params: Params,
    outcome: Result<Metrics, String>,
) -> Record {
    match outcome {
        Ok(metrics) => Record {
            id,
            design_values,
            params,
            status: OK.to_owned(),
            values: columns.iter().map(|c| c.metric.of(&metrics, c.drum)).collect(),
            fallbacks: metrics.fallbacks,
            modes: metrics.modes.into_iter().take(MODE_COLUMNS).collect(),
        },
        Err(reason) => Record {
            id,
            design_values,
            params,
            status: reason,
            modes: Vec::new(),
            values: vec![None; columns.len()],
            fallbacks: Default::default(),
        },
    }
}

/// Evaluates the points `range` of `design` on `pool` into `rows` (of `schema`,
/// made as many as the points), in index order whatever the thread count,
/// reporting each as it is done; each row is filled by the thread that evaluated
/// it, as soon as it is evaluated.
pub fn evaluate_range(
    excitation: &Excitation,
    design: &dyn Design,
    schema: &Schema,
    range: Range<u64>,
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
    rows: &mut Rows,
) {
    let n = usize::try_from(range.end - range.start).expect("a chunk fits in memory");
    rows.resize(n);
    let (width, numbers, rest) = rows.slots();
    let columns = &schema.metrics;
    pool.install(|| {
        // Jobs of at most JOB rows, so that a thread that has run out of work finds
        // some to take over and the chunk does not end on one thread alone.
        numbers
            .par_chunks_exact_mut(width)
            .zip(rest)
            .enumerate()
            .with_min_len(16)
            .with_max_len(JOB)
            .for_each_init(
                || Tally { reporter, done: 0 },
                |tally, (k, (numbers, rest))| {
                    let id = range.start + k as u64;
                    let (values, params) = design.point(id);
                    let r = SCRATCH.with_borrow_mut(|scratch| {
                        evaluate_params(excitation, columns, id, values, params, scratch)
                    });
                    schema.fill(&r, numbers, rest);
                    tally.add_one();
                },
            );
    });
}

/// Rows per rayon job at most: about a millisecond of work.
const JOB: usize = 64;

thread_local! {
    /// Each worker thread's buffers for the fast route, kept from job to job and
    /// chunk to chunk (what they cache depends on the excitation and is computed
    /// again when it changes).
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// Evaluations done on one rayon job and not yet reported: reported [`Tally::EVERY`]
/// at a time and the rest when the job ends, so that the threads do not meet at the
/// reporter (a progress bar's counter and clock) after every evaluation.
struct Tally<'a> {
    reporter: &'a dyn Reporter,
    done: u64,
}

impl Tally<'_> {
    const EVERY: u64 = 64;

    fn add_one(&mut self) {
        self.done += 1;
        if self.done == Self::EVERY {
            self.reporter.advance(self.done);
            self.done = 0;
        }
    }
}

impl Drop for Tally<'_> {
    fn drop(&mut self) {
        if self.done > 0 {
            self.reporter.advance(self.done);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicU64, Ordering};

    use super::*;
    use crate::design::Grid;

    /// Sums what it is told and counts how often.
    #[derive(Default)]
    struct Counting {
        done: AtomicU64,
        calls: AtomicU64,
    }

    impl Reporter for Counting {
        fn advance(&self, n: u64) {
            self.done.fetch_add(n, Ordering::Relaxed);
            self.calls.fetch_add(1, Ordering::Relaxed);
        }
    }

    #[test]
    fn every_evaluation_is_reported_once_in_a_few_calls() {
        // 300 evaluations: not a multiple of the tally's 64, so every job's remainder
        // must reach the reporter too; on one thread and on three.
        let study = study_spec::Study::from_toml(
            r#"
            name = "tally"
            [model]
            preset = "reference"
            [[drum]]
            frequency = 28.0
            amplitude = 1.9e-3
            [[axis]]
            name = "alpha"
            linspace = [0.8, 1.2, 300]
            scale = { k_c1 = 1, k_c2 = 1, m_c = -1 }
            "#,
            "tally.toml",
        )
        .expect("a valid study");
        let schema = Schema::configs(&study);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            let counting = Counting::default();
            let mut rows = schema.rows(0);
            let grid = Grid(&study);
            evaluate_range(&study.excitation, &grid, &schema, 0..300, &pool, &counting, &mut rows);
            assert_eq!(rows.len(), 300);
            assert_eq!(counting.done.load(Ordering::Relaxed), 300, "{threads} thread(s)");
            // At most one call per 64 evaluations and one per rayon job (at least 16
            // evaluations each): far fewer than one per evaluation.
            let calls = counting.calls.load(Ordering::Relaxed);
            assert!(calls <= 300 / 16 + 300 / 64, "{calls} calls on {threads} thread(s)");
        }
    }
}
