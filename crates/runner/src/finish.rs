//! The end of a sweep, shared by `run` and `merge`: rank every configuration,
//! write the curves of the best, the summary, and mark the manifest complete.

use std::path::PathBuf;

use anyhow::Result;
use serde_json::{Value, json};
use study_spec::{Order, Study};

use crate::columns::{MetricColumn, column_name, metric_columns, rank_column};
use crate::dataset::{Ranked, rank_into};
use crate::manifest::{Manifest, Part};
use crate::output::{CURVES, ResultsWriter, SUMMARY, config_json, curves_frame};
use crate::sweep::evaluate_params;

/// How many failed configurations the summary lists.
pub const FAILURES_LISTED: usize = 10;

/// What was finished, for the caller to report.
pub struct Finished {
    /// The ranking pass's findings.
    pub ranked: Ranked,
    /// The metric columns.
    pub columns: Vec<MetricColumn>,
}

/// Ranks `sources` into `out`, writes curves and summary, and writes `manifest` with
/// the ranked parts, marked complete. `wall_s` and `threads` go into the summary.
pub fn finish(
    study: &Study,
    sources: &[(PathBuf, Part)],
    out: &ResultsWriter,
    mut manifest: Manifest,
    wall_s: f64,
    threads: usize,
) -> Result<Finished> {
    let columns = metric_columns(study);
    let keep = study.rank.top.max(study.curves_top);
    let ranked = rank_into(study, &columns, sources, out, keep, FAILURES_LISTED)?;

    let mut curve_configs = vec![(None, study.base)];
    for best in &ranked.best {
        for r in best.iter().filter(|r| r.is_ok()).take(study.curves_top) {
            if !curve_configs.iter().any(|(id, _)| *id == Some(r.id)) {
                curve_configs.push((Some(r.id), r.params));
            }
        }
    }
    out.parquet(CURVES, &mut curves_frame(study, &curve_configs)?)?;
    out.json(SUMMARY, &summary_json(study, &columns, &ranked, wall_s, threads))?;
    manifest.parts = ranked.parts.clone();
    manifest.complete = true;
    out.manifest(&manifest)?;
    Ok(Finished { ranked, columns })
}

fn summary_json(
    study: &Study,
    columns: &[MetricColumn],
    ranked: &Ranked,
    wall: f64,
    threads: usize,
) -> Value {
    let axes: Vec<Value> = study
        .axes
        .iter()
        .map(|a| json!({ "name": a.name, "values": a.values, "effect": a.effect.to_string() }))
        .collect();
    let drums: Vec<Value> = (0..study.drum_tags.len())
        .map(|d| {
            let top: Vec<Value> = ranked.best[d]
                .iter()
                .take(study.rank.top)
                .enumerate()
                .map(|(k, r)| config_json(study, columns, r, Some(k as u64 + 1), Some(d)))
                .collect();
            let p = study.excitation.drums[d];
            json!({
                "tag": study.drum_tags[d],
                "frequency_hz": p.freq_hz,
                "amplitude_m": p.amplitude,
                "rank_column": rank_column(study, d),
                "metric_column": column_name(study, study.rank.by, d),
                "best": top,
            })
        })
        .collect();
    let baseline = evaluate_params(study, columns, 0, vec![], study.base, &mut Default::default());
    let mut baseline = config_json(study, columns, &baseline, None, None);
    baseline["config_id"] = Value::Null;
    baseline.as_object_mut().map(|o| o.remove("axes"));
    json!({
        "study": study.name,
        "description": study.description,
        "study_hash": study.hash(),
        "cabsweep_version": env!("CARGO_PKG_VERSION"),
        "counts": {
            "configurations": ranked.rows,
            "ok": ranked.rows - ranked.failed,
            "failed": ranked.failed,
        },
        "failures": ranked.first_failures.iter()
            .map(|(id, s)| json!({ "config_id": id, "status": s })).collect::<Vec<_>>(),
        "wall_time_s": wall,
        "threads": threads,
        "axes": axes,
        "excitation": {
            "road_amplitude_m": study.excitation.road_amplitude,
            "road_band_hz": [study.excitation.band.lo_hz, study.excitation.band.hi_hz],
        },
        "rank": {
            "by": study.rank.by.name(),
            "order": if study.rank.order == Order::Asc { "asc" } else { "desc" },
            "top": study.rank.top,
            "unit": study.rank.by.unit(),
        },
        "drums": drums,
        "baseline": baseline,
    })
}
