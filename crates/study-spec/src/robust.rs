//! `[robust]`: every configuration evaluated in several cases (scenarios, and draws
//! of production tolerances within each), and the statistics of its metrics over
//! them as result columns of their own.
//!
//! The cases of a configuration, in order: for each scenario (without scenarios,
//! the configuration itself), the scenario's own evaluation (with scenarios), then
//! its `samples` draws of the tolerances. With scenarios the configuration itself is
//! one too, first (`nominal`, which changes nothing, unless `nominal = false`), so
//! that its driver and rubber are among the cases. The statistics (`_best`,
//! `_worst`, `_mean`, `_q..`, `_p_exceed`) are taken over the draws, or over the
//! scenarios' own evaluations when `samples = 0`; `sc_{scenario}_{m}` is a written
//! scenario's own evaluation; `p_feasible` and `{column}_p_break` are the shares of
//! those cases that meet every bound of `[constraints]` on a metric column, and that
//! break the bounds on one column.

use analysis::robust::{Draws, inverse_normal};
use solver_core::{Param, Params};

use crate::Metric;

/// `[robust]`, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Robust {
    /// The metric columns summarised, in the order written.
    pub metrics: Vec<RobustMetric>,
    /// The quantiles reported, each in (0, 1), increasing.
    pub quantiles: Vec<f64>,
    /// Tolerance draws per scenario (0: none).
    pub samples: u64,
    /// The draws' seed.
    pub seed: u64,
    /// Whether every case is written as a row of `cases/`.
    pub keep_cases: bool,
    /// The scenarios (none: the configuration itself), the nominal one first where
    /// it is one.
    pub scenarios: Vec<Scenario>,
    /// The study's bounds on metric columns, held over the cases (`p_feasible`,
    /// `{column}_p_break`); filled once `[constraints]` is resolved.
    pub bounds: Vec<CaseBound>,
    /// The tolerances drawn on top of each scenario.
    pub tolerances: Vec<Tolerance>,
    /// The calibrated parameters drawn from the fit's distribution
    /// (`from = "calibration"`), after the tolerances.
    pub calibrated: Option<CalibratedDraws>,
    /// The result columns `[robust]` adds, in schema order.
    pub columns: Vec<RobustColumn>,
}

/// One metric column that `[robust]` summarises.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustMetric {
    /// The column (`a8`, `seat_combined_peak_28hz`).
    pub column: String,
    /// Its metric.
    pub metric: Metric,
    /// Its drum point (0 where it does not depend on one).
    pub drum: usize,
    /// Whether its worst case is its smallest (a metric the study ranks largest
    /// first), else its largest.
    pub smallest_worst: bool,
    /// The value whose exceedance share is reported (`exceed`), if any.
    pub exceed: Option<f64>,
}

/// A bound of `[constraints]` on a metric column, as the cases hold it.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseBound {
    /// The bound.
    pub bound: crate::Bound,
    /// Its column's metric.
    pub metric: Metric,
    /// Its column's drum point (0 where it does not depend on one).
    pub drum: usize,
    /// The index of its column's `_p_break` column in [`Robust::columns`].
    pub column: usize,
}

/// A named set of changes to a configuration's parameters: values set, then factors.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Its name (letters, digits, `_`): columns `sc_{name}_{metric}`.
    pub name: String,
    /// Parameters set to a value.
    pub set: Vec<(Param, f64)>,
    /// Parameters multiplied by a factor.
    pub factor: Vec<(Param, f64)>,
    /// The key of its draws: its index among the written scenarios, or
    /// [`NOMINAL_KEY`] for the nominal one (so that adding it changes no other's).
    pub key: u64,
}

/// The name of the scenario that is the configuration itself.
pub const NOMINAL: &str = "nominal";

/// The draws' key of the nominal scenario.
pub const NOMINAL_KEY: u64 = u64::MAX;

/// Names a written scenario may not take: the report's labels of a robust table's
/// columns (a quantile's `q..` too).
pub const RESERVED_NAMES: [&str; 5] = [NOMINAL, "baseline", "best", "worst", "mean"];

impl Scenario {
    /// Whether it is the configuration itself.
    pub fn is_nominal(&self) -> bool {
        self.key == NOMINAL_KEY
    }

    /// The scenario applied to `p`.
    pub fn apply(&self, p: &mut Params) {
        for &(q, v) in &self.set {
            p.set(q, v);
        }
        for &(q, f) in &self.factor {
            p.set(q, p.get(q) * f);
        }
    }
}

/// How a tolerance's relative deviation `u` is drawn (`uniform`, `normal` in the
/// summary).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform in `[-relative, relative]`.
    Uniform,
    /// Normal with mean 0 and standard deviation `relative`.
    Normal,
}

/// One production tolerance: one draw `u` shared by its parameters, each
/// multiplied by `1 + u`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// The parameters (one batch: one draw for all).
    pub params: Vec<Param>,
    /// The half-width (uniform) or standard deviation (normal), relative.
    pub relative: f64,
    /// The distribution of `u`.
    pub distribution: Distribution,
}

impl Tolerance {
    /// The relative deviation at the draw's coordinate `x` in (0, 1).
    pub fn deviation(&self, x: f64) -> f64 {
        match self.distribution {
            Distribution::Uniform => self.relative * (2.0 * x - 1.0),
            Distribution::Normal => self.relative * inverse_normal(x),
        }
    }
}

/// The calibrated parameters drawn from the fit's normal distribution in `u`
/// (docs/model.md section 15.3): `u = u_case + L z`, `z` independent standard
/// normal (one draw coordinate each), `L` the Cholesky factor of the fit's
/// covariance `C`; `theta = theta_case exp(du)` for a log parameter, `theta_case +
/// du` otherwise, `theta_case` the parameter as the case has it.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibratedDraws {
    /// The calibrated parameters and whether each is varied in ln, in
    /// `[calibrate]`'s order.
    pub params: Vec<(Param, bool)>,
    /// `L`, lower triangular, one row per parameter (a parameter at a bound of its
    /// range: a row and column of zeros). Filled once the fit is done; empty, the
    /// draws move nothing.
    pub cholesky: Vec<Vec<f64>>,
}

impl CalibratedDraws {
    /// Applies the draw's coordinates `x` (in (0, 1), one per parameter) to `p`.
    pub fn apply(&self, p: &mut Params, x: &[f64]) {
        if self.cholesky.is_empty() {
            return;
        }
        let z: Vec<f64> = x.iter().map(|&x| inverse_normal(x)).collect();
        for (i, &(q, log)) in self.params.iter().enumerate() {
            let du: f64 = self.cholesky[i].iter().zip(&z).map(|(l, z)| l * z).sum();
            let v = p.get(q);
            p.set(q, if log { v * du.exp() } else { v + du });
        }
    }
}

/// A statistic over a configuration's cases.
#[derive(Clone, Debug, PartialEq)]
pub enum Stat {
    /// The smallest (or largest, [`RobustMetric::smallest_worst`]): the other end of
    /// the cases from [`Stat::Worst`].
    Best,
    /// The largest (or smallest, [`RobustMetric::smallest_worst`]).
    Worst,
    /// The mean.
    Mean,
    /// The quantile with this index in [`Robust::quantiles`].
    Quantile(usize),
    /// The share of cases strictly above the metric's `exceed` value.
    Exceed,
    /// The scenario with this index, without tolerances.
    Scenario(usize),
    /// How many cases the statistics were taken over (the evaluated ones).
    Cases,
    /// The share of the cases that meet every bound of [`Robust::bounds`].
    Feasible,
    /// The share of the cases that break a bound on this column (its name: the
    /// column's).
    Breaks(String),
}

/// One result column of `[robust]`.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustColumn {
    /// Its name (`a8_q95`, `sc_heavy_driver_a8`, `robust_cases`).
    pub name: String,
    /// The index of its metric in [`Robust::metrics`] (`None` for [`Stat::Cases`]).
    pub metric: Option<usize>,
    /// What it reports.
    pub stat: Stat,
}

/// One case of a configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Case {
    /// The scenario's index (0 without scenarios).
    pub scenario: usize,
    /// The draw (`None`: the scenario's own evaluation).
    pub draw: Option<u64>,
}

/// The column name of quantile `q`: `q95`, `q50`, `q99_5`.
pub fn quantile_name(q: f64) -> String {
    let pct = (q * 100.0 * 1e6).round() / 1e6;
    format!("q{pct}").replace('.', "_")
}

impl Robust {
    /// The result columns of `metrics` under the other settings: per metric its
    /// `_worst`, `_mean`, each quantile, `_p_exceed` if asked, and `sc_{s}_` per
    /// scenario; then `robust_cases`.
    pub fn columns_of(
        metrics: &[RobustMetric],
        quantiles: &[f64],
        scenarios: &[Scenario],
        bounded: &[String],
    ) -> Vec<RobustColumn> {
        let mut out = Vec::new();
        for (k, m) in metrics.iter().enumerate() {
            let mut push =
                |name: String, stat| out.push(RobustColumn { name, metric: Some(k), stat });
            push(format!("{}_best", m.column), Stat::Best);
            push(format!("{}_worst", m.column), Stat::Worst);
            push(format!("{}_mean", m.column), Stat::Mean);
            for (j, &q) in quantiles.iter().enumerate() {
                push(format!("{}_{}", m.column, quantile_name(q)), Stat::Quantile(j));
            }
            if m.exceed.is_some() {
                push(format!("{}_p_exceed", m.column), Stat::Exceed);
            }
            for (j, s) in scenarios.iter().enumerate().filter(|(_, s)| !s.is_nominal()) {
                push(format!("sc_{}_{}", s.name, m.column), Stat::Scenario(j));
            }
        }
        out.push(RobustColumn { name: CASES_COLUMN.to_owned(), metric: None, stat: Stat::Cases });
        if !bounded.is_empty() {
            out.push(RobustColumn {
                name: FEASIBLE_COLUMN.to_owned(),
                metric: None,
                stat: Stat::Feasible,
            });
            out.extend(bounded.iter().map(|c| RobustColumn {
                name: format!("{c}_p_break"),
                metric: None,
                stat: Stat::Breaks(c.clone()),
            }));
        }
        out
    }

    /// The columns of the study's bounds over the cases: `p_feasible`, then each
    /// `{column}_p_break`.
    pub fn bound_columns(&self) -> impl Iterator<Item = &RobustColumn> {
        self.columns.iter().filter(|c| matches!(c.stat, Stat::Feasible | Stat::Breaks(_)))
    }

    /// Cases per scenario: its own evaluation (with scenarios) and the draws.
    fn per_scenario(&self) -> usize {
        usize::from(!self.scenarios.is_empty()) + self.samples as usize
    }

    /// The evaluations of a configuration besides its own: every case.
    pub fn cases(&self) -> usize {
        self.scenarios.len().max(1) * self.per_scenario()
    }

    /// How many cases the statistics are taken over: the draws, or the scenarios'
    /// own evaluations when there are no draws.
    pub fn stat_cases(&self) -> usize {
        if self.samples > 0 {
            self.scenarios.len().max(1) * self.samples as usize
        } else {
            self.scenarios.len()
        }
    }

    /// Case `k` (`k < cases()`) of a configuration.
    pub fn case(&self, k: usize) -> Case {
        let per = self.per_scenario();
        let (scenario, j) = (k / per, k % per);
        let draw = if self.scenarios.is_empty() {
            Some(j as u64)
        } else {
            j.checked_sub(1).map(|d| d as u64)
        };
        Case { scenario, draw }
    }

    /// Whether the statistics are taken over `case`.
    pub fn in_stats(&self, case: Case) -> bool {
        case.draw.is_some() || self.samples == 0
    }

    /// The draws of configuration `key` in scenario `scenario` (`None` without
    /// draws).
    pub fn draws(&self, key: u64, scenario: usize) -> Option<Draws> {
        (self.samples > 0)
            .then(|| {
                let s = self.scenarios.get(scenario).map_or(0, |s| s.key);
                Draws::new(self.samples, self.dims(), self.seed, key, s)
            })
            .and_then(Result::ok)
    }

    /// The coordinates of a draw: one per tolerance, then one per calibrated
    /// parameter.
    pub fn dims(&self) -> usize {
        self.tolerances.len() + self.calibrated.as_ref().map_or(0, |c| c.params.len())
    }

    /// The parameters of `case` of a configuration of parameters `p`: its scenario
    /// applied, then the draw's tolerances (`draws`: the scenario's [`Robust::draws`];
    /// `u`: scratch of [`Robust::dims`] coordinates).
    pub fn params(&self, p: Params, case: Case, draws: Option<&Draws>, u: &mut [f64]) -> Params {
        let mut p = p;
        if let Some(s) = self.scenarios.get(case.scenario) {
            s.apply(&mut p);
        }
        if let (Some(i), Some(d)) = (case.draw, draws) {
            d.point(i, u);
            for (t, &x) in self.tolerances.iter().zip(u.iter()) {
                let f = 1.0 + t.deviation(x);
                for &q in &t.params {
                    p.set(q, p.get(q) * f);
                }
            }
            if let Some(c) = &self.calibrated {
                c.apply(&mut p, &u[self.tolerances.len()..]);
            }
        }
        p
    }
}

/// The column that counts the cases a configuration's statistics were taken over.
pub const CASES_COLUMN: &str = "robust_cases";

/// The column of the share of the cases that meet every bound on a metric column.
pub const FEASIBLE_COLUMN: &str = "p_feasible";

/// The most tolerance draws per scenario.
pub const MAX_SAMPLES: i64 = 100_000;

/// The most scenarios.
pub const MAX_SCENARIOS: usize = 64;

/// The most quantiles: each is a column per metric (a real study asks for a few).
pub const MAX_QUANTILES: usize = 100;

/// The most metric columns summarised: each gives a column per statistic and
/// scenario.
pub const MAX_METRICS: usize = 100;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibrated_draw_moves_u_by_the_cholesky_factor_times_the_normal_scores() {
        // At the coordinates x = (0.975, 0.5, 0.1): z = Phi^-1(x) by AS 241 (1.959964,
        // 0, -1.281552), du = L z by hand; theta = theta_case exp(du) for the log
        // parameter, theta_case + du for the other. 1e-12 relative.
        let l = vec![vec![0.1, 0.0, 0.0], vec![0.05, 0.2, 0.0], vec![0.0, 0.0, 0.0]];
        let d = CalibratedDraws {
            params: vec![(Param::KS, true), (Param::CS, false), (Param::MC, true)],
            cholesky: l,
        };
        let mut p = Params::REFERENCE;
        d.apply(&mut p, &[0.975, 0.5, 0.1]);
        let z0: f64 = 1.959_963_984_540_054;
        let r = Params::REFERENCE;
        assert!((p.k_s / (r.k_s * (0.1 * z0).exp()) - 1.0).abs() < 1e-12, "{}", p.k_s);
        assert!((p.c_s - (r.c_s + 0.05 * z0)).abs() < 1e-12 * r.c_s, "{}", p.c_s);
        assert_eq!(p.m_c.to_bits(), r.m_c.to_bits(), "a parameter at a bound is not drawn");
        // Before the fit (no factor) a draw moves nothing.
        let mut q = Params::REFERENCE;
        CalibratedDraws { cholesky: Vec::new(), ..d }.apply(&mut q, &[0.975, 0.5, 0.1]);
        assert_eq!(q, Params::REFERENCE);
    }
}
