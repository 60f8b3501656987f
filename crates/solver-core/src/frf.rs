//! Frequency response (docs/model.md section 3): `A(w) H = (k_e + j w c_e) g_e^T`.
//!
//! The reference route solves the 5x5 complex system with faer's partially
//! pivoted LU at each frequency; [`transfer_state_space`] is an independent
//! second route through the 10x10 first-order form, used by the tests.

use faer::Mat;
use faer::linalg::solvers::Solve;
use num_complex::Complex64 as C64;

use crate::model::{Input, Model, NDOF};

/// Converts a frequency in Hz to rad/s.
pub fn omega(freq_hz: f64) -> f64 {
    2.0 * std::f64::consts::PI * freq_hz
}

/// The transfer function H(w) = Q / U of `input` at one frequency, and its
/// derivative dH/dw (w in rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transfer {
    /// Circular frequency, rad/s.
    pub omega: f64,
    /// H per coordinate (m/m, rad/m).
    pub h: [C64; NDOF],
    /// dH/dw per coordinate (s per rad times the unit of H).
    pub dh: [C64; NDOF],
}

impl Transfer {
    /// Acceleration amplitude per unit input amplitude, `w^2 |H_i|` (docs/model.md Eq. 6).
    pub fn acc(&self, i: usize) -> f64 {
        self.omega * self.omega * self.h[i].norm()
    }

    /// Derivative of [`Transfer::acc`] with respect to w:
    /// `2 w |H| + w^2 Re(conj(H) H') / |H|`.
    pub fn acc_slope(&self, i: usize) -> f64 {
        let (w, h, dh) = (self.omega, self.h[i], self.dh[i]);
        let mag = h.norm();
        if mag == 0.0 {
            return 0.0;
        }
        2.0 * w * mag + w * w * (h.conj() * dh).re / mag
    }
}

/// H of `input` at `omega` rad/s by the direct complex solve (faer LU).
pub fn transfer(model: &Model, input: Input, omega: f64) -> [C64; NDOF] {
    let a = model.dynamic_stiffness(omega);
    let b = model.input(input).at(omega);
    let lu = Mat::from_fn(NDOF, NDOF, |i, j| a[i][j]).partial_piv_lu();
    let x = lu.solve(Mat::from_fn(NDOF, 1, |i, _| b[i]));
    std::array::from_fn(|i| x[(i, 0)])
}

/// H and dH/dw of `input` at `omega` rad/s: one LU, two right-hand sides
/// (`A H = b` and `A H' = b' - A' H`, with `A' = -2 w M + j C`, `b' = j c_e g_e`).
///
/// The hot path of a sweep: factorises with [`Lu5`] on the stack, no allocation.
/// [`transfer`] (faer) is the reference it is tested against.
pub fn transfer_with_slope(model: &Model, input: Input, omega: f64) -> Transfer {
    let iv = model.input(input);
    let lu = Lu5::factor(model.dynamic_stiffness(omega));
    let h = lu.solve(iv.at(omega));
    let rhs = std::array::from_fn(|i| {
        let mut r = C64::new(0.0, iv.c[i]) + 2.0 * omega * model.mass[i] * h[i];
        for j in 0..NDOF {
            r -= C64::new(0.0, model.damping[i][j]) * h[j];
        }
        r
    });
    Transfer { omega, h, dh: lu.solve(rhs) }
}

/// LU factorisation with partial (row) pivoting of a 5x5 complex matrix, on the stack.
#[derive(Clone, Copy, Debug)]
pub struct Lu5 {
    /// L (unit diagonal, below) and U (on and above the diagonal), in place.
    lu: [[C64; NDOF]; NDOF],
    /// Reciprocals of U's diagonal.
    inv_diag: [C64; NDOF],
    /// Row `k` of the factorisation is row `perm[k]` of the matrix.
    perm: [usize; NDOF],
}

impl Lu5 {
    /// Factorises `a` (Gaussian elimination, the largest remaining pivot in each
    /// column). A singular matrix gives infinite or NaN solutions, never a panic.
    pub fn factor(mut a: [[C64; NDOF]; NDOF]) -> Self {
        let mut perm = [0, 1, 2, 3, 4];
        let mut inv_diag = [C64::new(0.0, 0.0); NDOF];
        for k in 0..NDOF {
            let p = (k..NDOF)
                .max_by(|&x, &y| a[x][k].norm_sqr().total_cmp(&a[y][k].norm_sqr()))
                .unwrap_or(k);
            a.swap(k, p);
            perm.swap(k, p);
            let inv = a[k][k].inv();
            inv_diag[k] = inv;
            for i in k + 1..NDOF {
                let l = a[i][k] * inv;
                a[i][k] = l;
                for j in k + 1..NDOF {
                    let u = a[k][j];
                    a[i][j] -= l * u;
                }
            }
        }
        Self { lu: a, inv_diag, perm }
    }

    /// Solves `A x = b`.
    pub fn solve(&self, b: [C64; NDOF]) -> [C64; NDOF] {
        let mut x: [C64; NDOF] = std::array::from_fn(|k| b[self.perm[k]]);
        for i in 1..NDOF {
            for j in 0..i {
                let l = self.lu[i][j];
                x[i] -= l * x[j];
            }
        }
        for i in (0..NDOF).rev() {
            for j in i + 1..NDOF {
                let u = self.lu[i][j];
                x[i] -= u * x[j];
            }
            x[i] *= self.inv_diag[i];
        }
        x
    }
}

/// H of `input` at `omega` rad/s by the state-space route:
/// `x = [q; q']`, `x' = S x + [0; M^-1 (k + j w c)] u`, `H = [I 0] (j w I - S)^-1 B`.
pub fn transfer_state_space(model: &Model, input: Input, omega: f64) -> [C64; NDOF] {
    let n = 2 * NDOF;
    let s = model.state_matrix();
    let jw = C64::new(0.0, omega);
    let lhs = Mat::from_fn(n, n, |i, j| {
        let d = if i == j { jw } else { C64::new(0.0, 0.0) };
        d - C64::new(s[i][j], 0.0)
    });
    let b = model.input(input).at(omega);
    let rhs = Mat::from_fn(n, 1, |i, _| {
        if i < NDOF { C64::new(0.0, 0.0) } else { b[i - NDOF] / model.mass[i - NDOF] }
    });
    let x = lhs.partial_piv_lu().solve(rhs);
    std::array::from_fn(|i| x[(i, 0)])
}

impl Model {
    /// The first-order state matrix `[[0, I], [-M^-1 K, -M^-1 C]]` (docs/model.md section 4).
    pub fn state_matrix(&self) -> [[f64; 2 * NDOF]; 2 * NDOF] {
        let mut s = [[0.0; 2 * NDOF]; 2 * NDOF];
        for i in 0..NDOF {
            s[i][NDOF + i] = 1.0;
            for j in 0..NDOF {
                s[NDOF + i][j] = -self.stiffness[i][j] / self.mass[i];
                s[NDOF + i][NDOF + j] = -self.damping[i][j] / self.mass[i];
            }
        }
        s
    }
}

/// One point of a frequency response curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrfPoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// H per coordinate.
    pub h: [C64; NDOF],
    /// Acceleration per unit input amplitude, `w^2 |H_i|`.
    pub acc: [f64; NDOF],
}

/// The response of `input` at each frequency of `freqs_hz`.
pub fn frf(model: &Model, input: Input, freqs_hz: &[f64]) -> Vec<FrfPoint> {
    freqs_hz
        .iter()
        .map(|&freq_hz| {
            let w = omega(freq_hz);
            let h = transfer(model, input, w);
            FrfPoint { freq_hz, h, acc: std::array::from_fn(|i| w * w * h[i].norm()) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Dof;
    use crate::params::Params;
    use crate::testing::{Lcg, assert_close, random_params};

    #[test]
    fn direct_and_state_space_routes_agree() {
        let mut rng = Lcg::new(3);
        for _ in 0..40 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            for input in [Input::Road, Input::Drum] {
                for _ in 0..10 {
                    let w = omega(rng.around(3.0, 20.0));
                    let h1 = transfer(&model, input, w);
                    let h2 = transfer_state_space(&model, input, w);
                    // Tolerance: 1e-9 relative to the largest component (docs/model.md section 9).
                    let scale = h1.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    for i in 0..NDOF {
                        assert_close((h1[i] - h2[i]).norm(), 0.0, 1e-9 * scale, "H routes");
                    }
                }
            }
        }
    }

    #[test]
    fn seat_over_its_base_is_the_textbook_transmissibility() {
        // The seat equation alone: z_s / (z_c + l1 phi_c) = (k + jwc) / (k - w^2 m + jwc),
        // exactly, whatever the rest of the roller does.
        let mut rng = Lcg::new(5);
        for _ in 0..40 {
            let p = random_params(&mut rng);
            let model = Model::new(p).unwrap();
            let w = omega(rng.around(3.0, 10.0));
            let h = transfer(&model, Input::Road, w);
            let base = h[1] + p.l1 * h[2];
            let textbook = C64::new(p.k_s, w * p.c_s) / C64::new(p.k_s - w * w * p.m_s, w * p.c_s);
            // Tolerance: 1e-10 relative (conditioning of one 5x5 solve).
            assert_close((h[0] / base - textbook).norm(), 0.0, 1e-10 * textbook.norm(), "T");
        }
    }

    #[test]
    fn quasi_static_road_input_moves_the_roller_rigidly() {
        let mut rng = Lcg::new(9);
        for _ in 0..20 {
            let p = random_params(&mut rng);
            let model = Model::new(p).unwrap();
            let h = transfer(&model, Input::Road, 1e-6);
            let phi_b = -1.0 / (p.l5 + p.l7);
            let z_b = p.l7 / (p.l5 + p.l7);
            let phi_c = phi_b * (p.l6 - p.l4) / (p.l2 + p.l3);
            let z_c = z_b + p.l6 * phi_b - p.l2 * phi_c;
            let z_s = z_c + p.l1 * phi_c;
            // docs/model.md section 9 holds when the mounts are vertical (l2 + l3 = l6 - l4);
            // otherwise the limit is the static solution K H = k_t g_t, checked below.
            let k = model.stiffness;
            let b = model.road.k;
            for (i, expected) in [z_s, z_c, phi_c, z_b, phi_b].into_iter().enumerate() {
                // K h = b at w -> 0 (w = 1e-6 rad/s, so O(w) terms are ~1e-6 relative).
                let r: f64 = (0..5).map(|j| k[i][j] * h[j].re).sum::<f64>() - b[i];
                let scale = b.iter().map(|x| x.abs()).fold(0.0, f64::max);
                assert_close(r, 0.0, 1e-6 * scale, "static equilibrium");
                if (p.l2 + p.l3 - (p.l6 - p.l4)).abs() < 1e-12 {
                    assert_close(h[i].re, expected, 1e-6, "rigid-body limit");
                }
            }
        }
        // The reference roller has vertical mounts: the rigid-body limit applies.
        let p = Params::REFERENCE;
        let h = transfer(&Model::new(p).unwrap(), Input::Road, 1e-6);
        let phi_b = -1.0 / (p.l5 + p.l7);
        let z_b = p.l7 / (p.l5 + p.l7);
        let phi_c = phi_b * (p.l6 - p.l4) / (p.l2 + p.l3);
        let z_c = z_b + p.l6 * phi_b - p.l2 * phi_c;
        let z_s = z_c + p.l1 * phi_c;
        for (i, expected) in [z_s, z_c, phi_c, z_b, phi_b].into_iter().enumerate() {
            // Tolerance: 1e-6 absolute, the O(w) imaginary part at w = 1e-6 rad/s.
            assert_close(h[i].re, expected, 1e-6, Dof::ALL[i].name());
            assert_close(h[i].im, 0.0, 1e-6, "quasi-static phase");
        }
    }

    #[test]
    fn seat_transmissibility_falls_off_at_high_frequency() {
        let model = Model::new(Params::REFERENCE).unwrap();
        let t = |f: f64| transfer(&model, Input::Road, omega(f))[0].norm();
        // Above every mode the seat is isolated, and increasingly so.
        let (t20, t40, t80) = (t(20.0), t(40.0), t(80.0));
        assert!(t20 < 1e-1 && t40 < t20 / 4.0 && t80 < t40 / 4.0, "{t20} {t40} {t80}");
    }

    #[test]
    fn reciprocity_of_the_dynamic_compliance() {
        // H_ij = (A^-1)_ij for unit forces: a force at i gives at j what a force at j gives at i.
        let mut rng = Lcg::new(13);
        let model = Model::new(random_params(&mut rng)).unwrap();
        let w = omega(2.3);
        let a = model.dynamic_stiffness(w);
        let lu = Mat::from_fn(5, 5, |i, j| a[i][j]).partial_piv_lu();
        let inv = lu.solve(Mat::<C64>::identity(5, 5));
        for i in 0..5 {
            for j in 0..5 {
                // Tolerance: 1e-12 relative to the entry.
                let d = (inv[(i, j)] - inv[(j, i)]).norm();
                assert_close(d, 0.0, 1e-12 * inv[(i, j)].norm().max(1e-300), "reciprocity");
            }
        }
    }

    #[test]
    fn stack_lu_agrees_with_faer() {
        // Tolerance: 1e-10 relative to the largest component: both are backward-stable
        // pivoted eliminations, so they differ by ~eps x cond(A), and A(w) near a
        // resonance has cond ~1e4..1e5.
        let mut rng = Lcg::new(19);
        for _ in 0..200 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            let w = omega(rng.around(3.0, 30.0));
            for input in [Input::Road, Input::Drum] {
                let fast = transfer_with_slope(&model, input, w).h;
                let reference = transfer(&model, input, w);
                let scale = reference.iter().map(|z| z.norm()).fold(0.0, f64::max);
                for i in 0..NDOF {
                    assert_close((fast[i] - reference[i]).norm(), 0.0, 1e-10 * scale, "Lu5");
                }
            }
        }
        // A general (non-symmetric) matrix that needs pivoting: row 0 has a zero pivot.
        let z = C64::new(0.0, 0.0);
        let mut a = [[z; 5]; 5];
        for i in 0..5 {
            for j in 0..5 {
                a[i][j] = C64::new((i * 7 + j * 3) as f64 % 5.0 - 2.0, (i + 2 * j) as f64 % 3.0);
            }
            a[i][i] += C64::new(6.0, 0.0);
        }
        a[0][0] = z;
        let x_true: [C64; 5] = std::array::from_fn(|i| C64::new(i as f64 + 1.0, -(i as f64)));
        let b: [C64; 5] = std::array::from_fn(|i| (0..5).map(|j| a[i][j] * x_true[j]).sum());
        let x = Lu5::factor(a).solve(b);
        for i in 0..5 {
            assert_close((x[i] - x_true[i]).norm(), 0.0, 1e-12, "pivoted solve");
        }
    }

    #[test]
    fn slope_matches_a_central_difference() {
        let mut rng = Lcg::new(17);
        for _ in 0..20 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            let w = omega(rng.around(3.0, 5.0));
            let t = transfer_with_slope(&model, Input::Road, w);
            let hstep = 1e-5 * w;
            let up = transfer_with_slope(&model, Input::Road, w + hstep);
            let dn = transfer_with_slope(&model, Input::Road, w - hstep);
            for i in 0..NDOF {
                let fd = (up.h[i] - dn.h[i]) / (2.0 * hstep);
                // Central difference error O(h^2) ~ 1e-10 relative; allow 1e-6.
                assert_close((t.dh[i] - fd).norm(), 0.0, 1e-6 * t.dh[i].norm().max(1e-12), "dH");
                let fda = (up.acc(i) - dn.acc(i)) / (2.0 * hstep);
                // Scale: acc / w, the slope's natural size; 1e-6 of it.
                let scale = t.acc(i) / w;
                assert_close(t.acc_slope(i), fda, 1e-6 * scale, "d acc / dw");
            }
        }
    }
}
