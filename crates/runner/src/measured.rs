//! The model against the study's measurements (docs/model.md sections 15.1-15.3):
//! each measurement prepared once from its data (a record's Welch spectrum, its
//! weighted rms and VDV, the banded Welch expectation), then, for any roller, the
//! model's prediction at every compared point ([`predict`]) and the fit's
//! residuals ([`residuals`]). Every number is solver-core's; this module pairs
//! them with the measured ones.

use solver_core::exposure::{Exposure, OperationRms};
use solver_core::measured::{segment_length, vdv, weighted_rms, welch};
use solver_core::predicted::{
    Channel, Route, WelchExpectation, assign_modes, channel_psd_by, channel_psds, transmissibility,
};
use solver_core::{Model, Params};
use study_spec::Study;
use study_spec::measurement::{Data, Kind, Measurement};

/// What a point of a measurement is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A PSD, (m/s^2)^2/Hz.
    Psd,
    /// A transmissibility's magnitude.
    Magnitude,
    /// A mode's natural frequency, Hz.
    NaturalHz,
    /// A mode's damping ratio.
    Zeta,
}

impl Quantity {
    /// Its name in `fit.parquet`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Psd => "psd",
            Quantity::Magnitude => "magnitude",
            Quantity::NaturalHz => "natural_hz",
            Quantity::Zeta => "zeta",
        }
    }
}

/// A measurement with its data, ready to be compared with any roller.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// As the study says.
    pub spec: Measurement,
    /// The digest of its file's bytes.
    pub digest: String,
    /// The compared series: the measured values and which are residuals (their
    /// predictions are filled by [`predict`]).
    pub series: Vec<Series>,
    /// Per channel of a record or spectrum: its measured weighted rms and a record's
    /// VDV.
    pub levels: Vec<(Channel, f64, Option<f64>)>,
    /// A record's Welch expectation.
    welch: Option<WelchExpectation>,
    /// A modes measurement's dominant coordinates, and which have a damping ratio.
    modes: Vec<(f64, solver_core::Dof, Option<f64>)>,
}

/// The compared points of one measurement or record channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The channel (a record's or spectrum's).
    pub channel: Option<Channel>,
    /// What its values are.
    pub quantity: Quantity,
    /// Hz (a mode's: its dominant coordinate's index).
    pub x: Vec<f64>,
    /// Measured.
    pub measured: Vec<f64>,
    /// Whether each point is a residual.
    pub used: Vec<bool>,
}

/// Points within this many of a spectrum's frequency steps of a running drum's
/// frequency are left out (section 15.3).
pub const DRUM_STEPS: f64 = 3.0;

/// Prepares measurement `spec` of `study` from its `data` (whose file's bytes have
/// `digest`).
pub fn prepare(study: &Study, spec: Measurement, data: Data, digest: String) -> Prepared {
    let drum =
        spec.kind.operation().and_then(|o| study.excitation.operations[o].drum).map(|d| d.freq_hz);
    let (lo, hi) = spec.band;
    let in_band = |f: f64| (lo..=hi).contains(&f);
    let near_drum = |f: f64, step: f64| drum.is_some_and(|d| (f - d).abs() <= DRUM_STEPS * step);
    let mut series = Vec::new();
    let mut levels = Vec::new();
    let mut welch_e = None;
    let mut modes = Vec::new();
    match (&spec.kind, &data) {
        (Kind::Record { resolution, .. }, Data::Record { fs, channels }) => {
            let n = channels[0].1.len();
            let l = segment_length(*fs, *resolution).expect("a record validated at its resolution");
            let e = WelchExpectation::new(*fs, n, l, spec.band);
            let bins = e.bins().to_vec();
            let step = fs / l as f64;
            for (c, x) in channels {
                let psd = welch(x, *fs, l).expect("a record at least a segment long");
                let measured: Vec<f64> = bins.iter().map(|&k| psd[k]).collect();
                let f = e.frequencies();
                let used = f
                    .iter()
                    .zip(&measured)
                    .map(|(&f, &m)| m > 0.0 && !near_drum(f, step))
                    .collect();
                series.push(Series {
                    channel: Some(*c),
                    quantity: Quantity::Psd,
                    x: f,
                    measured,
                    used,
                });
                let w = c.weighting();
                levels.push((*c, weighted_rms(x, *fs, w), Some(vdv(x, *fs, w))));
            }
            welch_e = Some(e);
        }
        (Kind::Spectrum { .. }, Data::Spectrum { f, channels }) => {
            for (c, s) in channels {
                let step = |k: usize| {
                    let next = f.get(k + 1).map(|g| g - f[k]);
                    let prev = k.checked_sub(1).map(|j| f[k] - f[j]);
                    next.or(prev).unwrap_or(f64::INFINITY)
                };
                let used = (0..f.len())
                    .map(|k| in_band(f[k]) && s[k] > 0.0 && !near_drum(f[k], step(k)))
                    .collect();
                series.push(Series {
                    channel: Some(*c),
                    quantity: Quantity::Psd,
                    x: f.clone(),
                    measured: s.clone(),
                    used,
                });
                levels.push((
                    *c,
                    spectrum_aw(f, s, c.weighting(), solver_core::exposure::BAND_HZ),
                    None,
                ));
            }
        }
        (Kind::Transmissibility { .. }, Data::Transmissibility { f, magnitude }) => {
            let used = f.iter().zip(magnitude).map(|(&f, &m)| in_band(f) && m > 0.0).collect();
            series.push(Series {
                channel: None,
                quantity: Quantity::Magnitude,
                x: f.clone(),
                measured: magnitude.clone(),
                used,
            });
        }
        (Kind::Modes, Data::Modes(ms)) => {
            let x: Vec<f64> = ms.iter().map(|m| m.dominant.index() as f64).collect();
            series.push(Series {
                channel: None,
                quantity: Quantity::NaturalHz,
                x: x.clone(),
                measured: ms.iter().map(|m| m.natural_hz).collect(),
                used: vec![true; ms.len()],
            });
            if ms.iter().any(|m| m.zeta.is_some()) {
                series.push(Series {
                    channel: None,
                    quantity: Quantity::Zeta,
                    x,
                    measured: ms.iter().map(|m| m.zeta.unwrap_or(f64::NAN)).collect(),
                    used: ms.iter().map(|m| m.zeta.is_some()).collect(),
                });
            }
            modes = ms.iter().map(|m| (m.natural_hz, m.dominant, m.zeta)).collect();
        }
        _ => unreachable!("a measurement's data are of its kind"),
    }
    Prepared { spec, digest, series, levels, welch: welch_e, modes }
}

/// A spectrum's weighted rms: the trapezoid rule of `|W|^2 S` over its frequencies
/// within `band` (ends included; section 15.2).
pub fn spectrum_aw(
    f: &[f64],
    s: &[f64],
    w: &solver_core::iso2631::Weighting,
    band: (f64, f64),
) -> f64 {
    let pts: Vec<(f64, f64)> = f
        .iter()
        .zip(s)
        .filter(|(f, _)| (band.0..=band.1).contains(*f))
        .map(|(&f, &s)| (f, w.squared(f) * s))
        .collect();
    pts.windows(2).map(|p| 0.5 * (p[0].1 + p[1].1) * (p[1].0 - p[0].0)).sum::<f64>().sqrt()
}

/// The model's values at every point of `prepared`'s series for the roller
/// `params`, series by series, by `route` (the sweep's: direct solves and the fast
/// modes; the reference: the state-space form and the reference modes). `Err`
/// says why the roller cannot be evaluated.
pub fn predict(
    study: &Study,
    params: &Params,
    prepared: &[Prepared],
    route: Route,
) -> Result<Vec<Vec<Vec<f64>>>, String> {
    let model = Model::new(*params).map_err(|e| e.to_string())?;
    let h_s = params.h_s;
    let mut modes_of = None;
    prepared
        .iter()
        .map(|p| match &p.spec.kind {
            Kind::Record { operation, .. } => {
                let e = p.welch.as_ref().expect("a record's expectation");
                let op = &study.excitation.operations[*operation];
                let s = channel_psds(route, &model, op, h_s, &e.needed_frequencies());
                Ok(p.series
                    .iter()
                    .map(|ser| e.apply(&s[ser.channel.expect("a channel").index()]))
                    .collect())
            }
            Kind::Spectrum { operation, .. } => {
                let op = &study.excitation.operations[*operation];
                Ok(p.series
                    .iter()
                    .map(|ser| {
                        let i = ser.channel.expect("a channel").index();
                        ser.x
                            .iter()
                            .map(|&f| channel_psd_by(route, &model, op, h_s, f)[i])
                            .collect()
                    })
                    .collect())
            }
            Kind::Transmissibility { input, output, reference } => Ok(p
                .series
                .iter()
                .map(|ser| {
                    ser.x
                        .iter()
                        .map(|&f| transmissibility(route, &model, *input, *output, *reference, f))
                        .collect()
                })
                .collect()),
            Kind::Modes => {
                if modes_of.is_none() {
                    let m = match route {
                        Route::Direct => solver_core::modes::modes_fast(&model),
                        Route::StateSpace => solver_core::modes::modes(&model),
                    };
                    modes_of = Some(m.map_err(|e| e.to_string())?);
                }
                // The oscillating modes (section 4): a real root is no mode a test finds.
                let model_modes: Vec<&solver_core::modes::Mode> = modes_of
                    .as_ref()
                    .expect("computed above")
                    .iter()
                    .filter(|m| !m.overdamped)
                    .collect();
                let pairs: Vec<(f64, solver_core::Dof)> =
                    model_modes.iter().map(|m| (m.natural_hz, m.dominant)).collect();
                let measured: Vec<(f64, solver_core::Dof)> =
                    p.modes.iter().map(|m| (m.0, m.1)).collect();
                let at = assign_modes(&pairs, &measured)
                    .ok_or("more measured modes than the model has")?;
                Ok(p.series
                    .iter()
                    .map(|ser| match ser.quantity {
                        Quantity::NaturalHz => {
                            at.iter().map(|&j| model_modes[j].natural_hz).collect()
                        }
                        _ => at.iter().map(|&j| model_modes[j].zeta).collect(),
                    })
                    .collect())
            }
        })
        .collect()
}

/// The fit's residuals `sqrt(w_m) (ln measured - ln predicted)` at the points used,
/// measurement by measurement (section 15.3).
pub fn residuals(prepared: &[Prepared], predicted: &[Vec<Vec<f64>>]) -> Vec<f64> {
    prepared
        .iter()
        .zip(predicted)
        .flat_map(|(p, series)| {
            let w = p.spec.weight.sqrt();
            log_errors(p, series).map(move |e| w * e)
        })
        .collect()
}

/// `ln measured - ln predicted` at each used point of `p`, series by series.
fn log_errors<'a>(p: &'a Prepared, predicted: &'a [Vec<f64>]) -> impl Iterator<Item = f64> + 'a {
    p.series.iter().zip(predicted).flat_map(|(s, pred)| {
        (0..s.x.len()).filter(|&k| s.used[k]).map(move |k| s.measured[k].ln() - pred[k].ln())
    })
}

/// The rms of `ln measured - ln predicted` over a measurement's used points (none
/// where it is not finite: a prediction not above 0).
pub fn rms_log_error(p: &Prepared, predicted: &[Vec<f64>]) -> Option<f64> {
    let (sum, n) = log_errors(p, predicted).fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    let rms = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
    rms.is_finite().then_some(rms)
}

/// The residuals a study's measurements give: their number.
pub fn residual_count(prepared: &[Prepared]) -> usize {
    prepared.iter().flat_map(|p| &p.series).map(|s| s.used.iter().filter(|&&u| u).count()).sum()
}

/// The day of weighted rms values `(seat_z, seat_x)` per operation of `study` with
/// its hours (section 13).
pub fn day_of(study: &Study, per_op: &[(f64, f64)]) -> results::measured::Day {
    let ops: Vec<(OperationRms, f64)> = per_op
        .iter()
        .zip(&study.excitation.operations)
        .map(|(&(z, x), o)| {
            (OperationRms { seat_z: z, seat_x: x, cab_pitch: 0.0, stroke: [0.0; 3] }, o.hours)
        })
        .collect();
    let e = Exposure::of(&ops);
    results::measured::Day {
        a8_z: e.a8_z,
        a8_x: e.a8_x,
        a8: e.a8(),
        vdv_z: e.vdv_z,
        vdv_x: e.vdv_x,
    }
}
