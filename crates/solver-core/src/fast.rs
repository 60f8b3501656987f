//! The sweep's route to the metrics of MODEL.md section 6: the same definitions as
//! [`crate::metrics::evaluate`], computed with a fraction of the work.
//!
//! - Modes by Francis QR on the stack ([`crate::modes::modes_fast`]).
//! - The road response sampled on a coarse log grid ([`COARSE_PER_DECADE`]) plus
//!   seeds at and around every mode: a resonance lies near its mode, so the seeds
//!   bracket the peaks and the coarse grid the broad, heavily damped ones.
//! - Every bracket of every curve refined by Brent's method on the slope, all
//!   refinements in step: the points they need next are solved together, eight at
//!   a time, by the batched kernel ([`crate::batch`]).
//!
//! Nothing allocates per frequency; the buffers live in a [`Scratch`] that a
//! worker thread reuses from one configuration to the next.

use crate::batch::{Batch, LANES, transfer_batch};
use crate::frf::omega;
use crate::metrics::{
    CURVES, EvalError, Excitation, Metrics, WEIGHTED, assemble, hz, seeded_grid, weighted,
};
use crate::model::{Input, Model, NDOF};
use crate::modes::modes_fast;
use crate::peaks::{PeakSearch, Refinement, Sample, brackets, summarise};

/// Density of the coarse log grid of the fast route, points per decade. The
/// reference route uses 100; the tests check that both find the same peaks.
pub const COARSE_PER_DECADE: usize = 10;

/// Buffers reused across configurations by one thread.
#[derive(Debug, Default)]
pub struct Scratch {
    grid: Vec<f64>,
    samples: [Vec<Sample>; CURVES],
    jobs: Vec<(usize, Refinement)>,
    pending: Vec<(usize, f64)>,
}

/// Sample of curve `c` at lane `l` of a batch (see [`crate::metrics`]'s curves).
fn sample(b: &Batch, l: usize, c: usize, q0: f64) -> Sample {
    let road = |i: usize| {
        let (w, hr, hi) = (b.omega[l], b.h_re[i][l], b.h_im[i][l]);
        let mag = (hr * hr + hi * hi).sqrt();
        let dot = hr * b.dh_re[i][l] + hi * b.dh_im[i][l];
        let slope = if mag > 0.0 { q0 * (2.0 * w * mag + w * w * dot / mag) } else { 0.0 };
        Sample { value: q0 * w * w * mag, slope }
    };
    match WEIGHTED.iter().find(|w| w.0 == c) {
        Some(&(_, dof, w)) => weighted(road(dof.index()), hz(b.omega[l]), w),
        None => road(c),
    }
}

/// The first `n` frequencies of `f_hz` as a full batch of circular frequencies
/// (padded with the last one).
fn lanes(f_hz: impl Fn(usize) -> f64, n: usize) -> [f64; LANES] {
    std::array::from_fn(|l| omega(f_hz(l.min(n - 1))))
}

/// Evaluates every metric of MODEL.md section 6 for `model` under `exc`, as
/// [`crate::metrics::evaluate`] defines them, reusing `scratch`.
pub fn evaluate(
    model: &Model,
    exc: &Excitation,
    scratch: &mut Scratch,
) -> Result<Metrics, EvalError> {
    let modes = modes_fast(model)?;
    let Scratch { grid, samples, jobs, pending } = scratch;
    seeded_grid(&modes, exc.band, COARSE_PER_DECADE, grid);
    let q0 = exc.road_amplitude;

    for s in samples.iter_mut() {
        s.clear();
    }
    for chunk in grid.chunks(LANES) {
        let b = transfer_batch(model, Input::Road, &lanes(|l| chunk[l], chunk.len()));
        for l in 0..chunk.len() {
            let finite = (0..NDOF).all(|i| {
                [b.h_re[i][l], b.h_im[i][l], b.dh_re[i][l], b.dh_im[i][l]]
                    .iter()
                    .all(|x| x.is_finite())
            });
            if !finite {
                return Err(EvalError::NonFinite { input: "road", freq_hz: chunk[l] });
            }
            for (c, s) in samples.iter_mut().enumerate() {
                s.push(sample(&b, l, c, q0));
            }
        }
    }

    jobs.clear();
    for (c, s) in samples.iter().enumerate() {
        jobs.extend(
            brackets(grid, s).map(|k| (c, Refinement::new(grid[k], s[k], grid[k + 1], s[k + 1]))),
        );
    }
    // All refinements in step; a non-finite value turns into NaN and is caught by
    // the final check on every metric.
    loop {
        pending.clear();
        pending.extend(
            jobs.iter_mut().enumerate().filter_map(|(j, (_, r))| r.next_point().map(|f| (j, f))),
        );
        if pending.is_empty() {
            break;
        }
        for chunk in pending.chunks(LANES) {
            let b = transfer_batch(model, Input::Road, &lanes(|l| chunk[l].1, chunk.len()));
            for (l, &(j, _)) in chunk.iter().enumerate() {
                let (c, r) = &mut jobs[j];
                r.feed(sample(&b, l, *c, q0));
            }
        }
    }
    let searches: [PeakSearch; CURVES] = std::array::from_fn(|c| {
        let refined = jobs.iter().filter(|(jc, _)| *jc == c).map(|(_, r)| r.result());
        summarise(grid, &samples[c], refined)
    });

    let mut drum_acc = Vec::with_capacity(exc.drums.len());
    for chunk in exc.drums.chunks(LANES) {
        let b = transfer_batch(model, Input::Drum, &lanes(|l| chunk[l].freq_hz, chunk.len()));
        drum_acc.extend(chunk.iter().enumerate().map(|(l, d)| {
            let w = b.omega[l];
            std::array::from_fn(|i| {
                let (hr, hi) = (b.h_re[i][l], b.h_im[i][l]);
                w * w * (hr * hr + hi * hi).sqrt() * d.amplitude
            })
        }));
    }
    assemble(modes, &searches, &drum_acc, exc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{self, Metric, SearchOptions};
    use crate::params::{Param, Params};
    use crate::testing::{Lcg, assert_close, random_params};

    /// The fast route against the reference route: modes within 1e-9 relative,
    /// peak frequency and amplitude within 1e-7 relative, every other metric within
    /// 1e-9 relative (the tolerances of the fast path's contract).
    #[track_caller]
    fn agrees(p: Params, scratch: &mut Scratch) {
        let model = Model::new(p).unwrap();
        let exc = Excitation::reference();
        let r = metrics::evaluate(&model, &exc, SearchOptions::default()).unwrap();
        let f = evaluate(&model, &exc, scratch).unwrap();
        assert_eq!(r.modes.len(), f.modes.len());
        for (x, y) in r.modes.iter().zip(&f.modes) {
            assert_close(y.natural_hz, x.natural_hz, 1e-9 * x.natural_hz, "f_n");
            assert_close(y.zeta, x.zeta, 1e-9 * x.zeta.abs().max(1e-3), "zeta");
            assert_eq!((x.dominant, x.overdamped), (y.dominant, y.overdamped));
        }
        for m in Metric::all() {
            for d in 0..exc.drums.len() {
                let tol = if matches!(m, Metric::PeakHz(_) | Metric::PeakAcc(_)) { 1e-7 } else { 1e-9 };
                match (r.value(m, d), f.value(m, d)) {
                    (None, None) => {}
                    (Some(a), Some(b)) => assert_close(b, a, tol * a.abs(), &m.name()),
                    (a, b) => panic!("{}: reference {a:?}, fast {b:?} for {p:?}", m.name()),
                }
            }
        }
        for (ro, fo) in r.outputs.iter().zip(&f.outputs) {
            let (a, b) = (ro.road.band_max, fo.road.band_max);
            assert_close(b.value, a.value, 1e-9 * a.value, "band max");
        }
    }

    #[test]
    fn fast_route_agrees_with_the_reference_on_random_rollers() {
        let mut rng = Lcg::new(71);
        let mut scratch = Scratch::default();
        agrees(Params::REFERENCE, &mut scratch);
        for _ in 0..400 {
            agrees(random_params(&mut rng), &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_on_lightly_damped_rollers() {
        // Every damper 10 to 1000 times weaker: zeta down to ~1e-4, peaks far narrower
        // than the coarse grid.
        let mut rng = Lcg::new(72);
        let mut scratch = Scratch::default();
        for _ in 0..200 {
            let mut p = random_params(&mut rng);
            for c in [Param::CS, Param::CC1, Param::CC2, Param::CD, Param::CT] {
                p.set(c, p.get(c) / 10f64.powf(rng.uniform(1.0, 3.0)));
            }
            agrees(p, &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_on_nearly_coincident_modes() {
        // The seat tuned onto another mode of the roller (within 0.1 %), lightly damped:
        // two modes a coupling-width apart, and peaks that merge or split.
        let mut rng = Lcg::new(73);
        let mut scratch = Scratch::default();
        for k in 0..200 {
            let mut p = random_params(&mut rng);
            p.c_s /= 10f64.powf(rng.uniform(0.0, 2.0));
            let modes = modes_fast(&Model::new(p).unwrap()).unwrap();
            let target = modes[k % modes.len()].natural_hz * rng.uniform(0.999, 1.001);
            p.k_s = p.m_s * (2.0 * std::f64::consts::PI * target).powi(2);
            agrees(p, &mut scratch);
        }
    }
}
