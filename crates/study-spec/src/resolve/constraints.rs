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
