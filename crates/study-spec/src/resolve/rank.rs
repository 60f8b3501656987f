//! `[rank]` and `[output]`: how configurations are ranked (by a metric, in an
//! order, and on a Pareto front) and how many of the best the summary lists and
//! draws.

use super::metrics::study_metric;
use super::values::{count, invalid};
use crate::raw::{RawOutput, RawRank};
use crate::{ErrorKind, Order, Study};

/// The most configurations listed per drum point (`rank.top`) or given curves
/// (`output.curves_top`): each is kept in memory and written to the summary.
const MAX_LISTED: i64 = 100_000;

/// `[rank]` as written: the metric's name (resolved by [`ranking`], once the study's
/// `[robust]` columns are known), the order, and how many are listed per drum point.
pub(super) fn written(raw: &RawRank) -> Result<(&str, Order, usize), ErrorKind> {
    let by_name = raw.by.as_deref().unwrap_or("seat_combined_peak");
    let order = match raw.order.as_deref() {
        None | Some("asc") => Order::Asc,
        Some("desc") => Order::Desc,
        Some(other) => return Err(invalid("rank.order", other, "must be \"asc\" or \"desc\"")),
    };
    let top = count("rank.top", raw.top.unwrap_or(10), 1, MAX_LISTED)? as usize;
    Ok((by_name, order, top))
}

/// `[output]`: how many of the best configurations get curves; a folder given is
/// not empty.
pub(super) fn output(raw: &RawOutput) -> Result<usize, ErrorKind> {
    let curves_top =
        count("output.curves_top", raw.curves_top.unwrap_or(10), 0, MAX_LISTED)? as usize;
    if let Some(dir) = &raw.dir
        && dir.trim().is_empty()
    {
        return Err(invalid("output.dir", dir, "must not be empty"));
    }
    Ok(curves_top)
}

/// The ranking metric `by_name` and `[rank]`'s Pareto metrics among the columns of
/// `study` (its `[robust]` columns too), into `study.rank`.
pub(super) fn ranking(raw: &RawRank, by_name: &str, study: &mut Study) -> Result<(), ErrorKind> {
    study.rank.by = study_metric("rank.by", by_name, study)?;
    if let Some(names) = &raw.pareto {
        if names.len() < 2 {
            return Err(invalid("rank.pareto", names, "name two or more metrics"));
        }
        for (i, n) in names.iter().enumerate() {
            let key = format!("rank.pareto[{i}]");
            let m = study_metric(&key, n, study)?;
            if study.rank.pareto.contains(&m) {
                return Err(invalid(key, n, "is named twice: a front's objectives differ"));
            }
            study.rank.pareto.push(m);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{output, ranking, written};
    use crate::raw::{RawOutput, RawRank};
    use crate::{Metric, Order, Study};

    #[test]
    fn rank_defaults_to_the_seat_s_combined_peak_smallest_first_ten_listed() {
        let raw = RawRank::default();
        let (by, order, top) = written(&raw).unwrap();
        assert_eq!((by, order, top), ("seat_combined_peak", Order::Asc, 10));
        let raw = RawRank { order: Some("desc".into()), top: Some(100_000), ..RawRank::default() };
        assert_eq!(written(&raw).unwrap().1, Order::Desc);
        let raw = RawRank { top: Some(0), ..RawRank::default() };
        assert_eq!(written(&raw).unwrap_err().to_string(), "`rank.top` = 0: must be >= 1");
        let raw = RawRank { top: Some(100_001), ..RawRank::default() };
        assert_eq!(
            written(&raw).unwrap_err().to_string(),
            "`rank.top` = 100001: must be <= 100000"
        );
        let raw = RawRank { order: Some("up".into()), ..RawRank::default() };
        assert_eq!(
            written(&raw).unwrap_err().to_string(),
            "`rank.order` = \"up\": must be \"asc\" or \"desc\""
        );
    }

    #[test]
    fn no_curves_is_a_choice_and_an_empty_folder_is_refused() {
        assert_eq!(output(&RawOutput::default()).unwrap(), 10);
        assert_eq!(output(&RawOutput { dir: None, curves_top: Some(0) }).unwrap(), 0);
        let e = output(&RawOutput { dir: Some("  ".into()), curves_top: None }).unwrap_err();
        assert_eq!(e.to_string(), "`output.dir` = \"  \": must not be empty");
    }

    #[test]
    fn a_pareto_front_names_two_metrics_or_more_each_once() {
        let text = "name = \"t\"\n[[drum]]\nfrequency = 28.0\namplitude = 1.9e-3\n";
        let mut study = Study::from_toml(text, "t.toml").unwrap();
        let front = |names: &[&str]| RawRank {
            pareto: Some(names.iter().map(|&n| n.to_owned()).collect()),
            ..RawRank::default()
        };
        ranking(&front(&["seat_aw", "cab_pitch_aw"]), "seat_aw", &mut study).unwrap();
        assert_eq!(study.rank.by, Metric::SeatAw);
        assert_eq!(study.rank.pareto, [Metric::SeatAw, Metric::CabPitchAw]);
        let mut study = Study::from_toml(text, "t.toml").unwrap();
        let e = ranking(&front(&["seat_aw"]), "seat_aw", &mut study).unwrap_err();
        assert_eq!(e.to_string(), "`rank.pareto` = [\"seat_aw\"]: name two or more metrics");
        let mut study = Study::from_toml(text, "t.toml").unwrap();
        let e = ranking(&front(&["seat_aw", "seat_aw"]), "seat_aw", &mut study).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`rank.pareto[1]` = \"seat_aw\": is named twice: a front's objectives differ"
        );
    }
}
