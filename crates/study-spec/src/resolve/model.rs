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
