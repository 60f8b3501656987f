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
