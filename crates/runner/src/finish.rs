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
/// the ranked parts, marked complete. `wall_s`, `threads` and the `sensitivity`
/// section, if any, go into the summary.
pub fn finish(
    study: &Study,
    sources: &[(PathBuf, Part)],
    out: &ResultsWriter,
    mut manifest: Manifest,
    wall_s: f64,
    threads: usize,
    sensitivity: Option<&Value>,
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
    let mut summary = summary_json(study, &columns, &ranked, wall_s, threads);
    if !study.rank.pareto.is_empty() {
        summary["pareto"] = pareto_json(study, out.dir(), &ranked.parts)?;
    }
    if let Some(s) = sensitivity {
        summary["sensitivity"] = s.clone();
    }
    out.json(SUMMARY, &summary)?;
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
    let sampling = study.sampling.as_ref().map(|s| {
        let s = s.spec();
        json!({ "method": format!("{:?}", s.method).to_lowercase(), "samples": s.samples, "seed": s.seed })
    });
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
        "sampling": sampling,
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

/// The Pareto front of `[rank] pareto` at each drum point, as JSON rows.
fn pareto_json(study: &Study, dir: &std::path::Path, parts: &[Part]) -> Result<Value> {
    let axes: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    let per_drum = study.rank.pareto.iter().any(|m| m.per_drum());
    let drums = if per_drum { study.drum_tags.len() } else { 1 };
    let mut out = Vec::new();
    for d in 0..drums {
        let columns: Vec<String> =
            study.rank.pareto.iter().map(|&m| column_name(study, m, d)).collect();
        let lf = crate::dataset::scan_parts(dir, parts)?;
        let df = crate::reader::front_of(lf, dir, &columns, &axes, None)?;
        let ids = df.column("config_id")?.u64()?;
        let value = |c: &str, i: usize| -> Result<Option<f64>> { Ok(df.column(c)?.f64()?.get(i)) };
        let mut rows = Vec::new();
        for i in 0..df.height() {
            let mut row = serde_json::Map::new();
            row.insert("config_id".into(), json!(ids.get(i)));
            for c in axes.iter().chain(&columns) {
                row.insert(c.clone(), json!(value(c, i)?));
            }
            rows.push(Value::Object(row));
        }
        out.push(json!({
            "drum": if per_drum { json!(study.drum_tags[d]) } else { Value::Null },
            "objectives": columns,
            "front": rows,
        }));
    }
    Ok(Value::Array(out))
}
