//! The sweep's FRF kernel: H and dH/dw at [`LANES`] frequencies at once.
//!
//! The 5x5 complex systems of `LANES` frequencies are stored as structure of
//! arrays (`re[i][j][lane]`), so that every arithmetic step is one loop over the
//! lanes that the compiler turns into vector instructions. The symmetric systems
//! are factorised as `L D L^T` without pivoting, guarded: a lane with a small
//! pivot is solved again with partial pivoting. [`transfer_batch`]
//! compiles the kernel for the best instruction set the CPU has (AVX2+FMA when
//! present, through `pulp`'s runtime dispatch; SSE2 otherwise).
//!
//! [`crate::frf::transfer_with_slope`] (one frequency) and [`crate::frf::transfer`]
//! (faer) are the routes it is tested against.

use crate::frf::{Transfer, transfer_with_slope};
use crate::model::{Input, Model, NDOF};
use num_complex::Complex64 as C64;

/// Frequencies solved per call.
pub const LANES: usize = 8;

/// Floating-point operations per frequency point of the kernel (a multiply-add
/// counts 2, a division 1), counted from the code below: assembly of the lower
/// triangle 45; `L D L^T` 280 (pivot tests 30, reciprocals 30, multipliers 60, 20
/// complex multiply-subtracts 160); each of the two solves 190 (20 multiply-subtracts,
/// 5 complex products); right-hand sides 130. The speed limit of the kernel on a
/// core is this count over its peak rate (AVX2 with two FMA units: 16 per cycle).
pub const FLOPS_PER_POINT: f64 = 835.0;

/// One real number per lane.
type V = [f64; LANES];

#[inline(always)]
fn map2(a: &V, b: &V, f: impl Fn(f64, f64) -> f64) -> V {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        out[l] = f(a[l], b[l]);
    }
    out
}

/// `a b + c`, fused where the kernel is compiled for FMA.
#[inline(always)]
fn fma<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Complex multiply-subtract per lane: `(xr + j xi) -= (ar + j ai)(br + j bi)`.
#[inline(always)]
fn cmsub<const FMA: bool>(xr: &mut V, xi: &mut V, ar: &V, ai: &V, br: &V, bi: &V) {
    for l in 0..LANES {
        xr[l] = fma::<FMA>(ai[l], bi[l], fma::<FMA>(-ar[l], br[l], xr[l]));
        xi[l] = fma::<FMA>(-ai[l], br[l], fma::<FMA>(-ar[l], bi[l], xi[l]));
    }
}

/// Pivot threshold of [`Ldl`]: a lane whose pivot is smaller than this fraction of
/// the largest entry below it in its column is handed to the pivoted solver.
/// Multipliers stay below 1 / `PIVOT_RATIO` = 10, so the growth of the
/// factorisation, and its error, stay bounded (at most ~1e4 eps, typically ~eps).
pub const PIVOT_RATIO: f64 = 0.1;

/// `A = L D L^T` of `LANES` complex symmetric 5x5 matrices, without pivoting.
struct Ldl {
    /// The lower triangle: L's multipliers below the diagonal, D on it.
    re: [[V; NDOF]; NDOF],
    im: [[V; NDOF]; NDOF],
    /// Reciprocal of D.
    inv_re: [V; NDOF],
    inv_im: [V; NDOF],
}

impl Ldl {
    /// Factorises in place (`re`, `im` hold the lower triangle of A on entry). Returns,
    /// per lane, whether every pivot passed the [`PIVOT_RATIO`] test.
    #[inline(always)]
    fn factor<const FMA: bool>(&mut self) -> [bool; LANES] {
        let (re, im) = (&mut self.re, &mut self.im);
        let mut ok = [true; LANES];
        for k in 0..NDOF {
            let mut col_max = [0.0; LANES];
            for i in k + 1..NDOF {
                let m = map2(&re[i][k], &im[i][k], |r, i| r * r + i * i);
                col_max = map2(&col_max, &m, f64::max);
            }
            for l in 0..LANES {
                let (r, i) = (re[k][k][l], im[k][k][l]);
                let d2 = r * r + i * i;
                ok[l] &= d2 >= PIVOT_RATIO * PIVOT_RATIO * col_max[l];
                let inv = 1.0 / d2;
                self.inv_re[k][l] = r * inv;
                self.inv_im[k][l] = -i * inv;
            }
            // t_i = a_ik (= l_ik d_k) before scaling, then l_ik = t_i / d_k.
            let mut tr = [[0.0; LANES]; NDOF];
            let mut ti = [[0.0; LANES]; NDOF];
            for i in k + 1..NDOF {
                tr[i] = re[i][k];
                ti[i] = im[i][k];
                for l in 0..LANES {
                    let (ar, ai) = (tr[i][l], ti[i][l]);
                    let (vr, vi) = (self.inv_re[k][l], self.inv_im[k][l]);
                    re[i][k][l] = fma::<FMA>(ar, vr, -ai * vi);
                    im[i][k][l] = fma::<FMA>(ar, vi, ai * vr);
                }
            }
            for i in k + 1..NDOF {
                for j in k + 1..=i {
                    let (lr, li) = (re[i][k], im[i][k]);
                    cmsub::<FMA>(&mut re[i][j], &mut im[i][j], &lr, &li, &tr[j], &ti[j]);
                }
            }
        }
        ok
    }

    /// Solves `A x = b` in every lane, in place.
    #[inline(always)]
    fn solve<const FMA: bool>(&self, br: &mut [V; NDOF], bi: &mut [V; NDOF]) {
        for i in 1..NDOF {
            for j in 0..i {
                let (xj, yj) = (br[j], bi[j]);
                cmsub::<FMA>(&mut br[i], &mut bi[i], &self.re[i][j], &self.im[i][j], &xj, &yj);
            }
        }
        for i in 0..NDOF {
            for l in 0..LANES {
                let (r, m) = (br[i][l], bi[i][l]);
                let (vr, vi) = (self.inv_re[i][l], self.inv_im[i][l]);
                br[i][l] = fma::<FMA>(r, vr, -m * vi);
                bi[i][l] = fma::<FMA>(r, vi, m * vr);
            }
        }
        for i in (0..NDOF).rev() {
            for j in i + 1..NDOF {
                let (xj, yj) = (br[j], bi[j]);
                cmsub::<FMA>(&mut br[i], &mut bi[i], &self.re[j][i], &self.im[j][i], &xj, &yj);
            }
        }
    }
}

/// H and dH/dw at `LANES` frequencies, structure of arrays (`h_re[coordinate][lane]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    /// Circular frequencies, rad/s.
    pub omega: [f64; LANES],
    /// Re H.
    pub h_re: [[f64; LANES]; NDOF],
    /// Im H.
    pub h_im: [[f64; LANES]; NDOF],
    /// Re dH/dw.
    pub dh_re: [[f64; LANES]; NDOF],
    /// Im dH/dw.
    pub dh_im: [[f64; LANES]; NDOF],
}

impl Batch {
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
    pub fn acc(&self, i: usize, l: usize) -> (f64, f64) {
        let (w, hr, hi) = (self.omega[l], self.h_re[i][l], self.h_im[i][l]);
        let mag = (hr * hr + hi * hi).sqrt();
        let dot = hr * self.dh_re[i][l] + hi * self.dh_im[i][l];
        let slope = if mag > 0.0 { 2.0 * w * mag + w * w * dot / mag } else { 0.0 };
        (w * w * mag, slope)
    }
}

/// H and dH/dw of `input` at `LANES` circular frequencies (rad/s): the same
/// equations as [`crate::frf::transfer_with_slope`], solved for all lanes at once.
#[inline(always)]
fn kernel<const FMA: bool>(model: &Model, input: Input, omega: &V) -> (Batch, [bool; LANES]) {
    let iv = model.input(input);
    let zero = [[[0.0; LANES]; NDOF]; NDOF];
    let mut lu = Ldl { re: zero, im: zero, inv_re: zero[0], inv_im: zero[0] };
    for i in 0..NDOF {
        for j in 0..=i {
            let (k, c) = (model.stiffness[i][j], model.damping[i][j]);
            let m = if i == j { model.mass[i] } else { 0.0 };
            for l in 0..LANES {
                let w = omega[l];
                lu.re[i][j][l] = fma::<FMA>(-w * w, m, k);
                lu.im[i][j][l] = w * c;
            }
        }
    }
    let ok = lu.factor::<FMA>();
    let mut out = Batch {
        omega: *omega,
        h_re: std::array::from_fn(|i| [iv.k[i]; LANES]),
        h_im: std::array::from_fn(|i| omega.map(|w| w * iv.c[i])),
        dh_re: zero[0],
        dh_im: zero[0],
    };
    lu.solve::<FMA>(&mut out.h_re, &mut out.h_im);
    // A H' = b' - A' H, with A' = -2 w M + j C and b' = j c.
    let (hr, hi) = (&out.h_re, &out.h_im);
    for i in 0..NDOF {
        for l in 0..LANES {
            let two_wm = 2.0 * omega[l] * model.mass[i];
            out.dh_re[i][l] = two_wm * hr[i][l];
            out.dh_im[i][l] = fma::<FMA>(two_wm, hi[i][l], iv.c[i]);
        }
        for j in 0..NDOF {
            let c = model.damping[i][j];
            for l in 0..LANES {
                // -= j c H_j
                out.dh_re[i][l] = fma::<FMA>(c, hi[j][l], out.dh_re[i][l]);
                out.dh_im[i][l] = fma::<FMA>(-c, hr[j][l], out.dh_im[i][l]);
            }
        }
    }
    lu.solve::<FMA>(&mut out.dh_re, &mut out.dh_im);
    (out, ok)
}

/// H and dH/dw of `input` at `LANES` circular frequencies (rad/s), compiled for
/// AVX2 and FMA when the CPU has them (detected at run time), plain SSE2 otherwise.
///
/// The systems are factorised as `L D L^T` without pivoting; a lane whose pivots
/// fail the [`PIVOT_RATIO`] test (rare: near a lightly damped sub-system's own
/// resonance) is solved again by the pivoted [`crate::frf::transfer_with_slope`].
pub fn transfer_batch(model: &Model, input: Input, omega: &[f64; LANES]) -> Batch {
    let (mut batch, ok) = dispatch(model, input, omega);
    for l in (0..LANES).filter(|&l| !ok[l]) {
        let t = transfer_with_slope(model, input, omega[l]);
        for i in 0..NDOF {
            (batch.h_re[i][l], batch.h_im[i][l]) = (t.h[i].re, t.h[i].im);
            (batch.dh_re[i][l], batch.dh_im[i][l]) = (t.dh[i].re, t.dh[i].im);
        }
    }
    batch
}

fn dispatch(model: &Model, input: Input, omega: &V) -> (Batch, [bool; LANES]) {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return pulp::Simd::vectorize(simd, Kernel { model, input, omega });
    }
    kernel::<false>(model, input, omega)
}

/// The kernel as a `pulp` operation: `with_simd` is inlined into a function compiled
/// with AVX2 and FMA, and [`kernel`] into it.
#[cfg(target_arch = "x86_64")]
struct Kernel<'a> {
    model: &'a Model,
    input: Input,
    omega: &'a V,
}

#[cfg(target_arch = "x86_64")]
impl pulp::WithSimd for Kernel<'_> {
    type Output = (Batch, [bool; LANES]);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        kernel::<true>(self.model, self.input, self.omega)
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
    use crate::testing::{Lcg, assert_close, random_params};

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
}
