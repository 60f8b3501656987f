//! The figures of `plots/`: each [`Figure`] once, with its file names, its caption
//! and the report's section that shows it. The plots draw them, the report inlines
//! them; a file of `plots/` that is no figure's is neither's.

/// A figure of `plots/` (each as `{stem}.svg` and `{stem}.png`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Figure {
    /// A(8) of the baseline and the best against the Directive's values.
    DailyExposure,
    /// The seat's weighted spectrum per operation of the day.
    DaySpectra,
    /// The sensitivity indices or elasticities.
    Sensitivity,
    /// The configurations over two objectives, the front highlighted (one per drum
    /// point when an objective depends on it: `pareto-{tag}`).
    Pareto,
    /// A ranking metric over two axes (one per ranking: `heatmap-{column}`).
    HeatMap,
    /// The seat's acceleration responses.
    SeatResponse,
    /// The cab pitch's acceleration responses.
    CabPitchResponse,
    /// The drum's transmissibility to the seat and the cab pitch.
    DrumTransmissibility,
    /// The cab mounts' dynamic stiffness and loss factor.
    MountStiffness,
    /// `[optimize.front]`: the optimum against the bound's value.
    TradeOff,
    /// `[robust]`: a metric's spread over the cases of the baseline and the best (one
    /// per metric summarised: `robust-spread-{column}`).
    RobustSpread,
    /// A measurement against the baseline and the fitted model (one per record,
    /// spectrum or transmissibility: `measured-{name}`).
    Measured,
}

/// Where the report shows a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// "Daily exposure".
    Exposure,
    /// "Sensitivity".
    Sensitivity,
    /// "Pareto front".
    Pareto,
    /// "What it takes".
    Optimize,
    /// "Robustness".
    Robust,
    /// "Model against measurement".
    Measured,
    /// "Responses".
    Responses,
}

impl Figure {
    /// Every figure, in the order the report shows them.
    pub const ALL: [Figure; 12] = [
        Figure::Measured,
        Figure::TradeOff,
        Figure::RobustSpread,
        Figure::DailyExposure,
        Figure::DaySpectra,
        Figure::Sensitivity,
        Figure::Pareto,
        Figure::HeatMap,
        Figure::SeatResponse,
        Figure::CabPitchResponse,
        Figure::DrumTransmissibility,
        Figure::MountStiffness,
    ];

    /// Its name: the file stem, or the stem's prefix of a figure drawn per drum point
    /// or per ranking.
    pub fn name(self) -> &'static str {
        match self {
            Figure::DailyExposure => "daily-exposure",
            Figure::DaySpectra => "day-spectra",
            Figure::Sensitivity => "sensitivity",
            Figure::Pareto => "pareto",
            Figure::HeatMap => "heatmap",
            Figure::SeatResponse => "seat-response",
            Figure::CabPitchResponse => "cab-pitch-response",
            Figure::DrumTransmissibility => "drum-transmissibility",
            Figure::MountStiffness => "mount-stiffness",
            Figure::TradeOff => "trade-off",
            Figure::RobustSpread => "robust-spread",
            Figure::Measured => "measured",
        }
    }

    /// The file stem of one drawing of it: its name, then `-{variant}` (a drum tag,
    /// a ranking's column) where there is one.
    pub fn stem(self, variant: Option<&str>) -> String {
        match variant {
            Some(v) => format!("{}-{v}", self.name()),
            None => self.name().to_owned(),
        }
    }

    /// The files of the drawing of stem `stem`.
    pub fn files(stem: &str) -> [String; 2] {
        [format!("{stem}.svg"), format!("{stem}.png")]
    }

    /// The figure a file stem is a drawing of, and its variant; `None` for a file
    /// that is no figure's.
    pub fn of_stem(stem: &str) -> Option<(Figure, Option<&str>)> {
        Figure::ALL.into_iter().find_map(|f| {
            if stem == f.name() {
                return Some((f, None));
            }
            let variant = stem.strip_prefix(f.name())?.strip_prefix('-')?;
            let varies = matches!(
                f,
                Figure::Pareto | Figure::HeatMap | Figure::RobustSpread | Figure::Measured
            );
            (varies && !variant.is_empty()).then_some((f, Some(variant)))
        })
    }

    /// The report's section that shows it.
    pub fn section(self) -> Section {
        match self {
            Figure::DailyExposure | Figure::DaySpectra => Section::Exposure,
            Figure::Sensitivity => Section::Sensitivity,
            Figure::Pareto => Section::Pareto,
            Figure::TradeOff => Section::Optimize,
            Figure::RobustSpread => Section::Robust,
            Figure::Measured => Section::Measured,
            Figure::HeatMap
            | Figure::SeatResponse
            | Figure::CabPitchResponse
            | Figure::DrumTransmissibility
            | Figure::MountStiffness => Section::Responses,
        }
    }

    /// Its caption; `one_at_a_time`: the study's sensitivity analysis is one at a
    /// time (elasticities, not Sobol indices).
    pub fn caption(self, one_at_a_time: bool) -> &'static str {
        match self {
            Figure::DailyExposure => {
                "Daily exposure A(8) of the baseline and the best configurations against the action value (dashed) and the limit value (solid) of Directive 2002/44/EC."
            }
            Figure::DaySpectra => {
                "The seat's frequency-weighted acceleration spectrum under each operation of the day: vertical (Wk, solid) and fore-aft (Wd, dashed); the drum's line is marked."
            }
            Figure::Sensitivity if one_at_a_time => {
                "Elasticities d ln(metric) / d ln(parameter) at the baseline, largest in size first: a bar to the right, the metric grows with the parameter."
            }
            Figure::Sensitivity => {
                "Sensitivity, largest first: first-order (S1) and total (ST) Sobol indices with their bootstrap intervals."
            }
            Figure::Pareto => {
                "Every configuration over the first two objectives of [rank] pareto: the front (red: no other configuration is as good in both and better in one), the feasible (blue), those outside the bounds (grey), and the baseline (cross)."
            }
            Figure::HeatMap => {
                "The ranking metric over the two axes that matter most, the other axes at the best configuration's values; cells outside the bounds are struck through."
            }
            Figure::SeatResponse => {
                "Seat acceleration under the road alone (left: the road's amplitude over its band) and with each drum point's response added (the combined peak), for the baseline and the best configurations (every configuration of a small study)."
            }
            Figure::CabPitchResponse => "Cab pitch acceleration, as for the seat.",
            Figure::DrumTransmissibility => {
                "Transmissibility from the drum to the seat and the cab, 0.1 to 60 Hz, with the drum's operating points marked."
            }
            Figure::MountStiffness => {
                "The cab mounts' dynamic stiffness |κ| and loss factor from 0.1 to 60 Hz (docs/model.md section 11)."
            }
            Figure::TradeOff => {
                "The optimum (line) as the front's bound takes each value, against the best configuration of the grid under the same bound (crosses); an exposure's action value (dashed) and limit value (solid)."
            }
            Figure::Measured => {
                "A measurement against the model: the measured points (grey; paler, those the fit leaves out: outside the band, by a running drum's line), the baseline's prediction (blue) and the fitted roller's (red). A record's spectrum is its Welch estimate against the expectation of Welch's estimate for the model (docs/model.md section 15.1)."
            }
            Figure::RobustSpread => {
                "A metric over each configuration's cases, for the baseline and the best: the band between the lowest and highest quantile with a tick at each, the worst case (cross), the configuration itself (dot) and each scenario without tolerances (triangles); an exposure's action value (dashed) and limit value (solid)."
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stem_is_read_back_as_its_figure_and_nothing_else_is() {
        for f in Figure::ALL {
            assert_eq!(Figure::of_stem(&f.stem(None)), Some((f, None)));
        }
        assert_eq!(Figure::of_stem("heatmap-a8"), Some((Figure::HeatMap, Some("a8"))));
        assert_eq!(Figure::of_stem("pareto-28hz"), Some((Figure::Pareto, Some("28hz"))));
        for other in ["mine", "seat-response-old", "heatmap-", "pareto2", "daily-exposure-x"] {
            assert_eq!(Figure::of_stem(other), None, "{other}");
        }
    }
}
