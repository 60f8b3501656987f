//! The checks every section of the study file shares: a value refused with its key
//! and reason ([`invalid`]), a parameter's name, a positive number, a number within
//! a range, an integer count, and the ranges a study's scalars are held to.

use solver_core::Param;

use crate::ErrorKind;

/// The most configurations a study's grid or samples, and the most evaluations its
/// sensitivity design, may have: 2^40, about 10^12 (months on a cluster).
pub(super) const MAX_GRID: u64 = 1 << 40;

/// The error for `key` = `value`, refused for `reason`; the value as written (its
/// `Debug` form) cut to [`MAX_SHOWN`] characters.
pub(super) fn invalid(
    key: impl Into<String>,
    value: impl std::fmt::Debug,
    reason: impl Into<String>,
) -> ErrorKind {
    let value = clip(&format!("{value:?}"), MAX_SHOWN);
    ErrorKind::Invalid { key: key.into(), value, reason: reason.into() }
}

/// The most characters of a value a message shows (a longer one is cut, with its
/// length).
pub(crate) const MAX_SHOWN: usize = 80;

/// `text`, or where it is longer than `max` characters its first `max` and
/// `... (N characters)`.
fn clip(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text.to_owned(),
        Some((end, _)) => {
            format!("{}... ({} characters)", &text[..end], text.chars().count())
        }
    }
}

/// A TOML value as TOML writes it (`inf`, `"text"`, `{ min = 1 }`), for messages:
/// not its Rust form (`Float(inf)`).
pub(super) struct Written<'a>(pub(super) &'a toml::Value);

impl std::fmt::Debug for Written<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self.0, f)
    }
}

/// Every parameter's name, `k_s, c_s, ...`, for messages.
fn param_names() -> String {
    Param::ALL.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ")
}

/// The parameter `name` (at `key`), else an error suggesting the closest names.
pub(super) fn param(key: &str, name: &str) -> Result<Param, ErrorKind> {
    Param::from_name(name).ok_or_else(|| {
        let reason = crate::suggest::unknown(
            &format!("unknown parameter {name:?}"),
            name,
            Param::ALL.iter().map(|p| p.name()),
            &format!("the parameters are {}", param_names()),
        );
        invalid(key, name, reason)
    })
}

/// The parameters `names` (at `key[0]`, `key[1]`, ...), each once.
pub(super) fn params_list(key: &str, names: &[String]) -> Result<Vec<Param>, ErrorKind> {
    let mut out = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let p = param(&format!("{key}[{i}]"), n)?;
        if out.contains(&p) {
            return Err(invalid(format!("{key}[{i}]"), n, "listed twice"));
        }
        out.push(p);
    }
    Ok(out)
}

/// Why a value of `p` outside its roller's range is refused.
pub(super) fn outside(p: Param) -> String {
    format!(
        "is outside any roller: a {} must be {} (docs/study-format.md, Validation)",
        p.kind().noun(),
        p.kind().range_words()
    )
}

/// `v`, if it is finite and above 0.
pub(super) fn positive(key: &str, v: f64) -> Result<f64, ErrorKind> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(invalid(key, v, "must be finite and > 0")) }
}

/// The ranges of a study's scalars outside the parameters (those are
/// `solver_core::ParamKind::range`): every roller and site cabsweep is for, with room
/// to spare; docs/study-format.md states them.
pub(super) mod ranges {
    /// The harmonic road's amplitude, m.
    pub const ROAD_AMPLITUDE_M: (f64, f64) = (1e-6, 1.0);
    /// The road band's ends, Hz.
    pub const BAND_HZ: (f64, f64) = (1e-3, 1e3);
    /// A drum point's frequency, Hz.
    pub const DRUM_HZ: (f64, f64) = (1.0, 500.0);
    /// A drum point's amplitude, m.
    pub const DRUM_AMPLITUDE_M: (f64, f64) = (1e-6, 0.1);
    /// An operation's speed, km/h.
    pub const SPEED_KMH: (f64, f64) = (0.1, 100.0);
    /// An operation's road roughness `G_d(n0)`, m^3 (ISO 8608 A to H: 1.6e-5 to 0.26).
    pub const GD0_M3: (f64, f64) = (1e-9, 1.0);
    /// The most an isolator's static sag can be on any roller, m: a bound above it
    /// (centimetres meant?) is refused.
    pub const SAG_M: f64 = 1.0;
    /// The most an isolator's stroke (amplitude or rms) can be on any roller, m.
    pub const STROKE_M: f64 = 0.5;
}

/// `v`, if it is within `[lo, hi]` (in `unit`).
pub(super) fn within(
    key: &str,
    v: f64,
    (lo, hi): (f64, f64),
    unit: &str,
) -> Result<f64, ErrorKind> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        let text = |v: f64| {
            if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
                format!("{v}")
            } else {
                format!("{v:e}")
            }
        };
        Err(invalid(key, v, format!("must be from {} to {} {unit}", text(lo), text(hi))))
    }
}

/// An integer key in `min..=max` as `u64`.
pub(super) fn count(key: &str, v: i64, min: i64, max: i64) -> Result<u64, ErrorKind> {
    if v < min {
        Err(invalid(key, v, format!("must be >= {min}")))
    } else if v > max {
        Err(invalid(key, v, format!("must be <= {max}")))
    } else {
        Ok(v as u64)
    }
}

#[cfg(test)]
mod tests {
    use solver_core::Param;

    use super::{count, invalid, param, params_list, positive, within};

    #[test]
    fn a_count_is_held_to_its_bounds_both_included() {
        assert_eq!(count("k", 1, 1, 10).unwrap(), 1);
        assert_eq!(count("k", 10, 1, 10).unwrap(), 10);
        assert_eq!(count("k", i64::MAX, 0, i64::MAX).unwrap(), 9_223_372_036_854_775_807);
        assert_eq!(count("k", 0, 1, 10).unwrap_err().to_string(), "`k` = 0: must be >= 1");
        assert_eq!(count("k", 11, 1, 10).unwrap_err().to_string(), "`k` = 11: must be <= 10");
        assert_eq!(count("k", -3, 0, 5).unwrap_err().to_string(), "`k` = -3: must be >= 0");
    }

    #[test]
    fn a_value_longer_than_80_characters_is_shown_cut_with_its_length() {
        // A string of 100 letters is 102 characters as written (with its quotes): the
        // quote and 79 letters are shown.
        let e = invalid("k", "a".repeat(100), "why");
        let shown = format!("\"{}... (102 characters)", "a".repeat(79));
        assert_eq!(e.to_string(), format!("`k` = {shown}: why"));
        // 80 characters as written: shown whole.
        let e = invalid("k", "a".repeat(78), "why");
        assert_eq!(e.to_string(), format!("`k` = \"{}\": why", "a".repeat(78)));
        // Cut by characters, not bytes (each `é` is two bytes).
        let e = invalid("k", "é".repeat(100), "why");
        let shown = format!("\"{}... (102 characters)", "é".repeat(79));
        assert_eq!(e.to_string(), format!("`k` = {shown}: why"));
    }

    #[test]
    fn within_takes_both_ends_and_names_the_range_in_its_unit() {
        assert!(within("f", 1.0, (1.0, 500.0), "Hz").is_ok());
        assert!(within("f", 500.0, (1.0, 500.0), "Hz").is_ok());
        let e = within("f", 600.0, (1.0, 500.0), "Hz").unwrap_err();
        assert_eq!(e.to_string(), "`f` = 600.0: must be from 1 to 500 Hz");
        // Ends below 1e-2 (or from 1e4) are written as exponents.
        let e = within("a", 0.2, (1e-6, 0.1), "m").unwrap_err();
        assert_eq!(e.to_string(), "`a` = 0.2: must be from 1e-6 to 0.1 m");
        assert!(within("a", f64::NAN, (1e-6, 0.1), "m").is_err());
    }

    #[test]
    fn positive_refuses_zero_negative_and_non_finite_values() {
        for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = positive("k", v).unwrap_err().to_string();
            assert!(e.ends_with(": must be finite and > 0"), "{v}: {e}");
        }
        assert!(positive("k", f64::MIN_POSITIVE).is_ok());
    }

    #[test]
    fn a_parameter_misspelt_by_one_letter_is_suggested() {
        assert_eq!(param("k", "k_s").unwrap(), Param::KS);
        // "k_ss" is one deletion from "k_s" and two or more edits from every other name.
        let e = param("model.params.k_ss", "k_ss").unwrap_err().to_string();
        assert!(
            e.starts_with(
                "`model.params.k_ss` = \"k_ss\": unknown parameter \"k_ss\"; did you mean \"k_s\"? (the parameters are m_s, m_c, "
            ),
            "{e}"
        );
        let names = ["k_s", "c_s", "k_s"].map(String::from);
        let e = params_list("p", &names).unwrap_err().to_string();
        assert_eq!(e, "`p[2]` = \"k_s\": listed twice");
        assert_eq!(params_list("p", &names[..2]).unwrap(), [Param::KS, Param::CS]);
    }
}
