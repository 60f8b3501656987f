//! Modes (docs/model.md section 4): eigenvalues of the first-order state matrix.

use crate::model::{Dof, Model, NDOF};
use faer::Mat;
use num_complex::Complex64 as C64;

use crate::eigen::eigenvalues;
use crate::frf::Lu5;
use crate::metrics::Fallbacks;

/// One mode of the damped system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Natural frequency `|lambda| / (2 pi)`, Hz.
    pub natural_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|` (1 for a real eigenvalue).
    pub zeta: f64,
    /// True for a real (overdamped, non-oscillating) eigenvalue.
    pub overdamped: bool,
    /// The coordinate with the largest share of modal kinetic energy `m_i |v_i|^2`.
    pub dominant: Dof,
    /// That share, in (0, 1].
    pub dominant_share: f64,
}

impl Mode {
    /// Damped natural frequency `f_n sqrt(1 - zeta^2)`, Hz (0 when overdamped).
    pub fn damped_hz(&self) -> f64 {
        if self.overdamped { 0.0 } else { self.natural_hz * (1.0 - self.zeta * self.zeta).sqrt() }
    }
}

/// Why the modes could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("the eigenvalue solver did not converge on the 10x10 state matrix")]
pub struct ModeError;

/// The modes of `model`, ascending in natural frequency: one per underdamped
/// conjugate pair, one per real eigenvalue (flagged overdamped, never dropped).
///
/// The reference route: faer's general eigensolver on the 10x10 state matrix,
/// eigenvectors included. [`modes_fast`] is the sweep's route.
pub fn modes(model: &Model) -> Result<Vec<Mode>, ModeError> {
    let s = model.state_matrix();
    let n = 2 * NDOF;
    let eig = Mat::from_fn(n, n, |i, j| s[i][j]).eigen().map_err(|_| ModeError)?;
    let (u, lambda) = (eig.U(), eig.S().column_vector());
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        if let Some(mode) = mode_of(model, lambda[k], |i| u[(i, k)]) {
            out.push(mode);
        }
    }
    out.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
    Ok(out)
}

/// The modes of `model` as [`modes`] defines them, computed on the stack: the
/// eigenpairs by Rayleigh functional iteration from the undamped modes
/// ([`crate::qep`]), or where it cannot vouch for them (overdamped or nearly
/// coincident modes), the eigenvalues by Francis QR ([`crate::eigen`]) and each
/// shape as the null vector of `A(lambda) = K + lambda C + lambda^2 M` (one step of
/// inverse iteration with a 5x5 LU), each pair held to the Rayleigh iteration's
/// backward-error test ([`crate::qep::BACKWARD_TOL`]). Falls back to [`modes`] if
/// the QR iteration does not converge or a pair fails that test.
pub fn modes_fast(model: &Model) -> Result<Vec<Mode>, ModeError> {
    modes_fast_counted(model, &mut Fallbacks::default())
}

/// [`modes_fast`], counting in `fallbacks` the spectra handed to Francis QR and to
/// faer.
pub fn modes_fast_counted(
    model: &Model,
    fallbacks: &mut Fallbacks,
) -> Result<Vec<Mode>, ModeError> {
    if let Ok(pairs) = crate::qep::eigenpairs(model) {
        let mut out: Vec<Mode> =
            pairs.iter().filter_map(|(l, x)| mode_of(model, *l, |i| x[i])).collect();
        out.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
        return Ok(out);
    }
    fallbacks.qr_spectra += 1;
    let Ok(lambda) = eigenvalues(&model.state_matrix()) else {
        fallbacks.faer_spectra += 1;
        return modes(model);
    };
    let mut out = Vec::with_capacity(2 * NDOF);
    for (re, im) in lambda {
        let l = C64::new(re, im);
        if is_conjugate_duplicate(l) {
            continue;
        }
        // The pair passes the backward-error test of the Rayleigh iteration's, or the
        // whole spectrum is faer's.
        let Some(shape) = null_vector(model, l)
            .filter(|x| crate::qep::backward_error(model, l, x) <= crate::qep::BACKWARD_TOL)
        else {
            fallbacks.faer_spectra += 1;
            return modes(model);
        };
        out.extend(mode_of(model, l, |i| shape[i]));
    }
    out.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
    Ok(out)
}

/// Whether `l` is the lower member of a complex conjugate pair (the upper one is taken).
fn is_conjugate_duplicate(l: C64) -> bool {
    !is_real(l) && l.im < 0.0
}

/// Whether `l` counts as a real (overdamped) eigenvalue: its imaginary part is at
/// most [`NEAR_CRITICAL`] of its modulus.
///
/// The rule for modes near critical damping. Where two roots meet, every
/// eigensolver scatters them by about `sqrt(eps)` times the state matrix's norm over
/// the mode's `|lambda|` (1e-4 relative on a stiff roller), as a complex pair or two
/// real roots, depending on the route and the instruction set. A threshold far above
/// that scatter gives every route the same answer: a damping ratio above 0.99995 is
/// critical, reported as two real roots (two overdamped modes), whichever form the
/// solver returned them in.
fn is_real(l: C64) -> bool {
    l.im.abs() <= NEAR_CRITICAL * l.norm()
}

/// `|Im lambda| / |lambda|` at or below which an eigenvalue counts as real (damping
/// ratio above 0.99995): the Rayleigh iteration's own limit
/// ([`crate::qep::NEARLY_REAL`]), so the spectra it accepts hold no such roots.
pub const NEAR_CRITICAL: f64 = crate::qep::NEARLY_REAL;

/// A vector spanning the null space of `A(lambda)`, by inverse iteration: `A` is
/// singular to round-off at an eigenvalue, so `A^-1 b` is dominated by it.
fn null_vector(model: &Model, l: C64) -> Option<[C64; NDOF]> {
    let a = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let m = if i == j { model.mass[i] } else { 0.0 };
            model.stiffness[i][j] + l * model.damping[i][j] + l * l * m
        })
    });
    let x = Lu5::factor(a).solve([C64::new(1.0, 0.0); NDOF]);
    x.iter().all(|z| z.re.is_finite() && z.im.is_finite()).then_some(x)
}

/// The mode of eigenvalue `l` with displacement shape `shape(i)`; `None` for the
/// lower member of a conjugate pair.
fn mode_of(model: &Model, l: C64, shape: impl Fn(usize) -> C64) -> Option<Mode> {
    if is_conjugate_duplicate(l) {
        return None;
    }
    let mag = l.norm();
    let overdamped = is_real(l);
    let energy: [f64; NDOF] = std::array::from_fn(|i| model.mass[i] * shape(i).norm_sqr());
    let total: f64 = energy.iter().sum();
    let (imax, emax) = energy
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, e)| if e > best.1 { (i, e) } else { best });
    Some(Mode {
        natural_hz: mag / (2.0 * std::f64::consts::PI),
        zeta: if overdamped { 1.0 } else { -l.re / mag },
        overdamped,
        dominant: Dof::ALL[imax],
        dominant_share: emax / total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::testing::{DAMPERS, Lcg, assert_rel, random_params};

    #[test]
    fn undamped_modes_match_the_generalised_eigenproblem() {
        // With all dampings zero, w^2 are the eigenvalues of K v = w^2 M v, i.e. of the
        // symmetric M^-1/2 K M^-1/2, found by an independent route: Jacobi rotations
        // to round-off (crate::qep::undamped).
        let mut rng = Lcg::new(21);
        for _ in 0..10 {
            let mut p = random_params(&mut rng);
            for param in DAMPERS {
                p.set(param, 0.0);
            }
            let model = Model::new(p).unwrap();
            let (mut w2, _) = crate::qep::undamped(&model, 1e-28);
            w2.sort_by(f64::total_cmp);
            let m = modes(&model).unwrap();
            assert_eq!(m.len(), 5);
            for (mode, w2) in m.iter().zip(w2) {
                // Tolerance: 1e-9 relative (both solvers are backward stable).
                assert_rel(mode.natural_hz, w2.sqrt() / (2.0 * std::f64::consts::PI), 1e-9, "f_n");
                assert!(mode.zeta.abs() < 1e-9 && !mode.overdamped);
            }
        }
    }

    #[test]
    fn single_dof_seat_mode_has_the_closed_form_frequency_and_damping() {
        // A near-rigid cab on near-rigid mounts leaves the seat as a mass on k_s, c_s.
        let mut p = Params::REFERENCE;
        p.m_c = 1e9;
        p.i_c = 1e9;
        let model = Model::new(p).unwrap();
        let m = modes(&model).unwrap();
        let seat = m.iter().find(|m| m.dominant == Dof::Seat).unwrap();
        let wn = (p.k_s / p.m_s).sqrt();
        // Coupling to the 1e9 kg cab perturbs by ~m_s / m_c = 1e-7; tolerance 1e-6.
        assert_rel(seat.natural_hz, wn / (2.0 * std::f64::consts::PI), 1e-6, "seat f_n");
        assert_rel(seat.zeta, p.c_s / (2.0 * (p.k_s * p.m_s).sqrt()), 1e-6, "seat zeta");
        assert!(seat.dominant_share > 0.999);
    }

    #[test]
    fn overdamped_modes_are_reported() {
        // Reference: a single degree of freedom with zeta > 1 has two real roots,
        // -zeta wn +- wn sqrt(zeta^2 - 1) (closed form), and the seat at zeta ~ 25 stays
        // overdamped when coupled to the cab; the other four modes stay underdamped pairs,
        // so 2 + 4 = 6 modes for 10 eigenvalues. Counts: exact (integers, no tolerance).
        let mut p = Params::REFERENCE;
        p.c_s = 50.0 * (p.k_s * p.m_s).sqrt(); // zeta ~ 25 for the seat
        let m = modes(&Model::new(p).unwrap()).unwrap();
        let over: Vec<_> = m.iter().filter(|m| m.overdamped).collect();
        assert_eq!(over.len(), 2, "an overdamped seat gives two real eigenvalues: {m:?}");
        assert_eq!(m.len(), 6);
        assert!(m.windows(2).all(|w| w[0].natural_hz <= w[1].natural_hz));
    }

    #[test]
    fn modes_of_random_rollers_are_sorted_and_complete() {
        // Reference: the 10x10 state matrix has exactly 10 eigenvalues (a pair per
        // underdamped mode, one per overdamped); positive damping puts them all in the
        // left half-plane (zeta > 0). Counts exact; inequalities strict, no tolerance.
        let mut rng = Lcg::new(23);
        for _ in 0..30 {
            let m = modes(&Model::new(random_params(&mut rng)).unwrap()).unwrap();
            let eigenvalues: usize = m.iter().map(|m| if m.overdamped { 1 } else { 2 }).sum();
            assert_eq!(eigenvalues, 10);
            assert!(m.windows(2).all(|w| w[0].natural_hz <= w[1].natural_hz));
            assert!(m.iter().all(|m| m.zeta > 0.0 && m.dominant_share > 0.2));
        }
    }
}

#[cfg(test)]
mod fast_tests {
    use super::*;
    use crate::params::Params;
    use crate::testing::{DAMPERS, Lcg, assert_close, assert_rel, random_params};

    /// Compares the two routes mode by mode.
    #[track_caller]
    fn same_modes(model: &Model, tol: f64) {
        let (a, b) = (modes(model).unwrap(), modes_fast(model).unwrap());
        assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
        for (x, y) in a.iter().zip(&b) {
            assert_rel(y.natural_hz, x.natural_hz, tol, "f_n");
            assert_close(y.zeta, x.zeta, tol * x.zeta.abs().max(1e-3), "zeta");
            assert_eq!(x.overdamped, y.overdamped);
            assert_eq!(x.dominant, y.dominant, "{x:?} vs {y:?}");
            assert_close(y.dominant_share, x.dominant_share, 1e-7, "share");
        }
    }

    #[test]
    fn fast_modes_agree_with_faer_on_random_rollers() {
        // Both are backward stable; well-separated eigenvalues agree to ~1e-13.
        // Tolerance 1e-9 relative (f_n, zeta), 1e-7 absolute in the energy share.
        let mut rng = Lcg::new(51);
        for _ in 0..300 {
            same_modes(&Model::new(random_params(&mut rng)).unwrap(), 1e-9);
        }
        same_modes(&Model::new(Params::REFERENCE).unwrap(), 1e-9);
    }

    #[test]
    fn fast_modes_handle_overdamped_and_undamped_rollers() {
        let mut p = Params::REFERENCE;
        p.c_s = 50.0 * (p.k_s * p.m_s).sqrt();
        same_modes(&Model::new(p).unwrap(), 1e-9);
        let mut p = Params::REFERENCE;
        for param in DAMPERS {
            p.set(param, 0.0);
        }
        let m = modes_fast(&Model::new(p).unwrap()).unwrap();
        assert_eq!(m.len(), 5);
        assert!(m.iter().all(|m| m.zeta.abs() < 1e-9 && !m.overdamped));
    }

    #[test]
    fn modes_near_critical_damping_are_classified_alike_by_both_routes() {
        // The seat on an all but rigid roller (mounts, drum and tire 1e6 x stiffer), its
        // damper swept through critical, c_s = 2 sqrt(k_s m_s) (1 + e), e from -2e-5 to
        // 2e-5 in 4001 steps: the seat's two roots meet there, and the computed roots
        // scatter by about 1e-4 of |lambda| (sqrt(eps) times the stiff roller's norm
        // over the seat's |lambda|), as a complex pair or two real roots depending on
        // the route. Under the rule of `is_real` (damping ratio above 0.99995 is
        // critical) both routes report, at every step, the same overdamped flags: the
        // seat as two overdamped modes. (With the former threshold, 1e-12 of |lambda|,
        // the routes differ here: the test fails at its first step.)
        let mut base = Params::REFERENCE;
        for k in [crate::Param::KC1, crate::Param::KC2, crate::Param::KD, crate::Param::KT] {
            base.set(k, base.get(k) * 1e6);
        }
        let critical = 2.0 * (base.k_s * base.m_s).sqrt();
        let flags = |m: &[Mode]| m.iter().map(|x| x.overdamped).collect::<Vec<_>>();
        for k in -2000i32..=2000 {
            let mut p = base;
            p.c_s = critical * (1.0 + f64::from(k) * 1e-8);
            let model = Model::new(p).unwrap();
            let (r, f) = (modes(&model).unwrap(), modes_fast(&model).unwrap());
            assert_eq!(flags(&r), flags(&f), "e = {k}e-8");
            assert_eq!(r.iter().filter(|m| m.overdamped).count(), 2, "e = {k}e-8");
        }
    }
}
