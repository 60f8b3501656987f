//! Helpers shared by the unit tests: a tiny deterministic RNG, random rollers,
//! tolerance assertions. Compiled only for tests.

use num_complex::Complex64 as C64;

use crate::model::Mat5;
use crate::params::Params;

/// A 64-bit linear congruential generator (Knuth's MMIX constants): deterministic,
/// dependency-free, good enough to scatter test points.
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 =
            self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Log-uniform between `x / spread` and `x * spread`.
    pub fn around(&mut self, x: f64, spread: f64) -> f64 {
        x * spread.powf(self.uniform(-1.0, 1.0))
    }
}

/// `n` times the factor in the environment variable `CABSWEEP_AGREEMENT_SCALE`
/// (default 1): the counts of the agreement tests, raised for a longer check
/// before a release (`CABSWEEP_AGREEMENT_SCALE=10 cargo test --release -p solver-core`).
pub fn scaled(n: usize) -> usize {
    let factor = std::env::var("CABSWEEP_AGREEMENT_SCALE")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .unwrap_or(1);
    n * factor.max(1)
}

/// The five damping coefficients.
pub const DAMPERS: [crate::Param; 5] = {
    use crate::Param::{CC1, CC2, CD, CS, CT};
    [CS, CC1, CC2, CD, CT]
};

/// A random but plausible roller: every parameter of sections 1-3 of the reference
/// scattered log-uniformly by up to a factor 3 (distances by up to 1.5, keeping
/// signs); the element laws and the seat height `h_s` stay the reference's.
pub fn random_params(rng: &mut Lcg) -> Params {
    let r = Params::REFERENCE;
    let mut p = r;
    for param in crate::Param::ALL.into_iter().take(22) {
        let spread = if param.kind() == crate::ParamKind::Distance { 1.5 } else { 3.0 };
        p.set(param, rng.around(r.get(param), spread));
    }
    p
}

/// `p` with random element laws (docs/model.md section 11) on every element, which
/// take over part of the dashpots' damping (each `c` times 0 to 1): loss factors 0 to
/// 0.4, stiffness ratios 1 to 3, transition frequencies 1 to 40 Hz (log-uniform),
/// fractional orders 0.3 to 1 (three in ten exactly 1).
pub fn with_random_laws(rng: &mut Lcg, mut p: Params) -> Params {
    use crate::Param;
    for c in DAMPERS {
        p.set(c, p.get(c) * rng.next_f64());
    }
    for eta in [Param::ETAS, Param::ETAC1, Param::ETAC2, Param::ETAD, Param::ETAT] {
        p.set(eta, rng.uniform(0.0, 0.4));
    }
    for (r, fz, a) in [
        (Param::RC1, Param::FZC1, Param::AC1),
        (Param::RC2, Param::FZC2, Param::AC2),
        (Param::RD, Param::FZD, Param::AD),
    ] {
        p.set(r, rng.uniform(1.0, 3.0));
        p.set(fz, 40f64.powf(rng.next_f64()));
        let order = rng.uniform(0.3, 1.3);
        p.set(a, order.min(1.0));
    }
    p
}

/// Asserts `|actual - expected| <= tol` with a message naming `what`.
#[track_caller]
pub fn assert_close(actual: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual:e} differs from {expected:e} by {:e} > {tol:e}",
        (actual - expected).abs()
    );
}

/// Asserts `|actual - expected| <= rel * |expected|`.
#[track_caller]
pub fn assert_rel(actual: f64, expected: f64, rel: f64, what: &str) {
    assert_close(actual, expected, rel * expected.abs(), what);
}

/// Whether the symmetric matrix `a` has a Cholesky factor with positive pivots.
pub fn cholesky_ok(a: &Mat5) -> bool {
    let mut l = [[0.0f64; 5]; 5];
    for j in 0..5 {
        let d = a[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d <= 0.0 {
            return false;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..5 {
            l[i][j] = (a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    true
}

/// Solves the dense complex system `a x = b` by Gaussian elimination with partial
/// (row) pivoting, written out here so that a test has a solver that shares no code
/// with faer or with [`crate::frf::Lu5`]. Any size; panics on an exactly zero pivot.
pub fn solve_dense(mut a: Vec<Vec<C64>>, mut b: Vec<C64>) -> Vec<C64> {
    let n = b.len();
    assert!(a.len() == n && a.iter().all(|row| row.len() == n), "square system");
    for k in 0..n {
        let p = (k..n).max_by(|&x, &y| a[x][k].norm().total_cmp(&a[y][k].norm())).unwrap_or(k);
        a.swap(k, p);
        b.swap(k, p);
        let pivot = a[k][k];
        assert!(pivot.norm() > 0.0, "singular system");
        for i in k + 1..n {
            let l = a[i][k] / pivot;
            for j in k..n {
                let u = a[k][j];
                a[i][j] -= l * u;
            }
            let bk = b[k];
            b[i] -= l * bk;
        }
    }
    let mut x = vec![C64::new(0.0, 0.0); n];
    for i in (0..n).rev() {
        let s: C64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

/// The textbook transmissibility of a mass `m` on a spring-damper `k, c` over a moving
/// base, `(k + j w c) / (k - w^2 m + j w c)` (docs/model.md section 9).
pub fn sdof_transmissibility(m: f64, k: f64, c: f64, w: f64) -> C64 {
    C64::new(k, w * c) / C64::new(k - w * w * m, w * c)
}

/// Where the acceleration transmissibility `w^2 |T(w)|` of a base-excited single
/// degree of freedom peaks, as a ratio to its undamped natural frequency: with
/// x = (w / wn)^2 and b = 4 zeta^2, the root near 1 of
/// b x^3 + 2 b (b - 2) x^2 + (4 b - 2) x + 2 = 0 (d/dx of x^2 (1 + b x) / ((1 - x)^2 + b x)),
/// found by bisection to round-off. Independent of the crate's peak search.
pub fn sdof_acc_peak_ratio(zeta: f64) -> f64 {
    let b = 4.0 * zeta * zeta;
    let poly = |x: f64| b * x * x * x + 2.0 * b * (b - 2.0) * x * x + (4.0 * b - 2.0) * x + 2.0;
    // poly(1) = 2 b^2 + b > 0; step up to the first sign change (the maximum; the
    // next one, far above, is the minimum before the curve's high-frequency rise).
    let mut hi = 1.0;
    while poly(hi) > 0.0 {
        hi += 1e-3;
        assert!(hi < 3.0, "no maximum for zeta = {zeta}");
    }
    let mut lo = hi - 1e-3;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if poly(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    (0.5 * (lo + hi)).sqrt()
}

/// One number of a [`Metrics`], where it is held and what kind of number it is: the
/// fields of two evaluations compared one by one ([`numbers`]).
#[derive(Clone, Debug)]
pub struct Number {
    /// Where it is held, e.g. `outputs[0].drum[1].combined_peak`.
    pub name: String,
    /// What it is (its tolerance in a comparison of two routes).
    pub kind: NumberKind,
    /// Its value (`None`: absent, e.g. no road peak).
    pub value: Option<f64>,
}

/// The kinds of [`Number`] that two routes compute to different precisions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumberKind {
    /// A road peak's frequency (refined to `fast::REL_TOL` by the sweep).
    PeakHz,
    /// An integral of a driver's day (an operation's rms, the exposure).
    Day,
    /// Anything else.
    Other,
}

/// Every number `m` holds but its modes, field by field, with the drum points and
/// operations of the evaluation: what the agreement tests compare.
pub fn numbers(m: &crate::Metrics) -> Vec<Number> {
    use NumberKind::{Day, Other, PeakHz};
    let mut out = Vec::new();
    let mut push = |name: String, kind, value| out.push(Number { name, kind, value });
    for (d, o) in m.outputs.iter().enumerate() {
        push(format!("outputs[{d}].road.peak.freq_hz"), PeakHz, o.road.peak.map(|p| p.freq_hz));
        push(format!("outputs[{d}].road.peak.value"), Other, o.road.peak.map(|p| p.value));
        push(format!("outputs[{d}].road.band_max"), Other, Some(o.road.band_max.value));
        for (k, r) in o.drum.iter().enumerate() {
            push(format!("outputs[{d}].drum[{k}].acc"), Other, Some(r.acc));
            push(format!("outputs[{d}].drum[{k}].combined_peak"), Other, r.combined_peak);
            push(format!("outputs[{d}].drum[{k}].combined_rms"), Other, r.combined_rms);
        }
    }
    for (name, c) in [("seat", &m.seat_comfort), ("cab_pitch", &m.cab_pitch_comfort)] {
        for (k, aw) in c.aw.iter().enumerate() {
            push(format!("{name}_comfort.aw[{k}]"), Other, Some(*aw));
        }
    }
    for e in 0..3 {
        push(format!("travel.sag[{e}]"), Other, Some(m.travel.sag[e]));
        push(format!("travel.stroke_peak[{e}]"), Other, Some(m.travel.stroke_peak[e].value));
        for (k, s) in m.travel.stroke_drum.iter().enumerate() {
            push(format!("travel.stroke_drum[{k}][{e}]"), Other, Some(s[e]));
        }
    }
    for (o, r) in m.operations.iter().enumerate() {
        push(format!("operations[{o}].seat_z"), Day, Some(r.seat_z));
        push(format!("operations[{o}].seat_x"), Day, Some(r.seat_x));
        push(format!("operations[{o}].cab_pitch"), Day, Some(r.cab_pitch));
        push(format!("operations[{o}].av"), Day, Some(r.av()));
        for e in 0..3 {
            push(format!("operations[{o}].stroke[{e}]"), Day, Some(r.stroke[e]));
        }
    }
    if let Some(x) = &m.exposure {
        push("exposure.a8_z".to_owned(), Day, Some(x.a8_z));
        push("exposure.a8_x".to_owned(), Day, Some(x.a8_x));
        push("exposure.a8".to_owned(), Day, Some(x.a8()));
        push("exposure.vdv_z".to_owned(), Day, Some(x.vdv_z));
        push("exposure.vdv_x".to_owned(), Day, Some(x.vdv_x));
    }
    out
}

/// A roller anywhere in the admissible ranges ([`crate::ParamKind::range`]), most
/// often near their edges: each parameter at one of its range's ends one time in
/// four, else log-uniform over the whole range (uniform for positions and the
/// dimensionless laws); dampings 0 one time in eight. What no roller is built like
/// but a study may still ask for: the solver must end on it, evaluated or failed.
pub fn edge_params(rng: &mut Lcg) -> Params {
    use crate::ParamKind;
    let mut p = Params::REFERENCE;
    for param in crate::Param::ALL {
        let kind = param.kind();
        let (lo, hi) = kind.range();
        let lo = if kind == ParamKind::FractionalOrder { 1e-3 } else { lo };
        let u = rng.next_f64();
        let log_uniform = |rng: &mut Lcg, lo: f64, hi: f64| {
            (lo.ln() + (hi.ln() - lo.ln()) * rng.next_f64()).exp()
        };
        let v = match kind {
            _ if u < 0.125 => lo,
            _ if u < 0.25 => hi,
            ParamKind::Damping if u < 0.375 => 0.0,
            ParamKind::Damping => log_uniform(rng, 1e-3, hi),
            ParamKind::Distance
            | ParamKind::LossFactor
            | ParamKind::StiffnessRatio
            | ParamKind::FractionalOrder => rng.uniform(lo, hi),
            _ => log_uniform(rng, lo, hi),
        };
        p.set(param, v);
    }
    p
}
