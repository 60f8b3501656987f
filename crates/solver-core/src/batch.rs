//! The sweep's FRF kernel: H and dH/dw at [`LANES`] frequencies at once.
//!
//! The 5x5 complex systems of `LANES` frequencies are stored as structure of
//! arrays (`re[i][j][lane]`), so that every arithmetic step is one loop over the
//! lanes that the compiler turns into vector instructions. The symmetric systems
//! are factorised as `L D L^T` without pivoting, guarded: a lane with a small
//! pivot is solved again with partial pivoting. [`transfer_batch`]
//! compiles the kernel for the best instruction set the CPU has (AVX-512 or
//! AVX2, with FMA, when present, through `pulp`'s runtime dispatch; SSE2
//! otherwise). Every instruction set the CPU has is tested against the same
//! one-frequency routes.
//!
//! [`crate::frf::transfer_with_slope`] (one frequency) and [`crate::frf::transfer`]
//! (faer) are the routes it is tested against.

use crate::frf::{Transfer, transfer_with_slope};
use crate::isa::Isa;
use crate::model::{Input, Model, NDOF};
use num_complex::Complex64 as C64;

/// Frequencies solved per call.
pub const LANES: usize = 8;

/// Floating-point operations per frequency point of the kernel (a multiply-add
/// counts 2, a division 1), counted from the code below: assembly of the lower
/// triangle 45; `L D L^T` 280 (pivot tests 30, reciprocals 30, multipliers 60, 20
/// complex multiply-subtracts 160); each of the two solves 190 (20 multiply-subtracts,
/// 5 complex products); right-hand sides 130. The speed limit of the kernel on a
/// core is this count over the multiply-add rate the core sustains (`cabsweep bench` measures it).
pub const FLOPS_PER_POINT: f64 = 835.0;

#[inline(always)]
fn map2<const L: usize>(a: &[f64; L], b: &[f64; L], f: impl Fn(f64, f64) -> f64) -> [f64; L] {
    let mut out = [0.0; L];
    for l in 0..L {
        out[l] = f(a[l], b[l]);
    }
    out
}

/// `[f(0), .., f(4)]`, written out: unlike `std::array::from_fn` (a loop with a drop
/// guard), each row is computed and stored once, with nothing zeroed before.
#[inline(always)]
pub(crate) fn rows<T>(f: impl Fn(usize) -> T) -> [T; NDOF] {
    const _: () = assert!(NDOF == 5);
    [f(0), f(1), f(2), f(3), f(4)]
}

/// `a b + c`, fused where the kernel is compiled for FMA.
#[inline(always)]
pub(crate) fn fma<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Complex multiply-subtract per lane: `(xr + j xi) -= (ar + j ai)(br + j bi)`.
#[inline(always)]
fn cmsub<const FMA: bool, const L: usize>(
    xr: &mut [f64; L],
    xi: &mut [f64; L],
    ar: &[f64; L],
    ai: &[f64; L],
    br: &[f64; L],
    bi: &[f64; L],
) {
    for l in 0..L {
        xr[l] = fma::<FMA>(ai[l], bi[l], fma::<FMA>(-ar[l], br[l], xr[l]));
        xi[l] = fma::<FMA>(-ai[l], br[l], fma::<FMA>(-ar[l], bi[l], xi[l]));
    }
}

/// Pivot threshold of [`Ldl`]: a lane whose pivot is smaller than this fraction of
/// the largest entry below it in its column is handed to the pivoted solver.
/// Multipliers stay below 1 / `PIVOT_RATIO` = 10, so the growth of the
/// factorisation, and its error, stay bounded (at most ~1e4 eps, typically ~eps).
pub const PIVOT_RATIO: f64 = 0.1;

/// The entries `(i, j)`, `j <= i`, of a complex symmetric matrix in every lane, for
/// [`Ldl::lower`]. A trait with `#[inline(always)]` methods rather than closures: a
/// large closure is not inlined into the kernel's vector function, and is then compiled
/// for the baseline, its fused multiply-adds calls into libm.
pub(crate) trait Entries<const L: usize> {
    /// Re `a_ij` per lane.
    fn re(&self, i: usize, j: usize) -> [f64; L];
    /// Im `a_ij` per lane.
    fn im(&self, i: usize, j: usize) -> [f64; L];
}

/// `A = L D L^T` of `L` complex symmetric 5x5 matrices, without pivoting.
pub(crate) struct Ldl<const L: usize> {
    /// On entry, A's lower triangle (the rest is not read). Factorised: L's
    /// multipliers below the diagonal, the reciprocal of D on it, and above it the
    /// unscaled column entries `t_ij = l_ij d_j` at `[j][i]`, which later columns need.
    pub(crate) re: [[[f64; L]; NDOF]; NDOF],
    pub(crate) im: [[[f64; L]; NDOF]; NDOF],
}

impl<const L: usize> Ldl<L> {
    /// A's lower triangle from `a`; the upper triangle, written by [`Ldl::factor`],
    /// starts at zero. Each entry is computed where it is stored, with nothing zeroed
    /// first.
    #[inline(always)]
    pub(crate) fn lower(a: &impl Entries<L>) -> Self {
        const _: () = assert!(NDOF == 5);
        let z = [0.0; L];
        macro_rules! tri {
            ($part:ident) => {
                [
                    [a.$part(0, 0), z, z, z, z],
                    [a.$part(1, 0), a.$part(1, 1), z, z, z],
                    [a.$part(2, 0), a.$part(2, 1), a.$part(2, 2), z, z],
                    [a.$part(3, 0), a.$part(3, 1), a.$part(3, 2), a.$part(3, 3), z],
                    [a.$part(4, 0), a.$part(4, 1), a.$part(4, 2), a.$part(4, 3), a.$part(4, 4)],
                ]
            };
        }
        Ldl { re: tri!(re), im: tri!(im) }
    }

    /// Factorises in place, column by column (left-looking): column `j` of the
    /// Schur complement is `a_ij - sum_{k<j} l_ik t_jk`, summed in registers over `k`
    /// in ascending order: the operations, in the order, of eliminating one column
    /// after another, with one load and one store of each entry. Returns, per lane,
    /// whether every pivot passed the [`PIVOT_RATIO`] test.
    #[inline(always)]
    pub(crate) fn factor<const FMA: bool>(&mut self) -> [bool; L] {
        let (re, im) = (&mut self.re, &mut self.im);
        let mut ok = [true; L];
        for j in 0..NDOF {
            let mut col_max = [0.0; L];
            for i in j..NDOF {
                let (mut vr, mut vi) = (re[i][j], im[i][j]);
                for k in 0..j {
                    cmsub::<FMA, L>(&mut vr, &mut vi, &re[i][k], &im[i][k], &re[k][j], &im[k][j]);
                }
                if i > j {
                    let m = map2(&vr, &vi, |r, i| r * r + i * i);
                    col_max = map2(&col_max, &m, f64::max);
                    // t_ij, for the columns to come.
                    (re[j][i], im[j][i]) = (vr, vi);
                }
                (re[i][j], im[i][j]) = (vr, vi);
            }
            let (mut inv_re, mut inv_im) = ([0.0; L], [0.0; L]);
            for l in 0..L {
                let (r, i) = (re[j][j][l], im[j][j][l]);
                let d2 = r * r + i * i;
                ok[l] &= d2 >= PIVOT_RATIO * PIVOT_RATIO * col_max[l];
                let inv = 1.0 / d2;
                (inv_re[l], inv_im[l]) = (r * inv, -i * inv);
            }
            (re[j][j], im[j][j]) = (inv_re, inv_im);
            // l_ij = t_ij / d_j.
            for i in j + 1..NDOF {
                for l in 0..L {
                    let (ar, ai) = (re[i][j][l], im[i][j][l]);
                    let (vr, vi) = (inv_re[l], inv_im[l]);
                    re[i][j][l] = fma::<FMA>(ar, vr, -ai * vi);
                    im[i][j][l] = fma::<FMA>(ar, vi, ai * vr);
                }
            }
        }
        ok
    }

    /// Solves `A x = b` in every lane, in place.
    #[inline(always)]
    pub(crate) fn solve<const FMA: bool>(
        &self,
        br: &mut [[f64; L]; NDOF],
        bi: &mut [[f64; L]; NDOF],
    ) {
        for i in 1..NDOF {
            for j in 0..i {
                let (xj, yj) = (br[j], bi[j]);
                cmsub::<FMA, L>(&mut br[i], &mut bi[i], &self.re[i][j], &self.im[i][j], &xj, &yj);
            }
        }
        for i in 0..NDOF {
            for l in 0..L {
                let (r, m) = (br[i][l], bi[i][l]);
                let (vr, vi) = (self.re[i][i][l], self.im[i][i][l]);
                br[i][l] = fma::<FMA>(r, vr, -m * vi);
                bi[i][l] = fma::<FMA>(r, vi, m * vr);
            }
        }
        for i in (0..NDOF).rev() {
            for j in i + 1..NDOF {
                let (xj, yj) = (br[j], bi[j]);
                cmsub::<FMA, L>(&mut br[i], &mut bi[i], &self.re[j][i], &self.im[j][i], &xj, &yj);
            }
        }
    }
}

/// H and dH/dw at `L` frequencies, structure of arrays (`h_re[coordinate][lane]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Batch<const L: usize = LANES> {
    /// Circular frequencies, rad/s.
    pub omega: [f64; L],
    /// Re H.
    pub h_re: [[f64; L]; NDOF],
    /// Im H.
    pub h_im: [[f64; L]; NDOF],
    /// Re dH/dw.
    pub dh_re: [[f64; L]; NDOF],
    /// Im dH/dw.
    pub dh_im: [[f64; L]; NDOF],
    /// Per lane, whether it failed the pivot test and was solved again by the pivoted
    /// LU ([`transfer_batch`]; [`transfer_batch_on`] only marks the lanes that failed).
    pub redone: [bool; L],
}

impl<const L: usize> Batch<L> {
    /// Lane `l` as a [`Transfer`].
    pub fn transfer(&self, l: usize) -> Transfer {
        Transfer {
            omega: self.omega[l],
            h: std::array::from_fn(|i| C64::new(self.h_re[i][l], self.h_im[i][l])),
            dh: std::array::from_fn(|i| C64::new(self.dh_re[i][l], self.dh_im[i][l])),
        }
    }

    /// The acceleration per unit input `w^2 |H_i|` of coordinate `i` at lane `l`, and
    /// its derivative in w, `2 w |H| + w^2 Re(conj(H) H') / |H|` (0 where H = 0):
    /// [`Transfer::acc`] and [`Transfer::acc_slope`] without building the `Transfer`.
    #[inline(always)]
    pub fn acc(&self, i: usize, l: usize) -> (f64, f64) {
        let (w, hr, hi) = (self.omega[l], self.h_re[i][l], self.h_im[i][l]);
        let mag = (hr * hr + hi * hi).sqrt();
        let dot = hr * self.dh_re[i][l] + hi * self.dh_im[i][l];
        // Computed on every lane and then selected, so that a loop over lanes needs no
        // branch and the compiler turns it into vector instructions.
        let slope = 2.0 * w * mag + w * w * dot / mag;
        (w * w * mag, if mag > 0.0 { slope } else { 0.0 })
    }
}

/// H and dH/dw of `input` at `LANES` circular frequencies (rad/s): the same
/// equations as [`crate::frf::transfer_with_slope`], solved for all lanes at once.
#[inline(always)]
fn kernel<const FMA: bool, const L: usize>(
    model: &Model,
    input: Input,
    omega: &[f64; L],
) -> Batch<L> {
    if model.frequency_dependent {
        return kernel_laws::<FMA, L>(model, input, omega);
    }
    let iv = model.input(input);
    let mut lu = viscous_lanes::<FMA, L>(model, omega);
    let ok = lu.factor::<FMA>();
    let (h_re, h_im) = viscous_rhs(model, input, omega);
    let mut out = Batch {
        omega: *omega,
        h_re,
        h_im,
        dh_re: [[0.0; L]; NDOF],
        dh_im: [[0.0; L]; NDOF],
        redone: ok.map(|ok| !ok),
    };
    lu.solve::<FMA>(&mut out.h_re, &mut out.h_im);
    // A H' = b' - A' H, with A' = -2 w M + j C and b' = j c.
    let (hr, hi) = (&out.h_re, &out.h_im);
    for i in 0..NDOF {
        // Accumulated in registers, then stored once.
        let (mut re, mut im) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            let two_wm = 2.0 * omega[l] * model.mass[i];
            re[l] = two_wm * hr[i][l];
            im[l] = fma::<FMA>(two_wm, hi[i][l], iv.c[i]);
        }
        for j in 0..NDOF {
            let c = model.damping[i][j];
            for l in 0..L {
                // -= j c H_j
                re[l] = fma::<FMA>(c, hi[j][l], re[l]);
                im[l] = fma::<FMA>(-c, hr[j][l], im[l]);
            }
        }
        (out.dh_re[i], out.dh_im[i]) = (re, im);
    }
    lu.solve::<FMA>(&mut out.dh_re, &mut out.dh_im);
    out
}

/// [`kernel`] for a model with element laws (docs/model.md section 11): `A(w) = -w^2 M
/// + sum_e kappa_e(w) g_e^T g_e`, `b = kappa_in(w) g_in^T`, and `A H' = b' - A' H` with
/// `A' = -2 w M + sum_e kappa_e'(w) g_e^T g_e`, `b' = kappa_in'(w) g_in^T`.
#[inline(always)]
fn kernel_laws<const FMA: bool, const L: usize>(
    model: &Model,
    input: Input,
    omega: &[f64; L],
) -> Batch<L> {
    let (mut lu, [kr, ki, dkr, dki]) = law_lanes::<FMA, L>(model, omega);
    let ok = lu.factor::<FMA>();
    let e_in = model.input_index(input);
    let g_in = model.elements[e_in].g;
    let mut out = Batch {
        omega: *omega,
        h_re: scaled(&kr[e_in], &g_in),
        h_im: scaled(&ki[e_in], &g_in),
        dh_re: scaled(&dkr[e_in], &g_in),
        dh_im: scaled(&dki[e_in], &g_in),
        redone: ok.map(|ok| !ok),
    };
    lu.solve::<FMA>(&mut out.h_re, &mut out.h_im);
    // b' - A' H = kappa_in' g_in + 2 w M H - sum_e kappa_e' g_e (g_e . H).
    let (hr, hi) = (&out.h_re, &out.h_im);
    for i in 0..NDOF {
        for l in 0..L {
            let two_wm = 2.0 * omega[l] * model.mass[i];
            out.dh_re[i][l] = fma::<FMA>(two_wm, hr[i][l], out.dh_re[i][l]);
            out.dh_im[i][l] = fma::<FMA>(two_wm, hi[i][l], out.dh_im[i][l]);
        }
    }
    for (e, el) in model.elements.iter().enumerate() {
        let (mut gr, mut gi) = ([0.0; L], [0.0; L]);
        for i in 0..NDOF {
            for l in 0..L {
                gr[l] = fma::<FMA>(el.g[i], hr[i][l], gr[l]);
                gi[l] = fma::<FMA>(el.g[i], hi[i][l], gi[l]);
            }
        }
        // t = kappa_e' (g_e . H), then dh -= t g_e.
        let (mut tr, mut ti) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            tr[l] = fma::<FMA>(-dki[e][l], gi[l], dkr[e][l] * gr[l]);
            ti[l] = fma::<FMA>(dki[e][l], gr[l], dkr[e][l] * gi[l]);
        }
        for i in 0..NDOF {
            for l in 0..L {
                out.dh_re[i][l] = fma::<FMA>(-el.g[i], tr[l], out.dh_re[i][l]);
                out.dh_im[i][l] = fma::<FMA>(-el.g[i], ti[l], out.dh_im[i][l]);
            }
        }
    }
    lu.solve::<FMA>(&mut out.dh_re, &mut out.dh_im);
    out
}

/// The right-hand side `b = k_in + j w c_in` of `input` in every lane, for a model
/// without element laws.
#[inline(always)]
fn viscous_rhs<const L: usize>(model: &Model, input: Input, omega: &[f64; L]) -> Lanes<L> {
    let iv = model.input(input);
    (rows(|i| [iv.k[i]; L]), rows(|i| omega.map(|w| w * iv.c[i])))
}

/// `kappa g_i` per coordinate `i` and lane, for one part (re or im) of `kappa` per
/// lane: the right-hand side `b = kappa_in g_in` with element laws, and its slope.
#[inline(always)]
fn scaled<const L: usize>(kappa: &[f64; L], g: &[f64; NDOF]) -> [[f64; L]; NDOF] {
    rows(|i| kappa.map(|k| k * g[i]))
}

/// The lower triangle of `A(w) = K - w^2 M + j w C` in every lane, unfactored.
#[inline(always)]
fn viscous_lanes<const FMA: bool, const L: usize>(model: &Model, omega: &[f64; L]) -> Ldl<L> {
    Ldl::lower(&Viscous::<FMA, L> { model, omega })
}

/// The entries of `K - w^2 M + j w C`.
struct Viscous<'a, const FMA: bool, const L: usize> {
    model: &'a Model,
    omega: &'a [f64; L],
}

impl<const FMA: bool, const L: usize> Entries<L> for Viscous<'_, FMA, L> {
    #[inline(always)]
    fn re(&self, i: usize, j: usize) -> [f64; L] {
        let m = if i == j { self.model.mass[i] } else { 0.0 };
        let mut a = [0.0; L];
        for l in 0..L {
            let w = self.omega[l];
            a[l] = fma::<FMA>(-w * w, m, self.model.stiffness[i][j]);
        }
        a
    }

    #[inline(always)]
    fn im(&self, i: usize, j: usize) -> [f64; L] {
        let mut a = [0.0; L];
        for l in 0..L {
            a[l] = self.omega[l] * self.model.damping[i][j];
        }
        a
    }
}

/// `kappa_e` (re, im) and `kappa_e'` (re, im) per element and lane.
type ElementLanes<const L: usize> = [[[f64; L]; 5]; 4];

/// The lower triangle of `A(w) = -w^2 M + sum_e kappa_e(w) g_e^T g_e` in every lane,
/// unfactored, and the elements' `kappa_e`, `kappa_e'` it was built from.
#[inline(always)]
fn law_lanes<const FMA: bool, const L: usize>(
    model: &Model,
    omega: &[f64; L],
) -> (Ldl<L>, ElementLanes<L>) {
    let mut k = [[[0.0; L]; 5]; 4];
    for (e, el) in model.elements.iter().enumerate() {
        (k[0][e], k[1][e], k[2][e], k[3][e]) = el.law.kappa_lanes(el.k, el.c, omega);
    }
    let (kr, ki) = (&k[0], &k[1]);
    let lu = Ldl::lower(&Laws::<FMA, L> { model, omega, kr, ki });
    (lu, k)
}

/// The entries of `-w^2 M + sum_e kappa_e g_e^T g_e`.
struct Laws<'a, const FMA: bool, const L: usize> {
    model: &'a Model,
    omega: &'a [f64; L],
    /// Re and Im `kappa_e` per element and lane.
    kr: &'a [[f64; L]; 5],
    ki: &'a [[f64; L]; 5],
}

impl<const FMA: bool, const L: usize> Laws<'_, FMA, L> {
    /// `acc + sum_e kappa_e g_ei g_ej`, over the elements that reach `(i, j)`, in
    /// element order.
    #[inline(always)]
    fn sum(&self, kappa: &[[f64; L]; 5], i: usize, j: usize, mut acc: [f64; L]) -> [f64; L] {
        for (e, el) in self.model.elements.iter().enumerate() {
            let g = el.g[i] * el.g[j];
            if g == 0.0 {
                continue;
            }
            for l in 0..L {
                acc[l] = fma::<FMA>(kappa[e][l], g, acc[l]);
            }
        }
        acc
    }
}

impl<const FMA: bool, const L: usize> Entries<L> for Laws<'_, FMA, L> {
    #[inline(always)]
    fn re(&self, i: usize, j: usize) -> [f64; L] {
        let m = if i == j { self.model.mass[i] } else { 0.0 };
        let mut acc = [0.0; L];
        for l in 0..L {
            acc[l] = -self.omega[l] * self.omega[l] * m;
        }
        self.sum(self.kr, i, j, acc)
    }

    #[inline(always)]
    fn im(&self, i: usize, j: usize) -> [f64; L] {
        self.sum(self.ki, i, j, [0.0; L])
    }
}

/// A complex vector per lane: `(re, im)`, each `[coordinate][lane]`.
pub type Lanes<const L: usize> = ([[f64; L]; NDOF], [[f64; L]; NDOF]);

/// H of the drum and of the tire input at `L` frequencies (no slopes): one `L D L^T`
/// of `A(w)`, two right-hand sides; the profile transfer of docs/model.md section 12
/// is built from them. `[drum, tire]`, each `(re, im)` per coordinate and lane.
pub struct Inputs<const L: usize = LANES> {
    /// Circular frequencies, rad/s.
    pub omega: [f64; L],
    /// H of the drum input, then of the tire input.
    pub h: [Lanes<L>; 2],
    /// Per lane, whether it failed the pivot test and was solved again by the pivoted
    /// LU.
    pub redone: [bool; L],
}

#[inline(always)]
fn inputs_kernel<const FMA: bool, const L: usize>(model: &Model, omega: &[f64; L]) -> Inputs<L> {
    let (mut lu, h) = if model.frequency_dependent {
        let (lu, [kr, ki, _, _]) = law_lanes::<FMA, L>(model, omega);
        let rhs = |input: Input| {
            let e = model.input_index(input);
            let g = model.elements[e].g;
            (scaled(&kr[e], &g), scaled(&ki[e], &g))
        };
        (lu, [rhs(Input::Drum), rhs(Input::Road)])
    } else {
        let rhs = |input: Input| viscous_rhs(model, input, omega);
        (viscous_lanes::<FMA, L>(model, omega), [rhs(Input::Drum), rhs(Input::Road)])
    };
    let ok = lu.factor::<FMA>();
    let mut out = Inputs { omega: *omega, h, redone: ok.map(|ok| !ok) };
    for (re, im) in &mut out.h {
        lu.solve::<FMA>(re, im);
    }
    out
}

/// The [`inputs_kernel`] as a [`LaneOp`].
#[derive(Clone, Copy)]
struct InputsKernel<'a, const L: usize> {
    model: &'a Model,
    omega: &'a [f64; L],
}

impl<const L: usize> LaneOp for InputsKernel<'_, L> {
    type Output = Inputs<L>;

    #[inline(always)]
    fn run<const FMA: bool>(self) -> Self::Output {
        inputs_kernel::<FMA, L>(self.model, self.omega)
    }
}

/// H of the drum and the tire input at `L` circular frequencies (rad/s), on the best
/// instruction set, a lane that fails the pivot test solved again by the pivoted
/// [`crate::frf::Lu5`]: what [`crate::frf::transfers`] gives, for the lanes at once.
pub fn inputs_batch<const L: usize>(model: &Model, omega: &[f64; L]) -> Inputs<L> {
    let mut b = on_isa(model.isa(), InputsKernel { model, omega });
    inputs_fallback(model, &mut b);
    b
}

/// [`inputs_batch`] compiled for `isa` (`None` when this CPU lacks it), with the
/// pivoted fallback.
pub fn inputs_batch_on<const L: usize>(
    isa: Isa,
    model: &Model,
    omega: &[f64; L],
) -> Option<Inputs<L>> {
    run_on(isa, InputsKernel { model, omega }).map(|mut b| {
        inputs_fallback(model, &mut b);
        b
    })
}

/// Solves the lanes that failed the pivot test (marked `redone`) again by the pivoted
/// LU.
fn inputs_fallback<const L: usize>(model: &Model, b: &mut Inputs<L>) {
    for l in (0..L).filter(|&l| b.redone[l]) {
        let w = b.omega[l];
        let lu = crate::frf::Lu5::factor(model.dynamic_stiffness(w));
        for (k, input) in [Input::Drum, Input::Road].into_iter().enumerate() {
            let h = lu.solve(model.input_at(input, w).0);
            for i in 0..NDOF {
                (b.h[k].0[i][l], b.h[k].1[i][l]) = (h[i].re, h[i].im);
            }
        }
    }
}

/// H and dH/dw of `input` at `LANES` circular frequencies (rad/s), compiled for the
/// model's instruction set ([`Model::isa`]: AVX-512 or AVX2, with FMA, when the CPU
/// has them, plain SSE2 otherwise).
///
/// The systems are factorised as `L D L^T` without pivoting; a lane whose pivots
/// fail the [`PIVOT_RATIO`] test (rare: near a lightly damped sub-system's own
/// resonance) is solved again by the pivoted [`crate::frf::transfer_with_slope`].
pub fn transfer_batch<const L: usize>(model: &Model, input: Input, omega: &[f64; L]) -> Batch<L> {
    let mut batch = on_isa(model.isa(), Kernel { model, input, omega });
    redo_failed(model, input, omega, &mut batch);
    batch
}

/// The lanes of `batch` that failed the pivot test, solved again by the pivoted LU.
#[inline(always)]
fn redo_failed<const L: usize>(
    model: &Model,
    input: Input,
    omega: &[f64; L],
    batch: &mut Batch<L>,
) {
    for l in (0..L).filter(|&l| batch.redone[l]) {
        let t = transfer_with_slope(model, input, omega[l]);
        for i in 0..NDOF {
            (batch.h_re[i][l], batch.h_im[i][l]) = (t.h[i].re, t.h[i].im);
            (batch.dh_re[i][l], batch.dh_im[i][l]) = (t.dh[i].re, t.dh[i].im);
        }
    }
}

/// A computation on a batch of [`transfer_batch`], run by [`transfer_batch_then`] in
/// the function that computed the batch (compiled for the CPU's instruction set), so
/// that the batch (1.4 KB at 8 lanes) is never copied out of it. `run` must be
/// `#[inline(always)]`, as [`LaneOp::run`].
pub(crate) trait OnBatch<const L: usize> {
    /// What the computation returns.
    type Output;
    /// The computation, with fused multiply-adds where `FMA`.
    fn run<const FMA: bool>(self, batch: &Batch<L>) -> Self::Output;
}

/// `then` on [`transfer_batch`] of `omega`, both in one function compiled for the best
/// the model's instruction set ([`on_isa`]).
pub(crate) fn transfer_batch_then<const L: usize, T: OnBatch<L>>(
    model: &Model,
    input: Input,
    omega: &[f64; L],
    then: T,
) -> T::Output {
    on_isa(model.isa(), KernelThen { kernel: Kernel { model, input, omega }, then })
}

/// [`transfer_batch_then`] as a [`LaneOp`].
struct KernelThen<'a, const L: usize, T> {
    kernel: Kernel<'a, L>,
    then: T,
}

impl<const L: usize, T: OnBatch<L>> LaneOp for KernelThen<'_, L, T> {
    type Output = T::Output;

    #[inline(always)]
    fn run<const FMA: bool>(self) -> T::Output {
        let Kernel { model, input, omega } = self.kernel;
        let mut batch = kernel::<FMA, L>(model, input, omega);
        redo_failed(model, input, omega, &mut batch);
        self.then.run::<FMA>(&batch)
    }
}

/// A computation over lanes, compiled once per instruction set: `run::<true>` inside
/// functions built for AVX-512 and for AVX2 (both with FMA), `run::<false>` for the
/// target's baseline.
/// `run` must be `#[inline(always)]`, so that its body is compiled with the
/// caller's instruction set.
pub(crate) trait LaneOp {
    /// What the computation returns.
    type Output;
    /// The computation, with fused multiply-adds where `FMA`.
    fn run<const FMA: bool>(self) -> Self::Output;
}

/// `op` compiled for `isa`, or `None` when this CPU lacks it.
pub(crate) fn run_on<O: LaneOp>(isa: Isa, op: O) -> Option<O::Output> {
    match isa {
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => pulp::x86::V4::try_new().map(|simd| pulp::Simd::vectorize(simd, OnSimd(op))),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => pulp::x86::V3::try_new().map(|simd| pulp::Simd::vectorize(simd, OnSimd(op))),
        #[cfg(not(target_arch = "x86_64"))]
        Isa::Avx512 | Isa::Avx2 => None,
        Isa::Baseline => Some(op.run::<false>()),
    }
}

/// `op` on `isa`, which the caller took from a [`Model`] (only ever an instruction
/// set this CPU has: [`Model::on`]).
pub(crate) fn on_isa<O: LaneOp>(isa: Isa, op: O) -> O::Output {
    run_on(isa, op).expect("a model's instruction set is one this CPU has")
}

/// A [`LaneOp`] as a `pulp` operation: `with_simd` is inlined into a function compiled
/// with the instruction set of `pulp`'s `S` (AVX-512 or AVX2, with FMA), and `run`
/// into it.
#[cfg(target_arch = "x86_64")]
struct OnSimd<O>(O);

#[cfg(target_arch = "x86_64")]
impl<O: LaneOp> pulp::WithSimd for OnSimd<O> {
    type Output = O::Output;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        self.0.run::<true>()
    }
}

/// [`transfer_batch`] compiled for `isa` (`None` when this CPU lacks it), without the
/// pivoted fallback: for benchmarks comparing instruction sets.
pub fn transfer_batch_on<const L: usize>(
    isa: Isa,
    model: &Model,
    input: Input,
    omega: &[f64; L],
) -> Option<Batch<L>> {
    run_on(isa, Kernel { model, input, omega })
}

/// The kernel as a [`LaneOp`].
#[derive(Clone, Copy)]
struct Kernel<'a, const L: usize> {
    model: &'a Model,
    input: Input,
    omega: &'a [f64; L],
}

impl<const L: usize> LaneOp for Kernel<'_, L> {
    type Output = Batch<L>;

    #[inline(always)]
    fn run<const FMA: bool>(self) -> Self::Output {
        kernel::<FMA, L>(self.model, self.input, self.omega)
    }
}

/// [`transfer_batch`] over any number of frequencies (rad/s), appended to `out`;
/// the last batch is padded by repeating its last frequency.
pub fn transfer_many(model: &Model, input: Input, omega: &[f64], out: &mut Vec<Transfer>) {
    for chunk in omega.chunks(LANES) {
        let w: [f64; LANES] = std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
        let b = transfer_batch(model, input, &w);
        out.extend((0..chunk.len()).map(|l| b.transfer(l)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::{omega, transfer, transfer_with_slope};
    use crate::params::Params;
    use crate::testing::{Lcg, assert_close, random_params, with_random_laws};

    #[test]
    fn with_element_laws_every_instruction_set_agrees_with_the_single_frequency_routes() {
        // The kernel with laws (A assembled element by element, b = kappa_in g_in, and
        // A H' = b' - A' H with kappa'), each instruction set chosen explicitly: every
        // lane that passes the pivot test against the one-frequency stack LU (H and
        // dH/dw) and faer (H), 1e-10 relative to |H| and |dH/dw|.
        let mut rng = Lcg::new(44);
        let isas: Vec<Isa> = Isa::ALL.into_iter().filter(|i| i.available()).collect();
        let mut lanes = 0;
        for _ in 0..60 {
            let p = random_params(&mut rng);
            let model = Model::new(with_random_laws(&mut rng, p)).unwrap();
            for input in [Input::Road, Input::Drum] {
                let w: [f64; LANES] = std::array::from_fn(|_| omega(rng.around(3.0, 30.0)));
                for &isa in &isas {
                    let b =
                        run_on(isa, Kernel { model: &model, input, omega: &w }).expect("available");
                    for l in (0..LANES).filter(|&l| !b.redone[l]) {
                        lanes += 1;
                        let (t, one) = (b.transfer(l), transfer_with_slope(&model, input, w[l]));
                        let faer = transfer(&model, input, w[l]);
                        let scale = one.h.iter().map(|z| z.norm()).fold(0.0, f64::max);
                        let dscale = one.dh.iter().map(|z| z.norm()).fold(0.0, f64::max);
                        for i in 0..NDOF {
                            assert_close((t.h[i] - one.h[i]).norm(), 0.0, 1e-10 * scale, "H");
                            assert_close((t.h[i] - faer[i]).norm(), 0.0, 1e-10 * scale, "faer");
                            assert_close((t.dh[i] - one.dh[i]).norm(), 0.0, 1e-10 * dscale, "dH");
                        }
                    }
                }
            }
        }
        assert!(lanes >= 60 * 2 * LANES * isas.len() * 9 / 10, "only {lanes} lanes passed");
    }

    #[test]
    fn batch_agrees_with_the_single_frequency_routes() {
        // Every lane against the one-frequency stack LU (H and dH/dw) and against
        // faer (H), at random rollers and random frequencies: 1e-10 relative to |H|.
        let mut rng = Lcg::new(41);
        for _ in 0..60 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            for input in [Input::Road, Input::Drum] {
                let w: [f64; LANES] = std::array::from_fn(|_| omega(rng.around(3.0, 30.0)));
                let batch = transfer_batch(&model, input, &w);
                for l in 0..LANES {
                    let t = batch.transfer(l);
                    let one = transfer_with_slope(&model, input, w[l]);
                    let faer = transfer(&model, input, w[l]);
                    let scale = one.h.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    let dscale = one.dh.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    for i in 0..NDOF {
                        assert_close((t.h[i] - one.h[i]).norm(), 0.0, 1e-10 * scale, "H");
                        assert_close((t.h[i] - faer[i]).norm(), 0.0, 1e-10 * scale, "H faer");
                        assert_close((t.dh[i] - one.dh[i]).norm(), 0.0, 1e-10 * dscale, "dH");
                    }
                }
            }
        }
    }

    #[test]
    fn narrow_batches_agree_with_the_full_width() {
        // The same frequencies through 2-, 4- and 8-lane batches: the lanes do the same
        // arithmetic, so the results agree to round-off (1e-14 relative to |H|).
        let mut rng = Lcg::new(42);
        for _ in 0..20 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            let w: [f64; LANES] = std::array::from_fn(|_| omega(rng.around(3.0, 30.0)));
            let full = transfer_batch(&model, Input::Road, &w);
            let four = transfer_batch::<4>(&model, Input::Road, &std::array::from_fn(|l| w[l]));
            let two = transfer_batch::<2>(&model, Input::Road, &std::array::from_fn(|l| w[l]));
            for (l, t) in
                (0..4).map(|l| (l, four.transfer(l))).chain((0..2).map(|l| (l, two.transfer(l))))
            {
                let f = full.transfer(l);
                let scale = f.h.iter().chain(&f.dh).map(|z| z.norm()).fold(0.0, f64::max);
                for i in 0..NDOF {
                    assert_close((t.h[i] - f.h[i]).norm(), 0.0, 1e-14 * scale, "H");
                    assert_close((t.dh[i] - f.dh[i]).norm(), 0.0, 1e-14 * scale, "dH");
                }
            }
        }
    }

    #[test]
    fn any_count_of_frequencies_is_solved_in_order() {
        let model = Model::new(Params::REFERENCE).unwrap();
        let w: Vec<f64> = (1..=19).map(|k| omega(0.5 * f64::from(k))).collect();
        let mut out = Vec::new();
        transfer_many(&model, Input::Road, &w, &mut out);
        assert_eq!(out.len(), w.len());
        for (t, &wk) in out.iter().zip(&w) {
            let one = transfer_with_slope(&model, Input::Road, wk);
            assert_close(t.omega, wk, 0.0, "omega");
            assert_close((t.h[0] - one.h[0]).norm(), 0.0, 1e-10 * one.h[0].norm(), "H");
        }
    }

    #[test]
    fn every_instruction_set_agrees_with_the_single_frequency_route() {
        // Each kernel this CPU can run, chosen explicitly (so an AVX2 machine still
        // runs the SSE2 one without FMA): every lane that passes the pivot test against
        // the one-frequency pivoted LU, 1e-10 relative to |H| and |dH/dw|.
        let mut rng = Lcg::new(43);
        let isas: Vec<Isa> = Isa::ALL.into_iter().filter(|i| i.available()).collect();
        assert!(isas.contains(&Isa::Baseline));
        for _ in 0..60 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            let w: [f64; LANES] = std::array::from_fn(|_| omega(rng.around(3.0, 30.0)));
            for &isa in &isas {
                let b = run_on(isa, Kernel { model: &model, input: Input::Road, omega: &w })
                    .expect("available");
                for l in (0..LANES).filter(|&l| !b.redone[l]) {
                    let (t, one) = (b.transfer(l), transfer_with_slope(&model, Input::Road, w[l]));
                    let scale = one.h.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    let dscale = one.dh.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    for i in 0..NDOF {
                        assert_close((t.h[i] - one.h[i]).norm(), 0.0, 1e-10 * scale, "H");
                        assert_close((t.dh[i] - one.dh[i]).norm(), 0.0, 1e-10 * dscale, "dH");
                    }
                }
            }
        }
    }

    #[test]
    fn a_lane_failing_the_pivot_test_is_solved_again_by_the_pivoted_lu() {
        // The seat all but undamped and the frequency at its own resonance on a fixed
        // cab, sqrt(k_s / m_s): the first pivot, k_s - w^2 m_s + j w c_s, is tiny. That
        // lane must fail the pivot test on every instruction set, and transfer_batch
        // must still give the pivoted LU's answer (and faer's) to 1e-10 of |H|.
        let mut p = Params::REFERENCE;
        p.c_s = 1e-9;
        let model = Model::new(p).unwrap();
        let w0 = (p.k_s / p.m_s).sqrt();
        let mut w: [f64; LANES] = std::array::from_fn(|l| omega(1.0 + l as f64));
        w[3] = w0;
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            let b = run_on(isa, Kernel { model: &model, input: Input::Road, omega: &w })
                .expect("available");
            assert!(b.redone[3], "{isa:?}: the pivot at the seat's resonance passed the test");
        }
        let t = transfer_batch(&model, Input::Road, &w).transfer(3);
        let (one, faer) =
            (transfer_with_slope(&model, Input::Road, w0), transfer(&model, Input::Road, w0));
        let scale = one.h.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for i in 0..NDOF {
            assert_close((t.h[i] - one.h[i]).norm(), 0.0, 1e-10 * scale, "H");
            assert_close((t.h[i] - faer[i]).norm(), 0.0, 1e-10 * scale, "H faer");
        }
    }
}
