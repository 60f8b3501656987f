//! The names of metrics and result columns a study writes (`rank.by`, `rank.pareto`,
//! `sensitivity.metrics`, `robust.metrics`, the columns of `[constraints]`, the
//! objective and front of `[optimize]`): each looked up among the study's, an unknown
//! one refused with the closest names.

use super::values::invalid;
use crate::columns::{MODE_COLUMNS, column_name, metric_columns, mode_columns, numeric_columns};
use crate::suggest;
use crate::{ErrorKind, Metric, Study};

/// The metric `name` of a study with operations `ops`: one of [`Metric::all`], the
/// day's exposure (`a8`, ...) or an operation's (`op_compaction_seat_z_aw`), the
/// last two only with operations.
pub(super) fn metric(key: &str, name: &str, ops: &[String]) -> Result<Metric, ErrorKind> {
    metric_among(key, name, ops, &[])
}

/// [`metric`], where the names of `more` (a study's `[robust]` columns, which the
/// caller has looked for already) are metrics too: an unknown name is refused with
/// the closest of all of them, and the list.
fn metric_among(key: &str, name: &str, ops: &[String], more: &[&str]) -> Result<Metric, ErrorKind> {
    let of_op = ops.iter().enumerate().find_map(|(o, op)| {
        let what = name.strip_prefix("op_")?.strip_prefix(op.as_str())?.strip_prefix('_')?;
        Metric::of_operation_named(what, o)
    });
    match of_op.or_else(|| Metric::from_name(name)) {
        Some(m) if m.needs_operations() && ops.is_empty() => Err(invalid(
            key,
            name,
            "the daily exposure needs the operations of a day: add [[operation]] sections",
        )),
        Some(m) => Ok(m),
        None => {
            let mut all: Vec<String> = Metric::all().iter().map(|m| m.name()).collect();
            // The names a study of these operations may write, to suggest from.
            let mut known = all.clone();
            if !ops.is_empty() {
                all.extend(Metric::EXPOSURE.iter().map(|m| m.name()));
                known.extend(Metric::EXPOSURE.iter().map(|m| m.name()));
                all.extend(
                    Metric::of_operation(0)
                        .iter()
                        .map(|m| format!("op_{{operation}}_{}", m.name())),
                );
                for (o, op) in ops.iter().enumerate() {
                    known.extend(
                        Metric::of_operation(o).iter().map(|m| format!("op_{op}_{}", m.name())),
                    );
                }
            }
            let mut list = format!("the metrics are {}", all.join(", "));
            if !more.is_empty() {
                list.push_str(&format!("; and [robust]'s columns {}", more.join(", ")));
            }
            let known = known.iter().map(String::as_str).chain(more.iter().copied());
            let head = format!("unknown metric {name:?}");
            Err(invalid(key, name, suggest::unknown(&head, name, known, &list)))
        }
    }
}

/// The metric `name` of `study`: one of its `[robust]` columns, else [`metric`].
pub(crate) fn study_metric(key: &str, name: &str, study: &Study) -> Result<Metric, ErrorKind> {
    if let Some(k) =
        study.robust.as_ref().and_then(|r| r.columns.iter().position(|c| c.name == name))
    {
        return Ok(Metric::Robust(k as u16));
    }
    let robust: Vec<&str> = study
        .robust
        .as_ref()
        .map(|r| r.columns.iter().map(|c| c.name.as_str()).collect())
        .unwrap_or_default();
    metric_among(key, name, &study.operation_names, &robust)
}

/// `Ok` when `column` is a numeric result column of `study`, else an error naming the
/// closest column names.
pub(crate) fn known_column(key: &str, column: &str, study: &Study) -> Result<(), ErrorKind> {
    let names = numeric_columns(study);
    if names.iter().any(|n| n == column) {
        return Ok(());
    }
    Err(invalid(key, column, unknown_column(column, &names)))
}

/// Why `column`, none of `names`, is refused: the closest of them suggested (if one
/// is close), and the three closest listed.
fn unknown_column(column: &str, names: &[String]) -> String {
    let mut by_distance: Vec<(usize, &String)> =
        names.iter().map(|n| (suggest::distance(column, n), n)).collect();
    by_distance.sort();
    let closest: Vec<&str> = by_distance.iter().take(3).map(|(_, n)| n.as_str()).collect();
    suggest::unknown(
        "the results have no such numeric column",
        column,
        names.iter().map(String::as_str),
        &format!("the closest are {}", closest.join(", ")),
    )
}

/// `name`, if it is a numeric result column of `study` that a configuration's
/// evaluation gives (a metric column or a mode's `mode{k}_hz` / `mode{k}_zeta`); a
/// metric of drum tags named without one is refused with the columns it has.
pub(super) fn result_column(key: &str, name: &str, study: &Study) -> Result<String, ErrorKind> {
    let metrics = metric_columns(study);
    let modes: Vec<String> = (1..=MODE_COLUMNS)
        .flat_map(|k| {
            let [hz, zeta, _] = mode_columns(k);
            [hz, zeta]
        })
        .collect();
    if metrics.iter().any(|c| c.name == name) || modes.iter().any(|c| c == name) {
        return Ok(name.to_owned());
    }
    if let Ok(m) = study.metric_named(key, name)
        && m.per_drum()
    {
        let tagged: Vec<String> =
            (0..study.drum_tags.len()).map(|d| column_name(study, m, d)).collect();
        return Err(invalid(
            key,
            name,
            format!("depends on the drum point: name one of its columns, {}", tagged.join(", ")),
        ));
    }
    if !numeric_columns(study).iter().any(|c| c == name) {
        // Suggested from the columns an evaluation gives, not the design's.
        let results: Vec<String> = metrics.into_iter().map(|c| c.name).chain(modes).collect();
        return Err(invalid(key, name, unknown_column(name, &results)));
    }
    Err(invalid(key, name, "is a column of the design, not of an evaluation's results"))
}

#[cfg(test)]
mod tests {
    use solver_core::Dof;

    use super::{metric, unknown_column};
    use crate::Metric;

    #[test]
    fn a_metric_is_named_as_a_study_writes_it() {
        assert_eq!(
            metric("k", "seat_combined_peak", &[]).unwrap(),
            Metric::CombinedPeak(Dof::Seat)
        );
        let ops = ["roll".to_owned(), "compaction".to_owned()];
        // An operation's metric carries the operation's index.
        assert_eq!(metric("k", "op_compaction_seat_z_aw", &ops).unwrap(), Metric::OpSeatZAw(1));
        assert_eq!(metric("k", "a8", &ops).unwrap(), Metric::A8);
        let e = metric("rank.by", "a8", &[]).unwrap_err().to_string();
        assert_eq!(
            e,
            "`rank.by` = \"a8\": the daily exposure needs the operations of a day: add [[operation]] sections"
        );
    }

    #[test]
    fn an_unknown_metric_is_suggested_from_the_names_a_study_may_write() {
        // One substitution from seat_combined_peak, and further from every other name.
        let e = metric("rank.by", "seat_combined_peek", &[]).unwrap_err().to_string();
        assert!(
            e.starts_with(
                "`rank.by` = \"seat_combined_peek\": unknown metric \"seat_combined_peek\"; did you mean \"seat_combined_peak\"? (the metrics are "
            ),
            "{e}"
        );
        let ops = ["compaction".to_owned()];
        let e = metric("k", "op_compactoin_a_v", &ops).unwrap_err().to_string();
        assert!(e.contains("did you mean \"op_compaction_av\"?"), "{e}");
    }

    #[test]
    fn an_unknown_column_is_refused_with_the_closest_three() {
        let names = ["sag_c1", "sag_c2", "sag_s", "k_s"].map(String::from);
        // sag_c1 and sag_c2 one substitution away (both suggested: the same prefix),
        // sag_s two edits, k_s five.
        assert_eq!(
            unknown_column("sag_c3", &names),
            "the results have no such numeric column; did you mean \"sag_c1\" or \"sag_c2\"? (the closest are sag_c1, sag_c2, sag_s)"
        );
    }
}
