//! The parts of a phase: where they are, whether they are whole, and lazy scans of
//! them, in the order of their ids (possibly across the folders of several shards).

use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use polars::prelude::{
    DataFrame, LazyFrame, ParquetReader, PlRefPath, ScanArgsParquet, SerReader, UnionArgs, concat,
};

use crate::layout::Phase;
use crate::manifest::{Manifest, Part};

/// A finished part and the file that holds it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Source {
    /// The Parquet file.
    pub path: PathBuf,
    /// What the manifest says of it.
    pub part: Part,
}

/// Where part `part` of `phase` of results folder `dir` lives.
pub fn part_path(dir: &Path, phase: Phase, part: &Part) -> PathBuf {
    dir.join(phase.dir()).join(&part.file)
}

/// The parts of `phase` listed by `m`, the manifest of `dir`, in id order.
pub fn sources(dir: &Path, m: &Manifest, phase: Phase) -> Vec<Source> {
    m.phase(phase).map_or_else(Vec::new, |p| part_sources(dir, phase, &p.parts))
}

/// The `parts` of `phase` in results folder `dir`.
pub fn part_sources(dir: &Path, phase: Phase, parts: &[Part]) -> Vec<Source> {
    parts
        .iter()
        .map(|part| Source { path: part_path(dir, phase, part), part: part.clone() })
        .collect()
}

/// Reads a Parquet file, only `columns` when given.
pub fn read_part(path: &Path, columns: Option<Vec<String>>) -> Result<DataFrame> {
    let f = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    ParquetReader::new(f)
        .with_columns(columns)
        .finish()
        .with_context(|| format!("reading {}", path.display()))
}

/// Checks that a part of `phase` is whole: readable to the end, with the rows and
/// ids the manifest says. The reason it is not, otherwise.
pub fn verify(source: &Source, phase: Phase) -> std::result::Result<(), String> {
    let (path, part) = (&source.path, &source.part);
    // Every column is decoded, so damage anywhere in the file is found here.
    let df = read_part(path, None).map_err(|e| format!("{e:#}"))?;
    let ids = df
        .column(phase.id_column())
        .and_then(|c| c.u64().cloned())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let (first, last) = (ids.get(0), ids.get(ids.len().saturating_sub(1)));
    if ids.len() as u64 != part.rows || first != Some(part.first_id) || last != Some(part.last_id) {
        return Err(format!(
            "{}: {} rows, ids {first:?}..{last:?}; expected {} rows, ids {}..{}",
            path.display(),
            ids.len(),
            part.rows,
            part.first_id,
            part.last_id
        ));
    }
    Ok(())
}

/// Checks that `sources` (in id order) hold every evaluation of `range` exactly
/// once; `what` names them in the message, e.g. "configurations".
pub fn check_tiling(sources: &[Source], range: std::ops::Range<u64>, what: &str) -> Result<()> {
    let mut next = range.start;
    for s in sources {
        let (a, b) = (s.part.first_id, s.part.last_id + 1);
        if a > next {
            bail!("{what} {next}..{a} are missing");
        }
        if a < next {
            bail!("{what} {a}..{} are covered twice ({})", next.min(b), s.path.display());
        }
        next = b;
    }
    if next != range.end {
        bail!("{what} {next}..{} are missing", range.end);
    }
    Ok(())
}

/// A lazy scan of the configurations of a complete results folder, in id order.
pub fn scan(dir: &Path) -> Result<LazyFrame> {
    let m = Manifest::read_complete(dir)?;
    scan_sources(&sources(dir, &m, Phase::Configs))
        .with_context(|| format!("reading the configurations of {}", dir.display()))
}

/// The `sources` as one lazy frame.
pub fn scan_sources(sources: &[Source]) -> Result<LazyFrame> {
    let lfs: Vec<LazyFrame> = sources
        .iter()
        .map(|s| {
            let pl = PlRefPath::try_from_path(&s.path)?;
            LazyFrame::scan_parquet(pl, ScanArgsParquet::default())
                .with_context(|| format!("opening {}", s.path.display()))
        })
        .collect::<Result<_>>()?;
    if lfs.is_empty() {
        bail!("no parts to read");
    }
    Ok(concat(lfs, UnionArgs::default())?)
}
