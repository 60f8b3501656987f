//! The configurations dataset of a results folder: Parquet parts under
//! `configs/`, listed by the manifest, written chunk by chunk as the sweep goes,
//! then ranked over the whole folder in a second, streaming pass.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use polars::prelude::{
    Column, DataFrame, LazyFrame, ParquetReader, PlRefPath, ScanArgsParquet, SerReader, UnionArgs,
    concat,
};
use solver_core::{Param, Params};
use study_spec::Study;

use crate::columns::{MetricColumn, column_name, rank_column};
use crate::manifest::{Manifest, PARTS_DIR, Part};
use crate::output::ResultsWriter;
use crate::ranking::{order_indices, ranks_from_order};
use crate::sweep::Record;

/// Where part `part` of results folder `dir` lives.
pub fn part_path(dir: &Path, part: &Part) -> PathBuf {
    dir.join(PARTS_DIR).join(&part.file)
}

fn read_part(path: &Path, columns: Option<Vec<String>>) -> Result<DataFrame> {
    let f = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    ParquetReader::new(f)
        .with_columns(columns)
        .finish()
        .with_context(|| format!("reading {}", path.display()))
}

/// Checks that part `part` of `dir` is whole: readable to the end, with the rows and
/// config_ids the manifest says. The reason it is not, otherwise.
pub fn verify_part(dir: &Path, part: &Part) -> std::result::Result<(), String> {
    let path = part_path(dir, part);
    // Every column is decoded, so damage anywhere in the file is found here.
    let df = read_part(&path, None).map_err(|e| format!("{e:#}"))?;
    let ids = df.column("config_id").and_then(|c| c.u64().cloned()).map_err(|e| e.to_string())?;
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

/// A lazy scan of every part of a complete results folder, in config_id order.
pub fn scan(dir: &Path) -> Result<LazyFrame> {
    let m = Manifest::read_complete(dir)?;
    scan_parts(dir, &m.parts)
}

/// The `parts` of the results folder `dir` as one lazy frame.
pub fn scan_parts(dir: &Path, parts: &[Part]) -> Result<LazyFrame> {
    let lfs: Vec<LazyFrame> = parts
        .iter()
        .map(|p| {
            let path = part_path(dir, p);
            let pl = PlRefPath::try_from_path(&path)?;
            LazyFrame::scan_parquet(pl, ScanArgsParquet::default())
                .with_context(|| format!("opening {}", path.display()))
        })
        .collect::<Result<_>>()?;
    if lfs.is_empty() {
        bail!("{} lists no parts", dir.display());
    }
    Ok(concat(lfs, UnionArgs::default())?)
}

/// What the ranking pass found, for the summary and the curves.
pub struct Ranked {
    /// The parts written, in order.
    pub parts: Vec<Part>,
    /// Configurations in all.
    pub rows: u64,
    /// Failed configurations in all.
    pub failed: u64,
    /// The first failures (config_id, status).
    pub first_failures: Vec<(u64, String)>,
    /// Per drum point, the best configurations in rank order, as records.
    pub best: Vec<Vec<Record>>,
}

/// Ranks the configurations of `sources` (parts, in config_id order, possibly in
/// several folders) over all of them, and writes them with their `rank_*` columns into
/// the parts folder of `out`, one output part per source part. Keeps in memory only
/// the ranking metric of every configuration and one part at a time.
pub fn rank_into(
    study: &Study,
    columns: &[MetricColumn],
    sources: &[(PathBuf, Part)],
    out: &ResultsWriter,
    keep_best: usize,
    failures_listed: usize,
) -> Result<Ranked> {
    let ndrum = study.drum_tags.len();
    let metric_cols: Vec<String> =
        (0..ndrum).map(|d| column_name(study, study.rank.by, d)).collect();
    // Pass 1: the ranking metric of every configuration, and the failures.
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); ndrum];
    let (mut rows, mut failed, mut first_failures) = (0u64, 0u64, Vec::new());
    for (path, part) in sources {
        let mut want = vec!["config_id".to_owned(), "status".to_owned()];
        want.extend(metric_cols.iter().cloned());
        let df = read_part(path, Some(want))?;
        if df.height() as u64 != part.rows {
            bail!("{}: {} rows, the manifest says {}", path.display(), df.height(), part.rows);
        }
        let ids = df.column("config_id")?.u64()?.clone();
        let status = df.column("status")?.str()?.clone();
        for i in 0..df.height() {
            let s = status.get(i).unwrap_or("missing status");
            if s != "ok" {
                failed += 1;
                if first_failures.len() < failures_listed {
                    first_failures.push((ids.get(i).unwrap_or(u64::MAX), s.to_owned()));
                }
            }
        }
        for (d, name) in metric_cols.iter().enumerate() {
            let ca = df.column(name)?.f64()?;
            values[d].extend((0..ca.len()).map(|i| ca.get(i).unwrap_or(f64::NAN)));
        }
        rows += part.rows;
    }
    let mut rank_cols: Vec<Vec<u64>> = Vec::with_capacity(ndrum);
    let mut wanted: Vec<Vec<usize>> = Vec::with_capacity(ndrum);
    for v in &values {
        let order = order_indices(v, study.rank.order);
        wanted.push(order.iter().copied().take(keep_best).collect());
        rank_cols.push(ranks_from_order(&order));
    }
    drop(values);
    let mut best_rows: BTreeMap<usize, Record> = BTreeMap::new();
    let needed: std::collections::BTreeSet<usize> = wanted.iter().flatten().copied().collect();

    // Pass 2: each part with its ranks, into the output folder.
    let mut parts = Vec::with_capacity(sources.len());
    let mut offset = 0usize;
    for (path, part) in sources {
        let mut df = read_part(path, None)?;
        let n = df.height();
        for d in 0..ndrum {
            let slice = rank_cols[d][offset..offset + n].to_vec();
            df.with_column(Column::new(rank_column(study, d).into(), slice))?;
        }
        for &i in needed.range(offset..offset + n) {
            best_rows.insert(i, record_from_row(study, columns, &df, i - offset)?);
        }
        out.part(&part.file, &mut df)?;
        parts.push(part.clone());
        offset += n;
    }
    let best = wanted.iter().map(|w| w.iter().map(|i| best_rows[i].clone()).collect()).collect();
    Ok(Ranked { parts, rows, failed, first_failures, best })
}

/// The record of row `row` of a configurations table (without modes).
pub fn record_from_row(
    study: &Study,
    columns: &[MetricColumn],
    df: &DataFrame,
    row: usize,
) -> Result<Record> {
    let f = |name: &str| -> Result<Option<f64>> { Ok(df.column(name)?.f64()?.get(row)) };
    let mut params = Params::REFERENCE;
    for p in Param::ALL {
        params.set(p, f(p.name())?.unwrap_or(f64::NAN));
    }
    Ok(Record {
        id: df.column("config_id")?.u64()?.get(row).unwrap_or(u64::MAX),
        axis_values: study
            .axes
            .iter()
            .map(|a| f(&a.name).map(|v| v.unwrap_or(f64::NAN)))
            .collect::<Result<_>>()?,
        params,
        status: df.column("status")?.str()?.get(row).unwrap_or("").to_owned(),
        modes: Vec::new(),
        values: columns.iter().map(|c| f(&c.name)).collect::<Result<_>>()?,
    })
}
