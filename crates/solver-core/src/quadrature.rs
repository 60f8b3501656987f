//! Adaptive Gauss-Kronrod quadrature on the frequency axis, for the integrals of a
//! driver's day (docs/model.md sections 13-14):
//!
//! - [`integrate`]: the reference route's integrator, one interval at a time.
//! - [`adaptive`]: the sweep's, a round of panels at a time so that their nodes are
//!   solved together; [`integrate_batched`] is it with the 7-15 rule on a plain
//!   integrand.
//! - [`Oscillatory`]: the 7-15 rule's weights for `f(x) e^{j theta x}` on [-1, 1]
//!   (interpolatory, Filon's idea): the weight of node j is the integral of its
//!   Lagrange polynomial times `e^{j theta x}`, from the Legendre moments
//!   `2 i^k j_k(theta)` (`j_k` the spherical Bessel functions). A smooth `f` under a
//!   fast oscillation then needs the nodes its own shape needs, not those of the
//!   oscillation.

use num_complex::Complex64 as C64;

/// Nodes (0 to 1, the last the centre) and weights of the 15-point Kronrod rule and
/// the embedded 7-point Gauss rule (at the odd-indexed nodes) on [-1, 1].
pub(crate) const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
pub(crate) const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
pub(crate) const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The Kronrod estimate over `[a, b]` of each of the `N` components of `f`, and
/// `|Kronrod - Gauss|` as its error.
fn kronrod<const N: usize>(f: &impl Fn(f64) -> [f64; N], a: f64, b: f64) -> ([f64; N], [f64; N]) {
    let h = 0.5 * (b - a);
    let values = panel_nodes(a, b).map(f);
    let sums: [(f64, f64); N] = std::array::from_fn(|n| kronrod_gauss(|j| values[j][n]));
    (sums.map(|(k, _)| k * h), sums.map(|(k, g)| ((k - g) * h).abs()))
}

/// Intervals at most of [`integrate`]; far more than the resonances and the
/// interference of the two contacts need.
const MAX_INTERVALS: usize = 20_000;

/// The integrals of the `N` components of `f` from the first to the last of
/// `breaks` (ascending): adaptive 7-15 Gauss-Kronrod, starting from the intervals
/// between the break points, each cut into 16 equal pieces, splitting the interval
/// of largest relative error until every component's estimated error is below
/// `rel_tol` of its value, or [`MAX_INTERVALS`] are reached (a component whose
/// integral is rounding noise never meets a relative tolerance).
///
/// The intervals wait in a heap by their error relative to the totals as they were
/// when it was last scored; the top is scored again against the current totals
/// before it is split, and waits again if another now scores higher. So each split
/// costs `log` of the intervals, and the cap costs a fraction of a second, not the
/// quadratic time of scanning every interval at every split.
pub fn integrate<const N: usize>(
    f: impl Fn(f64) -> [f64; N],
    breaks: &[f64],
    rel_tol: f64,
) -> [f64; N] {
    use std::cmp::Ordering;
    use std::collections::BinaryHeap;
    /// An interval's score and its index in `parts`, ordered by the score.
    struct Waiting(f64, usize);
    impl PartialEq for Waiting {
        fn eq(&self, other: &Self) -> bool {
            self.cmp(other) == Ordering::Equal
        }
    }
    impl Eq for Waiting {}
    impl PartialOrd for Waiting {
        fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Waiting {
        fn cmp(&self, other: &Self) -> Ordering {
            self.0.total_cmp(&other.0).then(other.1.cmp(&self.1))
        }
    }
    // Every interval estimated, and whether it is still one of the partition.
    struct Interval<const N: usize> {
        a: f64,
        b: f64,
        value: [f64; N],
        error: [f64; N],
        current: bool,
    }
    let mut parts: Vec<Interval<N>> = Vec::new();
    let (mut total, mut error) = ([0.0; N], [0.0; N]);
    let add = |parts: &mut Vec<_>, a: f64, b: f64, total: &mut [f64; N], error: &mut [f64; N]| {
        let (value, e) = kronrod(&f, a, b);
        for n in 0..N {
            total[n] += value[n];
            error[n] += e[n];
        }
        parts.push(Interval { a, b, value, error: e, current: true });
    };
    for w in breaks.windows(2) {
        for k in 0..16 {
            let a = w[0] + (w[1] - w[0]) * f64::from(k) / 16.0;
            let b = w[0] + (w[1] - w[0]) * f64::from(k + 1) / 16.0;
            add(&mut parts, a, b, &mut total, &mut error);
        }
    }
    let score = |e: &[f64; N], total: &[f64; N]| {
        (0..N).map(|n| e[n] / total[n].abs().max(f64::MIN_POSITIVE)).fold(0.0, f64::max)
    };
    let mut heap: BinaryHeap<Waiting> =
        parts.iter().enumerate().map(|(k, p)| Waiting(score(&p.error, &total), k)).collect();
    let mut alive = parts.len();
    loop {
        let done = (0..N).all(|n| error[n] <= rel_tol * total[n].abs());
        if done || alive >= MAX_INTERVALS {
            break;
        }
        let Some(Waiting(_, k)) = heap.pop() else { break };
        let now = score(&parts[k].error, &total);
        if heap.peek().is_some_and(|next| next.0 > now) {
            heap.push(Waiting(now, k));
            continue;
        }
        let split = &mut parts[k];
        split.current = false;
        let (a, b) = (split.a, split.b);
        for n in 0..N {
            total[n] -= split.value[n];
            error[n] -= split.error[n];
        }
        let m = 0.5 * (a + b);
        for (x, y) in [(a, m), (m, b)] {
            add(&mut parts, x, y, &mut total, &mut error);
            heap.push(Waiting(score(&parts[parts.len() - 1].error, &total), parts.len() - 1));
        }
        alive += 1;
    }
    // The sum of the partition afresh, free of the running sums' rounding.
    std::array::from_fn(|n| parts.iter().filter(|p| p.current).map(|p| p.value[n]).sum())
}

/// Panels [`integrate_batched`] starts with between two break points.
pub const BREAK_PIECES: usize = 4;

/// Panels at most of [`adaptive`].
pub const MAX_PANELS: usize = 4096;

/// Nodes per panel of the 7-15 rule.
pub const NODES: usize = 15;

/// The nodes of the 7-15 rule on `[a, b]`, in the order the sums below read them:
/// `c - h x_j, c + h x_j` for j = 0..7 (`x_j` of [`XGK`], Gauss nodes at odd j), then
/// the centre `c`.
pub fn panel_nodes(a: f64, b: f64) -> [f64; NODES] {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    std::array::from_fn(|k| {
        if k == 14 {
            c
        } else if k % 2 == 0 {
            c - h * XGK[k / 2]
        } else {
            c + h * XGK[k / 2]
        }
    })
}

/// The Kronrod and Gauss sums (on [-1, 1]; times the half-width for the panel) of
/// the values `v` at [`panel_nodes`].
pub fn kronrod_gauss(v: impl Fn(usize) -> f64) -> (f64, f64) {
    let (mut kr, mut g) = (WGK[7] * v(14), WG[3] * v(14));
    for j in 0..7 {
        let pair = v(2 * j) + v(2 * j + 1);
        kr += WGK[j] * pair;
        if j % 2 == 1 {
            g += WG[j / 2] * pair;
        }
    }
    (kr, g)
}

/// The integrals of the `n` components of a function from the first to the last of
/// `breaks` (ascending): `eval(freqs, out)` writes the `n` components at each of
/// `freqs` into `out` (node after node). [`adaptive`] with the 7-15 rule.
pub fn integrate_batched(
    n: usize,
    mut eval: impl FnMut(&[f64], &mut [f64]),
    breaks: &[f64],
    rel_tol: f64,
) -> Vec<f64> {
    let (mut nodes, mut values) = (Vec::new(), Vec::new());
    let (total, _) = adaptive(n, breaks, rel_tol, |panels, out| {
        nodes.clear();
        nodes.extend(panels.iter().flat_map(|&(a, b)| panel_nodes(a, b)));
        values.clear();
        values.resize(nodes.len() * n, 0.0);
        eval(&nodes, &mut values);
        for (k, (&(a, b), out)) in panels.iter().zip(out.chunks_mut(2 * n)).enumerate() {
            let h = 0.5 * (b - a);
            for m in 0..n {
                let (kr, g) = kronrod_gauss(|j| values[(NODES * k + j) * n + m]);
                out[m] = kr * h;
                out[n + m] = ((kr - g) * h).abs();
            }
        }
    });
    total
}

/// Adaptive quadrature of `n` components from the first to the last of `breaks`
/// (ascending), starting from [`BREAK_PIECES`] panels between break points.
/// `estimate(panels, out)` writes, for each panel in turn, the `n` integrals over it
/// and then their `n` error estimates. Each round estimates the new panels in one
/// call, then, unless every component's estimated error is below `rel_tol` of its
/// total, splits every panel whose error (relative to the totals) is above the mean
/// share of the tolerance, and at least the worst. Returns the integrals, and
/// whether they met the tolerance before [`MAX_PANELS`] panels.
pub fn adaptive(
    n: usize,
    breaks: &[f64],
    rel_tol: f64,
    mut estimate: impl FnMut(&[(f64, f64)], &mut [f64]),
) -> (Vec<f64>, bool) {
    let mut pending: Vec<(f64, f64)> = breaks
        .windows(2)
        .flat_map(|w| {
            let piece = (w[1] - w[0]) / BREAK_PIECES as f64;
            (0..BREAK_PIECES).map(move |k| (w[0] + piece * k as f64, w[0] + piece * (k + 1) as f64))
        })
        .collect();
    // Every panel: its ends, then n values and n errors in `sums`.
    let mut panels: Vec<(f64, f64)> = Vec::new();
    let mut sums: Vec<f64> = Vec::new();
    loop {
        let at = sums.len();
        sums.resize(at + 2 * n * pending.len(), 0.0);
        estimate(&pending, &mut sums[at..]);
        panels.append(&mut pending);
        let mut total = vec![0.0; n];
        let mut error = vec![0.0; n];
        for s in sums.chunks(2 * n) {
            for m in 0..n {
                total[m] += s[m];
                error[m] += s[n + m];
            }
        }
        let converged = (0..n).all(|m| error[m] <= rel_tol * total[m].abs());
        if converged || panels.len() >= MAX_PANELS {
            return (total, converged);
        }
        // A panel's error as a fraction of the tolerance, its worst component.
        let allowed: Vec<f64> =
            total.iter().map(|t| 1.0 / (rel_tol * t.abs()).max(f64::MIN_POSITIVE)).collect();
        let score = |s: &[f64]| (0..n).map(|m| s[n + m] * allowed[m]).fold(0.0, f64::max);
        let share = 1.0 / panels.len() as f64;
        let worst = (0..panels.len())
            .max_by(|&i, &j| score(&sums[2 * n * i..]).total_cmp(&score(&sums[2 * n * j..])))
            .unwrap_or(0);
        let split: Vec<bool> = (0..panels.len())
            .map(|k| k == worst || score(&sums[2 * n * k..2 * n * (k + 1)]) > share)
            .collect();
        let mut kept = 0;
        for k in 0..panels.len() {
            let (a, b) = panels[k];
            if split[k] {
                let m = 0.5 * (a + b);
                pending.extend([(a, m), (m, b)]);
            } else {
                panels[kept] = (a, b);
                sums.copy_within(2 * n * k..2 * n * (k + 1), 2 * n * kept);
                kept += 1;
            }
        }
        panels.truncate(kept);
        sums.truncate(2 * n * kept);
    }
}

/// The 15 node positions on [-1, 1] in [`panel_nodes`] order.
const fn node_positions() -> [f64; NODES] {
    let mut x = [0.0; NODES];
    let mut k = 0;
    while k < 14 {
        x[k] = if k % 2 == 0 { -XGK[k / 2] } else { XGK[k / 2] };
        k += 1;
    }
    x
}

/// Where the 7 Gauss nodes are among the 15.
pub const GAUSS_AT: [usize; 7] = [2, 3, 6, 7, 10, 11, 14];

/// `P_0(x) .. P_{N-1}(x)` (Legendre), by `(k + 1) P_{k+1} = (2k + 1) x P_k - k P_{k-1}`.
const fn legendre<const N: usize>(x: f64) -> [f64; N] {
    let mut p = [0.0; N];
    p[0] = 1.0;
    if N > 1 {
        p[1] = x;
    }
    let mut k = 1;
    while k + 1 < N {
        p[k + 1] = ((2 * k + 1) as f64 * x * p[k] - k as f64 * p[k - 1]) / (k + 1) as f64;
        k += 1;
    }
    p
}

/// The inverse of `a` by Gauss-Jordan elimination with partial pivoting.
const fn invert<const N: usize>(mut a: [[f64; N]; N]) -> [[f64; N]; N] {
    let mut inv = [[0.0; N]; N];
    let mut i = 0;
    while i < N {
        inv[i][i] = 1.0;
        i += 1;
    }
    let mut col = 0;
    while col < N {
        let mut p = col;
        let mut r = col + 1;
        while r < N {
            if a[r][col].abs() > a[p][col].abs() {
                p = r;
            }
            r += 1;
        }
        let (t, u) = (a[p], inv[p]);
        (a[p], inv[p]) = (a[col], inv[col]);
        (a[col], inv[col]) = (t, u);
        let d = a[col][col];
        let mut j = 0;
        while j < N {
            a[col][j] /= d;
            inv[col][j] /= d;
            j += 1;
        }
        let mut r = 0;
        while r < N {
            if r != col {
                let f = a[r][col];
                let mut j = 0;
                while j < N {
                    a[r][j] -= f * a[col][j];
                    inv[r][j] -= f * inv[col][j];
                    j += 1;
                }
            }
            r += 1;
        }
        col += 1;
    }
    inv
}

/// `V[i][k] = P_k(x_i)` at the nodes `x`.
const fn vandermonde<const N: usize>(x: [f64; N]) -> [[f64; N]; N] {
    let mut v = [[0.0; N]; N];
    let mut i = 0;
    while i < N {
        v[i] = legendre::<N>(x[i]);
        i += 1;
    }
    v
}

const fn gauss_positions() -> [f64; 7] {
    let all = node_positions();
    let mut x = [0.0; 7];
    let mut k = 0;
    while k < 7 {
        x[k] = all[GAUSS_AT[k]];
        k += 1;
    }
    x
}

/// Node i's Lagrange polynomial is `sum_k LAGRANGE_K[k][i] P_k(x)` (the inverse of
/// the Legendre-Vandermonde matrix, transposed in use), for the 15 Kronrod nodes.
const LAGRANGE_K: [[f64; NODES]; NODES] = invert(vandermonde(node_positions()));

/// The same for the 7 Gauss nodes.
const LAGRANGE_G: [[f64; 7]; 7] = invert(vandermonde(gauss_positions()));

/// The spherical Bessel functions `j_0(t) .. j_14(t)`, t >= 0: the power series below
/// 0.5, Miller's downward recurrence up to 15, the upward recurrence (stable for
/// k < t) above.
pub fn spherical_bessel(t: f64) -> [f64; NODES] {
    let mut j = [0.0; NODES];
    if t < 0.5 {
        // j_k(t) = t^k / (2k + 1)!! sum_m (-t^2 / 2)^m / (m! (2k + 3)(2k + 5)...(2k + 2m + 1)).
        let mut lead = 1.0;
        for k in 0..NODES {
            if k > 0 {
                lead *= t / (2 * k + 1) as f64;
            }
            let (mut term, mut sum) = (1.0, 1.0);
            for m in 1..10 {
                term *= -t * t / (2.0 * m as f64 * (2 * k + 2 * m + 1) as f64);
                sum += term;
            }
            j[k] = lead * sum;
        }
    } else if t <= 15.0 {
        // Started 25 orders above the highest wanted (the minimal solution falls off
        // by ~1e-16 over them for t <= 15); scaled by j_0 or j_1, whichever is larger.
        const TOP: usize = NODES + 25;
        let mut f = [0.0; TOP + 2];
        // Small enough that the growth down to k = 0 (at most ~1e80, t = 0.5) stays
        // in range.
        f[TOP] = 1e-200;
        for k in (1..=TOP).rev() {
            f[k - 1] = (2 * k + 1) as f64 / t * f[k] - f[k + 1];
        }
        let (s, c) = t.sin_cos();
        let (j0, j1) = (s / t, s / (t * t) - c / t);
        let scale = if j0.abs() > j1.abs() { j0 / f[0] } else { j1 / f[1] };
        for k in 0..NODES {
            j[k] = f[k] * scale;
        }
    } else {
        let (s, c) = t.sin_cos();
        j[0] = s / t;
        j[1] = s / (t * t) - c / t;
        for k in 1..NODES - 1 {
            j[k + 1] = (2 * k + 1) as f64 / t * j[k] - j[k - 1];
        }
    }
    j
}

/// The weights of the 7-15 rule for `f(x) e^{j theta x}` on [-1, 1], at the nodes in
/// [`panel_nodes`] order: the Kronrod rule's 15 and the embedded Gauss rule's 7
/// (at [`GAUSS_AT`]). Each is the integral of the node's Lagrange polynomial times
/// the oscillation, exact for `f` a polynomial of degree 14 (6), and the plain
/// 7-15 weights at `theta = 0`.
#[derive(Clone, Copy, Debug)]
pub struct Oscillatory {
    /// The Kronrod weights.
    pub kronrod: [C64; NODES],
    /// The Gauss weights.
    pub gauss: [C64; 7],
}

impl Oscillatory {
    /// The weights for `e^{j theta x}` (theta of either sign).
    pub fn new(theta: f64) -> Self {
        let jk = spherical_bessel(theta.abs());
        // mu_k = 2 i^k j_k(theta): real for even k, imaginary for odd; j_k is odd in
        // theta for odd k.
        let sign = theta.signum();
        // mu_k, real for even k and imaginary for odd: the weights' real parts are the
        // even moments', their imaginary parts the odd ones', in real arithmetic.
        let mu: [f64; NODES] = std::array::from_fn(|k| match k % 4 {
            0 => 2.0 * jk[k],
            1 => 2.0 * sign * jk[k],
            2 => -2.0 * jk[k],
            _ => -2.0 * sign * jk[k],
        });
        let weight = |row: &dyn Fn(usize) -> f64, n: usize| {
            let (mut re, mut im) = (0.0, 0.0);
            for k in 0..n {
                if k % 2 == 0 {
                    re += row(k) * mu[k];
                } else {
                    im += row(k) * mu[k];
                }
            }
            C64::new(re, im)
        };
        let kronrod = std::array::from_fn(|i| weight(&|k| LAGRANGE_K[k][i], NODES));
        let gauss = std::array::from_fn(|i| weight(&|k| LAGRANGE_G[k][i], 7));
        Self { kronrod, gauss }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrate_meets_a_closed_form_and_stops_at_its_cap_on_rounding_noise() {
        // A Lorentzian of width 1e-3 over [0, 10] with a break at its peak:
        // atan(5e3) + atan(5e3) times the width, to the 1e-11 asked. Beside it a
        // component that is rounding noise (x + 0.1 - x - 0.1, of order 1e-17) never
        // meets a relative tolerance: the loop stops at MAX_INTERVALS, every
        // interval estimated once (15 nodes each), and the Lorentzian keeps its
        // accuracy.
        let g = 1e-3;
        let calls = std::cell::Cell::new(0usize);
        let f = |x: f64| {
            calls.set(calls.get() + 1);
            [1.0 / (1.0 + ((x - 5.0) / g).powi(2)), (x + 0.1) - x - 0.1]
        };
        let [v, _] = integrate(f, &[0.0, 5.0, 10.0], 1e-11);
        let exact = 2.0 * g * (5.0f64 / g).atan();
        assert!((v - exact).abs() <= 1e-11 * exact, "{v} vs {exact}");
        // The 32 starting intervals, then two for each split up to the cap.
        let intervals = 32 + 2 * (MAX_INTERVALS - 32);
        assert_eq!(calls.get(), intervals * NODES);
    }

    #[test]
    fn spherical_bessel_functions_meet_their_closed_forms_and_each_other() {
        // j0 = sin t / t, j1 = sin t / t^2 - cos t / t, j2 = (3 / t^2 - 1) sin t / t -
        // 3 cos t / t^2 at t from 0.6 to 300 (1e-12 of the largest of them); the three
        // algorithms agree where they meet (0.5 and 15), 1e-12 of j_0.
        for t in [0.6, 1.0, 2.5, 7.0, 14.0, 16.0, 40.0, 300.0] {
            let j = spherical_bessel(t);
            let (s, c) = (f64::sin(t), f64::cos(t));
            let closed =
                [s / t, s / (t * t) - c / t, (3.0 / (t * t) - 1.0) * s / t - 3.0 * c / (t * t)];
            let scale = closed.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for k in 0..3 {
                assert!(
                    (j[k] - closed[k]).abs() <= 1e-12 * scale,
                    "t {t} k {k}: {} vs {}",
                    j[k],
                    closed[k]
                );
            }
        }
        for (lo, hi) in [(0.5 - 1e-12, 0.5 + 1e-12), (15.0, 15.0 + 1e-12)] {
            let (a, b) = (spherical_bessel(lo), spherical_bessel(hi));
            for k in 0..NODES {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-12 * a[0].abs() + 1e-9 * a[k].abs(),
                    "k {k} at {lo}"
                );
            }
        }
    }

    #[test]
    fn the_oscillatory_rule_is_the_plain_rule_without_oscillation_and_exact_for_smooth_f() {
        // At theta = 0 the weights are the Kronrod and Gauss weights (1e-13). For
        // f = e^{a x}: the integral of e^{(a + j theta) x} over [-1, 1] is
        // 2 sinh(a + j theta) / (a + j theta); the Kronrod weights give it to 1e-12
        // relative from theta 0.1 to 2000 (the degree-14 interpolant of e^x is good
        // to ~1e-16), the Gauss weights to 1e-5.
        let zero = Oscillatory::new(0.0);
        let x = node_positions();
        for i in 0..NODES {
            let plain = if i == 14 { WGK[7] } else { WGK[i / 2] };
            assert!((zero.kronrod[i] - plain).norm() < 1e-13, "node {i}");
        }
        for (k, &i) in GAUSS_AT.iter().enumerate() {
            let plain = if i == 14 { WG[3] } else { WG[i / 4] };
            assert!((zero.gauss[k] - plain).norm() < 1e-13, "Gauss node {i}");
        }
        for theta in [0.1, -0.7, 3.0, 14.9, 15.1, -40.0, 300.0, 2000.0] {
            let w = Oscillatory::new(theta);
            let z = C64::new(1.0, theta);
            let exact = 2.0 * z.sinh() / z;
            let k: C64 = (0..NODES).map(|i| w.kronrod[i] * x[i].exp()).sum();
            let g: C64 = (0..7).map(|i| w.gauss[i] * x[GAUSS_AT[i]].exp()).sum();
            assert!(
                (k - exact).norm() <= 1e-12 * exact.norm().max(1e-3),
                "theta {theta}: {k} vs {exact}"
            );
            assert!(
                (g - exact).norm() <= 1e-5 * exact.norm().max(1e-3),
                "theta {theta}: Gauss {g}"
            );
        }
    }
}
