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
        let touched = a.effect.params();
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

#[cfg(test)]
mod tests {
    use crate::Study;

    fn warnings(extra: &str) -> Vec<String> {
        let text = format!("name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n{extra}");
        Study::from_toml(&text, "t.toml").unwrap().warnings
    }

    #[test]
    fn a_logspace_of_exponents_is_named_with_the_values_meant() {
        let w = warnings("[[axis]]\nname = \"mounts\"\nlogspace = [4, 5, 3]\nset = \"k_c1\"\n");
        // 10^4 to 10^5 N/m was meant; the axis is warned of once, for its exponents.
        let want = "axis[0].logspace = [4, 5, ..] sets k_c1 from 4 to 5: logspace takes the values, not their exponents (10^4 to 10^5 is logspace = [1e4, 1e5, n])";
        assert_eq!(w.iter().filter(|w| w.starts_with("axis[0]")).collect::<Vec<_>>(), [want]);
        // The values themselves: no slip.
        let w = warnings("[[axis]]\nname = \"mounts\"\nlogspace = [1e4, 1e5, 3]\nset = \"k_c1\"\n");
        assert!(w.iter().all(|w| !w.starts_with("axis[0]")), "{w:?}");
        // Small ends of a length are lengths.
        let w = warnings("[[axis]]\nname = \"seat\"\nlogspace = [0.1, 0.5, 3]\nset = \"l1\"\n");
        assert!(w.iter().all(|w| !w.starts_with("axis[0]")), "{w:?}");
    }

    #[test]
    fn a_soft_spring_or_a_light_mass_is_warned_of_at_the_baseline_and_an_axis_s_end() {
        let w = warnings("[model.params]\nk_s = 12\n");
        assert!(
            w.iter().any(|w| w.starts_with("the baseline's k_s = 12 N/m is under 1e3 N/m")),
            "{w:?}"
        );
        // An axis that scales the seat's mass by 0.005 to 1: 0.45 kg to 90 kg at its ends.
        let w = warnings("[[axis]]\nname = \"light\"\nvalues = [0.005, 1]\nscale = { m_s = 1 }\n");
        assert!(
            w.iter().any(|w| w == "axis[0] `light` = 0.005: m_s = 0.45 kg is under 1 kg (a value in tonnes meant?)"),
            "{w:?}"
        );
    }
}
