//! `[constraints]`: the bounds on result columns, a table `{ min = .., max = .. }`
//! per column (a value outside what any roller has is held by `implausible`, once
//! the rest of the study is resolved).

use std::collections::BTreeMap;

use super::metrics::known_column;
use super::values::{Written, invalid};
use crate::{Bound, ErrorKind, Side, Study};

/// The bounds of `[constraints]` (a table `{ min = .., max = .. }` per column).
pub(super) fn constraints(
    raw: &BTreeMap<String, toml::Value>,
    study: &Study,
) -> Result<Vec<Bound>, ErrorKind> {
    let mut out = Vec::new();
    for (column, v) in raw {
        let key = format!("constraints.{column}");
        known_column(&key, column, study)?;
        let Some(table) = v.as_table() else {
            return Err(invalid(key, Written(v), "must be a table: { min = .., max = .. }"));
        };
        let mut bounds = [None, None];
        for (k, x) in table {
            let side = match k.as_str() {
                "min" => 0,
                "max" => 1,
                other => {
                    return Err(invalid(
                        format!("{key}.{other}"),
                        Written(x),
                        "unknown key; a bound has `min` and/or `max`",
                    ));
                }
            };
            let value = match x {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    return Err(invalid(format!("{key}.{k}"), Written(other), "must be a number"));
                }
            };
            if !value.is_finite() {
                return Err(invalid(format!("{key}.{k}"), value, "must be finite"));
            }
            bounds[side] = Some(value);
        }
        match bounds {
            [None, None] => return Err(invalid(key, Written(v), "give `min`, `max` or both")),
            [Some(lo), Some(hi)] if lo > hi => {
                return Err(invalid(key, [lo, hi], "`min` is above `max`"));
            }
            _ => {}
        }
        for (side, b) in [(Side::Min, bounds[0]), (Side::Max, bounds[1])] {
            if let Some(value) = b {
                out.push(Bound { column: column.clone(), side, value });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::constraints;
    use crate::{Side, Study};

    fn study() -> Study {
        let text = "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n";
        Study::from_toml(text, "t.toml").unwrap()
    }

    fn table(text: &str) -> BTreeMap<String, toml::Value> {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn a_bound_s_table_gives_a_bound_per_side_in_the_column_s_unit() {
        let b = constraints(&table("mode1_hz = { max = 2.5, min = 1 }"), &study()).unwrap();
        // Each side one bound, `min` first whatever the order written; an integer a number.
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].column.as_str(), b[0].side), ("mode1_hz", Side::Min));
        assert_eq!((b[1].column.as_str(), b[1].side), ("mode1_hz", Side::Max));
        assert!((b[0].value - 1.0).abs() < 1e-15 && (b[1].value - 2.5).abs() < 1e-15);
        // Columns in name order; one side alone.
        let b =
            constraints(&table("sag_c1 = { max = 0.04 }\nk_s = { min = 1e4 }"), &study()).unwrap();
        let names: Vec<String> = b.iter().map(|b| b.name()).collect();
        assert_eq!(names, ["k_s>=10000", "sag_c1<=0.04"]);
    }

    #[test]
    fn a_bound_that_is_no_table_of_min_and_max_is_refused() {
        let err = |text: &str| constraints(&table(text), &study()).unwrap_err().to_string();
        assert_eq!(
            err("mode1_hz = 5"),
            "`constraints.mode1_hz` = 5: must be a table: { min = .., max = .. }"
        );
        assert_eq!(
            err("mode1_hz = { below = 1 }"),
            "`constraints.mode1_hz.below` = 1: unknown key; a bound has `min` and/or `max`"
        );
        assert_eq!(
            err("mode1_hz = { max = \"2\" }"),
            "`constraints.mode1_hz.max` = \"2\": must be a number"
        );
        assert_eq!(
            err("mode1_hz = { max = inf }"),
            "`constraints.mode1_hz.max` = inf: must be finite"
        );
        assert_eq!(err("mode1_hz = {}"), "`constraints.mode1_hz` = {}: give `min`, `max` or both");
        assert_eq!(
            err("mode1_hz = { min = 3, max = 2 }"),
            "`constraints.mode1_hz` = [3.0, 2.0]: `min` is above `max`"
        );
        assert!(err("mode9_hz = { max = 2 }").starts_with(
            "`constraints.mode9_hz` = \"mode9_hz\": the results have no such numeric column"
        ));
    }
}
