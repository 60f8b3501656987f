//! Variance-based sensitivity: the Saltelli design and Jansen's estimators of the
//! first-order and total Sobol indices (Saltelli et al. 2010, "Variance based
//! sensitivity analysis of model output", Table 2, estimators (b) and (f)), with
//! bootstrap percentile intervals.

use crate::design::{DesignError, SobolSequence};
use crate::rng::SplitMix;

/// The Saltelli design for `dims` inputs and `base` rows: row `j` is point `j` of a
/// `2 dims`-dimensional Sobol sequence, its first half the row `A_j` and its second
/// half `B_j`. Each row is evaluated `dims + 2` times, in this order (evaluation `k` is
/// slot `k % (dims + 2)` of row `k / (dims + 2)`): `A_j`, `B_j`, then `A_B^(i)_j` for
/// each input `i` (`A_j` with input `i` taken from `B_j`).
#[derive(Clone, Debug)]
pub struct Saltelli {
    base: u64,
    dims: usize,
    seq: SobolSequence,
}

impl Saltelli {
    /// The design with `base` rows over `dims` inputs.
    pub fn new(base: u64, dims: usize) -> Result<Self, DesignError> {
        if base == 0 {
            return Err(DesignError::Empty);
        }
        Ok(Self { base, dims, seq: SobolSequence::new(2 * dims)? })
    }

    /// Rows (N).
    pub fn base(&self) -> u64 {
        self.base
    }

    /// Inputs (d).
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Evaluations: `N (d + 2)`.
    pub fn len(&self) -> u64 {
        self.base * (self.dims as u64 + 2)
    }

    /// Whether there are none (never).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The unit-cube input of evaluation `k` into `out` (`out.len() == dims`);
    /// `buf` is scratch of length `2 dims`.
    pub fn point(&self, k: u64, buf: &mut [f64], out: &mut [f64]) {
        let d = self.dims as u64;
        let (row, slot) = (k / (d + 2), k % (d + 2));
        self.seq.point(row, buf);
        let (a, b) = buf.split_at(self.dims);
        match slot {
            0 => out.copy_from_slice(a),
            1 => out.copy_from_slice(b),
            s => {
                out.copy_from_slice(a);
                let i = (s - 2) as usize;
                out[i] = b[i];
            }
        }
    }
}

/// The indices of one output, with their bootstrap intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// First-order index of each input.
    pub first: Vec<f64>,
    /// Its interval, (low, high).
    pub first_ci: Vec<(f64, f64)>,
    /// Total index of each input.
    pub total: Vec<f64>,
    /// Its interval.
    pub total_ci: Vec<(f64, f64)>,
    /// Rows used: those whose every evaluation is finite.
    pub rows_used: usize,
    /// Rows left out because an evaluation failed (non-finite).
    pub rows_dropped: usize,
    /// The output's variance over the A and B rows used.
    pub variance: f64,
}

/// Jansen's first-order and total indices from the rows `rows` of `values` (each
/// row `[f(A), f(B), f(A_B^(1)), ..]`).
fn jansen(values: &[f64], dims: usize, rows: &[usize]) -> (Vec<f64>, Vec<f64>, f64) {
    let w = dims + 2;
    let n = rows.len() as f64;
    let (mut s, mut s2) = (0.0, 0.0);
    for &r in rows {
        for &y in &values[r * w..r * w + 2] {
            s += y;
            s2 += y * y;
        }
    }
    let mean = s / (2.0 * n);
    let var = (s2 / (2.0 * n) - mean * mean).max(0.0);
    let mut first = vec![0.0; dims];
    let mut total = vec![0.0; dims];
    for &r in rows {
        let row = &values[r * w..(r + 1) * w];
        let (fa, fb) = (row[0], row[1]);
        for i in 0..dims {
            let fab = row[2 + i];
            first[i] += (fb - fab) * (fb - fab);
            total[i] += (fa - fab) * (fa - fab);
        }
    }
    for i in 0..dims {
        first[i] = if var > 0.0 { (var - first[i] / (2.0 * n)) / var } else { f64::NAN };
        total[i] = if var > 0.0 { total[i] / (2.0 * n) / var } else { f64::NAN };
    }
    (first, total, var)
}

/// The `q` quantile (0..1) of `v`, sorted in place, by linear interpolation.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let x = q * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

/// First-order and total indices of one output from its evaluations in design order
/// (`values.len() == N (d + 2)`; a failed evaluation is NaN and drops its row), with
/// `resamples` bootstrap resamples of the rows (seeded by `seed`) giving percentile
/// intervals at `confidence` (e.g. 0.95). `None` when fewer than two rows are usable.
pub fn estimate(
    values: &[f64],
    dims: usize,
    resamples: usize,
    confidence: f64,
    seed: u64,
) -> Option<Estimate> {
    let w = dims + 2;
    let n = values.len() / w;
    let rows: Vec<usize> =
        (0..n).filter(|&r| values[r * w..(r + 1) * w].iter().all(|y| y.is_finite())).collect();
    if rows.len() < 2 {
        return None;
    }
    let (first, total, variance) = jansen(values, dims, &rows);
    let mut rng = SplitMix::new(seed);
    let mut boot_first = vec![Vec::with_capacity(resamples); dims];
    let mut boot_total = vec![Vec::with_capacity(resamples); dims];
    let mut sample = vec![0; rows.len()];
    for _ in 0..resamples {
        for s in &mut sample {
            *s = rows[rng.below(rows.len())];
        }
        let (f, t, _) = jansen(values, dims, &sample);
        for i in 0..dims {
            boot_first[i].push(f[i]);
            boot_total[i].push(t[i]);
        }
    }
    let tail = (1.0 - confidence) / 2.0;
    let interval = |b: &mut Vec<f64>, point: f64| {
        if b.is_empty() { (point, point) } else { (quantile(b, tail), quantile(b, 1.0 - tail)) }
    };
    let first_ci = (0..dims).map(|i| interval(&mut boot_first[i], first[i])).collect();
    let total_ci = (0..dims).map(|i| interval(&mut boot_total[i], total[i])).collect();
    Some(Estimate {
        first,
        first_ci,
        total,
        total_ci,
        rows_used: rows.len(),
        rows_dropped: n - rows.len(),
        variance,
    })
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    /// The Ishigami function (Ishigami and Homma 1990) on `[-pi, pi]^3`, a = 7, b = 0.1.
    fn ishigami(x: &[f64]) -> f64 {
        let (a, b) = (7.0, 0.1);
        x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
    }

    /// Its indices in closed form: V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8, V3 = 0,
    /// V13 = 8 b^2 pi^8 / 225, V = V1 + V2 + V13.
    fn ishigami_indices() -> ([f64; 3], [f64; 3]) {
        let (a, b) = (7.0f64, 0.1f64);
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        let v = v1 + v2 + v13;
        ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
    }

    fn evaluate(design: &Saltelli, f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
        let d = design.dims();
        let (mut buf, mut u) = (vec![0.0; 2 * d], vec![0.0; d]);
        (0..design.len())
            .map(|k| {
                design.point(k, &mut buf, &mut u);
                let x: Vec<f64> = u.iter().map(|t| -PI + 2.0 * PI * t).collect();
                f(&x)
            })
            .collect()
    }

    #[test]
    fn ishigami_indices_match_the_closed_form() {
        // S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437). With 2^14 rows of a
        // Sobol design the Jansen estimates are within 0.01 of them (absolute), and the
        // 95 % bootstrap intervals hold the estimates and are narrower than 0.05.
        let design = Saltelli::new(1 << 14, 3).unwrap();
        let values = evaluate(&design, ishigami);
        let e = estimate(&values, 3, 200, 0.95, 7).unwrap();
        let (s1, st) = ishigami_indices();
        for i in 0..3 {
            assert!((e.first[i] - s1[i]).abs() < 0.01, "S1[{i}] = {} vs {}", e.first[i], s1[i]);
            assert!((e.total[i] - st[i]).abs() < 0.01, "ST[{i}] = {} vs {}", e.total[i], st[i]);
            for (x, (lo, hi)) in [(e.first[i], e.first_ci[i]), (e.total[i], e.total_ci[i])] {
                assert!(lo <= x && x <= hi && hi - lo < 0.05, "{x} not in ({lo}, {hi})");
            }
        }
        assert_eq!((e.rows_used, e.rows_dropped), (1 << 14, 0));
        let v = 0.5 * (1.0 + 0.1 * PI.powi(4) / 5.0).powi(2)
            + 49.0 / 8.0
            + 8.0 * 0.01 * PI.powi(8) / 225.0;
        assert!((e.variance - v).abs() < 0.01 * v, "variance {} vs {v}", e.variance);
    }

    #[test]
    fn additive_function_has_equal_first_and_total_indices() {
        // f = x1 + 2 x2 on [-pi, pi]^2 (no interactions): S_i = ST_i = c_i^2 / sum c^2,
        // i.e. 0.2 and 0.8, within 0.005.
        let design = Saltelli::new(1 << 12, 2).unwrap();
        let values = evaluate(&design, |x| x[0] + 2.0 * x[1]);
        let e = estimate(&values, 2, 0, 0.95, 1).unwrap();
        for (i, s) in [0.2, 0.8].into_iter().enumerate() {
            assert!((e.first[i] - s).abs() < 0.005 && (e.total[i] - s).abs() < 0.005);
        }
    }

    #[test]
    fn failed_rows_are_dropped_and_counted() {
        let design = Saltelli::new(256, 3).unwrap();
        let mut values = evaluate(&design, ishigami);
        values[5 * 5 + 3] = f64::NAN;
        values[9 * 5] = f64::NAN;
        let e = estimate(&values, 3, 10, 0.9, 3).unwrap();
        assert_eq!((e.rows_used, e.rows_dropped), (254, 2));
        assert!(estimate(&[f64::NAN; 10], 3, 10, 0.9, 3).is_none());
    }

    #[test]
    fn design_slots_mix_a_and_b() {
        let design = Saltelli::new(8, 3).unwrap();
        let (mut buf, mut a, mut b, mut ab) =
            (vec![0.0; 6], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        for row in 0..8u64 {
            design.point(row * 5, &mut buf, &mut a);
            design.point(row * 5 + 1, &mut buf, &mut b);
            for i in 0..3 {
                design.point(row * 5 + 2 + i as u64, &mut buf, &mut ab);
                for j in 0..3 {
                    let want = if j == i { b[j] } else { a[j] };
                    assert_eq!(ab[j].to_bits(), want.to_bits());
                }
            }
        }
        assert_eq!(design.len(), 40);
    }
}
