//! The study's measurements for `run`, `validate` and `inspect --record`: their
//! files read relative to the study file (each refusal naming the file, row and
//! column), and the measurements phase run and told on stdout.

use std::path::Path;

use anyhow::{Context, Result};
use results::writer::ResultsWriter;
use runner::calibrate::Outcome;
use study_spec::Study;
use study_spec::measurement::{Data, Measurement, read};

/// A measurement with its data and its file's digest.
pub struct Loaded {
    spec: Measurement,
    data: Data,
    digest: String,
}

/// Every measurement of `study` (whose file is `study_file`), read and checked.
pub fn read_all(study_file: &Path, study: &Study) -> Result<Vec<Loaded>> {
    let dir = study_file.parent().unwrap_or(Path::new("."));
    study
        .measurements
        .iter()
        .map(|m| {
            let data = read(dir, m)
                .with_context(|| format!("measurement {:?} of {}", m.name, study_file.display()))?;
            let path = dir.join(&m.file);
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            Ok(Loaded { spec: m.clone(), data, digest: results::store::digest(&bytes) })
        })
        .collect()
}

/// Runs the measurements phase of `study` on `loaded` (nothing without
/// measurements): the study the rest runs on (the fitted roller with
/// `[calibrate]`) and what the phase found.
pub fn compare(
    study: Study,
    loaded: Vec<Loaded>,
    out: &ResultsWriter,
    pool: &rayon::ThreadPool,
    quiet: bool,
    earlier: Option<&std::collections::BTreeMap<String, f64>>,
) -> Result<(Study, Option<Outcome>)> {
    if loaded.is_empty() {
        return Ok((study, None));
    }
    let prepared: Vec<_> = loaded
        .into_iter()
        .map(|l| runner::measured::prepare(&study, l.spec, l.data, l.digest))
        .collect();
    if !quiet && study.calibrate.is_some() {
        eprintln!(
            "fitting {} parameters to {} measurements...",
            study.calibrate.as_ref().map_or(0, |c| c.parameters.len()),
            prepared.len()
        );
    }
    let o = runner::calibrate::run(&study, &prepared, out, pool, earlier)
        .context("the measurements phase")?;
    if !quiet {
        tell(&o);
    }
    for w in &o.warnings {
        eprintln!("warning: {w}");
    }
    Ok((o.fitted_study(study), Some(o)))
}

/// What the phase found, on stdout.
fn tell(o: &Outcome) {
    let m = &o.measurements;
    for c in &m.channels {
        let fitted = c.predicted_aw_fitted.map(|f| format!(", fitted {f:.4}")).unwrap_or_default();
        println!(
            "{} {} ({}): measured a_w {:.4}, baseline {:.4}{fitted}",
            c.measurement, c.channel, c.operation, c.measured_aw, c.predicted_aw_baseline
        );
    }
    match (&m.measured_day, &m.predicted_day_baseline) {
        (Some(d), Some(b)) => {
            let fitted =
                m.predicted_day_fitted.map(|f| format!(", fitted {:.4}", f.a8)).unwrap_or_default();
            println!(
                "measured day: A(8) {:.4} m/s^2; predicted: baseline {:.4}{fitted}",
                d.a8, b.a8
            );
        }
        _ if !m.operations_without_records.is_empty() => println!(
            "measured day: not formed, no record of seat_z and seat_x in {}",
            m.operations_without_records.join(", ")
        ),
        _ => {}
    }
    if let Some(c) = &o.calibration {
        println!(
            "fit: Phi {} at the baseline, {:.6e} at the estimate ({} residuals, {} evaluations, {})",
            c.phi_start.map_or_else(|| "-".to_owned(), |v| format!("{v:.6e}")),
            c.phi,
            c.residuals,
            c.evaluations,
            if c.converged { "converged" } else { "NOT converged" }
        );
        for e in &c.parameters {
            let interval = match (e.ci_low, e.ci_high, e.at_bound) {
                (_, _, true) => "at the bound of its range".to_owned(),
                (Some(lo), Some(hi), _) => format!("95 % {lo:.4e} .. {hi:.4e}"),
                _ => "not determined".to_owned(),
            };
            println!("  {} = {:.6e} ({interval})", e.parameter, e.estimate);
        }
        println!("  {}", c.words);
    }
}
