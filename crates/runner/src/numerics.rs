//! The numerics fingerprint: what determines the numbers a build computes.
//!
//! Parts of a results folder are only ever joined (by resume or merge) when they
//! were computed by the same numbers. The version alone does not say so: a build
//! with other compiler settings, another instruction set (the FRF kernel runs
//! AVX-512 or AVX2 with FMA where the CPU has them, scalar code elsewhere) or a
//! change to the solver can move the last bits. The fingerprint evaluates a few
//! probe rollers by the sweep's route under a fixed excitation (its own, not a
//! study file's) and hashes every bit of what comes out, with the kind of
//! arithmetic (`fused` multiply-adds on AVX-512 and AVX2, which give the same bits,
//! so that the faster of the two may run; `unfused` on the baseline). The manifest
//! records it beside the version.

use solver_core::exposure::{Direction, Operation, RoadClass};
use solver_core::fast::{Scratch, evaluate};
use solver_core::isa::Isa;
use solver_core::{Excitation, Params};
use study_spec::Metric;

use crate::evaluate::outcome;

/// The probe rollers: the reference at four alphas, soft to stiff mounts (their day in
/// closed form from the modes), with rubber laws on every element (docs/model.md
/// section 11, fractional mounts: the day by quadrature), and with those laws of order
/// 1 (the day in closed form from the state matrix's poles, `solver_core::residues`).
/// Last, two rubber rollers whose modes take Francis QR: 1.08x mounts under a 0.8x
/// cab (the lanes from the assignment's starts, a frozen spectrum by QR) and 1.04x
/// under 0.82x (the section's rule with QR at every step).
fn probes() -> Vec<Params> {
    let mut out: Vec<Params> =
        [0.5, 1.0, 1.5, 3.0].iter().map(|&a| Params::REFERENCE.with_alpha(a)).collect();
    let rubber = Params::REFERENCE.with_rubber();
    out.push(rubber);
    out.push(Params { a_c1: 1.0, a_c2: 1.0, ..rubber });
    for (mount, cab) in [(1.08, 0.8), (1.04, 0.82)] {
        let (k_c1, k_c2) = (rubber.k_c1 * mount, rubber.k_c2 * mount);
        out.push(Params { k_c1, k_c2, m_c: rubber.m_c * cab, i_c: rubber.i_c * cab, ..rubber });
    }
    out
}

/// `fused` or `unfused`: the arithmetic of [`crate::instruction_set::sweep_isa`]
/// ([`Isa::fused`]), which is
/// that of the widest instruction set this CPU has.
fn numerics_class() -> &'static str {
    if Isa::best().fused() { "fused" } else { "unfused" }
}

/// The fingerprint of this build on this machine, e.g. `fused/3f2a...`.
pub fn fingerprint() -> String {
    fingerprint_of(&probes())
}

/// The fingerprint from the rollers `probes`, under the reference excitation (road
/// 0.01 m over 0.1 to 10 Hz, drum at 28 and 35 Hz) and the reference day's
/// compaction (docs/model.md section 13: class D at 4 km/h, the drum at 28 Hz).
fn fingerprint_of(probes: &[Params]) -> String {
    let mut excitation = Excitation::reference();
    excitation.operations.push(Operation {
        speed: 4.0 / 3.6,
        gd0: RoadClass::D.gd0(),
        waviness: 2.0,
        direction: Direction::DrumFirst,
        drum: Some(excitation.drums[0]),
        hours: 6.0,
    });
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut scratch = Scratch::default();
    for &params in probes {
        let Ok(metrics) = outcome(params, |m| evaluate(m, &excitation, &mut scratch)) else {
            feed(u64::MAX);
            continue;
        };
        let day = Metric::of_operation(0).into_iter().chain(Metric::EXPOSURE);
        for metric in Metric::all().into_iter().chain(day) {
            for drum in 0..excitation.drums.len() {
                feed(metric.of(&metrics, drum).map_or(u64::MAX, f64::to_bits));
            }
        }
        for m in &metrics.modes {
            feed(m.natural_hz.to_bits());
            feed(m.zeta.to_bits());
        }
    }
    format!("{}/{h:016x}", numerics_class())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fingerprint_follows_the_numbers() {
        // No state carried between evaluations: computed on a fresh thread (its own
        // scratch, its own instruction set's choice) and after other rollers have
        // warmed this one's, the same; and a change in the last bits of what the
        // probes compute changes it: here one probe's alpha moved by 1e-12, and the
        // two rubber probes' loss factor by as little.
        let here = fingerprint();
        assert_eq!(std::thread::spawn(fingerprint).join().unwrap(), here, "on another thread");
        let mut moved = probes();
        moved[1] = Params::REFERENCE.with_alpha(1.0 + 1e-12);
        assert_ne!(fingerprint_of(&moved), here);
        assert_eq!(fingerprint(), here, "after other rollers");
        let mut moved = probes();
        moved[4].eta_c1 *= 1.0 + 1e-12;
        assert_ne!(fingerprint_of(&probes()), fingerprint_of(&moved));
        // The probe whose day is in closed form from the state matrix's poles alike,
        // and the two whose modes take Francis QR (each counted so).
        for k in [5, 6, 7] {
            let mut moved = probes();
            moved[k].eta_c1 *= 1.0 + 1e-12;
            assert_ne!(fingerprint_of(&probes()), fingerprint_of(&moved), "probe {k}");
        }
        for p in &probes()[6..] {
            let model = solver_core::Model::new(*p).unwrap();
            let mut fallbacks = solver_core::Fallbacks::default();
            solver_core::modes::modes_fast_counted(&model, &mut fallbacks).unwrap();
            assert_eq!(fallbacks.qr_spectra, 1, "{p:?}");
        }
        assert!(fingerprint().starts_with(&format!("{}/", numerics_class())));
    }
}
