//! Per-configuration metrics of docs/model.md section 6: road resonant peaks, drum
//! response at each operating point, combined peak and RMS, ISO 2631-1 a_w; and,
//! with operations, the weighted rms and daily exposure of sections 12-13.

pub use crate::drum::DrumPoint;
use crate::exposure::{Exposure, Operation, OperationRms, operation_rms};
pub use crate::fallbacks::Fallbacks;
use crate::frf::{Transfer, omega, transfer, transfer_with_slope};
use crate::iso2631::{WE, WK, Weighting};
use crate::model::{Dof, Input, Model, NDOF};
use crate::modes::{Mode, ModeError, modes};
use crate::peaks::{Band, Extremum, PeakSearch, Sample, search};
use crate::travel::{Isolator, deflection, static_sag};
use num_complex::Complex64 as C64;

/// What the roller is excited with: the road over a band, and the drum points.
#[derive(Clone, Debug, PartialEq)]
pub struct Excitation {
    /// Road profile amplitude q0, m.
    pub road_amplitude: f64,
    /// The road band ("low-frequency region").
    pub band: Band,
    /// Drum operating points.
    pub drums: Vec<DrumPoint>,
    /// The operations of a driver's day (docs/model.md sections 12-13); none for a
    /// study without `[[operation]]`.
    pub operations: Vec<Operation>,
}

impl Excitation {
    /// The reference excitation: road 0.01 m over 0.1 to 10 Hz; drum at 28 Hz, 1.9 mm
    /// and 35 Hz, 0.9 mm.
    pub fn reference() -> Self {
        Self {
            road_amplitude: 0.01,
            band: Band { lo_hz: 0.1, hi_hz: 10.0 },
            drums: vec![
                DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 },
                DrumPoint { freq_hz: 35.0, amplitude: 0.9e-3 },
            ],
            operations: Vec::new(),
        }
    }
}

/// Numerical settings of the peak search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchOptions {
    /// Log-spaced base grid density over the band, points per decade.
    pub points_per_decade: usize,
}

impl Default for SearchOptions {
    /// 1000 points per decade (0.23 % apart). At 100, two maxima 1.6 % apart between
    /// coincident modes were stepped over (a test in `fast` keeps that roller).
    fn default() -> Self {
        Self { points_per_decade: 1000 }
    }
}

impl SearchOptions {
    /// A grid a hundred times denser than the default (100 000 points per decade,
    /// 0.0023 % apart), for a second look where the sweep and the default grid find
    /// different peaks: a shoulder whose maximum and minimum are closer together than
    /// the default grid's spacing is a peak only this one resolves.
    pub fn finer() -> Self {
        Self { points_per_decade: 100 * Self::default().points_per_decade }
    }
}

/// The response of one output coordinate at one drum operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrumResponse {
    /// `a_d,i = w_d^2 |H_drum,i(w_d)| A_d` (m/s^2 or rad/s^2).
    pub acc: f64,
    /// `peak_i + a_d,i`; `None` without a road peak.
    pub combined_peak: Option<f64>,
    /// `sqrt((peak_i^2 + a_d,i^2) / 2)`; `None` without a road peak.
    pub combined_rms: Option<f64>,
}

/// Metrics of one output coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputMetrics {
    /// The coordinate.
    pub dof: Dof,
    /// Road acceleration `w^2 |H_road,i| q0`: resonant peak and band maximum.
    pub road: PeakSearch,
    /// One entry per drum point of the excitation, in order.
    pub drum: Vec<DrumResponse>,
}

/// ISO 2631-1 weighted acceleration of one output.
#[derive(Clone, Debug, PartialEq)]
pub struct Comfort {
    /// The weighting applied.
    pub weighting: &'static str,
    /// Maximum over the road band of `|W(f)| a_r(f)`.
    pub road_weighted_max: Extremum,
    /// `a_w = sqrt((W a_r)_max^2 + (W(f_d) a_d)^2) / sqrt 2`, one per drum point.
    pub aw: Vec<f64>,
}

/// The travel of the seat and the cab mounts ([`Isolator::ALL`] order), m.
#[derive(Clone, Debug, PartialEq)]
pub struct Travel {
    /// Static sag under gravity, positive in compression.
    pub sag: [f64; 3],
    /// The road's stroke `|D_e,road| q0`, its maximum over the band (refined).
    pub stroke_peak: [Extremum; 3],
    /// The drum's stroke `|D_e,drum(w_d)| A_d`, per drum point.
    pub stroke_drum: Vec<[f64; 3]>,
}

/// Everything computed for one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// Modes, ascending in natural frequency.
    pub modes: Vec<Mode>,
    /// Per output coordinate, in [`Dof::ALL`] order.
    pub outputs: [OutputMetrics; NDOF],
    /// Seat vertical with Wk.
    pub seat_comfort: Comfort,
    /// Cab pitch with We.
    pub cab_pitch_comfort: Comfort,
    /// The weighted rms of each operation of the excitation, in order.
    pub operations: Vec<OperationRms>,
    /// The daily exposure over the operations; `None` without operations.
    pub exposure: Option<Exposure>,
    /// Sag and strokes of the seat and the cab mounts (docs/model.md section 14).
    pub travel: Travel,
    /// The fallbacks the sweep's route took.
    pub fallbacks: Fallbacks,
}

/// Why a configuration could not be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// The eigenvalue solver failed.
    #[error(transparent)]
    Modes(#[from] ModeError),
    /// A response was NaN or infinite (a singular system).
    #[error("non-finite {input} response at {freq_hz} Hz (singular system)")]
    NonFinite {
        /// Which input.
        input: &'static str,
        /// Where.
        freq_hz: f64,
    },
}

/// The frequencies at which the road response is sampled: a log grid over the band
/// plus seeds at and around each mode's natural frequency, so that a lightly damped
/// peak narrower than the grid spacing is bracketed.
pub fn search_grid(modes: &[Mode], band: Band, opts: SearchOptions) -> Vec<f64> {
    let (mut coarse, mut grid) = (Vec::new(), Vec::new());
    log_grid(band, opts.points_per_decade, &mut coarse);
    seeded_grid(modes, band, &coarse, &SEEDS, &mut grid);
    grid
}

/// Offsets of the seeds around a mode, in units of `zeta f_n`.
const SEEDS: [f64; 7] = [-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0];

/// The log grid over `band` with `per_decade` points per decade (at least three),
/// both ends included, into `grid` (cleared first): the part of [`seeded_grid`] that
/// depends on the band alone.
pub(crate) fn log_grid(band: Band, per_decade: usize, grid: &mut Vec<f64>) {
    let decades = (band.hi_hz / band.lo_hz).log10();
    let n = ((decades * per_decade as f64).ceil() as usize + 1).max(3);
    let ratio = (band.hi_hz / band.lo_hz).ln();
    grid.clear();
    grid.extend((0..n - 1).map(|k| band.lo_hz * (ratio * k as f64 / (n - 1) as f64).exp()));
    grid.push(band.hi_hz);
}

/// [`search_grid`] from the log grid `coarse` over `band` ([`log_grid`]) and the
/// given seed offsets (in units of `zeta f_n`), into `grid` (cleared first).
pub(crate) fn seeded_grid(
    modes: &[Mode],
    band: Band,
    coarse: &[f64],
    seeds: &[f64],
    grid: &mut Vec<f64>,
) {
    grid.clear();
    grid.extend_from_slice(coarse);
    for m in modes.iter().filter(|m| !m.overdamped) {
        let seeded = seeds.iter().map(|&k| m.natural_hz * (1.0 + k * m.zeta));
        grid.extend(seeded.filter(|&f| f > band.lo_hz && f < band.hi_hz));
    }
    // The coarse grid is sorted: the stable sort finds it as one run, sorts the seeds
    // after it and merges the two (on the stack, for grids this short); a seed equal
    // to a point of the grid follows it.
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
}

fn checked(model: &Model, input: Input, freq_hz: f64) -> Result<Transfer, EvalError> {
    let t = transfer_with_slope(model, input, omega(freq_hz));
    if t.h.iter().chain(&t.dh).all(|z| z.re.is_finite() && z.im.is_finite()) {
        Ok(t)
    } else {
        Err(EvalError::NonFinite { input: input.name(), freq_hz })
    }
}

/// The road acceleration of output `i` (times `gain`) as a curve sample; slope in d/dw.
fn road_sample(t: &Transfer, i: usize, q0: f64) -> Sample {
    Sample { value: q0 * t.acc(i), slope: q0 * t.acc_slope(i) }
}

/// The weighted curve `|W(f)| a(f)` from a sample of `a` at `f_hz` (slopes in d/dw).
fn weighted(a: Sample, f_hz: f64, w: &Weighting) -> Sample {
    let (mag, dlog_df) = w.magnitude_and_log_slope(f_hz);
    let dlog_dw = dlog_df / (2.0 * std::f64::consts::PI);
    Sample { value: mag * a.value, slope: mag * (a.slope + a.value * dlog_dw) }
}

/// The curves searched for maxima: the road acceleration of each output (in
/// [`Dof::ALL`] order), then the Wk-weighted seat and the We-weighted cab pitch,
/// then the road's stroke `|D_e,road| q0` of each of [`Isolator::ALL`] from [`STROKES`].
pub(crate) const CURVES: usize = NDOF + 2 + 3;

/// The first stroke curve.
pub(crate) const STROKES: usize = NDOF + 2;

/// The weighted curves: (index among the curves, output weighted, weighting).
pub(crate) const WEIGHTED: [(usize, Dof, &Weighting); 2] =
    [(NDOF, Dof::Seat, &WK), (NDOF + 1, Dof::CabPitch, &WE)];

/// Sample of curve `c` (see [`CURVES`]) from a road transfer of `model`.
fn curve_sample(model: &Model, t: &Transfer, c: usize, q0: f64) -> Sample {
    let stroke = |e: usize| {
        let g = &model.elements[e].g;
        stroke_sample(deflection(g, &t.h), deflection(g, &t.dh), q0)
    };
    curve(c, hz(t.omega), |i| road_sample(t, i, q0), stroke)
}

/// The stroke `|D| q0` and its slope `q0 Re(conj(D) D') / |D|` from the deflection `D`
/// and its slope `dD`. `|D|` is `sqrt(re^2 + im^2)`, as the sweep's accelerations
/// ([`crate::batch::Batch::acc`]), not `hypot`: that guards, at several times the
/// cost, against an overflow or underflow that a deflection per metre of input
/// never comes near.
#[inline(always)]
pub(crate) fn stroke_sample(d: C64, dd: C64, q0: f64) -> Sample {
    let m = d.norm_sqr().sqrt();
    // Computed and then selected: branch-free across the lanes of a batch.
    let slope = q0 * (d.conj() * dd).re / m;
    Sample { value: q0 * m, slope: if m > 0.0 { slope } else { 0.0 } }
}

/// Sample of curve `c` at `f_hz`, given the road acceleration sample of an output and
/// the stroke sample of an isolator.
pub(crate) fn curve(
    c: usize,
    f_hz: f64,
    road: impl Fn(usize) -> Sample,
    stroke: impl Fn(usize) -> Sample,
) -> Sample {
    if c >= STROKES {
        return stroke(c - STROKES);
    }
    match WEIGHTED.iter().find(|w| w.0 == c) {
        Some(&(_, dof, w)) => weighted(road(dof.index()), f_hz, w),
        None => road(c),
    }
}

/// Hz from rad/s.
#[inline(always)]
pub(crate) fn hz(omega: f64) -> f64 {
    omega / (2.0 * std::f64::consts::PI)
}

/// Evaluates every metric of docs/model.md section 6 for `model` under `exc`: the
/// reference route (faer eigensolver, a dense grid of `opts.points_per_decade`,
/// each bracket refined in turn). [`crate::fast::evaluate`] is the sweep's route,
/// tested against this one.
pub fn evaluate(
    model: &Model,
    exc: &Excitation,
    opts: SearchOptions,
) -> Result<Metrics, EvalError> {
    let modes = modes(model)?;
    let grid = search_grid(&modes, exc.band, opts);
    let q0 = exc.road_amplitude;
    let road: Vec<Transfer> =
        grid.iter().map(|&f| checked(model, Input::Road, f)).collect::<Result<_, _>>()?;
    // Refinement evaluates off the grid; a non-finite value there turns into NaN and
    // is caught by the final check on every metric.
    let at = |f: f64| transfer_with_slope(model, Input::Road, omega(f));
    let searches: [PeakSearch; CURVES] = std::array::from_fn(|c| {
        let samples: Vec<Sample> = road.iter().map(|t| curve_sample(model, t, c, q0)).collect();
        search(&grid, &samples, |f| curve_sample(model, &at(f), c, q0))
    });
    let (drum_acc, drum_stroke): (Vec<[f64; NDOF]>, Vec<[f64; 3]>) = exc
        .drums
        .iter()
        .map(|d| {
            let w = omega(d.freq_hz);
            let h = transfer(model, Input::Drum, w);
            let acc = std::array::from_fn(|i| w * w * h[i].norm() * d.amplitude);
            let stroke = Isolator::ALL
                .map(|e| deflection(&model.elements[e.index()].g, &h).norm() * d.amplitude);
            (acc, stroke)
        })
        .unzip();
    let modes_hz: Vec<f64> = modes.iter().map(|m| m.natural_hz).collect();
    let h_s = model.params().h_s;
    let ops = exc.operations.iter().map(|op| operation_rms(model, op, h_s, &modes_hz)).collect();
    let weights = drum_weights(exc);
    let drums = DrumResults { acc: drum_acc, stroke: drum_stroke, weights: &weights };
    assemble(modes, &searches, &drums, ops, static_sag(model), exc)
}

/// The drum's response at each drum point: `acc[d][i]` of each output, `stroke[d][e]`
/// of each isolator (`|D_e,drum(w_d)| A_d`); `weights[d][k]` the magnitude of the
/// weighting of `WEIGHTED[k]` there ([`drum_weights`]).
pub(crate) struct DrumResults<'a> {
    pub(crate) acc: Vec<[f64; NDOF]>,
    pub(crate) stroke: Vec<[f64; 3]>,
    pub(crate) weights: &'a [[f64; 2]],
}

/// `|W(f_d)|` of each weighting of [`WEIGHTED`] at each drum point of `exc`.
pub(crate) fn drum_weights(exc: &Excitation) -> Vec<[f64; 2]> {
    exc.drums.iter().map(|d| WEIGHTED.map(|(_, _, w)| w.magnitude(d.freq_hz))).collect()
}

/// The metrics from the modes, the searches of the [`CURVES`], the drum's response at
/// each drum point, the weighted rms of each operation and the static sag; checks
/// that all are finite.
pub(crate) fn assemble(
    modes: Vec<Mode>,
    searches: &[PeakSearch; CURVES],
    drums: &DrumResults<'_>,
    operations: Vec<OperationRms>,
    sag: [f64; 3],
    exc: &Excitation,
) -> Result<Metrics, EvalError> {
    let drum_acc = &drums.acc;
    let outputs = Dof::ALL.map(|dof| {
        let i = dof.index();
        let road = searches[i];
        let drum = drum_acc
            .iter()
            .map(|acc| {
                let a = acc[i];
                DrumResponse {
                    acc: a,
                    combined_peak: road.peak.map(|p| p.value + a),
                    combined_rms: road.peak.map(|p| ((p.value * p.value + a * a) / 2.0).sqrt()),
                }
            })
            .collect();
        OutputMetrics { dof, road, drum }
    });
    let comfort = |k: usize| {
        let (c, dof, w) = WEIGHTED[k];
        let max = searches[c].band_max;
        let aw = drums
            .weights
            .iter()
            .zip(drum_acc)
            .map(|(weights, acc)| {
                let wd = weights[k] * acc[dof.index()];
                ((max.value * max.value + wd * wd) / 2.0).sqrt()
            })
            .collect();
        Comfort { weighting: w.name, road_weighted_max: max, aw }
    };
    let metrics = Metrics {
        seat_comfort: comfort(0),
        cab_pitch_comfort: comfort(1),
        modes,
        outputs,
        exposure: (!operations.is_empty()).then(|| {
            let hours: Vec<(OperationRms, f64)> =
                operations.iter().zip(&exc.operations).map(|(r, op)| (*r, op.hours)).collect();
            Exposure::of(&hours)
        }),
        operations,
        travel: Travel {
            sag,
            stroke_peak: std::array::from_fn(|e| searches[STROKES + e].band_max),
            stroke_drum: drums.stroke.clone(),
        },
        fallbacks: Fallbacks::default(),
    };
    if metrics.all_finite() {
        Ok(metrics)
    } else {
        Err(EvalError::NonFinite { input: "road or drum", freq_hz: f64::NAN })
    }
}

impl Metrics {
    fn all_finite(&self) -> bool {
        let ext = |e: &Extremum| e.value.is_finite() && e.freq_hz.is_finite();
        self.outputs.iter().all(|o| {
            o.road.peak.as_ref().is_none_or(ext)
                && ext(&o.road.band_max)
                && o.drum.iter().all(|d| d.acc.is_finite())
        }) && [&self.seat_comfort, &self.cab_pitch_comfort]
            .iter()
            .all(|c| ext(&c.road_weighted_max) && c.aw.iter().all(|a| a.is_finite()))
            && self.operations.iter().all(|r| {
                r.seat_z.is_finite()
                    && r.seat_x.is_finite()
                    && r.cab_pitch.is_finite()
                    && r.stroke.iter().all(|s| s.is_finite())
            })
            && self.travel.sag.iter().all(|s| s.is_finite())
            && self.travel.stroke_peak.iter().all(ext)
            && self.travel.stroke_drum.iter().flatten().all(|s| s.is_finite())
    }

    /// The metrics of output `dof`.
    pub fn output(&self, dof: Dof) -> &OutputMetrics {
        &self.outputs[dof.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::testing::{Lcg, NumberKind, assert_close, assert_rel, numbers, random_params};

    fn reference_metrics() -> Metrics {
        let exc = Excitation {
            drums: vec![DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 }],
            ..Excitation::reference()
        };
        evaluate(&Model::new(Params::REFERENCE).unwrap(), &exc, SearchOptions::default()).unwrap()
    }

    #[test]
    fn reference_roller_matches_the_independent_implementation() {
        assert_section_10(&reference_metrics());
    }

    #[test]
    fn the_element_law_route_with_the_default_laws_reproduces_section_10() {
        // docs/model.md section 11: its defaults give the model of sections 2-10. A model
        // with the defaults forced through the element-law route (A element by element,
        // the modes by the fixed point, the batched kernel with laws) must reproduce
        // section 10 too, by the reference route and by the sweep's; and, closer than
        // section 10's printed digits, every metric of the viscous route: 1e-10
        // relative (both are direct solves of the same A(w), summed in another order),
        // but the sweep's peak frequencies, which it refines to within
        // `fast::REL_TOL` (the reference route to a few ulps).
        let mut model = Model::new(Params::REFERENCE).unwrap();
        model.frequency_dependent = true;
        let exc = Excitation {
            drums: vec![DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 }],
            ..Excitation::reference()
        };
        let viscous = reference_metrics();
        let laws = evaluate(&model, &exc, SearchOptions::default()).unwrap();
        let fast = crate::fast::evaluate(&model, &exc, &mut crate::fast::Scratch::default());
        let fast = fast.unwrap();
        for (m, peak_hz_tol) in [(&laws, 1e-10), (&fast, crate::fast::REL_TOL)] {
            assert_section_10(m);
            let (xs, ys) = (numbers(&viscous), numbers(m));
            assert_eq!(xs.len(), ys.len());
            for (x, y) in xs.iter().zip(&ys) {
                let (a, b) = (x.value.unwrap(), y.value.unwrap());
                let tol = if x.kind == NumberKind::PeakHz { peak_hz_tol } else { 1e-10 };
                assert_close(b, a, tol * a.abs(), &x.name);
            }
            for (x, y) in viscous.modes.iter().zip(&m.modes) {
                assert_close(y.natural_hz, x.natural_hz, 1e-10 * x.natural_hz, "f_n");
                assert_close(y.zeta, x.zeta, 1e-10, "zeta");
            }
        }
    }

    /// docs/model.md section 10: a separate NumPy/SciPy implementation, printed to 5-6
    /// significant digits; tolerance half a unit of the last printed digit, relative
    /// (5e-5 for 4-5 digits, 5e-6 for 6, 5e-4 for the damping ratios' 4).
    #[track_caller]
    fn assert_section_10(m: &Metrics) {
        let f = [1.8002, 1.8999, 2.1904, 2.8247, 4.5091];
        let z = [0.2658, 0.1263, 0.1864, 0.1156, 0.1472];
        assert_eq!(m.modes.len(), 5);
        for k in 0..5 {
            assert_rel(m.modes[k].natural_hz, f[k], 5e-5, "natural frequency");
            assert_rel(m.modes[k].zeta, z[k], 5e-4, "damping ratio");
        }
        let seat = m.output(Dof::Seat);
        let pitch = m.output(Dof::CabPitch);
        assert_rel(seat.road.peak.unwrap().freq_hz, 2.27165, 5e-6, "seat peak f");
        assert_rel(seat.road.peak.unwrap().value, 11.3874, 5e-6, "seat peak a");
        assert_rel(pitch.road.peak.unwrap().freq_hz, 2.02835, 5e-6, "pitch peak f");
        assert_rel(pitch.road.peak.unwrap().value, 5.3406, 5e-5, "pitch peak a");
        assert_rel(seat.drum[0].acc, 0.00173769, 5e-6, "seat drum");
        assert_rel(m.output(Dof::Body).drum[0].acc, 1.35754, 5e-6, "body drum");
        assert_rel(m.seat_comfort.aw[0], 4.89102, 5e-6, "seat a_w");
        assert_rel(m.cab_pitch_comfort.aw[0], 1.92676, 5e-6, "cab pitch a_w");
    }

    #[test]
    fn peaks_agree_with_a_dense_brute_force_search() {
        // Independent route: 20000 log-spaced points, then golden-section on the values
        // (accurate to ~1e-8 in frequency, ~1e-15 in value).
        let mut rng = Lcg::new(31);
        let exc = Excitation::reference();
        for _ in 0..8 {
            let model = Model::new(random_params(&mut rng)).unwrap();
            let m = evaluate(&model, &exc, SearchOptions::default()).unwrap();
            let acc = |f: f64| {
                let w = omega(f);
                transfer(&model, Input::Road, w).map(|h| w * w * h.norm() * exc.road_amplitude)
            };
            let grid = exc.band.log_grid(20_000);
            let all: Vec<[f64; NDOF]> = grid.iter().map(|&f| acc(f)).collect();
            for dof in Dof::ALL {
                let i = dof.index();
                let a = |f: f64| acc(f)[i];
                let vals: Vec<f64> = all.iter().map(|v| v[i]).collect();
                let interior: Vec<usize> = (1..grid.len() - 1)
                    .filter(|&k| vals[k] > vals[k - 1] && vals[k] >= vals[k + 1])
                    .collect();
                let best = interior.iter().copied().max_by(|&x, &y| vals[x].total_cmp(&vals[y]));
                match (best, m.output(dof).road.peak) {
                    (None, None) => {}
                    (Some(k), Some(p)) => {
                        let (mut lo, mut hi) = (grid[k - 1], grid[k + 1]);
                        let g = (5f64.sqrt() - 1.0) / 2.0;
                        for _ in 0..100 {
                            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                            if a(x1) < a(x2) { lo = x1 } else { hi = x2 }
                        }
                        let f = 0.5 * (lo + hi);
                        // Tolerances: 1e-7 in frequency (golden section's limit on a flat
                        // top), 1e-12 in value.
                        assert_rel(p.freq_hz, f, 1e-7, dof.name());
                        assert_rel(p.value, a(f), 1e-12, dof.name());
                    }
                    (b, p) => panic!("{}: brute force {b:?} vs search {p:?}", dof.name()),
                }
            }
        }
    }

    #[test]
    fn a_lightly_damped_seat_resonance_is_found_in_the_full_model() {
        // A stiff, barely damped seat (7.8 Hz, clear of the cab and body modes;
        // c_s = 2 N s/m and light cab mounts leave it zeta ~ 1e-3 from coupling):
        // a peak ~0.2 % wide, far narrower than the 2.3 % spacing of the base grid. It must still be found, at the seat mode,
        // and be higher than any value on a dense grid around it.
        let mut p = Params::REFERENCE;
        p.k_s = 2.0e5;
        p.c_s = 2.0;
        p.c_c1 = 300.0;
        p.c_c2 = 300.0;
        let model = Model::new(p).unwrap();
        let exc = Excitation::reference();
        let m = evaluate(&model, &exc, SearchOptions::default()).unwrap();
        let seat_mode = m.modes.iter().find(|x| x.dominant == Dof::Seat).unwrap();
        assert!(seat_mode.zeta < 2e-3, "{seat_mode:?}");
        let peak = m.output(Dof::Seat).road.peak.unwrap();
        // Within a few half-power widths (2 zeta) of the mode.
        let rel = (peak.freq_hz / seat_mode.natural_hz - 1.0).abs();
        assert!(rel < 3.0 * seat_mode.zeta, "peak {peak:?} vs mode {seat_mode:?}");
        let a = |f: f64| {
            let w = omega(f);
            w * w * transfer(&model, Input::Road, w)[0].norm() * exc.road_amplitude
        };
        let around = Band::new(peak.freq_hz * 0.98, peak.freq_hz * 1.02).unwrap();
        let dense = around.log_grid(40_001).into_iter().map(a).fold(0.0, f64::max);
        // Dense spacing 1e-6 relative: its maximum is below the refined peak by at most
        // ~(1e-6 / zeta)^2 ~ 1e-6 relative.
        assert!(peak.value >= dense * (1.0 - 1e-12), "{} < {dense}", peak.value);
        assert!(peak.value <= dense * (1.0 + 1e-5));
        // A grid alone (the base grid, no refinement) sees about half of it.
        let coarse = exc.band.log_grid(201).into_iter().map(a).fold(0.0, f64::max);
        assert!(coarse < 0.6 * peak.value, "coarse {coarse} vs {}", peak.value);
    }

    /// The reference roller with the cab mounts, the drum isolator and the tire `s`
    /// times stiffer: cab and body then follow the base motion rigidly, and the seat is a
    /// single degree of freedom on a moving base.
    fn rigid_roller(s: f64) -> Params {
        let mut p = Params::REFERENCE;
        p.k_c1 *= s;
        p.k_c2 *= s;
        p.k_d *= s;
        p.k_t *= s;
        p
    }

    /// The seat's base (the point at l1 on the cab) for the rigid-body motion with the
    /// tire's lower end at `tire` and the drum axle at `drum`: every deflection zero
    /// (docs/model.md sections 2 and 9).
    fn rigid_seat_base(p: &Params, tire: f64, drum: f64) -> f64 {
        let phi_b = (drum - tire) / (p.l5 + p.l7);
        let z_b = tire + p.l5 * phi_b;
        let phi_c = phi_b * (p.l6 - p.l4) / (p.l2 + p.l3);
        let z_c = z_b + p.l6 * phi_b - p.l2 * phi_c;
        z_c + p.l1 * phi_c
    }

    /// Brute-force supremum over time of the two-tone signal
    /// `a sin(2 pi fa t) + b sin(2 pi fb t + phase)`: at each of `n` crests of the first
    /// tone, golden-section search for the local maximum between it and the nearest
    /// crest of the second. The crests' relative phase is equidistributed for
    /// incommensurate frequencies, so the best of them approaches the supremum.
    fn two_tone_sup(a: f64, fa: f64, b: f64, fb: f64, phase: f64, n: usize) -> f64 {
        use std::f64::consts::TAU;
        let x = |t: f64| a * (TAU * fa * t).sin() + b * (TAU * fb * t + phase).sin();
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let mut best = f64::NEG_INFINITY;
        for k in 0..n {
            let ta = (k as f64 + 0.25) / fa;
            let tb = ((fb * ta - 0.25 + phase / TAU).round() + 0.25 - phase / TAU) / fb;
            let (mut lo, mut hi) = (ta.min(tb), ta.max(tb));
            for _ in 0..100 {
                let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if x(x1) < x(x2) { lo = x1 } else { hi = x2 }
            }
            best = best.max(x(ta)).max(x(tb)).max(x(0.5 * (lo + hi)));
        }
        best
    }

    /// Brute-force RMS over `periods` periods of the first tone of the same signal
    /// (midpoint rule, 64 samples per period of the faster tone).
    fn two_tone_rms(a: f64, fa: f64, b: f64, fb: f64, phase: f64, periods: usize) -> f64 {
        use std::f64::consts::TAU;
        let t_end = periods as f64 / fa;
        let m = periods * 64 * (fb / fa).ceil() as usize;
        let dt = t_end / m as f64;
        let sum: f64 = (0..m)
            .map(|i| {
                let t = (i as f64 + 0.5) * dt;
                let x = a * (TAU * fa * t).sin() + b * (TAU * fb * t + phase).sin();
                x * x
            })
            .sum();
        (sum / m as f64).sqrt()
    }

    #[test]
    fn seat_metrics_of_a_rigid_roller_match_the_sdof_closed_form_and_the_two_tone_signal() {
        // Independent references: (1) the single-degree-of-freedom limit: with cab mounts,
        // drum isolator and tire S = 1e6 times stiffer, cab and body follow the road and
        // the drum rigidly (their modes move from ~2-5 Hz to ~1.9-4.5 kHz), so the seat is
        // the textbook mass m_s on k_s, c_s over a base moving by B_road q0 or B_drum A_d,
        // B from the rigid-body motion of docs/model.md section 9; its acceleration
        // w^2 |T(w)| B peaks where the closed-form cubic says (crate::testing). (2) The
        // two-tone signal itself: docs/model.md section 6 defines the combined peak as the
        // worst instantaneous amplitude of P sin(w_p t) + D sin(w_d t + phi) and the RMS
        // as its RMS, both computed here by brute force in the time domain.
        //
        // Tolerances of (1): the flexibility left in the stiffened elements changes the
        // seat's base motion at frequency f by ~(f / f_1)^2 relative, f_1 ~ 1.9 kHz the
        // lowest stiffened mode (as 1 / S: measured 1.6e-6 and 1.9e-6 in frequency and
        // value at the 2.3 Hz peak, 3.4e-5 at 10 Hz, 2.1e-4 at 28 Hz). Each quantity is
        // held to 3 (f / 1800 Hz)^2. Round-off grows as S (cond ~ S k_c / k_s ~ 1e7 here):
        // ~1e-7, below every tolerance; at S = 1e7 it would reach the peak's.
        const S: f64 = 1e6;
        let tol = |f: f64| 3.0 * (f / 1800.0).powi(2);
        let p = rigid_roller(S);
        let (q0, fd, ad) = (0.01, 28.0, 1.9e-3);
        let exc = Excitation {
            road_amplitude: q0,
            band: Band { lo_hz: 0.1, hi_hz: 10.0 },
            drums: vec![DrumPoint { freq_hz: fd, amplitude: ad }],
            operations: Vec::new(),
        };
        let m = evaluate(&Model::new(p).unwrap(), &exc, SearchOptions::default()).unwrap();
        let seat = m.output(Dof::Seat);
        let acc = |f: f64| {
            let w = omega(f);
            w * w * crate::testing::sdof_transmissibility(p.m_s, p.k_s, p.c_s, w).norm()
        };
        let (b_road, b_drum) = (rigid_seat_base(&p, 1.0, 0.0), rigid_seat_base(&p, 0.0, 1.0));
        let zeta = p.c_s / (2.0 * (p.k_s * p.m_s).sqrt());
        let f_n = (p.k_s / p.m_s).sqrt() / (2.0 * std::f64::consts::PI);
        let f_peak = f_n * crate::testing::sdof_acc_peak_ratio(zeta);
        let peak = seat.road.peak.unwrap();
        assert_rel(peak.freq_hz, f_peak, tol(f_peak), "seat peak frequency");
        let p_sdof = acc(f_peak) * b_road.abs() * q0;
        assert_rel(peak.value, p_sdof, tol(f_peak), "seat peak value");
        // Above the peak w^2 |T| dips and then rises as w c_s / m_s: the band maximum is
        // the upper edge, 10 Hz (the grid's last point, 1e-12).
        let band_max = seat.road.band_max;
        assert_close(band_max.freq_hz, 10.0, 1e-12, "band maximum at the upper edge");
        assert_rel(band_max.value, acc(10.0) * b_road.abs() * q0, tol(10.0), "band maximum");
        let d_sdof = acc(fd) * b_drum.abs() * ad;
        let drum = seat.drum[0];
        assert_rel(drum.acc, d_sdof, tol(fd), "seat drum response");
        // A limit, not a coincidence: 10 times less stiff, 10 times further off (8..12).
        let m5 =
            evaluate(&Model::new(rigid_roller(S / 10.0)).unwrap(), &exc, SearchOptions::default())
                .unwrap();
        let ratio = (m5.output(Dof::Seat).drum[0].acc / d_sdof - 1.0) / (drum.acc / d_sdof - 1.0);
        assert!((8.0..12.0).contains(&ratio), "deviation ratio {ratio}");

        // The combined metrics against the closed forms: the same relative tolerances,
        // weighted by the two components' shares.
        let (cp, cr) = (drum.combined_peak.unwrap(), drum.combined_rms.unwrap());
        let tol_sum = (p_sdof * tol(f_peak) + d_sdof * tol(fd)) / (p_sdof + d_sdof);
        assert_rel(cp, p_sdof + d_sdof, tol_sum, "combined peak vs closed form");
        // (2) The combined metrics against the two-tone signal of the solver's own peak and
        // drum response (P = 1.39, D = 1.27 m/s^2 here: comparable, so that a wrong rule,
        // sqrt(P^2 + D^2) or max(P, D), is off by 29 % or more), at an arbitrary phase.
        // Supremum: 20000 crests leave the best alignment within ~1 / (2 * 20000) of a
        // drum period, a loss ~4e-11 relative; tolerance 1e-9, and never above P + D.
        let (pv, dv) = (peak.value, drum.acc);
        let sup = two_tone_sup(pv, peak.freq_hz, dv, fd, 1.0, 20_000);
        assert!(sup <= cp * (1.0 + 1e-15), "sup {sup} above the combined peak {cp}");
        assert_rel(cp, sup, 1e-9, "combined peak vs time-domain supremum");
        // RMS over 2000 road periods (~870 s): the road tone's mean square is exact over
        // whole periods; the drum tone's and the cross term's averages are off by at most
        // ~1 / (2 pi (f_d - f_p) T) ~ 7e-6 of D^2 and P D, so the RMS by ~4e-6 (measured
        // 7e-7). Tolerance 2e-5 relative.
        let rms = two_tone_rms(pv, peak.freq_hz, dv, fd, 1.0, 2000);
        assert_rel(cr, rms, 2e-5, "combined RMS vs time-domain RMS");
    }

    #[test]
    fn weighted_maximum_is_the_maximum_of_the_weighted_curve() {
        let model = Model::new(Params::REFERENCE).unwrap();
        let m = reference_metrics();
        let exc = Excitation::reference();
        let wa = |f: f64| {
            let w = omega(f);
            WK.magnitude(f)
                * w
                * w
                * transfer(&model, Input::Road, w)[0].norm()
                * exc.road_amplitude
        };
        let dense = exc.band.log_grid(50_000).into_iter().map(wa).fold(0.0, f64::max);
        let found = m.seat_comfort.road_weighted_max.value;
        // The refined maximum is at least the dense grid's, and above it by at most the
        // grid's quadratic error (spacing 1e-4 relative -> ~1e-7).
        assert!(found >= dense * (1.0 - 1e-14) && found <= dense * (1.0 + 1e-6), "{found} {dense}");
        assert_rel(wa(m.seat_comfort.road_weighted_max.freq_hz), found, 1e-14, "consistent");
    }
}
