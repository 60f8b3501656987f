//! One-at-a-time sensitivity: the elasticity `d ln f / d ln p` of an output to an
//! input at a point, by central differences in `ln p`.

/// The two evaluations of one central difference: the input times `1 + step` and
/// times `1 - step`.
pub fn factors(step: f64) -> [f64; 2] {
    [1.0 + step, 1.0 - step]
}

/// The elasticity from `f(p (1 + step))` and `f(p (1 - step))`:
/// `(ln f+ - ln f-) / (ln(1 + step) - ln(1 - step))`, exact for power laws `f = c p^k`
/// and second-order accurate in `step` otherwise. When an output is not positive, the
/// same difference on `f` itself, relative to `f0 = f(p)`. `None` when neither is defined.
pub fn elasticity(f_plus: f64, f_minus: f64, f0: f64, step: f64) -> Option<f64> {
    let dlnp = (1.0 + step).ln() - (1.0 - step).ln();
    let e = if f_plus > 0.0 && f_minus > 0.0 {
        (f_plus.ln() - f_minus.ln()) / dlnp
    } else if f0 != 0.0 {
        (f_plus - f_minus) / (f0 * dlnp)
    } else {
        return None;
    };
    e.is_finite().then_some(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_laws_are_exact() {
        // f = 3 p^k: the elasticity is k for any step, to round-off (1e-12).
        for k in [-2.0, -0.5, 0.0, 1.0, 2.5] {
            for step in [1e-4, 1e-2, 0.3] {
                let p = 1.7f64;
                let f = |x: f64| 3.0 * x.powf(k);
                let [up, down] = factors(step);
                let e = elasticity(f(p * up), f(p * down), f(p), step).unwrap();
                assert!((e - k).abs() < 1e-9, "k = {k}, step {step}: {e}");
            }
        }
    }

    #[test]
    fn smooth_functions_converge_at_second_order() {
        // f = exp(p): d ln f / d ln p = p. The error shrinks ~100x for a 10x smaller step.
        let p = 0.8f64;
        let err = |step: f64| {
            let [up, down] = factors(step);
            (elasticity((p * up).exp(), (p * down).exp(), p.exp(), step).unwrap() - p).abs()
        };
        assert!(err(1e-3) < 1e-6);
        assert!(err(1e-2) / err(1e-3) > 50.0);
    }

    #[test]
    fn non_positive_outputs_fall_back_to_the_relative_difference() {
        // f = p - 2 at p = 1 (negative): d f / d ln p / f = p / (p - 2) = -1, within 1e-6.
        let step = 1e-4;
        let [up, down] = factors(step);
        let e = elasticity(up - 2.0, down - 2.0, -1.0, step).unwrap();
        assert!((e + 1.0).abs() < 1e-6);
        assert_eq!(elasticity(0.0, 0.0, 0.0, step), None);
    }
}
