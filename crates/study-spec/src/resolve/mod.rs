//! Stage two: raw study -> validated [`Study`], a section of the study file at a time,
//! in the order of the checks (which decides the error a study of several meets):
//!
//! - `name`, here; `[model]`: the baseline roller ([`model`]);
//! - `[road]`, `[[drum]]`, `[[operation]]`: the excitation ([`excitation`]);
//! - `[[axis]]`: the grid ([`axes`]);
//! - `[rank]` as written and `[output]` ([`rank`]);
//! - `[sampling]` ([`sampling`]) and `[sensitivity]` ([`sensitivity`]);
//! - `[robust]` ([`robust`]), whose columns are metrics too: then `rank.by` and
//!   `rank.pareto` among all the study's metrics, and the axes' names against every
//!   result column;
//! - `[constraints]` ([`constraints`]), which `[robust]`'s cases hold too;
//! - `[optimize]` ([`optimize`]), and its variables against `[robust]`'s cases;
//! - `[[measurement]]` and `[calibrate]` ([`measurements`]), against the operations;
//! - the values outside what any roller has, refused or warned of ([`implausible`]);
//! - the slips, warned of ([`slips`]), and the elements far above the band ([`far_modes`]).
//!
//! [`values`] holds the checks that the sections share, [`metrics`] the look-up of
//! metric and result-column names.

mod axes;
mod constraints;
mod excitation;
mod far_modes;
mod implausible;
mod measurements;
mod metrics;
mod model;
mod optimize;
mod rank;
mod robust;
mod sampling;
mod sensitivity;
mod slips;
mod values;

pub use excitation::drum_tag;
pub(crate) use implausible::implausible_bound;
pub(crate) use metrics::{known_column, study_metric};
pub(crate) use values::MAX_SHOWN;

use values::invalid;

use crate::raw::RawStudy;
use crate::{ErrorKind, LoadOptions, Metric, Ranking, Study};

/// Characters of a study's name at most (it names the results folder, and a shard's
/// `-shard-I-of-N` beside it).
const MAX_NAME: usize = 100;

/// The study of `raw`, each section resolved in turn; `options` say whether a value
/// outside what any roller has is refused or a warning.
pub(crate) fn resolve(raw: RawStudy, options: &LoadOptions) -> Result<Study, ErrorKind> {
    let name = name(&raw.name)?;
    let (base, mut warnings) = model::baseline(&raw.model)?;
    let (excitation, drum_tags, operation_names) =
        excitation::excitation(raw.road.as_ref(), &raw.drum, &raw.operation)?;
    let axes = axes::axes(&raw.axis, &base, &raw.model.params)?;
    let (by_name, order, top) = rank::written(&raw.rank)?;
    let curves_top = rank::output(&raw.output)?;
    let sampling = match &raw.sampling {
        None => None,
        Some(r) => Some(sampling::sampling(r, &axes, &mut warnings)?),
    };
    let sensitivity = match &raw.sensitivity {
        None => None,
        Some(r) => Some(sensitivity::sensitivity(r, &base, &operation_names, &mut warnings)?),
    };

    let mut study = Study {
        name,
        description: raw.description,
        base,
        excitation,
        drum_tags,
        operation_names,
        axes,
        // `by` and `pareto` are resolved below, once `[robust]`'s columns are known.
        rank: Ranking {
            by: Metric::CombinedPeak(solver_core::Dof::Seat),
            order,
            top,
            pareto: Vec::new(),
        },
        output_dir: raw.output.dir,
        curves_top,
        warnings,
        sampling,
        sensitivity,
        constraints: Vec::new(),
        optimize: None,
        robust: None,
        measurements: Vec::new(),
        calibrate: None,
    };
    study.measurements = measurements::measurements(&raw.measurement, &study.operation_names)?;
    if let Some(c) = &raw.calibrate {
        study.calibrate = Some(measurements::calibrate(c, &study.measurements, &study.axes)?);
    }
    if let Some(r) = &raw.robust {
        let constrained: Vec<&String> = raw.constraints.keys().collect();
        study.robust = Some(robust::resolve(r, &study, by_name, order, &constrained)?);
    }
    rank::ranking(&raw.rank, by_name, &mut study)?;
    axes::clash_with_results(&study)?;
    study.constraints = constraints::constraints(&raw.constraints, &study)?;
    if let Some(mut r) = study.robust.take() {
        robust::hold_bounds(&mut r, &study, &study.constraints);
        study.robust = Some(r);
    }
    if let Some(o) = &raw.optimize {
        study.optimize = Some(optimize::optimize(o, &study)?);
    }
    optimize::robust_against_variables(&study)?;
    implausible::hold(&mut study, options)?;
    let slips = slips::slips(&study, &raw.axis);
    study.warnings.extend(slips);
    study.warnings.extend(far_modes::warnings(&study));
    Ok(study)
}

/// The study's name as `written`, trimmed: of letters, digits, `-`, `_` and `.`, at
/// most [`MAX_NAME`] characters (it names the results folder).
fn name(written: &str) -> Result<String, ErrorKind> {
    let name = written.trim().to_owned();
    if name.len() > MAX_NAME {
        return Err(invalid(
            "name",
            format!("{}...", name.chars().take(40).collect::<String>()),
            format!(
                "is {} characters long; at most {MAX_NAME} (it names the results folder)",
                name.len()
            ),
        ));
    }
    if name.is_empty()
        || name.starts_with('.')
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(invalid(
            "name",
            written,
            "must be non-empty, of letters, digits, '-', '_', '.', and not start with '.' (it names the results folder)",
        ));
    }
    Ok(name)
}

#[cfg(test)]
mod tests {
    use super::name;

    #[test]
    fn a_name_is_trimmed_and_names_a_folder() {
        assert_eq!(name("  paper-alpha_2.v1 ").unwrap(), "paper-alpha_2.v1");
        let rule = "must be non-empty, of letters, digits, '-', '_', '.', and not start with '.' (it names the results folder)";
        for bad in ["", "   ", ".hidden", "a b", "a/b", "ä"] {
            assert_eq!(name(bad).unwrap_err().to_string(), format!("`name` = {bad:?}: {rule}"));
        }
    }

    #[test]
    fn a_name_of_more_than_100_characters_is_refused_with_its_first_40() {
        assert_eq!(name(&"n".repeat(100)).unwrap().len(), 100);
        let e = name(&"n".repeat(101)).unwrap_err().to_string();
        let shown = format!("\"{}...\"", "n".repeat(40));
        assert_eq!(
            e,
            format!(
                "`name` = {shown}: is 101 characters long; at most 100 (it names the results folder)"
            )
        );
    }
}
