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
