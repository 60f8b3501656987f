//! Element laws (docs/model.md section 11): the complex dynamic stiffness of an
//! element, `kappa(w) = k (1 + j eta) + k (r - 1) s^a / (1 + s^a) + j w c`, with
//! `s^a = (f / fz)^a e^{j a pi / 2}` and `f = w / (2 pi)`: structural loss, a
//! (fractional) Zener term and the viscous dashpot.

use num_complex::Complex64 as C64;

/// The frequency-dependent part of an element's law: everything but `k` and `c`.
#[derive(Clone, Copy, Debug)]
pub struct Law {
    /// Structural loss factor `eta` (-).
    eta: f64,
    /// High-frequency over static stiffness `r` (-); 1 means no Zener term.
    r: f64,
    /// Transition frequency `fz` of the Zener term, Hz.
    fz_hz: f64,
    /// Fractional order `a` of the Zener term (1: the classical standard solid).
    a: f64,
    /// `e^{j a pi / 2}`, the phase of `s^a`, computed once.
    phase: C64,
}

impl Law {
    /// The defaults of docs/model.md section 11: `kappa = k + j w c`, a spring and a
    /// dashpot.
    pub const VISCOUS: Law =
        Law { eta: 0.0, r: 1.0, fz_hz: 10.0, a: 1.0, phase: C64 { re: 0.0, im: 1.0 } };

    /// The law of loss factor `eta`, stiffness ratio `r`, transition frequency `fz_hz`
    /// and fractional order `a` (not validated: see [`crate::Params::validate`]).
    pub fn new(eta: f64, r: f64, fz_hz: f64, a: f64) -> Self {
        let (sin, cos) = (a * std::f64::consts::FRAC_PI_2).sin_cos();
        Self { eta, r, fz_hz, a, phase: C64::new(cos, sin) }
    }

    /// A structural loss `eta` and nothing else (the seat's and the tire's law).
    pub fn structural(eta: f64) -> Self {
        Self { eta, ..Self::VISCOUS }
    }

    /// The structural loss factor `eta`.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    /// The high-frequency over static stiffness ratio `r`.
    pub fn r(&self) -> f64 {
        self.r
    }

    /// The Zener term's transition frequency `fz`, Hz.
    pub fn fz_hz(&self) -> f64 {
        self.fz_hz
    }

    /// The Zener term's fractional order `a`.
    pub fn a(&self) -> f64 {
        self.a
    }

    /// Whether the law is a spring and a dashpot (`eta = 0`, `r = 1`; `fz` and `a`
    /// then do not enter).
    #[allow(
        clippy::float_cmp,
        reason = "exactly the defaults, which must give sections 2-10 bit for bit"
    )]
    pub fn is_viscous(&self) -> bool {
        self.eta == 0.0 && self.r == 1.0
    }

    /// `kappa(w) / k` without the viscous term, and its derivative in w (rad/s):
    /// `(1 + j eta) + (r - 1) z / (1 + z)` with `z = s^a`, whose derivative is
    /// `(r - 1) a z / (w (1 + z)^2)` (`dz/dw = a z / w`). At `w = 0` the ratio is
    /// `1 + j eta` and the derivative is taken as 0 (it is infinite for `a < 1`,
    /// `j (r - 1) / (2 pi fz)` for `a = 1`); no band starts at 0.
    #[allow(clippy::float_cmp, reason = "r = 1 exactly is the law without a Zener term")]
    pub fn ratio(&self, omega: f64) -> (C64, C64) {
        let structural = C64::new(1.0, self.eta);
        if self.r == 1.0 || omega <= 0.0 {
            return (structural, C64::new(0.0, 0.0));
        }
        let z = self.s_pow_a(omega);
        let inv = (C64::new(1.0, 0.0) + z).inv();
        let term = z * inv;
        let slope = term * inv * (self.a / omega);
        (structural + (self.r - 1.0) * term, (self.r - 1.0) * slope)
    }

    /// `s^a = (f / fz)^a e^{j a pi / 2}` at `omega` rad/s (`a = 1`: `j f / fz` exactly).
    #[allow(clippy::float_cmp, reason = "a = 1 exactly has the closed form j f / fz")]
    pub fn s_pow_a(&self, omega: f64) -> C64 {
        let x = omega / (2.0 * std::f64::consts::PI * self.fz_hz);
        if self.a == 1.0 {
            return C64::new(0.0, x);
        }
        x.powf(self.a) * self.phase
    }

    /// The dynamic stiffness `kappa(w)` of an element of static stiffness `k` and
    /// viscous damping `c` under this law, and `d kappa / d w`.
    pub fn kappa(&self, k: f64, c: f64, omega: f64) -> (C64, C64) {
        let (ratio, slope) = self.ratio(omega);
        (k * ratio + C64::new(0.0, omega * c), k * slope + C64::new(0.0, c))
    }
}

/// `kappa` and `d kappa / d w` at `L` frequencies, real and imaginary parts.
pub type KappaLanes<const L: usize> = ([f64; L], [f64; L], [f64; L], [f64; L]);

impl Law {
    /// [`Law::kappa`] at the `L` frequencies `omega` (rad/s, > 0), structure of arrays,
    /// for the batched kernel: the branches on the law outside the loops over the
    /// lanes, `powf` only for a fractional order.
    #[inline(always)]
    #[allow(clippy::float_cmp, reason = "r = 1 and a = 1 exactly are the closed forms")]
    pub fn kappa_lanes<const L: usize>(&self, k: f64, c: f64, omega: &[f64; L]) -> KappaLanes<L> {
        let mut kr = [k; L];
        let mut ki: [f64; L] = std::array::from_fn(|l| k * self.eta + omega[l] * c);
        let (mut dkr, mut dki) = ([0.0; L], [c; L]);
        if self.r == 1.0 {
            return (kr, ki, dkr, dki);
        }
        let wz = 2.0 * std::f64::consts::PI * self.fz_hz;
        // z = s^a; T = z / (1 + z); T' = a T / (w (1 + z)).
        let (mut zr, mut zi) = ([0.0; L], [0.0; L]);
        if self.a == 1.0 {
            for l in 0..L {
                zi[l] = omega[l] / wz;
            }
        } else {
            // x^a as exp(a ln x): a relative error of a few eps |ln x|, a third of powf's
            // time.
            for l in 0..L {
                let m = (self.a * (omega[l] / wz).ln()).exp();
                (zr[l], zi[l]) = (m * self.phase.re, m * self.phase.im);
            }
        }
        let scale = k * (self.r - 1.0);
        for l in 0..L {
            let (dr, di) = (1.0 + zr[l], zi[l]);
            let n = 1.0 / (dr * dr + di * di);
            let (ir, ii) = (dr * n, -di * n);
            let (tr, ti) = (zr[l] * ir - zi[l] * ii, zr[l] * ii + zi[l] * ir);
            let f = self.a / omega[l];
            let (sr, si) = ((tr * ir - ti * ii) * f, (tr * ii + ti * ir) * f);
            kr[l] += scale * tr;
            ki[l] += scale * ti;
            dkr[l] = scale * sr;
            dki[l] += scale * si;
        }
        (kr, ki, dkr, dki)
    }
}

impl PartialEq for Law {
    /// The same parameters (`phase` follows from `a`).
    fn eq(&self, other: &Self) -> bool {
        (self.eta, self.r, self.fz_hz, self.a) == (other.eta, other.r, other.fz_hz, other.a)
    }
}

impl Default for Law {
    fn default() -> Self {
        Self::VISCOUS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, assert_rel};
    use std::f64::consts::PI;

    fn w(f: f64) -> f64 {
        2.0 * PI * f
    }

    #[test]
    fn the_viscous_law_is_a_spring_and_a_dashpot() {
        // kappa = k + j w c to the last bit: the defaults must reproduce sections 2-10.
        for f in [0.0, 0.1, 3.0, 28.0, 60.0] {
            let (kappa, slope) = Law::VISCOUS.kappa(1.3e5, 3.0e3, w(f));
            assert_eq!(kappa.re.to_bits(), 1.3e5f64.to_bits());
            assert_eq!(kappa.im.to_bits(), (w(f) * 3.0e3).to_bits());
            assert_eq!((slope.re.to_bits(), slope.im.to_bits()), (0, 3.0e3f64.to_bits()));
        }
    }

    #[test]
    fn the_zener_term_has_its_static_and_high_frequency_limits() {
        // kappa(0) = k (1 + j eta); well above fz, kappa -> k (r + j eta): the Zener term
        // tends to k (r - 1), the structural term stays k (1 + j eta). Where |s^a| is
        // 1e-6 (or 1e6) the term differs from its limit by (r - 1) 1e-6 at most:
        // tolerance 1e-6 of k, for every order a.
        for a in [1.0, 0.5, 0.3] {
            let law = Law::new(0.2, 1.4, 12.0, a);
            let (low, _) = law.kappa(1.0, 0.0, w(12.0 * 1e-6f64.powf(1.0 / a)));
            assert_close((low - C64::new(1.0, 0.2)).norm(), 0.0, 1e-6, "static limit");
            let (high, _) = law.kappa(1.0, 0.0, w(12.0 * 1e6f64.powf(1.0 / a)));
            assert_close((high - C64::new(1.4, 0.2)).norm(), 0.0, 1e-6, "high-frequency limit");
        }
    }

    #[test]
    fn the_standard_solid_has_its_loss_maximum_at_fz_over_sqrt_r() {
        // For a = 1 and eta = 0: Im kappa / Re kappa = (r - 1) x / (1 + r x^2) with
        // x = f / fz, maximal at x = 1 / sqrt(r) with value (r - 1) / (2 sqrt(r))
        // (closed form). Found by a dense scan: tolerance 1e-3 relative on the
        // frequency (scan spacing 1e-4 in log f), 1e-8 on the value (flat maximum).
        for r in [1.2, 1.4, 3.0, 10.0] {
            let law = Law::new(0.0, r, 8.0, 1.0);
            let loss = |f: f64| {
                let (k, _) = law.kappa(1.0, 0.0, w(f));
                k.im / k.re
            };
            let (f_best, best) = (0..40001)
                .map(|i| 8.0 * 10f64.powf(-2.0 + 4.0 * f64::from(i) / 40000.0))
                .map(|f| (f, loss(f)))
                .fold((0.0, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
            assert_rel(f_best, 8.0 / r.sqrt(), 1e-3, "frequency of the loss maximum");
            assert_rel(best, (r - 1.0) / (2.0 * r.sqrt()), 1e-8, "loss maximum");
            assert_rel(loss(8.0 / r.sqrt()), (r - 1.0) / (2.0 * r.sqrt()), 1e-12, "at fz/sqrt r");
        }
    }

    #[test]
    fn the_fractional_term_has_the_phase_a_pi_over_2() {
        // s^a with s = j f / fz: against num-complex's principal power of the complex
        // number j f / fz (through its polar form, an independent route), whose
        // argument is a pi / 2 at every frequency: 1e-14 relative.
        for a in [0.3, 0.5, 0.77, 1.0] {
            let law = Law::new(0.0, 2.0, 5.0, a);
            for f in [0.01, 1.0, 5.0, 60.0] {
                let z = law.s_pow_a(w(f));
                let reference = C64::new(0.0, f / 5.0).powf(a);
                assert_close((z - reference).norm(), 0.0, 1e-14 * reference.norm(), "s^a");
                assert_close(reference.im.atan2(reference.re), a * PI / 2.0, 1e-14, "phase");
            }
        }
    }

    #[test]
    fn the_lanes_agree_with_one_frequency_at_a_time() {
        // The batched form against Law::kappa, for the three branches (no Zener term,
        // a = 1, fractional, whose x^a is exp(a ln x) against powf): the same formula
        // in another arrangement, 1e-14 relative.
        let omega: [f64; 8] = std::array::from_fn(|l| w(0.3 * 2.5f64.powi(l as i32)));
        for law in
            [Law::structural(0.2), Law::new(0.1, 1.4, 9.0, 1.0), Law::new(0.3, 3.0, 4.0, 0.4)]
        {
            let (kr, ki, dkr, dki) = law.kappa_lanes(2e5, 900.0, &omega);
            for l in 0..8 {
                let (kappa, slope) = law.kappa(2e5, 900.0, omega[l]);
                let (k, d) = (C64::new(kr[l], ki[l]), C64::new(dkr[l], dki[l]));
                assert_close((k - kappa).norm(), 0.0, 1e-14 * kappa.norm(), "kappa");
                assert_close((d - slope).norm(), 0.0, 1e-14 * slope.norm().max(900.0), "slope");
            }
        }
    }

    #[test]
    fn the_slope_is_the_derivative() {
        // d kappa / d w against central differences of kappa, h = 1e-5 w: truncation
        // (h^2 |kappa'''|) and round-off (eps |kappa| / h) both below 1e-8 relative.
        for law in [
            Law::new(0.25, 1.3, 9.0, 1.0),
            Law::new(0.1, 3.0, 2.0, 0.3),
            Law::new(0.0, 10.0, 30.0, 0.6),
        ] {
            for f in [0.2, 2.0, 9.0, 35.0] {
                let (wc, h) = (w(f), 1e-5 * w(f));
                let (_, slope) = law.kappa(2e5, 800.0, wc);
                let (up, _) = law.kappa(2e5, 800.0, wc + h);
                let (dn, _) = law.kappa(2e5, 800.0, wc - h);
                let fd = (up - dn) / (2.0 * h);
                assert_close((slope - fd).norm(), 0.0, 1e-8 * fd.norm().max(800.0), "slope");
            }
        }
    }
}
