//! `cabsweep bench`: how fast the sweep and its FRF kernel run on this machine.

use std::hint::black_box;
use std::time::Instant;

use anyhow::{Context, Result};
use runner::columns::metric_columns;
use runner::sweep::{Silent, sweep_range};
use solver_core::batch::{FLOPS_PER_POINT, LANES, transfer_batch};
use solver_core::frf::{omega, transfer, transfer_with_slope};
use solver_core::{Input, Model};
use study_spec::Study;

use crate::Outcome;
use crate::cli::BenchArgs;

/// Runs `cabsweep bench`.
pub fn run(args: &BenchArgs) -> Result<Outcome> {
    let study = Study::load(&args.study)?;
    let n = args.limit.unwrap_or(study.len()).min(study.len()).max(1);
    println!("study {}: {} of {} configurations, full metric set", study.name, n, study.len());

    // The FRF kernel, one thread: H and dH/dw at one frequency (assembly, 5x5 LU, two solves).
    let model = Model::new(study.base)?;
    let points = 200_000u32;
    let freqs: Vec<f64> =
        (0..points).map(|k| 0.1 + 9.9 * f64::from(k) / f64::from(points)).collect();
    let t = Instant::now();
    for &f in &freqs {
        black_box(transfer_with_slope(&model, Input::Road, omega(black_box(f))));
    }
    let fast = t.elapsed().as_secs_f64() / f64::from(points);
    let omegas: Vec<[f64; LANES]> =
        freqs.chunks_exact(LANES).map(|c| std::array::from_fn(|l| omega(c[l]))).collect();
    let t = Instant::now();
    for w in &omegas {
        black_box(transfer_batch(&model, Input::Road, black_box(w)));
    }
    let batched = t.elapsed().as_secs_f64() / (omegas.len() * LANES) as f64;
    println!("FRF kernel, batched {LANES} lanes: {:.1} ns per frequency point", batched * 1e9);
    if let Some(ghz) = clock_ghz() {
        // AVX2 + FMA peak: 2 FMA units x 4 lanes x 2 flops per cycle.
        let limit = FLOPS_PER_POINT / (16.0 * ghz);
        println!(
            "  flop-count limit: {FLOPS_PER_POINT} flops per point / (16 flops per cycle x {ghz:.2} GHz) = {limit:.1} ns; the kernel takes {:.1}x the limit",
            batched * 1e9 / limit
        );
    }
    let t = Instant::now();
    for &f in &freqs {
        black_box(transfer(&model, Input::Road, omega(black_box(f))));
    }
    let reference = t.elapsed().as_secs_f64() / f64::from(points);
    println!(
        "FRF kernel, one frequency at a time (pivoted stack LU): {:.0} ns per point; faer reference route (H only): {:.0} ns",
        fast * 1e9,
        reference * 1e9
    );

    let columns = metric_columns(&study);
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    for t in [1, threads] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().context("thread pool")?;
        let start = Instant::now();
        black_box(sweep_range(&study, &columns, 0..n, &pool, &Silent));
        let s = start.elapsed().as_secs_f64();
        println!("sweep, {t} thread(s): {:.0} configurations/s ({n} in {s:.2} s)", n as f64 / s);
    }
    Ok(Outcome::Success)
}

/// The CPU clock that the kernel reports, GHz (Linux: `cpu MHz` of /proc/cpuinfo).
fn clock_ghz() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("cpu MHz"))?;
    let mhz: f64 = line.split(':').nth(1)?.trim().parse().ok()?;
    Some(mhz / 1000.0)
}
