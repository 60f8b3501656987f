//! Which parameters explain a given share of a metric's variance: the sentence a
//! sensitivity analysis ends in ("k_c2 and m_c explain 90 % of the variance").

/// The fewest of `shares` (fractions of one variance, e.g. first-order Sobol
/// indices) whose sum reaches `target`, largest first: their indices into `shares`.
/// A negative estimate (sampling noise about zero) counts as zero and a NaN is
/// skipped. `None` when all of them together fall short of `target`: the rest of
/// the variance is in the parameters' interactions.
pub fn fewest_reaching(shares: &[f64], target: f64) -> Option<Vec<usize>> {
    let mut order: Vec<usize> = (0..shares.len()).filter(|&i| !shares[i].is_nan()).collect();
    order.sort_by(|&a, &b| shares[b].total_cmp(&shares[a]).then(a.cmp(&b)));
    let mut sum = 0.0;
    for (n, &i) in order.iter().enumerate() {
        sum += shares[i].max(0.0);
        // Rounding alone must not miss the target (0.6 + 0.3 < 0.9 in binary).
        if sum >= target - 1e-12 {
            return Some(order[..=n].to_vec());
        }
    }
    None
}

/// The fewest of the parameters whose total Sobol indices are `totals` that leave
/// out at most `rest` of the variance, largest first: their indices. The parameters
/// left out have total indices summing to at most `rest`; a group's total index is
/// at most the sum of its members' (each interaction is counted at least once), so
/// the group kept explains, with its own interactions, at least `1 - rest` of the
/// variance. NaNs count as zero; an empty set when every total is within `rest`.
pub fn fewest_leaving(totals: &[f64], rest: f64) -> Vec<usize> {
    let t = |i: usize| if totals[i].is_nan() { 0.0 } else { totals[i].max(0.0) };
    let mut order: Vec<usize> = (0..totals.len()).collect();
    order.sort_by(|&a, &b| t(b).total_cmp(&t(a)).then(a.cmp(&b)));
    let mut left: f64 = order.iter().map(|&i| t(i)).sum();
    let mut kept = Vec::new();
    for &i in &order {
        if left <= rest + 1e-12 {
            break;
        }
        left -= t(i);
        kept.push(i);
    }
    kept
}

/// The shares of the variance of `ln(metric)` that a first-order (linear) model puts
/// on each parameter when every parameter varies by the same small relative spread
/// and independently: `e_i^2 / sum_j e_j^2` for the elasticities `e_i =
/// d ln(metric) / d ln(p_i)` of a one-at-a-time analysis. All zero when every
/// elasticity is.
pub fn linear_shares(elasticities: &[f64]) -> Vec<f64> {
    let total: f64 = elasticities.iter().filter(|e| e.is_finite()).map(|e| e * e).sum();
    elasticities
        .iter()
        .map(|e| if total > 0.0 && e.is_finite() { e * e / total } else { 0.0 })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fewest_largest_shares_that_reach_the_target() {
        let s = [0.05, 0.5, 0.15, 0.3];
        assert_eq!(fewest_reaching(&s, 0.9), Some(vec![1, 3, 2]));
        assert_eq!(fewest_reaching(&s, 0.5), Some(vec![1]));
        // Interactions carry a fifth: the first-order shares never reach 0.9.
        assert_eq!(fewest_reaching(&[0.4, 0.3, 0.1], 0.9), None);
        // A negative estimate adds nothing, a NaN is passed over.
        assert_eq!(fewest_reaching(&[-0.02, f64::NAN, 0.95], 0.9), Some(vec![2]));
        assert_eq!(fewest_reaching(&[0.6, -0.1, 0.3], 0.9), Some(vec![0, 2]));
    }

    #[test]
    fn the_fewest_whose_complement_leaves_at_most_the_rest() {
        // Totals 0.5, 0.4, 0.08, 0.04, 0.02: leaving out the last three leaves 0.14,
        // the last two 0.06.
        let t = [0.08, 0.5, 0.02, 0.4, 0.04];
        assert_eq!(fewest_leaving(&t, 0.1), vec![1, 3, 0]);
        assert_eq!(fewest_leaving(&t, 0.15), vec![1, 3]);
        assert_eq!(fewest_leaving(&t, 1.5), Vec::<usize>::new());
        assert_eq!(fewest_leaving(&[0.9, f64::NAN, -0.01], 0.1), vec![0]);
    }

    #[test]
    fn linear_shares_match_the_variance_of_a_power_law() {
        // metric = p1^2 p2^-1 with ln p_i independent of one variance s^2:
        // var(ln metric) = (4 + 1) s^2, so the shares are 4/5 and 1/5 (to rounding).
        let shares = linear_shares(&[2.0, -1.0, 0.0]);
        for (got, want) in shares.iter().zip([0.8, 0.2, 0.0]) {
            assert!((got - want).abs() < 1e-15, "{got} against {want}");
        }
        assert!(linear_shares(&[0.0, 0.0]).iter().all(|&s| s.abs() < 1e-300));
    }
}
