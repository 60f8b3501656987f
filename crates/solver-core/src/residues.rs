//! A driver's day in closed form (docs/model.md sections 12-14): the weighted mean
//! squares and the strokes' of every operation as sums over poles, for rollers whose
//! element laws are rational (viscous, structural, Zener of order 1) on roads of
//! waviness 2. [`crate::exposure`] integrates the rest, and checks this, by quadrature.
//!
//! On the real axis `w` (rad/s), every integrand is a rational function `R(w)`, or one
//! times `e^{j t w}`:
//! - a component's response to an input is `Y(w) = w^e r^T H(w)`, `H = D(w)^-1 b(w)`
//!   (section 11), with `e = 1` for an acceleration (`w^4 G_q` is `kappa w^2` at
//!   waviness 2) and `e = -1` for a stroke (`G_q = kappa / w^2`; a stroke vanishes at
//!   `w = 0`, so `Y` has no pole there);
//! - on the real axis `|Y|^2 = Y(w) Ybar(w)` with `Ybar(w) = conj(Y(conj w))`, and
//!   `|W(f)|^2 = W(j w) W(-j w)`, rational in `w` with the weighting's poles;
//! - so a component's mean square is `kappa / (2 pi)` times the integral of
//!   `w(w) (Y_d Ybar_d + Y_t Ybar_t) + 2 Re(w(w) Y_d Ybar_t e^{j t w})`, drum (`d`) and
//!   tire (`t`), `t = tau` drum first and `-tau` tire first (section 12).
//!
//! A proper rational function with simple poles `p` is `sum rho_p / (w - p)`, its
//! integral over `[a, b]` `sum rho_p (ln(b - p) - ln(a - p))`, and the integral of
//! `e^{j t w} / (w - p)` is `e^{j t p} (E1(z_a) - E1(z_b))` with `z = -j t (w - p)`
//! ([`crate::expint`], plus `2 pi j sign(t) e^{j t p}` where the path of `z` crosses
//! E1's cut). A residue of a product is the residue of the factor that owns the pole
//! times the other factors there:
//! - the roller's poles `p` (roots of `det D(w)`): `Res H = v (v^T b(p)) / (v^T D'(p)
//!   v)` with `D(p) v = 0` (D is complex symmetric), so `Res Y = p^e r^T Res H`;
//! - their mirror images `conj p`, the poles of `Ybar`: `conj(Res Y)`;
//! - the weighting's: constants of ISO 2631-1 ([`crate::iso2631::Weighting::poles`]).
//!
//! Every sum is checked: its terms' magnitudes, each weighted by its pole's condition
//! (`|p| / |Im p|`, and `(|p| / d)^2` for a pole `d` from another), against its value
//! (the cancellation estimate). Where it says the
//! closed form would lose more than [`CLOSED_FORM_TOL`], or a pole does not settle or
//! two coincide, [`day`] gives `None` and the quadrature takes the day.

use num_complex::Complex64 as C64;
use std::f64::consts::PI;
use std::sync::OnceLock;

use crate::batch::{Entries, LANES, LaneOp, Lanes, Ldl, fma, on_isa};
use crate::expint::scaled_e1_all;
use crate::exposure::{BAND_HZ, Direction, N0, Operation, PER_OP};
use crate::frf::Lu5;
use crate::isa::Isa;
use crate::iso2631::{WD, WE, WK, Weighting};
use crate::model::{Dof, Element, Model, NDOF};
use crate::modes::Mode;

/// The relative accuracy the closed form must hold to, or the quadrature takes the day.
pub const CLOSED_FORM_TOL: f64 = 1e-9;

/// The relative error of one term of a sum (a residue times a logarithm or an
/// exponential integral) per unit of its pole's condition (`|p| / |Im p|`, and `(|p| /
/// d)^2` for a pole `d` from another): about a hundred units of round-off, E1's own
/// accuracy (2e-14). A sum whose terms' magnitudes, each times its pole's condition,
/// add up to more than `CLOSED_FORM_TOL / TERM_EPS` (3e4) times its value is refused.
pub const TERM_EPS: f64 = 3e-14;

/// Newton steps at most to refine a pole.
const POLE_STEPS: usize = 8;

/// The relative shifts, imaginary, from a pole at which `D` is singular to the last bit
/// to where its inverse iteration takes the vector ([`refined`]).
const SHIFTS: [f64; 3] = [1e-15, 1e-13, 1e-11];

/// Two poles closer than this fraction of their modulus count as one: the sums assume
/// simple poles, so such a roller goes to the quadrature.
const DISTINCT: f64 = 1e-7;

/// Whether the day of `model` under `ops` has a closed form here: every element law
/// rational (no fractional Zener term) and every road of waviness 2.
#[allow(clippy::float_cmp, reason = "a = 1, r = 1 and waviness 2 exactly are the rational cases")]
pub fn applies(model: &Model, ops: &[Operation]) -> bool {
    model.elements.iter().all(|e| e.law.r() == 1.0 || e.law.a() == 1.0)
        && ops.iter().all(|op| op.waviness == 2.0)
}

/// The roller's `D(w) = -w^2 M + sum_e kappa_e(w) g_e^T g_e` continued off the real
/// axis, assembled once a day: `kappa_e(w) = k (1 + j eta) + k (r - 1) s / (1 + s) + j
/// w c`, `s = j w / (2 pi fz)` (order 1 only: see [`applies`]), so `D(w) = K - w^2 M + j
/// w C + sum_z beta_z s_z / (1 + s_z) g_z g_z^T` with the complex `K = sum_e k_e (1 + j
/// eta_e) g_e g_e^T` and `beta_z = k (r - 1)`.
struct Dynamic {
    mass: [f64; NDOF],
    stiffness: [[C64; NDOF]; NDOF],
    damping: [[f64; NDOF]; NDOF],
    /// Per element with a Zener term: `beta`, `w_z = 2 pi fz`, `g g^T`, and its index.
    zener: Vec<(f64, f64, [[f64; NDOF]; NDOF], usize)>,
    /// The drum isolator's and the tire's `k (1 + j eta)`, `c`, `g` and index.
    inputs: [(C64, f64, [f64; NDOF], usize); 2],
}

impl Dynamic {
    #[allow(clippy::float_cmp, reason = "r = 1 exactly is the law without a Zener term")]
    fn of(model: &Model) -> Self {
        let mut stiffness = [[C64::new(0.0, 0.0); NDOF]; NDOF];
        let mut zener = Vec::new();
        for (index, e) in model.elements.iter().enumerate() {
            let k = e.k * C64::new(1.0, e.law.eta());
            let gg: [[f64; NDOF]; NDOF] = std::array::from_fn(|i| e.g.map(|gj| e.g[i] * gj));
            for i in 0..NDOF {
                for j in 0..NDOF {
                    stiffness[i][j] += k * gg[i][j];
                }
            }
            if e.law.r() != 1.0 {
                zener.push((e.k * (e.law.r() - 1.0), 2.0 * PI * e.law.fz_hz(), gg, index));
            }
        }
        let [.., drum, tire] = &model.elements;
        let input = |e: &Element, index| (e.k * C64::new(1.0, e.law.eta()), e.c, e.g, index);
        Self {
            mass: model.mass,
            stiffness,
            damping: model.damping,
            zener,
            inputs: [input(drum, 3), input(tire, 4)],
        }
    }

    /// The Zener term `beta s / (1 + s)` and its derivative in `w`.
    fn zener_at(beta: f64, wz: f64, w: C64) -> (C64, C64) {
        let j = C64::new(0.0, 1.0);
        let s = j * w / wz;
        let inv = (1.0 + s).inv();
        (beta * s * inv, beta * (j / wz) * inv * inv)
    }

    /// `D(w)`.
    fn at(&self, w: C64) -> [[C64; NDOF]; NDOF] {
        let jw = C64::new(-w.im, w.re);
        let mut d: [[C64; NDOF]; NDOF] = std::array::from_fn(|i| {
            std::array::from_fn(|j| self.stiffness[i][j] + jw * self.damping[i][j])
        });
        for i in 0..NDOF {
            d[i][i] -= w * w * self.mass[i];
        }
        for &(beta, wz, gg, _) in &self.zener {
            let (z, _) = Self::zener_at(beta, wz, w);
            for i in 0..NDOF {
                for j in 0..NDOF {
                    d[i][j] += z * gg[i][j];
                }
            }
        }
        d
    }

    /// `D'(w)`.
    fn slope(&self, w: C64) -> [[C64; NDOF]; NDOF] {
        let mut d: [[C64; NDOF]; NDOF] =
            std::array::from_fn(|i| std::array::from_fn(|j| C64::new(0.0, self.damping[i][j])));
        for i in 0..NDOF {
            d[i][i] -= 2.0 * w * self.mass[i];
        }
        for &(beta, wz, gg, _) in &self.zener {
            let (_, dz) = Self::zener_at(beta, wz, w);
            for i in 0..NDOF {
                for j in 0..NDOF {
                    d[i][j] += dz * gg[i][j];
                }
            }
        }
        d
    }

    /// `kappa_e(w)` of the drum's (0) or the tire's (1) input element.
    fn kappa(&self, input: usize, w: C64) -> C64 {
        let (k, c, _, index) = self.inputs[input];
        let mut kappa = k + C64::new(-w.im, w.re) * c;
        if let Some(&(beta, wz, ..)) = self.zener.iter().find(|z| z.3 == index) {
            kappa += Self::zener_at(beta, wz, w).0;
        }
        kappa
    }

    /// The right-hand sides `kappa_e(w) g_e^T` of the drum's and the tire's input.
    fn inputs(&self, w: C64) -> [[C64; NDOF]; 2] {
        [0, 1].map(|k| {
            let kappa = self.kappa(k, w);
            self.inputs[k].2.map(|g| kappa * g)
        })
    }

    /// `H` of the drum's and the tire's input at a complex `w`.
    fn transfers_at(&self, w: C64) -> [[C64; NDOF]; 2] {
        let lu = Lu5::factor(self.at(w));
        self.inputs(w).map(|b| lu.solve(b))
    }

    /// [`Self::transfers_at`] at every point of `w`, into `out`, [`LANES`] at a time: one
    /// `L D L^T` of `D(w)` per lane ([`Ldl`], in the sweep's instruction set), as the FRF
    /// kernel solves; a lane that fails its pivot test is solved again by the pivoted LU.
    fn transfers_all(&self, isa: Isa, w: &[C64], out: &mut Vec<[[C64; NDOF]; 2]>) {
        out.clear();
        for chunk in w.chunks(LANES) {
            // The unused lanes of the last chunk repeat its last point.
            let lanes: [C64; LANES] = std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
            let zener: Vec<[C64; LANES]> = self
                .zener
                .iter()
                .map(|&(beta, wz, ..)| lanes.map(|w| Self::zener_at(beta, wz, w).0))
                .collect();
            let kappa = [0, 1].map(|k| {
                let kappa = lanes.map(|w| self.kappa(k, w));
                [kappa.map(|c| c.re), kappa.map(|c| c.im)]
            });
            let (x, y) = (lanes.map(|w| w.re), lanes.map(|w| w.im));
            let op = TransferLanes { dynamic: self, x, y, zener: &zener, kappa };
            let (h, ok) = on_isa(isa, op);
            for (l, &w) in chunk.iter().enumerate() {
                out.push(if ok[l] {
                    [0, 1].map(|k| std::array::from_fn(|i| C64::new(h[k].0[i][l], h[k].1[i][l])))
                } else {
                    self.transfers_at(w)
                });
            }
        }
    }
}

/// `H` of the drum's and the tire's input at [`LANES`] complex points, as a [`LaneOp`]:
/// the lanes' `H` (re, im per coordinate and lane) and whether each passed the pivot
/// test. No closures in `run`: one that is not inlined is compiled for the baseline,
/// its multiply-adds calls into libm.
struct TransferLanes<'a> {
    dynamic: &'a Dynamic,
    x: [f64; LANES],
    y: [f64; LANES],
    /// Each Zener term's `beta s / (1 + s)` per lane.
    zener: &'a [[C64; LANES]],
    /// The drum's and the tire's `kappa_e(w)` per lane, re and im.
    kappa: [[[f64; LANES]; 2]; 2],
}

impl LaneOp for TransferLanes<'_> {
    type Output = ([Lanes<LANES>; 2], [bool; LANES]);

    #[inline(always)]
    fn run<const FMA: bool>(self) -> Self::Output {
        let d = self.dynamic;
        let entries = DynamicLanes::<FMA> { d, x: &self.x, y: &self.y, zener: self.zener };
        let mut ldl = Ldl::lower(&entries);
        let ok = ldl.factor::<FMA>();
        let mut h = [([[0.0; LANES]; NDOF], [[0.0; LANES]; NDOF]); 2];
        for k in 0..2 {
            let g = d.inputs[k].2;
            let [kr, ki] = self.kappa[k];
            let (re, im) = &mut h[k];
            for i in 0..NDOF {
                for l in 0..LANES {
                    (re[i][l], im[i][l]) = (kr[l] * g[i], ki[l] * g[i]);
                }
            }
            ldl.solve::<FMA>(re, im);
        }
        (h, ok)
    }
}

/// The entries of `D(w)` in every lane, `w = x + j y`: `K + j w C - w^2 M + sum_z
/// beta_z s_z / (1 + s_z) g_z g_z^T`.
struct DynamicLanes<'a, const FMA: bool> {
    d: &'a Dynamic,
    x: &'a [f64; LANES],
    y: &'a [f64; LANES],
    zener: &'a [[C64; LANES]],
}

impl<const FMA: bool> Entries<LANES> for DynamicLanes<'_, FMA> {
    #[inline(always)]
    fn re(&self, i: usize, j: usize) -> [f64; LANES] {
        let (k, c) = (self.d.stiffness[i][j].re, self.d.damping[i][j]);
        let m = if i == j { self.d.mass[i] } else { 0.0 };
        let mut a = [0.0; LANES];
        for l in 0..LANES {
            let (x, y) = (self.x[l], self.y[l]);
            // Re(j w c - w^2 m) = -y c - (x^2 - y^2) m.
            a[l] = fma::<FMA>(-y, c, fma::<FMA>(-(x - y) * (x + y), m, k));
        }
        for (z, (.., gg, _)) in self.zener.iter().zip(&self.d.zener) {
            for l in 0..LANES {
                a[l] = fma::<FMA>(z[l].re, gg[i][j], a[l]);
            }
        }
        a
    }

    #[inline(always)]
    fn im(&self, i: usize, j: usize) -> [f64; LANES] {
        let (k, c) = (self.d.stiffness[i][j].im, self.d.damping[i][j]);
        let m = if i == j { self.d.mass[i] } else { 0.0 };
        let mut a = [0.0; LANES];
        for l in 0..LANES {
            let (x, y) = (self.x[l], self.y[l]);
            // Im(j w c - w^2 m) = x c - 2 x y m.
            a[l] = fma::<FMA>(x, c, fma::<FMA>(-2.0 * x * y, m, k));
        }
        for (z, (.., gg, _)) in self.zener.iter().zip(&self.d.zener) {
            for l in 0..LANES {
                a[l] = fma::<FMA>(z[l].im, gg[i][j], a[l]);
            }
        }
        a
    }
}

/// `sum_i a_i b_i`, no conjugate.
fn dot(a: &[C64; NDOF], b: &[C64; NDOF]) -> C64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `D v`.
fn apply(d: &[[C64; NDOF]; NDOF], v: &[C64; NDOF]) -> [C64; NDOF] {
    std::array::from_fn(|i| dot(&d[i], v))
}

/// A pole `p` of the roller's transfers, with the residues of `H_drum` and `H_tire`.
#[derive(Clone, Copy, Debug)]
pub struct Pole {
    /// The pole, rad/s, off the real axis.
    pub at: C64,
    /// `Res H_drum`, `Res H_tire` at `at`.
    pub residue: [[C64; NDOF]; 2],
    /// Whether the pole is `-conj` of the one before (a roller without laws: `D(-conj
    /// w) = conj D(w)`), its residues `-conj` of that one's.
    pub mirrors_previous: bool,
}

/// The poles of the roller's transfers, all of them, each refined on `D(w)` itself by
/// Newton's method on the Rayleigh functional `v^T D(w) v` with inverse iteration for
/// `v`; `None` where a pole does not settle or two coincide. They start from:
/// - a roller without laws: its `modes` (section 4), `w = w_n (sqrt(1 - zeta^2) + j
///   zeta)` (`-j lambda`), or `j w_n` for an overdamped one; the mirror image `-conj w`
///   of an oscillating mode's pole is a pole too, with `-conj` its residues;
/// - otherwise, or where the modes do not give all ten: the eigenvalues of the state
///   matrix with a state per Zener term (`y = g^T q / (1 + s)`), faer's.
pub fn poles(model: &Model, modes: &[Mode]) -> Option<Vec<Pole>> {
    poles_of(&Dynamic::of(model), model, modes)
}

fn poles_of(dynamic: &Dynamic, model: &Model, modes: &[Mode]) -> Option<Vec<Pole>> {
    let from_modes = (!model.frequency_dependent).then(|| {
        let mut w = Vec::with_capacity(NDOF);
        for m in modes {
            let wn = 2.0 * PI * m.natural_hz;
            if m.overdamped {
                w.push((C64::new(0.0, wn), false));
            } else {
                w.push((C64::new(wn * (1.0 - m.zeta * m.zeta).sqrt(), wn * m.zeta), true));
            }
        }
        w
    });
    let starts = match from_modes {
        Some(w) if w.iter().map(|&(_, pair)| 1 + usize::from(pair)).sum::<usize>() == 2 * NDOF => w,
        _ => state_eigenvalues(model)?.iter().map(|l| (C64::new(l.im, -l.re), false)).collect(),
    };
    let mut out: Vec<Pole> = Vec::with_capacity(2 * NDOF + 3);
    for (start, pair) in starts {
        let pole = refined(dynamic, start)?;
        let mirror = pair.then(|| Pole {
            at: -pole.at.conj(),
            residue: pole.residue.map(|r| r.map(|x| -x.conj())),
            mirrors_previous: true,
        });
        for pole in std::iter::once(pole).chain(mirror) {
            if out
                .iter()
                .any(|q| (q.at - pole.at).norm_sqr() < (DISTINCT * DISTINCT) * pole.at.norm_sqr())
            {
                return None;
            }
            out.push(pole);
        }
    }
    Some(out)
}

/// The eigenvalues of the state matrix of `x = (q, q', y_z)`: `q'' = M^-1 (-K' q - C q' +
/// sum_z beta_z g_z y_z)` with `K' = sum_e k_e (1 + j eta_e) g g^T + sum_z beta_z g g^T`,
/// and `y_z' = w_z (g_z^T q - y_z)`, one `y_z` per element with a Zener term (`beta_z =
/// k (r - 1)`, `w_z = 2 pi fz`).
#[allow(clippy::float_cmp, reason = "r = 1 exactly is the law without a Zener term")]
fn state_eigenvalues(model: &Model) -> Option<Vec<C64>> {
    let zener: Vec<&Element> = model.elements.iter().filter(|e| e.law.r() != 1.0).collect();
    let n = 2 * NDOF + zener.len();
    let mut s = faer::Mat::<C64>::zeros(n, n);
    let mut stiff = [[C64::new(0.0, 0.0); NDOF]; NDOF];
    for e in &model.elements {
        let k = e.k * C64::new(1.0, e.law.eta()) + e.k * (e.law.r() - 1.0);
        for i in 0..NDOF {
            for j in 0..NDOF {
                stiff[i][j] += k * e.g[i] * e.g[j];
            }
        }
    }
    for i in 0..NDOF {
        s[(i, NDOF + i)] = C64::new(1.0, 0.0);
        let m = model.mass[i];
        for j in 0..NDOF {
            s[(NDOF + i, j)] = -stiff[i][j] / m;
            s[(NDOF + i, NDOF + j)] = C64::new(-model.damping[i][j] / m, 0.0);
        }
        for (z, e) in zener.iter().enumerate() {
            s[(NDOF + i, 2 * NDOF + z)] = C64::new(e.k * (e.law.r() - 1.0) * e.g[i] / m, 0.0);
        }
    }
    for (z, e) in zener.iter().enumerate() {
        let wz = 2.0 * PI * e.law.fz_hz();
        for j in 0..NDOF {
            s[(2 * NDOF + z, j)] = C64::new(wz * e.g[j], 0.0);
        }
        s[(2 * NDOF + z, 2 * NDOF + z)] = C64::new(-wz, 0.0);
    }
    let lambda = s.eigenvalues().ok()?;
    lambda.iter().all(|l| l.re.is_finite() && l.im.is_finite()).then_some(lambda)
}

/// The pole of `det D(w)` near `w`, with its residues: Newton's method on the
/// Rayleigh functional, the vector by inverse iteration, until the step is below
/// 1e-14 of the pole; `None` if it does not settle or lands on the real axis.
fn refined(dynamic: &Dynamic, mut w: C64) -> Option<Pole> {
    // A start vector with no symmetry of the roller's.
    let mut v = [0.9, -0.7, 0.5, 0.8, -0.6].map(|x| C64::new(x, 0.1));
    for _ in 0..POLE_STEPS {
        let (d, slope) = (dynamic.at(w), dynamic.slope(w));
        let b = apply(&slope, &v);
        let mut x = Lu5::factor(d).solve(b);
        let norm = |x: &[C64; NDOF]| x.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        // Where `D(w)` is singular to the last bit (`w` is the pole itself, as a mode
        // can give it), a pivot is zero: the vector comes from a shift beside `w`, by
        // a few units of round-off and more until the solve is finite.
        let mut size = norm(&x);
        for shift in SHIFTS {
            if size.is_finite() {
                break;
            }
            x = Lu5::factor(dynamic.at(w * C64::new(1.0, shift))).solve(b);
            size = norm(&x);
        }
        if size.is_finite() && size > 0.0 {
            v = x.map(|c| c / size);
        }
        let step = dot(&v, &apply(&d, &v)) / dot(&v, &apply(&slope, &v));
        if !step.re.is_finite() || !step.im.is_finite() {
            return None;
        }
        w -= step;
        if step.norm_sqr() <= 1e-28 * w.norm_sqr() {
            if w.im.abs() <= DISTINCT * w.norm() {
                return None;
            }
            let scale = dot(&v, &apply(&dynamic.slope(w), &v)).inv();
            let residue = dynamic.inputs(w).map(|b| {
                let c = dot(&v, &b) * scale;
                v.map(|x| x * c)
            });
            return Some(Pole { at: w, residue, mirrors_previous: false });
        }
    }
    None
}

/// The poles in `w` of the three weightings' `|W(f)|^2 = W(j w) W(-j w)` (Wk, Wd, We),
/// merged: the band-limiting stages they share give the same poles, kept once. From a
/// pole `s` of `W(s)` with residue `R`: `q = -j s` with `-j R W(-s)`, and `q = j s`
/// with `j R W(-s)`.
#[derive(Clone, Debug, Default)]
struct WeightingPoles {
    /// The poles.
    at: Vec<C64>,
    /// Each weighting's residue there (zero where it is not that weighting's pole).
    residue: Vec<[C64; 3]>,
    /// Whether the pole is the first of its conjugate pair (`-j s`): the smooth part
    /// sums over those, twice their real part.
    upper: Vec<bool>,
    /// The index of the pole's conjugate.
    mirror: Vec<usize>,
    /// The index of `-conj` of the pole (the weightings have real coefficients).
    reflected: Vec<usize>,
    /// The pole's [`log_term`] over the band, the conjugate's the conjugate of its.
    logs: Vec<C64>,
    /// The pole's condition `|q| / |Im q|` (at least 1), as the day weights its terms.
    conditions: Vec<f64>,
}

impl WeightingPoles {
    fn new() -> Self {
        let j = C64::new(0.0, 1.0);
        let mut out = Self::default();
        for (k, w) in [WK, WD, WE].iter().enumerate() {
            for (s, r) in w.poles() {
                let other = w.at(-s);
                for (q, rho, upper) in
                    [(-j * s, -j * r * other, true), (j * s, j * r * other, false)]
                {
                    let i = match out.at.iter().position(|&x| x == q) {
                        Some(i) => i,
                        None => {
                            out.at.push(q);
                            out.residue.push([C64::new(0.0, 0.0); 3]);
                            out.upper.push(upper);
                            out.at.len() - 1
                        }
                    };
                    out.residue[i][k] = rho;
                }
            }
        }
        let nearest = |target: C64| {
            (0..out.at.len())
                .min_by(|&a, &b| {
                    (out.at[a] - target).norm_sqr().total_cmp(&(out.at[b] - target).norm_sqr())
                })
                .unwrap_or(0)
        };
        out.mirror = out.at.iter().map(|q| nearest(q.conj())).collect();
        out.reflected = out.at.iter().map(|q| nearest(-q.conj())).collect();
        let band = band();
        for (k, &q) in out.at.iter().enumerate() {
            let log =
                if out.mirror[k] < k { out.logs[out.mirror[k]].conj() } else { log_term(q, band) };
            out.logs.push(log);
        }
        out.conditions = out.at.iter().map(|q| condition(*q)).collect();
        out
    }

    /// The three weightings' poles, computed once.
    fn get() -> &'static Self {
        static POLES: OnceLock<WeightingPoles> = OnceLock::new();
        POLES.get_or_init(Self::new)
    }
}

/// How many distinct poles the three weightings' `|W|^2` have in all (the band-limiting
/// stages' shared): the poles every day in closed form sums over besides the roller's.
pub fn weighting_poles() -> usize {
    WeightingPoles::get().at.len()
}

/// One component of [`PER_OP`]: its response row `r`, the power of `w` on it (1 or
/// -1), and its weighting (the accelerations) or none (the strokes).
struct Component {
    r: [f64; NDOF],
    power: i32,
    weighting: Option<(Weighting, usize)>,
}

impl Component {
    /// The component's response `w^power r^T h` to `h` at the point of `w`.
    fn response(&self, h: &[C64; NDOF], w: Powers) -> C64 {
        let y = self.r.iter().zip(h).map(|(r, h)| r * h).sum::<C64>();
        match self.power {
            1 => w.w * y,
            -1 => w.inv * y,
            power => w.w.powi(power) * y,
        }
    }
}

/// A point `w` and `1 / w`, the powers the components take, each computed once.
#[derive(Clone, Copy)]
struct Powers {
    w: C64,
    inv: C64,
}

impl Powers {
    fn of(w: C64) -> Self {
        Self { w, inv: w.inv() }
    }
}

/// The six components of [`crate::exposure::day_psd`], in its order.
fn components(model: &Model, h_s: f64) -> [Component; PER_OP] {
    let unit = |i: usize, scale: f64| std::array::from_fn(|k| if k == i { scale } else { 0.0 });
    let (seat, pitch) = (Dof::Seat.index(), Dof::CabPitch.index());
    let stroke = |e: usize| Component { r: model.elements[e].g, power: -1, weighting: None };
    [
        Component { r: unit(seat, 1.0), power: 1, weighting: Some((WK, 0)) },
        Component { r: unit(pitch, h_s), power: 1, weighting: Some((WD, 1)) },
        Component { r: unit(pitch, 1.0), power: 1, weighting: Some((WE, 2)) },
        stroke(0),
        stroke(1),
        stroke(2),
    ]
}

/// `ln(b - p) - ln(a - p)`: the integral of `1 / (w - p)` over `[a, b]`, `p` off the
/// segment.
fn log_term(p: C64, (a, b): (f64, f64)) -> C64 {
    // One logarithm: `b - p` and `a - p` lie in the same half plane (their imaginary
    // parts are both `-Im p`), so their arguments differ by less than pi and the
    // logarithm of their ratio is the difference of theirs.
    ((b - p) / (a - p)).ln()
}

/// The integrals of `e^{j t w} / (w - p)` over `[a, b]` for every pole `p` of `at` and
/// every `t` of `ts`, into `out` (`t` by `t`) with the magnitudes of their parts (for
/// the cancellation estimate): `e^{j t a} G(z_a) - e^{j t b} G(z_b)`, `z = -j t (w -
/// p)`, `G(z) = e^z E1(z)`, plus `2 pi j sign(t) e^{j t p}` where the path of `z`, a
/// vertical segment at `Re z = -t Im p`, crosses the cut of E1 (`t Im p > 0`, `a < Re p
/// < b`). All of them take one call of [`scaled_e1_all`], whose lanes are the fuller
/// for it, on the widest instruction set: its lanes give every point its own bits on
/// each, and the widest registers take the continued fractions' divisions fastest,
/// also where the FRF kernel runs faster on AVX2.
fn exp_terms(at: &[C64], ts: &[f64], (a, b): (f64, f64), out: &mut Vec<(C64, f64)>) {
    let j = C64::new(0.0, 1.0);
    let mut z = Vec::with_capacity(2 * at.len() * ts.len());
    for &t in ts {
        z.extend(at.iter().map(|&p| -j * t * (a - p)));
        z.extend(at.iter().map(|&p| -j * t * (b - p)));
    }
    let mut g = vec![C64::new(0.0, 0.0); z.len()];
    scaled_e1_all(Isa::best(), &z, &mut g);
    out.clear();
    out.reserve(z.len() / 2);
    for (&t, g) in ts.iter().zip(g.chunks(2 * at.len())) {
        let (ea, eb) = (C64::from_polar(1.0, t * a), C64::from_polar(1.0, t * b));
        for (k, &p) in at.iter().enumerate() {
            let (ga, gb) = (g[k], g[at.len() + k]);
            let mut term = (ea * ga - eb * gb, ga.l1_norm() + gb.l1_norm());
            if t * p.im > 0.0 && p.re > a && p.re < b {
                let crossing = 2.0 * PI * t.signum() * j * (j * t * p).exp();
                term.0 += crossing;
                term.1 += crossing.l1_norm();
            }
            out.push(term);
        }
    }
}

/// The weightings' parts of the day's exponential integrals, kept across the days a
/// thread computes: at a weighting's pole `q` the integral of `e^{j t w} / (w - q)`
/// depends on the delay `t` alone, not on the roller, so a sweep takes them once per
/// delay rather than once a configuration.
#[derive(Debug, Default)]
pub struct WeightingTerms {
    by_delay: Vec<Kept>,
}

/// [`exp_terms`] at the weightings' poles for one delay.
#[derive(Debug)]
struct Kept {
    /// The delay's bits.
    delay: u64,
    terms: Vec<(C64, f64)>,
}

/// How many delays [`WeightingTerms`] keeps at most (a study's operations have a few;
/// one whose wheelbase varies may have one a configuration): past this it starts again.
const KEPT_DELAYS: usize = 64;

impl WeightingTerms {
    /// The terms of every delay of `ts`, as indices into `by_delay`: those it does not
    /// have are taken in one call.
    fn take(&mut self, ts: &[f64]) -> Vec<usize> {
        let find = |by_delay: &[Kept], t: f64| by_delay.iter().position(|k| k.delay == t.to_bits());
        if self.by_delay.len() + ts.len() > KEPT_DELAYS {
            self.by_delay.clear();
        }
        let mut missing: Vec<f64> = Vec::new();
        for &t in ts {
            if find(&self.by_delay, t).is_none()
                && !missing.iter().any(|m| m.to_bits() == t.to_bits())
            {
                missing.push(t);
            }
        }
        if !missing.is_empty() {
            let wp = WeightingPoles::get();
            let mut terms = Vec::new();
            exp_terms(&wp.at, &missing, band(), &mut terms);
            for (&t, chunk) in missing.iter().zip(terms.chunks(wp.at.len())) {
                self.by_delay.push(Kept { delay: t.to_bits(), terms: chunk.to_vec() });
            }
        }
        ts.iter().filter_map(|&t| find(&self.by_delay, t)).collect()
    }
}

/// The band of section 13, rad/s.
fn band() -> (f64, f64) {
    (2.0 * PI * BAND_HZ.0, 2.0 * PI * BAND_HZ.1)
}

/// A pole's condition, as its terms are weighted: its residue's relative error grows as
/// `|p| / |Im p|` (a pole near the real axis and its mirror image: their residues are
/// large and cancel in the band, their difference `2 j Im p` carries the pole's own
/// error).
fn condition(p: C64) -> f64 {
    (p.norm() / p.im.abs()).max(1.0)
}

/// The mean squares of every operation of `ops` ([`PER_OP`] components each, as
/// [`crate::exposure::day_psd`] orders them), the drum's line not included, in closed
/// form; `None` where [`applies`] does not, the poles cannot be vouched for, or a sum
/// would lose more than [`CLOSED_FORM_TOL`].
///
/// The poles of all integrands are the roller's `p`, their mirror images `conj p` and
/// the weightings' `q`: each pole's logarithm is taken once a day and its exponential
/// integral once an operation, whichever components have a residue there; the
/// weightings' once for all, and once a delay in `terms`.
pub fn day(
    model: &Model,
    ops: &[Operation],
    h_s: f64,
    modes: &[Mode],
    terms: &mut WeightingTerms,
) -> Option<Vec<[f64; PER_OP]>> {
    if !applies(model, ops) {
        return None;
    }
    let dynamic = Dynamic::of(model);
    let poles = poles_of(&dynamic, model, modes)?;
    let band = band();
    // A pole whose real part is a band edge puts that end of the exponential
    // integral's path on E1's cut: the quadrature takes such a day.
    #[allow(clippy::float_cmp, reason = "exactly on the edge is the case meant")]
    if poles.iter().any(|p| p.at.re == band.0 || p.at.re == band.1) {
        return None;
    }
    let wp = WeightingPoles::get();
    let n = poles.len();
    // The poles: the roller's, their mirror images, the weightings'.
    let at: Vec<C64> = poles
        .iter()
        .map(|p| p.at)
        .chain(poles.iter().map(|p| p.at.conj()))
        .chain(wp.at.iter().copied())
        .collect();
    // H at the mirror images and at the weightings' poles; without laws `H(-conj w) =
    // conj H(w)` halves the solves (the mirror of `-conj p` is `-p`, and the weightings'
    // poles are symmetric alike).
    let real = !model.frequency_dependent;
    let known: Vec<Option<usize>> = (0..at.len() - n)
        .map(|i| {
            if i < n {
                (real && poles[i].mirrors_previous).then(|| i - 1)
            } else {
                let k = i - n;
                (real && wp.reflected[k] < k).then(|| n + wp.reflected[k])
            }
        })
        .collect();
    let solved: Vec<C64> =
        at[n..].iter().zip(&known).filter(|(_, k)| k.is_none()).map(|(&w, _)| w).collect();
    let mut solved_h = Vec::with_capacity(solved.len());
    dynamic.transfers_all(model.isa(), &solved, &mut solved_h);
    let mut solved_h = solved_h.into_iter();
    let mut h: Vec<[[C64; NDOF]; 2]> = Vec::with_capacity(at.len() - n);
    for known in &known {
        let next = match *known {
            Some(j) => h[j].map(|x| x.map(|c| c.conj())),
            None => solved_h.next()?,
        };
        h.push(next);
    }
    // The logarithm at a pole's conjugate is the conjugate of the pole's (the band's
    // ends are real), bit for bit; the weightings' are taken once.
    let mut logs: Vec<C64> = Vec::with_capacity(at.len());
    for (i, &q) in at[..2 * n].iter().enumerate() {
        logs.push(if i < n { log_term(q, band) } else { logs[i - n].conj() });
    }
    logs.extend_from_slice(&wp.logs);
    let mut conditions: Vec<f64> =
        at[..2 * n].iter().map(|&q| condition(q)).chain(wp.conditions.iter().copied()).collect();
    // Two poles close together (a roller's and a weighting's, or two of the roller's
    // that the refinement held apart) have large residues that cancel, each as
    // accurate as the pole over their distance: both terms weighted by `(|p| / d)^2`,
    // `d` the distance to the nearest pole but the pole's own mirror image. (The set of
    // poles is closed under conjugation, so a mirror image's nearest is its pole's.)
    for k in 0..n {
        let (p, mirror) = (at[k], at[k].conj());
        let (mut d2, mut nearest) = (f64::INFINITY, k);
        for (i, &q) in at.iter().enumerate() {
            if i != k && q != mirror {
                let e = (q - p).norm_sqr();
                if e < d2 {
                    (d2, nearest) = (e, i);
                }
            }
        }
        let c = (p.norm_sqr() / d2).max(1.0);
        for i in [k, n + k, nearest] {
            conditions[i] = conditions[i].max(c);
        }
    }
    // Per component and pole: the residues of the smooth part (at the first pole of
    // each conjugate pair only) and of the cross term.
    let zero = C64::new(0.0, 0.0);
    let mut rho = vec![[(zero, zero); PER_OP]; at.len()];
    let comps = components(model, h_s);
    let one = C64::new(1.0, 0.0);
    for (k, pole) in poles.iter().enumerate() {
        let (z, zbar) = (pole.at, pole.at.conj());
        let (at_z, at_zbar) = (Powers::of(z), Powers::of(zbar));
        // Each weighting's |W|^2 at z; at conj z its conjugate (real coefficients).
        let weights = [WK, WD, WE].map(|w| w.squared_at(z));
        for (m, comp) in comps.iter().enumerate() {
            let res = pole.residue.each_ref().map(|r| comp.response(r, at_z));
            let mirror = h[k].each_ref().map(|h| comp.response(h, at_zbar));
            let wz = comp.weighting.map_or(one, |(_, w)| weights[w]);
            let s = wz * (res[0] * mirror[0].conj() + res[1] * mirror[1].conj());
            rho[k][m] = (s, wz * res[0] * mirror[1].conj());
            rho[n + k][m] = (zero, wz.conj() * mirror[0] * res[1].conj());
        }
    }
    for (i, &q) in wp.at.iter().enumerate() {
        let (hq, hbar) = (&h[n + i], &h[n + wp.mirror[i]]);
        let (at_q, at_qbar) = (Powers::of(q), Powers::of(q.conj()));
        for (m, comp) in comps.iter().enumerate() {
            let Some((_, w)) = comp.weighting else { continue };
            let r = wp.residue[i][w];
            if r == zero {
                continue;
            }
            let (yd, yt) = (comp.response(&hq[0], at_q), comp.response(&hq[1], at_q));
            let (ydb, ytb) =
                (comp.response(&hbar[0], at_qbar).conj(), comp.response(&hbar[1], at_qbar).conj());
            let s = if wp.upper[i] { r * (yd * ydb + yt * ytb) } else { zero };
            rho[2 * n + i][m] = (s, r * yd * ytb);
        }
    }
    let mut smooth = [(zero, 0.0); PER_OP];
    for (m, smooth) in smooth.iter_mut().enumerate() {
        for ((r, l), c) in rho.iter().zip(&logs).zip(&conditions) {
            let v = r[m].0 * l;
            smooth.0 += v;
            smooth.1 += v.l1_norm() * c;
        }
    }
    let p = model.params();
    let mut out = vec![[0.0; PER_OP]; ops.len()];
    let ts: Vec<f64> = ops
        .iter()
        .map(|op| {
            let tau = (p.l5 + p.l7) / op.speed;
            if op.direction == Direction::DrumFirst { tau } else { -tau }
        })
        .collect();
    // The exponential integrals at the roller's poles; the weightings' are the same for
    // every roller of a delay, taken once per delay.
    let mut all_exps = Vec::new();
    exp_terms(&at[..2 * n], &ts, band, &mut all_exps);
    let taken = terms.take(&ts);
    for ((op, out), (exps, &k)) in ops.iter().zip(&mut out).zip(all_exps.chunks(2 * n).zip(&taken))
    {
        let exps = exps.iter().chain(&terms.by_delay[k].terms);
        // kappa / (2 pi), kappa = G_d(n0) v n0^2 (2 pi)^2.
        let scale = op.gd0 * op.speed * N0 * N0 * 2.0 * PI;
        for m in 0..PER_OP {
            let (mut cross, mut size) = (zero, 0.0);
            for ((r, &(e, parts)), c) in rho.iter().zip(exps.clone()).zip(&conditions) {
                cross += r[m].1 * e;
                size += r[m].1.l1_norm() * parts * c;
            }
            let value = 2.0 * (smooth[m].0.re + cross.re);
            let size = 2.0 * (smooth[m].1 + size);
            let vouched =
                value.is_finite() && value > 0.0 && size * TERM_EPS <= CLOSED_FORM_TOL * value;
            if !vouched {
                return None;
            }
            out[m] = scale * value;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exposure::day_psd;
    use crate::quadrature::integrate;
    use crate::testing::{Lcg, random_params, scaled, with_random_laws};
    use crate::{Param, Params};

    /// A random roller with rational laws in half of the draws (structural loss on every
    /// element, Zener terms of order 1 on the mounts and the drum isolator).
    fn rational_roller(rng: &mut Lcg, laws: bool) -> Model {
        let mut p = random_params(rng);
        if laws {
            p = with_random_laws(rng, p);
            for a in [Param::AC1, Param::AC2, Param::AD] {
                p.set(a, 1.0);
            }
        }
        p.h_s = rng.uniform(0.3, 1.5);
        Model::new(p).unwrap()
    }

    #[test]
    fn the_weightings_poles_come_in_exact_conjugates_and_reflections() {
        // The day takes a pole's logarithm and H from its conjugate's and its
        // reflection's (`-conj`): those must be the very points, bit for bit.
        let wp = WeightingPoles::get();
        assert_eq!(wp.at.len(), 24);
        for (i, q) in wp.at.iter().enumerate() {
            assert_eq!(wp.at[wp.mirror[i]], q.conj(), "the conjugate of pole {i}, {q}");
            assert_eq!(wp.at[wp.reflected[i]], -q.conj(), "the reflection of pole {i}, {q}");
        }
    }

    #[test]
    fn a_pole_at_which_d_is_singular_to_the_last_bit_is_refined_from_beside_it() {
        // A decoupled roller whose first coordinate has `D_11(w) = k - w^2 m + j w c` exactly
        // zero at `w = 3 + 0.5 j` (m = 1, c = 2 Im w = 1, k = |w|^2 = 9.25, all exact in
        // binary): started there, as a mode can start a pole, the inverse iteration meets a
        // zero pivot. The pole must come back as it is, with the residues of the closed form
        // `e_1 b_1(w) / D_11'(w)`, `D_11' = -2 w m + j c`, to 1e-14 (before, the arbitrary
        // start vector stayed and the Rayleigh step wandered to another coordinate's pole).
        let diagonal = |d: [f64; NDOF]| {
            std::array::from_fn(|i| std::array::from_fn(|j| if i == j { d[i] } else { 0.0 }))
        };
        let stiffness: [[f64; NDOF]; NDOF] = diagonal([9.25, 50.0, 80.0, 200.0, 400.0]);
        let dynamic = Dynamic {
            mass: [1.0, 2.0, 1.5, 3.0, 0.5],
            stiffness: stiffness.map(|row| row.map(|k| C64::new(k, 0.0))),
            damping: diagonal([1.0, 2.0, 1.5, 3.0, 0.5]),
            zener: Vec::new(),
            inputs: [
                (C64::new(1e3, 0.0), 10.0, [1.0, 0.5, 0.0, 0.0, 0.0], 3),
                (C64::new(2e3, 0.0), 0.0, [0.3, 0.0, 0.0, 1.0, 0.0], 4),
            ],
        };
        let w = C64::new(3.0, 0.5);
        assert_eq!(dynamic.at(w)[0][0], C64::new(0.0, 0.0), "D_11 exactly zero at the start");
        let pole = refined(&dynamic, w).expect("the pole refined");
        assert!((pole.at - w).norm() <= 1e-14 * w.norm(), "the pole {} against {w}", pole.at);
        let slope = C64::new(-2.0 * w.re, 1.0 - 2.0 * w.im);
        for (k, (kappa, c, g, _)) in dynamic.inputs.iter().enumerate() {
            let b1 = (kappa + C64::new(0.0, 1.0) * w * *c) * g[0];
            let expected: [C64; NDOF] =
                std::array::from_fn(|i| if i == 0 { b1 / slope } else { C64::new(0.0, 0.0) });
            for i in 0..NDOF {
                let err = (pole.residue[k][i] - expected[i]).norm();
                assert!(
                    err <= 1e-14 * expected[0].norm(),
                    "input {k}, coordinate {i}: {:?}",
                    pole.residue[k]
                );
            }
        }
    }

    #[test]
    fn the_weightings_terms_kept_across_days_are_the_ones_a_day_takes_afresh() {
        // One store of the weightings' terms across rollers and operations, as a sweep's
        // thread keeps it, against a fresh store every day: the same bits. The speeds
        // come from a few (so that most delays are kept) and from a spread (so that the
        // store fills past KEPT_DELAYS and starts again).
        let mut rng = Lcg::new(8191);
        let mut kept = WeightingTerms::default();
        let (mut days, mut delays) = (0, Vec::new());
        for k in 0..scaled(60) {
            // The reference wheelbase, so that rollers share delays.
            let mut p = *rational_roller(&mut rng, k % 2 == 1).params();
            (p.l5, p.l7) = (Params::REFERENCE.l5, Params::REFERENCE.l7);
            let Ok(model) = Model::new(p) else { continue };
            let Ok(modes) = crate::modes::modes(&model) else { continue };
            let ops: Vec<Operation> = (0..3)
                .map(|i| {
                    let op = crate::exposure::tests::random_operation(&mut rng);
                    let speed = if i == 0 { [4.0, 5.0, 11.0][k % 3] / 3.6 } else { op.speed };
                    Operation { waviness: 2.0, speed, ..op }
                })
                .collect();
            let h_s = model.params().h_s;
            let fresh = day(&model, &ops, h_s, &modes, &mut WeightingTerms::default());
            let again = day(&model, &ops, h_s, &modes, &mut kept);
            let bits = |d: &Option<Vec<[f64; PER_OP]>>| {
                d.as_ref().map(|d| d.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>())
            };
            assert_eq!(bits(&fresh), bits(&again), "roller {k}");
            days += usize::from(fresh.is_some());
            delays.extend(
                ops.iter().map(|op| (op.speed.to_bits(), op.direction == Direction::DrumFirst)),
            );
        }
        delays.sort_unstable();
        delays.dedup();
        assert!(days * 10 >= scaled(60) * 7, "{days} days in closed form");
        assert!(
            delays.len() > KEPT_DELAYS,
            "{} delays: the store never started again",
            delays.len()
        );
    }

    #[test]
    fn the_closed_form_equals_the_adaptive_quadrature() {
        // Random rollers, viscous and with rational laws, under random operations at
        // waviness 2 (both directions): every mean square equal to the adaptive 7-15
        // quadrature of the same integrand to 1e-12 (the modes as break points), within
        // 1e-9 relative (5.5e-11 at worst at 10x scale when written). At most one day in
        // ten refused (29 of 400 at 10x: rollers with a pole near the real axis or two
        // poles close together).
        let mut rng = Lcg::new(4099);
        let (mut worst, mut refused) = (0.0f64, 0);
        let n = scaled(40);
        for k in 0..n {
            let model = rational_roller(&mut rng, k % 2 == 1);
            let h_s = model.params().h_s;
            let all = crate::modes::modes(&model).unwrap();
            let modes: Vec<f64> = all.iter().map(|m| m.natural_hz).collect();
            let ops: Vec<Operation> = (0..3)
                .map(|_| Operation {
                    waviness: 2.0,
                    ..crate::exposure::tests::random_operation(&mut rng)
                })
                .collect();
            let Some(closed) = day(&model, &ops, h_s, &all, &mut WeightingTerms::default()) else {
                refused += 1;
                continue;
            };
            let mut breaks = vec![BAND_HZ.0];
            breaks.extend(modes.iter().copied().filter(|&f| f > BAND_HZ.0 && f < BAND_HZ.1));
            breaks.push(BAND_HZ.1);
            breaks.sort_by(f64::total_cmp);
            for (op, c) in ops.iter().zip(&closed) {
                let q = integrate(|f| day_psd(&model, op, h_s, f), &breaks, 1e-12);
                for m in 0..PER_OP {
                    let err = (c[m] - q[m]).abs() / q[m];
                    worst = worst.max(err);
                    assert!(err < 1e-9, "roller {k}, component {m}: {} against {}", c[m], q[m]);
                }
            }
        }
        eprintln!("worst {worst:.2e}, refused {refused} of {n}");
        assert!(refused * 10 <= n, "{refused} of {n} days refused");
    }
}
