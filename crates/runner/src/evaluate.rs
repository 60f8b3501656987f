//! Evaluating configurations: one parameter set into a [`Record`] by solver-core's
//! fast route, and a range of a [`Design`] on a rayon pool, in index order whatever
//! the thread count.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use results::schema::{MODE_COLUMNS, MetricColumn, OK, Record, RowRest, Rows, Schema};
use solver_core::fast::{Scratch, evaluate};
use solver_core::{EvalError, Excitation, Metrics, Model, Params};
use study_spec::robust::Case;
use study_spec::{Metric, Robust, Study};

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

/// What the evaluations of a phase are made with: the excitation, the metric
/// columns and, for the configurations of a study with `[robust]`, its cases.
#[derive(Clone, Copy)]
pub struct Evaluator<'a> {
    /// The excitation of every evaluation.
    pub excitation: &'a Excitation,
    /// The table its records are rows of (their metric columns).
    pub schema: &'a Schema,
    /// The cases each point is evaluated in besides itself, for the robust columns.
    pub robust: Option<&'a Robust>,
    /// A request to stop, looked at between a point's cases (none: never stops
    /// inside a point). A point stopped inside its cases is [`INTERRUPTED`].
    pub stop: Option<&'a AtomicBool>,
    /// Whether a point's cases are evaluated side by side on the pool: for a range
    /// of one point (the driver's chunk of a configuration of many cases), which
    /// alone would keep one thread busy.
    pub cases_in_parallel: bool,
}

/// The status of a record whose `[robust]` cases were left unfinished on a request
/// to stop: never written (its chunk is computed again whole).
pub const INTERRUPTED: &str = "interrupted";

impl<'a> Evaluator<'a> {
    /// The evaluations of `study` into records of `schema` (with its `[robust]`
    /// cases where the schema has their columns).
    pub fn of(study: &'a Study, schema: &'a Schema) -> Self {
        let robust = study
            .robust
            .as_ref()
            .filter(|_| schema.metrics.iter().any(|c| matches!(c.metric, Metric::Robust(_))));
        Self { excitation: &study.excitation, schema, robust, stop: None, cases_in_parallel: false }
    }

    /// This evaluator, stopping among a point's cases once `stop` is set.
    pub fn stopping_on(self, stop: &'a AtomicBool) -> Self {
        Self { stop: Some(stop), ..self }
    }

    /// This evaluator, a point's cases side by side on the current rayon pool.
    pub fn cases_in_parallel(self) -> Self {
        Self { cases_in_parallel: true, ..self }
    }

    /// This evaluator for chunks of `chunk` points, as the driver evaluates them: a
    /// chunk of one configuration (its `[robust]` cases as many as a chunk's
    /// evaluations, or more) has its cases side by side on the pool, and stops among
    /// them once `stop` (if any) is set, so that a stop is answered soon whatever the
    /// draws.
    pub fn for_chunks_of(self, chunk: u64, stop: Option<&'a AtomicBool>) -> Self {
        if chunk != 1 {
            return self;
        }
        let eval = self.cases_in_parallel();
        match stop {
            Some(stop) => eval.stopping_on(stop),
            None => eval,
        }
    }

    /// Whether it is asked to stop.
    fn stopped(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// Evaluations per point: its own and its cases.
    pub fn weight(&self) -> u64 {
        1 + self.robust.map_or(0, |r| r.cases() as u64)
    }

    /// Point `id` (`params`, its `design_values`) into a record, by solver-core's
    /// fast route with a thread's reusable `scratch`; its cases' draws keyed by `key`.
    /// A configuration that cannot be evaluated is a record with the reason in
    /// `status` and no values.
    pub fn record(
        &self,
        id: u64,
        key: u64,
        design_values: Vec<f64>,
        params: Params,
        scratch: &mut Scratch,
    ) -> Record {
        self.record_keeping(id, key, design_values, params, scratch, |_, _, _, _| {})
    }

    /// [`Evaluator::record`], handing each case with its index, parameters and
    /// outcome to `keep`.
    pub fn record_keeping(
        &self,
        id: u64,
        key: u64,
        design_values: Vec<f64>,
        params: Params,
        scratch: &mut Scratch,
        keep: impl FnMut(usize, Case, Params, &Result<Metrics, String>),
    ) -> Record {
        let excitation = self.excitation;
        let nominal = outcome(params, |m| evaluate(m, excitation, scratch));
        let columns = &self.schema.metrics;
        let mut r = record_of(columns, id, design_values, params, &nominal);
        let Some(robust) = self.robust else { return r };
        if r.is_ok() {
            let stop = || self.stopped();
            let values = if self.cases_in_parallel {
                // Each thread's own buffers, not the point's (a thread may evaluate
                // cases of it while that point's thread waits for them).
                let route = |q| {
                    CASE_SCRATCH.with_borrow_mut(|s| outcome(q, |m| evaluate(m, excitation, s)))
                };
                crate::robust::values_in_parallel(robust, params, key, route, keep, stop)
            } else {
                let route = |q| outcome(q, |m| evaluate(m, excitation, scratch));
                crate::robust::values(robust, params, key, route, keep, stop)
            };
            match values {
                Some(values) => set_robust(columns, &values, &mut r),
                None => INTERRUPTED.clone_into(&mut r.status),
            }
        } else {
            // Its cases are not evaluated, and say why.
            let why = Err(format!("not evaluated: the configuration itself failed ({})", r.status));
            let mut keep = keep;
            for k in 0..robust.cases() {
                keep(k, robust.case(k), params, &why);
            }
        }
        r
    }
}

/// Writes the values of the `[robust]` columns (in `Robust::columns` order) into
/// record `r` of `columns`.
pub fn set_robust(columns: &[MetricColumn], values: &[Option<f64>], r: &mut Record) {
    for (slot, c) in r.values.iter_mut().zip(columns) {
        if let Metric::Robust(k) = c.metric {
            *slot = values[usize::from(k)];
        }
    }
}

/// The study's baseline roller as a record of the configurations table (`schema`):
/// what the summary and the plots set the configurations against. Its axis values
/// are NaN (the baseline is no point of the grid); its cases' draws are keyed by
/// [`BASELINE_KEY`] and evaluated side by side on the current rayon pool.
pub fn baseline_record(study: &Study, schema: &Schema) -> Record {
    let design = vec![f64::NAN; study.axes.len()];
    Evaluator::of(study, schema).cases_in_parallel().record(
        0,
        BASELINE_KEY,
        design,
        study.base,
        &mut Default::default(),
    )
}

/// The key of the `[robust]` draws of the points that are no configuration of the
/// design: the baseline and every evaluation of `[optimize]`'s searches (one set of
/// draws for all of them, so that a search compares its points on the same cases).
pub const BASELINE_KEY: u64 = u64::MAX;

/// The metrics of `params` by `route` (the fast or the reference route), or why the
/// roller is not physical or could not be evaluated, in words. The model's kernels
/// run on the sweep's instruction set ([`crate::instruction_set::sweep_isa`]).
pub fn outcome(
    params: Params,
    route: impl FnOnce(&Model) -> Result<Metrics, EvalError>,
) -> Result<Metrics, String> {
    let isa = crate::instruction_set::sweep_isa();
    let model = Model::new(params).map_err(|e| e.to_string())?;
    let model = model.on(isa).expect("the sweep's instruction set is one this CPU has");
    route(&model).map_err(|e| e.to_string())
}

/// The record of configuration `id` from the outcome of an evaluation (either route):
/// the metric columns' values and the modes, or the reason it failed in `status`
/// (the `[robust]` columns absent: [`set_robust`] fills them).
pub fn record_of(
    columns: &[MetricColumn],
    id: u64,
    design_values: Vec<f64>,
    params: Params,
    outcome: &Result<Metrics, String>,
) -> Record {
    match outcome {
        Ok(metrics) => Record {
            id,
            design_values,
            params,
            status: OK.to_owned(),
            values: columns.iter().map(|c| c.metric.of(metrics, c.drum)).collect(),
            fallbacks: metrics.fallbacks,
            modes: metrics.modes.iter().take(MODE_COLUMNS).cloned().collect(),
        },
        Err(reason) => Record {
            id,
            design_values,
            params,
            status: reason.clone(),
            modes: Vec::new(),
            values: vec![None; columns.len()],
            fallbacks: Default::default(),
        },
    }
}

/// Evaluates the points `range` of `design` on `pool` into `rows` (of `eval`'s
/// schema, made as many as the points), in index order whatever the thread count,
/// reporting each as it is done; each row is filled by the thread that evaluated
/// it, as soon as it is evaluated. With `cases` (the `[robust]` cases kept: their
/// schema and rows), point `id`'s cases fill rows `k * K..(k + 1) * K` of them, `k`
/// its place in the range and `K` the cases of a point. Whether every point is
/// whole: false if a request to stop left one [`INTERRUPTED`] (the rows are then
/// not to be kept).
#[must_use]
pub fn evaluate_range(
    eval: &Evaluator,
    design: &dyn Design,
    range: Range<u64>,
    pool: &rayon::ThreadPool,
    reporter: &dyn Reporter,
    rows: &mut Rows,
    cases: Option<(&Schema, &mut Rows)>,
) -> bool {
    let interrupted = AtomicBool::new(false);
    let n = usize::try_from(range.end - range.start).expect("a chunk fits in memory");
    rows.resize(n);
    // Jobs of at most JOB evaluations (at least one point), so that a thread that has
    // run out of work finds some to take over and the chunk does not end on one
    // thread alone.
    let weight = eval.weight();
    let points = |evaluations: u64| usize::try_from((evaluations / weight).max(1)).unwrap_or(1);
    let (min_len, max_len) = (points(16), points(JOB));
    let per_point = eval.robust.map_or(0, |r| r.cases());
    let (width, numbers, rest) = rows.slots();
    let schema = eval.schema;
    // One point: its record into its row, its cases (if kept) into theirs.
    let point = |k: usize,
                 numbers: &mut [f64],
                 rest: &mut RowRest,
                 kept: Option<(&Schema, &mut [f64], &mut [RowRest])>| {
        let id = range.start + k as u64;
        let (values, params) = design.point(id);
        // This thread's buffers taken out for the point and put back after: no borrow
        // is held while the point's cases run on the pool, where this thread may take
        // up another point meanwhile (it then starts from fresh buffers).
        let mut taken = SCRATCH.with_borrow_mut(Option::take).unwrap_or_default();
        let scratch = &mut taken;
        let r = match kept {
            None => eval.record(id, id, values, params, scratch),
            Some((cases, numbers, rest)) => {
                let w = numbers.len() / per_point;
                let keep = |c: usize, case: Case, q: Params, outcome: &Result<Metrics, String>| {
                    let case_id = id * per_point as u64 + c as u64;
                    let draw = case.draw.map_or(f64::NAN, |d| d as f64);
                    let design = vec![id as f64, case.scenario as f64, draw];
                    let record = record_of(&cases.metrics, case_id, design, q, outcome);
                    cases.fill(&record, &mut numbers[c * w..(c + 1) * w], &mut rest[c]);
                };
                eval.record_keeping(id, id, values, params, scratch, keep)
            }
        };
        SCRATCH.with_borrow_mut(|s| *s = Some(taken));
        if r.status == INTERRUPTED {
            interrupted.store(true, Ordering::Relaxed);
        }
        schema.fill(&r, numbers, rest);
    };
    let tally = || Tally { reporter, done: 0 };
    pool.install(|| match cases {
        None => numbers
            .par_chunks_exact_mut(width)
            .zip(rest)
            .enumerate()
            .with_min_len(min_len)
            .with_max_len(max_len)
            .for_each_init(tally, |tally, (k, (numbers, rest))| {
                point(k, numbers, rest, None);
                tally.add(weight);
            }),
        Some((schema, case_rows)) => {
            case_rows.resize(n * per_point);
            let (w, case_numbers, case_rest) = case_rows.slots();
            numbers
                .par_chunks_exact_mut(width)
                .zip(rest)
                .zip(case_numbers.par_chunks_exact_mut(w * per_point))
                .zip(case_rest.par_chunks_mut(per_point))
                .enumerate()
                .with_min_len(min_len)
                .with_max_len(max_len)
                .for_each_init(tally, |tally, (k, (((numbers, rest), cn), cr))| {
                    point(k, numbers, rest, Some((schema, cn, cr)));
                    tally.add(weight);
                });
        }
    });
    !interrupted.into_inner()
}

/// Rows per rayon job at most: about a millisecond of work.
const JOB: u64 = 64;

thread_local! {
    /// Each worker thread's buffers for the fast route, kept from job to job and
    /// chunk to chunk (what they cache depends on the excitation and is computed
    /// again when it changes).
    static SCRATCH: std::cell::RefCell<Option<Scratch>> = const { std::cell::RefCell::new(None) };
    /// Each thread's buffers for the cases of a point evaluated side by side
    /// ([`Evaluator::cases_in_parallel`]), held only around one case's evaluation
    /// (which runs no rayon job).
    static CASE_SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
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

    fn add(&mut self, n: u64) {
        self.done += n;
        if self.done >= Self::EVERY {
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
            let eval = Evaluator::of(&study, &schema);
            assert!(evaluate_range(&eval, &grid, 0..300, &pool, &counting, &mut rows, None));
            assert_eq!(rows.len(), 300);
            assert_eq!(counting.done.load(Ordering::Relaxed), 300, "{threads} thread(s)");
            // At most one call per 64 evaluations and one per rayon job (at least 16
            // evaluations each): far fewer than one per evaluation.
            let calls = counting.calls.load(Ordering::Relaxed);
            assert!(calls <= 300 / 16 + 300 / 64, "{calls} calls on {threads} thread(s)");
        }
    }
}
