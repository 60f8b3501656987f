//! Frequency response (docs/model.md section 3): `A(w) H = (k_e + j w c_e) g_e^T`.
//!
//! The reference route solves the 5x5 complex system with faer's partially
//! pivoted LU at each frequency; [`transfer_state_space`] is an independent
//! second route through the 10x10 first-order form, used by the tests.

use faer::Mat;
use faer::linalg::solvers::Solve;
use num_complex::Complex64 as C64;

use crate::model::{Input, Mat5, Model, NDOF};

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
    let [h] = transfers(model, [input], omega);
    h
}

/// H of each of `inputs` at `omega` rad/s: one faer LU of `A(w)`, one right-hand
/// side per input.
pub fn transfers<const N: usize>(
    model: &Model,
    inputs: [Input; N],
    omega: f64,
) -> [[C64; NDOF]; N] {
    let a = model.dynamic_stiffness(omega);
    let b = inputs.map(|input| model.input_at(input, omega).0);
    let lu = Mat::from_fn(NDOF, NDOF, |i, j| a[i][j]).partial_piv_lu();
    let x = lu.solve(Mat::from_fn(NDOF, N, |i, k| b[k][i]));
    std::array::from_fn(|k| std::array::from_fn(|i| x[(i, k)]))
}

/// H and dH/dw of `input` at `omega` rad/s: one LU, two right-hand sides
/// (`A H = b` and `A H' = b' - A' H`, with `A' = -2 w M + j C`, `b' = j c_e g_e`;
/// with element laws, `A' = -2 w M + sum_e kappa_e' g_e^T g_e`, `b' = kappa_e' g_e`).
///
/// The hot path of a sweep: factorises with [`Lu5`] on the stack, no allocation.
/// [`transfer`] (faer) is the reference it is tested against.
pub fn transfer_with_slope(model: &Model, input: Input, omega: f64) -> Transfer {
    if model.frequency_dependent {
        let lu = Lu5::factor(model.dynamic_stiffness(omega));
        let (b, db) = model.input_at(input, omega);
        let h = lu.solve(b);
        let da = model.dynamic_stiffness_slope(omega);
        let rhs = std::array::from_fn(|i| db[i] - (0..NDOF).map(|j| da[i][j] * h[j]).sum::<C64>());
        return Transfer { omega, h, dh: lu.solve(rhs) };
    }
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
/// With element laws, S holds the stiffness and damping the elements have at
/// `omega` ([`Model::state_matrix_at`]), which give the same `A(w)` there.
pub fn transfer_state_space(model: &Model, input: Input, omega: f64) -> [C64; NDOF] {
    let n = 2 * NDOF;
    let s = model.state_matrix_at(omega);
    let jw = C64::new(0.0, omega);
    let lhs = Mat::from_fn(n, n, |i, j| {
        let d = if i == j { jw } else { C64::new(0.0, 0.0) };
        d - C64::new(s[i][j], 0.0)
    });
    let (b, _) = model.input_at(input, omega);
    let rhs = Mat::from_fn(n, 1, |i, _| {
        if i < NDOF { C64::new(0.0, 0.0) } else { b[i - NDOF] / model.mass[i - NDOF] }
    });
    let x = lhs.partial_piv_lu().solve(rhs);
    std::array::from_fn(|i| x[(i, 0)])
}

impl Model {
    /// The first-order state matrix `[[0, I], [-M^-1 K, -M^-1 C]]` (docs/model.md section 4).
    pub fn state_matrix(&self) -> [[f64; 2 * NDOF]; 2 * NDOF] {
        self.state_matrix_of(&self.stiffness, &self.damping)
    }

    /// The state matrix with the stiffness `K_w = sum Re kappa_e(w) g g^T` and damping
    /// `C_w = sum Im kappa_e(w) / w g g^T` the elements have at `omega` > 0 rad/s
    /// (docs/model.md section 11); [`Model::state_matrix`] when every law is viscous.
    pub fn state_matrix_at(&self, omega: f64) -> [[f64; 2 * NDOF]; 2 * NDOF] {
        if !self.frequency_dependent {
            return self.state_matrix();
        }
        let (k, c) = self.matrices_at(omega);
        self.state_matrix_of(&k, &c)
    }

    /// The model with its elements frozen at `omega` > 0 rad/s: stiffness `K_w`,
    /// damping `C_w` ([`Model::matrices_at`]), no laws; for the eigenproblem of the
    /// system evaluated at one frequency (its element table and input vectors are
    /// this model's, and do not match those matrices).
    pub fn frozen_at(&self, omega: f64) -> Model {
        let mut m = self.clone();
        (m.stiffness, m.damping) = self.matrices_at(omega);
        m.frequency_dependent = false;
        m
    }

    /// `K_w` and `C_w` of [`Model::state_matrix_at`].
    pub fn matrices_at(&self, omega: f64) -> (Mat5, Mat5) {
        debug_assert!(omega > 0.0, "the damping C_w = Im kappa / w needs w > 0");
        let (k, b) = self.element_sum(omega);
        (k, b.map(|row| row.map(|x| x / omega)))
    }

    /// `[[0, I], [-M^-1 k, -M^-1 c]]`.
    fn state_matrix_of(&self, k: &Mat5, c: &Mat5) -> [[f64; 2 * NDOF]; 2 * NDOF] {
        let mut s = [[0.0; 2 * NDOF]; 2 * NDOF];
        for i in 0..NDOF {
            s[i][NDOF + i] = 1.0;
            for j in 0..NDOF {
                s[NDOF + i][j] = -k[i][j] / self.mass[i];
                s[NDOF + i][NDOF + j] = -c[i][j] / self.mass[i];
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
    use crate::testing::{Lcg, assert_close, assert_rel, random_params, with_random_laws};

    #[test]
    fn with_element_laws_the_direct_and_state_space_routes_and_the_slope_agree() {
        // Random rollers with random laws on every element (fractional orders down to
        // 0.3, stiffness ratios up to 3). H: faer's LU of A(w) = -w^2 M + sum kappa g g^T
        // against the 10x10 state-space form with the elements frozen at w, 1e-9 of |H|
        // (cond of A ~1e5 near resonances). dH/dw (the stack LU's A H' = b' - A' H)
        // against central differences of H, h = 1e-5 w: truncation (h^2 times the third
        // derivative) and round-off (eps cond(A) |H| / h, about 2e-6 |H| / w at cond 1e5)
        // below 1e-6 of the slope's scale, max(|dH/dw|, |H| / w): the slopes near a
        // resonance are far larger than |H| / w, and the test passes with margin there.
        let mut rng = Lcg::new(5);
        for _ in 0..60 {
            let p = random_params(&mut rng);
            let model = Model::new(with_random_laws(&mut rng, p)).unwrap();
            assert!(model.frequency_dependent);
            for input in [Input::Road, Input::Drum] {
                let w = omega(rng.around(3.0, 20.0));
                let (h1, h2) = (transfer(&model, input, w), transfer_state_space(&model, input, w));
                let scale = h1.iter().map(|z| z.norm()).fold(0.0, f64::max);
                let t = transfer_with_slope(&model, input, w);
                let hstep = 1e-5 * w;
                let up = transfer_with_slope(&model, input, w + hstep).h;
                let dn = transfer_with_slope(&model, input, w - hstep).h;
                let dscale = t.dh.iter().map(|z| z.norm()).fold(scale / w, f64::max);
                for i in 0..NDOF {
                    assert_close((h1[i] - h2[i]).norm(), 0.0, 1e-9 * scale, "H");
                    assert_close((t.h[i] - h1[i]).norm(), 0.0, 1e-9 * scale, "stack LU");
                    let fd = (up[i] - dn[i]) / (2.0 * hstep);
                    assert_close((t.dh[i] - fd).norm(), 0.0, 1e-6 * dscale, "dH/dw");
                }
            }
        }
    }

    #[test]
    fn a_mass_on_a_structural_spring_has_the_closed_form_transmissibility() {
        // The seat's equation is -w^2 m_s z_s + kappa_s (z_s - z_c - l1 phi_c) = 0 on any
        // roller, so the seat over its base (z_c + l1 phi_c) is kappa_s / (kappa_s - w^2
        // m_s). With c_s = 0 and kappa_s = k_s (1 + j eta), its modulus is the textbook
        // sqrt((1 + eta^2) / ((1 - r^2)^2 + eta^2)), r = w / w_n, w_n = sqrt(k_s / m_s),
        // largest at r = 1 exactly. Tolerance 1e-10 (round-off of the 5x5 solve).
        for eta in [0.05, 0.2, 0.6] {
            let mut p = Params::REFERENCE;
            (p.c_s, p.eta_s, p.eta_c1, p.r_c2) = (0.0, eta, 0.15, 1.3);
            let model = Model::new(p).unwrap();
            let wn = (p.k_s / p.m_s).sqrt();
            let t = |w: f64| {
                let h = transfer(&model, Input::Road, w);
                (h[0] / (h[1] + p.l1 * h[2])).norm()
            };
            for r in [0.1f64, 0.7, 1.0, 1.3, 4.0] {
                let closed = ((1.0 + eta * eta) / ((1.0 - r * r).powi(2) + eta * eta)).sqrt();
                assert_rel(t(r * wn), closed, 1e-10, "transmissibility");
            }
            assert!(t(wn) > t(wn * (1.0 + 1e-4)) && t(wn) > t(wn * (1.0 - 1e-4)));
        }
    }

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

    /// The rigid-body motion of docs/model.md section 9 per unit road input: the one in
    /// which every element's deflection `g_e . q - u_e` is zero, in the order
    /// (z_s, z_c, phi_c, z_b, phi_b).
    fn rigid_body_road_motion(p: &Params) -> [f64; NDOF] {
        let phi_b = -1.0 / (p.l5 + p.l7);
        let z_b = p.l7 / (p.l5 + p.l7);
        let phi_c = phi_b * (p.l6 - p.l4) / (p.l2 + p.l3);
        let z_c = z_b + p.l6 * phi_b - p.l2 * phi_c;
        let z_s = z_c + p.l1 * phi_c;
        [z_s, z_c, phi_c, z_b, phi_b]
    }

    #[test]
    fn quasi_static_road_input_moves_the_roller_rigidly() {
        // Independent reference: the closed-form rigid-body motion of docs/model.md
        // section 9 (every deflection zero). It holds for any geometry, not only for
        // vertical mounts: the five element rows g_e form an invertible 5x5 map G
        // whenever l2 + l3 != 0 and l5 + l7 != 0 (what validation demands), and
        // K h = b is G^T diag(k) (G h - e_tire) = 0, so G h = e_tire. The mount-spacing
        // condition l2 + l3 = l6 - l4 (vertical mounts) decides only whether the cab
        // pitches with the body, phi_c = phi_b; random rollers never satisfy it, so each
        // random roller is checked both as drawn and with l4 moved to make its mounts
        // vertical, and the test asserts that the vertical-mount branch ran for every one.
        //
        // Tolerance: 1e-10 absolute on real and imaginary parts (the values are O(0.1..1)).
        // There is no O(w) term: A(w) - w^2 M = G^T diag(k_e + j w c_e) G and
        // b = G^T diag(k_e + j w c_e) e_tire, so without the masses H = G^-1 e_tire at
        // every w; the masses shift it by O(w^2 m / k) ~ 1e-14 at w = 1e-6 rad/s. What is
        // left is round-off, ~1e-13 (cond(K) up to ~1e6).
        let mut rng = Lcg::new(9);
        let (mut drawn, mut vertical) = (0, 0);
        for _ in 0..20 {
            let p0 = random_params(&mut rng);
            let mut pv = p0;
            pv.l4 = pv.l6 - (pv.l2 + pv.l3);
            for p in [p0, pv] {
                let model = Model::new(p).unwrap();
                let h = transfer(&model, Input::Road, 1e-6);
                let expected = rigid_body_road_motion(&p);
                for i in 0..NDOF {
                    assert_close(h[i].re, expected[i], 1e-10, Dof::ALL[i].name());
                    assert_close(h[i].im, 0.0, 1e-10, "quasi-static phase");
                }
                if (p.l2 + p.l3 - (p.l6 - p.l4)).abs() < 1e-12 {
                    // Vertical mounts: the cab pitches with the body (same 1e-10), and
                    // validation agrees that the mounts are vertical.
                    assert!(model.warnings().is_empty(), "{:?}", model.warnings());
                    assert_close(h[2].re, h[4].re, 1e-10, "phi_c = phi_b");
                    vertical += 1;
                } else {
                    // Mounts not vertical: the cab pitches differently from the body
                    // (|phi_c - phi_b| = |phi_b| |1 - (l6 - l4) / (l2 + l3)|, checked above).
                    assert!(!model.warnings().is_empty());
                    drawn += 1;
                }
            }
        }
        // Both branches ran, the vertical one for every roller.
        assert_eq!((drawn, vertical), (20, 20));
        // The reference roller has vertical mounts too: phi_c = phi_b = -1 / (l5 + l7).
        let p = Params::REFERENCE;
        let h = transfer(&Model::new(p).unwrap(), Input::Road, 1e-6);
        for (i, expected) in rigid_body_road_motion(&p).into_iter().enumerate() {
            assert_close(h[i].re, expected, 1e-10, Dof::ALL[i].name());
            assert_close(h[i].im, 0.0, 1e-10, "quasi-static phase");
        }
        assert_close(h[2].re, -1.0 / (p.l5 + p.l7), 1e-10, "reference phi_c");
    }

    #[test]
    fn seat_transmissibility_falls_off_at_high_frequency() {
        let model = Model::new(Params::REFERENCE).unwrap();
        let t = |f: f64| transfer(&model, Input::Road, omega(f))[0].norm();
        // Reference: the high-frequency limit of docs/model.md section 9. Above every
        // mode (the highest is 4.5 Hz) each isolating stage between road and seat (tire
        // or drum isolator, cab mounts, seat) contributes at most |k + j w c| / (m w^2)
        // ~ 1 / w, and there are three, so |H_seat| falls asymptotically as w^-3; the
        // test asks for at least w^-2 (a factor 4 per octave from 20 Hz up, where the
        // asymptote is not yet reached). No tolerance: strict inequalities.
        let (t20, t40, t80) = (t(20.0), t(40.0), t(80.0));
        assert!(t20 < 1e-1 && t40 < t20 / 4.0 && t80 < t40 / 4.0, "{t20} {t40} {t80}");
    }

    /// The receptance matrix by route 1: column j is the response to a unit generalised
    /// force at j, `A(w) x = e_j`, solved by faer's LU (the solver of [`transfer`]).
    fn receptance_direct(model: &Model, w: f64) -> [[C64; NDOF]; NDOF] {
        let a = model.dynamic_stiffness(w);
        let inv = Mat::from_fn(NDOF, NDOF, |i, j| a[i][j])
            .partial_piv_lu()
            .solve(Mat::<C64>::identity(NDOF, NDOF));
        std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)]))
    }

    /// The receptance matrix by route 2, the first-order form of docs/model.md section 4:
    /// a unit force at j enters as `x' = S x + [0; M^-1 e_j]`, so the displacements are
    /// the first half of `(j w I - S)^-1 [0; e_j / m_j]`, solved by the test's own
    /// Gaussian elimination on the 10x10 system. `S` holds `M^-1 K` and `M^-1 C`, which
    /// are not symmetric, so nothing in this route is symmetric by construction.
    fn receptance_state_space(model: &Model, w: f64) -> [[C64; NDOF]; NDOF] {
        let s = model.state_matrix();
        let n = 2 * NDOF;
        let lhs: Vec<Vec<C64>> = (0..n)
            .map(|i| (0..n).map(|j| C64::new(-s[i][j], if i == j { w } else { 0.0 })).collect())
            .collect();
        let mut h = [[C64::new(0.0, 0.0); NDOF]; NDOF];
        for j in 0..NDOF {
            let mut rhs = vec![C64::new(0.0, 0.0); n];
            rhs[NDOF + j] = C64::new(1.0 / model.mass[j], 0.0);
            let x = crate::testing::solve_dense(lhs.clone(), rhs);
            for i in 0..NDOF {
                h[i][j] = x[i];
            }
        }
        h
    }

    /// The largest Maxwell-Betti defect `|H1_ij - H2_ji|` over pairs i != j, each
    /// relative to the pair's natural scale `sqrt(|H1_ii| |H1_jj|)`.
    fn reciprocity_defect(h1: &[[C64; NDOF]; NDOF], h2: &[[C64; NDOF]; NDOF]) -> f64 {
        let mut worst = 0.0f64;
        for i in 0..NDOF {
            for j in 0..NDOF {
                if i != j {
                    let scale = (h1[i][i].norm() * h1[j][j].norm()).sqrt();
                    worst = worst.max((h1[i][j] - h2[j][i]).norm() / scale);
                }
            }
        }
        worst
    }

    #[test]
    fn receptance_is_reciprocal_through_two_routes_on_an_asymmetric_roller() {
        // Maxwell-Betti reciprocity (docs/model.md section 9): the response of coordinate
        // i to a unit force at j equals the response of j to a unit force at i. Route 1
        // gives H1_ij (i due to a force at j) by faer's LU of A(w); route 2 gives H2_ji
        // (j due to a force at i) by the state-space form, solved by a hand-written
        // elimination (crate::testing::solve_dense). A roller with every lever arm
        // different (l2 != l3, l6 != -l4, l5 != l7, mounts not vertical) and unequal
        // mounts, so that no coupling term vanishes or mirrors another.
        //
        // Tolerance: 1e-10 relative to sqrt(|H_ii| |H_jj|): each route is backward stable,
        // so differs from the exact H by ~eps x cond(A) (cond up to ~1e5 near the modes,
        // i.e. ~1e-11); observed defects are ~1e-14. A 1 % asymmetry of one entry of K
        // (below) gives ~1e-2.
        let mut p = Params::REFERENCE;
        (p.l1, p.l2, p.l3, p.l4, p.l5, p.l6, p.l7) = (0.31, 0.62, 0.91, -1.13, 1.27, 0.48, 1.71);
        (p.k_c1, p.k_c2, p.c_c1, p.c_c2) = (1.1e5, 1.7e5, 2.2e3, 3.9e3);
        let model = Model::new(p).unwrap();
        assert!(!model.warnings().is_empty(), "mounts not vertical");
        let mut rng = Lcg::new(13);
        let mut freqs = vec![0.3, 1.8, 2.2, 2.8, 4.5, 9.0, 28.0];
        freqs.extend((0..20).map(|_| rng.around(3.0, 10.0)));
        for f in freqs {
            let w = omega(f);
            let (h1, h2) = (receptance_direct(&model, w), receptance_state_space(&model, w));
            let d = reciprocity_defect(&h1, &h2);
            assert_close(d, 0.0, 1e-10, "Maxwell-Betti reciprocity");
            // The diagonal by both routes (same 1e-10): the two routes solve one system.
            for i in 0..NDOF {
                let rel = (h1[i][i] - h2[i][i]).norm() / h1[i][i].norm();
                assert_close(rel, 0.0, 1e-10, "diagonal receptance");
            }
        }
        // The check can fail: make the stiffness matrix 1 % asymmetric in one coupling
        // (the paper's misprinted a23 / a32 are of this kind, docs/model.md section 8) and
        // reciprocity breaks by far more than the tolerance.
        let mut broken = model.clone();
        broken.stiffness[1][2] *= 1.01;
        let w = omega(2.2);
        let d =
            reciprocity_defect(&receptance_direct(&broken, w), &receptance_state_space(&broken, w));
        assert!(d > 1e-4, "an asymmetric K must break reciprocity: {d:e}");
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
