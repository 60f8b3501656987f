//! `cabsweep merge`: join the shards of one study into one results folder.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use results::layout::{MANIFEST, Phase, default_dir};
use results::manifest::{Manifest, Shard};
use results::store::{Source, check_tiling, sources, verify};
use results::summary::{Compute, ShardCompute};
use results::writer::{Existing, ResultsWriter};
use runner::driver::{Numbers, check_compatible, new_manifest};
use runner::finish::{Inputs, finish};

use crate::Outcome;
use crate::cli::MergeArgs;

/// The parts of `phase` over every shard, checked to cover the phase exactly once
/// and to be whole.
fn phase_sources(shards: &[(PathBuf, Manifest)], phase: Phase, total: u64) -> Result<Vec<Source>> {
    // In shard order: slices of a small design can be empty, and several then start
    // at the same id.
    let mut slices: Vec<(&PathBuf, &Manifest)> = shards.iter().map(|(d, m)| (d, m)).collect();
    slices.sort_by_key(|(_, m)| m.shard.index);
    let mut next = 0u64;
    let mut out = Vec::new();
    for (dir, m) in slices {
        let Some(p) = m.phase(phase) else { bail!("{} has no {}", dir.display(), phase.noun()) };
        if p.start != next {
            let what = if p.start > next { "missing" } else { "covered twice" };
            bail!(
                "{} {}..{} are {what} ({} starts at {})",
                phase.noun(),
                next.min(p.start),
                next.max(p.start),
                dir.display(),
                p.start
            );
        }
        next = p.end;
        let parts = sources(dir, m, phase);
        check_tiling(&parts, p.start..p.end, phase.noun())
            .with_context(|| format!("in {}", dir.display()))?;
        for s in parts {
            verify(&s, phase).map_err(|why| {
                anyhow!(
                    "{why}; a merge does not compute a shard's parts: compute it again there with `cabsweep run STUDY --resume --shard {} --out {}`",
                    m.shard,
                    dir.display()
                )
            })?;
            out.push(s);
        }
    }
    if next != total {
        bail!("{} {next}..{total} are missing: no shard covers them", phase.noun());
    }
    Ok(out)
}

/// Runs `cabsweep merge`.
pub fn run(args: &MergeArgs) -> Result<Outcome> {
    let started = Instant::now();
    crate::signals::Signals::install_merge(
        args.out
            .as_ref()
            .map_or_else(|| "the study's results folder".to_owned(), |o| o.display().to_string()),
    )?;
    let mut shards: Vec<(PathBuf, Manifest)> = Vec::new();
    for dir in &args.dirs {
        shards.push((dir.clone(), Manifest::read_complete(dir)?));
    }
    let Some((first_dir, first)) = shards.first().cloned() else {
        bail!("no results folders given")
    };
    // Accepted when the shards' run started, --allow-implausible or not.
    let study = first.study_at(&first_dir.join(MANIFEST))?;
    let (numbers, hash) = (Numbers::of(&first), study.hash());
    for (dir, m) in &shards {
        let what = dir.display().to_string();
        check_compatible(m, &hash, &numbers, &what)?;
        if m.shard.count != first.shard.count {
            bail!(
                "{} is shard {} and {} is shard {}: shards of two different splits",
                first_dir.display(),
                first.shard,
                dir.display(),
                m.shard
            );
        }
    }
    let configs = phase_sources(&shards, Phase::Configs, study.len())?;
    let sensitivity = match &first.sensitivity {
        Some(p) => phase_sources(&shards, Phase::Sensitivity, p.evaluations)?,
        None => Vec::new(),
    };
    let cases = match &first.cases {
        Some(p) => phase_sources(&shards, Phase::Cases, p.evaluations)?,
        None => Vec::new(),
    };
    let out = args.out.clone().unwrap_or_else(|| default_dir(&study));
    crate::cmd_run::results_folder(&out, args.out.is_some())?;
    if shards.iter().any(|(d, _)| d.canonicalize().ok() == out.canonicalize().ok()) {
        bail!("--out {} is one of the shards; choose another folder", out.display());
    }
    let existing = if args.force {
        Existing::Replace
    } else {
        Existing::Refuse("pass --force to replace them, or --out another folder")
    };
    let writer = ResultsWriter::create(&out, existing, Shard::WHOLE)?;
    let mut manifest = new_manifest(
        &study,
        first.study_toml.clone(),
        Shard::WHOLE,
        first.chunk_size,
        first.sensitivity.as_ref().map(|p| p.evaluations),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.map_or(0, usize::from))
        .build()
        .context("starting worker threads")?;
    // The shards ran side by side: the longest of them is the wall time of the
    // computing; the merge's own time is recorded beside it.
    let longest = shards.iter().map(|(_, m)| m.compute.wall_time_s).fold(0.0, f64::max);
    let threads: usize = shards.iter().map(|(_, m)| m.compute.threads).sum();
    let per_shard: Vec<ShardCompute> = shards
        .iter()
        .map(|(d, m)| ShardCompute {
            shard: m.shard.to_string(),
            folder: d.display().to_string(),
            wall_time_s: m.compute.wall_time_s,
            threads: m.compute.threads,
            host: m.compute.host.clone(),
        })
        .collect();
    // The parts were computed by the shards' build, whichever build merges them.
    manifest.cabsweep_version = first.cabsweep_version.clone();
    manifest.numerics = first.numerics.clone();
    manifest.compute.wall_time_s = longest;
    manifest.compute.threads = threads;
    manifest.configs.parts = configs.iter().map(|s| s.part.clone()).collect();
    if let Some(p) = manifest.sensitivity.as_mut() {
        p.parts = sensitivity.iter().map(|s| s.part.clone()).collect();
    }
    if let Some(p) = manifest.cases.as_mut() {
        p.parts = cases.iter().map(|s| s.part.clone()).collect();
    }
    // The merged folder holds every part: the configurations are ranked into it, the
    // sensitivity evaluations and the cases copied.
    for (phase, sources) in [(Phase::Sensitivity, &sensitivity), (Phase::Cases, &cases)] {
        for s in sources {
            writer.copy_part(phase, s, &s.part.file)?;
        }
    }
    let compute = Compute {
        wall_time_s: longest,
        threads,
        host: manifest.compute.host.clone(),
        shards: per_shard,
        merge_wall_time_s: Some(started.elapsed().as_secs_f64()),
    };
    let inputs = Inputs {
        configs: &configs,
        sensitivity: &sensitivity,
        compute,
        verify: args.verify.settings(),
        measured: None,
    };
    let finished = finish(&study, &inputs, &writer, manifest, &pool).context("merging")?;
    if !args.quiet {
        println!("merged {} shards", shards.len());
        crate::report::finished(&study, &out, &finished, longest);
        if let Some(a) = &finished.analysis {
            crate::report::sensitivity(&out, a, &study.metric_label(study.rank.by));
        }
    }
    let plots = crate::report::draw(&writer, &study, !args.no_plots, !args.no_report, args.quiet)?;
    let mut manifest = finished.manifest.clone();
    manifest.plots = plots;
    manifest.complete = true;
    writer.manifest(&manifest)?;
    Ok(Outcome::of(&finished))
}
