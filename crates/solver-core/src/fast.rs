//! The sweep's route to the metrics of docs/model.md section 6: the same definitions as
//! [`crate::metrics::evaluate`], computed with a fraction of the work.
//!
//! - Modes on the stack ([`crate::modes::modes_fast`]): Rayleigh functional
//!   iteration from the undamped modes, Francis QR where it cannot vouch for them.
//! - The road response sampled on a coarse log grid ([`COARSE_PER_DECADE`]) plus
//!   seeds at and around every mode: a resonance lies near its mode, so the seeds
//!   bracket the peaks and the coarse grid the broad, heavily damped ones.
//! - Intervals the samples do not resolve halved, round by round
//!   ([`MAX_SUBDIVISIONS`]), where a curve might reach the highest maximum it is
//!   known to have ([`RELEVANCE`]): a maximum hidden lower down cannot be a result.
//! - Every bracket of every curve that may hold the peak ([`PRUNE_MARGIN`]) refined
//!   by Brent's method on the slope (with a cubic Hermite step), all refinements in
//!   step: the points they need next are solved together by the batched kernel
//!   ([`crate::batch`]), in batches of 8, 4 or 2 lanes, the narrowest that holds
//!   them.
//! - The samples of all curves at one frequency sit side by side ([`Point`]), so
//!   that the checks over an interval run across the curves at once.
//!
//! Nothing allocates per frequency; the buffers live in a [`Scratch`] that a
//! worker thread reuses from one configuration to the next.

use crate::batch::{Batch, LANES, LaneOp, OnBatch, on_isa, transfer_batch, transfer_batch_then};
use crate::exposure::{Known, day_rms};
use crate::frf::omega;
use crate::metrics::{
    CURVES, DrumResults, EvalError, Excitation, Fallbacks, Metrics, STROKES, WEIGHTED, assemble,
    curve, drum_weights, hz, log_grid, seeded_grid, stroke_sample,
};
use crate::model::{Input, Model, NDOF};
use crate::modes::modes_fast_counted;
use crate::peaks::{Band, Extremum, PeakSearch, Refinement, Sample, hermite_slope, with_peak};
use crate::residues::WeightingTerms;
use crate::travel::static_sag;
use num_complex::Complex64 as C64;

/// Density of the coarse log grid of the fast route, points per decade. The
/// reference route uses 1000; the tests check that both find the same peaks.
pub const COARSE_PER_DECADE: usize = 6;

/// Seeds around each mode, in units of `zeta f_n`: the mode and a half-power
/// half-width on either side. (Five seeds, at half widths too, find the same peaks
/// on 40000 test rollers with more points; the subdivision resolves the rest.)
pub const SEEDS: [f64; 3] = [-1.0, 0.0, 1.0];

/// Relative tolerance of the refined peak frequencies: 3e-10, a third of the 1e-9
/// that the results promise (the reference route refines to a few ulps; the tests
/// hold the two within 1e-9 on thousands of rollers).
pub const REL_TOL: f64 = 3e-10;

/// A bracket is refined unless this multiple of its interpolated maximum is below a
/// value that another bracket's maximum is known to reach. Near a mode the seeds
/// space the samples one half-power half-width apart or closer, where the cubic
/// Hermite interpolant of a resonance `(1 + y^2)^-1/2` (y in half-widths) is within
/// `|f''''| h^4 / 384 = 9 / 384`, 2.3 %, of its peak: a margin of 25 % is ten times
/// that. (2.0 until the 0.05 [`RESOLUTION`]; 1.25 holds the peaks within 1e-9 of the
/// reference on 80000 test rollers and refines a fifth fewer brackets.)
pub const PRUNE_MARGIN: f64 = 1.25;

/// The samples of every curve at one frequency, curve `c` in lane `c` (the lanes
/// past [`CURVES`] stay zero): the checks over intervals run across the curves at
/// once.
#[derive(Clone, Copy, Debug, Default)]
struct Point {
    value: [f64; WIDTH],
    /// d value / dw.
    slope: [f64; WIDTH],
    /// Bit `c` set where curve `c`'s slope is positive: computed once per sample
    /// (across the batch's lanes), for the [`bracket_mask`] of every round.
    rising: u16,
    /// Bit `c` set where curve `c`'s slope is zero or negative (neither bit for NaN).
    falling: u16,
}

/// Lanes of a [`Point`]: the curves, padded to a multiple of the vector width.
const WIDTH: usize = 12;
const _: () = assert!(CURVES <= WIDTH);

impl Point {
    fn sample(&self, c: usize) -> Sample {
        Sample { value: self.value[c], slope: self.slope[c] }
    }
}

/// The maximum of the cubic Hermite interpolant of curve `c` over `[a, b]` (values
/// and slopes at both ends; `h` the interval in w), sampled at nine interior points.
fn hermite_max(h: f64, a: &Point, b: &Point, c: usize) -> f64 {
    let (p0, p1, m0, m1) = (a.value[c], b.value[c], a.slope[c] * h, b.slope[c] * h);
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
    jobs: Vec<(usize, Refinement)>,
    pending: Vec<(usize, f64)>,
    masks: Vec<(usize, u16)>,
    extra: Box<Subdivision>,
    fixed: Fixed,
    day: WeightingTerms,
    /// `H_drum` at the drum's points, for the operations' drum lines.
    drum_h: Vec<(f64, [C64; NDOF])>,
}

/// What depends on the excitation alone, computed for the first configuration a
/// thread evaluates and again only when the excitation changes: the coarse grid of
/// the band, and the weightings at the drum points.
#[derive(Debug, Default)]
struct Fixed {
    band: Option<Band>,
    drums_hz: Vec<f64>,
    coarse: Vec<f64>,
    weights: Vec<[f64; 2]>,
}

impl Fixed {
    fn update(&mut self, exc: &Excitation) {
        let same_drums = self.drums_hz.len() == exc.drums.len()
            && self
                .drums_hz
                .iter()
                .zip(&exc.drums)
                .all(|(f, d)| f.to_bits() == d.freq_hz.to_bits());
        if self.band != Some(exc.band) {
            log_grid(exc.band, COARSE_PER_DECADE, &mut self.coarse);
            self.band = Some(exc.band);
        }
        if !same_drums {
            self.weights = drum_weights(exc);
            self.drums_hz = exc.drums.iter().map(|d| d.freq_hz).collect();
        }
    }
}

/// Buffers of the adaptive subdivision. The samples stay where they were appended
/// (`sampled`); what is kept in frequency order is their index (`order`, beside the
/// grid), so a round moves 4 bytes per sample rather than a [`Point`] of 192.
#[derive(Debug, Default)]
struct Subdivision {
    check: Vec<usize>,
    flagged: Vec<usize>,
    new_grid: Vec<f64>,
    sampled: Vec<Point>,
    order: Vec<u32>,
    new_order: Vec<u32>,
    merged_grid: Vec<f64>,
    merged_order: Vec<u32>,
}

/// Rounds of subdivision at most (each halves the flagged intervals, in log f).
pub const MAX_SUBDIVISIONS: usize = 6;

/// An interval is resolved when the trapezoidal rule on the slopes reproduces the
/// change of value to this fraction of the values.
pub const RESOLUTION: f64 = 0.05;

/// ... or reproduces it to this fraction of the change itself (or of the slopes'
/// integral, whichever is larger), where that change is above [`FLOOR`] of the values:
/// a nearly flat stretch between a sample near a stationary point and a rising one
/// may hold a maximum and a minimum that the slopes alone do not reveal.
pub const RESOLUTION_OF_CHANGE: f64 = 0.2;

/// Changes below this fraction of the values are resolved by [`RESOLUTION`] alone: they
/// are rounding, far below it (the values and slopes are good to about 1e-15), and
/// above it a shoulder is real. (At 1e-3 the test passed over shoulders whose maximum
/// and minimum are 2e-6 of the value apart, and missed the peak of two rollers in the
/// agreement tests at a hundred times their counts; 1e-9 costs 0.4-0.8 % more samples.)
pub const FLOOR: f64 = 1e-9;

/// An interval unresolved for a curve is subdivided only where the curve might reach
/// the highest interior maximum it is known to have: where this multiple of its
/// higher sample, plus the change its slopes span over the interval, is at least the
/// lower sample of its highest bracket (see [`bracket_floors`]). Below that, a maximum
/// hidden in the interval would be lower than one already bracketed, and could be
/// neither the peak nor the band maximum. The seeds put samples a half-power
/// half-width from every mode, where a resonance is at about 1/sqrt 2 of its peak: a
/// resonance above the known maximum has a sample above half of it beside it, so a
/// factor of 2 leaves that margin. (With 2.0 every agreement test holds at thirty
/// times its counts; 1.0 held them at ten times; 0.5, which discards intervals at
/// the top of a curve, does not.) What is cut is mostly the sharp minima of
/// anti-resonances, which the trapezoidal test flags round after round.
pub const RELEVANCE: f64 = 2.0;

/// For each curve, the lower sample of its highest bracket of an interior maximum
/// (sample `k` is `at(k)`, `masks` from [`bracket_masks`]), a bound its highest
/// maximum reaches; zero for a curve with none. The subdivision's known maxima
/// ([`RELEVANCE`]) and the refinement's pruning floor ([`PRUNE_MARGIN`]).
fn bracket_floors<'a>(masks: &[(usize, u16)], at: impl Fn(usize) -> &'a Point) -> [f64; WIDTH] {
    let mut floor = [0.0f64; WIDTH];
    for &(k, m) in masks {
        let (a, b) = (at(k), at(k + 1));
        for (c, f) in floor.iter_mut().enumerate().filter(|(c, _)| m >> c & 1 == 1) {
            *f = f.max(a.value[c].min(b.value[c]));
        }
    }
    floor
}

/// Whether any curve is unresolved between `a` and `b` (`h` apart in w) where it
/// matters. Unresolved where the curve might reach its `known` maximum there
/// ([`RELEVANCE`]) and
/// - the trapezoidal rule on the two slopes misses the change in value by more than
///   [`RESOLUTION`] of the values or [`RESOLUTION_OF_CHANGE`] of the change,
/// - or the cubic Hermite interpolant has a maximum and a minimum inside while the
///   slopes at both ends have the same sign;
///
/// or where the slope [`heads_for_zero`] inside, from the interval before or after
/// (`near`), though both ends have the same sign: a shoulder's maximum and minimum
/// may sit there, too shallow for the trapezoidal rule over a long interval. That
/// maximum lies within the interval, where the slope falls linearly to zero from at
/// most that of the end beside it, so it is below the higher sample plus the change
/// the slopes span: relevant only if that reaches the `known` maximum.
/// Branch-free across the lanes.
#[inline(always)]
fn unresolved(h: f64, a: &Point, b: &Point, known: &[f64; WIDTH], near: &Neighbours) -> bool {
    let mut any = false;
    for c in 0..WIDTH {
        let (p0, p1, m0, m1) = (a.value[c], b.value[c], a.slope[c] * h, b.slope[c] * h);
        let rise = m0.abs() + m1.abs();
        let relevant = RELEVANCE * p0.max(p1) + rise >= known[c];
        let err = ((p1 - p0) - 0.5 * (m0 + m1)).abs();
        let values = p0.abs() + p1.abs();
        let change = (p1 - p0).abs().max(0.5 * rise).max(FLOOR * values);
        let coarse = (err > RESOLUTION * values) | (err > RESOLUTION_OF_CHANGE * change);
        // p'(t) = qa t^2 + qb t + m0 on [0, 1]; two interior roots when its vertex lies
        // inside and has the other sign. (qa = 0 gives t = inf or NaN: no roots.)
        let (qa, qb) = hermite_slope(p0, p1, m0, m1);
        let t = -qb / (2.0 * qa);
        let hidden =
            (m0 * m1 > 0.0) & (t > 0.0) & (t < 1.0) & ((m0 - qb * qb / (4.0 * qa)) * m0 < 0.0);
        let (s0, s1) = (a.slope[c], b.slope[c]);
        let shoulder = (s0 * s1 > 0.0)
            & (heads_for_zero(s0, near.before.slope[c], near.h_before, h)
                | heads_for_zero(s1, near.after.slope[c], near.h_after, h))
            & (p0.max(p1) + rise >= known[c]);
        any |= ((coarse | hidden) & relevant) | shoulder;
    }
    any
}

/// Whether the slope `s` at one end of an interval `h` wide, extrapolated linearly
/// from the slope `far` of the sample `h_far` beyond that end, reaches zero inside the
/// interval, no further than `h_far` from the end (as far as the two samples reach):
/// `far` and `s` of one sign, and `|s|` falling by more than itself over that
/// distance. False where there is no sample beyond (`h_far` zero).
#[inline(always)]
fn heads_for_zero(s: f64, far: f64, h_far: f64, h: f64) -> bool {
    (s * far > 0.0) & (s.abs() * h_far < (far.abs() - s.abs()) * h.min(h_far))
}

/// The samples beside an interval, for [`unresolved`]'s [`heads_for_zero`]: the one
/// before its lower end and the one after its upper end, each with its distance in w
/// (at the band's edges, the end itself at a distance of zero).
struct Neighbours<'a> {
    before: &'a Point,
    h_before: f64,
    after: &'a Point,
    h_after: f64,
}

/// Appends to `flagged` the intervals `k` of `check` (between samples `k` and `k + 1`)
/// that are [`unresolved`]: a [`LaneOp`], so that the curves' lanes are checked in
/// the widest vectors the CPU has. Sample `k` is `points[order[k]]`.
struct FlagUnresolved<'a> {
    grid: &'a [f64],
    points: &'a [Point],
    order: &'a [u32],
    known: &'a [f64; WIDTH],
    check: &'a [usize],
    flagged: &'a mut Vec<usize>,
}

impl LaneOp for FlagUnresolved<'_> {
    type Output = ();

    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let (grid, points, order) = (self.grid, self.points, self.order);
        // A loop, not a filter: a closure would be compiled apart, for the baseline.
        let n = order.len();
        let at = |i: usize| &points[order[i] as usize];
        let w = |i: usize| omega(grid[i]);
        for &k in self.check {
            let (before, after) = (k.saturating_sub(1), (k + 2).min(n - 1));
            let (w0, w1) = (w(k), w(k + 1));
            let near = Neighbours {
                before: at(before),
                h_before: w0 - w(before),
                after: at(after),
                h_after: w(after) - w1,
            };
            if unresolved(w1 - w0, at(k), at(k + 1), self.known, &near) {
                self.flagged.push(k);
            }
        }
    }
}

/// The samples of every curve at the first `n` lanes of a road batch (docs/model.md
/// section 6: the road acceleration of each output, then the weighted ones of
/// [`crate::metrics::WEIGHTED`], then the strokes), appended to `out`; or the first
/// lane whose H is not finite. The lanes the pivoted LU solved again are counted in
/// `pivoted`. An [`OnBatch`], so that the lanes are computed in the widest vectors the
/// CPU has; loops, not closures, which would be compiled apart.
struct Points<'a> {
    gs: &'a [[f64; NDOF]; 3],
    q0: f64,
    n: usize,
    out: &'a mut Vec<Point>,
    pivoted: &'a mut u64,
}

impl<const L: usize> OnBatch<L> for Points<'_> {
    type Output = Result<(), usize>;

    #[inline(always)]
    fn run<const FMA: bool>(self, b: &Batch<L>) -> Result<(), usize> {
        let Points { gs, q0, n, out, pivoted } = self;
        *pivoted += redone(b, n);
        for l in 0..L {
            let mut finite = true;
            for i in 0..NDOF {
                for x in [b.h_re[i][l], b.h_im[i][l], b.dh_re[i][l], b.dh_im[i][l]] {
                    finite &= x.is_finite();
                }
            }
            if !finite {
                return Err(l);
            }
        }
        let mut value = [[0.0; L]; WIDTH];
        let mut slope = [[0.0; L]; WIDTH];
        for i in 0..NDOF {
            for l in 0..L {
                let s = road_sample(b, l, i, q0);
                (value[i][l], slope[i][l]) = (s.value, s.slope);
            }
        }
        let mut f_hz = [0.0; L];
        for l in 0..L {
            f_hz[l] = hz(b.omega[l]);
        }
        for (c, dof, weighting) in WEIGHTED {
            let i = dof.index();
            let (mag, dlog_df) = weighting.magnitude_and_log_slope_lanes(&f_hz);
            for l in 0..L {
                let dlog_dw = dlog_df[l] / (2.0 * std::f64::consts::PI);
                value[c][l] = mag[l] * value[i][l];
                slope[c][l] = mag[l] * (slope[i][l] + value[i][l] * dlog_dw);
            }
        }
        for e in 0..3 {
            for l in 0..L {
                let s = stroke_lane(b, &gs[e], l, q0);
                (value[STROKES + e][l], slope[STROKES + e][l]) = (s.value, s.slope);
            }
        }
        const _: () = assert!(CURVES <= 16);
        let (mut rising, mut falling) = ([0u16; L], [0u16; L]);
        for c in 0..CURVES {
            for l in 0..L {
                rising[l] |= u16::from(slope[c][l] > 0.0) << c;
                falling[l] |= u16::from(slope[c][l] <= 0.0) << c;
            }
        }
        for l in 0..n {
            let mut p = Point { rising: rising[l], falling: falling[l], ..Point::default() };
            for c in 0..WIDTH {
                (p.value[c], p.slope[c]) = (value[c][l], slope[c][l]);
            }
            out.push(p);
        }
        Ok(())
    }
}

/// The road's stroke `|g . H| q0` of the isolator of row vector `g` at lane `l` of a
/// batch, as a curve sample.
#[inline(always)]
fn stroke_lane<const L: usize>(b: &Batch<L>, g: &[f64; NDOF], l: usize, q0: f64) -> Sample {
    let (mut d, mut dd) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
    for i in 0..NDOF {
        d += g[i] * C64::new(b.h_re[i][l], b.h_im[i][l]);
        dd += g[i] * C64::new(b.dh_re[i][l], b.dh_im[i][l]);
    }
    stroke_sample(d, dd, q0)
}

/// The isolators' row vectors `g_e` ([`crate::travel::Isolator::ALL`] order).
fn isolator_rows(model: &Model) -> [[f64; NDOF]; 3] {
    std::array::from_fn(|e| model.elements[e].g)
}

/// The road acceleration of output `i` at lane `l` of a batch, as a curve sample.
#[inline(always)]
fn road_sample<const L: usize>(b: &Batch<L>, l: usize, i: usize, q0: f64) -> Sample {
    let (value, slope) = b.acc(i, l);
    Sample { value: q0 * value, slope: q0 * slope }
}

/// Appends the samples of every curve at the frequencies `grid` to `out`.
/// Counts in `pivoted` the frequencies the kernel solved again by the pivoted LU.
fn sample_road(
    model: &Model,
    q0: f64,
    grid: &[f64],
    out: &mut Vec<Point>,
    pivoted: &mut u64,
) -> Result<(), EvalError> {
    for chunk in grid.chunks(LANES) {
        match chunk.len() {
            1..=2 => sample_chunk::<2>(model, q0, chunk, out, pivoted)?,
            3..=4 => sample_chunk::<4>(model, q0, chunk, out, pivoted)?,
            _ => sample_chunk::<LANES>(model, q0, chunk, out, pivoted)?,
        }
    }
    Ok(())
}

/// The frequencies among the first `n` lanes of `b` that the pivoted LU solved again.
fn redone<const L: usize>(b: &Batch<L>, n: usize) -> u64 {
    b.redone[..n].iter().filter(|&&r| r).count() as u64
}

/// [`sample_road`] for `chunk.len() <= L` frequencies, solved as one batch of `L` lanes
/// (a partly filled batch costs its width: the sweep picks the narrowest that fits).
fn sample_chunk<const L: usize>(
    model: &Model,
    q0: f64,
    chunk: &[f64],
    out: &mut Vec<Point>,
    pivoted: &mut u64,
) -> Result<(), EvalError> {
    let gs = isolator_rows(model);
    let omega = lanes::<L>(|l| chunk[l], chunk.len());
    let points = Points { gs: &gs, q0, n: chunk.len(), out, pivoted };
    transfer_batch_then(model, Input::Road, &omega, points)
        .map_err(|l| EvalError::NonFinite { input: "road", freq_hz: chunk[l.min(chunk.len() - 1)] })
}

/// Inserts the new frequencies (one inside each flagged interval, in order) and the
/// indices of their samples into the grid and its order.
fn merge(grid: &mut Vec<f64>, sub: &mut Subdivision) {
    let Subdivision { flagged, new_grid, order, new_order, merged_grid, merged_order, .. } = sub;
    fn interleave<T: Copy>(old: &[T], new: &[T], flagged: &[usize], out: &mut Vec<T>) {
        out.clear();
        let mut from = 0;
        for (&k, &y) in flagged.iter().zip(new) {
            out.extend_from_slice(&old[from..=k]);
            out.push(y);
            from = k + 1;
        }
        out.extend_from_slice(&old[from..]);
    }
    interleave(grid, new_grid, flagged, merged_grid);
    std::mem::swap(grid, merged_grid);
    interleave(order, new_order, flagged, merged_order);
    std::mem::swap(order, merged_order);
}

/// The first `n` frequencies of `f_hz` as a full batch of circular frequencies
/// (padded with the last one).
fn lanes<const L: usize>(f_hz: impl Fn(usize) -> f64, n: usize) -> [f64; L] {
    std::array::from_fn(|l| omega(f_hz(l.min(n - 1))))
}

/// Bit `c` set where the interval from `a` to `b` brackets an interior maximum of
/// curve `c` (as [`crate::peaks::brackets`]): the slope from positive to not
/// positive, and, where `b` is the band's upper edge (`last`), negative there (a
/// curve still level at the edge has no interior maximum in that interval).
#[inline(always)]
fn bracket_mask(a: &Point, b: &Point, last: bool) -> u16 {
    let mut m = a.rising & b.falling;
    if last {
        for c in 0..CURVES {
            m &= !(u16::from(b.slope[c] >= 0.0) << c);
        }
    }
    m
}

/// The intervals `k` (between samples `k` and `k + 1`; sample `k` is `at(k)`, of `n`)
/// that bracket an interior maximum of some curve, in order, each with its
/// [`bracket_mask`]: one pass over the samples for all the curves.
fn bracket_masks<'a>(n: usize, at: impl Fn(usize) -> &'a Point, masks: &mut Vec<(usize, u16)>) {
    let last = n.saturating_sub(2);
    masks.clear();
    for k in 0..n.saturating_sub(1) {
        let m = bracket_mask(at(k), at(k + 1), k == last);
        if m != 0 {
            masks.push((k, m));
        }
    }
}

/// The [`bracket_masks`] of the subdivision's samples in frequency order, into
/// `masks`, and their [`bracket_floors`].
fn ordered_brackets(sub: &Subdivision, masks: &mut Vec<(usize, u16)>) -> [f64; WIDTH] {
    let at = |k: usize| &sub.sampled[sub.order[k] as usize];
    bracket_masks(sub.order.len(), at, masks);
    bracket_floors(masks, at)
}

/// The brackets of interior maxima of curve `c`, in order, from [`bracket_masks`].
fn brackets_of(masks: &[(usize, u16)], c: usize) -> impl Iterator<Item = usize> + '_ {
    masks.iter().filter(move |(_, m)| *m >> c & 1 == 1).map(|&(k, _)| k)
}

/// The highest sample of every curve (the first of equals), as (index, value).
fn band_maxima<'a>(mut points: impl Iterator<Item = &'a Point>) -> ([usize; WIDTH], [f64; WIDTH]) {
    let first = points.next().expect("the grid has samples");
    let (mut at, mut best) = ([0; WIDTH], first.value);
    for (k, p) in points.enumerate().map(|(k, p)| (k + 1, p)) {
        for c in 0..WIDTH {
            if p.value[c] > best[c] {
                (at[c], best[c]) = (k, p.value[c]);
            }
        }
    }
    (at, best)
}

/// Evaluates every metric of docs/model.md section 6 for `model` under `exc`, as
/// [`crate::metrics::evaluate`] defines them, reusing `scratch`.
pub fn evaluate(
    model: &Model,
    exc: &Excitation,
    scratch: &mut Scratch,
) -> Result<Metrics, EvalError> {
    let mut fallbacks = Fallbacks::default();
    let modes = modes_fast_counted(model, &mut fallbacks)?;
    let pivoted = &mut fallbacks.pivoted_lanes;
    let Scratch { grid, jobs, pending, masks, extra, fixed, day, drum_h } = scratch;
    fixed.update(exc);
    seeded_grid(&modes, exc.band, &fixed.coarse, &SEEDS, grid);
    let q0 = exc.road_amplitude;

    let Subdivision { check, sampled, order, .. } = &mut **extra;
    sampled.clear();
    sample_road(model, q0, grid, sampled, pivoted)?;
    order.clear();
    order.extend(0..grid.len() as u32);
    // Adaptive subdivision: an interval whose curve the samples do not resolve may
    // hide a maximum and a minimum between two samples of equal slope sign.
    // Only the intervals that the last round split are checked again.
    check.clear();
    check.extend(0..grid.len() - 1);
    // The brackets of the samples as they stand, and their floors: kept up to date
    // after every round, for the next round's relevance test and the refinement.
    let mut floor = ordered_brackets(extra, masks);
    for _ in 0..MAX_SUBDIVISIONS {
        let Subdivision { check, flagged, new_grid, sampled, order, new_order, .. } = &mut **extra;
        flagged.clear();
        on_isa(
            model.isa(),
            FlagUnresolved { grid, points: sampled, order, known: &floor, check, flagged },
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
        new_order.clear();
        new_order.extend(sampled.len() as u32..(sampled.len() + new_grid.len()) as u32);
        sample_road(model, q0, new_grid, sampled, pivoted)?;
        merge(grid, extra);
        floor = ordered_brackets(extra, masks);
    }
    // `masks` and `floor` are those of the samples in frequency order: sample k of the
    // order is `point(k)`.
    let Subdivision { sampled, order, .. } = &**extra;
    let point = |k: usize| &sampled[order[k] as usize];
    jobs.clear();
    for (c, &floor) in floor[..CURVES].iter().enumerate() {
        jobs.extend(
            brackets_of(masks, c)
                .filter(|&k| {
                    let h = omega(grid[k + 1]) - omega(grid[k]);
                    PRUNE_MARGIN * hermite_max(h, point(k), point(k + 1), c) >= floor
                })
                .map(|k| {
                    let (a, b) = (point(k).sample(c), point(k + 1).sample(c));
                    (c, Refinement::new(grid[k], a, grid[k + 1], b, REL_TOL))
                }),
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
            *pivoted += match chunk.len() {
                1..=2 => refine_chunk::<2>(model, q0, chunk, jobs),
                3..=4 => refine_chunk::<4>(model, q0, chunk, jobs),
                _ => refine_chunk::<LANES>(model, q0, chunk, jobs),
            };
        }
    }
    let (at, best) = band_maxima((0..grid.len()).map(point));
    let searches: [PeakSearch; CURVES] = std::array::from_fn(|c| {
        let band_max = Extremum { freq_hz: grid[at[c]], value: best[c] };
        let refined = jobs.iter().filter(|(jc, _)| *jc == c).map(|(_, r)| r.result());
        with_peak(band_max, refined)
    });

    let gs = isolator_rows(model);
    let mut drums = DrumResults {
        acc: Vec::with_capacity(exc.drums.len()),
        stroke: Vec::with_capacity(exc.drums.len()),
        weights: &fixed.weights,
    };
    drum_h.clear();
    // Two lanes: a roller has one or two drum operating points.
    for chunk in exc.drums.chunks(2) {
        let b = transfer_batch::<2>(model, Input::Drum, &lanes(|l| chunk[l].freq_hz, chunk.len()));
        *pivoted += redone(&b, chunk.len());
        drum_h.extend(chunk.iter().enumerate().map(|(l, d)| {
            (d.freq_hz, std::array::from_fn(|i| C64::new(b.h_re[i][l], b.h_im[i][l])))
        }));
        drums.acc.extend(chunk.iter().enumerate().map(|(l, d)| {
            let w = b.omega[l];
            std::array::from_fn(|i| {
                let (hr, hi) = (b.h_re[i][l], b.h_im[i][l]);
                w * w * (hr * hr + hi * hi).sqrt() * d.amplitude
            })
        }));
        drums.stroke.extend(
            chunk
                .iter()
                .enumerate()
                .map(|(l, d)| gs.map(|g| stroke_lane(&b, &g, l, 1.0).value * d.amplitude)),
        );
    }
    fallbacks.unconverged_refinements = jobs.iter().filter(|(_, r)| r.gave_up()).count() as u64;
    let ops = if exc.operations.is_empty() {
        Vec::new()
    } else {
        day_rms(
            model,
            &exc.operations,
            model.params().h_s,
            &modes,
            Known { terms: day, drums: drum_h },
            &mut fallbacks,
        )
    };
    let mut metrics = assemble(modes, &searches, &drums, ops, static_sag(model), exc)?;
    metrics.fallbacks = fallbacks;
    Ok(metrics)
}

/// Feeds the refinements `(job, frequency)` of `chunk` (at most `L`) the curve at their
/// frequencies, solved as one batch of `L` lanes.
fn refine_chunk<const L: usize>(
    model: &Model,
    q0: f64,
    chunk: &[(usize, f64)],
    jobs: &mut [(usize, Refinement)],
) -> u64 {
    let gs = isolator_rows(model);
    let omega = lanes::<L>(|l| chunk[l].1, chunk.len());
    transfer_batch_then(model, Input::Road, &omega, Feed { gs: &gs, q0, chunk, jobs })
}

/// Feeds each refinement of `chunk` the sample of its curve at its lane of a road
/// batch, and returns the lanes the pivoted LU solved again ([`refine_chunk`]).
struct Feed<'a> {
    gs: &'a [[f64; NDOF]; 3],
    q0: f64,
    chunk: &'a [(usize, f64)],
    jobs: &'a mut [(usize, Refinement)],
}

impl<const L: usize> OnBatch<L> for Feed<'_> {
    type Output = u64;

    #[inline(always)]
    fn run<const FMA: bool>(self, b: &Batch<L>) -> u64 {
        let Feed { gs, q0, chunk, jobs } = self;
        for (l, &(j, _)) in chunk.iter().enumerate() {
            let (c, r) = &mut jobs[j];
            // One curve of a [`Point`].
            let stroke = |e: usize| stroke_lane(b, &gs[e], l, q0);
            r.feed(curve(*c, hz(b.omega[l]), |i| road_sample(b, l, i, q0), stroke));
        }
        redone(b, chunk.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DrumPoint;
    use crate::isa::Isa;
    use crate::metrics::{self, SearchOptions};
    use crate::modes::modes_fast;
    use crate::params::Params;
    use crate::testing::{DAMPERS, Lcg, assert_close, random_params, scaled};
    use crate::testing::{NumberKind, numbers};

    /// The fast route against the reference route: modes, peak frequencies and
    /// amplitudes and every other metric within 1e-9 relative (the results' promise
    /// for peak frequencies; the contract asks only 1e-7 of peaks).
    #[track_caller]
    fn agrees(p: Params, scratch: &mut Scratch) {
        agrees_under(p, &Excitation::reference(), scratch);
    }

    /// [`agrees`] under excitation `exc`.
    #[track_caller]
    fn agrees_under(p: Params, exc: &Excitation, scratch: &mut Scratch) {
        let model = Model::new(p).unwrap();
        let exc = exc.clone();
        let f = evaluate(&model, &exc, scratch).unwrap();
        let mut r = metrics::evaluate(&model, &exc, SearchOptions::default()).unwrap();
        // A shoulder whose maximum and minimum are closer together than the reference's
        // grid (0.23 %) is a peak its grid cannot see: where the peaks differ, the
        // reference looks again on a grid a hundred times finer.
        let peaks_differ =
            r.outputs.iter().zip(&f.outputs).any(|(ro, fo)| match (ro.road.peak, fo.road.peak) {
                (Some(a), Some(b)) => (a.freq_hz - b.freq_hz).abs() > 1e-9 * a.freq_hz,
                (a, b) => a.is_some() != b.is_some(),
            });
        if peaks_differ {
            r = metrics::evaluate(&model, &exc, SearchOptions::finer()).unwrap();
        }
        assert_eq!(r.modes.len(), f.modes.len());
        for (x, y) in r.modes.iter().zip(&f.modes) {
            assert_close(y.natural_hz, x.natural_hz, 1e-9 * x.natural_hz, "f_n");
            assert_close(y.zeta, x.zeta, 1e-9 * x.zeta.abs().max(1e-3), "zeta");
            assert_eq!((x.dominant, x.overdamped), (y.dominant, y.overdamped));
        }
        for (ro, fo) in r.outputs.iter().zip(&f.outputs) {
            let (a, b) = (ro.road.peak.map(|p| p.freq_hz), fo.road.peak.map(|p| p.freq_hz));
            if a.zip(b).is_some_and(|(a, b)| (a - b).abs() > 1e-9 * a) {
                panic!("{:?}: reference {:?}\nfast {:?}\n{p:?}", ro.dof, ro.road, fo.road);
            }
        }
        // The weighted rms of the operations and the day's exposure are integrals
        // to 1e-9 (reference) and 1e-6 (the sweep's estimate): held to 1e-7.
        let (rs, fs) = (numbers(&r), numbers(&f));
        assert_eq!(rs.len(), fs.len());
        for (x, y) in rs.iter().zip(&fs) {
            let tol = if x.kind == NumberKind::Day { 1e-7 } else { 1e-9 };
            match (x.value, y.value) {
                (None, None) => {}
                (Some(a), Some(b)) => assert_close(b, a, tol * a.abs(), &x.name),
                (a, b) => panic!("{}: reference {a:?}, fast {b:?} for {p:?}", x.name),
            }
        }
        for (ro, fo) in r.outputs.iter().zip(&f.outputs) {
            let (a, b) = (ro.road.band_max, fo.road.band_max);
            assert_close(b.value, a.value, 1e-9 * a.value, "band max");
        }
    }

    /// Three rollers whose road peak is a shoulder, on which the sweep missed the peak
    /// that the reference route finds: the first failures of the agreement tests at
    /// `CABSWEEP_AGREEMENT_SCALE=100` (200 000 random rollers, 100 000 with dampers to
    /// 1.2 of critical; each test stops at its first miss). Each curve rises through a
    /// maximum and a minimum 2e-6 to 2.5e-5 of the value apart and on; the shoulder's
    /// maximum is its highest interior one (docs/model.md section 6):
    /// - the body at 3.865 Hz, between samples at 3.83 and 4.08 Hz whose slopes are
    ///   both positive and whose values differ by 1.4e-4 of them: the trapezoidal rule
    ///   missed the change by all of it, but the change was below a [`FLOOR`] of 1e-3;
    /// - body pitch at 3.318 Hz (the sweep reported a lower peak at 2.169 Hz), the same
    ///   way, between 3.29 and 3.42 Hz;
    /// - cab pitch at 2.166 Hz, with dampers near critical, 0.01 Hz above a sample of the
    ///   coarse grid and 1 Hz below the next: the trapezoidal rule holds over that
    ///   interval, but the slope falls from 2.4e-3 to 2.5e-4 over the 0.044 Hz before
    ///   it ([`heads_for_zero`]).
    ///
    /// A fourth has a shoulder only 1e-8 of the value deep, its maximum and minimum
    /// 0.1 % apart at 1.467 Hz: the sweep finds it and the reference's grid (0.23 %) does
    /// not, until it looks again a hundred times finer ([`agrees_under`]).
    #[test]
    fn shallow_shoulders_that_the_sweep_missed_are_found() {
        let heavily_damped = Params {
            m_s: 105.24845408284604,
            m_c: 2385.176484337927,
            i_c: 394.1625827720272,
            m_b: 8460.356376971284,
            i_b: 7267.467039872867,
            k_s: 4186.627925856973,
            c_s: 423.4402284279337,
            k_c1: 127439.4473845557,
            c_c1: 11116.073184556511,
            k_c2: 105666.47691118726,
            c_c2: 3858.2588057154235,
            k_d: 1680579.3026664327,
            c_d: 115910.49728864476,
            k_t: 1014566.3695033657,
            c_t: 42399.69740431529,
            l1: 0.170590863044409,
            l2: 0.73087429801674,
            l3: 0.5110212482909534,
            l4: -0.712155510391101,
            l5: 1.0755753710533715,
            l6: 0.6351721198880125,
            l7: 1.455376586303876,
            ..Params::REFERENCE
        };
        let random = Params {
            m_s: 30.74996186455546,
            m_c: 576.5182726100021,
            i_c: 1233.5866816489445,
            m_b: 8192.661654598158,
            i_b: 7657.546927519007,
            k_s: 28119.59593300531,
            c_s: 379.6575184845305,
            k_c1: 117342.52032633038,
            c_c1: 2167.6292907534394,
            k_c2: 67029.19499367998,
            c_c2: 1523.8746365885027,
            k_d: 1738916.7088853326,
            c_d: 85817.1383376901,
            k_t: 455730.33610323264,
            c_t: 14110.581238581126,
            l1: 0.20036075806549627,
            l2: 0.9021192260150188,
            l3: 1.0253103564174668,
            l4: -0.93265271068119,
            l5: 1.6307207934079329,
            l6: 0.7090573206530659,
            l7: 1.424096090389603,
            ..Params::REFERENCE
        };
        let damped_pitch = Params {
            m_s: 157.91120965390493,
            m_c: 3378.288412854702,
            i_c: 359.4346251710467,
            m_b: 11332.735886516972,
            i_b: 6512.075764761067,
            k_s: 4764.895020457179,
            c_s: 169.8929369793148,
            k_c1: 171167.73232542153,
            c_c1: 27231.493510449574,
            k_c2: 173427.6909437546,
            c_c2: 4957.003730917205,
            k_d: 8582887.98719913,
            c_d: 312332.29655541305,
            k_t: 1678662.148784688,
            c_t: 175753.13778468125,
            l1: 0.3298869223675547,
            l2: 0.9167495210709427,
            l3: 0.6792119711004037,
            l4: -0.9433320918936386,
            l5: 1.2564691315722734,
            l6: 0.48858867614756907,
            l7: 1.12577215178798,
            ..Params::REFERENCE
        };
        let mut scratch = Scratch::default();
        agrees(heavily_damped, &mut scratch);
        agrees(random, &mut scratch);
        agrees(damped_pitch, &mut scratch);
        let finer_than_the_reference = Params {
            m_s: 219.73637788695422,
            m_c: 1275.3034871846428,
            i_c: 353.6002156280408,
            m_b: 19320.66566553046,
            i_b: 32861.03044380854,
            k_s: 31903.93679448394,
            c_s: 6349.7911838946875,
            k_c1: 105320.88213769917,
            c_c1: 18994.174291219526,
            k_c2: 60518.4720650186,
            c_c2: 916.6778752413918,
            k_d: 1584734.8650287478,
            c_d: 98553.8998366877,
            k_t: 468507.1972046158,
            c_t: 129646.31967442011,
            l1: 0.21110469806642457,
            l2: 0.7887087974797908,
            l3: 0.6281592441474269,
            l4: -1.123784479891717,
            l5: 1.1719824348514498,
            l6: 0.46292002528923304,
            l7: 1.4484132156648066,
            ..Params::REFERENCE
        };
        agrees(finer_than_the_reference, &mut scratch);
    }

    #[test]
    fn fast_route_agrees_with_the_reference_on_random_rollers() {
        let mut rng = Lcg::new(71);
        let mut scratch = Scratch::default();
        agrees(Params::REFERENCE, &mut scratch);
        for _ in 0..scaled(2000) {
            agrees(random_params(&mut rng), &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_through_a_driver_s_day() {
        // Every metric, the operations' and the exposure's among them, through
        // `evaluate` on random rollers (with laws on every other one) under the
        // reference excitation and three random operations, the first with the drum at
        // one of the excitation's points (its line from the drum metrics' H).
        let mut rng = Lcg::new(1216);
        let mut scratch = Scratch::default();
        for k in 0..scaled(12) {
            let mut p = random_params(&mut rng);
            if k % 2 == 1 {
                p = crate::testing::with_random_laws(&mut rng, p);
            }
            p.h_s = rng.uniform(0.3, 1.5);
            let mut operations: Vec<crate::exposure::Operation> =
                (0..3).map(|_| crate::exposure::tests::random_operation(&mut rng)).collect();
            operations[0].drum = Some(Excitation::reference().drums[k % 2]);
            agrees_under(p, &Excitation { operations, ..Excitation::reference() }, &mut scratch);
        }
    }

    #[test]
    fn the_fused_instruction_sets_give_the_same_bits() {
        // Every number of whole evaluations (modes, peaks, drum points, strokes, the
        // day with laws) on AVX-512 and on AVX2, each chosen explicitly, is the same
        // to the bit (compared through `{:?}`, which writes each f64's shortest
        // round-trip form): what lets the runner take the faster of the two. On a CPU
        // without both there is nothing to compare.
        let fused: Vec<Isa> = Isa::ALL.into_iter().filter(|i| i.available() && i.fused()).collect();
        if fused.len() < 2 {
            eprintln!("this CPU has {fused:?}: no two fused instruction sets to compare");
            return;
        }
        let mut rng = Lcg::new(1219);
        let mut unfused = 0;
        for k in 0..scaled(16) {
            let mut p = random_params(&mut rng);
            if k % 2 == 1 {
                p = crate::testing::with_random_laws(&mut rng, p);
            }
            let operations =
                (0..3).map(|_| crate::exposure::tests::random_operation(&mut rng)).collect();
            let exc = Excitation { operations, ..Excitation::reference() };
            let Ok(model) = Model::new(p) else { continue };
            let runs: Vec<String> = fused
                .iter()
                .map(|&isa| {
                    let on = model.clone().on(isa).expect("available");
                    format!("{:?}", evaluate(&on, &exc, &mut Scratch::default()))
                })
                .collect();
            assert_eq!(runs[0], runs[1], "{:?} and {:?} differ on roller {k}", fused[0], fused[1]);
            // The comparison sees the last bit: the baseline's separate multiply and add
            // give other bits.
            let plain = model.on(Isa::Baseline).expect("the baseline runs");
            let plain = evaluate(&plain, &exc, &mut Scratch::default());
            unfused += usize::from(format!("{plain:?}") != runs[0]);
        }
        assert!(unfused > 0, "the baseline gave the fused bits on every roller");
    }

    #[test]
    fn fast_route_agrees_on_lightly_damped_rollers() {
        // Every damper 10 to 1000 times weaker: zeta down to ~1e-4, peaks far narrower
        // than the coarse grid.
        let mut rng = Lcg::new(72);
        let mut scratch = Scratch::default();
        for _ in 0..scaled(1000) {
            let mut p = random_params(&mut rng);
            for c in DAMPERS {
                p.set(c, p.get(c) / 10f64.powf(rng.uniform(1.0, 3.0)));
            }
            agrees(p, &mut scratch);
        }
    }

    #[test]
    fn a_hidden_second_maximum_between_coincident_modes_is_found() {
        // Found by a 40000-roller run of the tests below: the seat tuned between two
        // cab modes 9 % apart gives the Wk-weighted seat curve two maxima 1.6 % apart
        // (1.586 and 1.611 Hz), closer than a 100-per-decade grid's spacing (2.3 %), and
        // the higher one hidden between two samples. Both routes find it, checked by a
        // scan of 40001 points over +-1 % (spacing 5e-7 relative against a peak width
        // of ~4 %: the scan's value is within ~1e-12 of the maximum); 1e-9 relative.
        let p = Params {
            m_s: 157.83082960042677,
            m_c: 701.8857697553561,
            i_c: 527.2857665315072,
            m_b: 24888.366726684653,
            i_b: 18197.70658118997,
            k_s: 16772.30559077562,
            c_s: 173.30222251978802,
            k_c1: 313284.2148834807,
            c_c1: 3338.5278530742416,
            k_c2: 180710.63546693244,
            c_c2: 5581.996797146176,
            k_d: 2147245.583792314,
            c_d: 65145.224158431694,
            k_t: 920721.4843127799,
            c_t: 1968.1618435571236,
            l1: 0.18953190177837048,
            l2: 0.9172788551708941,
            l3: 0.8172680992714343,
            l4: -1.1115037750191872,
            l5: 1.4373098276120349,
            l6: 0.7008685287113001,
            l7: 1.2425524454256869,
            ..Params::REFERENCE
        };
        let model = Model::new(p).unwrap();
        let exc = Excitation::reference();
        let weighted = |f: f64| {
            let t = crate::frf::transfer_with_slope(&model, Input::Road, omega(f));
            crate::iso2631::WK.magnitude(f) * t.acc(0) * exc.road_amplitude
        };
        let (f_max, max) = (0..=40_000)
            .map(|j| 1.6 * (1.0 + 0.01 * (f64::from(j) / 20_000.0 - 1.0)))
            .map(|f| (f, weighted(f)))
            .fold((0.0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
        assert!(weighted(1.586) < max * (1.0 - 1e-6), "the lower maximum is not the peak");
        let fast = evaluate(&model, &exc, &mut Scratch::default()).unwrap();
        let reference = metrics::evaluate(&model, &exc, SearchOptions::default()).unwrap();
        for m in [fast, reference] {
            let found = m.seat_comfort.road_weighted_max;
            assert_close(found.value, max, 1e-9 * max, "weighted seat maximum");
            assert_close(found.freq_hz, f_max, 1e-5 * f_max, "its frequency");
        }
    }

    #[test]
    fn fast_route_agrees_on_nearly_coincident_modes() {
        // The seat tuned onto another mode of the roller (within 0.1 %), lightly damped:
        // two modes a coupling-width apart, and peaks that merge or split.
        let mut rng = Lcg::new(73);
        let mut scratch = Scratch::default();
        for k in 0..scaled(1000) {
            let mut p = random_params(&mut rng);
            p.c_s /= 10f64.powf(rng.uniform(0.0, 2.0));
            let modes = modes_fast(&Model::new(p).unwrap()).unwrap();
            let target = modes[k % modes.len()].natural_hz * rng.uniform(0.999, 1.001);
            p.k_s = p.m_s * (2.0 * std::f64::consts::PI * target).powi(2);
            agrees(p, &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_over_bands_from_0_05_to_25_hz_and_drums_from_20_to_45_hz() {
        // Road bands with lower edges 0.05 to 2 Hz and upper edges 3 to 25 Hz (peaks at
        // the edges, modes outside the band), two drum points 20 to 45 Hz.
        let mut rng = Lcg::new(74);
        let mut scratch = Scratch::default();
        for _ in 0..scaled(1000) {
            let p = random_params(&mut rng);
            let lo = 0.05 * 40f64.powf(rng.next_f64());
            let hi = (3f64.max(3.0 * lo)) * (25.0 / 3f64.max(3.0 * lo)).powf(rng.next_f64());
            let d1 = rng.uniform(20.0, 32.0);
            let d2 = rng.uniform(33.0, 45.0);
            let exc = Excitation {
                road_amplitude: rng.uniform(0.002, 0.02),
                band: crate::Band::new(lo, hi).unwrap(),
                drums: vec![
                    DrumPoint { freq_hz: d1, amplitude: rng.uniform(0.5e-3, 2e-3) },
                    DrumPoint { freq_hz: d2, amplitude: rng.uniform(0.5e-3, 2e-3) },
                ],
                operations: Vec::new(),
            };
            agrees_under(p, &exc, &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_with_dampers_from_0_05_to_1_2_of_critical() {
        // Every damper set to a damping ratio of its own element, log-uniform in 0.05 to
        // 1.2 of critical for the mass it mainly carries (seat: m_s; each cab mount: half
        // the cab; drum and tire: half the body): from ringing modes to overdamped ones.
        let mut rng = Lcg::new(75);
        let mut scratch = Scratch::default();
        for _ in 0..scaled(1000) {
            let mut p = random_params(&mut rng);
            let mut zeta = || 0.05 * 24f64.powf(rng.next_f64());
            let critical = |k: f64, m: f64| 2.0 * (k * m).sqrt();
            p.c_s = zeta() * critical(p.k_s, p.m_s);
            p.c_c1 = zeta() * critical(p.k_c1, p.m_c / 2.0);
            p.c_c2 = zeta() * critical(p.k_c2, p.m_c / 2.0);
            p.c_d = zeta() * critical(p.k_d, p.m_b / 2.0);
            p.c_t = zeta() * critical(p.k_t, p.m_b / 2.0);
            agrees(p, &mut scratch);
        }
    }

    #[test]
    fn fast_route_agrees_with_element_laws() {
        // Random rollers with random laws on every element (loss factors to 0.4,
        // stiffness ratios to 3, orders down to 0.3, transition frequencies 1-40 Hz),
        // plus the corners a = 0.3 with r = 3 on the mounts and drum isolator: modes by
        // the sweep's route (the lanes' fixed point, or the shape rule with QR) against
        // the reference (the shape rule with faer), curves by the batched kernel with
        // laws against faer's LU, every metric within 1e-9 as everywhere else. All of
        // the default 1000 must agree. A longer run (CABSWEEP_AGREEMENT_SCALE) counts
        // the rollers that differ and allows 2 in 1000: heavily damped clusters where a
        // mode is ambiguous (measured 2 of 10000 at 10x; docs/benchmarks.md).
        let mut rng = Lcg::new(76);
        let n = scaled(1000);
        let mut differ = Vec::new();
        for k in 0..n {
            let p = random_params(&mut rng);
            let mut p = crate::testing::with_random_laws(&mut rng, p);
            if k % 10 == 0 {
                (p.a_c1, p.a_c2, p.a_d, p.r_c1, p.r_c2, p.r_d) = (0.3, 0.3, 0.3, 3.0, 3.0, 3.0);
            }
            // Each disagreement is a panic of `agrees`, caught and counted (its message
            // goes to the test's captured output).
            let ok = std::panic::catch_unwind(|| agrees(p, &mut Scratch::default())).is_ok();
            if !ok {
                differ.push(k);
            }
        }
        let allowed = if n <= 1000 { 0 } else { n / 500 };
        assert!(differ.len() <= allowed, "{} of {n} rollers differ: {differ:?}", differ.len());
    }

    #[test]
    fn each_fallback_is_counted_when_it_runs_and_the_numbers_still_agree() {
        // The reference roller takes none. Dampers 30x the reference's make every mode
        // overdamped-leaning, which the Rayleigh iteration refuses to start from: Francis
        // QR computes the spectrum (qr_spectra = 1). A seat damper 1e-4 of the reference's
        // leaves the seat's own resonance (sqrt(k_s / m_s), on the cab) so sharp that the
        // unpivoted L D L^T fails its pivot test at the frequencies sampled near it: those
        // lanes are solved again by the pivoted LU (pivoted_lanes > 0). In each case the
        // numbers agree with the reference route as everywhere else.
        let exc = Excitation::reference();
        let mut scratch = Scratch::default();
        let model = Model::new(Params::REFERENCE).unwrap();
        assert_eq!(evaluate(&model, &exc, &mut scratch).unwrap().fallbacks, Fallbacks::default());
        let mut heavy = Params::REFERENCE;
        for c in DAMPERS {
            heavy.set(c, heavy.get(c) * 30.0);
        }
        let f = evaluate(&Model::new(heavy).unwrap(), &exc, &mut scratch).unwrap().fallbacks;
        assert_eq!((f.qr_spectra, f.faer_spectra), (1, 0), "{f:?}");
        agrees(heavy, &mut scratch);
        let mut sharp = Params::REFERENCE;
        sharp.c_s *= 1e-4;
        let f = evaluate(&Model::new(sharp).unwrap(), &exc, &mut scratch).unwrap().fallbacks;
        assert!(f.pivoted_lanes > 0, "{f:?}");
        assert_eq!(f.unconverged_refinements, 0);
        agrees(sharp, &mut scratch);
    }

    #[test]
    fn a_peak_too_flat_for_its_values_is_refined_by_its_slopes() {
        // Found by a 30x run of the dampers test: the cab's road curve of this heavily
        // damped roller is so flat at its peak (6.5907 Hz) that over 1e-9 of frequency
        // its values differ by rounding alone, while its slope still falls linearly
        // through zero. The cubic through two such values put its step anywhere, and
        // the refinement stopped on a step below its tolerance 1.2e-9 short of the
        // maximum (the slope there 1.1e-9, positive). The slopes' secant must now
        // agree before a step ends it: within 1e-9 of the reference route, which
        // refines to a few ulps, as on every other roller.
        let p = Params {
            m_s: 178.2337051492814,
            m_c: 1025.3706125635542,
            i_c: 750.2826559225642,
            m_b: 3145.930990352411,
            i_b: 21627.825366600693,
            k_s: 28634.86671805544,
            c_s: 1160.0697522298617,
            k_c1: 48088.33227963413,
            c_c1: 861.352529395622,
            k_c2: 88250.69956170213,
            c_c2: 2126.5244139872334,
            k_d: 1857873.036852931,
            c_d: 31673.307010552744,
            k_t: 3155587.3719022074,
            c_t: 147298.8482034023,
            l1: 0.21696940025779268,
            l2: 1.0204549714105355,
            l3: 0.6521666154758541,
            l4: -1.0874020435584577,
            l5: 1.5148355573719527,
            l6: 0.6465049172391611,
            l7: 1.2625209671797806,
            ..Params::REFERENCE
        };
        agrees(p, &mut Scratch::default());
    }
}

#[cfg(test)]
mod edges {
    use super::*;
    use crate::exposure::{Direction, Operation};
    use crate::testing::{Lcg, edge_params};
    use crate::{DrumPoint, Model};

    /// Every roller of the admissible ranges, their edges most of all, ends: the
    /// sweep's route evaluates it or says why not, and never panics. The work is
    /// bounded by the iterations' limits (`eigen::MAX_BALANCE_SWEEPS` and 60 QR steps,
    /// `qep::MAX_OUTER_STEPS`, `peaks::MAX_ITERATIONS`, `MAX_SUBDIVISIONS`,
    /// `quadrature::MAX_PANELS`); what this measures against them is the time of the
    /// slowest evaluation, which a loop without a bound would take past any limit:
    /// 2 s (in the test build; the sweep takes well under 1 ms a roller). Operations
    /// at random speeds and roughnesses over their ranges too.
    #[test]
    fn every_roller_of_the_admissible_ranges_ends_evaluated_or_failed() {
        let mut rng = Lcg::new(2026);
        let mut scratch = Scratch::default();
        let (mut ok, mut failed) = (0, 0);
        for _ in 0..crate::testing::scaled(400) {
            let p = edge_params(&mut rng);
            let Ok(model) = Model::new(p) else {
                failed += 1;
                continue;
            };
            let drum = DrumPoint { freq_hz: rng.uniform(1.0, 500.0), amplitude: 1e-3 };
            let mut exc = Excitation { drums: vec![drum], ..Excitation::reference() };
            if rng.next_f64() < 0.5 {
                exc.operations = vec![Operation {
                    speed: rng.uniform(0.1, 100.0) / 3.6,
                    gd0: (1e-9f64.ln() * rng.next_f64()).exp(),
                    waviness: 2.0,
                    direction: Direction::DrumFirst,
                    drum: Some(drum),
                    hours: 8.0,
                }];
            }
            match evaluate(&model, &exc, &mut scratch) {
                Ok(m) => {
                    ok += 1;
                    assert!(m.modes.len() <= 5);
                }
                Err(e) => {
                    failed += 1;
                    assert!(!e.to_string().is_empty(), "a failure says why");
                }
            }
        }
        // Every one ends (the iterations are bounded: a hang is the suite's timeout,
        // a speed is the bench's to measure, not a unit test's).
        assert!(ok > 0 && failed > 0, "{ok} evaluated, {failed} failed");
    }
}
