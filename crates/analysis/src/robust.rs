//! Robust statistics over the cases of one configuration: the draws of production
//! tolerances (a Latin hypercube per configuration and scenario, keyed so that any
//! draw is computable from its indices alone), the standard normal quantile
//! function that maps them to normal deviates, and the statistics of a metric over
//! the cases (worst, mean, quantiles, exceedance share).
//!
//! Why a Latin hypercube: at the tens of draws a sweep affords per configuration,
//! stratifying each tolerance's marginal into as many equal-probability strata as
//! draws (one draw in each) removes the marginal's sampling noise, so the mean and
//! the quantiles of a metric that depends mostly on one tolerance converge far
//! faster than with independent draws; the strata of different tolerances are
//! paired by independent keyed permutations, so their joint distribution is still
//! sampled without bias (McKay, Beckman and Conover 1979).

use crate::design::{DesignError, LatinHypercube};
use crate::rng::mix;

/// The draws of one configuration in one scenario: `samples` points of a Latin
/// hypercube in as many dimensions as the study has tolerances, keyed by the seed,
/// the configuration's key and the scenario.
#[derive(Clone, Debug)]
pub struct Draws {
    lhs: LatinHypercube,
}

impl Draws {
    /// The `samples` draws of `dims` tolerances for configuration `key` in scenario
    /// `scenario`, under `seed`.
    pub fn new(
        samples: u64,
        dims: usize,
        seed: u64,
        key: u64,
        scenario: u64,
    ) -> Result<Self, DesignError> {
        let keyed = mix(seed ^ mix(key ^ mix(scenario.wrapping_add(0x2545_f491_4f6c_dd1d))));
        Ok(Self { lhs: LatinHypercube::new(samples, dims, keyed)? })
    }

    /// Draw `i` into `out`, one coordinate per tolerance, each in the open interval
    /// (0, 1) (a coordinate of exactly 0 is moved to the smallest positive one, so
    /// that its normal deviate is finite).
    pub fn point(&self, i: u64, out: &mut [f64]) {
        self.lhs.point(i, out);
        for x in out.iter_mut() {
            *x = x.max(f64::EPSILON / 2.0);
        }
    }
}

/// The standard normal quantile function `Phi^-1(p)` for `p` in (0, 1): Wichura's
/// algorithm AS 241 (PPND16, Applied Statistics 37, 1988), relative error about
/// 1e-16. Returns -inf at 0, +inf at 1 and NaN outside [0, 1].
pub fn inverse_normal(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        return q * poly(&A, r) / poly(&B, r);
    }
    let r = if q < 0.0 { p } else { 1.0 - p };
    let r = (-r.ln()).sqrt();
    let x = if r <= 5.0 {
        let r = r - 1.6;
        poly(&C, r) / poly(&D, r)
    } else {
        let r = r - 5.0;
        poly(&E, r) / poly(&F, r)
    };
    if q < 0.0 { -x } else { x }
}

/// `c[0] + c[1] x + ... + c[7] x^7` by Horner's rule.
fn poly(c: &[f64; 8], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

#[allow(clippy::excessive_precision, reason = "AS 241's coefficients as published")]
const A: [f64; 8] = [
    3.387_132_872_796_366_608,
    1.331_416_678_917_843_774_5e2,
    1.971_590_950_306_551_442_7e3,
    1.373_169_376_550_946_112_5e4,
    4.592_195_393_154_987_145_7e4,
    6.726_577_092_700_870_085_3e4,
    3.343_057_558_358_812_810_5e4,
    2.509_080_928_730_122_672_7e3,
];
#[allow(clippy::excessive_precision, reason = "AS 241's coefficients as published")]
const B: [f64; 8] = [
    1.0,
    4.231_333_070_160_091_125_2e1,
    6.871_870_074_920_579_083e2,
    5.394_196_021_424_751_107_7e3,
    2.121_379_430_158_659_586_7e4,
    3.930_789_580_009_271_061e4,
    2.872_908_573_572_194_267_4e4,
    5.226_495_278_852_854_561e3,
];
#[allow(clippy::excessive_precision, reason = "AS 241's coefficients as published")]
const C: [f64; 8] = [
    1.423_437_110_749_683_577_34,
    4.630_337_846_156_545_295_9,
    5.769_497_221_460_691_405_5,
    3.647_848_324_763_204_605_04,
    1.270_458_252_452_368_382_58,
    2.417_807_251_774_506_117_7e-1,
    2.272_384_498_926_918_458_33e-2,
    7.745_450_142_783_414_076_4e-4,
];
#[allow(clippy::excessive_precision, reason = "AS 241's coefficients as published")]
const D: [f64; 8] = [
    1.0,
    2.053_191_626_637_758_821_87,
    1.676_384_830_183_803_849_4,
    6.897_673_349_851_000_045_5e-1,
    1.481_039_764_274_800_745_9e-1,
    1.519_866_656_361_645_719_66e-2,
    5.475_938_084_995_344_946e-4,
    1.050_750_071_644_416_843_24e-9,
];
#[allow(clippy::excessive_precision, reason = "AS 241's coefficients as published")]
const E: [f64; 8] = [
    6.657_904_643_501_103_777_2,
    5.463_784_911_164_114_369_9,
    1.784_826_539_917_291_335_8,
    2.965_605_718_285_048_912_3e-1,
    2.653_218_952_657_612_309_3e-2,
    1.242_660_947_388_078_438_6e-3,
    2.711_555_568_743_487_578_15e-5,
    2.010_334_399_292_288_132_65e-7,
];
#[allow(clippy::excessive_precision, reason = "AS 241's coefficients as published")]
const F: [f64; 8] = [
    1.0,
    5.998_322_065_558_879_376_9e-1,
    1.369_298_809_227_358_053_1e-1,
    1.487_536_129_085_061_485_25e-2,
    7.868_691_311_456_132_591e-4,
    1.846_318_317_510_054_681_8e-5,
    1.421_511_758_316_445_888_7e-7,
    2.044_263_103_389_939_785_64e-15,
];

/// The `q` quantile of `sorted` (ascending, not empty) by linear interpolation
/// between order statistics: with `h = (n - 1) q`, `x[floor h] + (h - floor h)
/// (x[floor h + 1] - x[floor h])` (NumPy's default, Hyndman and Fan's type 7).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    let h = (n - 1) as f64 * q;
    let lo = (h.floor() as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// What one metric's cases give.
#[derive(Clone, Debug, PartialEq)]
pub struct Spread {
    /// The other end: the smallest value, or the largest where smaller is worse.
    pub best: f64,
    /// The largest value, or the smallest where smaller is worse.
    pub worst: f64,
    /// The mean.
    pub mean: f64,
    /// One per quantile asked for.
    pub quantiles: Vec<f64>,
    /// The share of the cases strictly above the value asked for, if one was.
    pub exceed: Option<f64>,
}

/// The spread of `values` (the cases a metric was evaluated in; `None` when there
/// are none): sorted in place. `smallest_worst`: the metric's worst is its smallest.
pub fn spread(
    values: &mut [f64],
    smallest_worst: bool,
    quantiles: &[f64],
    exceed: Option<f64>,
) -> Option<Spread> {
    if values.is_empty() {
        return None;
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    values.sort_by(f64::total_cmp);
    let (lowest, highest) = (values[0], values[values.len() - 1]);
    let (best, worst) = if smallest_worst { (highest, lowest) } else { (lowest, highest) };
    Some(Spread {
        best,
        worst,
        mean,
        quantiles: quantiles.iter().map(|&q| quantile(values, q)).collect(),
        exceed: exceed.map(|limit| {
            values.iter().filter(|&&v| v > limit).count() as f64 / values.len() as f64
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Phi(x)` for `-10 <= x <= 0` by Simpson's rule on the density over [|x|, |x| +
    /// 10] (the tail beyond holds less than 1e-22 of it): an independent route to the
    /// normal distribution, relative error below 1e-14 with 200000 intervals (the
    /// step, 5e-5, is a 2000th of the density's decay length 1/|x| at |x| = 10).
    fn lower_tail(x: f64) -> f64 {
        let (a, b, n) = (x.abs(), x.abs() + 10.0, 200_000);
        let h = (b - a) / n as f64;
        let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let mut sum = phi(a) + phi(b);
        for k in 1..n {
            sum += phi(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    }

    #[test]
    fn the_normal_quantile_inverts_the_distribution() {
        // Textbook values to the 15 digits tables give (tolerance 1e-14 relative).
        for (p, x) in [(0.975, 1.959_963_984_540_054), (0.95, 1.644_853_626_951_472_2)] {
            assert!((inverse_normal(p) - x).abs() < 1e-14 * x, "{p}");
            assert!((inverse_normal(1.0 - p) + x).abs() < 1e-14 * x, "{p}");
        }
        assert_eq!(inverse_normal(0.5).to_bits(), 0.0f64.to_bits(), "exactly 0 at the median");
        // Phi(Phi^-1(p)) = p across the three regions of AS 241 (central, |q| > 0.425
        // with r <= 5, and the far tail r > 5, p below about 1.4e-11), relative 1e-11.
        for p in [1e-20, 1e-12, 1e-9, 1e-5, 0.01, 0.05, 0.07, 0.075, 0.2, 0.4999] {
            let x = inverse_normal(p);
            let back = lower_tail(x);
            assert!((back - p).abs() <= 1e-11 * p, "p = {p}: x = {x}, Phi(x) = {back}");
        }
        assert!(inverse_normal(-0.1).is_nan() && inverse_normal(1.5).is_nan());
        assert!(inverse_normal(0.0).is_infinite() && inverse_normal(0.0) < 0.0);
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics_as_numpy_does() {
        // numpy.quantile([1, 2, 4, 8], q) for q = 0, 0.25, 0.5, 0.9, 1: h = 3 q, so
        // 1, 1 + 0.75 (2 - 1), 2 + 0.5 (4 - 2), 4 + 0.7 (8 - 4), 8 (exact in binary
        // up to the one rounding of 0.7: tolerance 1e-15).
        let xs = [1.0, 2.0, 4.0, 8.0];
        for (q, want) in [(0.0, 1.0), (0.25, 1.75), (0.5, 3.0), (0.9, 6.8), (1.0, 8.0)] {
            assert!((quantile(&xs, q) - want).abs() < 1e-15, "q = {q}");
        }
        assert_eq!(
            quantile(&[5.0], 0.95).to_bits(),
            5.0f64.to_bits(),
            "one value is every quantile"
        );
    }

    #[test]
    fn a_spread_counts_only_the_cases_strictly_above_the_value() {
        let mut v = vec![0.6, 0.4, 0.5, 0.7];
        let s = spread(&mut v, false, &[0.5], Some(0.5)).expect("four cases");
        assert_eq!(
            (s.worst.to_bits(), s.exceed.map(f64::to_bits)),
            (0.7f64.to_bits(), Some(0.5f64.to_bits()))
        );
        assert_eq!(s.best.to_bits(), 0.4f64.to_bits(), "the other end");
        assert!((s.mean - 0.55).abs() < 1e-15 && (s.quantiles[0] - 0.55).abs() < 1e-15);
        let s = spread(&mut v, true, &[], None).expect("four cases");
        assert_eq!(s.worst.to_bits(), 0.4f64.to_bits(), "the smallest, copied");
        assert_eq!(s.best.to_bits(), 0.7f64.to_bits(), "the largest, where smaller is worse");
        assert!(spread(&mut [], false, &[0.5], None).is_none());
    }

    #[test]
    fn draws_are_stratified_keyed_and_inside_the_unit_interval() {
        // One draw in each of the n strata of every tolerance, for every key; the same
        // key gives the same bits, another key other points.
        let n = 64;
        let (a, b) = (Draws::new(n, 2, 1, 7, 0).unwrap(), Draws::new(n, 2, 1, 8, 0).unwrap());
        let mut seen = vec![[false; 2]; n as usize];
        let (mut p, mut q, mut r) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let mut differ = 0;
        for i in 0..n {
            a.point(i, &mut p);
            a.point(i, &mut q);
            b.point(i, &mut r);
            assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits));
            for (d, &x) in p.iter().enumerate() {
                assert!(x > 0.0 && x < 1.0);
                let k = (x * n as f64) as usize;
                assert!(!seen[k][d], "stratum {k} twice");
                seen[k][d] = true;
            }
            differ += usize::from(p.map(f64::to_bits) != r.map(f64::to_bits));
        }
        assert!(differ > 60, "{differ}");
        let other_scenario = Draws::new(n, 2, 1, 7, 1).unwrap();
        other_scenario.point(0, &mut r);
        a.point(0, &mut p);
        assert_ne!(p.map(f64::to_bits), r.map(f64::to_bits));
    }
}
