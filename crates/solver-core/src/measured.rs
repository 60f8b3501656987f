//! Measured records against the model (docs/model.md section 15.1): a record's
//! weighted rms and VDV, its Welch spectrum, and what Welch's method returns on
//! average for a spectrum of the model, so that a measured estimate is compared
//! with its expectation and not with the model's spectrum at the bin's centre.
//!
//! Pure functions of sampled data; reading the files is the caller's.

use std::f64::consts::PI;

use num_complex::Complex64 as C64;
use rustfft::FftPlanner;

use crate::exposure::BAND_HZ;
use crate::iso2631::Weighting;

/// The lowest sampling rate of a record, Hz: twice the band's top.
pub const MIN_SAMPLING_HZ: f64 = 2.0 * BAND_HZ.1;

/// The spectrum of a record's channel, its mean removed: `X_k = sum_n x_n e^{-2 pi
/// j k n / N}`.
fn spectrum(x: &[f64]) -> Vec<C64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut buf: Vec<C64> = x.iter().map(|&v| C64::new(v - mean, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(buf.len()).process(&mut buf);
    buf
}

/// Whether frequency `f` (Hz) is in the band of the metrics, ends included.
fn in_band(f: f64) -> bool {
    (BAND_HZ.0..=BAND_HZ.1).contains(&f)
}

/// The weighted rms of channel `x` sampled at `fs` Hz under `w` (section 15.1):
/// `a_w^2 = (2 / N^2) sum over 1 <= k < N/2 with 0.5 <= f_k <= 80 of |W(f_k)|^2
/// |X_k|^2`, the mean removed.
pub fn weighted_rms(x: &[f64], fs: f64, w: &Weighting) -> f64 {
    let n = x.len();
    let spec = spectrum(x);
    let sum: f64 = (1..n.div_ceil(2))
        .map(|k| (k, k as f64 * fs / n as f64))
        .filter(|&(_, f)| in_band(f))
        .map(|(k, f)| w.squared(f) * spec[k].norm_sqr())
        .sum();
    (2.0 * sum).sqrt() / n as f64
}

/// The vibration dose value of channel `x` sampled at `fs` Hz under `w`, m/s^1.75
/// (section 15.1): the weighted signal `a_n`, the band's bins of the spectrum times
/// the complex weighting (its conjugate at the mirror bins) transformed back, and
/// `VDV = (dt sum_n a_n^4)^(1/4)`, the dose of the record's own duration.
pub fn vdv(x: &[f64], fs: f64, w: &Weighting) -> f64 {
    let n = x.len();
    let spec = spectrum(x);
    let mut weighted = vec![C64::new(0.0, 0.0); n];
    for k in 1..n.div_ceil(2) {
        let f = k as f64 * fs / n as f64;
        if in_band(f) {
            let wc = w.response(f).0;
            weighted[k] = spec[k] * wc;
            weighted[n - k] = spec[n - k] * wc.conj();
        }
    }
    FftPlanner::new().plan_fft_inverse(n).process(&mut weighted);
    let dt = 1.0 / fs;
    let fourth: f64 = weighted.iter().map(|a| (a.re / n as f64).powi(4)).sum();
    (dt * fourth).powf(0.25)
}

/// The segment length of a Welch spectrum at `resolution` Hz of a record sampled at
/// `fs` Hz: the smallest power of two `L` with `fs / L <= resolution` (`None` for
/// a resolution or rate that is not a positive number, or an `L` past 2^40).
pub fn segment_length(fs: f64, resolution: f64) -> Option<usize> {
    if !(resolution > 0.0 && fs > 0.0 && resolution.is_finite() && fs.is_finite()) {
        return None;
    }
    let mut l = 1usize;
    while fs / (l as f64) > resolution {
        if l >= 1 << 40 {
            return None;
        }
        l *= 2;
    }
    Some(l)
}

/// The periodic Hann window of `l` points: `w_n = 0.5 - 0.5 cos(2 pi n / L)`.
pub(crate) fn hann(l: usize) -> Vec<f64> {
    (0..l).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / l as f64).cos()).collect()
}

/// Welch's one-sided PSD of channel `x` sampled at `fs` Hz in segments of `l`
/// samples (section 15.1; `scipy.signal.welch` with a periodic Hann window, 50 %
/// overlap, each segment's mean removed, density scaling): the PSD at `k fs / L`,
/// `k = 0..=L/2`, averaged over the segments. `None` when the record is shorter
/// than a segment.
pub fn welch(x: &[f64], fs: f64, l: usize) -> Option<Vec<f64>> {
    if x.len() < l || l < 2 {
        return None;
    }
    let window = hann(l);
    let power: f64 = window.iter().map(|v| v * v).sum();
    // scipy's noverlap = L // 2: a step of L - L // 2.
    let step = l - l / 2;
    let segments = (x.len() - l) / step + 1;
    let fft = FftPlanner::new().plan_fft_forward(l);
    let mut psd = vec![0.0; l / 2 + 1];
    let mut buf = vec![C64::new(0.0, 0.0); l];
    for s in 0..segments {
        let seg = &x[s * step..s * step + l];
        let mean = seg.iter().sum::<f64>() / l as f64;
        for ((b, &v), &wn) in buf.iter_mut().zip(seg).zip(&window) {
            *b = C64::new((v - mean) * wn, 0.0);
        }
        fft.process(&mut buf);
        for (k, p) in psd.iter_mut().enumerate() {
            // One-sided: the negative frequencies folded in, but not at 0 or L/2.
            let fold = if k == 0 || 2 * k == l { 1.0 } else { 2.0 };
            *p += fold * buf[k].norm_sqr() / (fs * power);
        }
    }
    Some(psd.into_iter().map(|p| p / segments as f64).collect())
}

/// The transform `D(f) = sum_{n<L} w_n e^{-2 pi j f n / fs}` of the periodic Hann
/// window of `l` points at `fs` Hz, in closed form: with `w_n = 1/2 - (e^{2 pi j n /
/// L} + e^{-2 pi j n / L}) / 4`, `D(f) = R(f) / 2 - (R(f - fs / L) + R(f + fs / L)) /
/// 4`, where `R(g) = sum_{n<L} e^{-2 pi j g n / fs} = e^{-j pi g (L - 1) / fs} sin(pi g
/// L / fs) / sin(pi g / fs)` (`L` at `g = 0`).
fn hann_transform(l: usize, fs: f64, f: f64) -> C64 {
    let lf = l as f64;
    let r = |g: f64| {
        let x = PI * g / fs;
        let ratio = if x.sin().abs() < 1e-300 { lf } else { (x * lf).sin() / x.sin() };
        C64::from_polar(1.0, -x * (lf - 1.0)) * ratio
    };
    let step = fs / lf;
    r(f) * 0.5 - (r(f - step) + r(f + step)) * 0.25
}

/// `|D(f)|^2`, the leakage of the periodic Hann window of `l` points at `fs` Hz
/// at an offset of `f` Hz ([`hann_transform`]).
pub(crate) fn hann_leakage(l: usize, fs: f64, f: f64) -> f64 {
    hann_transform(l, fs, f).norm_sqr()
}

/// How many of the record's own frequency steps either side of a Welch frequency
/// its expectation sums over, in segments' steps `fs / L` ([`expected_welch`]).
pub const LEAKAGE_STEPS: f64 = 16.0;

/// What Welch's method ([`welch`], segments of `l`) returns on average, at `k fs /
/// L` for `k = 0..=L/2`, for a record of `n` samples at `fs` Hz whose one-sided PSD
/// is `s` (section 15.1): `S_hat(f_k) = (fs / N) sum_l S(f_l) |D(f_l - f_k)|^2 /
/// (fs sum_n w_n^2)` over the record's own frequencies `f_l = l fs / N`, `l >= 1`,
/// within [`LEAKAGE_STEPS`] segment steps of `f_k`, with `D` the transform of the
/// periodic Hann window.
pub fn expected_welch(s: impl Fn(f64) -> f64, fs: f64, n: usize, l: usize) -> Vec<f64> {
    let window = hann(l);
    let power: f64 = window.iter().map(|v| v * v).sum();
    let df = fs / n as f64;
    let reach = LEAKAGE_STEPS * fs / l as f64;
    let leakage = |f: f64| hann_leakage(l, fs, f);
    (0..=l / 2)
        .map(|k| {
            let fk = k as f64 * fs / l as f64;
            let first = (((fk - reach) / df).ceil() as i64).max(1);
            let last = ((fk + reach) / df).floor() as i64;
            let sum: f64 = (first..=last.min(n as i64 / 2))
                .map(|j| {
                    let fj = j as f64 * df;
                    s(fj) * leakage(fj - fk)
                })
                .sum();
            df * sum / (fs * power)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iso2631::WK;

    /// A record of `n` samples at `fs` Hz whose one-sided PSD is `s` at the record's
    /// own frequencies `f_l = l fs / N`: a cosine at each, of amplitude
    /// `sqrt(2 S(f_l) fs / N)`, with phases from a linear congruential generator.
    fn record(s: &impl Fn(f64) -> f64, fs: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let df = fs / n as f64;
        let mut spec = vec![C64::new(0.0, 0.0); n];
        for l in 1..n / 2 {
            let amplitude = (2.0 * s(l as f64 * df) * df).sqrt();
            let phase = 2.0 * PI * next();
            // x_n = sum_l a_l cos(2 pi l n / N + phi_l): half of each at l and N - l.
            let c = C64::from_polar(0.5 * amplitude, phase);
            spec[l] = c;
            spec[n - l] = c.conj();
        }
        FftPlanner::new().plan_fft_inverse(n).process(&mut spec);
        spec.iter().map(|c| c.re).collect()
    }

    #[test]
    fn the_window_s_transform_in_closed_form_is_its_sum() {
        // D(f) in closed form against the sum over the window's 4096 points, at
        // offsets from 0 to 20 steps, on bins and between them (1e-9 of D(0) = L / 2).
        let (l, fs) = (4096usize, 200.0);
        let w = hann(l);
        for f in [0.0, 0.01, 0.0488, 0.05, 0.1234, 0.5, 0.97] {
            let sum: C64 = w
                .iter()
                .enumerate()
                .map(|(n, &wn)| C64::from_polar(wn, -2.0 * PI * f * n as f64 / fs))
                .sum();
            let closed = hann_transform(l, fs, f);
            assert!((closed - sum).norm() < 1e-9 * l as f64 / 2.0, "f {f}: {closed} against {sum}");
        }
    }

    #[test]
    fn a_sine_s_weighted_rms_and_vdv_are_their_closed_forms() {
        // A sin(2 pi f0 t), f0 = 4 Hz on a bin of a 64 s record at 256 Hz: a_w = |W_k(f0)|
        // A / sqrt(2), and the weighted signal a sine of amplitude |W_k(f0)| A, whose
        // fourth power integrates over whole periods to 3/8 of its amplitude^4 per
        // second: VDV = (3 T / 8)^(1/4) |W_k(f0)| A (both to 1e-12, round-off).
        let (fs, t, a, f0) = (256.0, 64.0, 0.7, 4.0);
        let n = (fs * t) as usize;
        let x: Vec<f64> = (0..n).map(|i| 1.3 + a * (2.0 * PI * f0 * i as f64 / fs).sin()).collect();
        let wk = WK.magnitude(f0);
        let aw = weighted_rms(&x, fs, &WK);
        assert!((aw / (wk * a / 2f64.sqrt()) - 1.0).abs() < 1e-12, "{aw}");
        let v = vdv(&x, fs, &WK);
        let expected = (3.0 * t / 8.0).powf(0.25) * wk * a;
        assert!((v / expected - 1.0).abs() < 1e-12, "{v} against {expected}");
        // Outside the band (0.2 Hz and 100 Hz) nothing counts.
        let out: Vec<f64> = (0..n)
            .map(|i| {
                (2.0 * PI * 0.25 * i as f64 / fs).sin() + (2.0 * PI * 100.0 * i as f64 / fs).sin()
            })
            .collect();
        assert!(weighted_rms(&out, fs, &WK) < 1e-12);
    }

    #[test]
    fn welch_keeps_a_sine_s_power_and_its_segments_are_scipy_s() {
        // On a bin of the segments, a sine's Hann-windowed density sums over the bins
        // to its mean square A^2 / 2 (Parseval for the window, to 1e-12); L is the
        // smallest power of two resolving 0.05 Hz at 200 Hz (4096); a record shorter
        // than a segment has no spectrum.
        let (fs, a) = (200.0, 0.3);
        let l = segment_length(fs, 0.05).unwrap();
        assert_eq!(l, 4096);
        assert_eq!(segment_length(fs, 0.0), None);
        assert_eq!(segment_length(fs, f64::NAN), None);
        let f0 = 300.0 * fs / l as f64;
        let x: Vec<f64> = (0..5 * l).map(|i| a * (2.0 * PI * f0 * i as f64 / fs).cos()).collect();
        let psd = welch(&x, fs, l).unwrap();
        let total: f64 = psd.iter().sum::<f64>() * fs / l as f64;
        assert!((total / (a * a / 2.0) - 1.0).abs() < 1e-12, "{total}");
        let peak = (0..psd.len()).max_by(|&i, &j| psd[i].total_cmp(&psd[j])).unwrap();
        assert_eq!(peak, 300);
        assert!(welch(&x[..l - 1], fs, l).is_none());
    }

    #[test]
    fn the_expected_welch_estimate_is_the_mean_of_welch_estimates() {
        // A spectrum with the wheelbase's notches (1 + cos(2 pi f tau))^2, tau = 2.7 s,
        // notches 0.37 Hz apart, over a smooth 1 / (1 + f^2): 400 records of 2^15
        // samples at 200 Hz (164 s) with random phases, each Welch-estimated with L =
        // 4096, averaged. Their mean is the expectation of 15.1 within the average's
        // statistical error, from 0.5 to 20 Hz (400 bins): measured, the bins'
        // relative errors have an rms of 0.5 % and a worst of 5.7 %, at the bottom of
        // a notch, where few of the record's lines carry the estimate; asserted: rms
        // within 2 %, worst within 8 %, their mean within 0.3 %. The spectrum at the
        // bin's centre is off by far more near the notches (by nearly 100 % there).
        let tau = 2.7;
        let s = |f: f64| (1.0 + (2.0 * PI * f * tau).cos()).powi(2) / (1.0 + f * f);
        let (fs, n, l) = (200.0, 1usize << 15, 4096usize);
        let expected = expected_welch(s, fs, n, l);
        let mut mean = vec![0.0; l / 2 + 1];
        let records = 400;
        for seed in 0..records {
            let x = record(&s, fs, n, seed);
            for (m, p) in mean.iter_mut().zip(welch(&x, fs, l).unwrap()) {
                *m += p / records as f64;
            }
        }
        let bins: Vec<usize> =
            (1..=l / 2).filter(|&k| (0.5..=20.0).contains(&(k as f64 * fs / l as f64))).collect();
        let mut worst = 0.0f64;
        let (mut ratio, mut square, mut centre) = (0.0, 0.0, 0.0f64);
        for &k in &bins {
            let r = mean[k] / expected[k];
            worst = worst.max((r - 1.0).abs());
            ratio += r / bins.len() as f64;
            square += (r - 1.0).powi(2) / bins.len() as f64;
            centre = centre.max((s(k as f64 * fs / l as f64) / expected[k] - 1.0).abs());
        }
        let rms = square.sqrt();
        assert!(rms < 0.02 && worst < 0.08, "rms {rms}, worst {worst}");
        assert!((ratio - 1.0).abs() < 0.003, "the mean ratio {ratio}");
        assert!(centre > 0.5, "the bin centres are off by only {centre}");
    }
}
