//! `[model]`: the baseline roller, a preset with `[model.params]` applied, physical
//! and a roller's; its warnings (admissible but suspicious) the study's first.

use solver_core::Params;

use super::values::{invalid, outside, param};
use crate::ErrorKind;
use crate::raw::RawModel;

/// The baseline of `[model]`, and the warnings its validation gives.
pub(super) fn baseline(raw: &RawModel) -> Result<(Params, Vec<String>), ErrorKind> {
    let mut base = match raw.preset.as_deref() {
        None | Some("reference") => Params::REFERENCE,
        Some(other) => {
            return Err(invalid(
                "model.preset",
                other,
                "unknown preset; the presets are: reference",
            ));
        }
    };
    for (k, &v) in &raw.params {
        let key = format!("model.params.{k}");
        base.set(param(&key, k)?, v);
    }
    let warnings = match base.validate() {
        Ok(w) => w.iter().map(ToString::to_string).collect(),
        Err(e) => {
            return Err(invalid(format!("model.params.{}", e.param()), e.value(), e.to_string()));
        }
    };
    if let Some((p, v)) = base.implausible() {
        return Err(invalid(format!("model.params.{p}"), v, outside(p)));
    }
    Ok((base, warnings))
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use solver_core::Params;

    use super::baseline;
    use crate::raw::RawModel;

    fn model(preset: Option<&str>, params: &[(&str, f64)]) -> RawModel {
        let params: BTreeMap<String, f64> =
            params.iter().map(|&(k, v)| (k.to_owned(), v)).collect();
        RawModel { preset: preset.map(str::to_owned), params }
    }

    #[test]
    fn the_baseline_is_the_reference_roller_with_the_params_written() {
        let (base, warnings) = baseline(&RawModel::default()).unwrap();
        assert_eq!(base, Params::REFERENCE);
        assert!(warnings.is_empty(), "{warnings:?}");
        let (base, _) = baseline(&model(Some("reference"), &[("k_s", 2e4)])).unwrap();
        assert_eq!(base.k_s.to_bits(), 2e4f64.to_bits());
        assert_eq!(base.m_s.to_bits(), Params::REFERENCE.m_s.to_bits());
    }

    #[test]
    fn an_unknown_preset_and_a_value_no_roller_has_are_refused() {
        let e = baseline(&model(Some("heavy"), &[])).unwrap_err().to_string();
        assert_eq!(e, "`model.preset` = \"heavy\": unknown preset; the presets are: reference");
        // A stiffness of 1e11 N/m: above the 1e10 of any roller.
        let e = baseline(&model(None, &[("k_s", 1e11)])).unwrap_err().to_string();
        assert_eq!(
            e,
            "`model.params.k_s` = 100000000000.0: is outside any roller: a stiffness must be from 1 to 1e10 N/m (docs/study-format.md, Validation)"
        );
    }
}
