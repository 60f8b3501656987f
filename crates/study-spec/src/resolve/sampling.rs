//! `[sampling]`: a space-filling design (a Latin hypercube or a Sobol sequence) of
//! `samples` points over the axes' ranges, in place of their grid.

use super::values::{MAX_GRID, count, invalid};
use crate::raw::RawSampling;
use crate::{Axis, ErrorKind, SampleDesign, Sampling, SamplingMethod};

/// Warns (into `warnings`) when `n`, the points of a Sobol design at `key`, is no
/// power of two.
pub(super) fn power_of_two_warning(key: &str, n: u64, warnings: &mut Vec<String>) {
    if !n.is_power_of_two() {
        warnings.push(format!(
            "`{key}` = {n} is not a power of two: a Sobol design is balanced only at powers of two (next: {})",
            n.next_power_of_two()
        ));
    }
}

/// `[sampling]` over `axes`; a Sobol design of points no power of two warned of.
pub(super) fn sampling(
    r: &RawSampling,
    axes: &[Axis],
    warnings: &mut Vec<String>,
) -> Result<SampleDesign, ErrorKind> {
    let method = match r.method.as_str() {
        "lhs" => SamplingMethod::Lhs,
        "sobol" => SamplingMethod::Sobol,
        other => return Err(invalid("sampling.method", other, "must be \"lhs\" or \"sobol\"")),
    };
    let samples = count("sampling.samples", r.samples, 1, MAX_GRID as i64)?;
    let seed = count("sampling.seed", r.seed.unwrap_or(0), 0, i64::MAX)?;
    if axes.is_empty() {
        return Err(invalid(
            "sampling",
            r.method.as_str(),
            "needs at least one [[axis]] to sample",
        ));
    }
    if let Some((i, a)) = axes.iter().enumerate().find(|(_, a)| {
        let (lo, hi) = a.range();
        hi <= lo
    }) {
        return Err(invalid(
            format!("axis[{i}]"),
            &a.values,
            "a sampled axis needs a range: two or more distinct values",
        ));
    }
    if method == SamplingMethod::Sobol {
        power_of_two_warning("sampling.samples", samples, warnings);
    }
    let spec = Sampling { method, samples, seed };
    SampleDesign::new(spec, axes.len()).map_err(|e| invalid("sampling", axes.len(), e.to_string()))
}

#[cfg(test)]
mod tests {
    use solver_core::Param;

    use super::{power_of_two_warning, sampling};
    use crate::raw::RawSampling;
    use crate::{Axis, Effect, SamplingMethod};

    fn axis(values: &[f64]) -> Axis {
        Axis {
            name: "a".into(),
            values: values.to_vec(),
            effect: Effect::Set(vec![Param::KS]),
            log: false,
        }
    }

    fn raw(method: &str, samples: i64) -> RawSampling {
        RawSampling { method: method.into(), samples, seed: None }
    }

    #[test]
    fn a_sobol_design_of_points_no_power_of_two_is_warned_of_with_the_next() {
        let mut w = Vec::new();
        for n in [1, 2, 1024, 1 << 40] {
            power_of_two_warning("k", n, &mut w);
        }
        assert!(w.is_empty(), "{w:?}");
        power_of_two_warning("sampling.samples", 1000, &mut w);
        power_of_two_warning("k", 1025, &mut w);
        assert_eq!(
            w,
            [
                "`sampling.samples` = 1000 is not a power of two: a Sobol design is balanced only at powers of two (next: 1024)",
                "`k` = 1025 is not a power of two: a Sobol design is balanced only at powers of two (next: 2048)",
            ]
        );
    }

    #[test]
    fn only_a_sobol_design_is_warned_of() {
        let axes = [axis(&[1e4, 2e4])];
        let mut w = Vec::new();
        let d = sampling(&raw("lhs", 1000), &axes, &mut w).unwrap();
        assert_eq!(
            (d.spec().method, d.spec().samples, d.spec().seed),
            (SamplingMethod::Lhs, 1000, 0)
        );
        assert!(w.is_empty(), "{w:?}");
        let d = sampling(&raw("sobol", 1000), &axes, &mut w).unwrap();
        assert_eq!(d.spec().method, SamplingMethod::Sobol);
        assert_eq!(w.len(), 1);
        assert!(w[0].ends_with("(next: 1024)"), "{w:?}");
    }

    #[test]
    fn a_design_needs_axes_each_of_a_range() {
        let mut w = Vec::new();
        let e = sampling(&raw("lhs", 8), &[], &mut w).unwrap_err().to_string();
        assert_eq!(e, "`sampling` = \"lhs\": needs at least one [[axis]] to sample");
        let axes = [axis(&[1e4, 2e4]), axis(&[3e4, 3e4])];
        let e = sampling(&raw("lhs", 8), &axes, &mut w).unwrap_err().to_string();
        assert_eq!(
            e,
            "`axis[1]` = [30000.0, 30000.0]: a sampled axis needs a range: two or more distinct values"
        );
        let e = sampling(&raw("grid", 8), &axes, &mut w).unwrap_err().to_string();
        assert_eq!(e, "`sampling.method` = \"grid\": must be \"lhs\" or \"sobol\"");
        let e = sampling(&raw("sobol", 0), &axes, &mut w).unwrap_err().to_string();
        assert_eq!(e, "`sampling.samples` = 0: must be >= 1");
    }
}
