//! The numerics fingerprint: what determines the numbers a build computes.
//!
//! Parts of a results folder are only ever joined (by resume or merge) when they
//! were computed by the same numbers. The version alone does not say so: a build
//! with other compiler settings, another instruction set (the FRF kernel runs
//! AVX2+FMA where the CPU has it, scalar code elsewhere) or a change to the solver
//! can move the last bits. The fingerprint evaluates a few probe rollers by the
//! sweep's route and hashes every bit of what comes out, with the name of the
//! instruction set. The manifest records it beside the version.

use results::schema::metric_columns;
use solver_core::Params;
use solver_core::batch::Isa;
use solver_core::fast::Scratch;
use study_spec::Study;

use crate::evaluate::evaluate_params;

/// The probe rollers: the reference at four alphas, soft to stiff mounts.
const ALPHAS: [f64; 4] = [0.5, 1.0, 1.5, 3.0];

/// The fingerprint of this build on this machine, e.g. `Avx2/3f2a...`.
pub fn fingerprint() -> String {
    fingerprint_of(&ALPHAS)
}

/// The fingerprint from the reference roller at `alphas`.
fn fingerprint_of(alphas: &[f64]) -> String {
    let study = Study::from_toml(include_str!("../../../studies/paper-alpha.toml"), "probe")
        .expect("the embedded probe study is valid");
    let columns = metric_columns(&study);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut scratch = Scratch::default();
    for &alpha in alphas {
        let p = Params::REFERENCE.with_alpha(alpha);
        let r = evaluate_params(&study.excitation, &columns, 0, Vec::new(), p, &mut scratch);
        for v in &r.values {
            feed(v.map_or(u64::MAX, f64::to_bits));
        }
        for m in &r.modes {
            feed(m.natural_hz.to_bits());
            feed(m.zeta.to_bits());
        }
    }
    format!("{:?}/{h:016x}", Isa::best())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fingerprint_follows_the_numbers() {
        // Repeatable (no state carried between evaluations), and any change in a
        // computed bit changes it: here, one probe roller more.
        assert_eq!(fingerprint(), fingerprint());
        assert_ne!(fingerprint_of(&ALPHAS), fingerprint_of(&[0.5, 1.0, 1.5, 3.0, 2.0]));
        assert!(fingerprint().starts_with(&format!("{:?}/", Isa::best())));
    }
}
