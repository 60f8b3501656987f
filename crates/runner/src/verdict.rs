//! The one verdict rule: a verdict names the quantity it judges, and that quantity is
//! the column the ranking (or the optimisation) ranks by where that is an exposure
//! (A(8), one of its axes, or a `[robust]` statistic of one of them); for a ranking
//! by any other metric it is the configuration's own A(8), named as the nominal one
//! where the study has `[robust]` cases. stdout, `rank`, the report and the summary
//! all take their verdicts from [`judge`].

use results::summary::{Configuration, Judgement};
use solver_core::exposure::{ACTION_VALUE, Verdict};
use study_spec::robust::Stat;
use study_spec::{Metric, Study};

use crate::report::format::{num, verdict_short as short};

/// The verdict on configuration `c` of a ranking of `study` by `ranked` (at drum
/// point `drum`); `None` where the study has no day (no A(8)) or `c` holds no value.
pub fn judge(study: &Study, ranked: Metric, drum: usize, c: &Configuration) -> Option<Judgement> {
    if study.excitation.operations.is_empty() {
        return None;
    }
    let column = study_spec::columns::column_name(study, ranked, drum);
    if let Some(label) = exposure_label(ranked) {
        return own(&column, label, c);
    }
    if let Metric::Robust(k) = ranked
        && let Some(judged) = robust_statistic(study, usize::from(k), &column, c)
    {
        return judged;
    }
    nominal(study, c)
}

/// The verdict on `c` of a ranking by `[robust]` column `k` (named `column`):
/// `None` where it is no statistic of an exposure; `Some(None)` where `c` holds no
/// value of it.
fn robust_statistic(
    study: &Study,
    k: usize,
    column: &str,
    c: &Configuration,
) -> Option<Option<Judgement>> {
    let robust = study.robust.as_ref()?;
    let rc = &robust.columns[k];
    let m = &robust.metrics[rc.metric?];
    let label = exposure_label(m.metric)?;
    let Some(value) = c.value(column) else { return Some(None) };
    let verdict = Verdict::of(value);
    let v = num(value);
    let (words, short) = match rc.stat {
        // A quantile judged as the statistic it is: linear interpolation between
        // order statistics, so q95 <= 0.5 is not "95 % of the cases" to the case.
        Stat::Quantile(j) => {
            let q = study_spec::robust::quantile_name(robust.quantiles[j]);
            let nth = crate::report::format::ordinal(robust.quantiles[j]);
            (
                format!(
                    "the {nth} percentile of the cases' {label}, {column} = {v} m/s², {}",
                    verdict.words()
                ),
                format!("{q}: {}", short(Some(verdict))),
            )
        }
        Stat::Worst => match verdict {
            Verdict::BelowAction => (
                format!("every case below the action value {ACTION_VALUE} m/s² ({column} = {v})"),
                "all cases pass".to_owned(),
            ),
            _ => (
                format!("the worst case's {label} {v} m/s², {}", verdict.words()),
                format!("worst case: {}", short(Some(verdict))),
            ),
        },
        Stat::Best => match verdict {
            Verdict::BelowAction => (
                format!("the best case's {label} {v} m/s², {}", verdict.words()),
                format!("best case: {}", short(Some(verdict))),
            ),
            _ => (
                format!(
                    "every case above the action value {ACTION_VALUE} m/s² (the best, {column} = {v})"
                ),
                "every case above action".to_owned(),
            ),
        },
        Stat::Exceed if m.exceed.is_some_and(|x| x.to_bits() == ACTION_VALUE.to_bits()) => {
            let share = format!("{} %", num(value * 100.0));
            return Some(Some(Judgement {
                column: column.to_owned(),
                value,
                verdict: None,
                words: format!("{share} of the cases above the action value {ACTION_VALUE} m/s²"),
                short: format!("{share} above action"),
            }));
        }
        Stat::Mean => (
            format!("the mean {label} over the cases {v} m/s², {}", verdict.words()),
            format!("mean: {}", short(Some(verdict))),
        ),
        Stat::Scenario(i) => {
            let name = &robust.scenarios[i].name;
            (
                format!("in scenario {name}, {label} {v} m/s², {}", verdict.words()),
                format!("{name}: {}", short(Some(verdict))),
            )
        }
        // A share of another value, or a count, is no exposure verdict: the
        // nominal one.
        Stat::Exceed | Stat::Cases | Stat::Feasible | Stat::Breaks(_) => {
            return Some(nominal(study, c));
        }
    };
    Some(Some(Judgement { column: column.to_owned(), value, verdict: Some(verdict), words, short }))
}

/// [`judge`] of a ranking (or an objective) by result column `column`.
pub fn judge_column(study: &Study, column: &str, c: &Configuration) -> Option<Judgement> {
    let columns = study_spec::columns::metric_columns(study);
    match columns.iter().find(|m| m.name == column) {
        Some(m) => judge(study, m.metric, m.drum, c),
        None => nominal(study, c),
    }
}

/// The verdict on `c`'s own A(8): named `nominal` where the study has `[robust]`
/// cases (so that it is not read as theirs).
fn nominal(study: &Study, c: &Configuration) -> Option<Judgement> {
    if study.robust.is_none() {
        return own("a8", "A(8)", c);
    }
    let value = c.a8?;
    let verdict = Verdict::of(value);
    Some(Judgement {
        column: "a8".to_owned(),
        value,
        verdict: Some(verdict),
        words: format!(
            "the nominal A(8) (without the [robust] cases) {} m/s², {}",
            num(value),
            verdict.words()
        ),
        short: format!("nominal: {}", short(Some(verdict))),
    })
}

/// The verdict on `c`'s value of exposure column `column` (`label`: how it is
/// written).
fn own(column: &str, label: &str, c: &Configuration) -> Option<Judgement> {
    let value = c.value(column)?;
    let verdict = Verdict::of(value);
    Some(Judgement {
        column: column.to_owned(),
        value,
        verdict: Some(verdict),
        words: format!("{label} {} m/s², {}", num(value), verdict.words()),
        short: short(Some(verdict)).to_owned(),
    })
}

/// How an exposure metric is written, `None` for any other metric.
fn exposure_label(m: Metric) -> Option<&'static str> {
    match m {
        Metric::A8 => Some("A(8)"),
        Metric::A8Z => Some("A_z(8)"),
        Metric::A8X => Some("A_x(8) (1.4 a_w,x)"),
        _ => None,
    }
}

/// A configuration's day in one sentence: its A(8) and the axis that sets it (the
/// 1.4 of the fore-aft axis named), where that stands, and its VDV against the
/// Directive's 9.1 and 21 m/s^1.75; `None` without a day.
pub fn day_words(c: &Configuration) -> Option<String> {
    use solver_core::exposure::{VDV_ACTION_VALUE, VDV_LIMIT_VALUE};
    let (a8, z, x) = (c.a8?, c.value("a8_z")?, c.value("a8_x")?);
    let axis = if z >= x {
        format!("set by the vertical axis, A_z(8) (A_x(8) = 1.4 a_w,x over the day is {})", num(x))
    } else {
        format!("set by the fore-aft axis, A_x(8) = 1.4 a_w,x over the day (A_z(8) is {})", num(z))
    };
    let vdv = match (c.value("vdv_z"), c.value("vdv_x")) {
        (Some(vz), Some(vx)) => {
            let v = vz.max(vx);
            let stands = if v <= VDV_ACTION_VALUE {
                format!("below the VDV action value {VDV_ACTION_VALUE}")
            } else if v <= VDV_LIMIT_VALUE {
                format!(
                    "above the VDV action value {VDV_ACTION_VALUE}, below its limit value {VDV_LIMIT_VALUE}"
                )
            } else {
                format!("above the VDV limit value {VDV_LIMIT_VALUE}")
            };
            let which = if vz >= vx { "VDV_z" } else { "VDV_x" };
            format!("; VDV {} m/s^1.75 ({which}), {stands}", num(v))
        }
        _ => String::new(),
    };
    Some(format!("A(8) {} m/s², {}, {}{vdv}", num(a8), axis, Verdict::of(a8).words()))
}

/// A listed configuration's day ([`day_words`]) and, where its verdict judges another
/// column than A(8) (a `[robust]` statistic), that verdict beside it.
pub fn best_words(c: &Configuration, verdict: Option<&Judgement>) -> Option<String> {
    let day = day_words(c)?;
    Some(match verdict {
        Some(v) if v.column != "a8" => format!("{day}; by {}: {}", v.column, v.words),
        _ => day,
    })
}

/// The study's answer, first, in plain sentences: the baseline's day, the best
/// design's (the first ranking's best, by its verdict's quantity), the best design
/// between the grid points where `[optimize]` found one, and for `[robust]` the
/// share of the best's cases that pass the action value where the study asks for it
/// (`exceed = { a8 = 0.5 }`). Empty without a day.
pub fn answer(study: &Study, s: &results::summary::Summary) -> Vec<String> {
    let mut out = Vec::new();
    let Some(base) = day_words(&s.baseline) else { return out };
    out.push(format!("the baseline: {base}"));
    let best = s.rankings.first().and_then(|r| Some((r, r.best.first()?)));
    if let Some((r, b)) = best {
        let day = best_words(b, b.verdict.as_ref()).unwrap_or_default();
        let feasible = if study.constraints.is_empty() { "" } else { " feasible" };
        out.push(format!(
            "the best{feasible} configuration by {}, config {}: {day}",
            r.metric_column,
            b.config_id.unwrap_or(0)
        ));
        if let Some(robust) = &s.robust {
            let share = b.value("a8_p_exceed").filter(|_| {
                robust.exceed.get("a8").is_some_and(|&v| v.to_bits() == ACTION_VALUE.to_bits())
            });
            if let Some(p) = share {
                out.push(format!(
                    "over its {} cases, {} % keep A(8) at or below the action value {ACTION_VALUE} m/s²",
                    robust.statistics_over,
                    num((1.0 - p) * 100.0)
                ));
            }
        }
    }
    if let Some(o) = s.optimize.as_ref().and_then(|o| o.best.as_ref()).filter(|o| o.feasible)
        && let Some(day) = day_words(&o.configuration)
    {
        out.push(format!("the best design between the grid points: {day}"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// The day of studies/daily-exposure.toml with `[robust]` over a8 and a heavy
    /// driver.
    fn study() -> Study {
        let text = include_str!("../../../studies/daily-exposure.toml");
        let robust = "\n[robust]\nmetrics = [\"a8\"]\nquantiles = [0.9]\nexceed = { a8 = 0.5 }\n[[robust.scenario]]\nname = \"heavy\"\nset = { m_s = 130.0 }\n";
        Study::from_toml(&format!("{text}{robust}"), "judged.toml").unwrap()
    }

    /// A configuration holding `values`, its own A(8) `a8`.
    fn holding(a8: f64, values: &[(&str, f64)]) -> Configuration {
        let mut metrics: BTreeMap<String, Option<f64>> =
            values.iter().map(|&(k, v)| (k.to_owned(), Some(v))).collect();
        metrics.insert("a8".to_owned(), Some(a8));
        Configuration {
            config_id: Some(0),
            rank: Some(1),
            status: "ok".to_owned(),
            axes: BTreeMap::new(),
            metrics,
            modes: Vec::new(),
            a8: Some(a8),
            a8_verdict: Some(Verdict::of(a8)),
            verdict: None,
        }
    }

    fn robust(s: &Study, name: &str) -> Metric {
        let k = s.robust.as_ref().unwrap().columns.iter().position(|c| c.name == name).unwrap();
        Metric::Robust(k as u16)
    }

    #[test]
    fn a_verdict_judges_the_ranked_statistic_and_names_it() {
        // The nominal A(8) passes (0.45) where the cases do not: each verdict
        // follows the column ranked by, never the nominal number beside it.
        let s = study();
        let c = holding(
            0.45,
            &[
                ("a8_q90", 0.62),
                ("a8_worst", 1.3),
                ("a8_best", 0.38),
                ("a8_p_exceed", 0.48),
                ("sc_heavy_a8", 0.4),
            ],
        );
        // The share above the action value, as the share it is (no verdict of its own).
        let e = judge(&s, robust(&s, "a8_p_exceed"), 0, &c).unwrap();
        assert_eq!((e.short.as_str(), e.verdict), ("48 % above action", None));
        let b = judge(&s, robust(&s, "a8_best"), 0, &c).unwrap();
        assert_eq!(b.short, "best case: passes");
        let q = judge(&s, robust(&s, "a8_q90"), 0, &c).unwrap();
        assert_eq!(
            (q.column.as_str(), q.verdict),
            ("a8_q90", Some(Verdict::BetweenActionAndLimit))
        );
        assert_eq!(
            (q.words.as_str(), q.short.as_str()),
            (
                "the 90th percentile of the cases' A(8), a8_q90 = 0.62 m/s², above the action value 0.5, below the limit value 1.15",
                "q90: above action"
            )
        );
        let w = judge(&s, robust(&s, "a8_worst"), 0, &c).unwrap();
        assert_eq!(w.verdict, Some(Verdict::AboveLimit));
        assert_eq!(w.short, "worst case: above limit");
        let h = judge(&s, robust(&s, "sc_heavy_a8"), 0, &c).unwrap();
        assert_eq!((h.short.as_str(), h.value.to_bits()), ("heavy: passes", 0.4f64.to_bits()));
        // By a metric that is no exposure: the configuration's own A(8), named the
        // nominal one beside the cases.
        let n = judge(&s, Metric::Sag(solver_core::travel::Isolator::Seat), 0, &c).unwrap();
        assert_eq!((n.column.as_str(), n.short.as_str()), ("a8", "nominal: passes"));
        assert!(n.words.starts_with("the nominal A(8)"), "{n:?}");
        // By A(8) itself: its own verdict.
        let a = judge(&s, Metric::A8, 0, &c).unwrap();
        assert_eq!(
            (a.short.as_str(), a.words.as_str()),
            ("passes", "A(8) 0.45 m/s², below the action value 0.5")
        );
    }
}
