//! `[optimize]`: the best design between the grid points, under the study's bounds.
//!
//! Each local search (COBYLA, `analysis::optimize`) starts from one of the best
//! feasible (else least infeasible) configurations of the study's design and moves
//! its variables continuously within their ranges; every point it visits is
//! evaluated by the sweep's route (the fast route, as every phase), recorded as a
//! row of `optimize-evaluations/` (one part per search, written as the search
//! ends) with the search, the iteration and the variables beside the usual
//! columns. The study's `[constraints]` are the searches' constraints, each held
//! with a margin of [`MARGIN`] of its limit, so that an optimum on a bound meets it
//! by either route.
//!
//! What a finish runs: the problem's searches (side by side on the pool, each
//! sequential, so the optimum is the same bit for bit on any thread count); for each
//! bound the best optimum binds, a search from it under the bound relaxed by 10 %;
//! and for `[optimize.front]`, the problem again under each of the front's values
//! (epsilon-constraint), from the design's best under that value. The best optimum
//! and every front point are evaluated again by the reference route (the run-time
//! verification): an optimum is feasible only if it meets every bound there too.

use std::collections::BTreeMap;

use crate::error::{Context, Result};
use analysis::optimize::{Search, Value, Variable, minimize};
use polars::prelude::{
    BooleanChunked, Column, DataFrame, IntoColumn, NewChunkedArray, UInt64Chunked,
};
use rayon::prelude::*;
use results::layout::{OPTIMUM, Phase, part_file};
use results::manifest::{Part, PhaseParts};
use results::schema::{Place, Record, Schema};
use results::store::{Source, part_path, read_source, read_sources};
use results::summary::{self, Configuration, Deviation, FrontPoint, OptimizeSummary, Optimum};
use results::writer::ResultsWriter;
use solver_core::exposure::ACTION_VALUE;
use solver_core::fast::Scratch;
use study_spec::{Axis, Bound, Effect, Optimize, Order, Side, Study};

use crate::evaluate::{BASELINE_KEY, Evaluator};
use crate::verify::{self, check_record};

/// The margin by which a search holds each bound: `(limit - value) / |limit|` at
/// least this (relative). Above the routes' disagreement (1e-9 and below on every
/// agreement test), below the 1e-4 within which an optimum "binds" a bound.
pub const MARGIN: f64 = 1e-7;

/// A value within this fraction of its bound's limit binds it.
pub const BINDS_WITHIN: f64 = 1e-4;

/// How far a binding bound is relaxed to see what it costs: 10 % of its limit.
pub const RELAX: f64 = 0.1;

/// What an optimisation wrote, for the manifest and the summary.
pub struct Optimized {
    /// The summary's section.
    pub summary: OptimizeSummary,
    /// The parts of `optimize-evaluations/`.
    pub parts: PhaseParts,
    /// The digest of `optimum.parquet`.
    pub optimum_digest: String,
    /// The searches replayed from the parts an earlier finish listed, of all searches.
    pub replayed: (u64, u64),
}

/// The parts of `optimize-evaluations/` of an earlier finish of the same study, and
/// where each search that ends is listed.
///
/// A search is deterministic: one whose part is listed (and whole) is replayed from
/// it, the search fed the stored records in place of evaluations, so that it takes
/// the same steps and ends at the same best, which alone is evaluated again (a
/// stored record has no modes' energy shares). A replay that departs from its part
/// (it cannot, for the same study and build) evaluates from there on and writes the
/// part anew.
pub struct Listing<'a> {
    /// The whole parts an earlier finish listed.
    pub earlier: Vec<Part>,
    /// Lists the part of a search that has ended (in the manifest, written at once).
    pub list: &'a (dyn Fn(&Part) -> Result<()> + Sync),
}

/// One local search to run: its index, its bounds, where it starts.
#[derive(Clone)]
struct Task {
    index: u64,
    bounds: Vec<Bound>,
    start: Vec<f64>,
    /// The front's value it is of (`None`: the problem or a relaxation).
    front: Option<f64>,
}

/// A search that ran: its evaluations (in order), the index of its best, whether it
/// converged, its part.
struct Ran {
    task: Task,
    /// Where each of the task's bounds' columns is in the records.
    places: Vec<Place>,
    records: Vec<Record>,
    best: Option<usize>,
    converged: bool,
    part: Part,
    /// Replayed from an earlier finish's part.
    replayed: bool,
}

/// The problem as the searches see it.
struct Problem<'a> {
    study: &'a Study,
    opt: &'a Optimize,
    /// The evaluations' layout, with the study's own bounds.
    schema: Schema,
    /// Where the objective's column is in the evaluations' records.
    objective: Place,
    /// `+1` to minimise, `-1` to maximise.
    sign: f64,
    /// Evaluation ids per search: its budget, `max_evaluations`.
    stride: u64,
}

impl Problem<'_> {
    /// The objective of `r`, signed to be minimised (NaN where absent).
    fn objective(&self, r: &Record) -> f64 {
        Schema::at(r, self.objective).map_or(f64::NAN, |v| self.sign * v)
    }

    /// Each of `bounds`' slack at `r` (their columns at `places`): `>= 0` where it
    /// holds with [`MARGIN`] to spare.
    fn slacks(&self, r: &Record, bounds: &[Bound], places: &[Place]) -> Vec<f64> {
        bounds
            .iter()
            .zip(places)
            .map(|(b, &at)| match Schema::at(r, at) {
                Some(v) if r.is_ok() => slack(b, v) - MARGIN,
                _ => -1.0,
            })
            .collect()
    }

    /// The study's bounds on the objective's own column that objective value `x`
    /// breaks (a front's searches leave them out: its points name them).
    fn objective_breaks(&self, x: f64) -> Vec<String> {
        let on_objective = self.study.constraints.iter().filter(|b| b.column == self.opt.objective);
        on_objective.filter(|b| slack(b, x) < 0.0).map(Bound::name).collect()
    }

    /// Runs one search, writing its part into `out` and listing it, or replays it from
    /// `earlier` (its part of an earlier finish, whole).
    fn run(&self, task: Task, out: &ResultsWriter, listing: &Listing<'_>) -> Result<Ran> {
        let variables: Vec<Variable> = self
            .opt
            .variables
            .iter()
            .map(|a| {
                let (lo, hi) = a.range();
                Variable { lo, hi, log: a.log }
            })
            .collect();
        let search = Search {
            variables,
            start: task.start.clone(),
            constraints: task.bounds.len(),
            max_evaluations: self.opt.max_evaluations,
            tolerance: self.opt.tolerance,
        };
        let eval = Evaluator::of(self.study, &self.schema);
        let schema = self.schema.clone().with_bounds(&task.bounds);
        let first_id = task.index * self.stride;
        let earlier = listing.earlier.iter().find(|p| p.first_id == first_id);
        let stored = match earlier {
            None => Vec::new(),
            Some(part) => self.stored(&schema, out, part)?,
        };
        let mut scratch = Scratch::default();
        let mut records: Vec<Record> = Vec::new();
        let mut departed = earlier.is_none();
        let places = self.schema.places(&task.bounds);
        let outcome = minimize(&search, |x| {
            let k = records.len() as u64;
            let replayed = stored.get(k as usize).filter(|r| {
                let at = self.schema.point(r);
                let same = at.len() == x.len()
                    && at.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits());
                !departed && same
            });
            let r = match replayed {
                Some(r) => r.clone(),
                None => {
                    departed = true;
                    self.evaluate(&eval, first_id + k, task.index, x, &mut scratch)
                }
            };
            let value = Value {
                objective: self.objective(&r),
                constraints: self.slacks(&r, &task.bounds, &places),
            };
            records.push(r);
            value
        });
        // `minimize` evaluates at most `max_evaluations` points: a search's ids stay
        // within its stride.
        assert!(records.len() as u64 <= self.stride, "a search past its budget");
        let best = outcome.best;
        let replayed = !departed && records.len() == stored.len();
        if replayed && let Some(at) = best {
            let x = self.schema.point(&records[at]).to_vec();
            records[at] = self.evaluate(&eval, first_id + at as u64, task.index, &x, &mut scratch);
        }
        let part = match earlier.filter(|_| replayed) {
            Some(part) => part.clone(),
            None => {
                let file = part_file(first_id);
                let digest = out.part(Phase::Optimize, &file, &mut schema.frame(&records)?)?;
                let rows = records.len() as u64;
                let last_id = first_id + rows.max(1) - 1;
                let fallbacks = Default::default();
                Part { file, rows, first_id, last_id, fallbacks, digest }
            }
        };
        (listing.list)(&part)?;
        let converged = outcome.converged;
        Ok(Ran { task, places, records, best, converged, part, replayed })
    }

    /// Evaluation `iteration` of search `index` (id `id`), at variables `x`, by the
    /// sweep's route.
    fn evaluate(
        &self,
        eval: &Evaluator<'_>,
        id: u64,
        index: u64,
        x: &[f64],
        scratch: &mut Scratch,
    ) -> Record {
        let iteration = id - index * self.stride;
        let mut design = vec![index as f64, iteration as f64];
        design.extend_from_slice(x);
        eval.record(id, BASELINE_KEY, design, self.opt.params(self.study, x), scratch)
    }

    /// The records of an earlier search's `part` (of `schema`), in their order.
    fn stored(&self, schema: &Schema, out: &ResultsWriter, part: &Part) -> Result<Vec<Record>> {
        let source =
            Source { path: part_path(out.dir(), Phase::Optimize, part), part: part.clone() };
        let df = read_source(&source, None).context("reading an earlier search's part")?;
        (0..df.height()).map(|row| Ok(schema.record(&df, row, &self.study.base)?)).collect()
    }

    /// The variables' values of configuration `row` of the design table `t`.
    fn start_of(&self, t: &Design, row: usize) -> Vec<f64> {
        self.opt
            .variables
            .iter()
            .map(|v| {
                let from_axis = t.axes.iter().find(|(name, _)| *name == v.name);
                let x = match (from_axis, &v.effect) {
                    (Some((_, values)), _) => values[row],
                    (None, Effect::Set(ps)) => self.study.base.get(ps[0]),
                    (None, Effect::Scale(_)) => 1.0,
                };
                let (lo, hi) = v.range();
                x.clamp(lo, hi)
            })
            .collect()
    }
}

/// The bounds of `schema` that record `r` binds: within [`BINDS_WITHIN`] of their
/// limits.
fn binding(schema: &Schema, r: &Record) -> Vec<String> {
    schema
        .bounds
        .iter()
        .filter(|(b, at)| Schema::at(r, *at).is_some_and(|v| slack(b, v).abs() <= BINDS_WITHIN))
        .map(|(b, _)| b.name())
        .collect()
}

/// How far value `v` is inside bound `b`, as a fraction of its limit (negative:
/// outside).
fn slack(b: &Bound, v: f64) -> f64 {
    let scale = if b.value == 0.0 { 1.0 } else { b.value.abs() };
    match b.side {
        Side::Max => (b.value - v) / scale,
        Side::Min => (v - b.value) / scale,
    }
}

/// The design's configurations as the searches' starts need them: each one's axis
/// values, whether it was evaluated, and every column a bound or the objective reads.
struct Design {
    ids: Vec<u64>,
    ok: Vec<bool>,
    axes: Vec<(String, Vec<f64>)>,
    columns: BTreeMap<String, Vec<Option<f64>>>,
}

impl Design {
    /// Reads `configs` (the parts of the ranked folder).
    fn read(configs: &[Source], study: &Study, opt: &Optimize) -> Result<Self> {
        let mut wanted: Vec<String> = vec![opt.objective.clone()];
        wanted.extend(study.constraints.iter().map(|b| b.column.clone()));
        if let Some(f) = &opt.front {
            wanted.extend(f.columns.iter().cloned());
        }
        let axes: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
        wanted.retain(|c| !axes.contains(c));
        wanted.sort();
        wanted.dedup();
        let mut select = vec!["config_id".to_owned(), "status".to_owned()];
        select.extend(axes.iter().cloned());
        select.extend(wanted.iter().cloned());
        let df = read_sources(configs, Some(&select))?;
        let floats = |name: &str| -> Result<Vec<Option<f64>>> {
            Ok(df.column(name)?.f64()?.iter().collect())
        };
        let ids = df.column("config_id")?.u64()?.iter().map(|v| v.unwrap_or(u64::MAX)).collect();
        let ok = df.column("status")?.str()?.iter().map(|s| s == Some("ok")).collect();
        let mut columns = BTreeMap::new();
        for a in &axes {
            columns.insert(a.clone(), floats(a)?);
        }
        for c in &wanted {
            columns.insert(c.clone(), floats(c)?);
        }
        let axes = axes
            .iter()
            .map(|a| (a.clone(), columns[a].iter().map(|v| v.unwrap_or(f64::NAN)).collect()))
            .collect();
        Ok(Self { ids, ok, axes, columns })
    }

    /// The rows in the order the searches start from them: the feasible under
    /// `bounds` by the objective (signed by `sign`, missing last), then the
    /// infeasible by their total relative violation.
    fn order(&self, objective: &str, sign: f64, bounds: &[Bound]) -> (Vec<usize>, usize) {
        let n = self.ids.len();
        let violation = |i: usize| -> f64 {
            if !self.ok[i] {
                return f64::INFINITY;
            }
            bounds
                .iter()
                .map(|b| match self.columns[&b.column][i] {
                    Some(v) => (-slack(b, v)).max(0.0),
                    None => 1.0,
                })
                .sum()
        };
        let objective_of = |i: usize| self.columns[objective][i].map_or(f64::NAN, |v| sign * v);
        let mut rows: Vec<(usize, f64, f64)> =
            (0..n).map(|i| (i, violation(i), objective_of(i))).collect();
        let feasible = rows.iter().filter(|r| r.1 == 0.0).count();
        rows.sort_by(|a, b| {
            let key = |r: &(usize, f64, f64)| if r.1 == 0.0 { (0.0, r.2) } else { (r.1, 0.0) };
            let (ka, kb) = (key(a), key(b));
            ka.0.total_cmp(&kb.0)
                .then(ka.1.is_nan().cmp(&kb.1.is_nan()))
                .then(ka.1.total_cmp(&kb.1))
                .then(a.0.cmp(&b.0))
        });
        (rows.into_iter().map(|r| r.0).collect(), feasible)
    }
}

/// `bounds` with the bound on `columns` at `side` set to `value` (added where the
/// study has none).
fn with_front(bounds: &[Bound], columns: &[String], side: Side, value: f64) -> Vec<Bound> {
    let mut out: Vec<Bound> = bounds
        .iter()
        .filter(|b| !(columns.contains(&b.column) && b.side == side))
        .cloned()
        .collect();
    out.extend(columns.iter().map(|c| Bound { column: c.clone(), side, value }));
    out
}

/// `bounds` without those on `objective`'s own column: the bounds of a front's
/// searches, which trace the objective (a bound on it would cut the front where the
/// objective crosses its limit, and the crossing could not be found).
fn without_objective(bounds: Vec<Bound>, objective: &str) -> Vec<Bound> {
    bounds.into_iter().filter(|b| b.column != objective).collect()
}

/// Runs the study's `[optimize]` over the ranked configurations `configs`, writing
/// `optimize-evaluations/` and `optimum.parquet` into `out`; `None` without one.
pub fn optimize(
    study: &Study,
    configs: &[Source],
    out: &ResultsWriter,
    pool: &rayon::ThreadPool,
    settings: verify::Settings,
    listing: &Listing<'_>,
) -> Result<Option<Optimized>> {
    let Some(opt) = &study.optimize else { return Ok(None) };
    let started = std::time::Instant::now();
    let names: Vec<String> = opt.variables.iter().map(|v| v.name.clone()).collect();
    let schema = Schema::optimize(study, &names);
    let objective = schema.source(&opt.objective).expect("a validated objective's column");
    let problem = Problem {
        study,
        opt,
        schema,
        objective,
        sign: if opt.order == Order::Asc { 1.0 } else { -1.0 },
        stride: opt.max_evaluations as u64,
    };
    let design =
        Design::read(configs, study, opt).context("reading the design's configurations")?;
    // Searches are numbered in the order they are made: their ids follow.
    let next = std::cell::Cell::new(0u64);
    let number = || {
        next.set(next.get() + 1);
        next.get() - 1
    };
    let tasks_from = |bounds: &[Bound], front: Option<f64>| -> Vec<Task> {
        let (order, _) = design.order(&opt.objective, problem.sign, bounds);
        let mut starts: Vec<Vec<f64>> = Vec::new();
        for row in order {
            let x = problem.start_of(&design, row);
            if !starts.iter().any(|s| s.iter().zip(&x).all(|(a, b)| a.to_bits() == b.to_bits())) {
                starts.push(x);
            }
            if starts.len() == opt.starts {
                break;
            }
        }
        starts
            .into_iter()
            .map(|start| Task { index: number(), bounds: bounds.to_vec(), start, front })
            .collect()
    };
    let run_all = |tasks: Vec<Task>| -> Result<Vec<Ran>> {
        pool.install(|| tasks.into_par_iter().map(|t| problem.run(t, out, listing)).collect())
    };

    // The problem.
    let mut ran = run_all(tasks_from(&study.constraints, None))?;
    let problem_runs = ran.len();
    let best_run = best_of(&problem, &ran[..problem_runs]);
    let best = best_run.map(|k| optimum_of(&problem, &ran[k], &study.constraints, settings, true));

    // What relaxing each binding bound buys, from the optimum.
    let mut relaxations = Vec::new();
    if let (Some(k), Some(b)) = (best_run, &best) {
        let at = ran[k].best.expect("a best run has a best point");
        let x: Vec<f64> = problem.schema.point(&ran[k].records[at]).to_vec();
        let binding: Vec<usize> = (0..study.constraints.len())
            .filter(|&j| b.binding.contains(&study.constraints[j].name()))
            .collect();
        let tasks: Vec<Task> = binding
            .iter()
            .map(|&j| {
                let mut bounds = study.constraints.clone();
                let limit = bounds[j].value;
                let loosen = RELAX * if limit == 0.0 { 1.0 } else { limit.abs() };
                bounds[j].value = match bounds[j].side {
                    Side::Max => limit + loosen,
                    Side::Min => limit - loosen,
                };
                Task { index: number(), bounds, start: x.clone(), front: None }
            })
            .collect();
        let relaxed = run_all(tasks)?;
        for (&j, r) in binding.iter().zip(&relaxed) {
            let objective = r.best.and_then(|i| {
                let rec = &r.records[i];
                problem
                    .schema
                    .clone()
                    .with_bounds(&r.task.bounds)
                    .feasible(rec)
                    .then(|| Schema::at(rec, problem.objective).unwrap_or(f64::NAN))
            });
            let base = b.configuration.value(&opt.objective);
            let bound = &study.constraints[j];
            relaxations.push(summary::Relaxation {
                bound: bound.name(),
                column: bound.column.clone(),
                limit: bound.value,
                relaxed: r.task.bounds[j].value,
                objective,
                change: objective.zip(base).map(|(o, b)| o - b),
            });
        }
        ran.extend(relaxed);
    }

    // The trade-off, by epsilon-constraint on the front's bound.
    let mut front_rows: Vec<(usize, f64)> = Vec::new();
    let front = match &opt.front {
        None => None,
        Some(f) => {
            let searched = |v: f64| {
                let bounds = with_front(&study.constraints, &f.columns, f.side, v);
                without_objective(bounds, &opt.objective)
            };
            let mut tasks = Vec::new();
            for &v in &f.values {
                tasks.extend(tasks_from(&searched(v), Some(v)));
            }
            let first = ran.len();
            ran.extend(run_all(tasks)?);
            let mut points = Vec::new();
            for &v in &f.values {
                let bounds = searched(v);
                let of: Vec<usize> =
                    (first..ran.len()).filter(|&k| ran[k].task.front == Some(v)).collect();
                let runs: Vec<&Ran> = of.iter().map(|&k| &ran[k]).collect();
                let best_k = best_of_refs(&problem, &runs).map(|i| of[i]);
                if let Some(k) = best_k {
                    front_rows.push((k, v));
                }
                let (order, feasible) = design.order(&opt.objective, problem.sign, &bounds);
                let grid_best =
                    (feasible > 0).then(|| design.columns[&opt.objective][order[0]]).flatten();
                let optimum =
                    best_k.map(|k| optimum_of(&problem, &ran[k], &bounds, settings, false));
                let breaks_objective_bounds = optimum
                    .as_ref()
                    .filter(|o| o.feasible)
                    .and_then(|o| o.configuration.value(&opt.objective))
                    .map(|x| problem.objective_breaks(x))
                    .unwrap_or_default();
                points.push(FrontPoint { value: v, optimum, grid_best, breaks_objective_bounds });
            }
            Some(trade_off(&problem, f, points))
        }
    };

    // optimum.parquet: each problem search's best, then each front point's.
    let mut rows: Vec<(usize, Option<f64>)> = (0..problem_runs).map(|k| (k, None)).collect();
    rows.extend(front_rows.iter().map(|&(k, v)| (k, Some(v))));
    let mut table = optimum_table(&problem, &ran, &rows)?;
    let optimum_digest = out.parquet(OPTIMUM, &mut table)?;

    let grid_best = {
        let (order, feasible) = design.order(&opt.objective, problem.sign, &study.constraints);
        (feasible > 0).then(|| {
            let mut c = grid_configuration(study, design.ids[order[0]]);
            c.verdict = crate::verdict::judge_column(study, &opt.objective, &c);
            c
        })
    };
    let evaluations: u64 = ran.iter().map(|r| r.records.len() as u64).sum();
    let mut parts: Vec<Part> = ran.iter().map(|r| r.part.clone()).collect();
    parts.sort_by_key(|p| p.first_id);
    let span = next.get() * problem.stride;
    let summary = OptimizeSummary {
        definition: format!(
            "local searches by COBYLA (Powell 1994; the cobyla crate, a port of NLopt 2.7.1) of {} ({}) over {} between their ranges' ends, each started from one of the {} best feasible (else least infeasible) configurations of the design, under every bound of [constraints] held with a margin of {MARGIN:e} of its limit (a front's searches without the bounds on the objective's own column, which would cut the front: a point says which of them it breaks), to a relative tolerance of {} on the objective and the variables (a fraction of each range), at most {} evaluations a search, each by the sweep's route; the best optimum and each front point evaluated again by the reference route, feasible only if they meet every bound there too; a bound binds within {BINDS_WITHIN:e} of its limit, and is relaxed by {} % of it to see what it costs",
            opt.objective,
            if opt.order == Order::Asc { "minimised" } else { "maximised" },
            names.join(", "),
            opt.starts,
            opt.tolerance,
            opt.max_evaluations,
            RELAX * 100.0,
        ),
        objective: opt.objective.clone(),
        order: opt.order,
        variables: opt
            .variables
            .iter()
            .map(|a: &Axis| {
                let (lo, hi) = a.range();
                summary::Axis {
                    name: a.name.clone(),
                    values: vec![lo, hi],
                    effect: a.effect.to_string(),
                }
            })
            .collect(),
        searches: ran.len() as u64,
        evaluations,
        unconverged: ran.iter().filter(|r| !r.converged).count() as u64,
        wall_time_s: started.elapsed().as_secs_f64(),
        best,
        grid_best,
        relaxations,
        front,
    };
    let parts = PhaseParts { evaluations: span, start: 0, end: span, parts };
    let replayed = (ran.iter().filter(|r| r.replayed).count() as u64, ran.len() as u64);
    Ok(Some(Optimized { summary, parts, optimum_digest, replayed }))
}

/// The index (into `runs`) of the best of `runs`' best points: the feasible (under
/// each search's bounds) of least signed objective, else the least infeasible.
fn best_of(p: &Problem<'_>, runs: &[Ran]) -> Option<usize> {
    best_of_refs(p, &runs.iter().collect::<Vec<_>>())
}

fn best_of_refs(p: &Problem<'_>, runs: &[&Ran]) -> Option<usize> {
    let key = |r: &Ran| -> Option<(f64, f64)> {
        let rec = &r.records[r.best?];
        let violation: f64 =
            p.slacks(rec, &r.task.bounds, &r.places).iter().map(|s| (-s).max(0.0)).sum();
        Some(if violation == 0.0 { (0.0, p.objective(rec)) } else { (violation, 0.0) })
    };
    (0..runs.len()).filter(|&k| key(runs[k]).is_some()).reduce(|a, b| {
        let (ka, kb) = (key(runs[a]).expect("filtered"), key(runs[b]).expect("filtered"));
        if kb.0.total_cmp(&ka.0).then(kb.1.total_cmp(&ka.1)).is_lt() { b } else { a }
    })
}

/// The best point of `run`, verified by the reference route (its `[robust]` cases
/// too where `robust`: the optimum, not each front point), as the summary lists an
/// optimum under `bounds`.
fn optimum_of(
    p: &Problem<'_>,
    run: &Ran,
    bounds: &[Bound],
    settings: verify::Settings,
    robust: bool,
) -> Optimum {
    let at = run.best.expect("a run listed has a best point");
    let fast = &run.records[at];
    let schema = p.schema.clone().with_bounds(bounds);
    let eval = Evaluator::of(p.study, &schema);
    // The search's own record (the same columns: the bounds add none), its cases'
    // statistics with it.
    let c = check_record(&eval, BASELINE_KEY, fast.clone(), robust);
    let replaced = c.deviates(settings.tolerance);
    let used = if replaced { &c.reference } else { fast };
    let feasible = schema.feasible(used) && schema.feasible(&c.reference);
    let binding = binding(&schema, used);
    // The bounds it breaks, by the schema's own check, with their values where held.
    let broken = schema
        .violations(used)
        .into_iter()
        .filter_map(|k| {
            let b = &schema.bounds[k].0;
            let value = schema.bound_value(used, k)?;
            Some(summary::Broken { bound: b.name(), column: b.column.clone(), value })
        })
        .collect();
    let mut configuration = Configuration::of(&schema, used, None, None);
    configuration.axes.clear();
    configuration.verdict = crate::verdict::judge_column(p.study, &p.opt.objective, &configuration);
    let variables =
        p.opt.variables.iter().zip(schema.point(used)).map(|(v, &x)| (v.name.clone(), x)).collect();
    Optimum {
        search: run.task.index,
        eval_id: used.id,
        variables,
        configuration,
        feasible,
        converged: run.converged,
        evaluations: run.records.len() as u64,
        binding,
        broken,
        deviation: Deviation(c.worst().0),
        replaced,
    }
}

/// The trade-off of `points` along `f`: whether it is monotone, where an exposure
/// reaches the action value.
fn trade_off(
    p: &Problem<'_>,
    f: &study_spec::FrontSpec,
    points: Vec<FrontPoint>,
) -> summary::TradeOff {
    let objective = |pt: &FrontPoint| {
        pt.optimum
            .as_ref()
            .filter(|o| o.feasible)
            .and_then(|o| o.configuration.value(&p.opt.objective))
    };
    // From the tightest value to the loosest.
    let mut order: Vec<usize> = (0..points.len()).collect();
    if f.side == Side::Min {
        order.reverse();
    }
    let values: Vec<(f64, Option<f64>)> =
        order.iter().map(|&i| (points[i].value, objective(&points[i]))).collect();
    let slack = p.opt.tolerance.max(1e-9);
    let monotone = values.windows(2).all(|w| match (w[0].1, w[1].1) {
        (Some(a), Some(b)) => p.sign * (b - a) <= slack * a.abs().max(b.abs()) + 1e-12,
        _ => true,
    });
    let exposure = ["a8", "a8_z", "a8_x"].contains(&p.opt.objective.as_str());
    let target = (exposure && p.opt.order == Order::Asc).then(|| {
        let (reached_at, reached_by) = crossing(&values, ACTION_VALUE);
        summary::Target {
            objective: ACTION_VALUE,
            what: "the action value of Directive 2002/44/EC".to_owned(),
            reached_at,
            reached_by,
        }
    });
    summary::TradeOff { columns: f.columns.clone(), side: f.side, points, monotone, target }
}

/// Where a front `values` (bound values from the tightest to the loosest, each with
/// its optimum's objective, `None` where no design is feasible) first falls to
/// `goal`: `(Some(at), None)` where it is bracketed (linear between the point above
/// and the point at or below it) or where the tightest value already reaches it;
/// `(None, Some(v))` where the point before has no feasible design, so the crossing
/// lies between that value and `v`; `(None, None)` where no point reaches it.
fn crossing(values: &[(f64, Option<f64>)], goal: f64) -> (Option<f64>, Option<f64>) {
    let Some(i) = values.iter().position(|(_, o)| o.is_some_and(|o| o <= goal)) else {
        return (None, None);
    };
    let (v, o) = (values[i].0, values[i].1.expect("found above"));
    match i.checked_sub(1).map(|j| values[j]) {
        None => (Some(v), None),
        Some((v0, Some(o0))) => (Some(v0 + (v - v0) * (o0 - goal) / (o0 - o)), None),
        Some((_, None)) => (None, Some(v)),
    }
}

/// Configuration `id` of the design as the summary lists it, with the reference to
/// set an optimum against (its record is evaluated again here by the sweep's route:
/// the same numbers the parts hold, bit for bit).
fn grid_configuration(study: &Study, id: u64) -> Configuration {
    let schema = Schema::configs(study);
    let c = study.config(id);
    let eval = Evaluator::of(study, &schema);
    let r = eval.record(id, id, c.axis_values.clone(), c.params, &mut Scratch::default());
    Configuration::of(&schema, &r, Some(id), None)
}

/// `optimum.parquet`: the best point of each of `rows` (a run and the front value
/// it is of), as the evaluations' rows, with `front_value`, `converged`,
/// `evaluations` and `binding`.
fn optimum_table(p: &Problem<'_>, ran: &[Ran], rows: &[(usize, Option<f64>)]) -> Result<DataFrame> {
    let mut frames: Vec<DataFrame> = Vec::new();
    let (mut front, mut converged, mut evaluations, mut binding) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut breaks: Vec<String> = Vec::new();
    for &(k, v) in rows {
        let run = &ran[k];
        let Some(at) = run.best else { continue };
        let rec = &run.records[at];
        let schema = p.schema.clone().with_bounds(&run.task.bounds);
        frames.push(schema.frame(std::slice::from_ref(rec))?);
        front.push(v);
        converged.push(run.converged);
        evaluations.push(run.records.len() as u64);
        binding.push(self::binding(&schema, rec).join(","));
        // A front's searches leave out the study's bounds on the objective: the ones
        // its point breaks (none on the problem's rows, which hold them).
        let broken = match (v, Schema::at(rec, p.objective)) {
            (Some(_), Some(x)) => p.objective_breaks(x),
            _ => Vec::new(),
        };
        breaks.push(broken.join(","));
    }
    let mut df = match frames.split_first() {
        Some((first, rest)) => {
            let mut df = first.clone();
            for f in rest {
                df.vstack_mut(f)?;
            }
            df
        }
        None => p.schema.frame(&[])?,
    };
    df.with_column(Column::new("front_value".into(), front))?;
    df.with_column(BooleanChunked::from_slice("converged".into(), &converged).into_column())?;
    df.with_column(UInt64Chunked::from_vec("evaluations".into(), evaluations).into_column())?;
    df.with_column(Column::new("binding".into(), binding))?;
    df.with_column(Column::new("breaks_objective_bounds".into(), breaks))?;
    df.rechunk_mut();
    Ok(df)
}

#[cfg(test)]
mod tests {
    use study_spec::{Bound, Side};

    use super::{crossing, slack, without_objective};

    fn bound(column: &str, side: Side, value: f64) -> Bound {
        Bound { column: column.to_owned(), side, value }
    }

    #[test]
    fn a_slack_is_the_distance_inside_a_bound_over_its_limit() {
        // By hand: 0.04 under a max of 0.05 is 0.2 of the limit inside; 0.0005 over a
        // min of 0.001 is half the limit outside; a limit of 0 is taken over 1
        // (round-off only, 1e-15).
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15;
        assert!(close(slack(&bound("sag_c1", Side::Max, 0.05), 0.04), 0.2));
        assert!(close(slack(&bound("sag_s", Side::Min, 0.001), 0.0005), -0.5));
        assert!(close(slack(&bound("mode1_zeta", Side::Min, 0.0), 0.25), 0.25));
        assert!(close(slack(&bound("a8", Side::Max, -2.0), -1.0), -0.5));
    }

    #[test]
    fn a_front_s_searches_keep_every_bound_but_those_on_the_objective() {
        let bounds = vec![
            bound("a8", Side::Max, 0.5),
            bound("sag_c1", Side::Max, 0.06),
            bound("a8", Side::Min, 0.1),
        ];
        let kept = without_objective(bounds, "a8");
        assert_eq!(kept, [bound("sag_c1", Side::Max, 0.06)]);
    }

    #[test]
    fn a_crossing_is_interpolated_only_between_two_feasible_points() {
        // Linear between (0.035, 0.5064) and (0.04, 0.4598): 0.5 at
        // 0.035 + 0.005 * 0.0064 / 0.0466 (tolerance: round-off, 1e-15 relative).
        let front = [(0.03, None), (0.035, Some(0.5064)), (0.04, Some(0.4598))];
        let (at, by) = crossing(&front, 0.5);
        let expected = 0.035 + 0.005 * 0.0064 / 0.0466;
        assert!((at.unwrap() / expected - 1.0).abs() < 1e-15 && by.is_none(), "{at:?}");
        // The tighter point has no feasible design: no crossing to interpolate, only
        // the first value known to reach it.
        let front = [(0.03, None), (0.035, None), (0.04, Some(0.4598))];
        assert_eq!(crossing(&front, 0.5), (None, Some(0.04)));
        // Reached at the tightest value already; never reached.
        assert_eq!(crossing(&[(0.04, Some(0.45)), (0.05, Some(0.4))], 0.5), (Some(0.04), None));
        assert_eq!(crossing(&[(0.04, Some(0.6)), (0.05, None)], 0.5), (None, None));
    }
}
