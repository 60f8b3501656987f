//! Slips: what a first study writes that is valid but almost certainly not meant (a
//! stiffness in kN/m, a mass in tonnes, a `logspace` of exponents), as warnings.

use solver_core::{Param, ParamKind};

use crate::raw::RawAxis;
use crate::{Effect, Study};

/// The slips a first study makes that are valid but almost certainly not meant, as
/// warnings with the value and the reason: a stiffness under 1e3 N/m or a mass
/// under 1 kg (at the baseline or at an end of an axis), a `logspace` whose values
/// look like exponents. (A value no roller has is refused: [`super::implausible`].)
pub(super) fn slips(study: &Study, raw_axes: &[RawAxis]) -> Vec<String> {
    let mut out = Vec::new();
    let soft = |p: Param, v: f64| match p.kind() {
        ParamKind::Stiffness if v < 1e3 => Some(format!(
            "{p} = {v} N/m is under 1e3 N/m, softer than any seat or mount (a value in kN/m, or exponents, meant?)"
        )),
        ParamKind::Mass if v < 1.0 => {
            Some(format!("{p} = {v} kg is under 1 kg (a value in tonnes meant?)"))
        }
        _ => None,
    };
    for p in Param::ALL {
        if let Some(w) = soft(p, study.base.get(p)) {
            out.push(format!("the baseline's {w}"));
        }
    }
    for (i, (a, raw)) in study.axes.iter().zip(raw_axes).enumerate() {
        let (lo, hi) = a.range();
        let touched: Vec<Param> = match &a.effect {
            Effect::Set(ps) => ps.clone(),
            Effect::Scale(terms) => terms.iter().map(|&(p, _)| p).collect(),
        };
        if let (Some((start, stop, _)), Effect::Set(ps)) = (raw.logspace, &a.effect) {
            let big = ps.iter().any(|p| {
                matches!(p.kind(), ParamKind::Stiffness | ParamKind::Damping | ParamKind::Mass)
            });
            if big && start.abs() <= 20.0 && stop.abs() <= 20.0 {
                out.push(format!(
                    "axis[{i}].logspace = [{start}, {stop}, ..] sets {} from {start} to {stop}: logspace takes the values, not their exponents (10^{start} to 10^{stop} is logspace = [{:e}, {:e}, n])",
                    ps.iter().map(|p| p.name()).collect::<Vec<_>>().join(", "),
                    10f64.powf(start),
                    10f64.powf(stop)
                ));
                continue;
            }
        }
        for v in [lo, hi] {
            let mut q = study.base;
            a.apply(&mut q, v);
            if let Some(w) = touched.iter().find_map(|&p| soft(p, q.get(p))) {
                out.push(format!("axis[{i}] `{}` = {v}: {w}", a.name));
                break;
            }
        }
    }
    out
}
