//! Eigenvalues of the 10x10 real state matrix on the stack, for the sweep: balancing,
//! reduction to upper Hessenberg form by stabilised elementary similarity
//! transformations, and the Francis double-shift QR iteration (EISPACK `balanc`,
//! `elmhes`, `hqr`; Press et al., Numerical Recipes, 2nd ed., section 11.5-11.6).
//!
//! Eigenvalues only: a mode's shape comes from the null vector of the 5x5
//! `A(lambda)` ([`crate::modes::modes_fast`]). faer's general eigensolver
//! ([`crate::modes::modes`]) is the reference this is tested against.

/// Matrix order.
const N: usize = 10;

/// The matrix with 1-based indices (row and column 0 unused), as in the
/// published algorithms, so that the translation can be checked line by line.
type Mat1 = [[f64; N + 1]; N + 1];

/// Too many QR iterations for one eigenvalue, or a matrix with an entry that is not
/// finite (whose balancing and iteration would not end).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoConvergence;

/// Sweeps of the balancing at most: it converges in a few (each sweep scales by
/// powers of 2 only where that cuts a row and column's norm by 5 % or more).
pub const MAX_BALANCE_SWEEPS: usize = 64;

/// The 10 eigenvalues `(re, im)` of `s`, complex ones in conjugate pairs, in no order.
/// Every loop is bounded: the balancing by [`MAX_BALANCE_SWEEPS`] (and, for finite
/// entries, its scaling by the exponent range), the QR iteration by 60 steps per
/// eigenvalue; a matrix with an entry that is not finite is refused.
pub fn eigenvalues(s: &[[f64; N]; N]) -> Result<[(f64, f64); N], NoConvergence> {
    if !s.iter().flatten().all(|x| x.is_finite()) {
        return Err(NoConvergence);
    }
    let mut a: Mat1 = [[0.0; N + 1]; N + 1];
    for i in 0..N {
        a[i + 1][1..].copy_from_slice(&s[i]);
    }
    balance(&mut a);
    hessenberg(&mut a);
    for i in 3..=N {
        for j in 1..i - 1 {
            a[i][j] = 0.0;
        }
    }
    hqr(&mut a)
}

/// Scales rows and columns by powers of 2 so that their norms are comparable
/// (`balanc`); the eigenvalues are unchanged, their accuracy improves. At most
/// [`MAX_BALANCE_SWEEPS`] sweeps (a matrix still not balanced then is left as it is:
/// balancing is for accuracy, the QR iteration and its backward-error checks do the
/// rest).
fn balance(a: &mut Mat1) {
    const RADIX: f64 = 2.0;
    let sqrdx = RADIX * RADIX;
    let mut done = false;
    let mut sweeps = 0;
    while !done && sweeps < MAX_BALANCE_SWEEPS {
        sweeps += 1;
        done = true;
        for i in 1..=N {
            let (mut r, mut c) = (0.0, 0.0);
            for j in (1..=N).filter(|&j| j != i) {
                c += a[j][i].abs();
                r += a[i][j].abs();
            }
            // Both norms finite and positive (the entries are finite): the scaling
            // loops below end within the exponent range.
            if c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite() {
                let mut g = r / RADIX;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= RADIX;
                    c *= sqrdx;
                }
                g = r * RADIX;
                while c > g {
                    f /= RADIX;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let g = 1.0 / f;
                    for j in 1..=N {
                        a[i][j] *= g;
                    }
                    for j in 1..=N {
                        a[j][i] *= f;
                    }
                }
            }
        }
    }
}

/// Reduces to upper Hessenberg form by Gaussian elimination with pivoting (`elmhes`).
fn hessenberg(a: &mut Mat1) {
    for m in 2..N {
        let mut x = 0.0f64;
        let mut i = m;
        for j in m..=N {
            if a[j][m - 1].abs() > x.abs() {
                x = a[j][m - 1];
                i = j;
            }
        }
        if i != m {
            for j in m - 1..=N {
                let t = a[i][j];
                a[i][j] = a[m][j];
                a[m][j] = t;
            }
            for row in a.iter_mut().skip(1) {
                row.swap(i, m);
            }
        }
        if x != 0.0 {
            for i in m + 1..=N {
                let mut y = a[i][m - 1];
                if y != 0.0 {
                    y /= x;
                    a[i][m - 1] = y;
                    for j in m..=N {
                        a[i][j] -= y * a[m][j];
                    }
                    for j in 1..=N {
                        a[j][m] += y * a[j][i];
                    }
                }
            }
        }
    }
}

/// Francis double-shift QR on an upper Hessenberg matrix (`hqr`). Negligibility
/// tests use `|x| <= eps s` in place of the original's `|x| + s == s`.
fn hqr(a: &mut Mat1) -> Result<[(f64, f64); N], NoConvergence> {
    let eps = f64::EPSILON;
    let mut wr = [0.0; N + 1];
    let mut wi = [0.0; N + 1];
    let mut anorm = 0.0;
    for i in 1..=N {
        for j in i.saturating_sub(1).max(1)..=N {
            anorm += a[i][j].abs();
        }
    }
    let mut nn = N;
    let mut t = 0.0;
    let (mut p, mut q, mut r): (f64, f64, f64);
    while nn >= 1 {
        let mut its = 0;
        loop {
            // Look for a single small subdiagonal element.
            let mut l = nn;
            while l >= 2 {
                let mut s = a[l - 1][l - 1].abs() + a[l][l].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[l][l - 1].abs() <= eps * s {
                    a[l][l - 1] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = a[nn][nn];
            if l == nn {
                // One root found.
                wr[nn] = x + t;
                wi[nn] = 0.0;
                nn -= 1;
                break;
            }
            let mut y = a[nn - 1][nn - 1];
            let mut w = a[nn][nn - 1] * a[nn - 1][nn];
            if l == nn - 1 {
                // Two roots found.
                p = 0.5 * (y - x);
                q = p * p + w;
                let mut z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    z = p + z.copysign(p);
                    wr[nn - 1] = x + z;
                    wr[nn] = x + z;
                    if z != 0.0 {
                        wr[nn] = x - w / z;
                    }
                    wi[nn - 1] = 0.0;
                    wi[nn] = 0.0;
                } else {
                    wr[nn - 1] = x + p;
                    wr[nn] = x + p;
                    wi[nn - 1] = -z;
                    wi[nn] = z;
                }
                nn -= 2;
                break;
            }
            if its == 60 {
                return Err(NoConvergence);
            }
            if its == 10 || its == 20 || its == 40 {
                // Exceptional shift.
                t += x;
                for i in 1..=nn {
                    a[i][i] -= x;
                }
                let s = a[nn][nn - 1].abs() + a[nn - 1][nn - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Form the shift and look for two consecutive small subdiagonal elements.
            let mut m = nn - 2;
            loop {
                let z = a[m][m];
                r = x - z;
                let s = y - z;
                p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
                q = a[m + 1][m + 1] - z - r - s;
                r = a[m + 2][m + 1];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                if u <= eps * v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=nn {
                a[i][i - 2] = 0.0;
                if i != m + 2 {
                    a[i][i - 3] = 0.0;
                }
            }
            // Double QR step on rows l..nn and columns m..nn.
            let mut k = m;
            while k < nn {
                if k != m {
                    p = a[k][k - 1];
                    q = a[k + 1][k - 1];
                    r = if k != nn - 1 { a[k + 2][k - 1] } else { 0.0 };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = (p * p + q * q + r * r).sqrt().copysign(p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            a[k][k - 1] = -a[k][k - 1];
                        }
                    } else {
                        a[k][k - 1] = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    let z = r / s;
                    q /= p;
                    r /= p;
                    // Row operation on rows k, k+1 (and k+2), columns k..=nn.
                    let (top, rest) = a[k..].split_at_mut(1);
                    let (mid, low) = rest.split_at_mut(1);
                    let (r0, r1) = (&mut top[0][k..=nn], &mut mid[0][k..=nn]);
                    if k != nn - 1 {
                        let r2 = &mut low[0][k..=nn];
                        for ((a0, a1), a2) in r0.iter_mut().zip(r1.iter_mut()).zip(r2.iter_mut()) {
                            let p = *a0 + q * *a1 + r * *a2;
                            *a2 -= p * z;
                            *a1 -= p * y;
                            *a0 -= p * x;
                        }
                    } else {
                        for (a0, a1) in r0.iter_mut().zip(r1.iter_mut()) {
                            let p = *a0 + q * *a1;
                            *a1 -= p * y;
                            *a0 -= p * x;
                        }
                    }
                    // Column operation on columns k, k+1 (and k+2), rows l..=min(nn, k+3).
                    let mmin = if nn < k + 3 { nn } else { k + 3 };
                    for row in &mut a[l..=mmin] {
                        let c = &mut row[k..=(k + 2).min(N)];
                        let mut p = x * c[0] + y * c[1];
                        if k != nn - 1 {
                            p += z * c[2];
                            c[2] -= p * r;
                        }
                        c[1] -= p * q;
                        c[0] -= p;
                    }
                }
                k += 1;
            }
            if l >= nn - 1 {
                break;
            }
        }
    }
    Ok(std::array::from_fn(|i| (wr[i + 1], wi[i + 1])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::testing::{Lcg, random_params};

    #[test]
    fn eigenvalues_agree_with_faer_on_random_rollers() {
        // An independent route: faer's general eigensolver on the same state matrix.
        // Each Francis QR eigenvalue matches its own faer eigenvalue (nearest, each used
        // once) within 1e-9 of the largest |lambda|; complex ones come in conjugate pairs.
        let mut rng = Lcg::new(61);
        for _ in 0..200 {
            let s = Model::new(random_params(&mut rng)).unwrap().state_matrix();
            let l = eigenvalues(&s).expect("converges");
            let eig = faer::Mat::from_fn(N, N, |i, j| s[i][j]).eigen().unwrap();
            let mut faer: Vec<(f64, f64)> =
                (0..N).map(|k| eig.S().column_vector()[k]).map(|z| (z.re, z.im)).collect();
            let scale = l.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max);
            for &(re, im) in &l {
                let (k, d) = faer
                    .iter()
                    .enumerate()
                    .map(|(k, z)| (k, (z.0 - re).hypot(z.1 - im)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                assert!(d <= 1e-9 * scale, "({re}, {im}) is {d:e} from faer's nearest");
                faer.swap_remove(k);
                assert!(l.iter().any(
                    |z| (z.0 - re).abs() <= 1e-12 * scale && (z.1 + im).abs() <= 1e-12 * scale
                ));
            }
        }
    }

    #[test]
    fn a_matrix_with_an_entry_that_is_not_finite_is_refused_and_extreme_ones_end() {
        // The balancing scaled a row with an infinite norm for ever (c = inf never
        // falls below g). Refused at once now; and matrices whose entries span the
        // whole exponent range end, converged or not, in bounded work (the loops'
        // bounds, not a clock, are what this checks: the call returns).
        let mut s = [[0.0; N]; N];
        for (i, row) in s.iter_mut().enumerate() {
            row[(i + 1) % N] = 1.0;
        }
        s[3][4] = f64::INFINITY;
        assert_eq!(eigenvalues(&s), Err(NoConvergence));
        s[3][4] = f64::NAN;
        assert_eq!(eigenvalues(&s), Err(NoConvergence));
        let mut rng = Lcg::new(5);
        for _ in 0..200 {
            let mut s = [[0.0; N]; N];
            for row in s.iter_mut() {
                for x in row.iter_mut() {
                    // Log-uniform magnitudes from 1e-300 to 1e300, either sign, some 0.
                    let e = rng.uniform(-300.0, 300.0);
                    let sign = if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
                    *x = if rng.next_f64() < 0.2 { 0.0 } else { sign * 10f64.powf(e) };
                }
            }
            // Its result is checked by the callers (backward errors, faer after it);
            // what this checks is that it returns.
            let _ = eigenvalues(&s);
        }
    }
}
