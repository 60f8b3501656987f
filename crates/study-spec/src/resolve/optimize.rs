//! `[optimize]`: the objective among the study's result columns, the variables (the
//! axes, or its own), the searches' budget and the front's bound columns and values;
//! and that no variable of its own undoes, or is undone by, a `[robust]` case.

use solver_core::Param;

use super::axes::{RESERVED, effect, roller_at};
use super::metrics::result_column;
use super::values::{Written, count, invalid};
use crate::columns::numeric_columns;
use crate::raw::{OneOrMany, RawFront, RawOptimize, RawVariable};
use crate::{Axis, Effect, ErrorKind, FrontSpec, Optimize, Order, Side, Study};

/// The most local searches an `[optimize]` runs from the design's configurations.
const MAX_STARTS: i64 = 64;

/// The most evaluations of one local search.
const MAX_EVALUATIONS: i64 = 1_000_000;

/// `[optimize]`: the objective among the study's numeric result columns, the
/// variables (the axes, or its own), the front's bound columns and values.
pub(super) fn optimize(raw: &RawOptimize, study: &Study) -> Result<Optimize, ErrorKind> {
    let objective = result_column("optimize.objective", &raw.objective, study)?;
    let order = match raw.order.as_deref() {
        None | Some("asc") => Order::Asc,
        Some("desc") => Order::Desc,
        Some(other) => {
            return Err(invalid("optimize.order", other, "must be \"asc\" or \"desc\""));
        }
    };
    let starts = count("optimize.starts", raw.starts.unwrap_or(8), 1, MAX_STARTS)? as usize;
    let max_evaluations = count(
        "optimize.max_evaluations",
        raw.max_evaluations.unwrap_or(4000),
        10,
        MAX_EVALUATIONS,
    )? as usize;
    let tolerance = raw.tolerance.unwrap_or(1e-6);
    if !(tolerance > 0.0 && tolerance <= 0.1) {
        return Err(invalid("optimize.tolerance", tolerance, "must be in (0, 0.1]"));
    }
    let from_axes = raw.variable.is_empty();
    let variables: Vec<Axis> = if from_axes {
        let varied: Vec<Axis> =
            study.axes.iter().filter(|a| a.range().0 < a.range().1).cloned().collect();
        if varied.is_empty() {
            return Err(invalid(
                "optimize",
                "no variable",
                "has nothing to vary: give the study axes of two or more values, or [[optimize.variable]]s",
            ));
        }
        varied
    } else {
        own_variables(&raw.variable, study)?
    };
    // A bound on an axis the variables leave alone has no value in a search.
    if !from_axes
        && let Some(b) = study.constraints.iter().find(|b| {
            study.axes.iter().any(|a| a.name == b.column)
                && !variables.iter().any(|v| v.name == b.column)
        })
    {
        return Err(invalid(
            format!("constraints.{}", b.column),
            &b.column,
            "bounds an axis that no [[optimize.variable]] is: the searches apply their variables to the baseline alone",
        ));
    }
    // No parameter set by two variables (the second would undo the first).
    let mut owner: Vec<(Param, String)> = Vec::new();
    for (i, v) in variables.iter().enumerate() {
        for p in v.effect.params() {
            if let Some((_, other)) = owner.iter().find(|(q, _)| *q == p) {
                let key = if from_axes {
                    format!("axis[{i}]")
                } else {
                    format!("optimize.variable[{i}]")
                };
                return Err(invalid(
                    key,
                    &v.name,
                    format!(
                        "sets {p}, which variable `{other}` sets too: give each parameter one variable"
                    ),
                ));
            }
            owner.push((p, v.name.clone()));
        }
    }
    let front = match &raw.front {
        None => None,
        Some(f) => Some(front(f, study)?),
    };
    Ok(Optimize {
        objective,
        order,
        starts,
        max_evaluations,
        tolerance,
        variables,
        from_axes,
        front,
    })
}

/// The `[[optimize.variable]]`s: each named as no other result column (an axis's
/// name is one: it starts at the axis's value) and once, over a range `[lo, hi]`,
/// acting as an axis does, and the roller physical and a roller's at both ends.
fn own_variables(raw: &[RawVariable], study: &Study) -> Result<Vec<Axis>, ErrorKind> {
    let mut out: Vec<Axis> = Vec::new();
    for (i, v) in raw.iter().enumerate() {
        let at = format!("optimize.variable[{i}]");
        let name = v.name.trim().to_owned();
        let columns = numeric_columns(study);
        let is_axis = study.axes.iter().any(|a| a.name == name);
        if name.is_empty()
            || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || (!is_axis && columns.contains(&name))
            || RESERVED.contains(&name.as_str())
            || ["eval_id", "start", "iteration"].contains(&name.as_str())
        {
            return Err(invalid(
                format!("{at}.name"),
                &v.name,
                "must be of letters, digits and '_', and no other result column (an axis's name is one: it starts at the axis's value)",
            ));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(invalid(format!("{at}.name"), &v.name, "names two variables"));
        }
        let (lo, hi) = match v.range.as_slice() {
            &[lo, hi] if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
            other => {
                return Err(invalid(
                    format!("{at}.range"),
                    other,
                    "must be [lo, hi] with lo < hi, both finite",
                ));
            }
        };
        let log = v.log.unwrap_or(false);
        if log && lo <= 0.0 {
            return Err(invalid(format!("{at}.range"), [lo, hi], "a log variable needs lo > 0"));
        }
        let effect = effect(&at, &v.name, v.scale.as_ref(), v.set.as_ref(), &study.base)?;
        let axis = Axis { name, values: vec![lo, hi], effect, log };
        for x in [lo, hi] {
            roller_at(&format!("{at}.range"), &axis, &study.base, x)?;
        }
        out.push(axis);
    }
    Ok(out)
}

/// `[optimize.front]`: its bound columns among the study's result columns, each
/// once, the side the study bounds them from, and its values, increasing.
fn front(f: &RawFront, study: &Study) -> Result<FrontSpec, ErrorKind> {
    let names: Vec<String> = match &f.bound {
        OneOrMany::One(c) => vec![c.clone()],
        OneOrMany::Many(cs) => cs.clone(),
    };
    if names.is_empty() {
        return Err(invalid("optimize.front.bound", "[]", "names no column"));
    }
    let mut columns = Vec::new();
    for (i, c) in names.iter().enumerate() {
        let c = result_column(&format!("optimize.front.bound[{i}]"), c, study)?;
        if columns.contains(&c) {
            return Err(invalid(format!("optimize.front.bound[{i}]"), &c, "named twice"));
        }
        columns.push(c);
    }
    // A column the study bounds from below keeps that side.
    let side =
        if study.constraints.iter().any(|b| columns.contains(&b.column) && b.side == Side::Min) {
            Side::Min
        } else {
            Side::Max
        };
    let mut values: Vec<f64> = Vec::new();
    for (i, v) in f.values.iter().enumerate() {
        let key = format!("optimize.front.values[{i}]");
        let x = v
            .as_float()
            .or_else(|| v.as_integer().map(|n| n as f64))
            .filter(|x| x.is_finite())
            .ok_or_else(|| invalid(&key, Written(v), "must be a number"))?;
        if values.last().is_some_and(|&last| x <= last) {
            return Err(invalid(key, x, "the front's values must increase"));
        }
        values.push(x);
    }
    if values.is_empty() {
        return Err(invalid("optimize.front.values", "[]", "names no value"));
    }
    Ok(FrontSpec { columns, side, values })
}

/// Refuses `[optimize]` variables of their own that set a parameter a `[robust]`
/// scenario or tolerance changes (the case would undo the variable, or move it), or
/// that scale one a scenario sets (the case would replace the scaled value: the
/// variable would change nothing in it).
pub(super) fn robust_against_variables(study: &Study) -> Result<(), ErrorKind> {
    let (Some(r), Some(o)) = (&study.robust, &study.optimize) else { return Ok(()) };
    if o.from_axes {
        return Ok(());
    }
    for (i, v) in o.variables.iter().enumerate() {
        if let Effect::Scale(terms) = &v.effect {
            for &(p, _) in terms {
                if let Some(s) = r.scenarios.iter().find(|s| s.set.iter().any(|&(q, _)| q == p)) {
                    return Err(invalid(
                        format!("optimize.variable[{i}].scale"),
                        p.name(),
                        format!(
                            "robust scenario `{}` sets {p}, which replaces the value variable `{}` scales in its cases, so the variable changes nothing there: vary it in one place (a scenario's `factor` multiplies instead)",
                            s.name, v.name
                        ),
                    ));
                }
            }
        }
        let Effect::Set(ps) = &v.effect else { continue };
        for &p in ps {
            let scenario =
                r.scenarios.iter().find(|s| s.set.iter().chain(&s.factor).any(|&(q, _)| q == p));
            if let Some(s) = scenario {
                return Err(invalid(
                    format!("optimize.variable[{i}].set"),
                    p.name(),
                    format!("robust scenario `{}` changes {p} too: vary it in one place", s.name),
                ));
            }
            if r.tolerances.iter().any(|t| t.params.contains(&p)) {
                return Err(invalid(
                    format!("optimize.variable[{i}].set"),
                    p.name(),
                    format!("a [[robust.tolerance]] varies {p} too: vary it in one place"),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{front, optimize, own_variables};
    use crate::raw::{OneOrMany, RawFront, RawOptimize, RawVariable};
    use crate::{Side, Study};

    fn study(extra: &str) -> Study {
        let text = format!("name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n{extra}");
        Study::from_toml(&text, "t.toml").unwrap()
    }

    fn raw_front(bound: &str, values: &str) -> RawFront {
        let values: toml::Value = toml::from_str(&format!("v = {values}")).unwrap();
        let values = values["v"].as_array().unwrap().clone();
        RawFront { bound: OneOrMany::One(bound.into()), values }
    }

    fn variable(name: &str, range: [f64; 2], log: bool) -> RawVariable {
        RawVariable {
            name: name.into(),
            range: range.to_vec(),
            scale: None,
            set: Some(OneOrMany::One("k_s".into())),
            log: Some(log),
        }
    }

    #[test]
    fn a_front_s_values_increase_and_take_the_side_the_study_bounds() {
        let s = study("");
        let f = front(&raw_front("sag_c1", "[0.02, 0.04, 1]"), &s).unwrap();
        assert_eq!(f.columns, ["sag_c1"]);
        assert_eq!(f.side, Side::Max);
        // An integer is a number: 1 is 1.0.
        assert_eq!(f.values.len(), 3);
        assert!((f.values[2] - 1.0).abs() < 1e-15);
        let s = study("[constraints]\nsag_c1 = { min = 0.01 }\n");
        assert_eq!(front(&raw_front("sag_c1", "[0.02]"), &s).unwrap().side, Side::Min);
        let e = front(&raw_front("sag_c1", "[0.04, 0.04]"), &s).unwrap_err().to_string();
        assert_eq!(e, "`optimize.front.values[1]` = 0.04: the front's values must increase");
        let e = front(&raw_front("sag_c1", "[\"a\"]"), &s).unwrap_err().to_string();
        assert_eq!(e, "`optimize.front.values[0]` = \"a\": must be a number");
        let e = front(&raw_front("sag_c1", "[]"), &s).unwrap_err().to_string();
        assert_eq!(e, "`optimize.front.values` = \"[]\": names no value");
    }

    #[test]
    fn a_variable_of_its_own_has_a_range_and_a_name_of_its_own() {
        let s = study("");
        let v = own_variables(&[variable("seat", [1e4, 2e4], true)], &s).unwrap();
        assert_eq!((v[0].name.as_str(), v[0].log), ("seat", true));
        assert_eq!(v[0].range(), (1e4, 2e4));
        let e = own_variables(&[variable("seat", [0.0, 2e4], true)], &s).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`optimize.variable[0].range` = [0.0, 20000.0]: a log variable needs lo > 0"
        );
        let e = own_variables(&[variable("seat", [2e4, 1e4], false)], &s).unwrap_err();
        assert!(e.to_string().ends_with("must be [lo, hi] with lo < hi, both finite"));
        // A parameter's name is a result column of its own.
        let e = own_variables(&[variable("k_s", [1e4, 2e4], false)], &s).unwrap_err();
        assert!(
            e.to_string().starts_with("`optimize.variable[0].name` = \"k_s\": must be of letters")
        );
        let two = [variable("seat", [1e4, 2e4], false), variable("seat", [1e4, 3e4], false)];
        let e = own_variables(&two, &s).unwrap_err();
        assert_eq!(e.to_string(), "`optimize.variable[1].name` = \"seat\": names two variables");
    }

    #[test]
    fn an_optimize_without_variables_varies_the_axes_of_a_range() {
        let raw = RawOptimize {
            objective: "seat_aw_28hz".into(),
            order: None,
            starts: None,
            max_evaluations: None,
            tolerance: None,
            variable: Vec::new(),
            front: None,
        };
        let e = optimize(&raw, &study("")).unwrap_err().to_string();
        assert!(e.starts_with("`optimize` = \"no variable\": has nothing to vary"), "{e}");
        let s = study(
            "[[axis]]\nname = \"one\"\nvalues = [1e4]\nset = \"k_s\"\n[[axis]]\nname = \"two\"\nvalues = [1e5, 2e5]\nset = \"k_c1\"\n",
        );
        let o = optimize(&raw, &s).unwrap();
        assert!(o.from_axes);
        let names: Vec<&str> = o.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["two"]);
        // The defaults: 8 starts of at most 4000 evaluations, to 1e-6.
        assert_eq!((o.starts, o.max_evaluations), (8, 4000));
        assert!((o.tolerance - 1e-6).abs() < 1e-21);
    }
}
