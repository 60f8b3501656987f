//! `cabsweep run`: the sweep, from study file to results folder.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use runner::columns::{MetricColumn, column_name, metric_columns, rank_column};
use runner::output::{
    CONFIGS, CURVES, ResultsWriter, SUMMARY, config_json, configs_frame, curves_frame,
};
use runner::ranking::{order_indices, ranks};
use runner::sweep::{Record, evaluate_params, sweep};
use serde_json::{Value, json};
use study_spec::{Order, Study};

use crate::Outcome;
use crate::cli::RunArgs;
use crate::progress::Bar;

/// How many failed configurations the summary lists.
const FAILURES_LISTED: usize = 10;

/// The results folder of `study` under these arguments.
fn results_dir(args: &RunArgs, study: &Study) -> PathBuf {
    args.out
        .clone()
        .or_else(|| study.output_dir.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("results").join(&study.name))
}

/// Index into `columns` of the ranking metric at drum point `d`.
fn ranking_index(study: &Study, columns: &[MetricColumn], d: usize) -> usize {
    let name = column_name(study, study.rank.by, d);
    columns.iter().position(|c| c.name == name).expect("the ranking metric is a column")
}

/// Runs `cabsweep run`.
pub fn run(args: &RunArgs) -> Result<Outcome> {
    let study = Study::load(&args.study)?;
    for w in &study.warnings {
        eprintln!("warning: {}: {w}", args.study.display());
    }
    let writer = ResultsWriter::create(&results_dir(args, &study), args.force)?;
    let columns = metric_columns(&study);
    let started = Instant::now();
    let threads = args.threads.map(usize::from);
    let records = sweep(&study, &columns, threads, &Bar::new(args.quiet))
        .context("starting the worker threads")?;
    let wall = started.elapsed().as_secs_f64();

    let ndrum = study.drum_tags.len();
    let ranking_values = |d: usize| -> Vec<Option<f64>> {
        let j = ranking_index(&study, &columns, d);
        records.iter().map(|r| r.values[j]).collect()
    };
    let all_ranks: Vec<Vec<u64>> =
        (0..ndrum).map(|d| ranks(&ranking_values(d), study.rank.order)).collect();
    let best: Vec<Vec<usize>> =
        (0..ndrum).map(|d| order_indices(&ranking_values(d), study.rank.order)).collect();

    let mut configs = configs_frame(&study, &columns, &records, &all_ranks)?;
    writer.parquet(CONFIGS, &mut configs)?;
    drop(configs);

    let mut curve_configs = vec![(None, study.base)];
    for b in &best {
        for &i in b.iter().take(study.curves_top) {
            let r = &records[i];
            if r.is_ok() && !curve_configs.iter().any(|(id, _)| *id == Some(r.id)) {
                curve_configs.push((Some(r.id), r.params));
            }
        }
    }
    let mut curves = curves_frame(&study, &curve_configs)?;
    writer.parquet(CURVES, &mut curves)?;

    let failed: Vec<&Record> = records.iter().filter(|r| !r.is_ok()).collect();
    let summary =
        summary_json(&study, &columns, &records, &all_ranks, &best, &failed, wall, threads);
    writer.json(SUMMARY, &summary)?;

    println!(
        "{}: {} configurations ({} ok, {} failed) in {wall:.2} s",
        study.name,
        records.len(),
        records.len() - failed.len(),
        failed.len()
    );
    println!("results: {}/{{{CONFIGS}, {CURVES}, {SUMMARY}}}", writer.dir().display());
    let order = if study.rank.order == Order::Asc { "lowest" } else { "highest" };
    println!("best configuration by {} ({order} first):", study.rank.by.name());
    for d in 0..ndrum {
        let j = ranking_index(&study, &columns, d);
        let Some(r) = best[d].first().map(|&i| &records[i]) else { continue };
        let axes: Vec<String> = study
            .axes
            .iter()
            .zip(&r.axis_values)
            .map(|(a, v)| format!("{} = {v}", a.name))
            .collect();
        let value = r.values[j].map_or_else(|| "null".to_owned(), |v| format!("{v:.6}"));
        println!(
            "  drum {}: config {} ({}): {} = {value} {}",
            study.drum_tags[d],
            r.id,
            if axes.is_empty() { "baseline".to_owned() } else { axes.join(", ") },
            columns[j].name,
            study.rank.by.unit()
        );
    }
    if let Some(f) = failed.first() {
        eprintln!(
            "warning: {} configurations failed (first: config {}: {}); see the status column",
            failed.len(),
            f.id,
            f.status
        );
        return Ok(Outcome::FailedConfigs);
    }
    Ok(Outcome::Success)
}

#[allow(clippy::too_many_arguments)] // one call site; the pieces of one summary
fn summary_json(
    study: &Study,
    columns: &[MetricColumn],
    records: &[Record],
    all_ranks: &[Vec<u64>],
    best: &[Vec<usize>],
    failed: &[&Record],
    wall: f64,
    threads: Option<usize>,
) -> Value {
    let axes: Vec<Value> = study
        .axes
        .iter()
        .map(|a| json!({ "name": a.name, "values": a.values, "effect": a.effect.to_string() }))
        .collect();
    let drums: Vec<Value> = (0..study.drum_tags.len())
        .map(|d| {
            let top: Vec<Value> = best[d]
                .iter()
                .take(study.rank.top)
                .map(|&i| config_json(study, columns, &records[i], Some(all_ranks[d][i]), Some(d)))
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
    let baseline = evaluate_params(study, columns, 0, vec![], study.base);
    let mut baseline = config_json(study, columns, &baseline, None, None);
    baseline["config_id"] = Value::Null;
    baseline.as_object_mut().map(|o| o.remove("axes"));
    json!({
        "study": study.name,
        "description": study.description,
        "study_hash": study.hash(),
        "cabsweep_version": env!("CARGO_PKG_VERSION"),
        "counts": {
            "configurations": records.len(),
            "ok": records.len() - failed.len(),
            "failed": failed.len(),
        },
        "failures": failed.iter().take(FAILURES_LISTED)
            .map(|r| json!({ "config_id": r.id, "status": r.status })).collect::<Vec<_>>(),
        "wall_time_s": wall,
        "threads": threads.unwrap_or_else(rayon::current_num_threads),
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
