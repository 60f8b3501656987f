//! A driver's day (docs/model.md sections 12 and 13): the random road of ISO 8608
//! seen by the drum and, a moment later, by the tire; the ISO 2631-1 weighted rms
//! accelerations at the seat under an operation, by adaptive quadrature of the
//! response spectrum; and the daily exposure A(8) and VDV of Directive 2002/44/EC.
//!
//! The reference route of these quantities: the frequency responses by faer's LU
//! ([`crate::frf::transfer`]). Study files do not reach it yet.

use num_complex::Complex64 as C64;

use crate::frf::{omega, transfer, transfers};
use crate::iso2631::{WD, WE, WK};
use crate::metrics::DrumPoint;
use crate::model::{Dof, Input, Model};

/// The spatial reference frequency of ISO 8608, cycles/m.
pub const N0: f64 = 0.1;

/// The band of the weighted rms integral, Hz (docs/model.md section 13).
pub const BAND_HZ: (f64, f64) = (0.5, 80.0);

/// The relative accuracy every weighted rms is integrated to.
pub const REL_TOL: f64 = 1e-9;

/// The EU action value of A(8), m/s^2 (Directive 2002/44/EC).
pub const ACTION_VALUE: f64 = 0.5;

/// The EU limit value of A(8), m/s^2.
pub const LIMIT_VALUE: f64 = 1.15;

/// An ISO 8608 road class, A (very good) to H, by the geometric mean of its range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoadClass {
    /// 16e-6 m^3.
    A,
    /// 64e-6 m^3.
    B,
    /// 256e-6 m^3.
    C,
    /// 1024e-6 m^3.
    D,
    /// 4096e-6 m^3.
    E,
    /// 16384e-6 m^3.
    F,
    /// 65536e-6 m^3.
    G,
    /// 262144e-6 m^3.
    H,
}

impl RoadClass {
    /// The class of letter `c` (`A` to `H`).
    pub fn from_letter(c: &str) -> Option<Self> {
        use RoadClass::*;
        Some(match c {
            "A" => A,
            "B" => B,
            "C" => C,
            "D" => D,
            "E" => E,
            "F" => F,
            "G" => G,
            "H" => H,
            _ => return None,
        })
    }

    /// `G_d(n0) = 16e-6 * 4^i` m^3, `i` = 0 for A.
    pub fn gd0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }
}

/// Which contact meets a point of the road first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// The drum, then the tire `tau = (l5 + l7) / v` later.
    DrumFirst,
    /// The tire, then the drum.
    TireFirst,
}

/// An operation of docs/model.md section 13: a road at a travel speed, a direction,
/// optionally a drum operating point running, for part of the day.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Operation {
    /// Travel speed, m/s.
    pub speed: f64,
    /// `G_d(n0)`, m^3.
    pub gd0: f64,
    /// The waviness `w` of `G_d(n) = G_d(n0) (n / n0)^-w`.
    pub waviness: f64,
    /// Which contact goes first.
    pub direction: Direction,
    /// The drum point running meanwhile, if any.
    pub drum: Option<DrumPoint>,
    /// Hours per day.
    pub hours: f64,
}

impl Operation {
    /// The temporal one-sided displacement PSD of the road, `G_q(f) = G_d(f / v) / v`
    /// (m^2/Hz).
    pub fn road_psd(&self, f_hz: f64) -> f64 {
        let n = f_hz / self.speed;
        self.gd0 * (n / N0).powf(-self.waviness) / self.speed
    }
}

/// The transfer from the road profile to the coordinates at `omega` rad/s with the
/// tire `tau` s behind (or ahead of) the drum: `H_drum + H_tire e^{-j w tau}` drum
/// first, `H_drum e^{-j w tau} + H_tire` tire first (docs/model.md section 12).
pub fn profile_transfer(model: &Model, omega: f64, tau: f64, direction: Direction) -> [C64; 5] {
    let [hd, ht] = transfers(model, [Input::Drum, Input::Road], omega);
    let delay = C64::from_polar(1.0, -omega * tau);
    std::array::from_fn(|i| match direction {
        Direction::DrumFirst => hd[i] + ht[i] * delay,
        Direction::TireFirst => hd[i] * delay + ht[i],
    })
}

/// The weighted rms accelerations of one operation (docs/model.md section 13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperationRms {
    /// Seat vertical, Wk, m/s^2.
    pub seat_z: f64,
    /// Seat fore-aft `x_s = h_s phi_c`, Wd, m/s^2.
    pub seat_x: f64,
    /// Cab pitch, We, rad/s^2.
    pub cab_pitch: f64,
}

impl OperationRms {
    /// The comfort total `a_v = sqrt(a_w,x^2 + a_w,z^2 + (0.40 a_w,pitch)^2)`.
    pub fn av(&self) -> f64 {
        (self.seat_x.powi(2) + self.seat_z.powi(2) + (0.40 * self.cab_pitch).powi(2)).sqrt()
    }
}

/// The weighted rms of `model` under `op`, the seat `h_s` m above the cab's CG:
/// `a_w^2 = integral over BAND_HZ of |W|^2 S(f) df + (|W(f_d)| a_d)^2 / 2`, the
/// integral by adaptive Gauss-Kronrod quadrature ([`integrate`]) with the modes as
/// break points, to [`REL_TOL`].
pub fn operation_rms(model: &Model, op: &Operation, h_s: f64, modes_hz: &[f64]) -> OperationRms {
    let p = model.params();
    let tau = (p.l5 + p.l7) / op.speed;
    let (seat, pitch) = (Dof::Seat.index(), Dof::CabPitch.index());
    let integrand = |f: f64| {
        let w = omega(f);
        let h = profile_transfer(model, w, tau, op.direction);
        let s = w.powi(4) * op.road_psd(f);
        [
            WK.magnitude(f).powi(2) * s * h[seat].norm_sqr(),
            WD.magnitude(f).powi(2) * s * (h_s * h[pitch]).norm_sqr(),
            WE.magnitude(f).powi(2) * s * h[pitch].norm_sqr(),
        ]
    };
    let (lo, hi) = BAND_HZ;
    let mut breaks = vec![lo];
    breaks.extend(modes_hz.iter().copied().filter(|&f| f > lo && f < hi));
    breaks.push(hi);
    breaks.sort_by(f64::total_cmp);
    let mut sq = integrate(integrand, &breaks, REL_TOL);
    if let Some(d) = op.drum {
        let w = omega(d.freq_hz);
        let hd = transfer(model, Input::Drum, w);
        let acc = |h: C64| w * w * h.norm() * d.amplitude;
        let f = d.freq_hz;
        sq[0] += (WK.magnitude(f) * acc(hd[seat])).powi(2) / 2.0;
        sq[1] += (WD.magnitude(f) * acc(h_s * hd[pitch])).powi(2) / 2.0;
        sq[2] += (WE.magnitude(f) * acc(hd[pitch])).powi(2) / 2.0;
    }
    OperationRms { seat_z: sq[0].sqrt(), seat_x: sq[1].sqrt(), cab_pitch: sq[2].sqrt() }
}

/// The daily exposure over the operations (Directive 2002/44/EC; hours `T_o`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exposure {
    /// `A_z(8) = sqrt(sum a_w,z^2 T_o / 8)`, m/s^2.
    pub a8_z: f64,
    /// `A_x(8) = 1.4 sqrt(sum a_w,x^2 T_o / 8)`, m/s^2.
    pub a8_x: f64,
    /// `VDV_z = (sum (1.4 a_w,z)^4 T_o 3600)^(1/4)` (estimated), m/s^1.75.
    pub vdv_z: f64,
    /// `VDV_x = (sum (1.4 * 1.4 a_w,x)^4 T_o 3600)^(1/4)`, m/s^1.75.
    pub vdv_x: f64,
}

impl Exposure {
    /// The exposure of `(rms, hours)` per operation.
    pub fn of(ops: &[(OperationRms, f64)]) -> Self {
        let sum = |f: &dyn Fn(&OperationRms) -> f64| ops.iter().map(|(r, t)| f(r) * t).sum::<f64>();
        Self {
            a8_z: (sum(&|r| r.seat_z.powi(2)) / 8.0).sqrt(),
            a8_x: 1.4 * (sum(&|r| r.seat_x.powi(2)) / 8.0).sqrt(),
            vdv_z: (3600.0 * sum(&|r| (1.4 * r.seat_z).powi(4))).powf(0.25),
            vdv_x: (3600.0 * sum(&|r| (1.4 * 1.4 * r.seat_x).powi(4))).powf(0.25),
        }
    }

    /// `A(8) = max(A_x(8), A_z(8))`.
    pub fn a8(&self) -> f64 {
        self.a8_x.max(self.a8_z)
    }
}

/// Nodes (0 to 1, the last the centre) and weights of the 15-point Kronrod rule and
/// the embedded 7-point Gauss rule (at the odd-indexed nodes) on [-1, 1].
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The Kronrod estimate over `[a, b]` of each of the `N` components of `f`, and
/// `|Kronrod - Gauss|` as its error.
fn kronrod<const N: usize>(f: &impl Fn(f64) -> [f64; N], a: f64, b: f64) -> ([f64; N], [f64; N]) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let centre = f(c);
    let mut k: [f64; N] = centre.map(|v| v * WGK[7]);
    let mut g: [f64; N] = centre.map(|v| v * WG[3]);
    for j in 0..7 {
        let (lo, hi) = (f(c - h * XGK[j]), f(c + h * XGK[j]));
        for n in 0..N {
            k[n] += WGK[j] * (lo[n] + hi[n]);
            if j % 2 == 1 {
                g[n] += WG[j / 2] * (lo[n] + hi[n]);
            }
        }
    }
    (k.map(|v| v * h), std::array::from_fn(|n| ((k[n] - g[n]) * h).abs()))
}

/// Intervals at most of [`integrate`]; far more than the resonances and the
/// interference of the two contacts need.
const MAX_INTERVALS: usize = 20_000;

/// The integrals of the `N` components of `f` from the first to the last of
/// `breaks` (ascending): adaptive 7-15 Gauss-Kronrod, starting from the intervals
/// between the break points, each cut into 16 equal pieces, splitting the interval
/// of largest relative error until every component's estimated error is below
/// `rel_tol` of its value.
pub fn integrate<const N: usize>(
    f: impl Fn(f64) -> [f64; N],
    breaks: &[f64],
    rel_tol: f64,
) -> [f64; N] {
    let mut parts: Vec<(f64, f64, [f64; N], [f64; N])> = Vec::new();
    for w in breaks.windows(2) {
        for k in 0..16 {
            let a = w[0] + (w[1] - w[0]) * f64::from(k) / 16.0;
            let b = w[0] + (w[1] - w[0]) * f64::from(k + 1) / 16.0;
            let (v, e) = kronrod(&f, a, b);
            parts.push((a, b, v, e));
        }
    }
    loop {
        let total: [f64; N] = std::array::from_fn(|n| parts.iter().map(|p| p.2[n]).sum());
        let error: [f64; N] = std::array::from_fn(|n| parts.iter().map(|p| p.3[n]).sum());
        let done = (0..N).all(|n| error[n] <= rel_tol * total[n].abs());
        if done || parts.len() >= MAX_INTERVALS {
            return total;
        }
        // The part of largest error relative to its component's total.
        let score = |p: &(f64, f64, [f64; N], [f64; N])| {
            (0..N).map(|n| p.3[n] / total[n].abs().max(f64::MIN_POSITIVE)).fold(0.0, f64::max)
        };
        let worst = (0..parts.len())
            .max_by(|&i, &j| score(&parts[i]).total_cmp(&score(&parts[j])))
            .unwrap_or(0);
        let (a, b, _, _) = parts.swap_remove(worst);
        let m = 0.5 * (a + b);
        for (x, y) in [(a, m), (m, b)] {
            let (v, e) = kronrod(&f, x, y);
            parts.push((x, y, v, e));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::testing::{assert_close, assert_rel};
    use std::f64::consts::PI;

    #[test]
    fn the_reference_roller_s_day_matches_section_13() {
        // docs/model.md section 13, from an independent implementation, printed to 6
        // significant digits: tolerance half a unit of the last digit (relative 5e-6).
        // Compaction: class D, 4 km/h, drum first, drum at 28 Hz / 1.9 mm; transport:
        // class C, 12 km/h, no drum; 6 h and 1 h.
        let model = Model::new(Params::REFERENCE).unwrap();
        let modes: Vec<f64> =
            crate::modes::modes(&model).unwrap().iter().map(|m| m.natural_hz).collect();
        let op = |v_kmh: f64, class: RoadClass, drum, hours| Operation {
            speed: v_kmh / 3.6,
            gd0: class.gd0(),
            waviness: 2.0,
            direction: Direction::DrumFirst,
            drum,
            hours,
        };
        let compaction =
            op(4.0, RoadClass::D, Some(DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 }), 6.0);
        let transport = op(12.0, RoadClass::C, None, 1.0);
        let c = operation_rms(&model, &compaction, 0.8, &modes);
        assert_rel(c.seat_z, 1.07264, 5e-6, "seat a_w,z");
        assert_rel(c.seat_x, 0.576710, 5e-6, "seat a_w,x");
        assert_rel(c.cab_pitch, 0.413737, 5e-6, "cab pitch a_w");
        let t = operation_rms(&model, &transport, 0.8, &modes);
        let e = Exposure::of(&[(c, compaction.hours), (t, transport.hours)]);
        assert_rel(e.a8_z, 0.990186, 5e-6, "A_z(8)");
        assert_rel(e.a8(), 0.990186, 5e-6, "A(8) = A_z(8)");
        assert!(e.a8() > ACTION_VALUE && e.a8() < LIMIT_VALUE);
    }

    #[test]
    fn quadrature_meets_closed_forms() {
        // A Lorentzian 1 / (1 + ((f - f0) / g)^2) over [a, b]: g (atan((b - f0) / g) -
        // atan((a - f0) / g)), a peak 1e-3 of the band wide; and the displacement of a
        // mass on a spring and dashpot under white-noise force, integral over w of
        // 1 / ((wn^2 - w^2)^2 + (2 zeta wn w)^2) from 0 to infinity = pi / (4 zeta wn^3),
        // integrated to 1e4 wn (the tail beyond, ~1 / (3 (1e4 wn)^3), is 1e-12 of it).
        // Both to 1e-9 relative, the integrator's tolerance.
        let (f0, g, a, b) = (7.3, 0.05, 0.5, 80.0);
        let [v] = integrate(|f| [1.0 / (1.0 + ((f - f0) / g).powi(2))], &[a, b], 1e-11);
        let exact = g * (((b - f0) / g).atan() - ((a - f0) / g).atan());
        assert_rel(v, exact, 1e-9, "Lorentzian");
        let (wn, zeta) = (2.0 * PI * 3.0, 0.05);
        let sdof = |w: f64| [1.0 / ((wn * wn - w * w).powi(2) + (2.0 * zeta * wn * w).powi(2))];
        let [v] = integrate(sdof, &[0.0, wn, 1e4 * wn], 1e-11);
        assert_rel(v, PI / (4.0 * zeta * wn.powi(3)), 1e-9, "SDOF white noise");
    }

    #[test]
    fn the_two_contacts_cancel_where_the_delay_is_half_a_period() {
        // A roller symmetric fore and aft about the body's CG: drum and tire alike at
        // l5 = l7, the cab mounts alike at -l4 = l6 on the body and l2 = l3 on the cab,
        // the seat over the cab's CG. The body's bounce then answers the drum and the
        // tire alike, H, and from the profile drum first it is H (1 + e^{-j w tau}):
        // zero where w tau is an odd multiple of pi, f = (2k + 1) v / (2 (l5 + l7)), and
        // twice H where it is an even one. 1e-12 of |H| and 1e-12 relative.
        let mut p = Params::REFERENCE;
        (p.l5, p.l7, p.k_t, p.c_t) = (1.5, 1.5, p.k_d, p.c_d);
        (p.l4, p.l1) = (-p.l6, 0.0);
        let model = Model::new(p).unwrap();
        let (v, body) = (2.0, Dof::Body.index());
        let tau = 3.0 / v;
        for k in 0..5 {
            let f = (2.0 * f64::from(k) + 1.0) / (2.0 * tau);
            let h = profile_transfer(&model, omega(f), tau, Direction::DrumFirst);
            let one = transfer(&model, Input::Road, omega(f))[body].norm();
            assert_close(h[body].norm(), 0.0, 1e-12 * one, "cancelled bounce");
            let f = f64::from(k + 1) / tau;
            let h = profile_transfer(&model, omega(f), tau, Direction::TireFirst);
            let one = transfer(&model, Input::Road, omega(f))[body].norm();
            assert_rel(h[body].norm(), 2.0 * one, 1e-12, "doubled bounce");
        }
    }

    #[test]
    fn the_road_spectrum_follows_iso_8608() {
        // Classes 16e-6 x 4^i (A to H); at waviness 2, G_q(f) = G_d(n0) n0^2 v / f^2.
        let expected = [16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6];
        for (letter, e) in ["A", "B", "C", "D", "E", "F", "G", "H"].iter().zip(expected) {
            assert_rel(RoadClass::from_letter(letter).unwrap().gd0(), e, 1e-15, letter);
        }
        assert_eq!(RoadClass::from_letter("I"), None);
        let op = Operation {
            speed: 3.0,
            gd0: 1e-3,
            waviness: 2.0,
            direction: Direction::DrumFirst,
            drum: None,
            hours: 1.0,
        };
        for f in [0.5, 3.0, 40.0] {
            assert_rel(op.road_psd(f), 1e-3 * N0 * N0 * 3.0 / (f * f), 1e-14, "G_q");
        }
    }
}
