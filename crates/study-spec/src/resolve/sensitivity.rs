//! `[sensitivity]`: how the study's metrics respond to its parameters, one at a time
//! about the baseline (`oat`) or by Sobol indices over their ranges (`sobol`).

use solver_core::{Param, Params};

use super::metrics::metric;
use super::sampling::power_of_two_warning;
use super::values::{MAX_GRID, count, invalid, outside, param, params_list};
use crate::raw::RawSensitivity;
use crate::{ErrorKind, Sensitivity, SobolInput};

/// The most bootstrap resamples (each holds its sums per metric column).
const MAX_BOOTSTRAP: i64 = 100_000;

/// Whether a default OAT analysis of `base` varies `p` (see its call); `h_s` only
/// enters with operations.
fn oat_by_default(base: &Params, p: Param, operations: bool) -> bool {
    let moved = |q: Param| base.get(q).to_bits() != Params::REFERENCE.get(q).to_bits();
    match p {
        Param::HS => operations,
        _ if !p.kind().is_law() => true,
        Param::FZC1 => moved(p) || moved(Param::RC1),
        Param::FZC2 => moved(p) || moved(Param::RC2),
        Param::FZD => moved(p) || moved(Param::RD),
        _ => moved(p),
    }
}

/// The roller with `p` set to `v` (the rest at the baseline) must be physical and
/// a roller's.
fn physical_at(key: &str, base: &Params, p: Param, v: f64) -> Result<(), ErrorKind> {
    let mut q = *base;
    q.set(p, v);
    q.validate().map_err(|e| {
        invalid(key, v, format!("makes the roller non-physical at this value of {p}: {e}"))
    })?;
    match q.implausible() {
        Some((p, x)) => Err(invalid(key, v, format!("makes {p} = {x}, which {}", outside(p)))),
        None => Ok(()),
    }
}

/// The value of an optional key as written, if given.
fn given<T: std::fmt::Debug>(v: &Option<T>) -> Option<String> {
    v.as_ref().map(|v| format!("{v:?}"))
}

/// `[sensitivity]` about the baseline `base` of a study whose operations are named
/// `ops`; a Sobol design of samples no power of two warned of (into `warnings`).
pub(super) fn sensitivity(
    r: &RawSensitivity,
    base: &Params,
    ops: &[String],
    warnings: &mut Vec<String>,
) -> Result<Sensitivity, ErrorKind> {
    match r.method.as_str() {
        "oat" => oat(r, base, !ops.is_empty()),
        "sobol" => sobol(r, base, ops, warnings),
        other => Err(invalid("sensitivity.method", other, "must be \"oat\" or \"sobol\"")),
    }
}

/// `Ok` when none of `keys` (those of the other method, with their values as
/// written) is given to `method`.
fn only(keys: &[(&str, Option<String>)], method: &str) -> Result<(), ErrorKind> {
    match keys.iter().find_map(|(k, v)| v.as_ref().map(|v| (k, v))) {
        Some((k, v)) => Err(ErrorKind::Invalid {
            key: format!("sensitivity.{k}"),
            value: v.clone(),
            reason: format!("does not apply to method = \"{method}\""),
        }),
        None => Ok(()),
    }
}

/// `method = "oat"`: a relative step, and the parameters stepped (by default those
/// that enter: [`oat_by_default`]; `operations`: the study has operations), the
/// roller physical and a roller's at each step.
fn oat(r: &RawSensitivity, base: &Params, operations: bool) -> Result<Sensitivity, ErrorKind> {
    let ranges = (!r.ranges.is_empty()).then_some(&r.ranges);
    only(
        &[
            ("spread", given(&r.spread)),
            ("ranges", given(&ranges)),
            ("metrics", given(&r.metrics)),
            ("samples", given(&r.samples)),
            ("bootstrap", given(&r.bootstrap)),
            ("confidence", given(&r.confidence)),
            ("seed", given(&r.seed)),
        ],
        "oat",
    )?;
    let step = r.step.unwrap_or(1e-3);
    if !(step > 0.0 && step < 0.5) {
        return Err(invalid("sensitivity.step", step, "must be in (0, 0.5)"));
    }
    let params = match &r.params {
        Some(names) => params_list("sensitivity.params", names)?,
        // The 22 of sections 1-3, and the element-law parameters that enter:
        // those the baseline moves from their defaults (at eta = 0, r = 1 and
        // a = 1 a relative step is zero or leaves the admissible range), and
        // fz of an element whose r is not 1 (with r = 1 it does not enter).
        None => Param::ALL.into_iter().filter(|&p| oat_by_default(base, p, operations)).collect(),
    };
    for &p in &params {
        for f in [1.0 + step, 1.0 - step] {
            physical_at("sensitivity.step", base, p, base.get(p) * f)?;
        }
    }
    Ok(Sensitivity::Oat { step, params })
}

/// `method = "sobol"`: the inputs and their ranges (`params` with `spread`, and
/// `ranges`), the roller physical and a roller's at each end; the metrics (named
/// among those of a study of operations `ops`), the design's size, the bootstrap.
fn sobol(
    r: &RawSensitivity,
    base: &Params,
    ops: &[String],
    warnings: &mut Vec<String>,
) -> Result<Sensitivity, ErrorKind> {
    only(&[("step", given(&r.step))], "sobol")?;
    let mut inputs = Vec::new();
    let listed = match &r.params {
        Some(names) => params_list("sensitivity.params", names)?,
        None => Vec::new(),
    };
    if !listed.is_empty() {
        let Some(spread) = r.spread else {
            return Err(invalid(
                "sensitivity.spread",
                "missing",
                "`params` needs `spread` (e.g. 0.3 for +-30 % about the baseline)",
            ));
        };
        if !(spread > 0.0 && spread < 1.0) {
            return Err(invalid("sensitivity.spread", spread, "must be in (0, 1)"));
        }
        for p in listed {
            let v = base.get(p);
            let (a, b) = (v * (1.0 - spread), v * (1.0 + spread));
            inputs.push(SobolInput { param: p, lo: a.min(b), hi: a.max(b) });
        }
    } else if r.spread.is_some() {
        return Err(invalid("sensitivity.spread", r.spread, "needs `params` to apply to"));
    }
    for (name, &(lo, hi)) in &r.ranges {
        let key = format!("sensitivity.ranges.{name}");
        let p = param(&key, name)?;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid(key, [lo, hi], "must be [lo, hi] with lo < hi"));
        }
        match inputs.iter_mut().find(|i| i.param == p) {
            Some(i) => (i.lo, i.hi) = (lo, hi),
            None => inputs.push(SobolInput { param: p, lo, hi }),
        }
    }
    if inputs.is_empty() {
        return Err(invalid(
            "sensitivity.params",
            "missing",
            "name the inputs: `params` with `spread`, or `ranges = { k_s = [lo, hi] }`",
        ));
    }
    let max = analysis::SobolSequence::MAX_DIMS / 2;
    if inputs.len() > max {
        return Err(invalid("sensitivity.params", inputs.len(), format!("at most {max}")));
    }
    for i in &inputs {
        for v in [i.lo, i.hi] {
            physical_at(&format!("sensitivity.ranges.{}", i.param), base, i.param, v)?;
        }
    }
    let metrics = match &r.metrics {
        Some(names) if !names.is_empty() => names
            .iter()
            .enumerate()
            .map(|(i, n)| metric(&format!("sensitivity.metrics[{i}]"), n, ops))
            .collect::<Result<Vec<_>, _>>()?,
        _ => {
            return Err(invalid(
                "sensitivity.metrics",
                "missing",
                "name the metrics to analyse, e.g. [\"seat_combined_peak\"]",
            ));
        }
    };
    let samples = count("sensitivity.samples", r.samples.unwrap_or(1024), 2, MAX_GRID as i64)?;
    let evaluations = samples.saturating_mul(inputs.len() as u64 + 2);
    if evaluations > MAX_GRID {
        return Err(invalid(
            "sensitivity.samples",
            samples,
            format!(
                "the design would have {samples} x ({} + 2) evaluations, more than {MAX_GRID}",
                inputs.len()
            ),
        ));
    }
    power_of_two_warning("sensitivity.samples", samples, warnings);
    let bootstrap =
        count("sensitivity.bootstrap", r.bootstrap.unwrap_or(200), 0, MAX_BOOTSTRAP)? as usize;
    let confidence = r.confidence.unwrap_or(0.95);
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(invalid("sensitivity.confidence", confidence, "must be in (0, 1)"));
    }
    let seed = count("sensitivity.seed", r.seed.unwrap_or(1), 0, i64::MAX)?;
    Ok(Sensitivity::Sobol { inputs, metrics, samples, bootstrap, confidence, seed })
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use solver_core::{Param, Params};

    use super::{oat_by_default, sensitivity};
    use crate::raw::RawSensitivity;
    use crate::{Metric, Sensitivity};

    fn raw(method: &str) -> RawSensitivity {
        RawSensitivity {
            method: method.into(),
            step: None,
            params: None,
            spread: None,
            ranges: BTreeMap::new(),
            metrics: None,
            samples: None,
            bootstrap: None,
            confidence: None,
            seed: None,
        }
    }

    #[test]
    fn a_default_oat_analysis_steps_the_law_parameters_that_enter() {
        let r = Params::REFERENCE;
        // Sections 1-3 always; a loss factor only where the baseline moves it from 0.
        assert!(oat_by_default(&r, Param::KS, false));
        assert!(oat_by_default(&r, Param::L7, false));
        assert!(!oat_by_default(&r, Param::ETAS, false));
        // The seat height only enters with operations.
        assert!(!oat_by_default(&r, Param::HS, false));
        assert!(oat_by_default(&r, Param::HS, true));
        // fz_c1 enters where r_c1 is moved from 1 (or fz_c1 itself is).
        assert!(!oat_by_default(&r, Param::FZC1, false));
        let mut moved = r;
        moved.set(Param::RC1, 1.3);
        assert!(oat_by_default(&moved, Param::FZC1, false));
        assert!(!oat_by_default(&moved, Param::FZC2, false));
    }

    #[test]
    fn a_sobol_spread_is_a_range_about_the_baseline() {
        let r = RawSensitivity {
            params: Some(vec!["k_s".into()]),
            spread: Some(0.3),
            metrics: Some(vec!["seat_aw".into()]),
            ..raw("sobol")
        };
        let mut w = Vec::new();
        let s = sensitivity(&r, &Params::REFERENCE, &[], &mut w).unwrap();
        let Sensitivity::Sobol { inputs, metrics, samples, bootstrap, .. } = s else {
            panic!("{s:?}")
        };
        // k_s = 1.2e4 N/m at the reference, +-30 %: 8400 to 15600.
        assert_eq!(inputs.len(), 1);
        assert_eq!(inputs[0].param, Param::KS);
        assert!((inputs[0].lo - 8400.0).abs() < 1e-9 && (inputs[0].hi - 15600.0).abs() < 1e-9);
        assert_eq!(metrics, [Metric::SeatAw]);
        // 1024 samples, a power of two: no warning.
        assert_eq!((samples, bootstrap), (1024, 200));
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn a_sobol_design_of_more_than_2_to_the_40_evaluations_is_refused() {
        // N (d + 2) evaluations: 2^39 (1 + 2) = 1649267441664 > 2^40 = 1099511627776.
        let r = RawSensitivity {
            ranges: [("k_s".to_owned(), (1e4, 2e4))].into(),
            metrics: Some(vec!["seat_aw".into()]),
            samples: Some(1 << 39),
            ..raw("sobol")
        };
        let e = sensitivity(&r, &Params::REFERENCE, &[], &mut Vec::new()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`sensitivity.samples` = 549755813888: the design would have 549755813888 x (1 + 2) evaluations, more than 1099511627776"
        );
    }

    #[test]
    fn a_key_of_the_other_method_is_refused_with_its_value() {
        let r = RawSensitivity { samples: Some(64), ..raw("oat") };
        let e = sensitivity(&r, &Params::REFERENCE, &[], &mut Vec::new()).unwrap_err();
        assert_eq!(e.to_string(), "`sensitivity.samples` = 64: does not apply to method = \"oat\"");
        let r = RawSensitivity { step: Some(0.01), ..raw("sobol") };
        let e = sensitivity(&r, &Params::REFERENCE, &[], &mut Vec::new()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`sensitivity.step` = 0.01: does not apply to method = \"sobol\""
        );
    }
}
