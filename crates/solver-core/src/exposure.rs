//! A driver's day (docs/model.md sections 12 and 13): the random road of ISO 8608
//! seen by the drum and, a moment later, by the tire; the ISO 2631-1 weighted rms
//! accelerations at the seat under an operation, by adaptive quadrature of the
//! response spectrum; and the daily exposure A(8) and VDV of Directive 2002/44/EC.
//!
//! Two routes: [`operation_rms`], the reference, integrates each operation on its
//! own with faer's LU at every node ([`crate::frf::transfers`]); [`day_rms`], the
//! sweep's, takes the closed form of [`crate::residues`] where it exists, and else
//! ([`quadrature_day`]) integrates all operations of a configuration on one
//! partition of the band, the nodes solved in lanes ([`crate::batch::inputs_batch`]).

use num_complex::Complex64 as C64;

use crate::batch::{Inputs, LANES, LaneOp, inputs_batch, on_isa};
use crate::drum::DrumPoint;
use crate::fallbacks::Fallbacks;
use crate::frf::{Lu5, omega, transfer, transfers};
use crate::iso2631::{WD, WE, WK};
use crate::model::{Dof, Input, Model, NDOF};
use crate::modes::Mode;
use crate::quadrature::{GAUSS_AT, NODES, Oscillatory, WG, WGK, adaptive, integrate, panel_nodes};
use crate::travel::deflection;

/// The spatial reference frequency of ISO 8608, cycles/m.
pub const N0: f64 = 0.1;

/// The band of the weighted rms integral, Hz (docs/model.md section 13).
pub const BAND_HZ: (f64, f64) = (0.5, 80.0);

/// The relative tolerance of the reference route's error estimate `|Kronrod - Gauss|`
/// for every mean square: 1e-11, so that the route is within 1e-9 of the value, the
/// accuracy the closed form ([`crate::residues`]) is held to. At 1e-9 on the estimate a
/// cab mount's stroke was seen off by 1e-7: under an oscillating `e^{-j w tau}` the
/// estimate can be small by accident on a panel.
pub const REL_TOL: f64 = 1e-11;

/// The relative accuracy the sweep's route ([`day_rms`]) integrates to: the error
/// estimate `|Kronrod - Gauss|` is pessimistic by orders of magnitude on resolved
/// panels, and the tests hold the results to 1e-7 of the reference route's, well
/// inside the 1e-6 docs/model.md section 13 asks for.
pub const SWEEP_REL_TOL: f64 = 1e-6;

/// The EU action value of A(8), m/s^2 (Directive 2002/44/EC).
pub const ACTION_VALUE: f64 = 0.5;

/// The EU limit value of A(8), m/s^2.
pub const LIMIT_VALUE: f64 = 1.15;

/// The EU action value of the vibration dose value, m/s^1.75.
pub const VDV_ACTION_VALUE: f64 = 9.1;

/// The EU limit value of the vibration dose value, m/s^1.75.
pub const VDV_LIMIT_VALUE: f64 = 21.0;

/// Where a daily exposure A(8) stands against the values of Directive 2002/44/EC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// A(8) at most the action value.
    BelowAction,
    /// Above the action value, at most the limit value: the employer must act.
    BetweenActionAndLimit,
    /// Above the limit value: the operator may not be exposed so.
    AboveLimit,
}

impl Verdict {
    /// The verdict on `a8` (m/s^2).
    pub fn of(a8: f64) -> Self {
        if a8 <= ACTION_VALUE {
            Verdict::BelowAction
        } else if a8 <= LIMIT_VALUE {
            Verdict::BetweenActionAndLimit
        } else {
            Verdict::AboveLimit
        }
    }

    /// As the results write it: `below_action`, `between_action_and_limit`,
    /// `above_limit`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::BelowAction => "below_action",
            Verdict::BetweenActionAndLimit => "between_action_and_limit",
            Verdict::AboveLimit => "above_limit",
        }
    }

    /// The verdict written as `name` ([`Verdict::name`]), if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        [Verdict::BelowAction, Verdict::BetweenActionAndLimit, Verdict::AboveLimit]
            .into_iter()
            .find(|v| v.name() == name)
    }

    /// Where it stands, in words, with the values (m/s^2): `above the action value
    /// 0.5, below the limit value 1.15`.
    pub fn words(self) -> String {
        match self {
            Verdict::BelowAction => format!("below the action value {ACTION_VALUE}"),
            Verdict::BetweenActionAndLimit => {
                format!(
                    "above the action value {ACTION_VALUE}, below the limit value {LIMIT_VALUE}"
                )
            }
            Verdict::AboveLimit => format!("above the limit value {LIMIT_VALUE}"),
        }
    }
}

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

impl Direction {
    /// As a study file writes it: `drum_first`, `tire_first`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::DrumFirst => "drum_first",
            Direction::TireFirst => "tire_first",
        }
    }

    /// The direction named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        [Direction::DrumFirst, Direction::TireFirst].into_iter().find(|d| d.name() == name)
    }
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
    delayed(hd, ht, omega, tau, direction)
}

/// The profile transfer of the drum's and the tire's transfers `hd`, `ht` at `omega`
/// rad/s with the tire `tau` s behind (or ahead of) the drum ([`profile_transfer`],
/// for transfers however solved).
pub fn delayed(hd: [C64; 5], ht: [C64; 5], omega: f64, tau: f64, direction: Direction) -> [C64; 5] {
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
    /// The rms stroke of the seat and both cab mounts (docs/model.md section 14), m.
    pub stroke: [f64; 3],
}

impl OperationRms {
    /// The rms from the mean squares of [`day_psd`]'s components.
    fn of_squares(sq: [f64; PER_OP]) -> Self {
        Self {
            seat_z: sq[0].sqrt(),
            seat_x: sq[1].sqrt(),
            cab_pitch: sq[2].sqrt(),
            stroke: [sq[3].sqrt(), sq[4].sqrt(), sq[5].sqrt()],
        }
    }

    /// The comfort total `a_v = sqrt(a_w,x^2 + a_w,z^2 + (0.40 a_w,pitch)^2)`.
    pub fn av(&self) -> f64 {
        (self.seat_x.powi(2) + self.seat_z.powi(2) + (0.40 * self.cab_pitch).powi(2)).sqrt()
    }
}

/// The spectra integrated under the road of `op` at `f_hz`: the weighted
/// acceleration PSDs `|W_i(f)|^2 S_i(f)` of the seat vertical (Wk), the seat
/// fore-aft `h_s phi_c` (Wd) and the cab pitch (We), in (m/s^2)^2/Hz and
/// (rad/s^2)^2/Hz; then the deflection PSDs `|D_e,q(w)|^2 G_q(f)` of the seat and
/// the two cab mounts (docs/model.md section 14), m^2/Hz.
pub fn day_psd(model: &Model, op: &Operation, h_s: f64, f_hz: f64) -> [f64; PER_OP] {
    let p = model.params();
    let tau = (p.l5 + p.l7) / op.speed;
    let w = omega(f_hz);
    let h = profile_transfer(model, w, tau, op.direction);
    let g = op.road_psd(f_hz);
    let s = w.powi(4) * g;
    let (seat, pitch) = (Dof::Seat.index(), Dof::CabPitch.index());
    let stroke = |e: usize| deflection(&model.elements[e].g, &h).norm_sqr() * g;
    [
        WK.squared(f_hz) * s * h[seat].norm_sqr(),
        WD.squared(f_hz) * s * (h_s * h[pitch]).norm_sqr(),
        WE.squared(f_hz) * s * h[pitch].norm_sqr(),
        stroke(0),
        stroke(1),
        stroke(2),
    ]
}

/// The mean squares the drum's line adds under `op` to [`day_psd`]'s components:
/// `(|W(f_d)| a_d)^2 / 2` for the seat vertical, fore-aft and the cab pitch, and
/// `|D_e,drum(w_d)|^2 A_d^2 / 2` for the strokes; zero without the drum.
pub fn drum_line(model: &Model, op: &Operation, h_s: f64) -> [f64; PER_OP] {
    let mut sq = [0.0; PER_OP];
    if let Some(d) = op.drum {
        let hd = transfer(model, Input::Drum, omega(d.freq_hz));
        add_drum_line(&mut sq, model, d, h_s, hd);
    }
    sq
}

/// The weighted rms of `model` under `op`, the seat `h_s` m above the cab's CG:
/// `a_w^2 = integral over BAND_HZ of |W|^2 S(f) df + (|W(f_d)| a_d)^2 / 2`, the
/// integral ([`day_psd`]) by adaptive Gauss-Kronrod quadrature ([`integrate`])
/// with the modes as break points, to [`REL_TOL`]; and the rms strokes alike.
pub fn operation_rms(model: &Model, op: &Operation, h_s: f64, modes_hz: &[f64]) -> OperationRms {
    let mut sq = integrate(|f| day_psd(model, op, h_s, f), &breaks(modes_hz), REL_TOL);
    for (s, line) in sq.iter_mut().zip(drum_line(model, op, h_s)) {
        *s += line;
    }
    OperationRms::of_squares(sq)
}

/// The band's ends and the modes inside it, ascending: the break points of the
/// integration.
fn breaks(modes_hz: &[f64]) -> Vec<f64> {
    let (lo, hi) = BAND_HZ;
    let mut breaks = vec![lo];
    breaks.extend(modes_hz.iter().copied().filter(|&f| f > lo && f < hi));
    breaks.push(hi);
    breaks.sort_by(f64::total_cmp);
    breaks
}

/// Adds the drum's line to the mean squares of [`day_psd`]'s components: `(|W(f_d)|
/// w_d^2 |H_drum(w_d)| A_d)^2 / 2` for the accelerations, `|D_e,drum(w_d)|^2 A_d^2 / 2`
/// for the strokes; `hd` is H of the drum input at `f_d`.
fn add_drum_line(sq: &mut [f64], model: &Model, d: DrumPoint, h_s: f64, hd: [C64; 5]) {
    let (f, w) = (d.freq_hz, omega(d.freq_hz));
    let acc = |h: C64| w * w * h.norm() * d.amplitude;
    let (seat, pitch) = (Dof::Seat.index(), Dof::CabPitch.index());
    sq[0] += (WK.magnitude(f) * acc(hd[seat])).powi(2) / 2.0;
    sq[1] += (WD.magnitude(f) * acc(h_s * hd[pitch])).powi(2) / 2.0;
    sq[2] += (WE.magnitude(f) * acc(hd[pitch])).powi(2) / 2.0;
    for e in 0..3 {
        sq[3 + e] += (deflection(&model.elements[e].g, &hd).norm() * d.amplitude).powi(2) / 2.0;
    }
}

/// Components of the integrand per operation: [`day_psd`]'s.
pub const PER_OP: usize = 6;

/// What a sweep's thread hands [`day_rms`] that it has already: the closed form's parts
/// kept across days ([`crate::residues::WeightingTerms`]), and `H` of the drum's input
/// at the drum's frequencies (Hz) it has solved for the drum's metrics, which the
/// drum's lines of the operations take rather than solve again.
pub struct Known<'a> {
    /// The closed form's parts that depend on the operations alone.
    pub terms: &'a mut crate::residues::WeightingTerms,
    /// `(frequency, H_drum)` per drum point solved.
    pub drums: &'a [(f64, [C64; NDOF])],
}

/// The weighted rms of `model` under every one of `ops` (the sweep's route), with the
/// rms strokes: in closed form ([`crate::residues::day`], to
/// [`crate::residues::CLOSED_FORM_TOL`]) where the laws are rational and the roads of
/// waviness 2, else by [`quadrature_day`] (to [`SWEEP_REL_TOL`]). A day that has a
/// closed form whose sums could not be vouched for is integrated to
/// [`REFUSED_REL_TOL`] and counted in `fallbacks.quadrature_days`. `known` is what the
/// caller has already ([`Known`]).
pub fn day_rms(
    model: &Model,
    ops: &[Operation],
    h_s: f64,
    modes: &[Mode],
    known: Known<'_>,
    fallbacks: &mut Fallbacks,
) -> Vec<OperationRms> {
    if ops.is_empty() {
        return Vec::new();
    }
    let sq = match crate::residues::day(model, ops, h_s, modes, known.terms) {
        Some(sq) => sq.concat(),
        None => {
            let modes_hz: Vec<f64> = modes.iter().map(|m| m.natural_hz).collect();
            // A day the closed form refused is integrated to its accuracy, so that the
            // sweep's numbers do not jump by the quadrature's error where a search or a
            // grid crosses from one to the other.
            let tol = if crate::residues::applies(model, ops) {
                fallbacks.quadrature_days += 1;
                REFUSED_REL_TOL
            } else {
                SWEEP_REL_TOL
            };
            quadrature_squares(model, ops, h_s, &modes_hz, tol, fallbacks).0
        }
    };
    with_drum_lines(model, ops, h_s, &sq, known.drums)
}

/// The error estimate's tolerance for a day the closed form refused: the closed
/// form's own accuracy (the estimate is pessimistic on resolved panels, as at
/// [`SWEEP_REL_TOL`]).
pub const REFUSED_REL_TOL: f64 = 1e-9;

/// How many integration nodes (frequencies at which H is solved) [`quadrature_day`]
/// takes for `model` under `ops`: what the day costs by quadrature, node by node.
pub fn day_nodes(model: &Model, ops: &[Operation], h_s: f64, modes_hz: &[f64]) -> usize {
    quadrature_day(model, ops, h_s, modes_hz, &mut Fallbacks::default()).1
}

/// The rms of each operation from the mean squares `sq` of its [`PER_OP`] components
/// (operation after operation), the drum's line added where it runs.
fn with_drum_lines(
    model: &Model,
    ops: &[Operation],
    h_s: f64,
    sq: &[f64],
    drums: &[(f64, [C64; NDOF])],
) -> Vec<OperationRms> {
    ops.iter()
        .zip(sq.chunks(PER_OP))
        .map(|(op, sq)| {
            let mut sq: [f64; PER_OP] = std::array::from_fn(|k| sq[k]);
            if let Some(d) = op.drum {
                let known = drums.iter().find(|(f, _)| f.to_bits() == d.freq_hz.to_bits());
                let hd = known.map_or_else(
                    || {
                        let w = omega(d.freq_hz);
                        let lu = Lu5::factor(model.dynamic_stiffness(w));
                        lu.solve(model.input_at(Input::Drum, w).0)
                    },
                    |&(_, h)| h,
                );
                add_drum_line(&mut sq, model, d, h_s, hd);
            }
            OperationRms::of_squares(sq)
        })
        .collect()
}

/// The weighted rms of `model` under every one of `ops` by quadrature, to
/// [`SWEEP_REL_TOL`], with the rms strokes, and how many nodes its integrals took.
///
/// One partition of the band serves all operations: each node's `H_drum` and
/// `H_tire` (one `L D L^T`, two right-hand sides, in lanes) are shared. Each
/// component's integrand `|A + B e^{-j w tau}|^2 c(f)` (drum first; `A`, `B` the
/// component's response to the drum and the tire input, `c` the weighting and road
/// spectrum) is split as `(|A|^2 + |B|^2) c + 2 Re(A conj(B) c e^{j w tau})`: the
/// first part by the 7-15 rule, the second by its oscillatory weights
/// ([`Oscillatory`]). Both parts are as smooth as the responses, so the panels
/// resolve the resonances, not the interference of the two contacts. Adaptive from
/// [`crate::quadrature::BREAK_PIECES`] panels between break points ([`adaptive`]).
/// Counts in `fallbacks` the nodes the pivoted LU solved again, and a day whose
/// integrals stopped at the panel limit.
pub fn quadrature_day(
    model: &Model,
    ops: &[Operation],
    h_s: f64,
    modes_hz: &[f64],
    fallbacks: &mut Fallbacks,
) -> (Vec<OperationRms>, usize) {
    let (sq, counted) = quadrature_squares(model, ops, h_s, modes_hz, SWEEP_REL_TOL, fallbacks);
    (with_drum_lines(model, ops, h_s, &sq, &[]), counted)
}

/// [`quadrature_day`]'s mean squares to the relative tolerance `tol` on its error
/// estimate, [`PER_OP`] per operation, the drum's lines not included, and how many
/// nodes they took.
fn quadrature_squares(
    model: &Model,
    ops: &[Operation],
    h_s: f64,
    modes_hz: &[f64],
    tol: f64,
    fallbacks: &mut Fallbacks,
) -> (Vec<f64>, usize) {
    if ops.is_empty() {
        return (Vec::new(), 0);
    }
    let p = model.params();
    let mut counted = 0;
    let pivoted = &mut fallbacks.pivoted_lanes;
    let g: [[f64; NDOF]; 3] = std::array::from_fn(|e| model.elements[e].g);
    // Per operation: tau, the sign of the delay's phase in the cross term (+ drum
    // first), and ln of G_q(f) = gd0 / v (f / (v n0))^-w at f = 1 Hz.
    let per_op: Vec<(f64, f64, f64)> = ops
        .iter()
        .map(|op| {
            let tau = (p.l5 + p.l7) / op.speed;
            let sign = if op.direction == Direction::DrumFirst { 1.0 } else { -1.0 };
            let ln_g1 = (op.gd0 / op.speed).ln() + op.waviness * (op.speed * N0).ln();
            (tau, sign, ln_g1)
        })
        .collect();
    let n = PER_OP * ops.len();
    // Per node, per operation and component: the smooth part P and the cross term's
    // Q (re, im).
    let (mut nodes, mut values) = (Vec::new(), Vec::new());
    // The oscillatory rules built so far, by the bits of their theta: the panels
    // between two break points share their width, so an operation's rule serves
    // them all (and their halves each other's).
    let (mut thetas, mut rules): (Vec<u64>, Vec<Oscillatory>) = (Vec::new(), Vec::new());
    let estimate = |panels: &[(f64, f64)], out: &mut [f64]| {
        nodes.clear();
        nodes.extend(panels.iter().flat_map(|&(a, b)| panel_nodes(a, b)));
        counted += nodes.len();
        // Every value is written below: the buffer only grows, never cleared.
        if values.len() < nodes.len() * n * 3 {
            values.resize(nodes.len() * n * 3, 0.0);
        }
        for (chunk, out) in nodes.chunks(LANES).zip(values.chunks_mut(LANES * n * 3)) {
            let w: [f64; LANES] = std::array::from_fn(|l| omega(chunk[l.min(chunk.len() - 1)]));
            let b = inputs_batch(model, &w);
            *pivoted += b.redone[..chunk.len()].iter().filter(|&&r| r).count() as u64;
            let f: [f64; LANES] = std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
            on_isa(
                model.isa(),
                NodeValues {
                    b: &b,
                    f: &f,
                    lanes: chunk.len(),
                    g: &g,
                    h_s,
                    ops,
                    per_op: &per_op,
                    out,
                },
            );
        }
        for (k, (&(a, b), out)) in panels.iter().zip(out.chunks_mut(2 * n)).enumerate() {
            let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
            for (o, &(tau, sign, _)) in per_op.iter().enumerate() {
                let two_pi_tau = 2.0 * std::f64::consts::PI * tau;
                let theta = sign * two_pi_tau * h;
                let at_rule = match thetas.iter().position(|&t| t == theta.to_bits()) {
                    Some(i) => i,
                    None => {
                        thetas.push(theta.to_bits());
                        rules.push(Oscillatory::new(theta));
                        rules.len() - 1
                    }
                };
                let rule = &rules[at_rule];
                let phase = C64::from_polar(1.0, sign * two_pi_tau * c);
                // The operation's six components side by side (independent sums, one
                // node's values contiguous), each summed in the order of
                // `kronrod_gauss` and of the rule's nodes.
                let node = |j: usize| {
                    let at = ((NODES * k + j) * n + PER_OP * o) * 3;
                    &values[at..at + PER_OP * 3]
                };
                let (mut pk, mut pg) = ([0.0; PER_OP], [0.0; PER_OP]);
                let last = node(14);
                for m in 0..PER_OP {
                    (pk[m], pg[m]) = (WGK[7] * last[3 * m], WG[3] * last[3 * m]);
                }
                for j in 0..7 {
                    let (a, b) = (node(2 * j), node(2 * j + 1));
                    for m in 0..PER_OP {
                        let pair = a[3 * m] + b[3 * m];
                        pk[m] += WGK[j] * pair;
                        if j % 2 == 1 {
                            pg[m] += WG[j / 2] * pair;
                        }
                    }
                }
                let (mut qk, mut qg) = ([C64::new(0.0, 0.0); PER_OP], [C64::new(0.0, 0.0); PER_OP]);
                for j in 0..NODES {
                    let (v, w) = (node(j), rule.kronrod[j]);
                    for m in 0..PER_OP {
                        qk[m] += w * C64::new(v[3 * m + 1], v[3 * m + 2]);
                    }
                }
                for (g, &j) in GAUSS_AT.iter().enumerate() {
                    let (v, w) = (node(j), rule.gauss[g]);
                    for m in 0..PER_OP {
                        qg[m] += w * C64::new(v[3 * m + 1], v[3 * m + 2]);
                    }
                }
                for m in 0..PER_OP {
                    let kr = pk[m] + 2.0 * (phase * qk[m]).re;
                    let gs = pg[m] + 2.0 * (phase * qg[m]).re;
                    out[PER_OP * o + m] = kr * h;
                    out[n + PER_OP * o + m] = ((kr - gs) * h).abs();
                }
            }
        }
    };
    let (sq, converged) = adaptive(n, &breaks(modes_hz), tol, estimate);
    fallbacks.unconverged_integrals += u64::from(!converged);
    (sq, counted)
}

/// The integrand's values at [`LANES`] nodes of [`day_rms_with_nodes`]: per node, per
/// operation and component, the smooth part `(|A|^2 + |B|^2) c` and the cross term
/// `A conj(B) c` (re, im). A [`LaneOp`], so that its loops over the lanes are compiled
/// for the sweep's instruction set; it multiplies and adds as written (no fused
/// multiply-add), so every instruction set gives the same bits.
struct NodeValues<'a> {
    /// H of the drum and of the tire input at the nodes.
    b: &'a Inputs<LANES>,
    /// The nodes, Hz (the last repeated past `lanes`).
    f: &'a [f64; LANES],
    /// How many of the lanes are nodes.
    lanes: usize,
    /// The isolators' row vectors.
    g: &'a [[f64; NDOF]; 3],
    h_s: f64,
    ops: &'a [Operation],
    /// Per operation: tau, the cross term's sign, ln G_q(1 Hz).
    per_op: &'a [(f64, f64, f64)],
    /// `lanes` nodes of `ops.len() * PER_OP * 3` values.
    out: &'a mut [f64],
}

impl LaneOp for NodeValues<'_> {
    type Output = ();

    #[inline(always)]
    fn run<const FMA: bool>(self) {
        const L: usize = LANES;
        let [(dr, di), (tr, ti)] = &self.b.h;
        let (seat, pitch) = (Dof::Seat.index(), Dof::CabPitch.index());
        // The components' responses to each input (A: drum, B: tire), re and im, per
        // lane; a deflection `g . h` summed as `travel::deflection` sums it.
        let mut a = [([0.0; L], [0.0; L]); PER_OP];
        let mut bt = [([0.0; L], [0.0; L]); PER_OP];
        for (m, i) in [(0, seat), (1, pitch), (2, pitch)] {
            a[m] = (dr[i], di[i]);
            bt[m] = (tr[i], ti[i]);
        }
        for e in 0..3 {
            let g = &self.g[e];
            for (out, (hr, hi)) in [(&mut a[3 + e], (dr, di)), (&mut bt[3 + e], (tr, ti))] {
                for l in 0..L {
                    let (mut re, mut im) = (0.0, 0.0);
                    for i in 0..NDOF {
                        re += g[i] * hr[i][l];
                        im += g[i] * hi[i][l];
                    }
                    (out.0[l], out.1[l]) = (re, im);
                }
            }
        }
        let (mut wk, mut wd, mut we, mut w4, mut ln_f) =
            ([0.0; L], [0.0; L], [0.0; L], [0.0; L], [0.0; L]);
        for l in 0..L {
            let f = self.f[l];
            wk[l] = WK.squared(f);
            wd[l] = WD.squared(f) * self.h_s * self.h_s;
            we[l] = WE.squared(f);
            w4[l] = self.b.omega[l].powi(4);
            ln_f[l] = f.ln();
        }
        let weights = [wk, wd, we];
        let n3 = self.ops.len() * PER_OP * 3;
        for (o, (&(_, _, ln_g1), op)) in self.per_op.iter().zip(self.ops).enumerate() {
            let mut gq = [0.0; L];
            for l in 0..L {
                gq[l] = (ln_g1 - op.waviness * ln_f[l]).exp();
            }
            for m in 0..PER_OP {
                let ((ar, ai), (br, bi)) = (&a[m], &bt[m]);
                let mut c = gq;
                if m < 3 {
                    for l in 0..L {
                        c[l] = weights[m][l] * w4[l] * gq[l];
                    }
                }
                let (mut p, mut qr, mut qi) = ([0.0; L], [0.0; L], [0.0; L]);
                for l in 0..L {
                    // A conj(B) c, as num-complex multiplies it.
                    let nbi = -bi[l];
                    let re = ar[l] * br[l] - ai[l] * nbi;
                    let im = ar[l] * nbi + ai[l] * br[l];
                    let norms = (ar[l] * ar[l] + ai[l] * ai[l]) + (br[l] * br[l] + bi[l] * bi[l]);
                    (p[l], qr[l], qi[l]) = (norms * c[l], re * c[l], im * c[l]);
                }
                for l in 0..self.lanes {
                    let at = l * n3 + (o * PER_OP + m) * 3;
                    self.out[at..at + 3].copy_from_slice(&[p[l], qr[l], qi[l]]);
                }
            }
        }
    }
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::params::Params;
    use crate::quadrature::integrate_batched;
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

    /// A random operation: 1-15 km/h, class B to F or a G_d(n0) between them,
    /// waviness 1.5-3, either direction, the drum at 20-45 Hz in half of them.
    pub(crate) fn random_operation(rng: &mut crate::testing::Lcg) -> Operation {
        Operation {
            speed: rng.uniform(1.0, 15.0) / 3.6,
            gd0: 64e-6 * 256f64.powf(rng.next_f64()),
            waviness: rng.uniform(1.5, 3.0),
            direction: if rng.next_f64() < 0.5 {
                Direction::DrumFirst
            } else {
                Direction::TireFirst
            },
            drum: (rng.next_f64() < 0.5).then(|| DrumPoint {
                freq_hz: rng.uniform(20.0, 45.0),
                amplitude: rng.uniform(0.5e-3, 2e-3),
            }),
            hours: rng.uniform(0.5, 4.0),
        }
    }

    #[test]
    fn the_sweep_s_route_meets_the_reference_day_and_the_reference_route() {
        // The sweep's route (one partition for all operations, batched LDL^T) against
        // the MODEL.md section 13 figures (5e-6, as above), then against the reference
        // route (each operation on its own, faer LU, 1e-9) on random rollers, with and
        // without element laws, under random operations: the closed form (rational
        // laws, waviness 2: half of the operations, and laws of order 1 in a third of
        // the rollers with laws) within 1e-9 relative, the quadrature within 1e-7, ten
        // times inside the 1e-6 section 13 asks for.
        let model = Model::new(Params::REFERENCE).unwrap();
        let modes = crate::modes::modes(&model).unwrap();
        let compaction = Operation {
            speed: 4.0 / 3.6,
            gd0: RoadClass::D.gd0(),
            waviness: 2.0,
            direction: Direction::DrumFirst,
            drum: Some(DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 }),
            hours: 6.0,
        };
        let mut fallbacks = Fallbacks::default();
        let known = Known { terms: &mut Default::default(), drums: &[] };
        let [c] = day_rms(&model, &[compaction], 0.8, &modes, known, &mut fallbacks)[..] else {
            panic!("one operation, one result")
        };
        assert_rel(c.seat_z, 1.07264, 5e-6, "seat a_w,z");
        assert_rel(c.seat_x, 0.576710, 5e-6, "seat a_w,x");
        assert_rel(c.cab_pitch, 0.413737, 5e-6, "cab pitch a_w");
        let mut rng = crate::testing::Lcg::new(1613);
        let mut closed = 0;
        // One store of the weightings' terms across the rollers, as a sweep's thread.
        let mut terms = crate::residues::WeightingTerms::default();
        for k in 0..crate::testing::scaled(24) {
            let mut p = crate::testing::random_params(&mut rng);
            if k % 2 == 1 {
                p = crate::testing::with_random_laws(&mut rng, p);
                if k % 3 == 0 {
                    (p.a_c1, p.a_c2, p.a_d) = (1.0, 1.0, 1.0);
                }
            }
            p.h_s = rng.uniform(0.3, 1.5);
            let model = Model::new(p).unwrap();
            let modes = crate::modes::modes(&model).unwrap();
            let hz: Vec<f64> = modes.iter().map(|m| m.natural_hz).collect();
            let wavy = k % 4 < 2;
            let ops: Vec<Operation> = (0..3)
                .map(|_| random_operation(&mut rng))
                .map(|op| if wavy { op } else { Operation { waviness: 2.0, ..op } })
                .collect();
            let before = fallbacks.quadrature_days;
            let known = Known { terms: &mut terms, drums: &[] };
            let fast = day_rms(&model, &ops, p.h_s, &modes, known, &mut fallbacks);
            let tol =
                if crate::residues::applies(&model, &ops) && fallbacks.quadrature_days == before {
                    closed += 1;
                    1e-9
                } else {
                    1e-7
                };
            for (op, f) in ops.iter().zip(&fast) {
                let r = operation_rms(&model, op, p.h_s, &hz);
                assert_rel(f.seat_z, r.seat_z, tol, "seat a_w,z");
                assert_rel(f.seat_x, r.seat_x, tol, "seat a_w,x");
                assert_rel(f.cab_pitch, r.cab_pitch, tol, "cab pitch a_w");
                for e in 0..3 {
                    assert_rel(f.stroke[e], r.stroke[e], tol, "rms stroke");
                }
            }
        }
        // Viscous rollers and those of order 1 at waviness 2, few refused (1 of 240 at
        // 10x scale when written).
        let n = crate::testing::scaled(24);
        assert!(closed >= n / 4, "{closed} days in closed form");
        assert!(fallbacks.quadrature_days * 10 <= n as u64, "{fallbacks:?}");
    }

    #[test]
    fn the_oscillatory_split_leaves_the_panels_to_the_resonances() {
        // The reference roller's three operations (compaction at 4 km/h, finishing at
        // 5, transport at 11): the sweep's route, the contacts' interference by
        // oscillatory weights, takes fewer than 700 nodes (540 when written); the plain
        // 7-15 rule on the same integrands, to the same tolerance, more than 1200
        // (1530): it has to resolve every turn of e^{-j w tau}, 0.37 Hz apart at 4 km/h.
        let model = Model::new(Params::REFERENCE).unwrap();
        let modes: Vec<f64> =
            crate::modes::modes(&model).unwrap().iter().map(|m| m.natural_hz).collect();
        let op = |v: f64, class: RoadClass, drum| Operation {
            speed: v / 3.6,
            gd0: class.gd0(),
            waviness: 2.0,
            direction: Direction::DrumFirst,
            drum,
            hours: 1.0,
        };
        let ops = [
            op(4.0, RoadClass::D, Some(DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 })),
            op(5.0, RoadClass::C, Some(DrumPoint { freq_hz: 35.0, amplitude: 0.9e-3 })),
            op(11.0, RoadClass::B, None),
        ];
        let mut fallbacks = Fallbacks::default();
        let (_, nodes) = quadrature_day(&model, &ops, 0.8, &modes, &mut fallbacks);
        assert!(nodes < 700, "{nodes} nodes");
        assert_eq!(fallbacks.unconverged_integrals, 0);
        let plain = std::cell::Cell::new(0);
        let n = PER_OP * ops.len();
        let eval = |fs: &[f64], out: &mut [f64]| {
            plain.set(plain.get() + fs.len());
            for (k, &f) in fs.iter().enumerate() {
                for (o, op) in ops.iter().enumerate() {
                    let v = day_psd(&model, op, 0.8, f);
                    out[k * n + o * PER_OP..k * n + (o + 1) * PER_OP].copy_from_slice(&v);
                }
            }
        };
        integrate_batched(n, eval, &breaks(&modes), SWEEP_REL_TOL);
        assert!(plain.get() > 1200, "{} nodes by the plain rule", plain.get());
    }

    #[test]
    fn both_integrators_meet_the_white_noise_sdof_closed_form() {
        // A mass on a spring and dashpot under white-noise base acceleration: the
        // absolute acceleration's transmissibility |T|^2 = (wn^4 + 4 zeta^2 wn^2 w^2) /
        // ((wn^2 - w^2)^2 + 4 zeta^2 wn^2 w^2) integrates over w from 0 to infinity to
        // pi wn (1 + 4 zeta^2) / (4 zeta). Integrated to B = 1e4 wn, less the tail
        // 4 zeta^2 wn^2 / B + O(wn^4 / B^3) (1e-12 of the total). Both integrators,
        // the break point at wn, to 1e-9 relative (the tolerance asked, 1e-10).
        for (wn, zeta) in [(2.0 * PI * 3.0, 0.05), (2.0 * PI * 1.2, 0.3), (2.0 * PI * 9.0, 0.01)] {
            let t2 = |w: f64| {
                let c = 4.0 * zeta * zeta * wn * wn * w * w;
                (wn.powi(4) + c) / ((wn * wn - w * w).powi(2) + c)
            };
            let b = 1e4 * wn;
            let exact = PI * wn * (1.0 + 4.0 * zeta * zeta) / (4.0 * zeta)
                - 4.0 * zeta * zeta * wn * wn / b;
            let [v] = integrate(|w| [t2(w)], &[0.0, wn, b], 1e-10);
            assert_rel(v, exact, 1e-9, "reference integrator");
            let eval = |ws: &[f64], out: &mut [f64]| {
                for (o, &w) in out.iter_mut().zip(ws) {
                    *o = t2(w);
                }
            };
            let v = integrate_batched(1, eval, &[0.0, wn, b], 1e-10);
            assert_rel(v[0], exact, 1e-9, "sweep's integrator");
        }
    }

    #[test]
    fn a_flat_weighting_gives_the_road_s_own_rms() {
        // Unweighted, the road's acceleration PSD w^4 G_q(f) at waviness 2 is
        // (2 pi)^4 G_d(n0) n0^2 v f^2, so its mean square over [a, b] is
        // (2 pi)^4 G_d(n0) n0^2 v (b^3 - a^3) / 3; at waviness 4, white:
        // (2 pi)^4 G_d(n0) n0^4 v^3 (b - a). Both integrators, 1e-12.
        let (a, b) = BAND_HZ;
        for (waviness, white) in [(2.0, false), (4.0, true)] {
            let op = Operation {
                speed: 1.5,
                gd0: RoadClass::D.gd0(),
                waviness,
                direction: Direction::DrumFirst,
                drum: None,
                hours: 1.0,
            };
            let s = |f: f64| omega(f).powi(4) * op.road_psd(f);
            let c = (2.0 * PI).powi(4) * op.gd0 * N0 * N0 * op.speed;
            let exact = if white {
                c * (N0 * op.speed).powi(2) * (b - a)
            } else {
                c * (b.powi(3) - a.powi(3)) / 3.0
            };
            let [v] = integrate(|f| [s(f)], &[a, b], 1e-12);
            assert_rel(v, exact, 1e-12, "reference integrator");
            let eval = |fs: &[f64], out: &mut [f64]| {
                for (o, &f) in out.iter_mut().zip(fs) {
                    *o = s(f);
                }
            };
            assert_rel(integrate_batched(1, eval, &[a, b], 1e-12)[0], exact, 1e-12, "batched");
        }
    }

    #[test]
    fn the_batched_inputs_match_faer() {
        // H of the drum and the tire input from one LDL^T in lanes, against faer's LU
        // per frequency, on random rollers with and without laws: 1e-11 of max |H|.
        let mut rng = crate::testing::Lcg::new(29);
        for k in 0..40 {
            let mut p = crate::testing::random_params(&mut rng);
            if k % 2 == 1 {
                p = crate::testing::with_random_laws(&mut rng, p);
            }
            let model = Model::new(p).unwrap();
            let w: [f64; LANES] = std::array::from_fn(|_| omega(0.5 * 160f64.powf(rng.next_f64())));
            for isa in crate::isa::Isa::ALL.into_iter().filter(|i| i.available()) {
                let b = crate::batch::inputs_batch_on(isa, &model, &w).unwrap();
                for l in 0..LANES {
                    let [hd, ht] = transfers(&model, [Input::Drum, Input::Road], w[l]);
                    for (k, h) in [hd, ht].iter().enumerate() {
                        let scale = h.iter().map(|x| x.norm()).fold(0.0, f64::max);
                        for i in 0..5 {
                            let got = C64::new(b.h[k].0[i][l], b.h[k].1[i][l]);
                            assert_close((got - h[i]).norm(), 0.0, 1e-11 * scale, "H");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn quadrature_meets_closed_forms() {
        // A Lorentzian 1 / (1 + ((f - f0) / g)^2) over [a, b]: g (atan((b - f0) / g) -
        // atan((a - f0) / g)), a peak 1e-3 of the band wide; and the stroke of a mass
        // on a spring and dashpot under white-noise base acceleration (its deflection
        // over the base per unit base acceleration is 1 / (wn^2 - w^2 + 2 j zeta wn w),
        // travel's tests tie the seat's stroke to it): the mean square, the integral
        // over w of 1 / ((wn^2 - w^2)^2 + (2 zeta wn w)^2) from 0 to infinity, is
        // pi / (4 zeta wn^3); integrated to 1e4 wn (the tail beyond, ~1 / (3 (1e4
        // wn)^3), is 1e-12 of it). Both integrators, to 1e-9 relative.
        let (f0, g, a, b) = (7.3, 0.05, 0.5, 80.0);
        let [v] = integrate(|f| [1.0 / (1.0 + ((f - f0) / g).powi(2))], &[a, b], 1e-11);
        let exact = g * (((b - f0) / g).atan() - ((a - f0) / g).atan());
        assert_rel(v, exact, 1e-9, "Lorentzian");
        let (wn, zeta) = (2.0 * PI * 3.0, 0.05);
        let sdof = |w: f64| [1.0 / ((wn * wn - w * w).powi(2) + (2.0 * zeta * wn * w).powi(2))];
        let [v] = integrate(sdof, &[0.0, wn, 1e4 * wn], 1e-11);
        assert_rel(v, PI / (4.0 * zeta * wn.powi(3)), 1e-9, "SDOF white noise");
        let eval = |ws: &[f64], out: &mut [f64]| {
            for (o, &w) in out.iter_mut().zip(ws) {
                *o = sdof(w)[0];
            }
        };
        let v = integrate_batched(1, eval, &[0.0, wn, 1e4 * wn], 1e-11)[0];
        assert_rel(v, PI / (4.0 * zeta * wn.powi(3)), 1e-9, "SDOF white noise, batched");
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
