//! Pareto fronts: the rows that no other row beats on every objective at once.

/// The indices (ascending) of the non-dominated rows of `objectives` (one slice per
/// objective, all of the same length, every objective minimised). Row `a` dominates
/// `b` when it is no worse on every objective and better on one; equal rows do not
/// dominate each other. Rows with a non-finite objective are left out.
///
/// Rows are visited in lexicographic order of their objectives: a row can only be
/// dominated by one before it, and (dominance being transitive) by a member of the
/// front found so far, so each row is compared with the front only.
pub fn front(objectives: &[&[f64]]) -> Vec<usize> {
    let Some(n) = objectives.first().map(|o| o.len()) else { return Vec::new() };
    let key = |r: usize| objectives.iter().map(move |o| o[r]);
    // The lexicographic order, ties broken by row (a total order): sorted by the
    // first objective with the row packed into one integer, so that the sort compares
    // integers in place, then each run of rows equal in it by the others.
    let first = objectives[0];
    let mut packed: Vec<u128> = (0..n)
        .filter(|&r| key(r).all(f64::is_finite))
        .map(|r| u128::from(total_order_bits(first[r])) << 64 | r as u128)
        .collect();
    packed.sort_unstable();
    let mut order: Vec<usize> = packed.into_iter().map(|p| p as u64 as usize).collect();
    for run in order.chunk_by_mut(|&a, &b| first[a].to_bits() == first[b].to_bits()) {
        run.sort_unstable_by(|&a, &b| {
            key(a)
                .zip(key(b))
                .map(|(x, y)| x.total_cmp(&y))
                .find(|o| o.is_ne())
                .unwrap_or(a.cmp(&b))
        });
    }
    let dominates = |a: usize, b: usize| {
        key(a).zip(key(b)).all(|(x, y)| x <= y) && key(a).zip(key(b)).any(|(x, y)| x < y)
    };
    // Latest members first: with two objectives the front's second objective falls
    // member by member, so a dominated row is dominated by the latest (and is told
    // so at the first comparison); with more, the latest are the likeliest.
    let mut out: Vec<usize> = Vec::new();
    for r in order {
        if !out.iter().rev().any(|&f| dominates(f, r)) {
            out.push(r);
        }
    }
    out.sort_unstable();
    out
}

/// An integer whose unsigned order is `f64::total_cmp`'s: the bits of a negative
/// number flipped, those of a positive one with the sign bit set.
pub fn total_order_bits(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A brute-force reference: every row against every other, O(n^2).
    fn brute(objectives: &[&[f64]]) -> Vec<usize> {
        let n = objectives[0].len();
        let ok = |r: usize| objectives.iter().all(|o| o[r].is_finite());
        (0..n)
            .filter(|&b| {
                ok(b)
                    && !(0..n).any(|a| {
                        ok(a)
                            && objectives.iter().all(|o| o[a] <= o[b])
                            && objectives.iter().any(|o| o[a] < o[b])
                    })
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_on_random_points() {
        let mut x = 12345u64;
        let mut next = || {
            x = crate::rng::mix(x.wrapping_add(1));
            // Coarse values so that ties and duplicates occur.
            (x % 20) as f64
        };
        for k in 2..=4 {
            for _ in 0..50 {
                let cols: Vec<Vec<f64>> =
                    (0..k).map(|_| (0..60).map(|_| next()).collect()).collect();
                let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
                assert_eq!(front(&refs), brute(&refs));
            }
        }
    }

    #[test]
    fn total_order_bits_order_as_total_cmp() {
        // Signed zeros, infinities, subnormals, NaNs of both signs: every pair.
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE / 4.0,
            -0.0,
            0.0,
            f64::MIN_POSITIVE / 4.0,
            2.5,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for a in xs {
            for b in xs {
                assert_eq!(
                    total_order_bits(a).cmp(&total_order_bits(b)),
                    a.total_cmp(&b),
                    "{a} {b}"
                );
            }
        }
    }

    #[test]
    fn a_known_front() {
        // (1,5) (2,3) (3,4) (4,1) (2,3) (NaN,0): (3,4) is dominated by (2,3); the two
        // equal (2,3) rows are both on the front; the NaN row is left out.
        let a = [1.0, 2.0, 3.0, 4.0, 2.0, f64::NAN];
        let b = [5.0, 3.0, 4.0, 1.0, 3.0, 0.0];
        assert_eq!(front(&[&a, &b]), vec![0, 1, 3, 4]);
        assert!(front(&[]).is_empty());
    }
}
