//! `[robust]`: the metric columns summarised, the quantiles, the scenarios and the
//! tolerances checked against the study (its axes, its baseline, its columns), and
//! the study's bounds that the cases hold; the types are `crate::robust`'s.

use std::collections::HashSet;

use solver_core::Param;

use super::metrics::metric;
use super::values::{count, invalid, outside, param};
use crate::columns::{MetricColumn, column_name, metric_columns};
use crate::raw::{OneOrMany, RawRobust};
use crate::robust::{
    CalibratedDraws, CaseBound, Distribution, MAX_METRICS, MAX_QUANTILES, MAX_SAMPLES,
    MAX_SCENARIOS, NOMINAL, NOMINAL_KEY, RESERVED_NAMES, Robust, RobustMetric, Scenario, Stat,
    Tolerance, quantile_name,
};
use crate::suggest;
use crate::{Axis, Bound, Effect, ErrorKind, Order, Study};

/// `[robust]` of `study` (whose columns are its base metrics' alone yet), checked;
/// `rank_by` and `order` are the study's `[rank]` as written (a metric the study
/// ranks largest first has its smallest as its worst).
pub(super) fn resolve(
    raw: &RawRobust,
    study: &Study,
    rank_by: &str,
    order: Order,
    constrained: &[&String],
) -> Result<Robust, ErrorKind> {
    let columns = metric_columns(study);
    // The bounded metric columns, which the cases hold too.
    let bounded: Vec<String> = constrained
        .iter()
        .filter(|c| columns.iter().any(|m| m.name == ***c))
        .map(|c| (*c).clone())
        .collect();
    let mut metrics = summarised(raw, study, &columns, rank_by, order)?;
    let quantiles = quantiles(raw, &metrics)?;
    let samples = count("robust.samples", raw.samples.unwrap_or(0), 0, MAX_SAMPLES)?;
    let seed = count("robust.seed", raw.seed.unwrap_or(0), 0, i64::MAX)?;
    let scenarios = scenarios(raw, study)?;
    let (tolerances, calibrated) = tolerances(raw, study)?;
    if samples > 0 && tolerances.is_empty() && calibrated.is_none() {
        return Err(invalid(
            "robust.samples",
            samples,
            "draws of no tolerance: add [[robust.tolerance]] sections, or set samples = 0",
        ));
    }
    if samples == 0 && (!tolerances.is_empty() || calibrated.is_some()) {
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
        metrics[k].smallest_worst = order == Order::Desc;
    }
    let mut taken: HashSet<String> = metric_columns(study).into_iter().map(|c| c.name).collect();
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
        calibrated,
        columns,
    })
}

/// The study's resolved `bounds` that the cases of `robust` hold: those on the
/// metric columns its `_p_break` columns were made for.
pub(super) fn hold_bounds(robust: &mut Robust, study: &Study, bounds: &[Bound]) {
    let columns = metric_columns(study);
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

/// `robust.metrics` among the study's metric `columns`, each with its `exceed` of
/// `robust.exceed`; a column of the ranking metric (`rank_by`, in `order`) ranked
/// largest first has its smallest as its worst.
fn summarised(
    raw: &RawRobust,
    study: &Study,
    columns: &[MetricColumn],
    rank_by: &str,
    order: Order,
) -> Result<Vec<RobustMetric>, ErrorKind> {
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
    let ranked: Vec<String> = match metric("rank.by", rank_by, &study.operation_names) {
        Ok(m) => (0..study.drum_tags.len().max(1)).map(|d| column_name(study, m, d)).collect(),
        Err(_) => Vec::new(),
    };
    let mut metrics: Vec<RobustMetric> = Vec::new();
    for (i, name) in raw.metrics.iter().enumerate() {
        let key = format!("robust.metrics[{i}]");
        let Some(c) = columns.iter().find(|c| &c.name == name) else {
            return Err(match study.metric_named(&key, name) {
                Ok(m) if m.per_drum() => {
                    let tagged: Vec<String> =
                        (0..study.drum_tags.len()).map(|d| column_name(study, m, d)).collect();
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
                    match suggest::did_you_mean(name, columns.iter().map(|c| c.name.as_str())) {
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
            smallest_worst: order == Order::Desc && ranked.contains(name),
            exceed: None,
        });
    }
    for (name, &v) in &raw.exceed {
        let key = format!("robust.exceed.{name}");
        let Some(m) = metrics.iter_mut().find(|m| &m.column == name) else {
            let named: Vec<&str> = metrics.iter().map(|m| m.column.as_str()).collect();
            let mut reason =
                format!("`{name}` is not one of robust.metrics ({})", named.join(", "));
            if let Some(s) = suggest::did_you_mean(name, named.iter().copied()) {
                reason.push_str(&format!("; {s}"));
            }
            return Err(invalid(key, v, reason));
        };
        if !v.is_finite() {
            return Err(invalid(key, v, "must be a finite number"));
        }
        m.exceed = Some(v);
    }
    Ok(metrics)
}

/// `robust.quantiles` (0.5 and 0.95 if not given): each inside (0, 1), increasing,
/// and of a column name of its own; `metrics` (one at least) name the columns in
/// the messages.
fn quantiles(raw: &RawRobust, metrics: &[RobustMetric]) -> Result<Vec<f64>, ErrorKind> {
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
    Ok(quantiles)
}

/// The axis of `study` that sets `p`, or (unless `set_only`) scales it. A scenario
/// may not set what an axis sets or scales, nor a scenario's factor or a tolerance
/// act on what an axis sets.
fn axis_of(study: &Study, p: Param, set_only: bool) -> Option<&Axis> {
    study.axes.iter().find(|a| match &a.effect {
        Effect::Set(ps) => ps.contains(&p),
        Effect::Scale(terms) => !set_only && terms.iter().any(|&(q, _)| q == p),
    })
}

/// The scenarios of `[[robust.scenario]]`, the nominal one first where it is one;
/// each changes the baseline of `study`, on no parameter an axis varies, and keeps
/// it physical and a roller's.
fn scenarios(raw: &RawRobust, study: &Study) -> Result<Vec<Scenario>, ErrorKind> {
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
            if let Some(a) = axis_of(study, p, false) {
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
            if let Some(a) = axis_of(study, p, true) {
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
    Ok(scenarios)
}

/// The tolerances of `[[robust.tolerance]]`: each parameter in one at most, and none
/// that an axis of `study` sets.
fn tolerances(
    raw: &RawRobust,
    study: &Study,
) -> Result<(Vec<Tolerance>, Option<CalibratedDraws>), ErrorKind> {
    let mut tolerances: Vec<Tolerance> = Vec::new();
    let mut calibrated: Option<CalibratedDraws> = None;
    for (i, t) in raw.tolerance.iter().enumerate() {
        let key = |k: &str| format!("robust.tolerance[{i}].{k}");
        if let Some(from) = &t.from {
            if from != "calibration" {
                return Err(invalid(
                    key("from"),
                    from,
                    "must be \"calibration\" (the fit's distribution of the calibrated parameters)",
                ));
            }
            for (field, given) in [
                ("params", t.params.is_some()),
                ("relative", t.relative.is_some()),
                ("distribution", t.distribution.is_some()),
            ] {
                if given {
                    return Err(invalid(
                        key(field),
                        from,
                        format!(
                            "a tolerance from the calibration draws the calibrated parameters from the fit: `{field}` is not for it"
                        ),
                    ));
                }
            }
            let Some(c) = &study.calibrate else {
                return Err(invalid(
                    key("from"),
                    from,
                    "the study has no [calibrate] to draw from",
                ));
            };
            if calibrated.is_some() {
                return Err(invalid(
                    key("from"),
                    from,
                    "is given twice: one tolerance from the calibration",
                ));
            }
            calibrated = Some(CalibratedDraws {
                params: c.parameters.iter().map(|q| (q.param, q.log)).collect(),
                cholesky: Vec::new(),
            });
            continue;
        }
        let Some(written) = &t.params else {
            return Err(invalid(
                key("params"),
                "(missing)",
                "name the parameters the tolerance draws (or from = \"calibration\")",
            ));
        };
        let Some(relative) = t.relative else {
            return Err(invalid(
                key("relative"),
                "(missing)",
                "give the tolerance's relative half-width (uniform) or standard deviation (normal)",
            ));
        };
        let names: Vec<String> = match written {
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
            if let Some(a) = axis_of(study, p, true) {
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
        if !(relative > 0.0 && relative < 1.0) {
            let what = match distribution {
                Distribution::Uniform => "the half-width of u, relative: 0.15 for +-15 %",
                Distribution::Normal => "the standard deviation of u, relative: 0.1 for 10 %",
            };
            return Err(invalid(
                key("relative"),
                relative,
                format!("must be inside (0, 1): {what}"),
            ));
        }
        tolerances.push(Tolerance { params, relative, distribution });
    }
    if let Some(c) = &calibrated
        && let Some(t) =
            tolerances.iter().find(|t| t.params.iter().any(|p| c.params.iter().any(|q| q.0 == *p)))
    {
        return Err(invalid(
            "robust.tolerance",
            t.params.iter().map(|p| p.name()).collect::<Vec<_>>(),
            "draws a calibrated parameter, which the tolerance from the calibration draws: one draw per parameter",
        ));
    }
    Ok((tolerances, calibrated))
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use solver_core::Param;

    use super::{axis_of, quantiles, scenarios, tolerances};
    use crate::Metric;
    use crate::Study;
    use crate::raw::{OneOrMany, RawRobust, RawScenario, RawTolerance};
    use crate::robust::{Distribution, NOMINAL_KEY, RobustMetric};

    fn study(extra: &str) -> Study {
        let text = format!("name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n{extra}");
        Study::from_toml(&text, "t.toml").unwrap()
    }

    fn raw() -> RawRobust {
        RawRobust {
            metrics: vec!["seat_aw_28hz".into()],
            quantiles: None,
            exceed: BTreeMap::new(),
            samples: None,
            seed: None,
            keep_cases: None,
            nominal: None,
            scenario: Vec::new(),
            tolerance: Vec::new(),
        }
    }

    fn metrics() -> [RobustMetric; 1] {
        [RobustMetric {
            column: "seat_aw_28hz".into(),
            metric: Metric::SeatAw,
            drum: 0,
            smallest_worst: false,
            exceed: None,
        }]
    }

    fn scenario(name: &str, set: &[(&str, f64)]) -> RawScenario {
        let set = set.iter().map(|&(k, v)| (k.to_owned(), v)).collect();
        RawScenario { name: name.into(), set, factor: BTreeMap::new() }
    }

    fn tolerance(params: &[&str], relative: f64, distribution: Option<&str>) -> RawTolerance {
        RawTolerance {
            params: Some(OneOrMany::Many(params.iter().map(|&p| p.to_owned()).collect())),
            relative: Some(relative),
            distribution: distribution.map(str::to_owned),
            from: None,
        }
    }

    #[test]
    fn quantiles_are_inside_0_1_increasing_and_of_a_column_each() {
        let q = |v: Vec<f64>| quantiles(&RawRobust { quantiles: Some(v), ..raw() }, &metrics());
        assert_eq!(quantiles(&raw(), &metrics()).unwrap(), [0.5, 0.95]);
        assert_eq!(q(vec![0.05, 0.995]).unwrap(), [0.05, 0.995]);
        let e = q(vec![0.9, 0.5]).unwrap_err().to_string();
        assert_eq!(
            e,
            "`robust.quantiles[1]` = 0.5: the quantiles must be in increasing order, each once"
        );
        let e = q(vec![1.0]).unwrap_err().to_string();
        assert!(e.ends_with("a quantile must be inside (0, 1): 0.95 for the 95th percentile"));
        // 0.95 and 0.95 + 1e-10 differ by 1e-8 %, under the 1e-6 % the names resolve:
        // both `q95`.
        let e = q(vec![0.95, 0.95 + 1e-10]).unwrap_err().to_string();
        assert!(e.ends_with(": names the same column as an earlier quantile"), "{e}");
        // 1e-9 is 1e-7 %: named `q0`, the smallest case's name; 1 - 1e-9 `q100`.
        let e = q(vec![1e-9]).unwrap_err().to_string();
        assert!(e.contains("would be the column `seat_aw_28hz_q0`"), "{e}");
        assert!(e.contains("the name of the smallest case"), "{e}");
        let e = q(vec![1.0 - 1e-9]).unwrap_err().to_string();
        assert!(e.contains("`seat_aw_28hz_q100`") && e.contains("largest"), "{e}");
    }

    #[test]
    fn with_scenarios_the_configuration_itself_is_the_first_unless_not_asked() {
        let s = study("");
        assert!(scenarios(&raw(), &s).unwrap().is_empty());
        let heavy = RawRobust { scenario: vec![scenario("heavy", &[("m_s", 120.0)])], ..raw() };
        let got = scenarios(&heavy, &s).unwrap();
        let names: Vec<&str> = got.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["nominal", "heavy"]);
        // The nominal one's draws are keyed apart from the written scenarios' indices.
        assert_eq!((got[0].key, got[1].key), (NOMINAL_KEY, 0));
        assert!(got[0].set.is_empty() && got[0].factor.is_empty());
        let alone = RawRobust { nominal: Some(false), ..heavy };
        let got = scenarios(&alone, &s).unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].name, "heavy");
        // A scenario that sets a parameter to its baseline value is the nominal one again.
        let same = RawRobust { scenario: vec![scenario("same", &[("m_s", 90.0)])], ..raw() };
        let e = scenarios(&same, &s).unwrap_err().to_string();
        assert!(
            e.contains("changes nothing on the baseline (m_s = 90 is the baseline's own value)"),
            "{e}"
        );
    }

    #[test]
    fn an_axis_s_parameter_is_no_scenario_s_or_tolerance_s() {
        let s = study(
            "[[axis]]\nname = \"seat\"\nvalues = [1e4, 2e4]\nset = \"k_s\"\n[[axis]]\nname = \"mass\"\nvalues = [0.9, 1.1]\nscale = { m_s = 1 }\n",
        );
        assert_eq!(axis_of(&s, Param::KS, true).map(|a| a.name.as_str()), Some("seat"));
        // A scale is no set: only a scenario's `set` may not act on it.
        assert!(axis_of(&s, Param::MS, true).is_none());
        assert_eq!(axis_of(&s, Param::MS, false).map(|a| a.name.as_str()), Some("mass"));
        let t = RawRobust { tolerance: vec![tolerance(&["k_s"], 0.1, None)], ..raw() };
        let e = tolerances(&t, &s).unwrap_err().to_string();
        assert_eq!(
            e,
            "`robust.tolerance[0].params[0]` = \"k_s\": axis `seat` sets k_s: a tolerance on it would move the axis's values"
        );
    }

    #[test]
    fn a_tolerance_draws_each_parameter_once_within_a_relative_width_under_1() {
        let s = study("");
        let t = RawRobust {
            tolerance: vec![tolerance(&["c_s"], 0.2, None), tolerance(&["k_d", "c_s"], 0.1, None)],
            ..raw()
        };
        let e = tolerances(&t, &s).unwrap_err().to_string();
        assert_eq!(
            e,
            "`robust.tolerance[1].params[1]` = \"c_s\": is in two tolerances: one draw per parameter"
        );
        let t = RawRobust { tolerance: vec![tolerance(&["c_s"], 1.0, Some("normal"))], ..raw() };
        let e = tolerances(&t, &s).unwrap_err().to_string();
        assert_eq!(
            e,
            "`robust.tolerance[0].relative` = 1.0: must be inside (0, 1): the standard deviation of u, relative: 0.1 for 10 %"
        );
        let t = RawRobust { tolerance: vec![tolerance(&["k_d", "c_d"], 0.15, None)], ..raw() };
        let (got, calibrated) = tolerances(&t, &s).unwrap();
        assert_eq!(got[0].params, [Param::KD, Param::CD]);
        assert_eq!(got[0].distribution, Distribution::Uniform);
        assert_eq!(calibrated, None);
        // From the calibration: only with [calibrate], alone in its section.
        let from = RawTolerance {
            params: None,
            relative: None,
            distribution: None,
            from: Some("calibration".into()),
        };
        let t = RawRobust { tolerance: vec![from], ..raw() };
        let e = tolerances(&t, &s).unwrap_err().to_string();
        assert!(e.contains("the study has no [calibrate] to draw from"), "{e}");
    }
}
