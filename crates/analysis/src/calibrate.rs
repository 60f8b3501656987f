//! A bounded nonlinear least-squares fit and the uncertainty of its estimate
//! (docs/model.md section 15.3), over variables `u` within a box.
//!
//! The fit is MPFIT's Levenberg-Marquardt method with box limits (Moré's MINPACK-1
//! `lmdif`, extended by Markwardt to bounded parameters; the `rmpfit` crate, a port
//! of CMPFIT checked against CMPFIT's own test problems), from each start in turn;
//! the estimate is the start's result of least `Phi = (1/2) sum r^2`. The
//! uncertainty is from the Jacobian at the estimate by central differences:
//! `s^2 = 2 Phi / (N - p)`, `C = s^2 (J^T J)^-1` over the parameters not at a bound,
//! their correlations, and the pairs and parameters the measurements do not
//! determine.

use std::cell::{Cell, RefCell};

use rmpfit::{MPConfig, MPFitter, MPPar, MPSuccess};

/// Residuals at `u`, or `None` where they cannot be computed (a roller that is no
/// roller).
pub type Residuals<'a> = dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync + 'a;

/// A fit from one start.
#[derive(Clone, Debug, PartialEq)]
pub struct Local {
    /// Where it started, in `u`.
    pub start: Vec<f64>,
    /// Where it ended (`start` when it failed at once).
    pub u: Vec<f64>,
    /// `Phi` at the start.
    pub phi_start: f64,
    /// `Phi` at the end.
    pub phi: f64,
    /// Evaluations of the residuals (the Jacobian's by differences included).
    pub evaluations: usize,
    /// Whether the method stopped on one of its convergence tests (not its budget).
    pub converged: bool,
    /// Why it stopped, in words.
    pub stopped: String,
}

/// `(1/2) sum r^2`.
pub fn phi(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// The residuals as MPFIT sees them, counting evaluations and keeping the best
/// point seen (MPFIT gives up on the first point it cannot evaluate: the fit then
/// ends at the best it had).
struct Fitter<'a> {
    residuals: &'a Residuals<'a>,
    n: usize,
    evaluations: Cell<usize>,
    best: RefCell<(f64, Vec<f64>)>,
}

impl MPFitter for Fitter<'_> {
    fn eval(&self, params: &[f64], deviates: &mut [f64]) -> rmpfit::MPResult<()> {
        self.evaluations.set(self.evaluations.get() + 1);
        match (self.residuals)(params) {
            Some(r) if r.len() == deviates.len() && r.iter().all(|x| x.is_finite()) => {
                deviates.copy_from_slice(&r);
                let value = phi(&r);
                let mut best = self.best.borrow_mut();
                if value < best.0 {
                    *best = (value, params.to_vec());
                }
                Ok(())
            }
            _ => Err(rmpfit::MPError::Eval),
        }
    }

    fn number_of_points(&self) -> usize {
        self.n
    }
}

/// The fit from `start` (clamped into `bounds`) of at most `max_evaluations`
/// evaluations; `None` when the residuals cannot be computed at the start (or are
/// not finite there).
pub fn fit_from(
    start: &[f64],
    bounds: &[(f64, f64)],
    max_evaluations: usize,
    residuals: &Residuals<'_>,
) -> Option<Local> {
    let start: Vec<f64> = start.iter().zip(bounds).map(|(&u, &(lo, hi))| u.clamp(lo, hi)).collect();
    let r0 = residuals(&start).filter(|r| r.iter().all(|x| x.is_finite()))?;
    let phi_start = phi(&r0);
    let fitter = Fitter {
        residuals,
        n: r0.len(),
        evaluations: Cell::new(1),
        best: RefCell::new((phi_start, start.clone())),
    };
    let pars: Vec<MPPar> = bounds
        .iter()
        .map(|&(lo, hi)| MPPar {
            limited_low: true,
            limited_up: true,
            limit_low: lo,
            limit_up: hi,
            // Forward differences of 1e-7 of the range: above the residuals' rounding
            // (1e-13 relative), below the curvature of a resonance.
            step: 1e-7 * (hi - lo),
            ..MPPar::default()
        })
        .collect();
    let config = MPConfig {
        max_fev: max_evaluations,
        max_iter: max_evaluations,
        ftol: 1e-12,
        xtol: 1e-12,
        ..MPConfig::default()
    };
    let mut u = start.clone();
    let status = fitter.mpfit(&mut u, Some(&pars), &config);
    let evaluations = fitter.evaluations.get();
    let (converged, stopped) = match status {
        Ok(s) => (
            !matches!(s.success, MPSuccess::MaxIter | MPSuccess::NotDone),
            format!("{}", s.success),
        ),
        Err(e) => (false, format!("{e}: ended at the best point evaluated")),
    };
    // The best point evaluated: where the method ended, or before a point it could
    // not evaluate.
    let (phi, u) = fitter.best.into_inner();
    Some(Local { start, u, phi_start, phi, evaluations, converged, stopped })
}

/// Within this fraction of its range of an end, a parameter is at a bound.
pub const AT_BOUND: f64 = 1e-6;

/// A pair of parameters correlated beyond this is not identifiable.
pub const RHO_LIMIT: f64 = 0.95;

/// An eigenvalue of `J^T J` below this fraction of the largest marks its
/// eigenvector's largest component as not identifiable.
pub const EIGEN_LIMIT: f64 = 1e-10;

/// The step of the central differences in `u`.
pub const STEP: f64 = 1e-5;

/// The uncertainty of an estimate (section 15.3).
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// Per parameter, whether it is at a bound (and has no interval).
    pub at_bound: Vec<bool>,
    /// Per parameter, its standard error in `u` (`None` at a bound, where `J^T J`
    /// has an eigenvalue not above 0, or with no more residuals than free
    /// parameters).
    pub sigma: Vec<Option<f64>>,
    /// The covariance `C` in `u`, p x p (zero rows and columns at a bound).
    pub covariance: Vec<Vec<f64>>,
    /// The correlations `rho_ij` (`None` where either has no sigma).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// The pairs `|rho_ij| > RHO_LIMIT`.
    pub correlated: Vec<(usize, usize)>,
    /// The parameters with the largest share of an eigenvector of `J^T J` whose
    /// eigenvalue is below `EIGEN_LIMIT` of the largest.
    pub weak: Vec<usize>,
    /// `s^2 = 2 Phi / (N - p)`.
    pub s2: f64,
    /// Evaluations of the residuals it took.
    pub evaluations: usize,
}

impl Uncertainty {
    /// What is known where the Jacobian cannot be evaluated: which parameters are at
    /// a bound, and no sigma.
    pub fn unknown(u: &[f64], bounds: &[(f64, f64)]) -> Self {
        let p = u.len();
        Self {
            at_bound: at_bound(u, bounds),
            sigma: vec![None; p],
            covariance: vec![vec![0.0; p]; p],
            correlation: vec![vec![None; p]; p],
            correlated: Vec::new(),
            weak: Vec::new(),
            s2: f64::NAN,
            evaluations: 0,
        }
    }

    /// Whether parameter `j` is identifiable: not at a bound, in no correlated pair
    /// and not weak.
    pub fn identifiable(&self, j: usize) -> Option<bool> {
        if self.at_bound[j] {
            return None;
        }
        Some(
            self.sigma[j].is_some()
                && !self.weak.contains(&j)
                && !self.correlated.iter().any(|&(a, b)| a == j || b == j),
        )
    }
}

/// The Jacobian of `residuals` at `u` by central differences of `step` in each
/// of the `free` variables (one-sided within a step of an end of `bounds`, so that
/// no roller outside the ranges is evaluated): rows the residuals, columns the free
/// variables. `None` when a step cannot be evaluated.
pub fn jacobian(
    u: &[f64],
    bounds: &[(f64, f64)],
    free: &[usize],
    step: f64,
    residuals: &Residuals<'_>,
) -> Option<Vec<Vec<f64>>> {
    let mut columns = Vec::with_capacity(free.len());
    for &j in free {
        let at = |d: f64| {
            let mut v = u.to_vec();
            v[j] += d;
            residuals(&v).filter(|r| r.iter().all(|x| x.is_finite()))
        };
        let (lo, hi) = bounds[j];
        let (a, b) = match (u[j] + step <= hi, u[j] - step >= lo) {
            (true, true) | (false, false) => (step, -step),
            (true, false) => (step, 0.0),
            (false, true) => (0.0, -step),
        };
        let (plus, minus) = (at(a)?, at(b)?);
        columns.push(plus.iter().zip(&minus).map(|(x, y)| (x - y) / (a - b)).collect::<Vec<f64>>());
    }
    let n = columns.first().map_or(0, Vec::len);
    Some((0..n).map(|i| columns.iter().map(|c| c[i]).collect()).collect())
}

/// The uncertainty at the estimate `u` (within `bounds`) whose residuals are `r`.
pub fn uncertainty(
    u: &[f64],
    bounds: &[(f64, f64)],
    r: &[f64],
    residuals: &Residuals<'_>,
) -> Option<Uncertainty> {
    let p_all = u.len();
    let at_bound = at_bound(u, bounds);
    let free: Vec<usize> = (0..p_all).filter(|&j| !at_bound[j]).collect();
    let p = free.len();
    let n = r.len();
    let s2 = if n > p { 2.0 * phi(r) / (n - p) as f64 } else { f64::NAN };
    let j = jacobian(u, bounds, &free, STEP, residuals)?;
    let mut jtj = vec![vec![0.0; p]; p];
    for row in &j {
        for a in 0..p {
            for b in 0..p {
                jtj[a][b] += row[a] * row[b];
            }
        }
    }
    let (values, vectors) = symmetric_eigen(&jtj);
    let largest = values.iter().copied().fold(0.0, f64::max);
    let mut weak = Vec::new();
    for (k, &lambda) in values.iter().enumerate() {
        // A J^T J of zeros (the residuals do not move at all) determines nothing.
        if lambda < EIGEN_LIMIT * largest || largest <= 0.0 {
            let owner = (0..p).max_by(|&a, &b| vectors[a][k].abs().total_cmp(&vectors[b][k].abs()));
            if let Some(o) = owner.filter(|o| !weak.contains(&free[*o])) {
                weak.push(free[o]);
            }
        }
    }
    // (J^T J)^-1 from its eigen-decomposition, unless an eigenvalue is not above 0:
    // a nearly singular J^T J gives large sigmas and correlations near +-1, which
    // name the parameters its near-null directions hold.
    let singular = values.iter().any(|&l| l.is_nan() || l <= 0.0) || p == 0;
    let mut covariance = vec![vec![0.0; p_all]; p_all];
    let mut sigma = vec![None; p_all];
    if !singular && s2.is_finite() {
        for a in 0..p {
            for b in 0..p {
                let inv: f64 = (0..p).map(|k| vectors[a][k] * vectors[b][k] / values[k]).sum();
                covariance[free[a]][free[b]] = s2 * inv;
            }
        }
        for &a in &free {
            sigma[a] = Some(covariance[a][a].sqrt());
        }
    }
    let mut correlation = vec![vec![None; p_all]; p_all];
    let mut correlated = Vec::new();
    for a in 0..p_all {
        for b in 0..p_all {
            if let (Some(sa), Some(sb)) = (sigma[a], sigma[b]) {
                let rho = covariance[a][b] / (sa * sb);
                correlation[a][b] = Some(rho);
                if a < b && rho.abs() > RHO_LIMIT {
                    correlated.push((a, b));
                }
            }
        }
    }
    Some(Uncertainty {
        at_bound,
        sigma,
        covariance,
        correlation,
        correlated,
        weak,
        s2,
        evaluations: 2 * p,
    })
}

/// The Cholesky factor `L` (lower, `L L^T = c`) of the covariance `c`: a row whose
/// pivot is not above `1e-14` of the largest diagonal (a parameter at a bound, or a
/// direction the covariance does not have) is zero, and so is its column.
pub fn cholesky(c: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = c.len();
    let largest = (0..n).map(|i| c[i][i]).fold(0.0, f64::max);
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let pivot = c[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if pivot <= 1e-14 * largest {
            continue;
        }
        l[j][j] = pivot.sqrt();
        for i in j + 1..n {
            let s = c[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = s / l[j][j];
        }
    }
    l
}

/// Per parameter, whether `u` is within [`AT_BOUND`] of an end of its range.
fn at_bound(u: &[f64], bounds: &[(f64, f64)]) -> Vec<bool> {
    u.iter()
        .zip(bounds)
        .map(|(&x, &(lo, hi))| {
            let t = (x - lo) / (hi - lo);
            t <= AT_BOUND || t >= 1.0 - AT_BOUND
        })
        .collect()
}

/// The eigenvalues and eigenvectors (columns) of the symmetric matrix `a`, by
/// cyclic Jacobi rotations (to 1e-15 of its norm).
pub fn symmetric_eigen(a: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut m: Vec<Vec<f64>> = a.to_vec();
    let mut v: Vec<Vec<f64>> =
        (0..n).map(|i| (0..n).map(|j| f64::from(i == j)).collect()).collect();
    let norm: f64 = m.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j] * m[i][j])
            .sum::<f64>()
            .sqrt();
        if off <= 1e-15 * norm || norm == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if m[p][q] == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                let t = sign / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (mkp, mkq) = (m[k][p], m[k][q]);
                    m[k][p] = c * mkp - s * mkq;
                    m[k][q] = s * mkp + c * mkq;
                }
                for k in 0..n {
                    let (mpk, mqk) = (m[p][k], m[q][k]);
                    m[p][k] = c * mpk - s * mqk;
                    m[q][k] = s * mpk + c * mqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| m[i][i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `y = a exp(-b x)` at 40 points, sampled without noise from a = 2, b = 0.7 and
    /// with a fixed perturbation, fitted in `u = (ln a, ln b)`.
    fn decay(noise: f64) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..40).map(|i| i as f64 * 0.1).collect();
        let y = x
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                2.0 * (-0.7 * x).exp() * (1.0 + noise * ((i * 7 % 11) as f64 - 5.0) / 5.0)
            })
            .collect();
        (x, y)
    }

    #[test]
    fn the_fit_recovers_a_decay_and_its_sigma_is_the_linearised_one() {
        // Log residuals ln y - ln(a exp(-b x)) = ln y - u0 + e^{u1} x: linear in u0,
        // so the fit on clean data reaches the truth to 1e-9; with a perturbation,
        // sigma equals the closed form of the linearised problem (J from the
        // analytic derivatives) to 1e-6 relative.
        for noise in [0.0, 0.02] {
            let (x, y) = decay(noise);
            let res = |u: &[f64]| -> Option<Vec<f64>> {
                Some(x.iter().zip(&y).map(|(&x, &y)| y.ln() - u[0] + u[1].exp() * x).collect())
            };
            let bounds = [(-3.0, 3.0), (-3.0, 3.0)];
            let local = fit_from(&[0.0, 0.0], &bounds, 500, &res).unwrap();
            assert!(local.converged, "{local:?}");
            if noise == 0.0 {
                assert!(
                    (local.u[0] - 2f64.ln()).abs() < 1e-9
                        && (local.u[1] - 0.7f64.ln()).abs() < 1e-9,
                    "{:?}",
                    local.u
                );
                continue;
            }
            let r = res(&local.u).unwrap();
            let unc = uncertainty(&local.u, &bounds, &r, &res).unwrap();
            let b = local.u[1].exp();
            let jac: Vec<[f64; 2]> = x.iter().map(|&x| [-1.0, b * x]).collect();
            let (mut s00, mut s01, mut s11) = (0.0, 0.0, 0.0);
            for j in &jac {
                s00 += j[0] * j[0];
                s01 += j[0] * j[1];
                s11 += j[1] * j[1];
            }
            let det = s00 * s11 - s01 * s01;
            let s2 = 2.0 * phi(&r) / (40 - 2) as f64;
            let want = [(s2 * s11 / det).sqrt(), (s2 * s00 / det).sqrt()];
            for k in 0..2 {
                let got = unc.sigma[k].unwrap();
                assert!((got / want[k] - 1.0).abs() < 1e-6, "sigma {k}: {got} against {}", want[k]);
            }
            let rho = unc.correlation[0][1].unwrap();
            let want_rho = -s01 / (s00 * s11).sqrt();
            assert!((rho - want_rho).abs() < 1e-6, "{rho} against {want_rho}");
        }
    }

    #[test]
    fn a_parameter_on_its_bound_has_no_interval_and_a_product_is_not_identifiable() {
        // y = a b x: only a b is determined; with b's range cut below the truth, b
        // ends on its bound.
        let x: Vec<f64> = (1..20).map(f64::from).collect();
        let res = |u: &[f64]| -> Option<Vec<f64>> {
            Some(x.iter().map(|&x| (6.0 * x).ln() - (u[0] + u[1] + x.ln())).collect())
        };
        // At a point of the ridge a b = 6, inside the box: J's two columns are equal.
        let ridge = [0.9, 6f64.ln() - 0.9];
        let unc =
            uncertainty(&ridge, &[(-5.0, 5.0), (-5.0, 5.0)], &res(&ridge).unwrap(), &res).unwrap();
        assert!(!unc.weak.is_empty(), "{unc:?}");
        assert_eq!((unc.identifiable(0), unc.identifiable(1)), (Some(false), Some(false)));
        // The decay with b's range cut below its truth (0.7): b ends on its bound,
        // with no interval, and a alone is determined.
        let (x, y) = decay(0.0);
        let res = |u: &[f64]| -> Option<Vec<f64>> {
            Some(x.iter().zip(&y).map(|(&x, &y)| y.ln() - u[0] + u[1].exp() * x).collect())
        };
        let cut = [(-3.0, 3.0), (0.1f64.ln(), 0.5f64.ln())];
        let local = fit_from(&[0.0, -1.0], &cut, 500, &res).unwrap();
        let unc = uncertainty(&local.u, &cut, &res(&local.u).unwrap(), &res).unwrap();
        assert!(unc.at_bound[1] && !unc.at_bound[0], "{local:?} {unc:?}");
        assert_eq!((unc.sigma[1], unc.identifiable(1)), (None, None));
        assert_eq!(unc.identifiable(0), Some(true));
        assert!(unc.sigma[0].unwrap() > 0.0);
    }

    #[test]
    fn the_cholesky_factor_rebuilds_its_covariance_and_skips_a_fixed_parameter() {
        // L L^T = C to 1e-15 of its norm, with the second parameter at a bound.
        let c = vec![vec![4.0, 0.0, 1.2], vec![0.0, 0.0, 0.0], vec![1.2, 0.0, 0.9]];
        let l = cholesky(&c);
        for i in 0..3 {
            for j in 0..3 {
                let v: f64 = (0..3).map(|k| l[i][k] * l[j][k]).sum();
                assert!((v - c[i][j]).abs() < 1e-15 * 4.0, "{i} {j}: {v}");
            }
            assert_eq!(l[1][i].to_bits(), 0f64.to_bits());
        }
    }

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        // A V = V diag(lambda), V orthogonal: 1e-12.
        let a = vec![vec![4.0, 1.0, 0.5], vec![1.0, 3.0, 0.2], vec![0.5, 0.2, 1e-9]];
        let (l, v) = symmetric_eigen(&a);
        for k in 0..3 {
            for i in 0..3 {
                let av: f64 = (0..3).map(|j| a[i][j] * v[j][k]).sum();
                assert!((av - l[k] * v[i][k]).abs() < 1e-12, "{k} {i}");
            }
            for m in 0..3 {
                let dot: f64 = (0..3).map(|i| v[i][k] * v[i][m]).sum();
                assert!((dot - f64::from(k == m)).abs() < 1e-12);
            }
        }
    }
}
