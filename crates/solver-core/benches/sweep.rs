//! `cargo bench -p solver-core --bench sweep [ROUNDS] [ALPHAS]`: the sweep's route
//! (`solver_core::fast::evaluate`, the full metric set) over the grid of
//! `studies/speed-400k.toml` at a seat scale of 1 (alpha 41 x mount scale 41 x cab
//! mass scale 21 = 35 301 configurations, under the reference excitation, which is
//! that study's), one thread, nothing written: microseconds per configuration, the
//! fastest of ROUNDS (default 5), and a checksum of the seat's road peaks that changes
//! with their last bits. ALPHAS (default 41) takes the first alpha values only: 4
//! runs 3444 configurations, short enough for `valgrind --tool=callgrind`. Without
//! polars it builds in a couple of minutes, for profilers (`cabsweep bench` measures
//! the same sweep inside the binary, on every thread count).

use std::hint::black_box;
use std::time::Instant;

use solver_core::fast::{Scratch, evaluate};
use solver_core::metrics::Excitation;
use solver_core::{Model, Params};

fn main() {
    // `cargo bench` passes `--bench`; the numbers are positional.
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .map(|a| a.parse().expect("ROUNDS and ALPHAS are whole numbers"))
        .collect();
    let rounds = args.first().copied().unwrap_or(5).max(1);
    let alphas = args.get(1).copied().unwrap_or(41).clamp(1, 41);
    let linspace =
        |lo: f64, hi: f64, n: usize, k: usize| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let mut models = Vec::new();
    for a in 0..alphas {
        for m in 0..41 {
            for c in 0..21 {
                let (alpha, mounts, cab) = (
                    linspace(0.5, 1.5, 41, a),
                    linspace(0.6, 1.4, 41, m),
                    linspace(0.8, 1.2, 21, c),
                );
                // The study's scales: alpha on k_c1, k_c2 (+1) and m_c (-1); the mount
                // scale on k_c1, k_c2; the cab mass scale on m_c and I_c.
                let mut p = Params::REFERENCE;
                (p.k_c1, p.k_c2) = (p.k_c1 * alpha * mounts, p.k_c2 * alpha * mounts);
                (p.m_c, p.i_c) = (p.m_c * cab / alpha, p.i_c * cab);
                models.push(Model::new(p).expect("the grid's rollers are valid"));
            }
        }
    }
    let exc = Excitation::reference();
    let mut scratch = Scratch::default();
    let mut best = f64::INFINITY;
    let mut checksum = 0.0;
    for _ in 0..rounds {
        let t = Instant::now();
        checksum = 0.0;
        for model in &models {
            let metrics = evaluate(black_box(model), &exc, &mut scratch).expect("evaluates");
            checksum += metrics.outputs[0].road.peak.map_or(0.0, |p| p.value);
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "fast::evaluate, {} configurations, 1 thread: {:.2} us per configuration (fastest of {rounds}); checksum {checksum:.17e}",
        models.len(),
        best * 1e6 / models.len() as f64,
    );
}
