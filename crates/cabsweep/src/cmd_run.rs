//! `cabsweep run`: from study file to results folder, every phase through the one
//! driver, chunk by chunk, resumable, interruptible, optionally one shard.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use results::layout::{Phase, default_dir};
use results::lock::host_name;
use results::manifest::{Manifest, Shard};
use results::schema::Schema;
use results::store::sources;
use results::writer::{Existing, ResultsWriter};
use runner::design::Grid;
use runner::driver::{Driver, Numbers, Progress, check_compatible, drop_damaged, new_manifest};
use runner::evaluate::Reporter;
use runner::finish::{Inputs, finish};
use study_spec::{LoadOptions, Study};

use crate::cli::RunArgs;
use crate::progress::Bar;
use crate::{Outcome, usage};

/// The shard of `--shard` (the whole study without it).
pub fn shard_of(arg: Option<&str>) -> Result<Shard> {
    let Some(arg) = arg else { return Ok(Shard::WHOLE) };
    let (index, count) = if arg == "slurm" {
        let var = |k: &str| -> Result<u64> {
            let v = std::env::var(k)
                .map_err(|_| usage(format!("--shard slurm needs {k} (set by sbatch --array)")))?;
            v.trim().parse().map_err(|_| usage(format!("{k} = {v:?} is not a number")))
        };
        let min = std::env::var("SLURM_ARRAY_TASK_MIN")
            .ok()
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(0);
        (var("SLURM_ARRAY_TASK_ID")?.saturating_sub(min), var("SLURM_ARRAY_TASK_COUNT")?)
    } else {
        let parsed = arg
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        parsed
            .ok_or_else(|| usage(format!("--shard {arg:?}: expected I/N (e.g. 0/4) or `slurm`")))?
    };
    if count == 0 || index >= count {
        return Err(usage(format!("--shard {index}/{count}: need 0 <= I < N")));
    }
    Ok(Shard { index, count })
}

/// The results folder of `study` under these arguments: `--out`, else the study's
/// `[output] dir` or results/<name>, with `-shard-I-of-N` for a shard.
fn results_dir(args: &RunArgs, study: &Study, shard: Shard) -> PathBuf {
    if let Some(out) = &args.out {
        return out.clone();
    }
    let base = default_dir(study);
    if shard.is_whole() {
        base
    } else {
        PathBuf::from(format!("{}-shard-{}-of-{}", base.display(), shard.index, shard.count))
    }
}

/// Refuses `dir`, the folder results are to be written to (`from_out`: named by
/// `--out`), when something other than a folder is there (a file, a link to a file or
/// to nothing), before anything is written: said once, in words, not as the error of
/// the folder's creation.
pub(crate) fn results_folder(dir: &Path, from_out: bool) -> Result<()> {
    let what = if from_out {
        format!("--out {}", dir.display())
    } else {
        format!("the results folder {}", dir.display())
    };
    let Ok(meta) = std::fs::symlink_metadata(dir) else { return Ok(()) };
    if meta.is_dir() {
        return Ok(());
    }
    if !meta.file_type().is_symlink() {
        return Err(usage(format!("{what} is a file, not a folder: give a folder's path")));
    }
    let target = std::fs::read_link(dir).map(|t| t.display().to_string()).unwrap_or_default();
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(usage(format!(
            "{what} is a link to a file ({target}), not a folder: give a folder's path"
        ))),
        Err(_) => Err(usage(format!(
            "{what} is a link to nothing ({target} does not exist), not a folder: remove the link or give another path"
        ))),
    }
}

/// What `--resume` found in the results folder.
enum Earlier {
    /// Nothing to resume: no manifest.
    Nothing,
    /// A run marked complete with every part whole: nothing to compute.
    Complete,
    /// A run to finish: its manifest, its damaged parts dropped, and the parts it
    /// keeps.
    Unfinished(Box<Manifest>, Kept),
}

/// The parts a resumed run keeps, per phase that has parts to compute: `(phase,
/// parts kept, parts in all)`.
struct Kept(Vec<(Phase, usize, usize)>);

impl Kept {
    /// The parts `m` (damaged ones dropped) keeps of the chunks its slices are cut
    /// into (its chunk size): configurations and sensitivity evaluations each, and
    /// with `[robust]` cases kept, a cases part per chunk of configurations.
    fn of(m: &Manifest) -> Self {
        let mut kept = Vec::new();
        for phase in Phase::ALL {
            let Some(parts) = m.phase(phase) else { continue };
            let missing = parts.missing_chunks(m.chunk_size.max(1)).len();
            kept.push((phase, parts.parts.len(), parts.parts.len() + missing));
            if let (Phase::Configs, Some(cases)) = (phase, &m.cases) {
                kept.push((Phase::Cases, cases.parts.len(), parts.parts.len() + missing));
            }
        }
        Self(kept)
    }

    /// What was kept and what computed since, by the parts `m` lists now: `kept 2 of
    /// 5 parts, computed 3`, per phase (named) where there are several.
    fn note(&self, m: &Manifest) -> String {
        let several = self.0.len() > 1;
        let phases: Vec<String> = self
            .0
            .iter()
            .map(|&(phase, kept, all)| {
                let now = m.phase(phase).map_or(0, |p| p.parts.len());
                let parts = if all == 1 { "part" } else { "parts" };
                let what =
                    format!("kept {kept} of {all} {parts}, computed {}", now.saturating_sub(kept));
                if several { format!("{}: {what}", phase.noun()) } else { what }
            })
            .collect();
        phases.join("; ")
    }
}

/// The earlier run in `dir` to resume, its damaged parts dropped (each named on
/// stderr), or that there is none, or that it is complete (every part, table and
/// the summary whole; one that is not is named on stderr and written again).
fn resumable(
    dir: &std::path::Path,
    study: &Study,
    shard: Shard,
    chunk: Option<u64>,
) -> Result<Earlier> {
    if !dir.join(results::layout::MANIFEST).exists() {
        eprintln!("note: nothing to resume in {}; starting the run", dir.display());
        return Ok(Earlier::Nothing);
    }
    let mut m = Manifest::read(dir)?;
    let what = dir.display().to_string();
    if m.shard != shard {
        bail!(
            "{what} holds shard {} of {}, not {shard}: give each shard a results folder of its own (--out)",
            m.shard,
            m.study
        );
    }
    check_compatible(&m, &study.hash(), &Numbers::this_build(), &what)
        .map_err(|e| anyhow::anyhow!("{e:#}; use --force to start over"))?;
    let damaged = drop_damaged(dir, &mut m);
    // The tables and the summary are written by the finish: one that is not whole is
    // written again by finishing again (only those a ranked folder lists: an
    // unranked one is finished anyway).
    let files = if m.ranked { results::store::damaged_files(dir, &m) } else { Vec::new() };
    // Complete, unless its summary is of another format (it is written again).
    let current = results::summary::Summary::read(dir).is_ok();
    if m.complete && damaged.is_empty() && files.is_empty() && current {
        return Ok(Earlier::Complete);
    }
    for e in &files {
        eprintln!("note: {e}; finishing again, which writes it anew");
    }
    if let Some(c) = chunk.filter(|&c| c != m.chunk_size) {
        eprintln!(
            "note: --chunk-size {c} ignored: a resumed run keeps the chunk size it started with ({})",
            m.chunk_size
        );
    }
    for note in damaged {
        eprintln!("note: {note}");
    }
    (m.ranked, m.complete) = (false, false);
    let kept = Kept::of(&m);
    Ok(Earlier::Unfinished(Box::new(m), kept))
}

/// The study of `args` and the file's text: read as `--allow-implausible` says; but
/// with `--resume`, a study refused only for values outside what any roller has is
/// read as the run it resumes read it, when that run (the manifest of the results
/// folder) is of this very study: it was accepted when the run started.
fn load(args: &RunArgs, shard: Shard) -> Result<(Study, String)> {
    match Study::load_with_text(&args.study, &args.read.options()) {
        Err(e) if args.resume && e.is_implausible() => {
            let (study, text) =
                Study::load_with_text(&args.study, &LoadOptions::ALLOW_IMPLAUSIBLE)?;
            let dir = results_dir(args, &study, shard);
            if !Manifest::read(&dir).is_ok_and(|m| m.study_hash == study.hash()) {
                return Err(e.into());
            }
            eprintln!(
                "note: {} resumes a run that allowed values outside what any roller has (--allow-implausible)",
                dir.display()
            );
            Ok((study, text))
        }
        loaded => Ok(loaded?),
    }
}

/// The command that resumes this run.
fn resume_command(args: &RunArgs) -> String {
    let mut cmd = format!("cabsweep run {} --resume", args.study.display());
    if args.read.allow_implausible {
        cmd.push_str(" --allow-implausible");
    }
    if let Some(s) = &args.shard {
        cmd.push_str(&format!(" --shard {s}"));
    }
    if let Some(o) = &args.out {
        cmd.push_str(&format!(" --out {}", o.display()));
    }
    cmd
}

/// Runs `cabsweep run`.
pub fn run(args: &RunArgs) -> Result<Outcome> {
    let shard = shard_of(args.shard.as_deref())?;
    let (study, study_toml) = load(args, shard)?;
    for w in &study.warnings {
        eprintln!("warning: {}: {w}", args.study.display());
    }
    // The measured files, read and checked before anything is written.
    let measured = crate::measurements::read_all(&args.study, &study)?;
    if !measured.is_empty() && !shard.is_whole() {
        bail!(
            "{} has measurements: their comparison and its [calibrate] fit run once, unsharded (`cabsweep run {0}` writes fitted.toml); to shard the sweep, add fitted.toml's lines to the [model.params] of a study without [[measurement]] and [calibrate], and shard that",
            args.study.display()
        );
    }
    let dir = results_dir(args, &study, shard);
    results_folder(&dir, args.out.is_some())?;
    // Before anything is written: a signal from now on is the run's to handle.
    let resume = resume_command(args);
    let signals = crate::signals::Signals::install(resume.clone())?;
    let existing = if args.force {
        Existing::Replace
    } else if args.resume {
        Existing::Keep
    } else {
        Existing::Refuse("pass --resume to finish an interrupted run or --force to overwrite them")
    };
    let writer = ResultsWriter::create(&dir, existing, shard)?;
    let earlier = if args.resume {
        resumable(&dir, &study, shard, args.chunk_size)?
    } else {
        Earlier::Nothing
    };
    let (earlier, kept) = match earlier {
        Earlier::Complete => {
            eprintln!(
                "note: {} is complete: nothing to compute (`cabsweep rank {0}` shows its results; --force computes them again)",
                dir.display()
            );
            return Ok(Outcome::Success);
        }
        Earlier::Unfinished(m, kept) => (Some(*m), Some(kept)),
        Earlier::Nothing => (None, None),
    };
    let threads = args.threads.map_or(0, usize::from);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting worker threads")?;
    // The measurements first: with [calibrate], the rest runs on the fitted roller.
    let written = study.clone();
    let earlier_fit = earlier.as_ref().and_then(|m| m.fitted.as_ref());
    let (study, measured) =
        crate::measurements::compare(study, measured, &writer, &pool, args.quiet, earlier_fit)?;
    let plan = runner::sensitivity::plan(&study)?;
    let mut manifest = earlier.unwrap_or_else(|| {
        let chunk = args
            .chunk_size
            .unwrap_or_else(|| runner::driver::chunk_for(&study, runner::driver::DEFAULT_CHUNK));
        new_manifest(&written, study_toml, shard, chunk, plan.as_ref().map(|p| p.design.len()))
    });
    manifest.fitted = measured.as_ref().and_then(runner::calibrate::Outcome::fitted_by_name);
    writer.manifest(&manifest)?;
    let started = Instant::now();
    let bar = Bar::new(args.quiet);
    // Evaluations, as the bar counts them: a configuration's `[robust]` cases too.
    let weight = |p: Phase| if p == Phase::Configs { study.evaluations_per_config() } else { 1 };
    let count = |m: &Manifest, missing: bool| -> u64 {
        Phase::ALL
            .iter()
            .filter_map(|&p| m.phase(p).map(|parts| (p, parts)))
            .map(|(p, parts)| {
                let n = if missing { parts.len() - parts.rows() } else { parts.len() };
                n * weight(p)
            })
            .sum()
    };
    let total = count(&manifest, false);
    bar.start(total);
    bar.advance(total - count(&manifest, true));
    let driver = Driver { study: &study, pool: &pool, reporter: &bar, stop: signals.stop() };
    let mut progress = driver.run_phase(
        Phase::Configs,
        &Grid(&study),
        &Schema::configs(&study),
        &writer,
        &mut manifest,
    )?;
    if let (Progress::Done, Some(plan)) = (progress, &plan) {
        progress = driver.run_phase(
            Phase::Sensitivity,
            plan.design.as_ref(),
            &plan.schema,
            &writer,
            &mut manifest,
        )?;
    }
    bar.finish();
    if let Some(kept) = &kept {
        eprintln!("note: resumed {}: {}", dir.display(), kept.note(&manifest));
    }
    if signals.stop().load(Ordering::SeqCst) {
        progress = Progress::Stopped;
    }
    signals.finishing();
    manifest.compute.wall_time_s += started.elapsed().as_secs_f64();
    manifest.compute.threads = pool.current_num_threads();
    manifest.compute.host = host_name();
    writer.manifest(&manifest)?;
    if progress == Progress::Stopped {
        eprintln!(
            "stopped with {} of {total} evaluations done, all of them saved in {}; resume with:\n  {resume}",
            total - count(&manifest, true),
            dir.display(),
        );
        return Ok(Outcome::Interrupted);
    }

    let (configs, sensitivity) =
        (sources(&dir, &manifest, Phase::Configs), sources(&dir, &manifest, Phase::Sensitivity));
    let c = &manifest.compute;
    let compute = results::summary::Compute {
        wall_time_s: c.wall_time_s,
        threads: c.threads,
        host: c.host.clone(),
        shards: Vec::new(),
        merge_wall_time_s: None,
    };
    let inputs = Inputs {
        configs: &configs,
        sensitivity: &sensitivity,
        compute,
        verify: args.verify.settings(),
        measured: measured.as_ref(),
    };
    let wall = manifest.compute.wall_time_s;
    let finished = finish(&study, &inputs, &writer, manifest, &pool)?;
    crate::report::finished(&study, &dir, &finished, wall);
    if let Some(a) = &finished.analysis {
        crate::report::sensitivity(&dir, a, &study.metric_label(study.rank.by));
    }
    let mut plots = Default::default();
    if !shard.is_whole() {
        if study.sensitivity.is_some() {
            eprintln!(
                "note: the sensitivity analysis needs every shard: `cabsweep merge` computes it"
            );
        }
    } else {
        plots = crate::report::draw(&writer, &study, !args.no_plots, !args.no_report, false)?;
    }
    let mut manifest = finished.manifest.clone();
    manifest.plots = plots;
    manifest.complete = true;
    writer.manifest(&manifest)?;
    Ok(Outcome::of(&finished))
}
