//! `[[axis]]`: the grid's axes, each a parameter set or scaled over its values, and
//! the roller physical and a roller's at every value; the shared parts of an axis
//! and of an `[[optimize.variable]]` (what it does to the parameters, the roller at
//! a value).

use std::collections::{BTreeMap, BTreeSet};

use solver_core::{Param, Params};

use super::values::{MAX_GRID, invalid, outside, param, params_list};
use crate::columns::{MODE_COLUMNS, metric_columns, mode_columns};
use crate::raw::{OneOrMany, RawAxis};
use crate::{Axis, Effect, ErrorKind, Study};

/// Column names that an axis (or an `[[optimize.variable]]`) may not take.
pub(super) const RESERVED: [&str; 4] = ["config_id", "status", "feasible", "violations"];

/// The most values one axis may have (a million; the grid is their product).
const MAX_AXIS_VALUES: i64 = 1_000_000;

/// The axes of `raw_axes` over the baseline `base` (which `[model.params]`,
/// `model_params`, set): the grid's size checked from the counts as written first,
/// then each axis, then that no axis sets a parameter that an earlier one, or
/// `[model.params]`, sets, or that an earlier axis scales.
pub(super) fn axes(
    raw_axes: &[RawAxis],
    base: &Params,
    model_params: &BTreeMap<String, f64>,
) -> Result<Vec<Axis>, ErrorKind> {
    // The grid's size from the counts as written, before any axis's values are
    // built: a file of many axes of a million values each is refused here, not after
    // gigabytes of them (an axis's own count out of bounds is refused by `axis`,
    // before its values are built, with its own message).
    let grid = raw_axes.iter().fold(1u64, |g, a| g.saturating_mul(written_count(a)));
    if grid > MAX_GRID {
        return Err(invalid(
            "axis",
            grid,
            format!("the grid has more than {MAX_GRID} configurations"),
        ));
    }
    let mut axes = Vec::new();
    let mut names = BTreeSet::new();
    for (i, a) in raw_axes.iter().enumerate() {
        let axis = axis(i, a, base)?;
        if !names.insert(axis.name.clone()) {
            return Err(invalid(format!("axis[{i}].name"), &axis.name, "duplicate axis name"));
        }
        axes.push(axis);
    }
    // One parameter set twice, or set after an axis scales it: the later axis, or an
    // axis over [model.params], would win silently, and the scales be lost. (A scale
    // after a set multiplies the value set: that is kept.)
    for (j, a) in axes.iter().enumerate() {
        let Effect::Set(ps) = &a.effect else { continue };
        for &p in ps {
            let scalers: Vec<String> = axes[..j]
                .iter()
                .filter(|b| matches!(&b.effect, Effect::Scale(t) if t.iter().any(|&(q, _)| q == p)))
                .map(|b| format!("`{}`", b.name))
                .collect();
            if let Some((last, rest)) = scalers.split_last() {
                let (who, lost, them) = if rest.is_empty() {
                    (format!("axis {last} scales"), "its scale is", "it")
                } else {
                    (
                        format!("axes {} and {last} scale", rest.join(", ")),
                        "their scales are",
                        "them",
                    )
                };
                return Err(invalid(
                    format!("axis[{j}].set"),
                    p.name(),
                    format!(
                        "{who} {p}, and axis `{}` sets it after {them}, so {lost} lost at every value: put axis `{}` before {them} (a scale after a set multiplies the value set)",
                        a.name, a.name
                    ),
                ));
            }
            let earlier =
                axes[..j].iter().find(|b| matches!(&b.effect, Effect::Set(q) if q.contains(&p)));
            if let Some(b) = earlier {
                return Err(invalid(
                    format!("axis[{j}].set"),
                    p.name(),
                    format!(
                        "axis `{}` sets {p} too, and axis `{}` would overwrite it: set it on one axis",
                        b.name, a.name
                    ),
                ));
            }
            if model_params.contains_key(p.name()) {
                return Err(invalid(
                    format!("axis[{j}].set"),
                    p.name(),
                    format!(
                        "[model.params] sets {p} too, and axis `{}` overwrites it at every value: remove one of the two",
                        a.name
                    ),
                ));
            }
        }
    }
    Ok(axes)
}

/// Refuses an axis named as one of `study`'s metric or mode columns, which depend on
/// its drum points and operations (and `[robust]`).
pub(super) fn clash_with_results(study: &Study) -> Result<(), ErrorKind> {
    // The metric and mode columns depend on the drum points and operations: an axis
    // may take none of their names either.
    let taken: Vec<String> = metric_columns(study)
        .into_iter()
        .map(|c| c.name)
        .chain((1..=MODE_COLUMNS).flat_map(mode_columns))
        .collect();
    if let Some((i, a)) = study.axes.iter().enumerate().find(|(_, a)| taken.contains(&a.name)) {
        return Err(invalid(
            format!("axis[{i}].name"),
            &a.name,
            "clashes with a results column; choose another name",
        ));
    }
    Ok(())
}

/// The number of values of axis `a` as written (`values`' length, `linspace`'s or
/// `logspace`'s `n`), within the bounds [`axis`] holds it to (1 to
/// [`MAX_AXIS_VALUES`]: outside them the axis is refused on its own).
fn written_count(a: &RawAxis) -> u64 {
    let n = match (&a.values, a.linspace, a.logspace) {
        (Some(v), ..) => i64::try_from(v.len()).unwrap_or(i64::MAX),
        (None, Some((.., n)), _) | (None, None, Some((.., n))) => n,
        (None, None, None) => 1,
    };
    n.clamp(1, MAX_AXIS_VALUES) as u64
}

/// The values of `linspace` (or, `log`, `logspace`) = `[start, stop, n]` at `key`:
/// `n` values from `start` to `stop`, evenly spaced (in `ln v`), the last `stop`
/// itself.
fn spaced(key: &str, (start, stop, n): (f64, f64, i64), log: bool) -> Result<Vec<f64>, ErrorKind> {
    let value = (start, stop, n);
    if n < 1 {
        return Err(invalid(key, value, "n must be >= 1"));
    }
    if n > MAX_AXIS_VALUES {
        return Err(invalid(key, value, format!("n must be <= {MAX_AXIS_VALUES}")));
    }
    if !start.is_finite() || !stop.is_finite() {
        return Err(invalid(key, value, "start and stop must be finite"));
    }
    if log && (start <= 0.0 || stop <= 0.0) {
        return Err(invalid(
            key,
            value,
            "logspace needs start > 0 and stop > 0 (the values, not exponents)",
        ));
    }
    if start > stop {
        return Err(invalid(key, value, "reversed range: start > stop"));
    }
    if n > 1 && (stop - start).abs() <= 0.0 {
        return Err(invalid(key, value, "empty range: start = stop with n > 1"));
    }
    if n == 1 {
        return Ok(vec![start]);
    }
    let n = n as usize;
    let mut v: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            if log { start * (stop / start).powf(t) } else { start + (stop - start) * t }
        })
        .collect();
    v[n - 1] = stop;
    Ok(v)
}

/// Axis `i` over the baseline `base`: its name, its values (one of `values`,
/// `linspace`, `logspace`) and what it does, the roller physical and a roller's at
/// every value.
fn axis(i: usize, a: &RawAxis, base: &Params) -> Result<Axis, ErrorKind> {
    let key = |k: &str| format!("axis[{i}].{k}");
    let name = a.name.trim().to_owned();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(invalid(key("name"), &a.name, "must be non-empty, of letters, digits and '_'"));
    }
    if Param::from_name(&name).is_some()
        || RESERVED.contains(&name.as_str())
        || name.starts_with("rank_")
    {
        return Err(invalid(
            key("name"),
            &a.name,
            "clashes with a results column; choose another name",
        ));
    }
    let (values, values_key) = match (&a.values, a.linspace, a.logspace) {
        (Some(v), None, None) => {
            if v.is_empty() {
                return Err(invalid(key("values"), v, "must not be empty"));
            }
            if v.len() as i64 > MAX_AXIS_VALUES {
                return Err(invalid(
                    key("values"),
                    v.len(),
                    format!("an axis has at most {MAX_AXIS_VALUES} values"),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(invalid(key("values"), x, "values must be finite"));
            }
            (v.clone(), key("values"))
        }
        (None, Some(l), None) => (spaced(&key("linspace"), l, false)?, key("linspace")),
        (None, None, Some(l)) => (spaced(&key("logspace"), l, true)?, key("logspace")),
        _ => {
            return Err(invalid(
                key("values"),
                &a.name,
                "give exactly one of `values`, `linspace = [start, stop, n]`, `logspace = [start, stop, n]`",
            ));
        }
    };
    let effect = effect(&format!("axis[{i}]"), &a.name, a.scale.as_ref(), a.set.as_ref(), base)?;
    let log = a.logspace.is_some();
    let axis = Axis { name, values, effect, log };
    // Every value must keep the roller physical on its own (the other axes at
    // their baseline); what a combination of axes does is checked per configuration.
    for &v in &axis.values {
        roller_at(&values_key, &axis, base, v)?;
    }
    Ok(axis)
}

/// What `scale` or `set` of the axis or variable at `at` (`axis[0]`, named `name`)
/// does to the parameters.
pub(super) fn effect(
    at: &str,
    name: &str,
    scale: Option<&BTreeMap<String, f64>>,
    set: Option<&OneOrMany>,
    base: &Params,
) -> Result<Effect, ErrorKind> {
    let key = |k: &str| format!("{at}.{k}");
    Ok(match (scale, set) {
        (Some(terms), None) => {
            if terms.is_empty() {
                return Err(invalid(key("scale"), "{}", "names no parameter"));
            }
            let mut out = Vec::new();
            for (p, &e) in terms {
                let k = format!("{at}.scale.{p}");
                if !e.is_finite() {
                    return Err(invalid(k, e, "exponent must be finite"));
                }
                let q = param(&k, p)?;
                if base.get(q).to_bits() == 0.0f64.to_bits() {
                    return Err(invalid(
                        k,
                        e,
                        format!(
                            "scales `{q}`, whose baseline value is 0, so every value would be 0: use `set = \"{q}\"` with the values themselves"
                        ),
                    ));
                }
                out.push((q, e));
            }
            Effect::Scale(out)
        }
        (None, Some(OneOrMany::One(p))) => Effect::Set(vec![param(&key("set"), p)?]),
        (None, Some(OneOrMany::Many(names))) => {
            if names.is_empty() {
                return Err(invalid(key("set"), "[]", "names no parameter"));
            }
            Effect::Set(params_list(&key("set"), names)?)
        }
        _ => {
            return Err(invalid(
                key("scale"),
                name,
                "give exactly one of `scale = { param = exponent, ... }` or `set = \"param\"`",
            ));
        }
    })
}

/// The roller with `axis` at `v` (the rest at the baseline) must be physical and a
/// roller's; else `key = v` is refused.
pub(super) fn roller_at(key: &str, axis: &Axis, base: &Params, v: f64) -> Result<(), ErrorKind> {
    let mut p = *base;
    axis.apply(&mut p, v);
    if let Err(e) = p.validate() {
        return Err(invalid(key, v, format!("makes the roller non-physical at this value: {e}")));
    }
    if let Some((q, x)) = p.implausible() {
        return Err(invalid(key, v, format!("makes {q} = {x}, which {}", outside(q))));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use solver_core::Params;

    use super::{axes, spaced, written_count};
    use crate::raw::{OneOrMany, RawAxis};

    fn raw_axis(
        values: Option<Vec<f64>>,
        linspace: Option<(f64, f64, i64)>,
        logspace: Option<(f64, f64, i64)>,
    ) -> RawAxis {
        let set = Some(OneOrMany::One("k_s".to_owned()));
        RawAxis { name: "a".to_owned(), values, linspace, logspace, scale: None, set }
    }

    fn close(got: &[f64], want: &[f64]) -> bool {
        got.len() == want.len()
            && got.iter().zip(want).all(|(g, w)| (g - w).abs() <= 1e-14 * w.abs().max(1.0))
    }

    #[test]
    fn linspace_spaces_its_values_evenly_from_start_to_stop() {
        // Steps of (stop - start) / (n - 1): 1/4 and 1/2 are exact in binary.
        assert_eq!(spaced("x", (0.0, 1.0, 5), false).unwrap(), [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(spaced("x", (1.0, 2.0, 3), false).unwrap(), [1.0, 1.5, 2.0]);
        assert_eq!(spaced("x", (7.0, 9.0, 1), false).unwrap(), [7.0]);
        // The last value is stop itself: 0.2 + (0.9 - 0.2) is 0.9000000000000001 in
        // double precision.
        let v = spaced("x", (0.2, 0.9, 2), false).unwrap();
        assert_eq!(v[1].to_bits(), 0.9f64.to_bits());
    }

    #[test]
    fn logspace_spaces_its_values_by_a_constant_ratio_and_ends_at_stop() {
        // From 1 to 1000 in 4 values: the ratio is 1000^(1/3) = 10.
        let v = spaced("x", (1.0, 1000.0, 4), true).unwrap();
        assert!(close(&v, &[1.0, 10.0, 100.0, 1000.0]), "{v:?}");
        assert_eq!(v[3].to_bits(), 1000f64.to_bits());
        // 0.3 (0.7 / 0.3) is not 0.7 in double precision: the last value is stop itself.
        let v = spaced("x", (0.3, 0.7, 2), true).unwrap();
        assert_eq!(v[1].to_bits(), 0.7f64.to_bits());
        // From 2e4 to 8e4 in 3: the middle one is the geometric mean, 4e4.
        let v = spaced("x", (2e4, 8e4, 3), true).unwrap();
        assert!(close(&v, &[2e4, 4e4, 8e4]), "{v:?}");
    }

    #[test]
    fn a_spacing_out_of_bounds_is_refused_with_its_reason() {
        let err = |v, log| spaced("x", v, log).unwrap_err().to_string();
        assert_eq!(err((1.0, 2.0, 0), false), "`x` = (1.0, 2.0, 0): n must be >= 1");
        assert_eq!(
            err((1.0, 2.0, 1_000_001), false),
            "`x` = (1.0, 2.0, 1000001): n must be <= 1000000"
        );
        assert_eq!(err((2.0, 1.0, 3), false), "`x` = (2.0, 1.0, 3): reversed range: start > stop");
        assert_eq!(
            err((1.0, 1.0, 2), false),
            "`x` = (1.0, 1.0, 2): empty range: start = stop with n > 1"
        );
        assert_eq!(
            err((f64::NAN, 1.0, 2), false),
            "`x` = (NaN, 1.0, 2): start and stop must be finite"
        );
        // Exponents written as a logspace's ends: -2 is no value a logspace can start at.
        assert_eq!(
            err((-2.0, 1.0, 4), true),
            "`x` = (-2.0, 1.0, 4): logspace needs start > 0 and stop > 0 (the values, not exponents)"
        );
        // The same ends are a linspace's.
        assert_eq!(spaced("x", (-2.0, 1.0, 4), false).unwrap(), [-2.0, -1.0, 0.0, 1.0]);
    }

    #[test]
    fn the_count_as_written_is_held_to_one_to_a_million() {
        assert_eq!(written_count(&raw_axis(Some(vec![1.0, 2.0, 3.0]), None, None)), 3);
        assert_eq!(written_count(&raw_axis(None, Some((1.0, 2.0, 7)), None)), 7);
        assert_eq!(written_count(&raw_axis(None, Some((1.0, 2.0, 0)), None)), 1);
        assert_eq!(written_count(&raw_axis(None, None, Some((1.0, 2.0, 5_000_000)))), 1_000_000);
        assert_eq!(written_count(&raw_axis(None, None, None)), 1);
    }

    #[test]
    fn a_grid_above_2_to_the_40_is_refused_from_the_counts_as_written() {
        // Two axes of a million values: 1e12, under 2^40 = 1099511627776; three: 1e18.
        let big = |name: &str| RawAxis {
            name: name.to_owned(),
            ..raw_axis(None, Some((1e3, 1e5, 1_000_000)), None)
        };
        let e = axes(&[big("a"), big("b"), big("c")], &Params::REFERENCE, &BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "`axis` = 1000000000000000000: the grid has more than 1099511627776 configurations"
        );
    }
}
