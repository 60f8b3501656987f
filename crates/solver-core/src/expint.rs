//! The exponential integral of a complex argument, scaled: `G(z) = e^z E1(z)`, with
//! `E1(z) = integral from z to infinity of e^-t / t dt` on its principal branch (cut
//! along the negative real axis). The day in closed form ([`crate::residues`]) needs it
//! for the contacts' interference: the integral of `e^{j t w} / (w - p)` over a band
//! is `e^{j t p}` times a difference of `E1`, and `e^{j t p} E1(z)` is `e^{j t w} G(z)`,
//! bounded where `E1` alone overflows.
//!
//! Three expansions, each where it is accurate to a few units of round-off (the
//! regions of Zhang and Jin's `E1Z`, Computation of Special Functions, 1996, with an
//! asymptotic series next to the cut for large arguments):
//! - `|z| < 2`, `|z| < 5` in the left half plane, or `|z| < 40` in the wedge
//!   `Re z < -2 |Im z|` next to the cut: the power series `E1 = -gamma - ln z - sum
//!   (-z)^n / (n n!)`, whose terms there cancel by a factor of at most about 200 (at
//!   `|z|` near 5 beside the imaginary axis; further out on the positive real axis
//!   they would cancel more: the continued fraction takes over);
//! - `|z| >= 40` in that wedge, where the continued fraction converges slowly: the
//!   asymptotic series `G ~ sum (-1)^n n! / z^(n+1)`, cut at its smallest term, below
//!   `e^-|z|` of the sum;
//! - elsewhere: the continued fraction `G = 1 / (z + 1 - 1 / (z + 3 - 4 / (z + 5 -
//!   ...)))` by the modified Lentz method, from a few levels far out to a few hundred
//!   at `|z|` near 5 beside the wedge. [`scaled_e1_all`] takes
//!   those [`LANES`] at a time, in the lanes of the sweep's instruction set.

use num_complex::Complex64 as C64;

use crate::batch::{LANES, LaneOp, on_isa};
use crate::isa::Isa;

/// Euler's constant.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// Below this modulus the power series in the left half plane.
const SERIES_BELOW: f64 = 5.0;

/// From this modulus on the asymptotic series, in the wedge next to the cut.
const ASYMPTOTIC_FROM: f64 = 40.0;

/// A series has converged when its last term is below this fraction of its sum.
const EPS: f64 = 1e-17;

/// The continued fraction has converged when its last factor is within this of 1 (in
/// squares: 2.2e-16, one unit of round-off, squared).
const CF_EPS_SQUARED: f64 = 4.9e-32;

/// Terms or levels at most (the continued fraction takes up to a few hundred next to
/// the wedge at `|z|` near 5; the others far fewer).
const MAX_TERMS: usize = 5000;

/// A tiny number guarding the continued fraction's divisions (Lentz).
const TINY: f64 = 1e-150;

/// Which expansion [`scaled_e1`] takes at `z`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Region {
    Series,
    Asymptotic,
    Fraction,
}

fn region(z: C64) -> Region {
    let r2 = z.norm_sqr();
    let in_wedge = z.re < -2.0 * z.im.abs();
    let below = |r: f64| r2 < r * r;
    if below(2.0) || (z.re < 0.0 && below(SERIES_BELOW)) || (in_wedge && below(ASYMPTOTIC_FROM)) {
        Region::Series
    } else if in_wedge {
        Region::Asymptotic
    } else {
        Region::Fraction
    }
}

/// `G(z) = e^z E1(z)`, principal branch. On the cut itself (`Re z < 0`) the value above
/// it for `Im z = +0`, below it for `-0`.
pub fn scaled_e1(z: C64) -> C64 {
    match region(z) {
        Region::Series => z.exp() * series(z),
        Region::Asymptotic => asymptotic(z),
        Region::Fraction => continued_fraction(z),
    }
}

/// [`scaled_e1`] at every point of `z`, into `out` (as long), the same bits: the
/// continued fractions [`LANES`] at a time in lockstep, compiled for `isa`, each lane
/// left as it is once it has converged. The lanes wait for their slowest, so they are
/// filled in the order of [`pace`], points that take about as many levels together.
pub fn scaled_e1_all(isa: Isa, z: &[C64], out: &mut [C64]) {
    // The continued fractions' points, by pace (a counting sort).
    let mut count = [0usize; PACES + 1];
    let mut paces = Vec::with_capacity(z.len());
    for (k, &zk) in z.iter().enumerate() {
        match region(zk) {
            Region::Series => out[k] = zk.exp() * series(zk),
            Region::Asymptotic => out[k] = asymptotic(zk),
            Region::Fraction => {
                let p = pace(zk);
                count[p + 1] += 1;
                paces.push((p, k));
            }
        }
    }
    for p in 0..PACES {
        count[p + 1] += count[p];
    }
    let mut order = vec![0usize; paces.len()];
    for &(p, k) in &paces {
        order[count[p]] = k;
        count[p] += 1;
    }
    for chunk in order.chunks(LANES) {
        // The unused lanes of the last chunk repeat its last point: they converge with
        // it.
        let lanes: [C64; LANES] = std::array::from_fn(|l| z[chunk[l.min(chunk.len() - 1)]]);
        let g = on_isa(isa, FractionLanes { z: &lanes });
        for (&k, g) in chunk.iter().zip(g) {
            out[k] = g;
        }
    }
}

/// How many classes [`pace`] sorts into.
const PACES: usize = 12;

/// A class of how many levels the continued fraction takes at `z`, from the slowest
/// (0) to the fastest (`PACES - 1`): by `|z|`, a class per factor `sqrt 2`, halved in
/// the left half plane, where it converges about as slowly as at half the modulus on
/// the right (some 50 levels at `|z|` near 5 there, a few above 100). The class is the
/// binary exponent of `|z|^2 / 16`, read off its bits.
fn pace(z: C64) -> usize {
    let r2 = if z.re < 0.0 { 0.25 * z.norm_sqr() } else { z.norm_sqr() };
    let exponent = (r2.to_bits() >> 52) as i64 - 1023 - 4;
    exponent.clamp(0, PACES as i64 - 1) as usize
}

/// `E1(z) = -gamma - ln z - sum over n >= 1 of (-z)^n / (n n!)`.
fn series(z: C64) -> C64 {
    let mut sum = C64::new(0.0, 0.0);
    let mut power = C64::new(1.0, 0.0);
    for n in 1..MAX_TERMS {
        power *= -z / n as f64;
        let term = power / n as f64;
        sum += term;
        if term.norm_sqr() <= EPS * EPS * sum.norm_sqr() {
            break;
        }
    }
    -EULER_GAMMA - z.ln() - sum
}

/// `G ~ sum over n >= 0 of (-1)^n n! / z^(n+1)`, up to its smallest term.
fn asymptotic(z: C64) -> C64 {
    let inv = z.inv();
    let mut term = inv;
    let mut sum = term;
    let mut last = term.norm_sqr();
    for n in 1..MAX_TERMS {
        let next = -term * inv * n as f64;
        let size = next.norm_sqr();
        if size > last {
            break;
        }
        term = next;
        sum += term;
        last = size;
        if size <= EPS * EPS * sum.norm_sqr() {
            break;
        }
    }
    sum
}

/// `G = 1 / (b_0 + a_1 / (b_1 + a_2 / (b_2 + ...)))`, `b_n = z + 2n + 1`, `a_n = -n^2`,
/// by the modified Lentz method.
fn continued_fraction(z: C64) -> C64 {
    // A reciprocal with one division: conj(x) / |x|^2.
    let inv = |x: C64| x.conj() * (1.0 / x.norm_sqr());
    let mut b = z + 1.0;
    let mut c = C64::new(1.0 / TINY, 0.0);
    let mut d = inv(b);
    let mut h = d;
    for n in 1..MAX_TERMS {
        let a = -((n * n) as f64);
        b += 2.0;
        d = a * d + b;
        if d.norm_sqr() < TINY * TINY {
            d = C64::new(TINY, 0.0);
        }
        d = inv(d);
        c = b + a * inv(c);
        if c.norm_sqr() < TINY * TINY {
            c = C64::new(TINY, 0.0);
        }
        let delta = c * d;
        h *= delta;
        if (delta - 1.0).norm_sqr() <= CF_EPS_SQUARED {
            break;
        }
    }
    h
}

/// [`continued_fraction`] at [`LANES`] points, operation for operation as it is written
/// there (no fused multiply-add), so that each lane's bits are its.
struct FractionLanes<'a> {
    z: &'a [C64; LANES],
}

impl LaneOp for FractionLanes<'_> {
    type Output = [C64; LANES];

    #[inline(always)]
    fn run<const FMA: bool>(self) -> [C64; LANES] {
        const L: usize = LANES;
        let (mut br, bi): ([f64; L], [f64; L]) =
            (std::array::from_fn(|l| self.z[l].re + 1.0), std::array::from_fn(|l| self.z[l].im));
        let (mut cr, mut ci) = ([1.0 / TINY; L], [0.0; L]);
        let (mut dr, mut di) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            let s = 1.0 / (br[l] * br[l] + bi[l] * bi[l]);
            (dr[l], di[l]) = (br[l] * s, -bi[l] * s);
        }
        let (mut hr, mut hi) = (dr, di);
        let mut done = [false; L];
        for n in 1..MAX_TERMS {
            let a = -((n * n) as f64);
            for l in 0..L {
                br[l] += 2.0;
                let (mut xr, mut xi) = (a * dr[l] + br[l], a * di[l] + bi[l]);
                if xr * xr + xi * xi < TINY * TINY {
                    (xr, xi) = (TINY, 0.0);
                }
                let s = 1.0 / (xr * xr + xi * xi);
                (dr[l], di[l]) = (xr * s, -xi * s);
                let s = 1.0 / (cr[l] * cr[l] + ci[l] * ci[l]);
                let (mut yr, mut yi) = (br[l] + a * (cr[l] * s), bi[l] + a * (-ci[l] * s));
                if yr * yr + yi * yi < TINY * TINY {
                    (yr, yi) = (TINY, 0.0);
                }
                (cr[l], ci[l]) = (yr, yi);
                let (er, ei) = (yr * dr[l] - yi * di[l], yr * di[l] + yi * dr[l]);
                if !done[l] {
                    (hr[l], hi[l]) = (hr[l] * er - hi[l] * ei, hr[l] * ei + hi[l] * er);
                    done[l] = (er - 1.0) * (er - 1.0) + ei * ei <= CF_EPS_SQUARED;
                }
            }
            if done.iter().all(|&d| d) {
                break;
            }
        }
        std::array::from_fn(|l| C64::new(hr[l], hi[l]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scaled_exponential_integral_equals_mpmath() {
        // 345 points from 1e-3 to 5e3 in modulus, all arguments but the cut's, by
        // mpmath at 40 digits (scripts/expint_reference.py), the borders of the three
        // regions and the wedges next to the cut among them: within 2e-14 relative
        // (6.5e-15 at worst when written).
        let text = include_str!("expint_reference.txt");
        let mut worst = (0.0, C64::new(0.0, 0.0));
        for line in text.lines() {
            let v: Vec<f64> = line.split_whitespace().map(|s| s.parse().unwrap()).collect();
            let (z, want) = (C64::new(v[0], v[1]), C64::new(v[2], v[3]));
            let err = (scaled_e1(z) - want).norm() / want.norm();
            if err > worst.0 {
                worst = (err, z);
            }
        }
        assert!(worst.0 < 2e-14, "worst relative error {:.2e} at z = {}", worst.0, worst.1);
    }

    #[test]
    fn the_lanes_give_the_points_own_bits() {
        // scaled_e1_all on every instruction set this CPU has, against scaled_e1 point by
        // point: bit for bit, with the lanes filled by points of every region and of
        // every speed of convergence, and a last chunk only partly filled.
        let z: Vec<C64> =
            (0..61).map(|k| C64::from_polar(0.5 + 1.7 * k as f64, 0.41 * k as f64)).collect();
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            let mut out = vec![C64::new(0.0, 0.0); z.len()];
            scaled_e1_all(isa, &z, &mut out);
            for (z, g) in z.iter().zip(&out) {
                let want = scaled_e1(*z);
                assert!(
                    g.re.to_bits() == want.re.to_bits() && g.im.to_bits() == want.im.to_bits(),
                    "{isa:?} at {z}: {g} against {want}"
                );
            }
        }
    }

    #[test]
    fn the_derivative_is_that_of_e1() {
        // d/dz E1 = -e^-z / z, so G' = G - 1 / z: central differences of step 1e-5 |z|
        // against it, within 1e-8 relative, on both sides of every region's border.
        for &(r, a) in
            &[(0.7, 2.0), (4.99, 1.0), (5.01, 1.0), (20.0, 2.6), (39.9, 0.5), (40.1, 0.5)]
        {
            let z = C64::from_polar(r, a);
            let h = 1e-5 * r;
            let slope = (scaled_e1(z + h) - scaled_e1(z - h)) / (2.0 * h);
            let want = scaled_e1(z) - z.inv();
            assert!((slope - want).norm() < 1e-8 * want.norm(), "{slope} against {want} at {z}");
        }
    }
}
