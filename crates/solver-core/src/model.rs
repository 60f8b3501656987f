//! The assembled model of docs/model.md sections 1 to 3 and 11: coordinates, the
//! element table with each element's law, and M, K, C built from it.

use num_complex::Complex64 as C64;

use crate::law::Law;
use crate::params::{ParamError, Params, Warning};

/// Number of generalised coordinates.
pub const NDOF: usize = 5;

/// A generalised coordinate of the model (docs/model.md section 1), in matrix order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dof {
    /// Driver's seat, vertical (m).
    Seat,
    /// Cab centre of gravity, vertical (m).
    Cab,
    /// Cab pitch (rad).
    CabPitch,
    /// Vehicle body (frame), vertical (m).
    Body,
    /// Body pitch (rad).
    BodyPitch,
}

impl Dof {
    /// All coordinates in matrix order.
    pub const ALL: [Dof; NDOF] = [Dof::Seat, Dof::Cab, Dof::CabPitch, Dof::Body, Dof::BodyPitch];

    /// The coordinate's name in docs/model.md (`seat`, `cab`, `cab_pitch`, `body`, `body_pitch`).
    pub const fn name(self) -> &'static str {
        match self {
            Dof::Seat => "seat",
            Dof::Cab => "cab",
            Dof::CabPitch => "cab_pitch",
            Dof::Body => "body",
            Dof::BodyPitch => "body_pitch",
        }
    }

    /// Its index in the matrices.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Whether this is a rotation (pitch) rather than a translation.
    pub const fn is_pitch(self) -> bool {
        matches!(self, Dof::CabPitch | Dof::BodyPitch)
    }

    /// Unit of the acceleration of this coordinate.
    pub const fn acc_unit(self) -> &'static str {
        if self.is_pitch() { "rad/s^2" } else { "m/s^2" }
    }
}

/// A prescribed base motion (docs/model.md section 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Input {
    /// Road profile q_t under the tire.
    Road,
    /// Vertical motion z_d of the drum axle.
    Drum,
}

impl Input {
    /// Lower-case name (`road`, `drum`).
    pub const fn name(self) -> &'static str {
        match self {
            Input::Road => "road",
            Input::Drum => "drum",
        }
    }
}

/// A massless spring-damper of the element table (docs/model.md section 2):
/// deflection `g . q - u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element {
    /// The element's name.
    pub name: &'static str,
    /// Stiffness, N/m.
    pub k: f64,
    /// Viscous damping, N s/m.
    pub c: f64,
    /// Geometric row vector over (z_s, z_c, phi_c, z_b, phi_b).
    pub g: [f64; NDOF],
    /// The base motion at its lower end, if it is not on a modelled body.
    pub input: Option<Input>,
    /// Its law (docs/model.md section 11): `kappa(w) = k (1 + j eta) + k (r - 1)
    /// s^a / (1 + s^a) + j w c`.
    pub law: Law,
}

impl Element {
    /// The dynamic stiffness `kappa(w)` at `omega` rad/s, and `d kappa / d w`.
    pub fn kappa(&self, omega: f64) -> (C64, C64) {
        self.law.kappa(self.k, self.c, omega)
    }
}

/// The element table of docs/model.md section 2 for parameters `p`, with the laws of
/// section 11 (the seat and the tire have structural loss only).
pub fn elements(p: &Params) -> [Element; 5] {
    [
        Element {
            name: "seat",
            k: p.k_s,
            c: p.c_s,
            g: [1.0, -1.0, -p.l1, 0.0, 0.0],
            input: None,
            law: Law::structural(p.eta_s),
        },
        Element {
            name: "cab mount 1",
            k: p.k_c1,
            c: p.c_c1,
            g: [0.0, 1.0, p.l2, -1.0, -p.l6],
            input: None,
            law: Law::new(p.eta_c1, p.r_c1, p.fz_c1, p.a_c1),
        },
        Element {
            name: "cab mount 2",
            k: p.k_c2,
            c: p.c_c2,
            g: [0.0, 1.0, -p.l3, -1.0, -p.l4],
            input: None,
            law: Law::new(p.eta_c2, p.r_c2, p.fz_c2, p.a_c2),
        },
        Element {
            name: "drum isolator",
            k: p.k_d,
            c: p.c_d,
            g: [0.0, 0.0, 0.0, 1.0, p.l7],
            input: Some(Input::Drum),
            law: Law::new(p.eta_d, p.r_d, p.fz_d, p.a_d),
        },
        Element {
            name: "tire",
            k: p.k_t,
            c: p.c_t,
            g: [0.0, 0.0, 0.0, 1.0, -p.l5],
            input: Some(Input::Road),
            law: Law::structural(p.eta_t),
        },
    ]
}

/// A real symmetric 5x5 matrix.
pub type Mat5 = [[f64; NDOF]; NDOF];

/// The right-hand side of an input: `(k + j w c) U` with `k = k_e g_e`, `c = c_e g_e`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputVector {
    /// Stiffness part, `k_e g_e^T`.
    pub k: [f64; NDOF],
    /// Damping part, `c_e g_e^T`.
    pub c: [f64; NDOF],
}

impl InputVector {
    /// The complex right-hand side at circular frequency `omega` (rad/s), per unit input.
    pub fn at(&self, omega: f64) -> [C64; NDOF] {
        std::array::from_fn(|i| C64::new(self.k[i], omega * self.c[i]))
    }
}

/// A validated, assembled roller: `M q'' + C q' + K q = sum_e (c_e u_e' + k_e u_e) g_e^T`.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    params: Params,
    warnings: Vec<Warning>,
    /// Diagonal of M: m_s, m_c, I_c, m_b, I_b.
    pub mass: [f64; NDOF],
    /// Stiffness matrix, `sum_e k_e g_e^T g_e`.
    pub stiffness: Mat5,
    /// Damping matrix, `sum_e c_e g_e^T g_e`.
    pub damping: Mat5,
    /// Road input vector (tire element).
    pub road: InputVector,
    /// Drum input vector (drum isolator element).
    pub drum: InputVector,
    /// The element table the matrices were assembled from.
    pub elements: [Element; 5],
    /// Whether any element's law is other than a spring and a dashpot
    /// (docs/model.md section 11). Without, `A(w) = K - w^2 M + j w C` as assembled.
    pub frequency_dependent: bool,
    /// The instruction set its batched kernels are compiled for: the widest this CPU
    /// has, unless the caller chose another ([`Model::on`]). Never a number's
    /// choice: the fused ones give the same bits.
    isa: crate::isa::Isa,
}

impl Model {
    /// Validates `params` and assembles M, K, C and the input vectors from the element table.
    pub fn new(params: Params) -> Result<Self, ParamError> {
        let warnings = params.validate()?;
        let mut stiffness = [[0.0; NDOF]; NDOF];
        let mut damping = [[0.0; NDOF]; NDOF];
        let zero = InputVector { k: [0.0; NDOF], c: [0.0; NDOF] };
        let (mut road, mut drum) = (zero, zero);
        let table = elements(&params);
        for e in table {
            // Upper triangle, mirrored: symmetric to the last bit by construction.
            for i in 0..NDOF {
                for j in i..NDOF {
                    stiffness[i][j] += e.k * e.g[i] * e.g[j];
                    damping[i][j] += e.c * e.g[i] * e.g[j];
                    stiffness[j][i] = stiffness[i][j];
                    damping[j][i] = damping[i][j];
                }
            }
            let target = match e.input {
                Some(Input::Road) => &mut road,
                Some(Input::Drum) => &mut drum,
                None => continue,
            };
            for i in 0..NDOF {
                target.k[i] += e.k * e.g[i];
                target.c[i] += e.c * e.g[i];
            }
        }
        let mass = [params.m_s, params.m_c, params.i_c, params.m_b, params.i_b];
        let frequency_dependent = table.iter().any(|e| !e.law.is_viscous());
        Ok(Self {
            params,
            warnings,
            mass,
            stiffness,
            damping,
            road,
            drum,
            elements: table,
            frequency_dependent,
            isa: crate::isa::Isa::best(),
        })
    }

    /// This model with its batched kernels on `isa` (of the fused ones, the faster
    /// on this CPU, which the caller timed; the baseline, to compare the unfused
    /// arithmetic); `None` when this CPU lacks `isa`.
    pub fn on(self, isa: crate::isa::Isa) -> Option<Self> {
        isa.available().then_some(Self { isa, ..self })
    }

    /// The instruction set of its batched kernels.
    pub fn isa(&self) -> crate::isa::Isa {
        self.isa
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Warnings about the parameters (admissible but suspicious).
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// The input vector of `input`.
    pub fn input(&self, input: Input) -> &InputVector {
        match input {
            Input::Road => &self.road,
            Input::Drum => &self.drum,
        }
    }

    /// The dynamic stiffness `A(w) = -w^2 M + sum_e kappa_e(w) g_e^T g_e` at `omega`
    /// rad/s (docs/model.md section 11); `K - w^2 M + j w C` when every law is viscous.
    pub fn dynamic_stiffness(&self, omega: f64) -> [[C64; NDOF]; NDOF] {
        if !self.frequency_dependent {
            return std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    let m = if i == j { self.mass[i] } else { 0.0 };
                    C64::new(self.stiffness[i][j] - omega * omega * m, omega * self.damping[i][j])
                })
            });
        }
        let (re, im) = self.element_sum(omega);
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let m = if i == j { self.mass[i] } else { 0.0 };
                C64::new(re[i][j] - omega * omega * m, im[i][j])
            })
        })
    }

    /// `dA/dw = -2 w M + sum_e kappa_e'(w) g_e^T g_e` at `omega` rad/s.
    pub fn dynamic_stiffness_slope(&self, omega: f64) -> [[C64; NDOF]; NDOF] {
        let mut a = [[C64::new(0.0, 0.0); NDOF]; NDOF];
        for e in &self.elements {
            let (_, slope) = e.kappa(omega);
            for i in 0..NDOF {
                for j in 0..NDOF {
                    a[i][j] += slope * (e.g[i] * e.g[j]);
                }
            }
        }
        for (i, row) in a.iter_mut().enumerate() {
            row[i] -= 2.0 * omega * self.mass[i];
        }
        a
    }

    /// `sum_e kappa_e(w) g_e^T g_e` at `omega` rad/s, as real and imaginary parts:
    /// the stiffness and `w` times the damping that the elements have at `omega`.
    pub fn element_sum(&self, omega: f64) -> (Mat5, Mat5) {
        let (mut re, mut im) = ([[0.0; NDOF]; NDOF], [[0.0; NDOF]; NDOF]);
        for e in &self.elements {
            let (kappa, _) = e.kappa(omega);
            for i in (0..NDOF).filter(|&i| e.g[i] != 0.0) {
                for j in (i..NDOF).filter(|&j| e.g[j] != 0.0) {
                    let g = e.g[i] * e.g[j];
                    re[i][j] += kappa.re * g;
                    im[i][j] += kappa.im * g;
                    (re[j][i], im[j][i]) = (re[i][j], im[i][j]);
                }
            }
        }
        (re, im)
    }

    /// The element whose lower end `input` moves (the tire for the road, the drum
    /// isolator for the drum).
    pub fn input_element(&self, input: Input) -> &Element {
        &self.elements[self.input_index(input)]
    }

    /// The position of [`Model::input_element`] in the element table.
    pub fn input_index(&self, input: Input) -> usize {
        let i = self.elements.iter().position(|e| e.input == Some(input));
        i.expect("the element table has a tire and a drum isolator")
    }

    /// The right-hand side `b(w) = kappa_e(w) g_e^T` of `input` per unit input at
    /// `omega` rad/s, and `db/dw` (`(k_e + j w c_e) g_e^T` and `j c_e g_e^T` when
    /// every law is viscous).
    pub fn input_at(&self, input: Input, omega: f64) -> ([C64; NDOF], [C64; NDOF]) {
        if !self.frequency_dependent {
            let iv = self.input(input);
            return (iv.at(omega), std::array::from_fn(|i| C64::new(0.0, iv.c[i])));
        }
        let e = self.input_element(input);
        let (kappa, slope) = e.kappa(omega);
        (e.g.map(|g| kappa * g), e.g.map(|g| slope * g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Lcg, assert_close, random_params};

    /// Entries of A(w) and b derived by hand from the element table (not from the
    /// paper's a_ij, whose printed signs are wrong: docs/model.md section 8).
    fn hand_derived(p: &Params, w: f64) -> ([[C64; 5]; 5], [C64; 5], [C64; 5]) {
        let z = |k: f64, c: f64| C64::new(k, w * c);
        let (l1, l2, l3, l4, l5, l6, l7) = (p.l1, p.l2, p.l3, p.l4, p.l5, p.l6, p.l7);
        let mut a = [[C64::new(0.0, 0.0); 5]; 5];
        a[0][0] = z(p.k_s - w * w * p.m_s, p.c_s);
        a[0][1] = -z(p.k_s, p.c_s);
        a[0][2] = -z(p.k_s * l1, p.c_s * l1);
        a[1][1] = z(p.k_s + p.k_c1 + p.k_c2 - w * w * p.m_c, p.c_s + p.c_c1 + p.c_c2);
        a[1][2] = z(p.k_c1 * l2 - p.k_c2 * l3 + p.k_s * l1, p.c_c1 * l2 - p.c_c2 * l3 + p.c_s * l1);
        a[1][3] = -z(p.k_c1 + p.k_c2, p.c_c1 + p.c_c2);
        a[1][4] = -z(p.k_c1 * l6 + p.k_c2 * l4, p.c_c1 * l6 + p.c_c2 * l4);
        a[2][2] = z(
            p.k_s * l1 * l1 + p.k_c1 * l2 * l2 + p.k_c2 * l3 * l3 - w * w * p.i_c,
            p.c_s * l1 * l1 + p.c_c1 * l2 * l2 + p.c_c2 * l3 * l3,
        );
        a[2][3] = -z(p.k_c1 * l2 - p.k_c2 * l3, p.c_c1 * l2 - p.c_c2 * l3);
        a[2][4] = z(-p.k_c1 * l2 * l6 + p.k_c2 * l3 * l4, -p.c_c1 * l2 * l6 + p.c_c2 * l3 * l4);
        a[3][3] =
            z(p.k_c1 + p.k_c2 + p.k_d + p.k_t - w * w * p.m_b, p.c_c1 + p.c_c2 + p.c_d + p.c_t);
        a[3][4] = z(
            p.k_c1 * l6 + p.k_c2 * l4 + p.k_d * l7 - p.k_t * l5,
            p.c_c1 * l6 + p.c_c2 * l4 + p.c_d * l7 - p.c_t * l5,
        );
        a[4][4] = z(
            p.k_c1 * l6 * l6 + p.k_c2 * l4 * l4 + p.k_d * l7 * l7 + p.k_t * l5 * l5 - w * w * p.i_b,
            p.c_c1 * l6 * l6 + p.c_c2 * l4 * l4 + p.c_d * l7 * l7 + p.c_t * l5 * l5,
        );
        for i in 0..5 {
            for j in 0..i {
                a[i][j] = a[j][i];
            }
        }
        let zero = C64::new(0.0, 0.0);
        let road = [zero, zero, zero, z(p.k_t, p.c_t), -z(p.k_t * l5, p.c_t * l5)];
        let drum = [zero, zero, zero, z(p.k_d, p.c_d), z(p.k_d * l7, p.c_d * l7)];
        (a, road, drum)
    }

    #[test]
    fn assembly_matches_hand_derivation_at_random_points() {
        let mut rng = Lcg::new(7);
        for _ in 0..50 {
            let p = random_params(&mut rng);
            let w = rng.uniform(0.1, 400.0);
            let model = Model::new(p).unwrap();
            let a = model.dynamic_stiffness(w);
            let (ah, road, drum) = hand_derived(&p, w);
            // Tolerance: 1e-12 relative to the largest entry (round-off of a few additions).
            let scale = ah.iter().flatten().map(|z| z.norm()).fold(0.0, f64::max);
            for i in 0..5 {
                for j in 0..5 {
                    assert_close((a[i][j] - ah[i][j]).norm(), 0.0, 1e-12 * scale, "A entry");
                }
                let (r, d) = (model.road.at(w)[i], model.drum.at(w)[i]);
                assert_close((r - road[i]).norm(), 0.0, 1e-12 * scale, "road b");
                assert_close((d - drum[i]).norm(), 0.0, 1e-12 * scale, "drum b");
            }
        }
    }

    #[test]
    fn matrices_are_symmetric_and_positive_definite() {
        let mut rng = Lcg::new(11);
        for _ in 0..50 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            for i in 0..5 {
                for j in 0..5 {
                    // Symmetric by construction: exact, compared bitwise.
                    assert_eq!(model.stiffness[i][j].to_bits(), model.stiffness[j][i].to_bits());
                    assert_eq!(model.damping[i][j].to_bits(), model.damping[j][i].to_bits());
                }
            }
            // Positive definite: Cholesky succeeds with positive pivots (Sylvester).
            assert!(crate::testing::cholesky_ok(&model.stiffness), "K not positive definite");
            assert!(model.mass.iter().all(|&m| m > 0.0));
        }
    }
}
