//! Tables as the commands print them: every row asked for (polars' own display
//! stops at ten), each column as wide as its widest cell, numbers to the digits
//! they mean.

use polars::prelude::{AnyValue, DataFrame};

/// One cell as printed: a float to at most 6 significant digits (shortest that
/// round-trips when shorter), null as `null`.
pub fn cell(v: &AnyValue<'_>) -> String {
    match v {
        AnyValue::Null => "null".to_owned(),
        AnyValue::Float64(x) => float(*x),
        AnyValue::Float32(x) => float(f64::from(*x)),
        AnyValue::String(s) => (*s).to_owned(),
        AnyValue::StringOwned(s) => s.to_string(),
        AnyValue::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// `x` with at most 6 significant digits, plainly between 1e-4 and 1e7.
pub fn float(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let shortest = format!("{x}");
    let six = if (1e-4..1e7).contains(&x.abs()) {
        let digits = (5 - x.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
    } else {
        let s = format!("{x:.5e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        }
    };
    if shortest.len() <= six.len() { shortest } else { six }
}

/// `df` as an aligned text table: a header row, then every row.
pub fn text(df: &DataFrame) -> String {
    let names: Vec<String> = df.get_column_names().iter().map(|n| n.to_string()).collect();
    let mut rows: Vec<Vec<String>> = vec![names];
    for i in 0..df.height() {
        rows.push(
            df.columns()
                .iter()
                .map(|c| c.get(i).map_or_else(|_| "?".to_owned(), |v| cell(&v)))
                .collect(),
        );
    }
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (k, r) in rows.iter().enumerate() {
        let line: Vec<String> = r.iter().zip(&widths).map(|(c, &w)| format!("{c:>w$}")).collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
        if k == 0 {
            let rule: Vec<String> = widths.iter().map(|&w| "-".repeat(w)).collect();
            out.push_str(&rule.join("  "));
            out.push('\n');
        }
    }
    out
}

/// One cell for a script: a float to the shortest digits that read back to the same
/// value, a null as nothing.
fn exact(v: &AnyValue<'_>) -> Option<String> {
    match v {
        AnyValue::Null => None,
        AnyValue::Float64(x) => Some(format!("{x}")),
        AnyValue::Float32(x) => Some(format!("{x}")),
        other => Some(cell(other)),
    }
}

/// `df` as CSV: a header row, then every row (RFC 4180 quoting, nulls empty).
pub fn csv(df: &DataFrame) -> String {
    let quote = |s: &str| {
        if s.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_owned()
        }
    };
    let names: Vec<String> = df.get_column_names().iter().map(|n| quote(n)).collect();
    let mut out = names.join(",");
    out.push('\n');
    for i in 0..df.height() {
        let row: Vec<String> = df
            .columns()
            .iter()
            .map(|c| c.get(i).ok().and_then(|v| exact(&v)).map_or_else(String::new, |s| quote(&s)))
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// `df` as a JSON array of objects, one per row (a float that is not finite, and a
/// null, as null).
pub fn json(df: &DataFrame) -> String {
    use serde_json::{Map, Value};
    let names: Vec<String> = df.get_column_names().iter().map(|n| n.to_string()).collect();
    let rows: Vec<Value> = (0..df.height())
        .map(|i| {
            let mut row = Map::new();
            for (name, c) in names.iter().zip(df.columns()) {
                let v = match c.get(i) {
                    Ok(AnyValue::Float64(x)) => {
                        serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
                    }
                    Ok(AnyValue::UInt64(x)) => Value::from(x),
                    Ok(AnyValue::UInt32(x)) => Value::from(x),
                    Ok(AnyValue::Int64(x)) => Value::from(x),
                    Ok(AnyValue::Boolean(b)) => Value::Bool(b),
                    Ok(AnyValue::Null) | Err(_) => Value::Null,
                    Ok(other) => Value::String(cell(&other)),
                };
                row.insert(name.clone(), v);
            }
            Value::Object(row)
        })
        .collect();
    let mut out = serde_json::to_string_pretty(&rows).unwrap_or_else(|_| "[]".to_owned());
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_keep_the_digits_they_mean() {
        for (x, want) in [
            (0.8400000000000001, "0.84"),
            (0.526483669634434, "0.526484"),
            (12000.0, "12000"),
            (1.5, "1.5"),
            (3.0e-10, "3e-10"),
            (2.998842171137107e-10, "2.99884e-10"),
            (9_999_999.0, "9999999"),
            (1e7, "1e7"),
            (-0.1, "-0.1"),
        ] {
            assert_eq!(float(x), want, "{x}");
        }
    }

    #[test]
    fn csv_and_json_keep_every_digit_and_quote_what_needs_it() {
        let df = polars::prelude::DataFrame::new(
            2,
            vec![
                polars::prelude::Column::new("x".into(), [0.1 + 0.2, f64::NAN]),
                polars::prelude::Column::new("v".into(), ["a,b", "ok"]),
            ],
        )
        .unwrap();
        assert_eq!(csv(&df), "x,v\n0.30000000000000004,\"a,b\"\nNaN,ok\n");
        let back: serde_json::Value = serde_json::from_str(&json(&df)).unwrap();
        assert_eq!(back[0]["x"].as_f64().map(f64::to_bits), Some((0.1f64 + 0.2).to_bits()));
        assert!(back[1]["x"].is_null() && back[0]["v"] == "a,b");
    }
}
