//! `cabsweep run`: the sweep, from study file to results folder, chunk by chunk,
//! resumable, optionally one shard of the grid.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use runner::columns::metric_columns;
use runner::dataset::{part_path, verify_part};
use runner::finish::{Finished, finish};
use runner::manifest::{MANIFEST, Manifest, Part, Shard, part_file};
use runner::output::{CURVES, Existing, ResultsWriter, SUMMARY, configs_frame};
use runner::plots::PLOTS;
use runner::sensitivity::{Analysis, SENSITIVITY};
use runner::sweep::{Reporter, sweep_range};
use study_spec::{Order, Study};

use crate::Outcome;
use crate::cli::RunArgs;
use crate::progress::Bar;

/// The grid slice and name suffix of `--shard`.
fn shard_of(arg: Option<&str>, total: u64) -> Result<(Shard, Option<String>)> {
    let Some(arg) = arg else { return Ok((Shard::of(0, 1, total), None)) };
    let (index, count) = if arg == "slurm" {
        let var = |k: &str| -> Result<u64> {
            let v = std::env::var(k)
                .with_context(|| format!("--shard slurm needs {k} (set by sbatch --array)"))?;
            v.trim().parse().with_context(|| format!("{k} = {v:?} is not a number"))
        };
        let min = std::env::var("SLURM_ARRAY_TASK_MIN")
            .ok()
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(0);
        (var("SLURM_ARRAY_TASK_ID")? - min, var("SLURM_ARRAY_TASK_COUNT")?)
    } else {
        let parsed = arg
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        parsed.with_context(|| format!("--shard {arg:?}: expected I/N (e.g. 0/4) or `slurm`"))?
    };
    if count == 0 || index >= count {
        bail!("--shard {index}/{count}: need 0 <= I < N");
    }
    Ok((Shard::of(index, count, total), Some(format!("shard-{index}-of-{count}"))))
}

/// The results folder of `study` under these arguments.
fn results_dir(args: &RunArgs, study: &Study, suffix: Option<&str>) -> PathBuf {
    let base = args
        .out
        .clone()
        .or_else(|| study.output_dir.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("results").join(&study.name));
    match (suffix, &args.out) {
        (Some(s), None) => PathBuf::from(format!("{}-{s}", base.display())),
        _ => base,
    }
}

/// The parts of an earlier run of the same study in `dir` that are whole.
fn resumable(dir: &Path, study: &Study, shard: Shard) -> Result<Option<Manifest>> {
    if !dir.join(MANIFEST).exists() {
        eprintln!("note: nothing to resume in {}; starting the sweep", dir.display());
        return Ok(None);
    }
    let mut m = Manifest::read(dir)?;
    if m.study_hash != study.hash() {
        bail!(
            "{} was computed from a different study (study hash {} there, {} now): resuming would mix two studies; use --force to start over",
            dir.display(),
            m.study_hash,
            study.hash()
        );
    }
    if m.shard != shard {
        bail!(
            "{} holds shard {}/{}, not {}/{}",
            dir.display(),
            m.shard.index,
            m.shard.count,
            shard.index,
            shard.count
        );
    }
    m.parts.retain(|p| match verify_part(dir, p) {
        Ok(()) => true,
        Err(why) => {
            eprintln!("note: recomputing damaged part {}: {why}", p.file);
            false
        }
    });
    m.complete = false;
    Ok(Some(m))
}

/// Runs `cabsweep run`.
pub fn run(args: &RunArgs) -> Result<Outcome> {
    let (study, study_toml) = Study::load_with_text(&args.study)?;
    for w in &study.warnings {
        eprintln!("warning: {}: {w}", args.study.display());
    }
    let (shard, suffix) = shard_of(args.shard.as_deref(), study.len())?;
    let dir = results_dir(args, &study, suffix.as_deref());
    let earlier = if args.resume { resumable(&dir, &study, shard)? } else { None };
    let existing = if args.force {
        Existing::Replace
    } else if args.resume {
        Existing::Keep
    } else {
        Existing::Refuse
    };
    let writer = ResultsWriter::create(&dir, existing)?;
    let chunk = earlier.as_ref().map_or(args.chunk_size, |m| m.chunk_size).max(1);
    let mut manifest = earlier.unwrap_or_else(|| Manifest::new(&study, study_toml, shard, chunk));
    writer.manifest(&manifest)?;

    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || {
        if !flag.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted: finishing the chunk in flight, then stopping");
        }
    })
    .context("installing the Ctrl-C handler")?;

    let threads = args.threads.map_or(0, usize::from);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting worker threads")?;
    let columns = metric_columns(&study);
    let started = Instant::now();
    let bar = Bar::new(args.quiet);
    bar.start(shard.len());
    bar.advance(manifest.rows());
    let mut first = shard.start;
    while first < shard.end {
        let end = (first + chunk).min(shard.end);
        let file = part_file(first);
        if !manifest.parts.iter().any(|p| p.file == file) {
            if stop.load(Ordering::SeqCst) {
                break;
            }
            let records = sweep_range(&study, &columns, first..end, &pool, &bar);
            let mut df = configs_frame(&study, &columns, &records)?;
            writer.part(&file, &mut df)?;
            manifest.parts.push(Part {
                file,
                rows: end - first,
                first_id: first,
                last_id: end - 1,
            });
            manifest.parts.sort_by_key(|p| p.first_id);
            writer.manifest(&manifest)?;
        }
        first = end;
    }
    bar.finish();
    let done = manifest.rows();
    if done < shard.len() {
        let mut cmd = format!("cabsweep run {} --resume", args.study.display());
        if let Some(s) = &args.shard {
            cmd.push_str(&format!(" --shard {s}"));
        }
        if let Some(o) = &args.out {
            cmd.push_str(&format!(" --out {}", o.display()));
        }
        eprintln!(
            "stopped after {done} of {} configurations, all of them saved in {}; resume with:\n  {cmd}",
            shard.len(),
            dir.display()
        );
        return Ok(Outcome::Interrupted);
    }

    let analysis = sensitivity(args, &study, &columns, shard, &pool, &writer)?;
    let sources: Vec<(PathBuf, Part)> =
        manifest.parts.iter().map(|p| (part_path(&dir, p), p.clone())).collect();
    let wall = started.elapsed().as_secs_f64();
    let threads = pool.current_num_threads();
    let summary = analysis.as_ref().map(|a| &a.summary);
    let finished = finish(&study, &sources, &writer, manifest, wall, threads, summary)?;
    report(&study, &dir, &finished, wall);
    if let Some(a) = &analysis {
        report_sensitivity(&dir, a, &study.rank.by.name());
    }
    if !args.no_plots {
        let written = runner::plots::write_all(&dir, &study, None)
            .with_context(|| format!("plotting into {}", dir.join(PLOTS).display()))?;
        println!("plots: {} files in {}", written.len(), dir.join(PLOTS).display());
    }
    let failed = finished.ranked.failed + analysis.as_ref().map_or(0, |a| a.failed);
    Ok(if failed > 0 { Outcome::FailedConfigs } else { Outcome::Success })
}

/// Runs the study's `[sensitivity]` analysis, if any, and writes its table.
fn sensitivity(
    args: &RunArgs,
    study: &Study,
    columns: &[runner::columns::MetricColumn],
    shard: Shard,
    pool: &rayon::ThreadPool,
    writer: &ResultsWriter,
) -> Result<Option<Analysis>> {
    if study.sensitivity.is_none() {
        return Ok(None);
    }
    if shard.count > 1 {
        eprintln!("note: [sensitivity] is computed by unsharded runs only; skipped in this shard");
        return Ok(None);
    }
    let n = runner::sensitivity::evaluations(study);
    eprintln!("sensitivity analysis: {n} evaluations");
    let bar = Bar::new(args.quiet);
    bar.start(n);
    let analysis = runner::sensitivity::run(study, columns, pool, &bar)?;
    bar.finish();
    let Some(mut a) = analysis else { return Ok(None) };
    writer.parquet(SENSITIVITY, &mut a.table)?;
    Ok(Some(a))
}

/// Prints the strongest influences found by the sensitivity analysis.
fn report_sensitivity(dir: &Path, a: &Analysis, rank_by: &str) {
    let s = &a.summary;
    println!(
        "sensitivity ({}): {}/{SENSITIVITY}",
        s["method"].as_str().unwrap_or("?"),
        dir.display()
    );
    let strongest = |entries: Vec<(String, f64, String)>| {
        let mut e = entries;
        e.sort_by(|x, y| y.1.abs().total_cmp(&x.1.abs()));
        e.into_iter().take(4).map(|(_, _, t)| t).collect::<Vec<_>>().join(", ")
    };
    if let Some(m) = s["indices"].as_object() {
        for (metric, v) in m {
            let Some(idx) = v["indices"].as_object() else { continue };
            let entries = idx
                .iter()
                .filter_map(|(p, x)| {
                    let (st, s1) = (x["total"].as_f64()?, x["first"].as_f64()?);
                    Some((p.clone(), st, format!("{p} ST {st:.3} S1 {s1:.3}")))
                })
                .collect();
            println!("  {metric}: {}", strongest(entries));
        }
    }
    if let Some(m) = s["elasticities"].as_object() {
        // The ranking metric's columns first.
        let mut keys: Vec<&String> = m.keys().collect();
        keys.sort_by_key(|k| !k.starts_with(rank_by));
        let shown = keys.len().min(6);
        for metric in keys.into_iter().take(shown) {
            let v = &m[metric];
            let Some(e) = v.as_object() else { continue };
            let entries = e
                .iter()
                .filter_map(|(p, x)| {
                    Some((p.clone(), x.as_f64()?, format!("{p} {:+.3}", x.as_f64()?)))
                })
                .collect();
            println!("  {metric}: {}", strongest(entries));
        }
        if m.len() > shown {
            println!("  ... and {} more metrics in {SENSITIVITY}", m.len() - shown);
        }
    }
    if a.failed > 0 {
        eprintln!("warning: {} sensitivity evaluations failed; see summary.json", a.failed);
    }
}

/// `v` in plain notation when it reads well so, else in scientific notation.
fn compact(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e7).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

/// Prints what was computed, where it is, and the best configuration per drum point.
pub fn report(study: &Study, dir: &Path, f: &Finished, wall: f64) {
    let r = &f.ranked;
    println!(
        "{}: {} configurations ({} ok, {} failed) in {wall:.2} s",
        study.name,
        r.rows,
        r.rows - r.failed,
        r.failed
    );
    println!(
        "results: {}/{{{}/, {CURVES}, {SUMMARY}, {MANIFEST}}}",
        dir.display(),
        runner::manifest::PARTS_DIR
    );
    let order = if study.rank.order == Order::Asc { "lowest" } else { "highest" };
    println!("best configuration by {} ({order} first):", study.rank.by.name());
    for (d, best) in r.best.iter().enumerate() {
        let Some(b) = best.first() else { continue };
        let name = runner::columns::column_name(study, study.rank.by, d);
        let j = f.columns.iter().position(|c| c.name == name).expect("ranking metric is a column");
        let axes: Vec<String> = study
            .axes
            .iter()
            .zip(&b.axis_values)
            .map(|(a, &v)| format!("{} = {}", a.name, compact(v)))
            .collect();
        let value = b.values[j].map_or_else(|| "null".to_owned(), |v| format!("{v:.6}"));
        println!(
            "  drum {}: config {} ({}): {name} = {value} {}",
            study.drum_tags[d],
            b.id,
            if axes.is_empty() { "baseline".to_owned() } else { axes.join(", ") },
            study.rank.by.unit()
        );
    }
    if let Some((id, status)) = r.first_failures.first() {
        eprintln!(
            "warning: {} configurations failed (first: config {id}: {status}); see the status column and summary.json",
            r.failed
        );
    }
}
