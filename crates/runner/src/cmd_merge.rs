//! `cabsweep merge`: join the shards of one study into one results folder.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use runner::dataset::{part_path, verify_part};
use runner::finish::finish;
use runner::manifest::{Manifest, Part, Shard};
use runner::output::{Existing, ResultsWriter};
use study_spec::Study;

use crate::Outcome;
use crate::cli::MergeArgs;
use crate::cmd_run::report;

/// Runs `cabsweep merge`.
pub fn run(args: &MergeArgs) -> Result<Outcome> {
    let started = Instant::now();
    let mut shards: Vec<(PathBuf, Manifest)> = Vec::new();
    for dir in &args.dirs {
        let m = Manifest::read_complete(dir)?;
        shards.push((dir.clone(), m));
    }
    let Some((first_dir, first)) = shards.first().cloned() else {
        bail!("no results folders given")
    };
    for (dir, m) in &shards {
        if m.study_hash != first.study_hash {
            bail!(
                "{} and {} come from different studies (study hash {} and {})",
                first_dir.display(),
                dir.display(),
                first.study_hash,
                m.study_hash
            );
        }
    }
    let study = Study::from_toml(
        &first.study_toml,
        &first_dir.join("manifest.json").display().to_string(),
    )?;
    // Together the shards must cover the grid exactly once.
    shards.sort_by_key(|(_, m)| m.shard.start);
    let mut next = 0u64;
    for (dir, m) in &shards {
        if m.shard.start != next {
            let what = if m.shard.start > next { "missing" } else { "covered twice" };
            bail!(
                "configurations {}..{} are {what} ({} starts at {})",
                next.min(m.shard.start),
                next.max(m.shard.start),
                dir.display(),
                m.shard.start
            );
        }
        next = m.shard.end;
    }
    if next != study.len() {
        bail!("configurations {next}..{} are missing: no shard covers them", study.len());
    }
    let mut sources: Vec<(PathBuf, Part)> = Vec::new();
    for (dir, m) in &shards {
        for p in &m.parts {
            verify_part(dir, p).map_err(|why| anyhow::anyhow!("damaged part: {why}"))?;
            sources.push((part_path(dir, p), p.clone()));
        }
    }
    let out = args.out.clone().unwrap_or_else(|| {
        study
            .output_dir
            .as_ref()
            .map_or_else(|| PathBuf::from("results").join(&study.name), PathBuf::from)
    });
    if shards.iter().any(|(d, _)| d.canonicalize().ok() == out.canonicalize().ok()) {
        bail!("--out {} is one of the shards; choose another folder", out.display());
    }
    let writer =
        ResultsWriter::create(&out, if args.force { Existing::Replace } else { Existing::Refuse })?;
    let manifest = Manifest::new(
        &study,
        first.study_toml.clone(),
        Shard::of(0, 1, study.len()),
        first.chunk_size,
    );
    let wall = started.elapsed().as_secs_f64();
    let finished = finish(&study, &sources, &writer, manifest, wall, 1, None).context("merging")?;
    println!("merged {} shards", shards.len());
    report(&study, &out, &finished, started.elapsed().as_secs_f64());
    Ok(if finished.ranked.failed > 0 { Outcome::FailedConfigs } else { Outcome::Success })
}
