//! The names of a study's result columns: one definition, which the results store
//! writes by, the constraints are checked against and the rankings read.

use crate::Metric;
use solver_core::travel::Isolator;

use crate::Study;

/// Number of modes reported per configuration (`mode1_*` .. `mode5_*`).
pub const MODE_COLUMNS: usize = 5;

/// One Float64 metric column: which metric, at which drum point.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricColumn {
    /// Column name, e.g. `seat_peak_hz` or `seat_combined_peak_28hz`.
    pub name: String,
    /// The metric.
    pub metric: Metric,
    /// The drum point's index (0 for metrics that do not depend on it).
    pub drum: usize,
    /// Its unit ([`Study::metric_unit`]).
    pub unit: &'static str,
}

/// The column name of `metric` at drum point `drum` of `study`: its
/// [`Study::metric_label`], tagged with the drum point where it depends on it.
pub fn column_name(study: &Study, metric: Metric, drum: usize) -> String {
    let label = study.metric_label(metric);
    if metric.per_drum() { format!("{label}_{}", study.drum_tags[drum]) } else { label }
}

/// All metric columns in schema order: per output the three road metrics, then per
/// drum point its drum, combined peak and combined RMS; `seat_aw_*`,
/// `cab_pitch_aw_*`; the isolators' `sag_{e}`, `stroke_{e}_peak` and
/// `stroke_{e}_drum_*`; then, with operations, per operation its seven
/// (`op_{o}_seat_z_aw`, `_seat_x_aw`, `_cab_pitch_aw`, `_av`, `_stroke_{e}_rms`)
/// and the day's `a8_z`, `a8_x`, `a8`, `vdv_z`, `vdv_x`; then `[robust]`'s columns
/// ([`crate::Robust::columns`]).
pub fn metric_columns(study: &Study) -> Vec<MetricColumn> {
    let drums = 0..study.drum_tags.len();
    let mut cols = Vec::new();
    let mut push = |metric: Metric, drum: usize| {
        let unit = study.metric_unit(metric);
        cols.push(MetricColumn { name: column_name(study, metric, drum), metric, drum, unit });
    };
    let road: [fn(solver_core::Dof) -> Metric; 3] =
        [Metric::PeakHz, Metric::PeakAcc, Metric::BandMaxAcc];
    let drum: [fn(solver_core::Dof) -> Metric; 3] =
        [Metric::DrumAcc, Metric::CombinedPeak, Metric::CombinedRms];
    for dof in solver_core::Dof::ALL {
        for m in road {
            push(m(dof), 0);
        }
        for d in drums.clone() {
            for m in drum {
                push(m(dof), d);
            }
        }
    }
    for m in [Metric::SeatAw, Metric::CabPitchAw] {
        for d in drums.clone() {
            push(m, d);
        }
    }
    for e in Isolator::ALL {
        push(Metric::Sag(e), 0);
        push(Metric::StrokePeak(e), 0);
        for d in drums.clone() {
            push(Metric::StrokeDrum(e), d);
        }
    }
    let nops = study.operation_names.len();
    for m in (0..nops).flat_map(Metric::of_operation) {
        push(m, 0);
    }
    if nops > 0 {
        for m in Metric::EXPOSURE {
            push(m, 0);
        }
    }
    if let Some(r) = &study.robust {
        for k in 0..r.columns.len() {
            push(Metric::Robust(k as u16), 0);
        }
    }
    cols
}

/// One ranking of the configurations by `[rank] by`.
#[derive(Clone, Debug, PartialEq)]
pub struct RankColumn {
    /// The rank column (`rank_28hz`, `rank_a8`).
    pub name: String,
    /// The metric column it ranks by (`seat_combined_peak_28hz`, `a8`).
    pub metric_column: String,
    /// The drum point, for a metric that depends on it.
    pub drum: Option<usize>,
}

/// The rankings of `study`: one per drum point (`rank_{tag}`) when `[rank] by`
/// depends on the drum point, else one (`rank_{metric}`: `rank_a8`).
pub fn rankings(study: &Study) -> Vec<RankColumn> {
    let by = study.rank.by;
    if by.per_drum() {
        (0..study.drum_tags.len())
            .map(|d| RankColumn {
                name: format!("rank_{}", study.drum_tags[d]),
                metric_column: column_name(study, by, d),
                drum: Some(d),
            })
            .collect()
    } else {
        let metric_column = column_name(study, by, 0);
        vec![RankColumn { name: format!("rank_{metric_column}"), metric_column, drum: None }]
    }
}

/// The mode columns of one mode, 1-based: `mode{k}_hz`, `mode{k}_zeta` (Float64) and
/// `mode{k}_dof` (text).
pub fn mode_columns(k: usize) -> [String; 3] {
    [format!("mode{k}_hz"), format!("mode{k}_zeta"), format!("mode{k}_dof")]
}

/// Every numeric column of the configurations table a bound may name: the axes, the
/// parameters, the modes' frequencies and damping ratios, the metric columns.
pub fn numeric_columns(study: &Study) -> Vec<String> {
    let mut out: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    out.extend(solver_core::Param::ALL.iter().map(|p| p.name().to_owned()));
    for k in 1..=MODE_COLUMNS {
        let [hz, zeta, _] = mode_columns(k);
        out.extend([hz, zeta]);
    }
    out.extend(metric_columns(study).into_iter().map(|c| c.name));
    out
}
