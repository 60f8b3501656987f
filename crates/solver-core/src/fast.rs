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
use crate::metrics::{CURVES, EvalError, Excitation, Metrics, assemble, curve, hz, seeded_grid};
use crate::model::{Input, Model, NDOF};
use crate::modes::modes_fast;
use crate::peaks::{PeakSearch, Refinement, Sample, brackets, summarise};

/// Density of the coarse log grid of the fast route, points per decade. The
/// reference route uses 100; the tests check that both find the same peaks.
pub const COARSE_PER_DECADE: usize = 6;

/// Seeds around each mode, in units of `zeta f_n`: the mode and a half and a whole
/// half-power half-width on either side.
pub const SEEDS: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];

/// Relative tolerance of the refined peak frequencies: 1e-10, an order below the
/// 1e-9 that the results promise (the reference route refines to a few ulps).
pub const REL_TOL: f64 = 1e-10;

/// A bracket is refined unless this multiple of its interpolated maximum is below a
/// value that another bracket's maximum is known to reach. Near a mode the seeds
/// space the samples at a quarter of the half-power width or closer, where the cubic
/// interpolant is within a few per cent of the curve: a factor 2 is ample.
pub const PRUNE_MARGIN: f64 = 2.0;

/// The maximum of the cubic Hermite interpolant of the curve over bracket `k`
/// (values and slopes at both ends), sampled at nine interior points.
fn hermite_max(grid: &[f64], s: &[Sample], k: usize) -> f64 {
    let h = omega(grid[k + 1]) - omega(grid[k]);
    let (p0, p1, m0, m1) = (s[k].value, s[k + 1].value, s[k].slope * h, s[k + 1].slope * h);
    (1..10)
        .map(|j| {
            let t = f64::from(j) / 10.0;
            let (t2, t3) = (t * t, t * t * t);
            (2.0 * t3 - 3.0 * t2 + 1.0) * p0
                + (t3 - 2.0 * t2 + t) * m0
                + (-2.0 * t3 + 3.0 * t2) * p1
                + (t3 - t2) * m1
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Buffers reused across configurations by one thread.
#[derive(Debug, Default)]
pub struct Scratch {
    grid: Vec<f64>,
    samples: [Vec<Sample>; CURVES],
    jobs: Vec<(usize, Refinement)>,
    pending: Vec<(usize, f64)>,
    extra: Box<Subdivision>,
}

/// Buffers of the adaptive subdivision.
#[derive(Debug, Default)]
struct Subdivision {
    check: Vec<usize>,
    flagged: Vec<usize>,
    new_grid: Vec<f64>,
    new_samples: [Vec<Sample>; CURVES],
    merged_grid: Vec<f64>,
    merged: Vec<Sample>,
}

/// Rounds of subdivision at most (each halves the flagged intervals, in log f).
pub const MAX_SUBDIVISIONS: usize = 6;

/// An interval is resolved when the trapezoidal rule on the slopes reproduces the
/// change of value to this fraction of the values.
pub const RESOLUTION: f64 = 0.02;

/// Whether curve `s` is unresolved on `[grid[k], grid[k+1]]`: the trapezoidal rule on
/// the two slopes misses the change in value by more than [`RESOLUTION`], or the
/// cubic Hermite interpolant has a maximum and a minimum inside while the slopes at
/// both ends have the same sign.
fn unresolved(grid: &[f64], s: &[Sample], k: usize) -> bool {
    let h = omega(grid[k + 1]) - omega(grid[k]);
    let (p0, p1, m0, m1) = (s[k].value, s[k + 1].value, s[k].slope * h, s[k + 1].slope * h);
    if ((p1 - p0) - 0.5 * (m0 + m1)).abs() > RESOLUTION * (p0.abs() + p1.abs()) {
        return true;
    }
    if m0 * m1 <= 0.0 {
        return false;
    }
    // p'(t) = a t^2 + b t + m0 on [0, 1]; two interior roots when its vertex lies inside
    // and has the other sign.
    let a = 6.0 * p0 + 3.0 * m0 - 6.0 * p1 + 3.0 * m1;
    let b = -6.0 * p0 - 4.0 * m0 + 6.0 * p1 - 2.0 * m1;
    if a == 0.0 {
        return false;
    }
    let t = -b / (2.0 * a);
    t > 0.0 && t < 1.0 && (m0 - b * b / (4.0 * a)) * m0 < 0.0
}

/// Appends the samples of every curve at the frequencies `grid` to `samples`.
fn sample_road(
    model: &Model,
    q0: f64,
    grid: &[f64],
    samples: &mut [Vec<Sample>; CURVES],
) -> Result<(), EvalError> {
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
            let road: [Sample; NDOF] = std::array::from_fn(|i| road_sample(&b, l, i, q0));
            for (c, s) in samples.iter_mut().enumerate() {
                s.push(curve(c, hz(b.omega[l]), |i| road[i]));
            }
        }
    }
    Ok(())
}

/// Inserts the new points (one inside each flagged interval, in order) into the grid
/// and the samples.
fn merge(grid: &mut Vec<f64>, samples: &mut [Vec<Sample>; CURVES], sub: &mut Subdivision) {
    let Subdivision { flagged, new_grid, new_samples, merged_grid, merged, .. } = sub;
    fn interleave<T: Copy>(old: &[T], new: &[T], flagged: &[usize], out: &mut Vec<T>) {
        out.clear();
        let mut next = flagged.iter().zip(new).peekable();
        for (k, &x) in old.iter().enumerate() {
            out.push(x);
            if let Some((_, &y)) = next.next_if(|(f, _)| **f == k) {
                out.push(y);
            }
        }
    }
    interleave(grid, new_grid, flagged, merged_grid);
    std::mem::swap(grid, merged_grid);
    for (s, n) in samples.iter_mut().zip(new_samples.iter()) {
        interleave(s, n, flagged, merged);
        std::mem::swap(s, merged);
    }
}

/// Sample of curve `c` at lane `l` of a batch (see [`crate::metrics`]'s curves).
fn sample(b: &Batch, l: usize, c: usize, q0: f64) -> Sample {
    curve(c, hz(b.omega[l]), |i| road_sample(b, l, i, q0))
}

/// The road acceleration of output `i` at lane `l` of a batch, as a curve sample.
fn road_sample(b: &Batch, l: usize, i: usize, q0: f64) -> Sample {
    let (value, slope) = b.acc(i, l);
    Sample { value: q0 * value, slope: q0 * slope }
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
    let Scratch { grid, samples, jobs, pending, extra } = scratch;
    seeded_grid(&modes, exc.band, COARSE_PER_DECADE, &SEEDS, grid);
    let q0 = exc.road_amplitude;

    for s in samples.iter_mut() {
        s.clear();
    }
    sample_road(model, q0, grid, samples)?;
    // Adaptive subdivision: an interval whose curve the samples do not resolve may
    // hide a maximum and a minimum between two samples of equal slope sign.
    // Only the intervals that the last round split are checked again.
    let Subdivision { check, .. } = &mut **extra;
    check.clear();
    check.extend(0..grid.len() - 1);
    for _ in 0..MAX_SUBDIVISIONS {
        let Subdivision { check, flagged, new_grid, new_samples, .. } = &mut **extra;
        flagged.clear();
        flagged.extend(
            check.iter().copied().filter(|&k| samples.iter().any(|s| unresolved(grid, s, k))),
        );
        // Interval k of the old grid becomes intervals k + j and k + j + 1 of the new
        // one, where j is its position among the flagged.
        check.clear();
        check.extend(flagged.iter().enumerate().flat_map(|(j, &k)| [k + j, k + j + 1]));
        if flagged.is_empty() {
            break;
        }
        new_grid.clear();
        new_grid.extend(flagged.iter().map(|&k| (grid[k] * grid[k + 1]).sqrt()));
        for s in new_samples.iter_mut() {
            s.clear();
        }
        sample_road(model, q0, new_grid, new_samples)?;
        merge(grid, samples, extra);
    }

    jobs.clear();
    for (c, s) in samples.iter().enumerate() {
        // A bracket's maximum is at least the lower of its two samples; one whose
        // interpolated maximum is below half of that bound elsewhere cannot be the peak.
        let floor = brackets(grid, s).map(|k| s[k].value.min(s[k + 1].value)).fold(0.0, f64::max);
        jobs.extend(
            brackets(grid, s)
                .filter(|&k| PRUNE_MARGIN * hermite_max(grid, s, k) >= floor)
                .map(|k| (c, Refinement::new(grid[k], s[k], grid[k + 1], s[k + 1], REL_TOL))),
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
    use crate::params::Params;
    use crate::testing::{DAMPERS, Lcg, assert_close, random_params};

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
        for (ro, fo) in r.outputs.iter().zip(&f.outputs) {
            let (a, b) = (ro.road.peak.map(|p| p.freq_hz), fo.road.peak.map(|p| p.freq_hz));
            if a.zip(b).is_some_and(|(a, b)| (a - b).abs() > 1e-7 * a) {
                panic!("{:?}: reference {:?}\nfast {:?}\n{p:?}", ro.dof, ro.road, fo.road);
            }
        }
        for m in Metric::all() {
            for d in 0..exc.drums.len() {
                let tol =
                    if matches!(m, Metric::PeakHz(_) | Metric::PeakAcc(_)) { 1e-7 } else { 1e-9 };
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
        for _ in 0..2000 {
            agrees(random_params(&mut rng), &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_on_lightly_damped_rollers() {
        // Every damper 10 to 1000 times weaker: zeta down to ~1e-4, peaks far narrower
        // than the coarse grid.
        let mut rng = Lcg::new(72);
        let mut scratch = Scratch::default();
        for _ in 0..1000 {
            let mut p = random_params(&mut rng);
            for c in DAMPERS {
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
        for k in 0..1000 {
            let mut p = random_params(&mut rng);
            p.c_s /= 10f64.powf(rng.uniform(0.0, 2.0));
            let modes = modes_fast(&Model::new(p).unwrap()).unwrap();
            let target = modes[k % modes.len()].natural_hz * rng.uniform(0.999, 1.001);
            p.k_s = p.m_s * (2.0 * std::f64::consts::PI * target).powi(2);
            agrees(p, &mut scratch);
        }
    }
}
