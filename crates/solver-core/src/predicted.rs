//! What the model predicts for each kind of measurement (docs/model.md sections
//! 15.1 and 15.2): the acceleration spectra of the seat channels under an
//! operation's road, the Welch estimate of a record of them on average, a
//! transmissibility, and the model's modes paired with measured ones.
//!
//! Pure functions of a model; the measured data and their files are the caller's.

use std::ops::Range;

use crate::exposure::{Operation, delayed, profile_transfer};
use crate::frf::{omega, transfer};
use crate::iso2631::{WD, WE, WK, Weighting};
use crate::measured::hann_leakage;
use crate::{Dof, Input, Model};

/// A measured channel of section 13's outputs: the seat vertical (m/s^2, Wk), the
/// seat fore-aft `h_s phi_c` (m/s^2, Wd), the cab pitch (rad/s^2, We).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Channel {
    /// `seat_z`.
    SeatZ,
    /// `seat_x`.
    SeatX,
    /// `cab_pitch`.
    CabPitch,
}

impl Channel {
    /// Every channel, in the order of section 13.
    pub const ALL: [Channel; 3] = [Channel::SeatZ, Channel::SeatX, Channel::CabPitch];

    /// Its name in a measured file's header.
    pub const fn name(self) -> &'static str {
        match self {
            Channel::SeatZ => "seat_z",
            Channel::SeatX => "seat_x",
            Channel::CabPitch => "cab_pitch",
        }
    }

    /// The channel of header `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Its frequency weighting of ISO 2631-1 (section 13).
    pub const fn weighting(self) -> &'static Weighting {
        match self {
            Channel::SeatZ => &WK,
            Channel::SeatX => &WD,
            Channel::CabPitch => &WE,
        }
    }

    /// Its index in [`OperationRms`](crate::exposure::OperationRms)'s order and in
    /// [`channel_psd`]'s.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// How the transfers of a prediction are solved: the sweep's direct solve of the
/// second-order system, or the first-order (state-space) form, the reference
/// route's independent check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// `(K + j w C - w^2 M) H = f`, by LU.
    Direct,
    /// `H = [I 0] (j w I - S)^-1 B`.
    StateSpace,
}

impl Route {
    /// The transfer of `input` at `omega` by this route.
    pub fn transfer(self, model: &Model, input: Input, omega: f64) -> [num_complex::Complex64; 5] {
        match self {
            Route::Direct => transfer(model, input, omega),
            Route::StateSpace => crate::frf::transfer_state_space(model, input, omega),
        }
    }
}

/// The model's one-sided acceleration PSDs `S_i(f) = w^4 |H_q,i(w)|^2 G_q(f)` of the
/// three channels under the road of `op` at `f_hz` (section 12; the seat `h_s` m
/// above the cab's CG), unweighted, in [`Channel::ALL`]'s order. The drum's line,
/// which is no density, is left out.
pub fn channel_psd(model: &Model, op: &Operation, h_s: f64, f_hz: f64) -> [f64; 3] {
    channel_psd_by(Route::Direct, model, op, h_s, f_hz)
}

/// [`channel_psd`] with its transfers by `route`.
pub fn channel_psd_by(
    route: Route,
    model: &Model,
    op: &Operation,
    h_s: f64,
    f_hz: f64,
) -> [f64; 3] {
    let p = model.params();
    let tau = (p.l5 + p.l7) / op.speed;
    let w = omega(f_hz);
    let h = match route {
        Route::Direct => profile_transfer(model, w, tau, op.direction),
        Route::StateSpace => {
            let (hd, ht) =
                (route.transfer(model, Input::Drum, w), route.transfer(model, Input::Road, w));
            delayed(hd, ht, w, tau, op.direction)
        }
    };
    spectra_of(&h, op, h_s, f_hz)
}

/// The three channels' spectra of the profile transfer `h` at `f_hz` under `op`:
/// `w^4 |H_i|^2 G_q(f)` of the seat, the seat fore-aft `h_s phi_c` and the pitch.
fn spectra_of(h: &[num_complex::Complex64; 5], op: &Operation, h_s: f64, f_hz: f64) -> [f64; 3] {
    let s = omega(f_hz).powi(4) * op.road_psd(f_hz);
    let (seat, pitch) = (h[Dof::Seat.index()], h[Dof::CabPitch.index()]);
    [s * seat.norm_sqr(), s * (h_s * pitch).norm_sqr(), s * pitch.norm_sqr()]
}

/// [`channel_psd_by`] at every frequency of `f_hz`, per channel: by the direct
/// route, the sweep's batched kernel (`L D L^T` over [`LANES`](crate::batch::LANES)
/// frequencies at once, the drum's and the tire's transfer from one factorisation).
pub fn channel_psds(
    route: Route,
    model: &Model,
    op: &Operation,
    h_s: f64,
    f_hz: &[f64],
) -> [Vec<f64>; 3] {
    use crate::batch::{LANES, inputs_batch};
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(f_hz.len()));
    if route == Route::StateSpace {
        for &f in f_hz {
            for (o, v) in out.iter_mut().zip(channel_psd_by(route, model, op, h_s, f)) {
                o.push(v);
            }
        }
        return out;
    }
    let p = model.params();
    let tau = (p.l5 + p.l7) / op.speed;
    for chunk in f_hz.chunks(LANES) {
        let mut omega = [omega(chunk[0]); LANES];
        for (o, &f) in omega.iter_mut().zip(chunk) {
            *o = crate::frf::omega(f);
        }
        let b = inputs_batch(model, &omega);
        for (l, &f) in chunk.iter().enumerate() {
            let lane = |k: usize| {
                std::array::from_fn(|i| num_complex::Complex64::new(b.h[k].0[i][l], b.h[k].1[i][l]))
            };
            let h = delayed(lane(0), lane(1), omega[l], tau, op.direction);
            for (o, v) in out.iter_mut().zip(spectra_of(&h, op, h_s, f)) {
                o.push(v);
            }
        }
    }
    out
}

/// What Welch's method returns on average at the Welch frequencies of a band, for
/// a record of `n` samples at `fs` Hz in segments of `l` (section 15.1), as a
/// banded matrix over the record's own frequencies `f_j = j fs / N`: built once per
/// record, applied to a spectrum of the model at every evaluation of a fit.
///
/// `S_hat(f_k) = (fs / N) sum_j S(f_j) |D(f_j - f_k)|^2 / (fs sum_n w_n^2)` over `j
/// >= 1` within [`LEAKAGE_STEPS`](crate::measured::LEAKAGE_STEPS) segment steps of
/// `f_k` (and `j <= N / 2`), the same sum as
/// [`expected_welch`](crate::measured::expected_welch).
#[derive(Clone, Debug)]
pub struct WelchExpectation {
    /// The Welch bins `k` kept (`f_k = k fs / L` within the band, ends included).
    bins: Vec<usize>,
    /// Per kept bin, the first record frequency `j` its row sums over and the row's
    /// weights.
    rows: Vec<(usize, Vec<f64>)>,
    /// `fs / L`, Hz.
    step: f64,
    /// `fs / N`, Hz.
    df: f64,
}

impl WelchExpectation {
    /// The expectation at the Welch bins within `band` (Hz, ends included) of a
    /// record of `n` samples at `fs` Hz, segments of `l`.
    pub fn new(fs: f64, n: usize, l: usize, band: (f64, f64)) -> Self {
        let power: f64 = crate::measured::hann(l).iter().map(|v| v * v).sum();
        let (step, df) = (fs / l as f64, fs / n as f64);
        let reach = crate::measured::LEAKAGE_STEPS * step;
        let bins: Vec<usize> =
            (0..=l / 2).filter(|&k| (band.0..=band.1).contains(&(k as f64 * step))).collect();
        let rows = bins
            .iter()
            .map(|&k| {
                let fk = k as f64 * step;
                let first = (((fk - reach) / df).ceil() as i64).max(1) as usize;
                let last = (((fk + reach) / df).floor() as i64).min(n as i64 / 2).max(0) as usize;
                let weights = (first..=last)
                    .map(|j| df * hann_leakage(l, fs, j as f64 * df - fk) / (fs * power))
                    .collect();
                (first, weights)
            })
            .collect();
        Self { bins, rows, step, df }
    }

    /// The Welch frequencies kept, Hz.
    pub fn frequencies(&self) -> Vec<f64> {
        self.bins.iter().map(|&k| k as f64 * self.step).collect()
    }

    /// The Welch bins kept (`f_k = k fs / L`).
    pub fn bins(&self) -> &[usize] {
        &self.bins
    }

    /// The record frequencies `j` the rows sum over (empty without a bin).
    pub fn needed(&self) -> Range<usize> {
        let first = self.rows.iter().map(|r| r.0).min().unwrap_or(0);
        let end = self.rows.iter().map(|r| r.0 + r.1.len()).max().unwrap_or(0);
        first..end.max(first)
    }

    /// The frequencies `f_j` of [`Self::needed`], Hz: where the model's spectrum is
    /// wanted.
    pub fn needed_frequencies(&self) -> Vec<f64> {
        self.needed().map(|j| j as f64 * self.df).collect()
    }

    /// The expectation at the kept bins of the spectrum `s`, given at
    /// [`Self::needed_frequencies`].
    pub fn apply(&self, s: &[f64]) -> Vec<f64> {
        let start = self.needed().start;
        self.rows
            .iter()
            .map(|(first, w)| {
                let s = &s[first - start..first - start + w.len()];
                w.iter().zip(s).map(|(a, b)| a * b).sum()
            })
            .collect()
    }
}

/// A coordinate a transmissibility is taken relative to: one of section 1's, or
/// the input itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    /// The input's displacement (`H_ref = 1`).
    Input,
    /// A coordinate.
    Dof(Dof),
}

/// The transmissibility `|H_out,e(w) / H_ref,e(w)|` of `output` over `reference`
/// under `input` at `f_hz` (section 15.2).
pub fn transmissibility(
    route: Route,
    model: &Model,
    input: Input,
    output: Dof,
    reference: Reference,
    f_hz: f64,
) -> f64 {
    let h = route.transfer(model, input, omega(f_hz));
    let out = h[output.index()].norm();
    match reference {
        Reference::Input => out,
        Reference::Dof(d) => out / h[d.index()].norm(),
    }
}

/// The model's mode (index into `model`) each measured mode is paired with
/// (section 15.2): the one-to-one assignment of least total cost, a pair costing
/// `|ln f_model - ln f_measured|` plus 1 when their dominant coordinates differ.
/// `None` when there are more measured modes than modelled ones.
pub fn assign_modes(model: &[(f64, Dof)], measured: &[(f64, Dof)]) -> Option<Vec<usize>> {
    if measured.len() > model.len() {
        return None;
    }
    let cost = |i: usize, j: usize| {
        let (fm, dm) = model[j];
        let (fx, dx) = measured[i];
        (fm.ln() - fx.ln()).abs() + if dm == dx { 0.0 } else { 1.0 }
    };
    // Exhaustive over the injections: 5 modes give at most 120.
    fn search(
        i: usize,
        n: usize,
        used: &mut Vec<bool>,
        at: &mut Vec<usize>,
        so_far: f64,
        cost: &dyn Fn(usize, usize) -> f64,
        best: &mut (f64, Vec<usize>),
    ) {
        if so_far >= best.0 {
            return;
        }
        if i == n {
            *best = (so_far, at.clone());
            return;
        }
        for j in 0..used.len() {
            if !used[j] {
                used[j] = true;
                at.push(j);
                search(i + 1, n, used, at, so_far + cost(i, j), cost, best);
                at.pop();
                used[j] = false;
            }
        }
    }
    let mut best = (f64::INFINITY, Vec::new());
    let mut used = vec![false; model.len()];
    search(0, measured.len(), &mut used, &mut Vec::new(), 0.0, &cost, &mut best);
    Some(best.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;
    use crate::exposure::Direction;
    use crate::measured::expected_welch;

    fn op() -> Operation {
        Operation {
            speed: 4.0 / 3.6,
            gd0: 16e-6,
            waviness: 2.0,
            direction: Direction::DrumFirst,
            drum: None,
            hours: 1.0,
        }
    }

    #[test]
    fn the_banded_expectation_is_the_direct_sum_at_every_kept_bin() {
        // Against `expected_welch`, which sums its own leakage terms frequency by
        // frequency: 1e-12 relative at every bin of the band.
        let model = Model::new(Params::REFERENCE).unwrap();
        let (fs, n, l) = (200.0, 24_000, 1024);
        let e = WelchExpectation::new(fs, n, l, (0.5, 80.0));
        let s: Vec<f64> =
            e.needed_frequencies().iter().map(|&f| channel_psd(&model, &op(), 0.3, f)[0]).collect();
        let banded = e.apply(&s);
        let direct = expected_welch(|f| channel_psd(&model, &op(), 0.3, f)[0], fs, n, l);
        assert_eq!(banded.len(), e.bins().len());
        for (&k, b) in e.bins().iter().zip(&banded) {
            let d = direct[k];
            assert!((b - d).abs() <= 1e-12 * d, "bin {k}: {b} against {d}");
        }
        let f = e.frequencies();
        assert!(f[0] >= 0.5 && *f.last().unwrap() <= 80.0);
        assert!(f[0] - 0.5 < fs / l as f64 && 80.0 - f.last().unwrap() < fs / l as f64);
    }

    #[test]
    fn the_batched_spectra_are_the_point_by_point_ones() {
        // 1e-12 relative at 1001 frequencies (not a multiple of the lanes), both
        // directions, a roller with element laws.
        let mut rng = crate::testing::Lcg::new(7);
        let params = crate::testing::with_random_laws(&mut rng, Params::REFERENCE);
        let model = Model::new(params).unwrap();
        let f: Vec<f64> = (0..1001).map(|i| 0.5 + i as f64 * 0.0795).collect();
        for direction in [Direction::DrumFirst, Direction::TireFirst] {
            let op = Operation { direction, ..op() };
            let many = channel_psds(Route::Direct, &model, &op, 0.8, &f);
            for (k, &fk) in f.iter().enumerate() {
                let one = channel_psd(&model, &op, 0.8, fk);
                for i in 0..3 {
                    assert!(
                        (many[i][k] - one[i]).abs() <= 1e-12 * one[i].max(1e-300),
                        "{fk} Hz channel {i}: {} against {}",
                        many[i][k],
                        one[i]
                    );
                }
            }
        }
    }

    #[test]
    fn the_seat_spectrum_integrates_to_section_13_s_weighted_rms() {
        // The Wk-weighted seat PSD summed over a fine grid (the trapezoid rule on
        // 400000 points) against the day's adaptive quadrature: 1e-6 relative.
        let model = Model::new(Params::REFERENCE).unwrap();
        let modes: Vec<f64> =
            crate::modes::modes(&model).unwrap().iter().map(|m| m.natural_hz).collect();
        let rms = crate::exposure::operation_rms(&model, &op(), 0.3, &modes);
        let (lo, hi, n) = (0.5, 80.0, 400_000);
        let h = (hi - lo) / n as f64;
        let g = |f: f64| WK.squared(f) * channel_psd(&model, &op(), 0.3, f)[0];
        let sum: f64 = (0..=n)
            .map(|i| {
                let f = lo + i as f64 * h;
                if i == 0 || i == n { 0.5 * g(f) } else { g(f) }
            })
            .sum();
        let a = (sum * h).sqrt();
        assert!((a / rms.seat_z - 1.0).abs() < 1e-6, "{a} against {}", rms.seat_z);
    }

    #[test]
    fn a_transmissibility_over_the_input_is_the_transfer_and_over_itself_is_one() {
        let model = Model::new(Params::REFERENCE).unwrap();
        for f in [1.0, 7.5, 28.0] {
            let h = transfer(&model, Input::Drum, omega(f));
            let t = transmissibility(
                Route::Direct,
                &model,
                Input::Drum,
                Dof::Seat,
                Reference::Input,
                f,
            );
            assert_eq!(t.to_bits(), h[0].norm().to_bits());
            let own = transmissibility(
                Route::Direct,
                &model,
                Input::Drum,
                Dof::Cab,
                Reference::Dof(Dof::Cab),
                f,
            );
            assert!((own - 1.0).abs() < 1e-15);
            // The two routes agree to 1e-9 of the spectrum.
            let op = op();
            let (a, b) = (
                channel_psd(&model, &op, 0.8, f),
                channel_psd_by(Route::StateSpace, &model, &op, 0.8, f),
            );
            for i in 0..3 {
                assert!(
                    (a[i] - b[i]).abs() <= 1e-9 * a[i],
                    "{f} Hz channel {i}: {} against {}",
                    a[i],
                    b[i]
                );
            }
        }
    }

    #[test]
    fn modes_are_paired_by_least_total_cost_with_their_dominant_coordinates() {
        use Dof::*;
        let model = [(1.2, Body), (2.0, BodyPitch), (3.1, Cab), (4.5, CabPitch), (6.0, Seat)];
        // In any order, each nearest its own.
        let measured = [(6.2, Seat), (1.25, Body), (3.0, Cab)];
        assert_eq!(assign_modes(&model, &measured).unwrap(), [4, 0, 2]);
        // A dominant coordinate outweighs a nearer frequency: 3.0 Hz "seat" goes to
        // the seat mode (cost ln 2 = 0.69) rather than the cab's (0.03 + 1).
        assert_eq!(assign_modes(&model, &[(3.0, Seat)]).unwrap(), [4]);
        // Two measured modes near one model mode: the total, not each greedily.
        let two = [(3.0, Cab), (3.3, Cab)];
        let got = assign_modes(&model, &two).unwrap();
        assert_eq!(got.len(), 2);
        assert_ne!(got[0], got[1]);
        assert!(assign_modes(&model[..1], &two).is_none());
    }
}
