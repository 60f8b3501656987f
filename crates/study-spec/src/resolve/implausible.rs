//! Values outside what any roller has, where a study bounds its results: a bound of
//! `[constraints]` (or of `--constraint`), a value of `[optimize.front]`, an `exceed`
//! of `[robust]`. Each is refused, or a warning where the study is loaded so.

use solver_core::Param;

use super::values::ranges;
use crate::columns::metric_columns;
use crate::robust::Stat;
use crate::{ErrorKind, LoadOptions, Metric, Side, Study};

/// Refuses the first value of `study` outside what any roller has ([`implausible`]),
/// or, where `options` allow them, adds each to its warnings.
pub(super) fn hold(study: &mut Study, options: &LoadOptions) -> Result<(), ErrorKind> {
    for f in implausible(study) {
        if options.allow_implausible {
            study.warnings.push(format!(
                "{} = {:?}: {} (allowed by --allow-implausible)",
                f.key, f.value, f.reason
            ));
        } else {
            return Err(ErrorKind::Implausible {
                key: f.key,
                value: format!("{:?}", f.value),
                reason: f.reason,
            });
        }
    }
    Ok(())
}

/// A value of a study outside what any roller has.
pub(crate) struct Implausible {
    /// Its key path.
    pub(crate) key: String,
    /// The value.
    pub(crate) value: f64,
    /// What no roller has, and the likely slip.
    pub(crate) reason: String,
}

/// The values of `study` outside what any roller has, in the order of the file's
/// sections: a bound of `[constraints]` ([`implausible_bound`]), a value of
/// `[optimize.front]` or an `exceed` of `[robust]` above the most its travel column
/// can be ([`travel_limit`]: a sag bound of 5, centimetres meant, removes nothing).
fn implausible(study: &Study) -> Vec<Implausible> {
    let mut out = Vec::new();
    for b in &study.constraints {
        let side = if b.side == Side::Min { "min" } else { "max" };
        let key = format!("constraints.{}.{side}", b.column);
        out.extend(implausible_bound(&key, &b.column, b.value, study));
    }
    if let Some(f) = study.optimize.as_ref().and_then(|o| o.front.as_ref()) {
        for (i, &v) in f.values.iter().enumerate() {
            let key = format!("optimize.front.values[{i}]");
            out.extend(f.columns.iter().find_map(|c| beyond_travel(&key, c, v, study)));
        }
    }
    if let Some(r) = &study.robust {
        for m in &r.metrics {
            if let Some(v) = m.exceed {
                let key = format!("robust.exceed.{}", m.column);
                out.extend(beyond_travel(&key, &m.column, v, study));
            }
        }
    }
    out
}

/// What no roller has in a bound of `value` on `column` of `study` (at `key`): a
/// value above the most its travel column can be ([`beyond_travel`]), or a bound on
/// a parameter outside its range (`ParamKind::range`).
pub(crate) fn implausible_bound(
    key: &str,
    column: &str,
    value: f64,
    study: &Study,
) -> Option<Implausible> {
    if let Some(f) = beyond_travel(key, column, value, study) {
        return Some(f);
    }
    let p = Param::from_name(column).filter(|p| !p.kind().plausible(value))?;
    Some(Implausible {
        key: key.to_owned(),
        value,
        reason: format!(
            "no roller has {p} there: a {} is {} (docs/study-format.md, Validation)",
            p.kind().noun(),
            p.kind().range_words()
        ),
    })
}

/// `value` on travel column `column` of `study` (at `key`), if it is above the most
/// any roller's can be ([`travel_limit`]), with the likely slip.
fn beyond_travel(key: &str, column: &str, value: f64, study: &Study) -> Option<Implausible> {
    let (what, max) = travel_limit(column, study)?;
    if value <= max {
        return None;
    }
    // The value in centimetres and millimetres, to 12 digits (v / 100 is not always
    // the decimal shift it reads as).
    let tidy = |x: f64| format!("{x:.12e}").parse::<f64>().unwrap_or(x);
    Some(Implausible {
        key: key.to_owned(),
        value,
        reason: format!(
            "{column} is a {what}, and no roller's is above {max} m: {what}s are in m ({value} cm is {}, {value} mm is {})",
            tidy(value / 100.0),
            tidy(value / 1000.0)
        ),
    })
}

/// The most any roller's `column` of `study` can be, with what the column is ("sag",
/// "stroke"), for its travel columns: the sags, strokes and rms strokes, and
/// `[robust]`'s statistics of them (not the share of cases above a value).
fn travel_limit(column: &str, study: &Study) -> Option<(&'static str, f64)> {
    let c = metric_columns(study).into_iter().find(|c| c.name == column)?;
    let metric = match c.metric {
        Metric::Robust(k) => {
            let r = study.robust.as_ref()?;
            let rc = &r.columns[usize::from(k)];
            // The statistics in the metric's unit; a share or a count is no travel.
            match rc.stat {
                Stat::Worst | Stat::Mean | Stat::Quantile(_) | Stat::Scenario(_) => {
                    r.metrics[rc.metric?].metric
                }
                _ => return None,
            }
        }
        m => m,
    };
    match metric {
        Metric::Sag(_) => Some(("sag", ranges::SAG_M)),
        Metric::StrokePeak(_) | Metric::StrokeDrum(_) | Metric::OpStrokeRms(..) => {
            Some(("stroke", ranges::STROKE_M))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::{hold, implausible_bound};
    use crate::{Bound, ErrorKind, LoadOptions, Side, Study};

    fn study() -> Study {
        let text = "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n";
        Study::from_toml(text, "t.toml").unwrap()
    }

    #[test]
    fn a_travel_bound_above_the_most_any_roller_has_is_named_with_the_likely_unit() {
        let s = study();
        // A sag bound of 5: 5 m, where 5 cm is 0.05 m and 5 mm 0.005 m.
        let f = implausible_bound("k", "sag_c1", 5.0, &s).unwrap();
        assert_eq!(
            f.reason,
            "sag_c1 is a sag, and no roller's is above 1 m: sags are in m (5 cm is 0.05, 5 mm is 0.005)"
        );
        // The limits themselves are plausible: 1 m of sag, 0.5 m of stroke.
        assert!(implausible_bound("k", "sag_c1", 1.0, &s).is_none());
        assert!(implausible_bound("k", "stroke_c1_peak", 0.5, &s).is_none());
        let f = implausible_bound("k", "stroke_c1_peak", 0.6, &s).unwrap();
        assert!(f.reason.starts_with("stroke_c1_peak is a stroke, and no roller's is above 0.5 m"));
        // A column that is no travel has no such limit.
        assert!(implausible_bound("k", "mode1_hz", 1e9, &s).is_none());
    }

    #[test]
    fn a_parameter_bound_outside_the_parameter_s_range_is_implausible() {
        let s = study();
        assert!(implausible_bound("k", "k_c1", 1e10, &s).is_none());
        let f = implausible_bound("k", "k_c1", 1e11, &s).unwrap();
        assert_eq!(
            f.reason,
            "no roller has k_c1 there: a stiffness is from 1 to 1e10 N/m (docs/study-format.md, Validation)"
        );
    }

    #[test]
    fn an_implausible_value_is_refused_or_where_allowed_a_warning() {
        let mut s = study();
        s.constraints = vec![Bound { column: "sag_c1".into(), side: Side::Max, value: 5.0 }];
        let before = s.warnings.len();
        let e = hold(&mut s, &LoadOptions::STRICT).unwrap_err();
        assert!(
            matches!(&e, ErrorKind::Implausible { key, value, .. } if key == "constraints.sag_c1.max" && value == "5.0")
        );
        assert_eq!(s.warnings.len(), before);
        hold(&mut s, &LoadOptions::ALLOW_IMPLAUSIBLE).unwrap();
        assert_eq!(s.warnings.len(), before + 1);
        let w = s.warnings.last().unwrap();
        assert!(w.starts_with("constraints.sag_c1.max = 5.0: sag_c1 is a sag"), "{w}");
        assert!(w.ends_with(" (allowed by --allow-implausible)"), "{w}");
    }
}
