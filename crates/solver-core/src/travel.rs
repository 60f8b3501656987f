//! Travel of the seat and the cab mounts (docs/model.md section 14): the static sag
//! under gravity, and the deflection `D_e = g_e . H` from which the strokes under
//! the road, the drum and a driver's day are formed.

use num_complex::Complex64 as C64;

use crate::model::{Mat5, Model, NDOF};

/// Gravity, m/s^2 (docs/model.md section 14).
pub const GRAVITY: f64 = 9.81;

/// An element with both ends on modelled bodies, whose travel a design limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isolator {
    /// The seat suspension (`s`).
    Seat,
    /// Cab mount 1 (`c1`).
    Mount1,
    /// Cab mount 2 (`c2`).
    Mount2,
}

impl Isolator {
    /// All three, in column order.
    pub const ALL: [Isolator; 3] = [Isolator::Seat, Isolator::Mount1, Isolator::Mount2];

    /// The tag of its columns: `s`, `c1`, `c2`.
    pub fn name(self) -> &'static str {
        match self {
            Isolator::Seat => "s",
            Isolator::Mount1 => "c1",
            Isolator::Mount2 => "c2",
        }
    }

    /// Its index in [`Isolator::ALL`] and in [`Model`]'s element table.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// `D = g . h`, the deflection (extension) of the element of row vector `g` for the
/// coordinates `h`.
pub fn deflection(g: &[f64; NDOF], h: &[C64; NDOF]) -> C64 {
    g.iter().zip(h).map(|(g, h)| *g * *h).sum()
}

/// The static sag of the seat and both cab mounts, m, positive in compression:
/// `sag_e = -g_e . q0` with `K q0 = -g [m_s, m_c, 0, m_b, 0]^T`, `K` the static
/// stiffness (`kappa_e(0) = k_e`).
pub fn static_sag(model: &Model) -> [f64; 3] {
    // The pitch coordinates carry no weight: both CGs are the rotation centres.
    let load: [f64; NDOF] = std::array::from_fn(|i| {
        let pitch = i == 2 || i == 4;
        if pitch { 0.0 } else { -GRAVITY * model.mass[i] }
    });
    let q0 = cholesky_solve(&model.stiffness, load);
    Isolator::ALL.map(|e| {
        let g = &model.elements[e.index()].g;
        -(0..NDOF).map(|i| g[i] * q0[i]).sum::<f64>()
    })
}

/// `x` with `K x = b` for a symmetric positive definite `K` (the static stiffness of
/// docs/model.md section 14, positive definite for positive parameters by section 9),
/// by Cholesky, `K = L L^T`, in real arithmetic. A `K` that is not positive definite
/// gives NaN, which the metrics' final check reports.
fn cholesky_solve(k: &Mat5, b: [f64; NDOF]) -> [f64; NDOF] {
    let mut l = [[0.0; NDOF]; NDOF];
    for j in 0..NDOF {
        let d = k[j][j] - (0..j).map(|p| l[j][p] * l[j][p]).sum::<f64>();
        l[j][j] = d.sqrt();
        for i in j + 1..NDOF {
            l[i][j] = (k[i][j] - (0..j).map(|p| l[i][p] * l[j][p]).sum::<f64>()) / l[j][j];
        }
    }
    let mut y = [0.0; NDOF];
    for i in 0..NDOF {
        y[i] = (b[i] - (0..i).map(|p| l[i][p] * y[p]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; NDOF];
    for i in (0..NDOF).rev() {
        x[i] = (y[i] - (i + 1..NDOF).map(|p| l[p][i] * x[p]).sum::<f64>()) / l[i][i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::testing::{Lcg, assert_rel, random_params};

    #[test]
    fn the_sag_is_the_hand_solved_statics_of_the_cab_and_the_seat() {
        // The seat hangs its weight on its spring: sag_s = m_s g / k_s. The cab and
        // the seat (its weight at l1 on the cab) stand on the two mounts (at +l2 and
        // -l3): F1 + F2 = (m_c + m_s) g and F1 l2 - F2 l3 = m_s g l1, so
        // F1 = g (m_c l3 + m_s (l1 + l3)) / (l2 + l3), F2 = g (m_c l2 + m_s (l2 - l1))
        // / (l2 + l3), each mount's sag F / k. Whatever the body below does, by the
        // equilibrium of the cab alone. On the reference and random rollers, 1e-12.
        let mut rng = Lcg::new(14);
        for k in 0..50 {
            let p = if k == 0 { Params::REFERENCE } else { random_params(&mut rng) };
            let sag = static_sag(&Model::new(p).unwrap());
            let g = GRAVITY;
            let span = p.l2 + p.l3;
            let f1 = g * (p.m_c * p.l3 + p.m_s * (p.l1 + p.l3)) / span;
            let f2 = g * (p.m_c * p.l2 + p.m_s * (p.l2 - p.l1)) / span;
            assert_rel(sag[0], p.m_s * g / p.k_s, 1e-12, "sag_s = m_s g / k_s");
            assert_rel(sag[1], f1 / p.k_c1, 1e-12, "sag_c1");
            assert_rel(sag[2], f2 / p.k_c2, 1e-12, "sag_c2");
        }
    }

    #[test]
    fn the_seat_stroke_is_the_sdof_relative_motion_over_its_attachment() {
        // The seat is a mass on a spring and dashpot over its point on the cab, which
        // moves as z_a = z_c + l1 phi_c. Its stroke per unit road, D = g_s . H, is
        // then the SDOF base-excitation closed form D = w^2 m_s z_a / (k_s - w^2 m_s +
        // j w c_s) (relative motion over the base) for any motion of the cab; with a
        // structural loss, k_s (1 + j eta_s). Random rollers, 0.2 to 40 Hz, 1e-10 of |D|.
        let mut rng = Lcg::new(15);
        for k in 0..30 {
            let mut p = random_params(&mut rng);
            if k % 2 == 1 {
                p.eta_s = rng.uniform(0.0, 0.4);
            }
            let model = Model::new(p).unwrap();
            for f in [0.2, 1.0, 1.7, 3.0, 8.0, 28.0, 40.0] {
                let w = crate::frf::omega(f);
                let h = crate::frf::transfer(&model, crate::Input::Road, w);
                let d = deflection(&model.elements[0].g, &h);
                let za = h[1] + p.l1 * h[2];
                let ks = C64::new(p.k_s, p.k_s * p.eta_s + w * p.c_s);
                let closed = w * w * p.m_s * za / (ks - w * w * p.m_s);
                assert!((d - closed).norm() <= 1e-10 * d.norm(), "f {f}: {d} vs {closed}");
            }
        }
    }
}
