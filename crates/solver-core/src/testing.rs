//! Helpers shared by the unit tests: a tiny deterministic RNG, random rollers,
//! tolerance assertions. Compiled only for tests.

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

/// A random but plausible roller: every parameter of the reference scattered
/// log-uniformly by up to a factor 3 (distances by up to 1.5, keeping signs).
pub fn random_params(rng: &mut Lcg) -> Params {
    let r = Params::REFERENCE;
    let mut p = r;
    for param in crate::Param::ALL {
        let spread = if param.kind() == crate::ParamKind::Distance { 1.5 } else { 3.0 };
        p.set(param, rng.around(r.get(param), spread));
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
