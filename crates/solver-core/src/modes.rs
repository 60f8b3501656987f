//! Modes (docs/model.md section 4): eigenvalues of the first-order state matrix.

use crate::model::{Dof, Mat5, Model, NDOF};
use faer::Mat;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

use crate::eigen::eigenvalues;
use crate::fallbacks::Fallbacks;
use crate::frf::Lu5;
pub use crate::qep::FIXED_POINT_TOL;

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
pub enum ModeError {
    /// The eigensolver failed.
    #[error("the eigenvalue solver did not converge on the 10x10 state matrix")]
    Eigen,
    /// The fixed point of a mode with element laws (docs/model.md section 11) was not
    /// reached.
    #[error(
        "the mode starting from the undamped {start_hz} Hz did not settle within {MAX_FIXED_POINT_STEPS} steps of docs/model.md section 11's fixed-point iteration (last change {change:e} relative)"
    )]
    FixedPoint {
        /// The undamped natural frequency it started from, Hz.
        start_hz: f64,
        /// The last step's relative change of `w_r`.
        change: f64,
    },
    /// The fixed point of a mode with element laws reached a frequency at which the
    /// elements have no damping matrix (`w_r` not finite and positive: a mode of no
    /// frequency, or a spectrum of no finite number).
    #[error(
        "the mode starting from the undamped {start_hz} Hz reached w = {omega} rad/s in docs/model.md section 11's fixed-point iteration, where the elements' damping C_w = Im kappa / w is not defined"
    )]
    NoFrequency {
        /// The undamped natural frequency it started from, Hz.
        start_hz: f64,
        /// The frequency reached, rad/s.
        omega: f64,
    },
}

/// Steps at most of the fixed-point iteration of docs/model.md section 11. Each
/// step contracts by `d|lambda|/dw`, about half the logarithmic slope of the
/// elements' stiffness in frequency: at most about 1/2 for every admissible law
/// (0.52 for a standard solid of r = 10), so 1e-12 takes some 40 steps at worst.
pub const MAX_FIXED_POINT_STEPS: usize = 200;

/// The modes of `model`, ascending in natural frequency: one per underdamped
/// conjugate pair, one per real eigenvalue (flagged overdamped, never dropped).
///
/// The reference route: faer's general eigensolver on the 10x10 state matrix,
/// eigenvectors included. [`modes_fast`] is the sweep's route.
pub fn modes(model: &Model) -> Result<Vec<Mode>, ModeError> {
    if model.frequency_dependent {
        return modes_of_laws(model, faer_eigenpairs);
    }
    let s = model.state_matrix();
    let n = 2 * NDOF;
    let eig = Mat::from_fn(n, n, |i, j| s[i][j]).eigen().map_err(|_| ModeError::Eigen)?;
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

/// The eigenvalues of `state` (10x10) in the upper half plane and on the real axis,
/// each with its displacement shape: faer's general eigensolver.
fn faer_eigenpairs(
    _: &Model,
    state: &[[f64; 2 * NDOF]; 2 * NDOF],
    _: f64,
) -> Result<Vec<(C64, [C64; NDOF])>, ModeError> {
    let n = 2 * NDOF;
    let eig = Mat::from_fn(n, n, |i, j| state[i][j]).eigen().map_err(|_| ModeError::Eigen)?;
    let (u, lambda) = (eig.U(), eig.S().column_vector());
    Ok((0..n)
        .filter(|&k| !is_conjugate_duplicate(lambda[k]))
        .map(|k| (lambda[k], std::array::from_fn(|i| u[(i, k)])))
        .collect())
}

/// [`qr_pairs`] of the state matrix at `omega`, with the elements there.
fn qr_eigenpairs(
    model: &Model,
    state: &[[f64; 2 * NDOF]; 2 * NDOF],
    omega: f64,
) -> Result<Vec<(C64, [C64; NDOF])>, ModeError> {
    let (k, c) = model.matrices_at(omega);
    qr_pairs(model, state, &k, &c)
}

/// [`qr_pairs`] of a model without element laws (or one frozen at a frequency): its
/// own state matrix, stiffness and damping.
fn qr_pairs_of(model: &Model) -> Result<Vec<(C64, [C64; NDOF])>, ModeError> {
    qr_pairs(model, &model.state_matrix(), &model.stiffness, &model.damping)
}

/// The eigenvalues of `state` (10x10, from `k` and `c`) in the upper half plane and on
/// the real axis by Francis QR ([`crate::eigen`]), each shape the null vector of
/// `k + lambda c + lambda^2 M` held to the Rayleigh iteration's backward-error test
/// ([`crate::qep::BACKWARD_TOL`]); an error where either fails.
fn qr_pairs(
    model: &Model,
    state: &[[f64; 2 * NDOF]; 2 * NDOF],
    k: &Mat5,
    c: &Mat5,
) -> Result<Vec<(C64, [C64; NDOF])>, ModeError> {
    let lambda = eigenvalues(state).map_err(|_| ModeError::Eigen)?;
    let mut out = Vec::with_capacity(2 * NDOF);
    for (re, im) in lambda {
        let l = C64::new(re, im);
        if is_conjugate_duplicate(l) {
            continue;
        }
        let shape = null_vector_of(&model.mass, k, c, l)
            .filter(|x| {
                crate::qep::backward_error_of(&model.mass, k, c, l, x) <= crate::qep::BACKWARD_TOL
            })
            .ok_or(ModeError::Eigen)?;
        out.push((l, shape));
    }
    Ok(out)
}

/// The modes of a model with element laws (docs/model.md section 11), one per
/// undamped mode `w_r` (of M and the static K): the fixed point of "evaluate every
/// element at `w_r`, take the eigenvalue of `lambda^2 M + lambda C_r + K_r` (upper
/// half plane, not nearly real) that continues the mode, set `w_r = |lambda|`", until
/// `w_r` changes by less than [`FIXED_POINT_TOL`]. `eig` gives the eigenpairs of the
/// state matrix at `w_r` ([`Model::state_matrix_at`]).
///
/// The eigenvalue that continues the mode is found by its shape: at the first step
/// the one-to-one MAC assignment of the eigenvectors to the undamped shapes
/// ([`assigned`]), later the eigenvector of largest MAC with the mode's last one; a
/// mode that settles on another's eigenvalue restarts from its next candidate (where
/// none is left, both are reported as found). Section 11 takes the one whose
/// `|lambda|` is closest to `w_r`: the same wherever that gives five distinct modes,
/// but where damping brings two modes' `|lambda|` together the modulus alone gives
/// two modes one eigenvalue and none to a third (15 of 200 rubber-mounted reference
/// rollers; docs/model.md, "How cabsweep reads section 11").
fn modes_of_laws(
    model: &Model,
    mut eig: impl FnMut(
        &Model,
        &[[f64; 2 * NDOF]; 2 * NDOF],
        f64,
    ) -> Result<Vec<(C64, [C64; NDOF])>, ModeError>,
) -> Result<Vec<Mode>, ModeError> {
    let (w2, shapes) = crate::qep::undamped(model, 1e-28);
    // Mode r from its undamped frequency, its first step's candidates other than
    // `excluded`: the eigenpair it settles on, the first step's eigenvalue, and that
    // eigenvector's MAC with the undamped shape.
    type Followed = ((C64, [C64; NDOF]), C64, f64);
    let mut follow = |r: usize, excluded: &[C64]| -> Result<Followed, ModeError> {
        let start = w2[r].sqrt();
        let mut w = start;
        let mut first = None;
        let mut last: Option<(C64, [C64; NDOF])> = None;
        let mut change = f64::INFINITY;
        for _ in 0..MAX_FIXED_POINT_STEPS {
            if !(w.is_finite() && w > 0.0) {
                return Err(ModeError::NoFrequency { start_hz: start / (2.0 * PI), omega: w });
            }
            let pairs = eig(model, &model.state_matrix_at(w), w)?;
            let (l, v) = *match last {
                None => {
                    let candidates: Vec<_> = pairs.iter().collect();
                    assigned(model, &shapes, &candidates, r, excluded)
                }
                Some((_, last)) => pairs
                    .iter()
                    .max_by(|a, b| cmac(model, &last, &a.1).total_cmp(&cmac(model, &last, &b.1))),
            }
            .ok_or(ModeError::Eigen)?;
            let next = l.norm();
            change = (next - w).abs() / next;
            first.get_or_insert((l, mac(model, &shapes[r], &v)));
            (w, last) = (next, Some((l, v)));
            if change < FIXED_POINT_TOL {
                let (l0, mac0) = first.unwrap_or((l, 1.0));
                return Ok(((l, v), l0, mac0));
            }
        }
        Err(ModeError::FixedPoint { start_hz: start / (2.0 * PI), change })
    };
    let mut excluded: [Vec<C64>; NDOF] = Default::default();
    let mut found = Vec::with_capacity(NDOF);
    for r in 0..NDOF {
        found.push(follow(r, &[])?);
    }
    // Two modes that settled on one eigenvalue: the one whose first step matched its
    // undamped shape less starts again from its next candidate, until none is shared
    // or it has no candidate left.
    'resolve: for _ in 0..NDOF * NDOF {
        for i in 0..NDOF {
            for j in 0..i {
                let (a, b) = (found[j].0.0, found[i].0.0);
                if (a - b).norm() <= crate::qep::ALIKE * a.norm() {
                    let r = if found[i].2 < found[j].2 { i } else { j };
                    excluded[r].push(found[r].1);
                    match follow(r, &excluded[r]) {
                        Ok(again) => found[r] = again,
                        Err(_) => break 'resolve,
                    }
                    continue 'resolve;
                }
            }
        }
        break;
    }
    let mut out: Vec<Mode> =
        found.iter().filter_map(|((l, v), _, _)| mode_of(model, *l, |i| v[i])).collect();
    out.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
    Ok(out)
}

/// For each lane of the sweep's fixed point, the eigenpair that [`modes_of_laws`]'s
/// rule takes at its first step: the whole spectrum of the system frozen at the
/// lane's undamped frequency (from a Jacobi stopped at 1e-3, within a fraction of a
/// per cent of the reference's start) by the Rayleigh iteration, held to the
/// whole-spectrum test, and the one-to-one MAC assignment to the undamped shapes
/// ([`assigned`]). Where the Rayleigh iteration cannot vouch for a frozen spectrum
/// (two modes of the frozen system close together), Francis QR gives it, each pair
/// held to the same backward-error test ([`qr_pairs_of`], as for a roller without laws),
/// and `by_qr` is set. Five small eigensolves instead of the literal iteration's
/// dozens of Francis QR runs. `None` where a spectrum cannot be had or a mode gets no
/// candidate.
fn assigned_starts(model: &Model, by_qr: &mut bool) -> Option<crate::qep::Pairs> {
    let (_, shapes) = crate::qep::undamped(model, 1e-28);
    let start_w = crate::qep::start_frequencies(model);
    let mut out = [(C64::new(0.0, 0.0), [C64::new(0.0, 0.0); NDOF]); NDOF];
    for (r, slot) in out.iter_mut().enumerate() {
        let frozen = model.frozen_at(start_w[r]);
        let spectrum: Vec<(C64, [C64; NDOF])> = match crate::qep::eigenpairs(&frozen) {
            Ok(pairs) => pairs.to_vec(),
            Err(_) => {
                *by_qr = true;
                qr_pairs_of(&frozen).ok()?
            }
        };
        let candidates: Vec<&(C64, [C64; NDOF])> = spectrum.iter().collect();
        *slot = *assigned(model, &shapes, &candidates, r, &[])?;
    }
    Some(out)
}

/// The candidate eigenpair that continues undamped mode `r` at the first step: the
/// one-to-one assignment of the candidates' shapes to the undamped `shapes` with the
/// largest sum of [`mac`] (every assignment tried), so that no two modes start from
/// one eigenvalue, mode `r` kept off the eigenvalues `barred` (those it started from
/// before and that led it onto another mode's: the other modes may still take them);
/// `None` if mode `r` gets none (fewer candidates than modes, or none left to it).
fn assigned<'a>(
    model: &Model,
    shapes: &[[f64; NDOF]; NDOF],
    candidates: &[&'a (C64, [C64; NDOF])],
    r: usize,
    barred: &[C64],
) -> Option<&'a (C64, [C64; NDOF])> {
    let is_barred = |l: C64| barred.iter().any(|&e| (l - e).norm() <= 1e-9 * e.norm());
    // A barred candidate is worth minus infinity to mode r: no assignment giving it to
    // r can be the best.
    let macs: Vec<[f64; NDOF]> = candidates
        .iter()
        .map(|c| {
            std::array::from_fn(|s| {
                if s == r && is_barred(c.0) {
                    f64::NEG_INFINITY
                } else {
                    mac(model, &shapes[s], &c.1)
                }
            })
        })
        .collect();
    // now[s] = the candidate given to shape s, all distinct; every injective choice
    // tried (at most 10 x 9 x 8 x 7 x 6) but those that cannot beat the best so far.
    // A shape goes without only where the shapes left outnumber the candidates left.
    // bound[s]: what shapes s.. can add at most, each its largest MAC (or 0, going
    // without). A branch is cut where even that leaves it below the best by more than
    // the round-off of a sum of five MACs (1e-12): none of its choices could have
    // replaced the best (a tie does not), so the search finds what the whole one finds.
    let mut bound = [0.0; NDOF + 1];
    for s in (0..NDOF).rev() {
        let most = macs.iter().map(|m| m[s]).fold(0.0, f64::max);
        bound[s] = bound[s + 1] + most;
    }
    fn search(
        (macs, bound): (&[[f64; NDOF]], &[f64; NDOF + 1]),
        s: usize,
        used: &mut Vec<bool>,
        now: &mut [Option<usize>; NDOF],
        total: f64,
        best: &mut (f64, [Option<usize>; NDOF]),
    ) {
        if total + bound[s] + 1e-12 < best.0 {
            return;
        }
        let free = used.iter().filter(|&&u| !u).count();
        if s == NDOF || free == 0 {
            if total > best.0 {
                *best = (total, *now);
            }
            return;
        }
        if NDOF - s > free {
            search((macs, bound), s + 1, used, now, total, best);
        }
        for k in 0..macs.len() {
            if !used[k] {
                used[k] = true;
                now[s] = Some(k);
                search((macs, bound), s + 1, used, now, total + macs[k][s], best);
                now[s] = None;
                used[k] = false;
            }
        }
    }
    let mut best = (f64::NEG_INFINITY, [None; NDOF]);
    let mut used = vec![false; macs.len()];
    search((&macs, &bound), 0, &mut used, &mut [None; NDOF], 0.0, &mut best);
    best.1[r].map(|k| candidates[k])
}

/// The modal assurance criterion of two complex shapes in the mass metric:
/// `|u^H M v|^2 / ((u^H M u) (v^H M v))`.
fn cmac(model: &Model, u: &[C64; NDOF], v: &[C64; NDOF]) -> f64 {
    let m = &model.mass;
    let uv: C64 = (0..NDOF).map(|i| m[i] * u[i].conj() * v[i]).sum();
    let uu: f64 = (0..NDOF).map(|i| m[i] * u[i].norm_sqr()).sum();
    let vv: f64 = (0..NDOF).map(|i| m[i] * v[i].norm_sqr()).sum();
    uv.norm_sqr() / (uu * vv)
}

/// The modal assurance criterion of the real shape `x` and the complex shape `v`, in
/// the mass metric: `|x^T M v|^2 / ((x^T M x) (v^H M v))`, 1 for parallel shapes.
fn mac(model: &Model, x: &[f64; NDOF], v: &[C64; NDOF]) -> f64 {
    let m = &model.mass;
    let xv: C64 = (0..NDOF).map(|i| m[i] * x[i] * v[i]).sum();
    let xx: f64 = (0..NDOF).map(|i| m[i] * x[i] * x[i]).sum();
    let vv: f64 = (0..NDOF).map(|i| m[i] * v[i].norm_sqr()).sum();
    xv.norm_sqr() / (xx * vv)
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
    if model.frequency_dependent {
        let found = crate::qep::eigenpairs_of_laws(model);
        if let Ok(f) = &found
            && f.plain
        {
            return Ok(sorted_modes(model, &f.pairs));
        }
        // The lanes cannot vouch alone (a heavily damped mode, or the order of the
        // undamped modes not kept): their result stands if each lane's first step took
        // the eigenvalue the section's iteration takes there (1e-6); otherwise they run
        // again, each started from that eigenpair, so that its first step is that one
        // by construction.
        let mut by_qr = false;
        let starts = assigned_starts(model, &mut by_qr);
        // A configuration whose spectra needed Francis QR counts once, wherever.
        fallbacks.qr_spectra += u64::from(by_qr);
        if let Some(starts) = starts {
            if let Ok(f) = &found
                && (0..NDOF).all(|r| (starts[r].0 - f.first[r]).norm() <= 1e-6 * starts[r].0.norm())
            {
                return Ok(sorted_modes(model, &f.pairs));
            }
            if let Ok(again) = crate::qep::eigenpairs_of_laws_from(model, &starts) {
                return Ok(sorted_modes(model, &again.pairs));
            }
        }
        fallbacks.qr_spectra += u64::from(!by_qr);
        return modes_of_laws(model, qr_eigenpairs).or_else(|_| {
            fallbacks.faer_spectra += 1;
            modes(model)
        });
    }
    if let Ok(pairs) = crate::qep::eigenpairs(model) {
        return Ok(sorted_modes(model, &pairs));
    }
    fallbacks.qr_spectra += 1;
    // Every pair passes the backward-error test of the Rayleigh iteration's, or the
    // whole spectrum is faer's.
    match qr_pairs_of(model) {
        Ok(pairs) => Ok(sorted_modes(model, &pairs)),
        Err(_) => {
            fallbacks.faer_spectra += 1;
            modes(model)
        }
    }
}

/// The modes of the eigenpairs `pairs`, ascending in natural frequency.
fn sorted_modes(model: &Model, pairs: &[(C64, [C64; NDOF])]) -> Vec<Mode> {
    let mut out: Vec<Mode> =
        pairs.iter().filter_map(|(l, x)| mode_of(model, *l, |i| x[i])).collect();
    out.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
    out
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

/// A vector spanning the null space of `A(lambda) = k + lambda c + lambda^2 M`, by
/// inverse iteration: `A` is singular to round-off at an eigenvalue, so `A^-1 b` is
/// dominated by it.
fn null_vector_of(mass: &[f64; NDOF], k: &Mat5, c: &Mat5, l: C64) -> Option<[C64; NDOF]> {
    let a = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let m = if i == j { mass[i] } else { 0.0 };
            k[i][j] + l * c[i][j] + l * l * m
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
    use crate::testing::{DAMPERS, Lcg, assert_close, assert_rel, random_params};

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

    /// The natural frequency (Hz) and damping ratio of docs/model.md section 11's
    /// fixed point for a single mass `m` on a spring of dynamic stiffness `kappa`:
    /// `|lambda|^2 = K_w / m` (the product of the roots of `m l^2 + C_w l + K_w`) and
    /// `zeta = C_w / (2 m |lambda|) = Im kappa / (2 Re kappa)`, so `w^2 = Re kappa(w) / m`,
    /// solved by bisection on [0.1, 10] times the static `sqrt(Re kappa(0) / m)`.
    fn sdof_fixed_point(m: f64, kappa: impl Fn(f64) -> C64) -> (f64, f64) {
        let f = |w: f64| w * w * m - kappa(w).re;
        let w0 = (kappa(0.0).re / m).sqrt();
        let (mut lo, mut hi) = (0.1 * w0, 10.0 * w0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 { hi = mid } else { lo = mid }
        }
        let w = 0.5 * (lo + hi);
        (w / (2.0 * PI), kappa(w).im / (2.0 * kappa(w).re))
    }

    #[test]
    fn single_masses_on_rubber_have_the_fixed_point_closed_forms() {
        // Both routes (faer and the sweep's). The seat on a structural spring (c_s = 0)
        // under a near-rigid cab: f_n = sqrt(k_s / m_s) / 2 pi and zeta = eta / 2 exactly
        // at the fixed point (coupling to the 1e9 kg cab: ~1e-7; tolerance 1e-6). The
        // cab's bounce on two equal Zener mounts (r 1.4, fz 3 Hz, a 0.5, eta 0.1, no
        // dashpot), mounts symmetric, seat at the CG and 1e-6 kg, body 1e9 kg: the mass
        // m_c on 2 kappa, against the scalar fixed point solved by bisection
        // (perturbation ~1e-9 from seat and body; tolerance 1e-6).
        for eta in [0.1, 0.3] {
            let mut p = Params::REFERENCE;
            (p.m_c, p.i_c, p.c_s, p.eta_s) = (1e9, 1e9, 0.0, eta);
            let model = Model::new(p).unwrap();
            for m in [modes(&model).unwrap(), modes_fast(&model).unwrap()] {
                let seat = m.iter().find(|m| m.dominant == Dof::Seat).unwrap();
                assert_rel(seat.natural_hz, (p.k_s / p.m_s).sqrt() / (2.0 * PI), 1e-6, "f_n");
                assert_rel(seat.zeta, eta / 2.0, 1e-6, "zeta = eta / 2");
            }
        }
        let mut p = Params::REFERENCE;
        (p.m_s, p.l1, p.m_b, p.i_b) = (1e-6, 0.0, 1e9, 1e9);
        (p.l3, p.l6, p.l4) = (p.l2, p.l2, -p.l2);
        (p.c_c1, p.c_c2, p.k_c2) = (0.0, 0.0, p.k_c1);
        (p.eta_c1, p.r_c1, p.fz_c1, p.a_c1) = (0.1, 1.4, 3.0, 0.5);
        (p.eta_c2, p.r_c2, p.fz_c2, p.a_c2) = (0.1, 1.4, 3.0, 0.5);
        let model = Model::new(p).unwrap();
        let law = model.elements[1].law;
        let (f_n, zeta) = sdof_fixed_point(p.m_c, |w| 2.0 * law.kappa(p.k_c1, 0.0, w).0);
        for m in [modes(&model).unwrap(), modes_fast(&model).unwrap()] {
            let cab = m.iter().find(|m| m.dominant == Dof::Cab).unwrap();
            assert_rel(cab.natural_hz, f_n, 1e-6, "cab f_n");
            assert_rel(cab.zeta, zeta, 1e-6, "cab zeta");
        }
    }

    #[test]
    fn on_rubber_mounts_every_mode_of_section_11s_printed_rule_is_one_of_ours() {
        // docs/model.md section 11 as printed: from each undamped w_r, take the
        // eigenvalue (Im > 0) whose |lambda| is closest to w_r, set w_r = |lambda|, until
        // it changes by less than 1e-12; written here from faer's eigenvalues alone. On
        // the reference roller with rubber mounts (eta 0-0.3, r 1-1.4, fz 3-20 Hz, a
        // 0.5-1, the mounts' dashpots 0-100 %) and a rubber drum isolator, it must give
        // the modes that following each mode by its shape gives, 1e-10 relative, except
        // where it gives two modes one eigenvalue (and drops a third): there ours are
        // distinct and the printed rule's are among them.
        let literal = |model: &Model| -> Vec<f64> {
            let (w2, _) = crate::qep::undamped(model, 1e-28);
            let mut out: Vec<f64> = w2
                .iter()
                .map(|w2| {
                    let mut w = w2.sqrt();
                    for _ in 0..500 {
                        let s = model.state_matrix_at(w);
                        let eig = Mat::from_fn(10, 10, |i, j| s[i][j]).eigenvalues().unwrap();
                        let next = eig
                            .iter()
                            .filter(|l| l.im > 0.0)
                            .map(|l| l.norm())
                            .min_by(|a, b| (a - w).abs().total_cmp(&(b - w).abs()))
                            .unwrap();
                        let done = (next - w).abs() < 1e-12 * next;
                        w = next;
                        if done {
                            break;
                        }
                    }
                    w / (2.0 * PI)
                })
                .collect();
            out.sort_by(f64::total_cmp);
            out
        };
        let mut rng = Lcg::new(29);
        let mut duplicates = 0;
        for _ in 0..200 {
            let mut p = Params::REFERENCE;
            let eta = rng.uniform(0.0, 0.3);
            let (r, fz, a, keep) = (
                rng.uniform(1.0, 1.4),
                rng.uniform(3.0, 20.0),
                rng.uniform(0.5, 1.0),
                rng.next_f64(),
            );
            (p.eta_c1, p.eta_c2, p.r_c1, p.r_c2, p.fz_c1, p.fz_c2) = (eta, eta, r, r, fz, fz);
            (p.a_c1, p.a_c2, p.c_c1, p.c_c2) = (a, a, p.c_c1 * keep, p.c_c2 * keep);
            (p.eta_d, p.r_d, p.c_d) = (rng.uniform(0.0, 0.2), rng.uniform(1.0, 1.4), p.c_d * keep);
            let model = Model::new(p).unwrap();
            let ours: Vec<f64> = modes(&model).unwrap().iter().map(|m| m.natural_hz).collect();
            let theirs = literal(&model);
            assert_eq!(ours.len(), theirs.len());
            // Ours are five distinct modes; each of the printed rule's is one of them.
            let apart = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0] * (1.0 + 1e-6));
            assert!(apart(&ours), "{ours:?}");
            for b in &theirs {
                let near = ours.iter().map(|a| (a - b).abs() / b).fold(f64::INFINITY, f64::min);
                assert_close(near, 0.0, 1e-10, "a mode of the printed rule");
            }
            duplicates += usize::from(!apart(&theirs));
        }
        // Measured: 15 of the 200 (the figure the docs quote); the bracket allows for
        // other instruction sets, not for a rule that stops giving duplicates.
        assert!((10..=20).contains(&duplicates), "{duplicates} of 200 with duplicates");
    }

    #[test]
    fn with_viscous_laws_the_fixed_point_is_the_eigenproblem() {
        // A model whose laws are viscous but that takes the element-law route: the
        // fixed point of section 11 with K_w = K, C_w = C is the eigenproblem of section
        // 4, on random rollers without overdamped modes, 1e-10 relative in f_n, 1e-10
        // absolute in zeta.
        let mut rng = Lcg::new(23);
        let mut compared = 0;
        for _ in 0..40 {
            let plain = Model::new(random_params(&mut rng)).unwrap();
            let mut forced = plain.clone();
            forced.frequency_dependent = true;
            let (a, b) = (modes(&plain).unwrap(), modes(&forced).unwrap());
            if a.len() != NDOF || a.iter().any(|m| m.overdamped) {
                continue;
            }
            compared += 1;
            for (x, y) in a.iter().zip(&b) {
                assert_rel(y.natural_hz, x.natural_hz, 1e-10, "f_n");
                assert_close(y.zeta, x.zeta, 1e-10, "zeta");
            }
        }
        assert!(compared >= 30, "only {compared} of 40 rollers compared");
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

    #[test]
    fn a_mode_restarted_off_a_shared_eigenvalue_takes_its_next_candidate() {
        // speed-day's stiff, lossy mounts (mount scale 1.2-1.5, structural loss
        // 0.2-0.3 beside the dashpots, seat stiffness 0.4-1.2 of the reference's): at
        // the first step two undamped modes take eigenvalues that settle on one, so the
        // one that matched its shape less restarts, kept off its first choice alone
        // (the other modes may still take it). Each of the five modes must be a fixed
        // point of section 11, checked by faer's eigenvalues of the state matrix at its
        // own frequency (an eigenvalue of modulus 2 pi f_n and damping ratio zeta,
        // 1e-9), no two alike (1e-6), and the sweep's modes equal (1e-9).
        for mount in [1.2, 1.345, 1.5] {
            for eta in [0.2, 0.268, 0.3] {
                for seat in [0.4, 0.653, 0.863, 1.2] {
                    let mut p = Params::REFERENCE;
                    (p.k_c1, p.k_c2, p.k_s) = (p.k_c1 * mount, p.k_c2 * mount, p.k_s * seat);
                    (p.eta_c1, p.eta_c2) = (eta, eta);
                    let model = Model::new(p).unwrap();
                    let what = format!("mount {mount}, eta {eta}, seat {seat}");
                    let reference = modes(&model).unwrap();
                    assert_eq!(reference.len(), NDOF, "{what}");
                    for m in &reference {
                        let w = 2.0 * PI * m.natural_hz;
                        let s = model.state_matrix_at(w);
                        let eig = Mat::from_fn(10, 10, |i, j| s[i][j]).eigenvalues().unwrap();
                        let on = eig.iter().any(|l| {
                            (l.norm() - w).abs() <= 1e-9 * w
                                && (-l.re / l.norm() - m.zeta).abs() <= 1e-9
                        });
                        assert!(
                            on,
                            "{what}: {} Hz, zeta {} is no fixed point",
                            m.natural_hz, m.zeta
                        );
                    }
                    for (i, a) in reference.iter().enumerate() {
                        for b in &reference[..i] {
                            let apart = (a.natural_hz - b.natural_hz).abs() / a.natural_hz
                                + (a.zeta - b.zeta).abs();
                            assert!(apart > 1e-6, "{what}: two modes at {} Hz", a.natural_hz);
                        }
                    }
                    for (r, f) in reference.iter().zip(modes_fast(&model).unwrap()) {
                        assert_rel(f.natural_hz, r.natural_hz, 1e-9, "f_n");
                        assert_close(f.zeta, r.zeta, 1e-9, "zeta");
                    }
                }
            }
        }
    }

    #[test]
    fn frozen_spectra_the_lanes_cannot_vouch_for_come_from_francis_qr() {
        // The design grid's rubber-mounted roller with 1.08x mounts and a 0.8x cab
        // (and its neighbours): the lanes cannot vouch alone, and the Rayleigh
        // iteration cannot vouch for some spectrum frozen at an undamped frequency (two
        // of its modes close together). Francis QR gives that spectrum, the lanes run
        // again from the assignment's eigenpairs, and the spectra needing QR are
        // counted once; the modes equal the reference route's (the section's rule with
        // faer) within 1e-9. (The literal rule with QR would give them too, in ten times
        // the time: the route shows in the benchmark, not here.)
        for (mount, cab) in [(1.08, 0.8), (1.04, 0.8), (1.08, 0.84), (0.88, 1.2)] {
            let mut p = Params::REFERENCE.with_rubber();
            (p.k_c1, p.k_c2, p.m_c, p.i_c) =
                (p.k_c1 * mount, p.k_c2 * mount, p.m_c * cab, p.i_c * cab);
            let model = Model::new(p).unwrap();
            let mut fallbacks = Fallbacks::default();
            let fast = modes_fast_counted(&model, &mut fallbacks).unwrap();
            assert_eq!((fallbacks.qr_spectra, fallbacks.faer_spectra), (1, 0), "{mount}, {cab}");
            for (f, r) in fast.iter().zip(modes(&model).unwrap()) {
                assert_rel(f.natural_hz, r.natural_hz, 1e-9, "f_n");
                assert_close(f.zeta, r.zeta, 1e-9, "zeta");
            }
        }
    }
}
