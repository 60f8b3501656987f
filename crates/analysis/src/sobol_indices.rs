//! Variance-based sensitivity: the Saltelli design and Jansen's estimators of the
//! first-order and total Sobol indices (Saltelli et al. 2010, "Variance based
//! sensitivity analysis of model output", Table 2, estimators (b) and (f)), with
//! Poisson-bootstrap percentile intervals, accumulated in one streaming pass over
//! the design rows (memory for the resamples' sums only, not for the rows).

use crate::design::{DesignError, SobolSequence};
use crate::rng::{mix, unit};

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
    pub rows_used: u64,
    /// Rows left out because an evaluation failed (non-finite).
    pub rows_dropped: u64,
    /// The output's variance over the A and B rows used.
    pub variance: f64,
}

/// Weighted sums of one output over the rows seen, for one resample: the weight,
/// then `sum (y_A + y_B)`, `sum (y_A^2 + y_B^2)` (both about the output's shift),
/// then per input `sum (f_B - f_AB)^2` and per input `sum (f_A - f_AB)^2`.
fn terms(dims: usize) -> usize {
    3 + 2 * dims
}

/// The slots of an accumulator: the plain estimate, when it holds it, then its
/// resamples.
fn slots(plain: bool, resamples: &std::ops::Range<u64>) -> usize {
    usize::from(plain) + (resamples.end - resamples.start) as usize
}

/// A Poisson(1) count from a uniform `u` in [0, 1), by inversion of its distribution
/// function (`P(k) = e^-1 / k!`).
fn poisson1(u: f64) -> u32 {
    let mut p = (-1.0f64).exp();
    let (mut k, mut cdf) = (0u32, p);
    while u >= cdf && k < 32 {
        k += 1;
        p /= f64::from(k);
        cdf += p;
    }
    k
}

/// The Poisson bootstrap weight of design row `row` in resample `resample` under
/// `seed`: a function of the three alone, so it is the same whatever order, chunk,
/// shard or thread the row is met in.
pub fn poisson_weight(seed: u64, row: u64, resample: u64) -> u32 {
    poisson1(unit(mix(mix(mix(seed ^ 0x9e37_79b9_7f4a_7c15) ^ row) ^ resample)))
}

/// Jansen's first-order and total indices (Saltelli et al. 2010, Table 2, (b) and
/// (f)) of several outputs, accumulated row by row in one streaming pass, with a
/// Poisson bootstrap (Hanley and MacGibbon 2006; Chamandy et al. 2012): resample `b`
/// weights each row by a Poisson(1) count drawn from `(seed, row, b)`, so the
/// accumulator holds only weighted sums per resample and output, never the rows.
///
/// One accumulator may cover a range of resamples ([`Jansen::with_resamples`]):
/// accumulators over disjoint ranges, fed the same rows, give between them the same
/// sums as one over all, so the resamples can be shared among threads. Rows are
/// summed in the order they are pushed: push them in design-row order for results
/// that do not depend on how the evaluations were chunked.
#[derive(Clone, Debug)]
pub struct Jansen {
    dims: usize,
    outputs: usize,
    seed: u64,
    /// Whether the plain estimate (every weight 1) is accumulated here.
    plain: bool,
    /// The resamples accumulated here.
    resamples: std::ops::Range<u64>,
    /// Per output, the value its squares are taken about (its first finite f(A)),
    /// which keeps the one-pass variance free of cancellation.
    shift: Vec<Option<f64>>,
    /// `sums[(s * outputs + o) * terms + t]`: slot `s` (the plain estimate first, if
    /// held, then the resamples), output `o`, term `t`.
    sums: Vec<f64>,
    /// Per output, the rows used and dropped by the plain estimate.
    used: Vec<u64>,
    dropped: Vec<u64>,
    /// Scratch: the terms of the current row per output (NaN: the row is dropped).
    row_terms: Vec<f64>,
}

impl Jansen {
    /// An accumulator of the plain estimate and resamples `0..resamples` of `outputs`
    /// outputs over `dims` inputs.
    pub fn new(dims: usize, outputs: usize, resamples: u64, seed: u64) -> Self {
        Self::with_resamples(dims, outputs, true, 0..resamples, seed)
    }

    /// An accumulator of the resamples `resamples` only, and of the plain estimate
    /// when `plain`.
    pub fn with_resamples(
        dims: usize,
        outputs: usize,
        plain: bool,
        resamples: std::ops::Range<u64>,
        seed: u64,
    ) -> Self {
        let slots = slots(plain, &resamples);
        Self {
            dims,
            outputs,
            seed,
            plain,
            resamples,
            shift: vec![None; outputs],
            sums: vec![0.0; slots * outputs * terms(dims)],
            used: vec![0; outputs],
            dropped: vec![0; outputs],
            row_terms: vec![0.0; outputs * terms(dims)],
        }
    }

    /// Evaluations per design row: `dims + 2`.
    pub fn width(&self) -> usize {
        self.dims + 2
    }

    /// Adds design row `row`: `values[o * width + k]` is output `o` at slot `k` of the
    /// row (`f(A)`, `f(B)`, then `f(A_B^(i))`). An output with a non-finite value in
    /// the row leaves the row out of that output's sums.
    pub fn push(&mut self, row: u64, values: &[f64]) {
        let (w, nt) = (self.width(), terms(self.dims));
        assert_eq!(values.len(), self.outputs * w, "one row of every output");
        for o in 0..self.outputs {
            let y = &values[o * w..(o + 1) * w];
            let t = &mut self.row_terms[o * nt..(o + 1) * nt];
            if !y.iter().all(|v| v.is_finite()) {
                t[0] = f64::NAN;
                if self.plain {
                    self.dropped[o] += 1;
                }
                continue;
            }
            if self.plain {
                self.used[o] += 1;
            }
            let c = *self.shift[o].get_or_insert(y[0]);
            let (fa, fb) = (y[0], y[1]);
            let (ya, yb) = (fa - c, fb - c);
            t[0] = 1.0;
            t[1] = ya + yb;
            t[2] = ya * ya + yb * yb;
            for i in 0..self.dims {
                let fab = y[2 + i];
                t[3 + i] = (fb - fab) * (fb - fab);
                t[3 + self.dims + i] = (fa - fab) * (fa - fab);
            }
        }
        let per_slot = self.outputs * nt;
        let slots = slots(self.plain, &self.resamples);
        for s in 0..slots {
            let weight = if self.plain && s == 0 {
                1
            } else {
                let b = self.resamples.start + (s - usize::from(self.plain)) as u64;
                poisson_weight(self.seed, row, b)
            };
            if weight == 0 {
                continue;
            }
            let w = f64::from(weight);
            let acc = &mut self.sums[s * per_slot..(s + 1) * per_slot];
            for (a, t) in acc.chunks_exact_mut(nt).zip(self.row_terms.chunks_exact(nt)) {
                if t[0].is_nan() {
                    continue;
                }
                for (a, t) in a.iter_mut().zip(t) {
                    *a += w * t;
                }
            }
        }
    }

    /// The rows of output `o` used and dropped by the plain estimate (zero unless
    /// this accumulator holds it).
    pub fn rows(&self, o: usize) -> (u64, u64) {
        (self.used[o], self.dropped[o])
    }

    /// The indices of every output: `None` for an output with fewer than two usable
    /// rows. `parts` are the accumulators that hold the resamples (this one first; it
    /// must hold the plain estimate), in any order; intervals are the `confidence`
    /// percentile intervals over the resamples whose weights cover at least two rows.
    pub fn estimate(parts: &[Self], confidence: f64) -> Vec<Option<Estimate>> {
        let head = &parts[0];
        assert!(head.plain, "the first accumulator holds the plain estimate");
        let d = head.dims;
        let tail = (1.0 - confidence) / 2.0;
        (0..head.outputs)
            .map(|o| {
                fn at(acc: &Jansen, s: usize, o: usize) -> &[f64] {
                    let (nt, per_slot) = (terms(acc.dims), acc.outputs * terms(acc.dims));
                    &acc.sums[s * per_slot + o * nt..][..nt]
                }
                let (first, total, variance) = indices(at(head, 0, o), d)?;
                let (mut bf, mut bt) = (vec![Vec::new(); d], vec![Vec::new(); d]);
                for acc in parts {
                    for s in usize::from(acc.plain)..slots(acc.plain, &acc.resamples) {
                        let Some((f, t, _)) = indices(at(acc, s, o), d) else { continue };
                        // A resample without variance has no indices; it is left out.
                        for i in 0..d {
                            if f[i].is_finite() && t[i].is_finite() {
                                bf[i].push(f[i]);
                                bt[i].push(t[i]);
                            }
                        }
                    }
                }
                let interval = |b: &mut Vec<f64>, point: f64| {
                    if b.is_empty() {
                        (point, point)
                    } else {
                        (quantile(b, tail), quantile(b, 1.0 - tail))
                    }
                };
                Some(Estimate {
                    first_ci: (0..d).map(|i| interval(&mut bf[i], first[i])).collect(),
                    total_ci: (0..d).map(|i| interval(&mut bt[i], total[i])).collect(),
                    first,
                    total,
                    rows_used: head.used[o],
                    rows_dropped: head.dropped[o],
                    variance,
                })
            })
            .collect()
    }
}

/// First-order and total indices and the variance from one slot's sums; `None` when
/// the weights cover fewer than two rows.
fn indices(s: &[f64], dims: usize) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let n = s[0];
    if n < 2.0 {
        return None;
    }
    let mean = s[1] / (2.0 * n);
    let var = (s[2] / (2.0 * n) - mean * mean).max(0.0);
    let ratio = |x: f64| if var > 0.0 { x / var } else { f64::NAN };
    let first = (0..dims).map(|i| ratio(var - s[3 + i] / (2.0 * n))).collect();
    let total = (0..dims).map(|i| ratio(s[3 + dims + i] / (2.0 * n))).collect();
    Some((first, total, var))
}

/// The `q` quantile (0..1) of `v`, sorted in place, by linear interpolation.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let x = q * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::rng::SplitMix;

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

    /// The estimate of one output from its evaluations in design order.
    fn estimate(
        values: &[f64],
        dims: usize,
        resamples: u64,
        confidence: f64,
        seed: u64,
    ) -> Option<Estimate> {
        let mut acc = Jansen::new(dims, 1, resamples, seed);
        for (row, v) in values.chunks_exact(dims + 2).enumerate() {
            acc.push(row as u64, v);
        }
        Jansen::estimate(&[acc], confidence).pop().flatten()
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
    fn a_large_offset_does_not_cost_precision() {
        // The same Ishigami outputs plus 1e9: the indices do not depend on an offset,
        // and the shifted one-pass sums keep them within 1e-9 of the unshifted ones
        // (the textbook one-pass variance, sum y^2 / n - mean^2, loses every digit here:
        // y^2 ~ 1e18 against a variance of 14).
        let design = Saltelli::new(1 << 10, 3).unwrap();
        let values = evaluate(&design, ishigami);
        let offset: Vec<f64> = values.iter().map(|v| v + 1e9).collect();
        let (a, b) =
            (estimate(&values, 3, 0, 0.9, 1).unwrap(), estimate(&offset, 3, 0, 0.9, 1).unwrap());
        for i in 0..3 {
            assert!((a.first[i] - b.first[i]).abs() < 1e-9, "{} vs {}", a.first[i], b.first[i]);
            assert!((a.total[i] - b.total[i]).abs() < 1e-9, "{} vs {}", a.total[i], b.total[i]);
        }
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
    fn poisson_weights_have_the_poisson_1_distribution() {
        // Over 200000 (row, resample) pairs: mean 1 and variance 1 within 0.02, and
        // P(0) = e^-1 = 0.3679, P(1) = e^-1, P(2) = e^-1 / 2 within 0.005 (the standard
        // error of each is about 0.002 and 0.001).
        let n = 200_000u64;
        let w: Vec<f64> = (0..n).map(|k| f64::from(poisson_weight(11, k / 200, k % 200))).collect();
        let mean = w.iter().sum::<f64>() / n as f64;
        let var = w.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 0.02 && (var - 1.0).abs() < 0.02, "{mean} {var}");
        let e1 = (-1.0f64).exp();
        for (k, p) in [(0.0, e1), (1.0, e1), (2.0, e1 / 2.0)] {
            let share = w.iter().filter(|&&x| (x - k).abs() < 0.5).count() as f64 / n as f64;
            assert!((share - p).abs() < 0.005, "P({k}) = {share} vs {p}");
        }
    }

    #[test]
    fn bootstrap_intervals_match_the_spread_of_independent_replications() {
        // An independent reference for the intervals: the sampling distribution itself.
        // 60 replications of a plain Monte Carlo design (N = 1024 random rows each) give
        // the standard deviation of the S1 and ST estimates across replications; the
        // Poisson bootstrap of a single replication should give the same spread. Its 90 %
        // interval is 2 x 1.645 standard deviations; averaged over 12 replications the
        // bootstrap's standard deviation lies within a factor 0.7 to 1.4 of the
        // replications' (their own sampling error is about 10 %).
        let (d, n, reps) = (3usize, 1024u64, 60usize);
        let mut rng = SplitMix::new(2024);
        let mut uniform = || -PI + 2.0 * PI * crate::rng::unit(rng.next_u64());
        let mut estimates = Vec::new();
        let mut boot_sd = vec![0.0; 2 * d];
        for r in 0..reps {
            let mut acc = Jansen::new(d, 1, if r < 12 { 400 } else { 0 }, 5 + r as u64);
            for row in 0..n {
                let a: Vec<f64> = (0..d).map(|_| uniform()).collect();
                let b: Vec<f64> = (0..d).map(|_| uniform()).collect();
                let mut y = vec![ishigami(&a), ishigami(&b)];
                for i in 0..d {
                    let mut ab = a.clone();
                    ab[i] = b[i];
                    y.push(ishigami(&ab));
                }
                acc.push(row, &y);
            }
            let e = Jansen::estimate(&[acc], 0.90).pop().flatten().unwrap();
            if r < 12 {
                for i in 0..d {
                    boot_sd[i] += (e.first_ci[i].1 - e.first_ci[i].0) / (2.0 * 1.645) / 12.0;
                    boot_sd[d + i] += (e.total_ci[i].1 - e.total_ci[i].0) / (2.0 * 1.645) / 12.0;
                }
            }
            estimates.push([e.first.clone(), e.total.clone()].concat());
        }
        for k in 0..2 * d {
            let mean = estimates.iter().map(|e| e[k]).sum::<f64>() / reps as f64;
            let var =
                estimates.iter().map(|e| (e[k] - mean).powi(2)).sum::<f64>() / (reps - 1) as f64;
            let ratio = boot_sd[k] / var.sqrt();
            assert!(
                (0.7..1.4).contains(&ratio),
                "index {k}: bootstrap sd / replication sd = {ratio}"
            );
        }
    }

    #[test]
    fn resamples_shared_among_accumulators_give_the_single_accumulators_intervals() {
        // The runner gives each thread a range of resamples; fed the same rows, the
        // accumulators between them hold the same sums as one, so the intervals agree
        // to the last bit (each resample's sums are formed in the same order).
        let design = Saltelli::new(256, 3).unwrap();
        let values = evaluate(&design, ishigami);
        let mut one = Jansen::new(3, 1, 30, 9);
        let mut parts = [
            Jansen::with_resamples(3, 1, true, 0..7, 9),
            Jansen::with_resamples(3, 1, false, 7..30, 9),
        ];
        for (row, v) in values.chunks_exact(5).enumerate() {
            one.push(row as u64, v);
            for p in &mut parts {
                p.push(row as u64, v);
            }
        }
        let (a, b) = (Jansen::estimate(&[one], 0.9), Jansen::estimate(&parts, 0.9));
        let (a, b) = (a[0].as_ref().unwrap(), b[0].as_ref().unwrap());
        for i in 0..3 {
            for (x, y) in [(a.first_ci[i], b.first_ci[i]), (a.total_ci[i], b.total_ci[i])] {
                assert_eq!((x.0.to_bits(), x.1.to_bits()), (y.0.to_bits(), y.1.to_bits()));
            }
        }
        assert_eq!(parts[0].rows(0), (256, 0));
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
