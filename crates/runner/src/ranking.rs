//! Ranking configurations by one metric: nulls last, ties in grid order.

use study_spec::Order;

/// Indices of `values` from best to worst under `order`; NaN (a missing value) last;
/// ties (and the missing values) keep their index order.
pub fn order_indices(values: &[f64], order: Order) -> Vec<usize> {
    let present = |x: f64| if x.is_nan() { None } else { Some(x) };
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| match (present(values[a]), present(values[b])) {
        (Some(x), Some(y)) => match order {
            Order::Asc => x.total_cmp(&y),
            Order::Desc => y.total_cmp(&x),
        },
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    idx
}

/// The 1-based rank of each position of `values` (1 = best; NaN = missing, last).
pub fn ranks(values: &[f64], order: Order) -> Vec<u64> {
    ranks_from_order(&order_indices(values, order))
}

/// The 1-based rank of each position, from the positions in rank order
/// (as [`order_indices`] returns them).
pub fn ranks_from_order(order: &[usize]) -> Vec<u64> {
    let mut r = vec![0; order.len()];
    for (pos, &i) in order.iter().enumerate() {
        r[i] = pos as u64 + 1;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nulls_rank_last_and_ties_keep_grid_order() {
        let v = [3.0, f64::NAN, 1.0, 3.0, f64::NAN, 2.0];
        assert_eq!(ranks(&v, Order::Asc), [3, 5, 1, 4, 6, 2]);
        assert_eq!(ranks(&v, Order::Desc), [1, 5, 4, 2, 6, 3]);
        assert_eq!(order_indices(&v, Order::Asc), [2, 5, 0, 3, 1, 4]);
    }
}
