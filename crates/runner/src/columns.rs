//! The metric columns of the configurations dataset, derived from the study once.

use solver_core::Metric;
use study_spec::Study;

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
}

/// The column name of `metric` at drum point `drum` of `study`.
pub fn column_name(study: &Study, metric: Metric, drum: usize) -> String {
    if metric.per_drum() {
        format!("{}_{}", metric.name(), study.drum_tags[drum])
    } else {
        metric.name()
    }
}

/// The rank column of drum point `drum` (`rank_28hz`).
pub fn rank_column(study: &Study, drum: usize) -> String {
    format!("rank_{}", study.drum_tags[drum])
}

/// All metric columns in schema order: per output the road metrics, then per drum
/// point its drum, combined peak and combined RMS; then `seat_aw_*`, `cab_pitch_aw_*`.
pub fn metric_columns(study: &Study) -> Vec<MetricColumn> {
    let ndrum = study.drum_tags.len();
    let all = Metric::all();
    let mut cols = Vec::new();
    let mut push = |metric: Metric, drum: usize| {
        cols.push(MetricColumn { name: column_name(study, metric, drum), metric, drum });
    };
    // Metric::all() lists, per output, three road metrics then three drum metrics.
    for per_output in all.chunks(6).filter(|c| c.len() == 6) {
        for &m in &per_output[..3] {
            push(m, 0);
        }
        for d in 0..ndrum {
            for &m in &per_output[3..] {
                push(m, d);
            }
        }
    }
    for m in [Metric::SeatAw, Metric::CabPitchAw] {
        for d in 0..ndrum {
            push(m, d);
        }
    }
    cols
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_cover_every_metric_at_every_drum_point_once() {
        let text = include_str!("../../../studies/paper-alpha.toml");
        let study = Study::from_toml(text, "paper-alpha.toml").unwrap();
        let cols = metric_columns(&study);
        // 5 outputs x (3 + 2 drums x 3) + 2 weighted x 2 drums.
        assert_eq!(cols.len(), 5 * 9 + 4);
        let mut names: Vec<_> = cols.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            &names[..6],
            [
                "seat_peak_hz",
                "seat_peak_acc",
                "seat_band_max_acc",
                "seat_drum_acc_28hz",
                "seat_combined_peak_28hz",
                "seat_combined_rms_28hz"
            ]
        );
        assert!(
            names.contains(&"cab_pitch_aw_35hz") && names.contains(&"body_pitch_combined_rms_35hz")
        );
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), cols.len());
    }
}
