//! ISO 2631-1:1997 frequency weightings from the analog filters of its Annex A:
//! band limiting (high-pass f1, low-pass f2, Butterworth), the
//! acceleration-velocity transition (f3, f4, Q4) and the upward step (f5, Q5, f6, Q6).
//!
//! Each stage is a ratio of quadratics in the Laplace variable p = j 2 pi f, so the
//! weighting and its logarithmic derivative (needed to refine weighted maxima) are exact.

use num_complex::Complex64 as C64;
use std::f64::consts::{PI, SQRT_2};
use std::ops::{Add, Div, Mul};

/// The filter parameters of one weighting (ISO 2631-1 Table A.2). Frequencies in Hz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighting {
    /// Name of the weighting (`Wk`, `We`).
    pub name: &'static str,
    /// High-pass corner f1.
    pub f1: f64,
    /// Low-pass corner f2.
    pub f2: f64,
    /// Acceleration-velocity transition: f3, f4, Q4.
    pub transition: (f64, f64, f64),
    /// Upward step, if any: f5, Q5, f6, Q6.
    pub step: Option<(f64, f64, f64, f64)>,
    /// The filter stages, computed once from the parameters above.
    stages: [(Quad, Quad, f64); 4],
}

/// Wk: vertical whole-body vibration of a seated person (z axis).
pub const WK: Weighting =
    Weighting::new("Wk", 0.4, 100.0, (12.5, 12.5, 0.63), Some((2.37, 0.91, 3.35, 0.91)));

/// We: rotational vibration of a seated person (pitch, roll, yaw).
pub const WE: Weighting = Weighting::new("We", 0.4, 100.0, (1.0, 1.0, 0.63), None);

/// Wd: horizontal whole-body vibration of a seated person (x and y axes;
/// docs/model.md section 13: f1 0.4, f2 100, f3 = f4 = 2.0 Hz, Q4 0.63, no step).
pub const WD: Weighting = Weighting::new("Wd", 0.4, 100.0, (2.0, 2.0, 0.63), None);

/// A quadratic `c0 + c1 p + c2 p^2`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Quad([f64; 3]);

impl Quad {
    fn at(self, p: C64) -> (C64, C64) {
        let [c0, c1, c2] = self.0;
        (c0 + p * (c1 + p * c2), c1 + 2.0 * c2 * p)
    }

    /// `|q(j w)|^2 = re^2 + im^2` and `|q|^2 d ln |q| / dw = c1 im - 2 c2 w re`, for
    /// `q(j w) = (c0 - c2 w^2) + j c1 w`.
    #[inline(always)]
    fn squared_and_log_slope(self, w: f64) -> (f64, f64) {
        let [c0, c1, c2] = self.0;
        let (re, im) = (c0 - c2 * w * w, c1 * w);
        (re * re + im * im, c1 * im - 2.0 * c2 * w * re)
    }
}

impl Weighting {
    /// A weighting from the filter parameters of ISO 2631-1 Table A.2 (Hz).
    pub const fn new(
        name: &'static str,
        f1: f64,
        f2: f64,
        transition: (f64, f64, f64),
        step: Option<(f64, f64, f64, f64)>,
    ) -> Self {
        let stages = Self::stages_of(f1, f2, transition, step);
        Self { name, f1, f2, transition, step, stages }
    }

    /// The stages as (numerator, denominator, gain) ratios of quadratics in p; the
    /// upward step is the unit stage when the weighting has none.
    const fn stages_of(
        f1: f64,
        f2: f64,
        (f3, f4, q4): (f64, f64, f64),
        step: Option<(f64, f64, f64, f64)>,
    ) -> [(Quad, Quad, f64); 4] {
        const fn w(f: f64) -> f64 {
            2.0 * PI * f
        }
        let (w1, w2, w3, w4) = (w(f1), w(f2), w(f3), w(f4));
        let step = match step {
            // Upward step: (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) (w5/w6)^2.
            Some((f5, q5, f6, q6)) => {
                let (w5, w6) = (w(f5), w(f6));
                (
                    Quad([1.0, 1.0 / (q5 * w5), 1.0 / (w5 * w5)]),
                    Quad([1.0, 1.0 / (q6 * w6), 1.0 / (w6 * w6)]),
                    (w5 / w6) * (w5 / w6),
                )
            }
            None => (Quad([1.0, 0.0, 0.0]), Quad([1.0, 0.0, 0.0]), 1.0),
        };
        [
            // High-pass: 1 / (1 + sqrt2 w1/p + (w1/p)^2) = p^2 / (p^2 + sqrt2 w1 p + w1^2).
            (Quad([0.0, 0.0, 1.0]), Quad([w1 * w1, SQRT_2 * w1, 1.0]), 1.0),
            // Low-pass: 1 / (1 + sqrt2 p/w2 + (p/w2)^2).
            (Quad([1.0, 0.0, 0.0]), Quad([1.0, SQRT_2 / w2, 1.0 / (w2 * w2)]), 1.0),
            // Acceleration-velocity transition: (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2).
            (Quad([1.0, 1.0 / w3, 0.0]), Quad([1.0, 1.0 / (q4 * w4), 1.0 / (w4 * w4)]), 1.0),
            step,
        ]
    }

    /// The stages, computed once by [`Weighting::new`].
    #[inline(always)]
    fn stages(&self) -> [(Quad, Quad, f64); 4] {
        self.stages
    }

    /// The complex weighting W(j 2 pi f) and `d ln W / d f`.
    pub fn response(&self, f_hz: f64) -> (C64, C64) {
        let p = C64::new(0.0, 2.0 * PI * f_hz);
        let dp_df = C64::new(0.0, 2.0 * PI);
        let mut value = C64::new(1.0, 0.0);
        let mut dlog = C64::new(0.0, 0.0);
        for (num, den, gain) in self.stages() {
            let (n, dn) = num.at(p);
            let (d, dd) = den.at(p);
            value *= gain * n / d;
            dlog += (dn / n - dd / d) * dp_df;
        }
        (value, dlog)
    }

    /// |W(f)|.
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.response(f_hz).0.norm()
    }

    /// |W(f)| and `d ln |W| / d f` (1/Hz) from one evaluation, in real arithmetic:
    /// for a quadratic `q(j w) = (c0 - c2 w^2) + j c1 w`, `|q|^2 = re^2 + im^2` and
    /// `d ln |q| / dw = (c1 im - 2 c2 w re) / |q|^2`. (The sweep evaluates this at
    /// every sample; [`Weighting::response`] is the complex route it is tested against.)
    #[inline(always)]
    pub fn magnitude_and_log_slope(&self, f_hz: f64) -> (f64, f64) {
        let ([mag], [slope]) = self.magnitude_and_log_slope_lanes(&[f_hz]);
        (mag, slope)
    }

    /// [`Weighting::magnitude_and_log_slope`] at `L` frequencies (Hz) at once: the same
    /// operations lane by lane, written as loops over the lanes so that the compiler
    /// turns them into vector instructions (the divisions and the square root among them).
    #[inline(always)]
    pub fn magnitude_and_log_slope_lanes<const L: usize>(
        &self,
        f_hz: &[f64; L],
    ) -> ([f64; L], [f64; L]) {
        let mut w = [0.0; L];
        for l in 0..L {
            w[l] = 2.0 * PI * f_hz[l];
        }
        let (mut num2, mut den2, mut dlog_dw, mut gain) = ([1.0; L], [1.0; L], [0.0; L], 1.0);
        for (num, den, g) in self.stages() {
            for l in 0..L {
                let ((n2, dn), (d2, dd)) =
                    (num.squared_and_log_slope(w[l]), den.squared_and_log_slope(w[l]));
                num2[l] *= n2;
                den2[l] *= d2;
                dlog_dw[l] += dn / n2 - dd / d2;
            }
            gain *= g;
        }
        let (mut mag, mut slope) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            mag[l] = gain * (num2[l] / den2[l]).sqrt();
            slope[l] = 2.0 * PI * dlog_dw[l];
        }
        (mag, slope)
    }

    /// |W(f)|^2 in real arithmetic, as [`Weighting::magnitude_and_log_slope`] without
    /// the slope: what the weighted rms integrals evaluate at every node.
    #[inline(always)]
    pub fn squared(&self, f_hz: f64) -> f64 {
        self.squared_of((2.0 * PI * f_hz).powi(2))
    }

    /// W(s) at a complex Laplace variable `s` (rad/s): the stages' product, for the
    /// day in closed form ([`crate::residues`]).
    pub fn at(&self, s: C64) -> C64 {
        self.stages()
            .iter()
            .fold(C64::new(1.0, 0.0), |w, &(num, den, gain)| w * gain * num.at(s).0 / den.at(s).0)
    }

    /// `|W(f)|^2` continued off the real axis: `W(j w) W(-j w)` at a complex `w`
    /// (rad/s), [`Weighting::squared`]'s products at a complex `w^2`.
    pub fn squared_at(&self, w: C64) -> C64 {
        self.squared_of(w * w)
    }

    /// `W(j w) W(-j w)` as a function of `x = w^2`, real or complex: for a quadratic
    /// `q(s) = c0 + c1 s + c2 s^2`, `q(j w) q(-j w) = (c0 - c2 x)^2 + c1^2 x`, the
    /// stages' numerators and denominators multiplied out and divided once.
    #[inline(always)]
    fn squared_of<T>(&self, x: T) -> T
    where
        T: Copy
            + From<f64>
            + Add<f64, Output = T>
            + Mul<f64, Output = T>
            + Add<Output = T>
            + Mul<Output = T>
            + Div<Output = T>,
    {
        let quad = |Quad([c0, c1, c2]): Quad| {
            let re = x * -c2 + c0;
            re * re + x * (c1 * c1)
        };
        let (mut num2, mut den2, mut gain) = (T::from(1.0), T::from(1.0), 1.0);
        for (num, den, g) in self.stages() {
            num2 = num2 * quad(num);
            den2 = den2 * quad(den);
            gain *= g;
        }
        num2 * (gain * gain) / den2
    }

    /// The poles of W(s) (rad/s), each with W's residue there: the roots of the stages'
    /// denominators (two for each stage of a second-order denominator, the unit step
    /// stage none), all simple (no two stages share a pole); the residue at a root `r`
    /// of stage `i` is `g_i N_i(r) / D_i'(r)` times the other stages at `r`.
    pub fn poles(&self) -> Vec<(C64, C64)> {
        let stages = self.stages();
        let mut out = Vec::new();
        for (i, &(num, den, gain)) in stages.iter().enumerate() {
            let [c0, c1, c2] = den.0;
            if c2.abs() == 0.0 {
                continue;
            }
            let root = (C64::new(c1 * c1 - 4.0 * c2 * c0, 0.0)).sqrt();
            for r in [(-c1 + root) / (2.0 * c2), (-c1 - root) / (2.0 * c2)] {
                let others = stages
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .fold(C64::new(1.0, 0.0), |w, (_, &(n, d, g))| w * g * n.at(r).0 / d.at(r).0);
                out.push((r, gain * num.at(r).0 / den.at(r).1 * others));
            }
        }
        out
    }

    /// `d ln |W| / d f` (1/Hz): the real part of `d ln W / d f`.
    pub fn log_slope(&self, f_hz: f64) -> f64 {
        self.response(f_hz).1.re
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, assert_rel};

    #[test]
    fn the_poles_and_residues_sum_to_the_weighting() {
        // Every weighting is proper with simple poles, so W(s) = W(inf) + sum over its
        // poles of residue / (s - pole); W(inf) is 0 (the low-pass stage). At points on
        // and off the imaginary axis, against the stages' product: 1e-12 relative.
        for w in [WK, WD, WE] {
            let poles = w.poles();
            assert_eq!(poles.len(), if w.step.is_some() { 8 } else { 6 }, "{}", w.name);
            for s in [C64::new(0.0, 3.0), C64::new(-2.0, 40.0), C64::new(5.0, -700.0)] {
                let sum: C64 = poles.iter().map(|&(p, r)| r / (s - p)).sum();
                assert_close((sum - w.at(s)).norm(), 0.0, 1e-12 * w.at(s).norm(), w.name);
            }
            // |W|^2 off the real axis against the stages' product at j w and -j w.
            for z in [C64::new(3.0, 0.5), C64::new(-40.0, -7.0), C64::new(600.0, 90.0)] {
                let j = C64::new(0.0, 1.0);
                let product = w.at(j * z) * w.at(-j * z);
                let err = (w.squared_at(z) - product).norm();
                assert_close(err, 0.0, 1e-12 * product.norm(), w.name);
            }
            for f in [0.5, 4.0, 63.0] {
                let s = C64::new(0.0, 2.0 * PI * f);
                assert_rel(w.at(s).norm(), w.magnitude(f), 1e-14, w.name);
                let sq = w.squared_at(C64::new(2.0 * PI * f, 0.0));
                assert_rel(sq.re, w.squared(f), 1e-14, w.name);
                assert_close(sq.im, 0.0, 1e-14 * sq.re, w.name);
            }
        }
    }

    /// ISO 2631-1:1997 Table 3: the nominal one-third-octave band frequencies (Hz) from
    /// 0.1 to 80 Hz and the Wk and We factors x 1000 as printed (3 significant digits,
    /// 4 for values of 1000 and above), kept as text so that each entry carries its own
    /// last printed digit.
    const TABLE_3: [(f64, &str, &str); 30] = [
        (0.1, "31.2", "62.5"),
        (0.125, "48.6", "97.5"),
        (0.16, "79.0", "159"),
        (0.2, "121", "245"),
        (0.25, "182", "368"),
        (0.315, "263", "536"),
        (0.4, "352", "723"),
        (0.5, "418", "862"),
        (0.63, "459", "939"),
        (0.8, "477", "941"),
        (1.0, "482", "880"),
        (1.25, "484", "772"),
        (1.6, "494", "632"),
        (2.0, "531", "512"),
        (2.5, "631", "409"),
        (3.15, "804", "323"),
        (4.0, "967", "253"),
        (5.0, "1039", "202"),
        (6.3, "1054", "160"),
        (8.0, "1036", "125"),
        (10.0, "988", "100"),
        (12.5, "902", "80.1"),
        (16.0, "768", "62.5"),
        (20.0, "636", "50.0"),
        (25.0, "513", "39.9"),
        (31.5, "405", "31.6"),
        (40.0, "314", "24.7"),
        (50.0, "246", "19.4"),
        (63.0, "186", "14.8"),
        (80.0, "132", "10.5"),
    ];

    /// Entries the filters miss by more than the table's rounding: (weighting, nominal
    /// frequency). The filter of Table A.2 gives Wk(1.25 Hz) = 484.55 and
    /// Wk(16 Hz) = 768.70 (x 1000), which print as 485 and 769, not 484 and 768; every
    /// other entry is within 0.48 of its last digit. Either the printed table or the
    /// filter parameters (Table A.2) differ slightly from what the standard computed the
    /// table with; reported, not hidden by a wider tolerance.
    const KNOWN_OFF_BY_ONE_DIGIT: [(&str, f64); 2] = [("Wk", 1.25), ("Wk", 16.0)];

    /// Compares `wt` with column `column` (1 = Wk, 2 = We) of [`TABLE_3`], entry by entry.
    ///
    /// Independent reference: the standard's printed table. The weighting is evaluated at
    /// the nominal band frequency printed in the table (1.25, 1.6, 3.15, 16 Hz, ...), as
    /// the table was computed: at the exact centres 10^(n/10) Hz (1.259, 1.585, 3.162,
    /// 15.85 Hz) the values differ by up to 29 units of the last digit.
    ///
    /// Tolerance per entry: half a unit of its last printed digit (the table's rounding)
    /// plus 0.02 unit (2 % of a unit, room for the standard's own arithmetic; round-off
    /// here is ~1e-13 unit). Entries outside it must be exactly [`KNOWN_OFF_BY_ONE_DIGIT`],
    /// each still within one unit.
    fn check_against_table_3(wt: &Weighting, column: usize) {
        let mut outside = Vec::new();
        for &(f, wk, we) in &TABLE_3 {
            let printed = if column == 1 { wk } else { we };
            let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
            let unit = 10f64.powi(-(decimals as i32)) * 1e-3;
            let value: f64 = printed.parse::<f64>().unwrap() * 1e-3;
            let off = (wt.magnitude(f) - value).abs() / unit;
            if off > 0.5 + 0.02 {
                assert!(
                    off < 1.0,
                    "{} at {f} Hz: {} vs {printed}, {off} units",
                    wt.name,
                    wt.magnitude(f)
                );
                outside.push(f);
            }
        }
        let known: Vec<f64> =
            KNOWN_OFF_BY_ONE_DIGIT.iter().filter(|k| k.0 == wt.name).map(|k| k.1).collect();
        // Frequencies copied from the table's literals: compared by bits, no tolerance.
        assert_eq!(
            outside.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
            known.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
            "{}: entries outside the table's rounding {outside:?}, documented {known:?}",
            wt.name
        );
    }

    #[test]
    fn wk_matches_the_standards_table() {
        check_against_table_3(&WK, 1);
    }

    #[test]
    fn we_matches_the_standards_table() {
        check_against_table_3(&WE, 2);
    }

    #[test]
    fn real_and_complex_evaluations_agree() {
        // Two routes to |W| and d ln|W|/df: complex stage products and the real
        // squared-magnitude forms (with the slope, and |W|^2 alone); 1e-12 relative.
        for wt in [WK, WE, WD] {
            for k in 0..200 {
                let f = 0.05 * 1.04f64.powi(k);
                let (w, dlog) = wt.response(f);
                let (mag, slope) = wt.magnitude_and_log_slope(f);
                assert_rel(mag, w.norm(), 1e-12, wt.name);
                assert_rel(wt.squared(f), w.norm_sqr(), 1e-12, wt.name);
                assert_close(slope, dlog.re, 1e-12 * dlog.re.abs().max(1e-3), wt.name);
            }
        }
    }

    #[test]
    fn log_slope_matches_a_central_difference() {
        for wt in [WK, WE] {
            for f in [0.2, 0.9, 2.37, 7.0, 30.0] {
                let h = 1e-5 * f;
                let fd = (wt.magnitude(f + h).ln() - wt.magnitude(f - h).ln()) / (2.0 * h);
                // Central difference error O(h^2) ~ 1e-10; tolerance 1e-7 (1/Hz) plus relative.
                assert_close(wt.log_slope(f), fd, 1e-7 + 1e-6 * fd.abs(), wt.name);
            }
        }
    }
}
