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

use solver_core::batch::{Isa, LANES, transfer_batch_on};
use solver_core::exposure::{Direction, Operation, RoadClass};
use solver_core::fast::{Scratch, evaluate};
use solver_core::{Excitation, Params};
use study_spec::Metric;

use crate::evaluate::outcome;

/// The probe rollers: the reference at four alphas, soft to stiff mounts, and with
/// rubber laws on every element (docs/model.md section 11, fractional mounts).
fn probes() -> Vec<Params> {
    let mut out: Vec<Params> =
        [0.5, 1.0, 1.5, 3.0].iter().map(|&a| Params::REFERENCE.with_alpha(a)).collect();
    out.push(Params::REFERENCE.with_rubber());
    out
}

/// `fused` or `unfused`: the arithmetic of [`sweep_isa`] ([`Isa::fused`]), which is
/// that of the widest instruction set this CPU has.
fn numerics_class() -> &'static str {
    if Isa::best().fused() { "fused" } else { "unfused" }
}

/// The instruction set the sweep's kernels run on, chosen once per process: of
/// those this CPU has that give the widest one's bits (both fused ones, when it
/// has AVX-512; [`Isa::fused`]), the faster at the FRF kernel ([`time_kernels`]).
/// A CPU that runs 512-bit instructions on 256-bit units (AMD Zen 4) takes AVX2;
/// one with 512-bit units AVX-512. The choice never changes a number: the
/// candidates give the same bits (solver-core tests it). [`outcome`] puts every
/// model on it.
pub fn sweep_isa() -> Isa {
    static CHOSEN: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
    *CHOSEN.get_or_init(|| time_kernels().0)
}

/// How long the FRF kernel takes per frequency point on each candidate of
/// [`sweep_isa`], and the faster: the reference roller, 2048 points (256 batches of
/// [`LANES`]) a round, the candidates in turn for 7 rounds, each one's fastest
/// round (about 2 ms in all). With one candidate, it alone, untimed.
pub fn time_kernels() -> (Isa, Vec<(Isa, f64)>) {
    let best = Isa::best();
    let candidates: Vec<Isa> =
        Isa::ALL.into_iter().filter(|i| i.available() && i.fused() == best.fused()).collect();
    if candidates.len() < 2 {
        return (best, Vec::new());
    }
    let model = solver_core::Model::new(Params::REFERENCE).expect("the reference roller");
    let omega: [f64; LANES] =
        std::array::from_fn(|l| 2.0 * std::f64::consts::PI * (1.0 + l as f64));
    const BATCHES: usize = 256;
    let mut fastest = vec![f64::INFINITY; candidates.len()];
    for _ in 0..7 {
        for (k, &isa) in candidates.iter().enumerate() {
            let start = std::time::Instant::now();
            for _ in 0..BATCHES {
                let b = transfer_batch_on(isa, &model, solver_core::Input::Road, &omega);
                std::hint::black_box(b);
            }
            let ns = start.elapsed().as_secs_f64() * 1e9 / (BATCHES * LANES) as f64;
            fastest[k] = fastest[k].min(ns);
        }
    }
    let timed: Vec<(Isa, f64)> = candidates.iter().copied().zip(fastest).collect();
    let chosen = timed.iter().min_by(|a, b| a.1.total_cmp(&b.1)).map_or(best, |t| t.0);
    (chosen, timed)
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
        // rubber probe's loss factor by as little.
        let here = fingerprint();
        assert_eq!(std::thread::spawn(fingerprint).join().unwrap(), here, "on another thread");
        let mut moved = probes();
        moved[1] = Params::REFERENCE.with_alpha(1.0 + 1e-12);
        assert_ne!(fingerprint_of(&moved), here);
        assert_eq!(fingerprint(), here, "after other rollers");
        let mut moved = probes();
        moved[4].eta_c1 *= 1.0 + 1e-12;
        assert_ne!(fingerprint_of(&probes()), fingerprint_of(&moved));
        assert!(fingerprint().starts_with(&format!("{}/", numerics_class())));
    }
}
