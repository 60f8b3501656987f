//! `[robust]` at evaluation time: a configuration's cases (docs/study-format.md,
//! `[robust]`), each evaluated by a route as any configuration is, and the values of
//! the robust columns from them (`analysis::robust`'s statistics).

use analysis::robust::spread;
use rayon::prelude::*;
use solver_core::{Metrics, Params};
use study_spec::Robust;
use study_spec::robust::{Case, Stat};

/// Cases evaluated between two looks at the stop request of [`values`]: a few
/// milliseconds of work, so that a configuration with many cases stops soon after
/// it is asked to.
pub const CASES_BETWEEN_STOPS: usize = 64;

/// The values of `robust`'s columns (in [`Robust::columns`] order) for the
/// configuration of parameters `p`, its draws keyed by `key`: each case's parameters
/// evaluated by `route` in turn, and handed with its index and outcome to `keep`
/// (the kept cases, if any), in case order. `stop` is asked every
/// [`CASES_BETWEEN_STOPS`] cases; once it says yes, no further case is evaluated and
/// the configuration has no values (`None`).
pub fn values(
    robust: &Robust,
    p: Params,
    key: u64,
    mut route: impl FnMut(Params) -> Result<Metrics, String>,
    mut keep: impl FnMut(usize, Case, Params, &Result<Metrics, String>),
    stop: impl Fn() -> bool,
) -> Option<Vec<Option<f64>>> {
    let mut acc = Accumulator::new(robust);
    let whole = each_case(robust, p, key, |k, case, q| {
        if k % CASES_BETWEEN_STOPS == 0 && stop() {
            return false;
        }
        let outcome = route(q);
        keep(k, case, q, &outcome);
        acc.add(case, &outcome);
        true
    });
    whole.then(|| acc.values())
}

/// [`values`] with the cases evaluated side by side on the current rayon pool,
/// [`CASES_BETWEEN_STOPS`] at a time (the same numbers: the cases are handed to
/// `keep` and taken into the statistics in case order).
pub fn values_in_parallel(
    robust: &Robust,
    p: Params,
    key: u64,
    route: impl Fn(Params) -> Result<Metrics, String> + Sync,
    mut keep: impl FnMut(usize, Case, Params, &Result<Metrics, String>),
    stop: impl Fn() -> bool,
) -> Option<Vec<Option<f64>>> {
    let mut acc = Accumulator::new(robust);
    let mut block = Vec::with_capacity(CASES_BETWEEN_STOPS);
    let mut outcomes = Vec::with_capacity(CASES_BETWEEN_STOPS);
    let mut evaluate = |block: &mut Vec<(usize, Case, Params)>| {
        block.par_iter().map(|&(_, _, q)| route(q)).collect_into_vec(&mut outcomes);
        for (&(k, case, q), outcome) in block.iter().zip(&outcomes) {
            keep(k, case, q, outcome);
            acc.add(case, outcome);
        }
        block.clear();
    };
    let whole = each_case(robust, p, key, |k, case, q| {
        if k % CASES_BETWEEN_STOPS == 0 {
            if stop() {
                return false;
            }
            evaluate(&mut block);
        }
        block.push((k, case, q));
        true
    });
    if !whole {
        return None;
    }
    evaluate(&mut block);
    Some(acc.values())
}

/// The cases `picked` (indices, ascending) of the configuration of parameters `p`
/// (draws keyed by `key`): what each is and its parameters. Only those are kept,
/// whatever the number of cases.
pub fn cases_at(robust: &Robust, p: Params, key: u64, picked: &[usize]) -> Vec<(Case, Params)> {
    let mut out = Vec::with_capacity(picked.len());
    let mut next = picked.iter().peekable();
    each_case(robust, p, key, |k, case, q| {
        if next.peek() == Some(&&k) {
            out.push((case, q));
            next.next();
        }
        next.peek().is_some()
    });
    out
}

/// Each case of the configuration of parameters `p` (draws keyed by `key`), in
/// order: its index, what it is, its parameters; until `f` says to stop (false).
/// Whether every case was handed to `f`.
fn each_case(
    robust: &Robust,
    p: Params,
    key: u64,
    mut f: impl FnMut(usize, Case, Params) -> bool,
) -> bool {
    let mut u = vec![0.0; robust.dims()];
    let mut draws = None;
    for k in 0..robust.cases() {
        let case = robust.case(k);
        if k == 0 || case.scenario != robust.case(k - 1).scenario {
            draws = robust.draws(key, case.scenario);
        }
        if !f(k, case, robust.params(p, case, draws.as_ref(), &mut u)) {
            return false;
        }
    }
    true
}

/// A configuration's cases, taken in case order.
struct Accumulator<'a> {
    robust: &'a Robust,
    /// Per metric, its values over the cases of the statistics.
    cases: Vec<Vec<f64>>,
    /// Per metric and scenario, the scenario's own value.
    own: Vec<Vec<Option<f64>>>,
    /// Cases of the statistics evaluated.
    evaluated: usize,
    /// Of those, the ones that meet every bound of [`Robust::bounds`].
    feasible: usize,
    /// Per column of the robust columns, the cases that break a bound on its
    /// bounded column (zero for the other columns).
    breaks: Vec<usize>,
    /// Scratch of [`Accumulator::add`]: per column, whether this case breaks it (two
    /// bounds of one column break it once).
    broken: Vec<bool>,
}

impl<'a> Accumulator<'a> {
    fn new(robust: &'a Robust) -> Self {
        let n = robust.metrics.len();
        Self {
            robust,
            cases: vec![Vec::with_capacity(robust.stat_cases()); n],
            own: vec![vec![None; robust.scenarios.len()]; n],
            evaluated: 0,
            feasible: 0,
            breaks: vec![0; robust.columns.len()],
            broken: vec![false; robust.columns.len()],
        }
    }

    fn add(&mut self, case: Case, outcome: &Result<Metrics, String>) {
        let Ok(metrics) = outcome else { return };
        let robust = self.robust;
        let stats = robust.in_stats(case);
        self.evaluated += usize::from(stats);
        if stats && !robust.bounds.is_empty() {
            self.broken.fill(false);
            for b in &robust.bounds {
                if !b.bound.admits(b.metric.of(metrics, b.drum)) {
                    self.broken[b.column] = true;
                }
            }
            self.feasible += usize::from(!self.broken.contains(&true));
            for (n, &broken) in self.breaks.iter_mut().zip(&self.broken) {
                *n += usize::from(broken);
            }
        }
        for (j, m) in robust.metrics.iter().enumerate() {
            let Some(v) = m.metric.of(metrics, m.drum) else { continue };
            if case.draw.is_none() && !robust.scenarios.is_empty() {
                self.own[j][case.scenario] = Some(v);
            }
            if stats {
                self.cases[j].push(v);
            }
        }
    }

    fn values(mut self) -> Vec<Option<f64>> {
        let robust = self.robust;
        let spreads: Vec<_> = robust
            .metrics
            .iter()
            .zip(&mut self.cases)
            .map(|(m, values)| spread(values, m.smallest_worst, &robust.quantiles, m.exceed))
            .collect();
        // A share of the evaluated cases (none: no share).
        let share = |n: usize| (self.evaluated > 0).then(|| n as f64 / self.evaluated as f64);
        robust
            .columns
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let Some(j) = c.metric else {
                    return match c.stat {
                        Stat::Feasible => share(self.feasible),
                        Stat::Breaks(_) => share(self.breaks[k]),
                        _ => Some(self.evaluated as f64),
                    };
                };
                let s = spreads[j].as_ref();
                match c.stat {
                    Stat::Best => s.map(|s| s.best),
                    Stat::Worst => s.map(|s| s.worst),
                    Stat::Mean => s.map(|s| s.mean),
                    Stat::Quantile(i) => s.map(|s| s.quantiles[i]),
                    Stat::Exceed => s.and_then(|s| s.exceed),
                    Stat::Scenario(i) => self.own[j][i],
                    Stat::Cases | Stat::Feasible | Stat::Breaks(_) => None,
                }
            })
            .collect()
    }
}

/// The `robust` section of the summary of a study with `robust`, whose evaluated
/// configurations (`ok` of them) are the parts `configs`.
pub fn summary(
    robust: &Robust,
    configs: &[results::store::Source],
    ok: u64,
) -> crate::error::Result<results::summary::RobustSummary> {
    use results::summary::{RobustSummary, ScenarioSummary, ToleranceSummary};
    use study_spec::robust::CASES_COLUMN;
    // The cases each configuration's statistics were taken over, summed (none in an
    // empty slice).
    let counted: f64 = if configs.is_empty() {
        0.0
    } else {
        let df = results::store::read_sources(configs, Some(&[CASES_COLUMN.to_owned()]))?;
        polars::prelude::ChunkAgg::sum(df.column(CASES_COLUMN)?.f64()?).unwrap_or(0.0)
    };
    let statistics_over = robust.stat_cases() as u64;
    let names = |ps: &[(solver_core::Param, f64)]| {
        ps.iter().map(|(p, v)| (p.name().to_owned(), *v)).collect()
    };
    Ok(RobustSummary {
        metrics: robust.metrics.iter().map(|m| m.column.clone()).collect(),
        quantiles: robust.quantiles.clone(),
        exceed: robust.metrics.iter().filter_map(|m| Some((m.column.clone(), m.exceed?))).collect(),
        scenarios: robust
            .scenarios
            .iter()
            .map(|s| ScenarioSummary {
                name: s.name.clone(),
                set: names(&s.set),
                factor: names(&s.factor),
            })
            .collect(),
        tolerances: robust
            .tolerances
            .iter()
            .map(|t| ToleranceSummary {
                params: t.params.iter().map(|p| p.name().to_owned()).collect(),
                relative: t.relative,
                distribution: t.distribution,
            })
            .collect(),
        from_calibration: robust
            .calibrated
            .iter()
            .flat_map(|c| c.params.iter().map(|(p, _)| p.name().to_owned()))
            .collect(),
        samples: robust.samples,
        seed: robust.seed,
        sampler: "per configuration and scenario, a Latin hypercube of `samples` points with one dimension per tolerance (one draw in each of `samples` equal-probability strata of every tolerance, the strata of the tolerances paired by keyed permutations), keyed by (seed, config_id, the scenario's index among the written ones, or 2^64 - 1 for the nominal one): the same draws on any thread count, chunking, shard or resume; a normal tolerance's coordinate p is u = relative Phi^-1(p) (AS 241); the baseline and the [optimize] searches share the draws of one key".to_owned(),
        rule: "the statistics of a metric are taken over its evaluated cases: the tolerance draws of every scenario (with scenarios, the configuration itself is the first, `nominal`, unless robust.nominal = false; without, it is the only one), or the scenarios' own evaluations when samples = 0; worst is the largest (the smallest for a metric ranked largest first) and best the other end, quantiles interpolate linearly between order statistics (NumPy's default), p_exceed is the share of cases strictly above the value; sc_{scenario}_{metric} is a written scenario without tolerances; p_feasible is the share of the cases that meet every bound of [constraints] on a metric column, {column}_p_break the share that break a bound on that column".to_owned(),
        cases_per_configuration: robust.cases() as u64,
        statistics_over,
        cases: ok * robust.cases() as u64,
        failed_cases: (ok * statistics_over).saturating_sub(counted as u64),
        kept: robust.keep_cases,
        columns: robust.columns.iter().map(|c| c.name.clone()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use solver_core::Model;
    use solver_core::fast::{Scratch, evaluate};

    use super::*;

    /// A study of the reference roller at one drum point, its seat's peak at its
    /// worst, mean and median over a heavy driver and the nominal one, 150 draws of
    /// the mounts' tolerance each: 302 cases.
    fn robust() -> (study_spec::Study, Robust) {
        let study = study_spec::Study::from_toml(
            "name = \"r\"\n[model]\npreset = \"reference\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n[robust]\nmetrics = [\"seat_combined_peak_28hz\"]\nquantiles = [0.5]\nsamples = 150\n[[robust.scenario]]\nname = \"heavy\"\nset = { m_s = 130.0 }\n[[robust.tolerance]]\nparams = [\"k_c1\", \"k_c2\"]\nrelative = 0.15\n",
            "r.toml",
        )
        .unwrap();
        let r = study.robust.clone().unwrap();
        (study, r)
    }

    fn route(study: &study_spec::Study) -> impl Fn(Params) -> Result<Metrics, String> + Sync + '_ {
        |q| {
            let m = Model::new(q).map_err(|e| e.to_string())?;
            evaluate(&m, &study.excitation, &mut Scratch::default()).map_err(|e| e.to_string())
        }
    }

    #[test]
    fn the_statistics_are_those_of_the_cases_in_order_on_one_thread_or_several() {
        // Each case handed to `keep` in order, once; the worst, mean and median
        // recomputed from the kept draws' values (the median of 300 values: the mean
        // of the 150th and 151st, linear interpolation); and the cases side by side on
        // three threads give the same bits.
        let (study, r) = robust();
        let (p, key) = (study.base, 7);
        let m = &r.metrics[0];
        let mut kept = Vec::new();
        let keep = |k, case, _, o: &Result<Metrics, String>| {
            kept.push((k, case, o.as_ref().ok().and_then(|x| m.metric.of(x, m.drum))));
        };
        let values = values(&r, p, key, route(&study), keep, || false).expect("not stopped");
        assert_eq!(kept.len(), r.cases());
        assert!(kept.iter().enumerate().all(|(i, (k, _, _))| i == *k), "in order");
        let mut draws: Vec<f64> =
            kept.iter().filter(|(_, c, _)| r.in_stats(*c)).map(|(_, _, v)| v.unwrap()).collect();
        assert_eq!(draws.len(), 300);
        let name = |s: &str| r.columns.iter().position(|c| c.name == s).unwrap();
        let worst = draws.iter().copied().fold(f64::MIN, f64::max);
        let mean = draws.iter().sum::<f64>() / 300.0;
        draws.sort_by(f64::total_cmp);
        let median = 0.5 * (draws[149] + draws[150]);
        assert_eq!(values[name("seat_combined_peak_28hz_worst")], Some(worst));
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() <= 1e-12 * b;
        assert!(close(values[name("seat_combined_peak_28hz_mean")], mean));
        assert!(close(values[name("seat_combined_peak_28hz_q50")], median));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let mut order = Vec::new();
        let side_by_side = pool
            .install(|| {
                values_in_parallel(&r, p, key, route(&study), |k, _, _, _| order.push(k), || false)
            })
            .expect("not stopped");
        assert_eq!(order, (0..r.cases()).collect::<Vec<_>>());
        let bits = |v: &[Option<f64>]| v.iter().map(|x| x.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&side_by_side), bits(&values));
    }

    #[test]
    fn a_stop_request_is_looked_at_every_block_of_cases_and_leaves_no_values() {
        // Asked to stop at its third look (before case 128): one at a time, 128 cases
        // evaluated; side by side, the two blocks before it minus the one not yet
        // run (64); either way no values.
        let (study, r) = robust();
        for parallel in [false, true] {
            let (looks, evaluated) = (AtomicUsize::new(0), AtomicUsize::new(0));
            let stop = || looks.fetch_add(1, Ordering::Relaxed) == 2;
            let counted = |q| {
                evaluated.fetch_add(1, Ordering::Relaxed);
                route(&study)(q)
            };
            let v = if parallel {
                values_in_parallel(&r, study.base, 1, counted, |_, _, _, _| {}, stop)
            } else {
                values(&r, study.base, 1, counted, |_, _, _, _| {}, stop)
            };
            assert!(v.is_none());
            let expected = if parallel { CASES_BETWEEN_STOPS } else { 2 * CASES_BETWEEN_STOPS };
            assert_eq!(evaluated.load(Ordering::Relaxed), expected, "parallel: {parallel}");
        }
    }
}
