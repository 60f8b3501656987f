//! How the report writes things: HTML escaping, numbers to four significant
//! digits, changes as percentages, units, column headers, plurals, and a
//! configuration's change from the baseline in words.

use solver_core::exposure::Verdict;
use solver_core::{Param, ParamKind, Params};
use study_spec::columns::MetricColumn;

/// The scope of an A(8) verdict, in one line, wherever one stands: the Directive's
/// A(8) is the largest of three axes and the plane model has two.
pub const VERDICT_SCOPE: &str = "A(8) of the x and z axes: Directive 2002/44/EC takes the largest of 1.4 a_wx, 1.4 a_wy and a_wz, and the plane model has no lateral (y) axis";

/// A table header for column `c` of `columns`' study: its name, breakable after
/// each `_`, and its unit.
pub fn column_head(columns: &[MetricColumn], c: &str) -> String {
    match unit_of(columns, c).0 {
        "" | "-" => head(c),
        unit => format!("{}<br>({})", head(c), esc(&pretty(unit))),
    }
}

/// A column name for a table header: escaped, breakable after each `_`.
pub fn head(name: &str) -> String {
    esc(name).replace('_', "_<wbr>")
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `v` to four significant digits, plainly (no exponent between 1e-3 and 1e6).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "–".to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        // 3.100e6 -> 3.1e6, 1.000e-6 -> 1e-6.
        let e = format!("{v:.3e}");
        return match e.split_once('e') {
            Some((m, x)) if m.contains('.') => {
                format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => e,
        };
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
}

/// The relative change from `base` to `v`, as a signed percentage.
pub fn change(v: f64, base: f64) -> String {
    if !(v.is_finite() && base.is_finite()) || base == 0.0 {
        return String::new();
    }
    let pct = (v - base) / base.abs() * 100.0;
    if pct.abs() < 0.005 {
        return "±0 %".to_owned();
    }
    let sign = if pct < 0.0 { "−" } else { "+" };
    format!("{sign}{} %", num(pct.abs()).trim_end_matches(".0"))
}

/// A unit as printed: `m/s^2` as `m/s²`.
pub fn pretty(unit: &str) -> String {
    unit.replace("^2", "²")
}

/// How a column is shown, given the study's metric columns: its unit and the factor
/// from SI (sags and strokes in mm).
pub fn unit_of(columns: &[MetricColumn], column: &str) -> (&'static str, f64) {
    match si_unit(columns, column) {
        "m" if columns.iter().any(|c| c.name == column) => ("mm", 1e3),
        unit => (unit, 1.0),
    }
}

/// The SI unit of column `c` of `columns`' study: a metric's, `Hz` for a frequency,
/// a parameter's; `""` when it has none.
pub fn si_unit(columns: &[MetricColumn], column: &str) -> &'static str {
    if let Some(c) = columns.iter().find(|c| c.name == column) {
        return c.unit;
    }
    if column.ends_with("_hz") {
        return "Hz";
    }
    Param::from_name(column).map_or("", |p| p.kind().unit())
}

/// Whether two parameter values differ by more than rounding (1e-12 relative).
pub fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-12 * a.abs().max(b.abs())
}

/// What changed from the baseline to `params`, in words: the parameters grouped by
/// their common factor (`k_c1, k_c2 ×0.6`), or their new value where a factor says
/// little (a loss factor from 0, a distance) or where the study sets the parameter
/// to a value (`set`: an axis's or a variable's `set`, `c_s 700 → 1500 N s/m`).
pub fn changes(base: &Params, params: &Params, set: &[Param]) -> Vec<String> {
    let mut groups: Vec<(String, Vec<&'static str>)> = Vec::new();
    for p in Param::ALL {
        let (b, v) = (base.get(p), params.get(p));
        if !differs(v, b) {
            continue;
        }
        // A value the study sets is written as the value it is set to.
        let ratio = !set.contains(&p)
            && matches!(
                p.kind(),
                ParamKind::Mass
                    | ParamKind::Inertia
                    | ParamKind::Stiffness
                    | ParamKind::Damping
                    | ParamKind::Height
            )
            && b != 0.0;
        let what = if ratio {
            format!("×{}", num(v / b))
        } else {
            let unit = match p.kind().unit() {
                "-" => String::new(),
                u => format!(" {u}"),
            };
            format!("{} → {}{unit}", num(b), num(v))
        };
        match groups.iter_mut().find(|g| g.0 == what) {
            Some(g) => g.1.push(p.name()),
            None => groups.push((what, vec![p.name()])),
        }
    }
    groups.into_iter().map(|(what, names)| format!("{} {what}", names.join(", "))).collect()
}

/// A total relative violation (a fraction of the limits) as every page writes it:
/// a percentage to four significant digits, `68.6 %`, `0.0001234 %`.
pub fn violation(v: f64) -> String {
    format!("{} %", num(v * 100.0))
}

/// `0.95` as `95th`, `0.5` as `50th`, `0.99` as `99th`.
pub fn ordinal(q: f64) -> String {
    let pct = num(q * 100.0);
    let suffix = match pct.as_str() {
        p if p.ends_with("11") || p.ends_with("12") || p.ends_with("13") => "th",
        p if p.ends_with('1') => "st",
        p if p.ends_with('2') => "nd",
        p if p.ends_with('3') => "rd",
        _ => "th",
    };
    format!("{pct}{suffix}")
}

/// `1 configuration`, `3 configurations`.
pub fn plural(n: u64, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// `a, b and c`.
pub fn list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// A relative deviation of the verification: a number, or infinite (one route gave
/// no value where the other did).
pub fn deviation(d: f64) -> String {
    if d.is_finite() { num(d) } else { "infinite (one route gave no value)".to_owned() }
}

/// A point of a trade-off in plain words: its optimum's `objective`, with the study's
/// bounds on the objective it breaks; or why it has none, from the closest design the
/// searches found (the bounds it breaks and its values there). `value` writes a
/// value of the column it names.
pub fn front_point(
    p: &results::summary::FrontPoint,
    objective: &str,
    value: &dyn Fn(&str, f64) -> String,
) -> String {
    match &p.optimum {
        Some(o) if o.feasible => {
            let v = o.configuration.value(objective).map_or_else(|| "–".to_owned(), num);
            if p.breaks_objective_bounds.is_empty() {
                v
            } else {
                format!("{v} (breaks {})", p.breaks_objective_bounds.join(", "))
            }
        }
        Some(o) if !o.broken.is_empty() => {
            let broken: Vec<String> = o
                .broken
                .iter()
                .map(|b| format!("{} at {}", b.bound, value(&b.column, b.value)))
                .collect();
            format!("none: the closest design breaks {}", broken.join(", "))
        }
        _ => "none".to_owned(),
    }
}

/// Where a trade-off reaches its target, in plain words: `objective` against the
/// bound on `columns` (written by `value`).
pub fn crossing_words(
    t: &results::summary::Target,
    objective: &str,
    columns: &str,
    value: &dyn Fn(f64) -> String,
) -> String {
    match (t.reached_at, t.reached_by) {
        (Some(at), _) => {
            format!("{objective} reaches {} at {columns} = {}", num(t.objective), value(at))
        }
        (None, Some(by)) => format!(
            "{objective} is at most {} once {columns} is allowed {}; at the front's tighter value before it no design meets the other bounds, so the crossing lies between the two",
            num(t.objective),
            value(by)
        ),
        (None, None) => format!("no value of the front reaches {objective} {}", num(t.objective)),
    }
}

/// A configuration's verdict as a table cell: the one its ranking judges
/// ([`crate::verdict`]), else its own A(8)'s.
pub fn verdict_cell(c: &results::summary::Configuration) -> String {
    let (class, short) = match &c.verdict {
        Some(v) => (verdict_class(v.verdict), v.short.clone()),
        None => (verdict_class(c.a8_verdict), verdict_short(c.a8_verdict).to_owned()),
    };
    format!("<td class=\"text verdict {class}\">{}</td>", esc(&short))
}

/// A verdict in a table cell.
pub fn verdict_short(v: Option<Verdict>) -> &'static str {
    match v {
        Some(Verdict::BelowAction) => "passes",
        Some(Verdict::BetweenActionAndLimit) => "above action",
        Some(Verdict::AboveLimit) => "above limit",
        None => "–",
    }
}

/// A verdict's CSS class: its name.
pub fn verdict_class(v: Option<Verdict>) -> &'static str {
    v.map_or("", Verdict::name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        for (v, want) in [
            (11.387434, "11.39"),
            (0.0498046, "0.0498"),
            (1.0, "1"),
            (1200.0, "1200"),
            (0.9, "0.9"),
            (-38.26, "-38.26"),
            (3.1e6, "3.1e6"),
            (2.2e-9, "2.2e-9"),
            (1e-6, "1e-6"),
            (6.268012e-11, "6.268e-11"),
        ] {
            assert_eq!(num(v), want, "{v}");
        }
    }

    #[test]
    fn changes_group_parameters_by_their_factor() {
        let base = Params::REFERENCE;
        let mut p = base;
        p.k_c1 *= 0.6;
        p.k_c2 *= 0.6;
        p.m_c *= 1.1;
        p.eta_c1 = 0.3;
        p.l1 = 0.3;
        assert_eq!(
            changes(&base, &p, &[]),
            ["m_c ×1.1", "k_c1, k_c2 ×0.6", "l1 0.25 → 0.3 m", "eta_c1 0 → 0.3"]
        );
        assert!(changes(&base, &base, &[]).is_empty());
        // A damping the study sets: its values, not a factor.
        let mut q = base;
        q.c_s = 1500.0;
        assert_eq!(changes(&base, &q, &[Param::CS]), ["c_s 700 → 1500 N s/m"]);
        assert_eq!(changes(&base, &q, &[]), ["c_s ×2.143"]);
    }
}
