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

use crate::raw::{OneOrMany, RawRobust};
use crate::resolve::{count, invalid, outside, param};
use crate::{Effect, ErrorKind, Metric};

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

/// How a tolerance's relative deviation `u` is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
                Draws::new(self.samples, self.tolerances.len(), self.seed, key, s)
            })
            .and_then(Result::ok)
    }

    /// The parameters of `case` of a configuration of parameters `p`: its scenario
    /// applied, then the draw's tolerances (`draws`: the scenario's [`Robust::draws`];
    /// `u`: scratch of one coordinate per tolerance).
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

/// `[robust]` of `study` (whose columns are its base metrics' alone yet), checked;
/// `rank_by` and `order` are the study's `[rank]` as written (a metric the study
/// ranks largest first has its smallest as its worst).
pub(crate) fn resolve(
    raw: &RawRobust,
    study: &crate::Study,
    rank_by: &str,
    order: crate::Order,
    constrained: &[&String],
) -> Result<Robust, ErrorKind> {
    let columns = crate::columns::metric_columns(study);
    // The bounded metric columns, which the cases hold too.
    let bounded: Vec<String> = constrained
        .iter()
        .filter(|c| columns.iter().any(|m| m.name == ***c))
        .map(|c| (*c).clone())
        .collect();
    if raw.metrics.is_empty() {
        return Err(invalid("robust.metrics", &raw.metrics, "name one or more result columns"));
    }
    if raw.metrics.len() > MAX_METRICS {
        return Err(invalid(
            "robust.metrics",
            raw.metrics.len(),
            format!("at most {MAX_METRICS} metric columns (each gives a column per statistic)"),
        ));
    }
    let ranked: Vec<String> =
        match crate::resolve::metric("rank.by", rank_by, &study.operation_names) {
            Ok(m) => (0..study.drum_tags.len().max(1))
                .map(|d| crate::columns::column_name(study, m, d))
                .collect(),
            Err(_) => Vec::new(),
        };
    let mut metrics: Vec<RobustMetric> = Vec::new();
    for (i, name) in raw.metrics.iter().enumerate() {
        let key = format!("robust.metrics[{i}]");
        let Some(c) = columns.iter().find(|c| &c.name == name) else {
            return Err(match study.metric_named(&key, name) {
                Ok(m) if m.per_drum() => {
                    let tagged: Vec<String> = (0..study.drum_tags.len())
                        .map(|d| crate::columns::column_name(study, m, d))
                        .collect();
                    invalid(
                        key,
                        name,
                        format!(
                            "depends on the drum point: name one of its columns, {}",
                            tagged.join(", ")
                        ),
                    )
                }
                Ok(_) => invalid(key, name, "is not a result column of this study"),
                // A metric column misspelt: suggested from the columns (with their
                // drum tags), else the metrics' list.
                Err(e) => {
                    match crate::suggest::did_you_mean(
                        name,
                        columns.iter().map(|c| c.name.as_str()),
                    ) {
                        Some(s) => {
                            invalid(key, name, format!("unknown metric column {name:?}; {s}"))
                        }
                        None => e,
                    }
                }
            });
        };
        if metrics.iter().any(|m| &m.column == name) {
            return Err(invalid(key, name, "is named twice"));
        }
        metrics.push(RobustMetric {
            column: name.clone(),
            metric: c.metric,
            drum: c.drum,
            smallest_worst: order == crate::Order::Desc && ranked.contains(name),
            exceed: None,
        });
    }
    for (name, &v) in &raw.exceed {
        let key = format!("robust.exceed.{name}");
        let Some(m) = metrics.iter_mut().find(|m| &m.column == name) else {
            let named: Vec<&str> = metrics.iter().map(|m| m.column.as_str()).collect();
            let mut reason =
                format!("`{name}` is not one of robust.metrics ({})", named.join(", "));
            if let Some(s) = crate::suggest::did_you_mean(name, named.iter().copied()) {
                reason.push_str(&format!("; {s}"));
            }
            return Err(invalid(key, v, reason));
        };
        if !v.is_finite() {
            return Err(invalid(key, v, "must be a finite number"));
        }
        m.exceed = Some(v);
    }
    let quantiles = raw.quantiles.clone().unwrap_or_else(|| vec![0.5, 0.95]);
    if quantiles.len() > MAX_QUANTILES {
        return Err(invalid(
            "robust.quantiles",
            quantiles.len(),
            format!("at most {MAX_QUANTILES} quantiles (each is a column per metric)"),
        ));
    }
    for (i, &q) in quantiles.iter().enumerate() {
        let key = format!("robust.quantiles[{i}]");
        if !(q > 0.0 && q < 1.0) {
            return Err(invalid(
                key,
                q,
                "a quantile must be inside (0, 1): 0.95 for the 95th percentile",
            ));
        }
        if i > 0 && q <= quantiles[i - 1] {
            return Err(invalid(key, q, "the quantiles must be in increasing order, each once"));
        }
        if quantiles[..i].iter().any(|&p| quantile_name(p) == quantile_name(q)) {
            return Err(invalid(key, q, "names the same column as an earlier quantile"));
        }
        // Named to a millionth of a percent: a quantile within 5e-9 of 0 or 1 would
        // be a column `_q0` or `_q100`, the best or the worst case by name, not by
        // value.
        let name = quantile_name(q);
        if name == "q0" || name == "q100" {
            return Err(invalid(
                key,
                q,
                format!(
                    "would be the column `{}_{name}` (quantiles are named to 1e-6 %), the name of the {} case: give a quantile from 1e-8 to 1 - 1e-8, or use `_best` and `_worst`",
                    metrics[0].column,
                    if name == "q0" { "smallest" } else { "largest" }
                ),
            ));
        }
    }
    let samples = count("robust.samples", raw.samples.unwrap_or(0), 0, MAX_SAMPLES)?;
    let seed = count("robust.seed", raw.seed.unwrap_or(0), 0, i64::MAX)?;

    // What the axes do to each parameter: a scenario may not set what an axis sets or
    // scales, nor a scenario's factor or a tolerance act on what an axis sets.
    let axis_of = |p: Param, set_only: bool| {
        study.axes.iter().find(|a| match &a.effect {
            Effect::Set(ps) => ps.contains(&p),
            Effect::Scale(terms) => !set_only && terms.iter().any(|&(q, _)| q == p),
        })
    };
    let nominal = raw.nominal.unwrap_or(true);
    let mut scenarios: Vec<Scenario> = Vec::new();
    if nominal && !raw.scenario.is_empty() {
        scenarios.push(Scenario {
            name: NOMINAL.to_owned(),
            set: Vec::new(),
            factor: Vec::new(),
            key: NOMINAL_KEY,
        });
    }
    if raw.scenario.len() > MAX_SCENARIOS {
        return Err(invalid(
            "robust.scenario",
            raw.scenario.len(),
            format!("at most {MAX_SCENARIOS} scenarios"),
        ));
    }
    for (i, s) in raw.scenario.iter().enumerate() {
        let key = |k: &str| format!("robust.scenario[{i}].{k}");
        if s.name.is_empty() || !s.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(invalid(
                key("name"),
                &s.name,
                "must be non-empty, of letters, digits and '_' (it names the scenario's columns)",
            ));
        }
        let quantile_like = s
            .name
            .strip_prefix('q')
            .is_some_and(|r| !r.is_empty() && r.chars().all(|c| c.is_ascii_digit() || c == '_'));
        if RESERVED_NAMES.contains(&s.name.as_str()) || quantile_like {
            return Err(invalid(
                key("name"),
                &s.name,
                format!(
                    "is a label of the report's robust tables ({}, q..): choose another name{}",
                    RESERVED_NAMES.join(", "),
                    if s.name == NOMINAL {
                        "; the configuration itself is the scenario `nominal` already (robust.nominal)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        if scenarios.iter().any(|t| t.name == s.name) {
            return Err(invalid(key("name"), &s.name, "two scenarios of one name"));
        }
        if s.set.is_empty() && s.factor.is_empty() {
            return Err(invalid(
                key("name"),
                &s.name,
                "changes nothing: give `set = { .. }` and/or `factor = { .. }`",
            ));
        }
        let mut set = Vec::new();
        for (name, &v) in &s.set {
            let k = key(&format!("set.{name}"));
            let p = param(&k, name)?;
            if let Some(a) = axis_of(p, false) {
                return Err(invalid(
                    k,
                    v,
                    format!(
                        "axis `{}` varies {p} too: a scenario that sets it would undo the axis",
                        a.name
                    ),
                ));
            }
            if !v.is_finite() {
                return Err(invalid(k, v, "must be a finite number"));
            }
            set.push((p, v));
        }
        let mut factor = Vec::new();
        for (name, &f) in &s.factor {
            let k = key(&format!("factor.{name}"));
            let p = param(&k, name)?;
            if s.set.contains_key(name) {
                return Err(invalid(
                    k,
                    f,
                    format!("{p} is also in the scenario's `set`: give it one of the two"),
                ));
            }
            if let Some(a) = axis_of(p, true) {
                return Err(invalid(
                    k,
                    f,
                    format!("axis `{}` sets {p}: vary it there, or not on the axis", a.name),
                ));
            }
            if !(f.is_finite() && f > 0.0) {
                return Err(invalid(k, f, "a factor must be finite and > 0"));
            }
            factor.push((p, f));
        }
        let scenario = Scenario { name: s.name.clone(), set, factor, key: i as u64 };
        let mut p = study.base;
        scenario.apply(&mut p);
        // Scenarios act on no parameter an axis varies, so one that leaves the
        // baseline as it is leaves every configuration so: a copy of `nominal`.
        if Param::ALL.iter().all(|&q| p.get(q).to_bits() == study.base.get(q).to_bits()) {
            let changes: Vec<String> = scenario
                .set
                .iter()
                .map(|(q, v)| format!("{q} = {v} is the baseline's own value"))
                .chain(scenario.factor.iter().map(|(q, f)| format!("{q} x {f} leaves it as it is")))
                .collect();
            return Err(invalid(
                key("name"),
                &s.name,
                format!(
                    "changes nothing on the baseline ({}): the scenario would repeat the configuration's own cases",
                    changes.join("; ")
                ),
            ));
        }
        if let Err(e) = p.validate() {
            return Err(invalid(
                key("name"),
                &s.name,
                format!("makes the baseline roller non-physical: {e}"),
            ));
        }
        if let Some((q, x)) = p.implausible() {
            return Err(invalid(
                key("name"),
                &s.name,
                format!("makes the baseline's {q} = {x}, which {}", outside(q)),
            ));
        }
        scenarios.push(scenario);
    }
    let mut tolerances: Vec<Tolerance> = Vec::new();
    for (i, t) in raw.tolerance.iter().enumerate() {
        let key = |k: &str| format!("robust.tolerance[{i}].{k}");
        let names: Vec<String> = match &t.params {
            OneOrMany::One(n) => vec![n.clone()],
            OneOrMany::Many(ns) => ns.clone(),
        };
        if names.is_empty() {
            return Err(invalid(key("params"), &names, "name one or more parameters"));
        }
        let mut params = Vec::new();
        for (j, n) in names.iter().enumerate() {
            let k = key(&format!("params[{j}]"));
            let p = param(&k, n)?;
            if params.contains(&p) || tolerances.iter().any(|t| t.params.contains(&p)) {
                return Err(invalid(k, n, "is in two tolerances: one draw per parameter"));
            }
            if let Some(a) = axis_of(p, true) {
                return Err(invalid(
                    k,
                    n,
                    format!(
                        "axis `{}` sets {p}: a tolerance on it would move the axis's values",
                        a.name
                    ),
                ));
            }
            params.push(p);
        }
        let distribution = match t.distribution.as_deref() {
            None | Some("uniform") => Distribution::Uniform,
            Some("normal") => Distribution::Normal,
            Some(other) => {
                return Err(invalid(
                    key("distribution"),
                    other,
                    "must be \"uniform\" or \"normal\"",
                ));
            }
        };
        if !(t.relative > 0.0 && t.relative < 1.0) {
            let what = match distribution {
                Distribution::Uniform => "the half-width of u, relative: 0.15 for +-15 %",
                Distribution::Normal => "the standard deviation of u, relative: 0.1 for 10 %",
            };
            return Err(invalid(
                key("relative"),
                t.relative,
                format!("must be inside (0, 1): {what}"),
            ));
        }
        tolerances.push(Tolerance { params, relative: t.relative, distribution });
    }
    if samples > 0 && tolerances.is_empty() {
        return Err(invalid(
            "robust.samples",
            samples,
            "draws of no tolerance: add [[robust.tolerance]] sections, or set samples = 0",
        ));
    }
    if samples == 0 && !tolerances.is_empty() {
        return Err(invalid(
            "robust.samples",
            samples,
            "the tolerances need draws: set samples (64 is a good start)",
        ));
    }
    if scenarios.is_empty() && samples == 0 {
        return Err(invalid(
            "robust",
            "{}",
            "nothing to vary: add [[robust.scenario]] or [[robust.tolerance]] sections",
        ));
    }
    let columns = Robust::columns_of(&metrics, &quantiles, &scenarios, &bounded);
    // Ranked by one of its statistics, largest first: smaller is worse.
    if let Some(k) = columns.iter().find(|c| c.name == rank_by).and_then(|c| c.metric) {
        metrics[k].smallest_worst = order == crate::Order::Desc;
    }
    let mut taken: std::collections::HashSet<String> =
        crate::columns::metric_columns(study).into_iter().map(|c| c.name).collect();
    for c in &columns {
        if !taken.insert(c.name.clone()) {
            return Err(invalid(
                "robust",
                &c.name,
                "two result columns of this name: rename a scenario",
            ));
        }
    }
    let keep_cases = raw.keep_cases.unwrap_or(false);
    Ok(Robust {
        metrics,
        quantiles,
        samples,
        seed,
        keep_cases,
        scenarios,
        bounds: Vec::new(),
        tolerances,
        columns,
    })
}

/// The study's resolved `bounds` that the cases of `robust` hold: those on the
/// metric columns its `_p_break` columns were made for.
pub(crate) fn hold_bounds(robust: &mut Robust, study: &crate::Study, bounds: &[crate::Bound]) {
    let columns = crate::columns::metric_columns(study);
    robust.bounds = bounds
        .iter()
        .filter_map(|b| {
            let m = columns.iter().find(|m| m.name == b.column)?;
            let column = robust
                .columns
                .iter()
                .position(|c| matches!(&c.stat, Stat::Breaks(name) if *name == b.column))?;
            Some(CaseBound { bound: b.clone(), metric: m.metric, drum: m.drum, column })
        })
        .collect();
}
