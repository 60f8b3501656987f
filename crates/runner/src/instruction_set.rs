//! The instruction set the sweep's kernels run on: the runner's one choice per
//! process, made by timing the FRF kernel, and put on every model it evaluates.

use solver_core::Params;
use solver_core::batch::{LANES, transfer_batch_on};
use solver_core::isa::Isa;

/// The instruction set the sweep's kernels run on, chosen once per process: of
/// those this CPU has that give the widest one's bits (both fused ones, when it
/// has AVX-512; [`Isa::fused`]), the faster at the FRF kernel ([`time_kernels`]).
/// A CPU that runs 512-bit instructions on 256-bit units (AMD Zen 4) takes AVX2;
/// one with 512-bit units AVX-512. The choice never changes a number: the
/// candidates give the same bits (solver-core tests it). [`crate::evaluate::outcome`]
/// puts every model on it.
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
