//! `cabsweep bench`: how fast the sweep and its FRF kernel run on this machine.

use std::hint::black_box;
use std::time::Instant;

use anyhow::{Context, Result};
use results::schema::Schema;
use runner::design::Grid;
use runner::driver::DEFAULT_CHUNK;
use runner::evaluate::{Evaluator, Silent, evaluate_range};
use solver_core::batch::{FLOPS_PER_POINT, LANES, transfer_batch_on};
use solver_core::exposure::{Direction, Operation, RoadClass};
use solver_core::frf::{omega, transfer, transfer_with_slope};
use solver_core::isa::Isa;
use solver_core::params::RUBBER_EXAMPLE;
use solver_core::{Input, Model};
use study_spec::Study;

use crate::Outcome;
use crate::cli::BenchArgs;

/// The default study, built into the binary so that `bench` runs anywhere.
const DESIGN_GRID: &str = include_str!("../../../studies/design-grid.toml");

/// Runs `cabsweep bench`.
pub fn run(args: &BenchArgs) -> Result<Outcome> {
    let study = match &args.study {
        Some(path) => Study::load_with(path, &args.read.options())?,
        None => Study::from_toml(DESIGN_GRID, "studies/design-grid.toml (built in)")?,
    };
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
    // Each instruction set in turn, five rounds, the fastest round of each: the other
    // tenants of a shared machine only ever slow a round down.
    let isas: Vec<Isa> = Isa::ALL.into_iter().filter(|i| i.available()).collect();
    let mut best = vec![f64::INFINITY; isas.len()];
    for _ in 0..5 {
        for (isa, best) in isas.iter().zip(&mut best) {
            let t = Instant::now();
            for w in &omegas {
                black_box(transfer_batch_on(*isa, &model, Input::Road, black_box(w)));
            }
            *best = best.min(t.elapsed().as_secs_f64() / (omegas.len() * LANES) as f64);
        }
    }
    let sweep = runner::instruction_set::sweep_isa();
    for (isa, t) in isas.iter().zip(&best) {
        let used = if *isa == sweep { " (the sweep's)" } else { "" };
        println!(
            "FRF kernel, batched {LANES} lanes, {isa:?}{used}: {:.1} ns per frequency point",
            t * 1e9
        );
        if let Some(rate) = fma_rate(*isa) {
            let limit = FLOPS_PER_POINT / rate;
            println!(
                "  flop-count limit: {FLOPS_PER_POINT} flops per point / {rate:.1} flops per ns (this core's measured multiply-add rate on {isa:?}) = {limit:.1} ns; the kernel takes {:.1}x the limit",
                t * 1e9 / limit
            );
        }
    }
    println!(
        "the sweep runs {sweep:?}: of the instruction sets giving the same bits, the faster at the kernel (timed once per process)"
    );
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

    // The sweep, rounds interleaved between the thread counts and between the study as
    // written and the same grid with rubber element laws and with a driver's day, so
    // that a burst of load from another tenant hits all alike; the median round is
    // reported.
    let rubber = with_rubber(&study);
    let day = with_day(&study);
    // How the baseline's day is computed: in closed form, over how many poles (the
    // roller's, their mirror images, the weightings'), or by quadrature, over how many
    // nodes: the day's cost per pole or node below.
    let ops = &day.excitation.operations;
    let day_route = solver_core::modes::modes(&model).ok().map(|modes| {
        match solver_core::residues::day(
            &model,
            ops,
            study.base.h_s,
            &modes,
            &mut Default::default(),
        ) {
            Some(_) => {
                let poles = solver_core::residues::poles(&model, &modes).map_or(0, |p| p.len());
                (
                    "is in closed form over",
                    2 * poles + solver_core::residues::weighting_poles(),
                    "pole",
                )
            }
            None => {
                let hz: Vec<f64> = modes.iter().map(|m| m.natural_hz).collect();
                let nodes = solver_core::exposure::day_nodes(&model, ops, study.base.h_s, &hz);
                ("takes", nodes, "integration node")
            }
        }
    });
    let both = with_day(&rubber);
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let counts: Vec<usize> = if threads > 1 { vec![1, threads] } else { vec![1] };
    let mut pools = Vec::new();
    for &t in &counts {
        pools.push(rayon::ThreadPoolBuilder::new().num_threads(t).build().context("thread pool")?);
    }
    let day_what = format!("sweep with {} operations", day.excitation.operations.len());
    let both_what = format!("{day_what} and rubber laws");
    // With `[robust]`, its cases beside the same grid without them.
    let without = Study { robust: None, ..study.clone() };
    let robust_what = study
        .robust
        .as_ref()
        .map(|r| format!("sweep with [robust] ({} cases per configuration)", r.cases()));
    let mut sweeps = vec![(&study, robust_what.as_deref().unwrap_or("sweep"))];
    if !args.plain && study.robust.is_none() {
        sweeps.extend([
            (&rubber, "sweep with rubber laws"),
            (&day, day_what.as_str()),
            (&both, both_what.as_str()),
        ]);
    }
    if study.robust.is_some() {
        sweeps.push((&without, "sweep without [robust]"));
    }
    let schemas: Vec<_> = sweeps.iter().map(|(s, _)| Schema::configs(s)).collect();
    let mut secs = vec![vec![Vec::new(); sweeps.len()]; counts.len()];
    for _ in 0..args.rounds.max(1) {
        for (pool, secs) in pools.iter().zip(&mut secs) {
            for (((s, _), schema), secs) in sweeps.iter().zip(&schemas).zip(secs.iter_mut()) {
                // In the run's chunks, each evaluated into the rows of a part, as
                // `run` fills them, and then overwritten by the next: the sweep as
                // `run` computes it, without the writing (and without holding every row).
                let start = Instant::now();
                let mut rows = schema.rows(0);
                let chunk = runner::driver::chunk_for(s, DEFAULT_CHUNK);
                let eval = Evaluator::of(s, schema).for_chunks_of(chunk, None);
                for lo in (0..n).step_by(chunk as usize) {
                    let range = lo..(lo + chunk).min(n);
                    let grid = Grid(s);
                    // Whole: the evaluator has no request to stop.
                    let _whole =
                        evaluate_range(&eval, &grid, range, pool, &Silent, &mut rows, None);
                    black_box(&rows);
                }
                secs.push(start.elapsed().as_secs_f64());
            }
        }
    }
    for (t, secs) in counts.iter().zip(&mut secs) {
        let mut rate = Vec::new();
        for (secs, (_, what)) in secs.iter_mut().zip(&sweeps) {
            secs.sort_by(f64::total_cmp);
            let (median, fastest) = (secs[secs.len() / 2], secs[0]);
            let r = n as f64 / median;
            rate.push(r);
            println!(
                "{what}, {t} thread(s): {r:.0} configurations/s ({n} in {median:.2} s, median of {} rounds; fastest round {:.0}/s)",
                secs.len(),
                n as f64 / fastest
            );
        }
        if let (Some(r), [with, without]) = (&study.robust, &rate[..]) {
            let per = study.evaluations_per_config() as f64;
            println!(
                "  [robust]: {:.0} evaluations/s ({:.0} cases/s and the configurations' own); a configuration with its {} cases costs {:.1}x one without, {:.2}x the time of one evaluation per case",
                with * per,
                with * r.cases() as f64,
                r.cases(),
                without / with,
                without / with / per
            );
        }
        let [plain, laws, ops, all] = rate[..] else { continue };
        println!("  element laws cost {:.2}x the time of the study as written", plain / laws);
        let more = (1.0 / ops - 1.0 / plain) * *t as f64;
        println!(
            "  the operations cost {:.2}x the time of the study as written ({:.0} us per configuration more)",
            plain / ops,
            more * 1e6
        );
        if let Some((how, n, unit)) = day_route.filter(|&(_, n, _)| n > 0) {
            println!(
                "  the day of the baseline {how} {n} {unit}s: {:.0} ns per {unit}",
                more * 1e9 / n as f64
            );
        }
        println!(
            "  both cost {:.2}x ({:.0} us per configuration in all, per thread)",
            plain / all,
            1e6 * *t as f64 / all
        );
    }
    if !args.plain {
        println!("  (rubber laws: {RUBBER_EXAMPLE})");
        println!("  (operations: {})", describe_day(&day));
    }
    Ok(Outcome::Success)
}

/// `study` with a driver's day (docs/model.md sections 12-13): its own operations
/// if it has some, else those of studies/daily-exposure.toml (compaction with the
/// drum at the study's first drum point, finishing at its last, transport), so that
/// every configuration also integrates the weighted rms of each.
fn with_day(study: &Study) -> Study {
    let mut s = study.clone();
    if !s.excitation.operations.is_empty() {
        return s;
    }
    let drums = &s.excitation.drums;
    let (first, last) = (drums.first().copied(), drums.last().copied());
    let op = |name: &str, speed_kmh: f64, class: RoadClass, drum, hours| {
        let op = Operation {
            speed: speed_kmh / 3.6,
            gd0: class.gd0(),
            waviness: 2.0,
            direction: Direction::DrumFirst,
            drum,
            hours,
        };
        (name.to_owned(), op)
    };
    for (name, o) in [
        op("compaction", 4.0, RoadClass::D, first, 5.0),
        op("finishing", 5.0, RoadClass::C, last, 1.5),
        op("transport", 11.0, RoadClass::B, None, 1.0),
    ] {
        s.operation_names.push(name);
        s.excitation.operations.push(o);
    }
    s
}

/// The operations of `study`, in words.
fn describe_day(study: &Study) -> String {
    let ops: Vec<String> = study
        .excitation
        .operations
        .iter()
        .zip(&study.operation_names)
        .map(|(o, n)| {
            let drum = o.drum.map_or_else(String::new, |d| format!(", drum {} Hz", d.freq_hz));
            format!("{n} {} km/h, G_d(n0) {:e} m^3{drum}", o.speed * 3.6, o.gd0)
        })
        .collect();
    ops.join("; ")
}

/// `study` with rubber laws (docs/model.md section 11) added to its baseline
/// ([`Params::with_rubber`]): every configuration of its grid takes the
/// frequency-dependent route.
fn with_rubber(study: &Study) -> Study {
    let mut s = study.clone();
    s.base = s.base.with_rubber();
    s
}

/// The multiply-add rate one core sustains on `isa`, flops per nanosecond (`None`
/// when this CPU lacks it): ten independent chains of vector multiply-adds (enough
/// to cover the units' latency, few enough to stay in registers), 2^22 steps, the
/// fastest of 3 rounds (`None` for the baseline too). The limit the bench sets the
/// kernel against: what this CPU does, not what its instruction set's width
/// promises (a Zen 4 core runs AVX-512 on 256-bit units, at the AVX2 rate).
fn fma_rate(isa: Isa) -> Option<f64> {
    let steps = 1u32 << 22;
    let round = || match isa {
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => pulp::x86::V4::try_new().map(|s| pulp::Simd::vectorize(s, Chains { steps })),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => pulp::x86::V3::try_new().map(|s| pulp::Simd::vectorize(s, Chains { steps })),
        #[cfg(not(target_arch = "x86_64"))]
        Isa::Avx512 | Isa::Avx2 => None,
        // The baseline's kernel is SSE2 vectors without FMA: no chain of ours measures
        // its rate.
        Isa::Baseline => None,
    };
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        let (sum, lanes) = round()?;
        black_box(sum);
        let flops = f64::from(steps) * (CHAINS * lanes * 2) as f64;
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / flops);
    }
    Some(1.0 / best)
}

/// The independent chains of [`fma_rate`].
const CHAINS: usize = 10;

/// [`CHAINS`] chains of vector multiply-adds, `steps` long ([`fma_rate`]): their sum
/// (so that nothing is optimised away) and the lanes of a vector.
#[derive(Clone, Copy)]
struct Chains {
    steps: u32,
}

impl pulp::WithSimd for Chains {
    type Output = (f64, usize);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> Self::Output {
        let (m, c) = (black_box(0.999_999_9), black_box(1e-3));
        let (m, c) = (simd.splat_f64s(m), simd.splat_f64s(c));
        let mut acc = [simd.splat_f64s(1.0); CHAINS];
        for _ in 0..self.steps {
            for a in &mut acc {
                *a = simd.mul_add_e_f64s(*a, m, c);
            }
        }
        let sum = acc.iter().map(|a| simd.reduce_sum_f64s(*a)).sum();
        (sum, std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>())
    }
}
