//! Resonant peaks of a smooth curve in a band (docs/model.md section 6).
//!
//! The curve is sampled on a grid that the caller seeds with the modes; every
//! sign change `+ -` of its slope brackets an interior local maximum, which is
//! refined as a root of the slope by Brent's method, whose interpolation step is
//! the maximum of the cubic through the values and slopes at the last two points.
//! Working on the slope, not on the values, locates a maximum to round-off (~1e-15
//! relative) instead of the ~1e-8 that a value-only search reaches on a flat top.

/// A frequency band `[lo_hz, hi_hz]`, 0 < lo < hi.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Lower edge, Hz.
    pub lo_hz: f64,
    /// Upper edge, Hz.
    pub hi_hz: f64,
}

/// A band that is not `0 < lo < hi`, both finite.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("band [{lo_hz}, {hi_hz}] Hz is not a range 0 < lo < hi")]
pub struct BandError {
    /// The given lower edge.
    pub lo_hz: f64,
    /// The given upper edge.
    pub hi_hz: f64,
}

impl Band {
    /// A validated band.
    pub fn new(lo_hz: f64, hi_hz: f64) -> Result<Self, BandError> {
        if lo_hz.is_finite() && hi_hz.is_finite() && lo_hz > 0.0 && hi_hz > lo_hz {
            Ok(Self { lo_hz, hi_hz })
        } else {
            Err(BandError { lo_hz, hi_hz })
        }
    }

    /// Whether `f` lies in the band (edges included).
    pub fn contains(&self, f: f64) -> bool {
        (self.lo_hz..=self.hi_hz).contains(&f)
    }

    /// `n >= 2` log-spaced frequencies from `lo_hz` to `hi_hz`, both included.
    pub fn log_grid(&self, n: usize) -> Vec<f64> {
        let n = n.max(2);
        let ratio = (self.hi_hz / self.lo_hz).ln();
        let mut g: Vec<f64> =
            (0..n).map(|k| self.lo_hz * (ratio * k as f64 / (n - 1) as f64).exp()).collect();
        g[n - 1] = self.hi_hz;
        g
    }
}

/// A point of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremum {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// The curve's value there.
    pub value: f64,
}

/// The result of a peak search in a band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeakSearch {
    /// The highest interior local maximum, refined; `None` if the curve has none in the band.
    pub peak: Option<Extremum>,
    /// The maximum over the closed band (an edge or the peak).
    pub band_max: Extremum,
}

/// A sample of a curve: its value and slope (d value / d f, or any positive multiple).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The curve's value.
    pub value: f64,
    /// Its slope d value / dw, w = 2 pi f (rad/s) where f is the grid's frequency.
    pub slope: f64,
}

/// Finds the highest interior local maximum of a curve in `grid[0]..=grid[last]`.
///
/// `grid` is ascending with the band edges first and last, `samples[k]` the curve at
/// `grid[k]`, and `curve` evaluates it anywhere in the band for the refinement.
pub fn search(
    grid: &[f64],
    samples: &[Sample],
    mut curve: impl FnMut(f64) -> Sample,
) -> PeakSearch {
    let refined = brackets(grid, samples).map(|k| {
        let mut r = Refinement::new(grid[k], samples[k], grid[k + 1], samples[k + 1], ULPS);
        while let Some(f) = r.next_point() {
            r.feed(curve(f));
        }
        r.result()
    });
    // Collected first: `refined` borrows `curve`, the summary does not.
    let refined: Vec<Extremum> = refined.collect();
    summarise(grid, samples, refined)
}

/// The indices `k` of the brackets `[grid[k], grid[k+1]]` of interior local maxima:
/// the slope goes from > 0 to <= 0 (one that ends exactly on the upper edge with a
/// zero slope is not interior).
pub fn brackets<'a>(grid: &'a [f64], samples: &'a [Sample]) -> impl Iterator<Item = usize> + 'a {
    assert!(grid.len() >= 2 && grid.len() == samples.len(), "grid and samples must match");
    let last = grid.len() - 1;
    (0..last).filter(move |&k| {
        let (a, b) = (samples[k].slope, samples[k + 1].slope);
        a > 0.0 && b <= 0.0 && !(k + 1 == last && b >= 0.0)
    })
}

/// The search's result from the samples and the refined maxima of its brackets:
/// the highest maximum is the peak; the band maximum is the highest of it and the
/// samples.
pub fn summarise(
    grid: &[f64],
    samples: &[Sample],
    refined: impl IntoIterator<Item = Extremum>,
) -> PeakSearch {
    let mut band_max = Extremum { freq_hz: grid[0], value: samples[0].value };
    for k in 1..grid.len() {
        if samples[k].value > band_max.value {
            band_max = Extremum { freq_hz: grid[k], value: samples[k].value };
        }
    }
    with_peak(band_max, refined)
}

/// The search's result from the highest sample and the refined maxima of the
/// brackets: the highest maximum is the peak; the band maximum is the higher of it
/// and the sample.
pub fn with_peak(sampled_max: Extremum, refined: impl IntoIterator<Item = Extremum>) -> PeakSearch {
    let mut band_max = sampled_max;
    let mut peak: Option<Extremum> = None;
    for e in refined {
        if peak.is_none_or(|p| e.value > p.value) {
            peak = Some(e);
        }
    }
    if let Some(p) = peak
        && p.value > band_max.value
    {
        band_max = p;
    }
    PeakSearch { peak, band_max }
}

/// Brent's method (Brent 1973, `zero`) for a root of the slope in a bracket, to a
/// relative tolerance in frequency, as a resumable computation:
/// [`Refinement::next_point`] says where the curve is needed, [`Refinement::feed`]
/// gives it. A sweep advances many refinements in step and evaluates their points
/// together.
///
/// Brent's bracket and safeguards are kept; his interpolation step is replaced by the
/// maximum of the cubic Hermite interpolant through the values and slopes at the last
/// two points (order-2 convergence instead of ~1.8) of `-1 / v^2` rather than of the
/// curve `v` itself (see `inverse_square`), with his inverse quadratic or secant step
/// where the cubic has no maximum. An interpolation step within the tolerance is
/// taken whichever way it points (the point then goes the tolerance towards the
/// bracket's far end, as in Brent's method): a step that rounding turns the wrong way
/// at the maximum would otherwise fall back to bisection, halving the bracket down to
/// the tolerance. It stops when the bracket is within the tolerance; when an accepted
/// interpolation step is and the secant of the slopes agrees (the maximum then at the
/// step's end); or when the safeguards reject the step and the secant is within the
/// tolerance (the maximum then at the secant's end). The value is the last point's
/// (equal to second order).
#[derive(Clone, Copy, Debug)]
pub struct Refinement {
    a: f64,
    b: f64,
    c: f64,
    /// Slopes at a, b, c.
    fa: f64,
    fb: f64,
    fc: f64,
    /// Curve values at a, b, c.
    va: f64,
    vb: f64,
    vc: f64,
    d: f64,
    e: f64,
    /// Relative tolerance in frequency.
    rel_tol: f64,
    iterations: u32,
    done: bool,
}

/// The steps after which a refinement stops, converged or not (Brent's method
/// needs a few dozen at most on a bracket of a smooth curve).
pub const MAX_ITERATIONS: u32 = 200;

/// The refinement's default tolerance: a few ulps.
pub const ULPS: f64 = 2.0 * f64::EPSILON;

impl Refinement {
    /// Starts on the bracket `[a, b]` with `sa.slope > 0 >= sb.slope`, to converge
    /// within `rel_tol` (relative, in frequency; at least [`ULPS`]).
    pub fn new(a: f64, sa: Sample, b: f64, sb: Sample, rel_tol: f64) -> Self {
        Self {
            a,
            b,
            c: a,
            fa: sa.slope,
            fb: sb.slope,
            fc: sa.slope,
            va: sa.value,
            vb: sb.value,
            vc: sa.value,
            d: b - a,
            e: b - a,
            rel_tol: rel_tol.max(ULPS),
            iterations: 0,
            done: sb.slope == 0.0,
        }
    }

    /// The next frequency at which the curve is needed, or `None` once converged.
    pub fn next_point(&mut self) -> Option<f64> {
        if self.done {
            return None;
        }
        let Self { a, b, c, fa, fb, fc, va, vb, vc, d, e, .. } = self;
        if fb.signum() == fc.signum() && *fb != 0.0 {
            (*c, *fc, *vc) = (*a, *fa, *va);
            *d = *b - *a;
            *e = *d;
        }
        if fc.abs() < fb.abs() {
            (*a, *fa, *va) = (*b, *fb, *vb);
            (*b, *fb, *vb) = (*c, *fc, *vc);
            (*c, *fc, *vc) = (*a, *fa, *va);
        }
        let tol = self.rel_tol * b.abs();
        let m = 0.5 * (*c - *b);
        if m.abs() <= tol || *fb == 0.0 || self.iterations >= MAX_ITERATIONS {
            self.done = true;
            return None;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // The stationary point of the cubic through -1/v^2 and its slopes at a and
            // b (order-2 convergence), else inverse quadratic interpolation, or the
            // secant step when a is c (the bracket was just reset: an identity of
            // copies, hence the bitwise test).
            let ((ga, sa), (gb, sb)) = (inverse_square(*va, *fa), inverse_square(*vb, *fb));
            let step = hermite_step(*a, ga, sa, *b, gb, sb).or_else(|| {
                let s = *fb / *fa;
                let (p, q) = if a.to_bits() == c.to_bits() {
                    (2.0 * m * s, 1.0 - s)
                } else {
                    let qa = *fa / *fc;
                    let r = *fb / *fc;
                    (
                        s * (2.0 * m * qa * (qa - r) - (*b - *a) * (r - 1.0)),
                        (qa - 1.0) * (r - 1.0) * (s - 1.0),
                    )
                };
                Some(-p / q)
            });
            // The slopes' secant must agree with a step that ends the refinement: on a
            // peak so flat that the two values differ by rounding alone, the cubic
            // through them may put its step anywhere, and the slopes still tell.
            let secant = -*fb * (*b - *a) / (*fb - *fa);
            match step {
                // Towards c, within three quarters of the bracket, and less than half
                // the step before last (Brent's safeguards); or, either way, within
                // tol, where the point goes tol towards c (below) to close the bracket.
                Some(step)
                    if step.abs() <= tol
                        || step * m > 0.0
                            && 2.0 * step.abs() < 3.0 * m.abs() - tol
                            && 2.0 * step.abs() < e.abs() =>
                {
                    *e = *d;
                    *d = step;
                    if step.abs() <= tol && secant.abs() <= tol {
                        // Converged: the interpolation says the maximum is closer to
                        // b than tol; its value differs from b's in second order.
                        *b += step;
                        self.done = true;
                        return None;
                    }
                }
                // The cubic's step is noise (two points so close that their values
                // differ by rounding) while the slopes put the maximum within tol:
                // converged at the secant's end, rather than a bisection away from it.
                _ if secant.abs() <= tol => {
                    *b += secant;
                    self.done = true;
                    return None;
                }
                _ => {
                    *d = m;
                    *e = m;
                }
            }
        } else {
            *d = m;
            *e = m;
        }
        (*a, *fa, *va) = (*b, *fb, *vb);
        *b += if d.abs() > tol { *d } else { tol.copysign(m) };
        self.iterations += 1;
        Some(*b)
    }

    /// The curve at the point [`Refinement::next_point`] last returned.
    pub fn feed(&mut self, s: Sample) {
        self.fb = s.slope;
        self.vb = s.value;
    }

    /// Whether it stopped at the iteration limit before reaching its tolerance.
    pub fn gave_up(&self) -> bool {
        self.iterations >= MAX_ITERATIONS
    }

    /// The refined maximum (the best point so far, if not yet converged).
    pub fn result(&self) -> Extremum {
        Extremum { freq_hz: self.b, value: self.vb }
    }
}

/// The cubic Hermite interpolant on `t` in [0, 1] with values `p0`, `p1` and slopes
/// (per unit t) `m0`, `m1` at its ends has the derivative `qa t^2 + qb t + m0`:
/// returns `(qa, qb)`.
#[inline(always)]
pub(crate) fn hermite_slope(p0: f64, p1: f64, m0: f64, m1: f64) -> (f64, f64) {
    (6.0 * p0 + 3.0 * m0 - 6.0 * p1 + 3.0 * m1, -6.0 * p0 - 4.0 * m0 + 6.0 * p1 - 2.0 * m1)
}

/// `-1 / v^2` and its slope `2 v' / v^3`, for a curve's value `v > 0` and slope `v'`:
/// it rises and falls where the curve does, so its maximum is the curve's. Near a
/// resonance the curve is `|N / D|`, `D` a polynomial in w that vanishes at the mode's
/// eigenvalue, `zeta w_n` off the real axis, so the curve's Taylor series converges
/// no further than that from the peak; `-|D / N|^2` has no such pole, and for a
/// lightly damped mode the cubic puts its maximum closer (one evaluation fewer from
/// the seeds' bracket for zeta 1e-3 and 1e-2; for zeta 0.1 to 0.3 the bracket spans
/// enough of w_n that the numerator's and w's own variation count as much: the same
/// counts, one more at 0.3). On the sweep bench's grid (with the other rules of
/// [`Refinement`] but the secant's end): 3.15 points per bracket through `v`, 2.99
/// through `-1/v^2`. (For `v <= 0` the step is meaningless; Brent's safeguards and
/// the slopes' secant still hold the bracket.)
fn inverse_square(v: f64, slope: f64) -> (f64, f64) {
    let inv = 1.0 / v;
    let inv2 = inv * inv;
    (-inv2, 2.0 * slope * inv2 * inv)
}

/// The step from `b` to the local maximum of the cubic Hermite interpolant of the
/// curve between `a` and `b` (values `va`, `vb`; slopes `fa`, `fb` in d/dw, w = 2 pi f),
/// or `None` if the cubic has none.
fn hermite_step(a: f64, va: f64, fa: f64, b: f64, vb: f64, fb: f64) -> Option<f64> {
    // p(t) = value at a + t (b - a); p'(t) = qa t^2 + qb t + m0, whose root with
    // p'' < 0 is t = 2 m0 / (sqrt(qb^2 - 4 qa m0) - qb) (the stable form).
    let h = 2.0 * std::f64::consts::PI * (b - a);
    let (m0, m1) = (fa * h, fb * h);
    let (qa, qb) = hermite_slope(va, vb, m0, m1);
    let disc = qb * qb - 4.0 * qa * m0;
    let den = disc.sqrt() - qb;
    (disc >= 0.0 && den != 0.0).then(|| {
        let t = 2.0 * m0 / den;
        a + t * (b - a) - b
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_close, assert_rel, sdof_acc_peak_ratio as closed_form_peak_ratio};
    use num_complex::Complex64 as C64;

    /// Acceleration transmissibility of a base-excited SDOF, `w^2 |(k + jwc) / (k - w^2 m + jwc)|`,
    /// with its exact derivative in w, as a curve of f in Hz.
    fn sdof(m: f64, k: f64, c: f64) -> impl Fn(f64) -> Sample {
        move |f| {
            let w = 2.0 * std::f64::consts::PI * f;
            let n = C64::new(k, w * c);
            let d = C64::new(k - w * w * m, w * c);
            let t = n / d;
            let dt = (C64::new(0.0, c) * d - n * C64::new(-2.0 * w * m, c)) / (d * d);
            let mag = t.norm();
            Sample { value: w * w * mag, slope: 2.0 * w * mag + w * w * (t.conj() * dt).re / mag }
        }
    }

    fn run(curve: &impl Fn(f64) -> Sample, band: Band, n: usize) -> PeakSearch {
        let grid = band.log_grid(n);
        let samples: Vec<_> = grid.iter().map(|&f| curve(f)).collect();
        search(&grid, &samples, curve)
    }

    #[test]
    fn sdof_acceleration_peak_matches_the_closed_form() {
        for zeta in [0.02, 0.1, 0.2, 0.25] {
            let (m, k) = (90.0f64, 1.2e4f64);
            let c = 2.0 * zeta * (k * m).sqrt();
            let fn_hz = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
            let curve = sdof(m, k, c);
            let found = run(&curve, Band::new(0.1, 10.0).unwrap(), 60).peak.unwrap();
            let expected = fn_hz * closed_form_peak_ratio(zeta);
            // Tolerance: 1e-9 relative in frequency (the refinement's contract).
            assert_rel(found.freq_hz, expected, 1e-9, "peak frequency");
            assert_rel(found.value, curve(expected).value, 1e-12, "peak value");
        }
    }

    #[test]
    fn lightly_damped_peaks_converge_to_the_tolerance_in_few_steps() {
        // From a bracket of a quarter of the half-power width around the peak (as the
        // sweep's seeds give it), zeta down to 1e-4: the refined frequency within the
        // tolerance 3e-10 of the closed form, in at most 5 evaluations.
        for zeta in [1e-4, 1e-3, 1e-2, 0.1, 0.3] {
            let (m, k) = (90.0f64, 1.2e4f64);
            let c = 2.0 * zeta * (k * m).sqrt();
            let fn_hz = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
            let curve = sdof(m, k, c);
            let expected = fn_hz * closed_form_peak_ratio(zeta);
            for offset in [-0.2, 0.0, 0.2] {
                let lo = expected * (1.0 + (offset - 0.125) * zeta);
                let hi = expected * (1.0 + (offset + 0.125) * zeta);
                let (slo, shi) = (curve(lo), curve(hi));
                if !(slo.slope > 0.0 && shi.slope <= 0.0) {
                    continue;
                }
                let mut r = Refinement::new(lo, slo, hi, shi, 3e-10);
                let mut evaluations = 0;
                while let Some(f) = r.next_point() {
                    r.feed(curve(f));
                    evaluations += 1;
                }
                let found = r.result();
                assert_rel(found.freq_hz, expected, 3e-10, "peak frequency");
                assert_rel(found.value, curve(expected).value, 1e-12, "peak value");
                assert!(evaluations <= 5, "zeta {zeta}: {evaluations} evaluations");
            }
        }
    }

    #[test]
    fn a_resonance_is_refined_in_few_evaluations_from_the_seeds_bracket() {
        // The sweep's seeds put samples at the mode and a half-power half-width either
        // side: the peak's bracket is [f_n (1 - zeta), f_n] or [f_n, f_n (1 + zeta)].
        // From there, within 3e-10 of the closed form: a lightly damped mode in one or
        // two evaluations (the cubic through v itself took two and three for zeta 1e-3
        // and 1e-2), a heavily damped one, whose bracket spans a good part of f_n, in
        // at most five.
        for zeta in [1e-3, 1e-2, 0.05, 0.1, 0.2, 0.3] {
            let (m, k) = (90.0f64, 1.2e4f64);
            let c = 2.0 * zeta * (k * m).sqrt();
            let fn_hz = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
            let curve = sdof(m, k, c);
            let expected = fn_hz * closed_form_peak_ratio(zeta);
            let brackets = [(fn_hz * (1.0 - zeta), fn_hz), (fn_hz, fn_hz * (1.0 + zeta))];
            let (lo, hi) = brackets
                .into_iter()
                .find(|&(lo, hi)| lo < expected && expected <= hi)
                .expect("the seeds bracket the peak");
            let mut r = Refinement::new(lo, curve(lo), hi, curve(hi), 3e-10);
            let mut evaluations = 0;
            while let Some(f) = r.next_point() {
                r.feed(curve(f));
                evaluations += 1;
            }
            assert_rel(r.result().freq_hz, expected, 3e-10, "peak frequency");
            let most = if zeta <= 0.01 { 2 } else { 5 };
            assert!(evaluations <= most, "zeta {zeta}: {evaluations} evaluations");
        }
    }

    #[test]
    fn no_interior_maximum_means_no_peak() {
        // Monotone in the band: below the resonance the curve only rises.
        let curve = sdof(90.0, 1.2e4, 500.0);
        let s = run(&curve, Band::new(0.1, 1.0).unwrap(), 50);
        assert!(s.peak.is_none());
        assert_close(s.band_max.freq_hz, 1.0, 1e-12, "band max at the upper edge");
    }

    #[test]
    fn a_lightly_damped_peak_that_the_grid_misses_is_found_from_its_seed() {
        // A broad bump at 1.8 Hz plus a weak, very lightly damped resonance (zeta = 1e-5)
        // at 5 Hz on the bump's falling flank: the sum rises only within 1.8 % below 5 Hz,
        // a window that the 4.7 %-spaced grid steps over.
        let (m, k) = (90.0f64, 90.0 * (2.0 * std::f64::consts::PI * 5.0f64).powi(2));
        let zeta = 1e-5;
        let narrow = sdof(m, k, 2.0 * zeta * (k * m).sqrt());
        let curve = |f: f64| {
            let (x, n) = ((f - 1.8) / 0.5, narrow(f));
            let q = 1.0 + x * x;
            // Slopes in d/dw, as the narrow curve's.
            Sample {
                value: 2e4 / q + 1e-3 * n.value,
                slope: -2e4 * 2.0 * x / 0.5 / (q * q) / (2.0 * std::f64::consts::PI)
                    + 1e-3 * n.slope,
            }
        };
        let band = Band::new(0.1, 10.0).unwrap();
        let grid = band.log_grid(101);
        let samples: Vec<_> = grid.iter().map(|&f| curve(f)).collect();
        let unseeded = search(&grid, &samples, curve);
        assert!(unseeded.peak.unwrap().freq_hz < 3.0, "the grid alone sees only the broad bump");

        let fn_hz = 5.0;
        let mut seeded = grid.clone();
        seeded.extend([-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0].map(|k| fn_hz * (1.0 + k * zeta)));
        seeded.sort_by(f64::total_cmp);
        let samples: Vec<_> = seeded.iter().map(|&f| curve(f)).collect();
        let p = search(&seeded, &samples, curve).peak.unwrap();
        // The light resonance is the highest maximum; it lies within ~zeta^2 of f_n.
        assert_rel(p.freq_hz, fn_hz, 1e-8, "light peak frequency");
        assert!(p.value > 2.0 * unseeded.peak.unwrap().value);
        // A true local maximum: lower on both sides at 1e-9 relative.
        let h = 1e-9 * p.freq_hz;
        assert!(curve(p.freq_hz - h).value <= p.value && curve(p.freq_hz + h).value <= p.value);
    }
}
