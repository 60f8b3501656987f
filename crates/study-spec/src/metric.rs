//! The metrics a study ranks and bounds by and its result columns are named after:
//! [`Metric`], one list of names and units for every crate above solver-core,
//! which computes the numbers ([`solver_core::Metrics`]) and names none of them.

use solver_core::exposure::OperationRms;
use solver_core::travel::Isolator;
use solver_core::{Dof, Metrics};

/// A scalar metric of a configuration that results report and studies rank by.
///
/// Names are `{output}_{what}` (`seat_peak_acc`, `cab_pitch_combined_peak`) and the
/// ISO 2631-1 `seat_aw`, `cab_pitch_aw`; those that depend on the drum point are
/// tagged with its frequency in result columns (`seat_combined_peak_28hz`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Frequency of the road resonant peak, Hz.
    PeakHz(Dof),
    /// Road resonant peak acceleration.
    PeakAcc(Dof),
    /// Maximum road acceleration over the band.
    BandMaxAcc(Dof),
    /// Acceleration due to the drum at its operating point.
    DrumAcc(Dof),
    /// Road peak plus drum response.
    CombinedPeak(Dof),
    /// RMS of road peak and drum response.
    CombinedRms(Dof),
    /// ISO 2631-1 Wk-weighted seat acceleration.
    SeatAw,
    /// ISO 2631-1 We-weighted cab pitch acceleration.
    CabPitchAw,
    /// Operation `o`'s Wk-weighted rms seat acceleration (docs/model.md section 13).
    OpSeatZAw(usize),
    /// Operation `o`'s Wd-weighted rms fore-aft seat acceleration `h_s phi_c''`.
    OpSeatXAw(usize),
    /// Operation `o`'s We-weighted rms cab pitch acceleration.
    OpCabPitchAw(usize),
    /// Operation `o`'s comfort total `a_v`.
    OpAv(usize),
    /// Daily exposure `A_z(8)`.
    A8Z,
    /// Daily exposure `A_x(8)`.
    A8X,
    /// Daily exposure `A(8) = max(A_x(8), A_z(8))`.
    A8,
    /// Estimated vibration dose value, vertical.
    VdvZ,
    /// Estimated vibration dose value, fore-aft.
    VdvX,
    /// Static sag of an isolator under gravity (docs/model.md section 14), m.
    Sag(Isolator),
    /// The road's stroke of an isolator, its maximum over the band, m.
    StrokePeak(Isolator),
    /// The drum's stroke of an isolator at the drum point, m.
    StrokeDrum(Isolator),
    /// Operation `o`'s rms stroke of an isolator, m.
    OpStrokeRms(Isolator, usize),
    /// The `[robust]` column with this index in the study's `Robust::columns`: a
    /// statistic over a configuration's cases, computed from several evaluations
    /// (named by `Study::metric_label`, its unit `Study::metric_unit`).
    Robust(u16),
}

/// What a metric's result columns are tagged with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tag {
    /// Nothing: one column (`seat_peak_acc`, `a8`).
    None,
    /// The drum point: one column per drum point (`seat_combined_peak_28hz`).
    Drum,
    /// The operation the metric carries (`op_compaction_seat_z_aw`).
    Operation,
}

impl Metric {
    /// The metrics of operation `o`.
    pub fn of_operation(o: usize) -> [Metric; 7] {
        let stroke = |e| Metric::OpStrokeRms(e, o);
        [
            Metric::OpSeatZAw(o),
            Metric::OpSeatXAw(o),
            Metric::OpCabPitchAw(o),
            Metric::OpAv(o),
            stroke(Isolator::Seat),
            stroke(Isolator::Mount1),
            stroke(Isolator::Mount2),
        ]
    }

    /// The metrics of the day, over all operations.
    pub const EXPOSURE: [Metric; 5] =
        [Metric::A8Z, Metric::A8X, Metric::A8, Metric::VdvZ, Metric::VdvX];

    /// Every metric that does not depend on the operations: per output (in
    /// [`Dof::ALL`] order) the six road/drum metrics, then the two weighted ones.
    pub fn all() -> Vec<Metric> {
        let per_output: [fn(Dof) -> Metric; 6] = [
            Metric::PeakHz,
            Metric::PeakAcc,
            Metric::BandMaxAcc,
            Metric::DrumAcc,
            Metric::CombinedPeak,
            Metric::CombinedRms,
        ];
        let mut all: Vec<Metric> =
            Dof::ALL.iter().flat_map(|&d| per_output.iter().map(move |m| m(d))).collect();
        all.extend([Metric::SeatAw, Metric::CabPitchAw]);
        for travel in [Metric::Sag, Metric::StrokePeak, Metric::StrokeDrum] {
            all.extend(Isolator::ALL.map(travel));
        }
        all
    }

    /// The metric's name, without a drum tag; an operation's metrics are named
    /// without their operation (`seat_z_aw`), their columns with it
    /// (`op_compaction_seat_z_aw`).
    pub fn name(self) -> String {
        let (dof, what) = match self {
            Metric::PeakHz(d) => (d, "peak_hz"),
            Metric::PeakAcc(d) => (d, "peak_acc"),
            Metric::BandMaxAcc(d) => (d, "band_max_acc"),
            Metric::DrumAcc(d) => (d, "drum_acc"),
            Metric::CombinedPeak(d) => (d, "combined_peak"),
            Metric::CombinedRms(d) => (d, "combined_rms"),
            Metric::SeatAw => return "seat_aw".to_owned(),
            Metric::CabPitchAw => return "cab_pitch_aw".to_owned(),
            Metric::OpSeatZAw(_) => return "seat_z_aw".to_owned(),
            Metric::OpSeatXAw(_) => return "seat_x_aw".to_owned(),
            Metric::OpCabPitchAw(_) => return "cab_pitch_aw".to_owned(),
            Metric::OpAv(_) => return "av".to_owned(),
            Metric::A8Z => return "a8_z".to_owned(),
            Metric::A8X => return "a8_x".to_owned(),
            Metric::A8 => return "a8".to_owned(),
            Metric::VdvZ => return "vdv_z".to_owned(),
            Metric::VdvX => return "vdv_x".to_owned(),
            Metric::Sag(e) => return format!("sag_{}", e.name()),
            Metric::StrokePeak(e) => return format!("stroke_{}_peak", e.name()),
            Metric::StrokeDrum(e) => return format!("stroke_{}_drum", e.name()),
            Metric::OpStrokeRms(e, _) => return format!("stroke_{}_rms", e.name()),
            Metric::Robust(k) => return format!("robust_column_{k}"),
        };
        format!("{}_{what}", dof.name())
    }

    /// The metric named `name` (as [`Metric::name`] writes it), of those that do not
    /// belong to one operation ([`Metric::all`] and [`Metric::EXPOSURE`]).
    pub fn from_name(name: &str) -> Option<Metric> {
        Metric::all().into_iter().chain(Metric::EXPOSURE).find(|m| m.name() == name)
    }

    /// The metric of operation `o` named `name` (`seat_z_aw`, `av`, ...).
    pub fn of_operation_named(name: &str, o: usize) -> Option<Metric> {
        Metric::of_operation(o).into_iter().find(|m| m.name() == name)
    }

    /// Whether it is a daily exposure (`A_z(8)`, `A_x(8)`, `A(8)`), set against the
    /// Directive's action and limit values.
    pub fn is_exposure(self) -> bool {
        matches!(self, Metric::A8Z | Metric::A8X | Metric::A8)
    }

    /// What the metric's columns are tagged with.
    pub fn tag(self) -> Tag {
        match self {
            Metric::PeakHz(_) | Metric::PeakAcc(_) | Metric::BandMaxAcc(_) => Tag::None,
            Metric::DrumAcc(_)
            | Metric::CombinedPeak(_)
            | Metric::CombinedRms(_)
            | Metric::SeatAw
            | Metric::CabPitchAw => Tag::Drum,
            Metric::OpSeatZAw(_)
            | Metric::OpSeatXAw(_)
            | Metric::OpCabPitchAw(_)
            | Metric::OpAv(_)
            | Metric::OpStrokeRms(..) => Tag::Operation,
            Metric::A8Z | Metric::A8X | Metric::A8 | Metric::VdvZ | Metric::VdvX => Tag::None,
            Metric::Sag(_) | Metric::StrokePeak(_) => Tag::None,
            Metric::StrokeDrum(_) => Tag::Drum,
            Metric::Robust(_) => Tag::None,
        }
    }

    /// Whether the metric depends on the drum operating point.
    pub fn per_drum(self) -> bool {
        self.tag() == Tag::Drum
    }

    /// The operation a metric belongs to, if it does.
    pub fn operation(self) -> Option<usize> {
        match self {
            Metric::OpSeatZAw(o)
            | Metric::OpSeatXAw(o)
            | Metric::OpCabPitchAw(o)
            | Metric::OpAv(o)
            | Metric::OpStrokeRms(_, o) => Some(o),
            _ => None,
        }
    }

    /// Whether the metric needs the study's operations.
    pub fn needs_operations(self) -> bool {
        self.operation().is_some() || Metric::EXPOSURE.contains(&self)
    }

    /// The metric's unit.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::PeakHz(_) => "Hz",
            Metric::PeakAcc(d)
            | Metric::BandMaxAcc(d)
            | Metric::DrumAcc(d)
            | Metric::CombinedPeak(d)
            | Metric::CombinedRms(d) => d.acc_unit(),
            Metric::SeatAw | Metric::OpSeatZAw(_) | Metric::OpSeatXAw(_) | Metric::OpAv(_) => {
                Dof::Seat.acc_unit()
            }
            Metric::A8Z | Metric::A8X | Metric::A8 => Dof::Seat.acc_unit(),
            Metric::CabPitchAw | Metric::OpCabPitchAw(_) => Dof::CabPitch.acc_unit(),
            Metric::VdvZ | Metric::VdvX => "m/s^1.75",
            Metric::Sag(_)
            | Metric::StrokePeak(_)
            | Metric::StrokeDrum(_)
            | Metric::OpStrokeRms(..) => "m",
            // Its metric's, which the study knows (`Study::metric_unit`).
            Metric::Robust(_) => "",
        }
    }
}

impl Metric {
    /// Its value in `metrics` with the drum at operating point `drum` (an index into
    /// the excitation's drum points; ignored by metrics that do not depend on it).
    /// `None` where the metric is absent (no road peak).
    pub fn of(self, metrics: &Metrics, drum: usize) -> Option<f64> {
        let m = metrics;
        let o = |d: Dof| m.output(d);
        match self {
            Metric::PeakHz(d) => o(d).road.peak.map(|p| p.freq_hz),
            Metric::PeakAcc(d) => o(d).road.peak.map(|p| p.value),
            Metric::BandMaxAcc(d) => Some(o(d).road.band_max.value),
            Metric::DrumAcc(d) => o(d).drum.get(drum).map(|r| r.acc),
            Metric::CombinedPeak(d) => o(d).drum.get(drum).and_then(|r| r.combined_peak),
            Metric::CombinedRms(d) => o(d).drum.get(drum).and_then(|r| r.combined_rms),
            Metric::SeatAw => m.seat_comfort.aw.get(drum).copied(),
            Metric::CabPitchAw => m.cab_pitch_comfort.aw.get(drum).copied(),
            Metric::OpSeatZAw(o) => m.operations.get(o).map(|r| r.seat_z),
            Metric::OpSeatXAw(o) => m.operations.get(o).map(|r| r.seat_x),
            Metric::OpCabPitchAw(o) => m.operations.get(o).map(|r| r.cab_pitch),
            Metric::OpAv(o) => m.operations.get(o).map(OperationRms::av),
            Metric::A8Z => m.exposure.map(|e| e.a8_z),
            Metric::A8X => m.exposure.map(|e| e.a8_x),
            Metric::A8 => m.exposure.map(|e| e.a8()),
            Metric::VdvZ => m.exposure.map(|e| e.vdv_z),
            Metric::VdvX => m.exposure.map(|e| e.vdv_x),
            Metric::Sag(e) => Some(m.travel.sag[e.index()]),
            Metric::StrokePeak(e) => Some(m.travel.stroke_peak[e.index()].value),
            Metric::StrokeDrum(e) => m.travel.stroke_drum.get(drum).map(|s| s[e.index()]),
            Metric::OpStrokeRms(e, o) => m.operations.get(o).map(|r| r.stroke[e.index()]),
            // Not one evaluation's: the runner computes it from the cases.
            Metric::Robust(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use solver_core::{DrumPoint, Excitation, Model, Params, SearchOptions, evaluate};

    #[test]
    fn metric_names_round_trip() {
        let all = Metric::all();
        // 5 outputs x 6, the two weighted, 3 isolators x (sag, road and drum stroke).
        assert_eq!(all.len(), 41);
        for m in all.iter().chain(&Metric::EXPOSURE) {
            assert_eq!(Metric::from_name(&m.name()), Some(*m));
        }
        for m in Metric::of_operation(2) {
            assert_eq!(Metric::of_operation_named(&m.name(), 2), Some(m));
            assert_eq!(m.operation(), Some(2));
        }
        assert_eq!(Metric::from_name("seat_combined_peak"), Some(Metric::CombinedPeak(Dof::Seat)));
        assert_eq!(Metric::from_name("seat_combined_peak_28hz"), None);
        // Metrics::value copies a stored field unchanged: bit equality is the property
        // (no tolerance), compared through f64::to_bits.
        let exc = Excitation {
            drums: vec![DrumPoint { freq_hz: 28.0, amplitude: 1.9e-3 }],
            ..Excitation::reference()
        };
        let model = Model::new(Params::REFERENCE).unwrap();
        let m = evaluate(&model, &exc, SearchOptions::default()).unwrap();
        let seat = m.output(Dof::Seat);
        let bits = |x: Option<f64>| x.map(f64::to_bits);
        assert_eq!(
            bits(Metric::CombinedPeak(Dof::Seat).of(&m, 0)),
            bits(seat.drum[0].combined_peak)
        );
        assert_eq!(bits(Metric::SeatAw.of(&m, 0)), bits(Some(m.seat_comfort.aw[0])));
        assert!(Metric::DrumAcc(Dof::Seat).of(&m, 1).is_none(), "one drum point only");
    }
}
