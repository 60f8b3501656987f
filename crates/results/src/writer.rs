//! [`ResultsWriter`], the one way the tables, the summary and the manifest reach
//! the disk (plots are drawn into `plots/` by the runner while the writer, and so
//! the folder's lock, is held).
//!
//! It holds the folder's lock for as long as it lives. Each file is written under a
//! temporary name (unique to the process), synced, and renamed when complete, as
//! soon as its content is ready: a failure later in the run loses nothing already
//! written and never leaves a half-written file under a final name.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::layout::{MANIFEST, Phase, entries};
use crate::lock::FolderLock;
use crate::manifest::{Manifest, Shard};

/// What to do with results already in the folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to touch them (the default of `run`).
    Refuse,
    /// Remove them first (`--force`), unless they are another shard's.
    Replace,
    /// Keep them (`--resume`).
    Keep,
}

/// Writes the files of one results folder, each atomically, holding its lock.
#[derive(Debug)]
pub struct ResultsWriter {
    dir: PathBuf,
    _lock: FolderLock,
}

impl ResultsWriter {
    /// Locks `dir` (creating it) and prepares it for the results of `shard`, dealing
    /// with earlier results as `existing` says. `--force` never removes the results
    /// of another shard of a sharded run: each shard needs a folder of its own.
    pub fn create(dir: &Path, existing: Existing, shard: Shard) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io("creating", dir, e))?;
        let lock = FolderLock::acquire(dir)?;
        let found: Vec<&str> = entries().into_iter().filter(|f| dir.join(f).exists()).collect();
        if !found.is_empty() {
            match existing {
                Existing::Keep => {}
                Existing::Refuse => {
                    return Err(Error::Refused(format!(
                        "{} already holds results ({}); pass --resume to finish an interrupted run or --force to overwrite them",
                        dir.display(),
                        found.join(", ")
                    )));
                }
                Existing::Replace => {
                    match Manifest::read(dir) {
                        Ok(m) if m.shard != shard && !m.shard.is_whole() => {
                            return Err(Error::Refused(format!(
                                "{} holds shard {} of {}; --force would remove it: give shard {shard} a folder of its own",
                                dir.display(),
                                m.shard,
                                m.study
                            )));
                        }
                        Err(e) if !shard.is_whole() && dir.join(MANIFEST).exists() => {
                            return Err(Error::Refused(format!(
                                "{} holds results whose manifest cannot be read ({e}); a shard does not remove them with --force: remove them by hand or choose another folder",
                                dir.display()
                            )));
                        }
                        _ => {}
                    }
                    for f in found {
                        let p = dir.join(f);
                        let r = if p.is_dir() {
                            std::fs::remove_dir_all(&p)
                        } else {
                            std::fs::remove_file(&p)
                        };
                        r.map_err(|e| Error::io("removing", &p, e))?;
                    }
                }
            }
        }
        for phase in Phase::ALL {
            let parts = dir.join(phase.dir());
            if phase == Phase::Configs || parts.exists() {
                std::fs::create_dir_all(&parts).map_err(|e| Error::io("creating", &parts, e))?;
            }
        }
        // Files a killed run was writing: never listed, never complete. The lock says
        // no other process is writing them.
        for d in std::iter::once(dir.to_owned()).chain(Phase::ALL.map(|p| dir.join(p.dir()))) {
            if !d.is_dir() {
                continue;
            }
            for entry in std::fs::read_dir(&d).map_err(|e| Error::io("listing", &d, e))? {
                let path = entry.map_err(|e| Error::io("listing", &d, e))?.path();
                if path.extension().is_some_and(|e| e == "partial") {
                    std::fs::remove_file(&path).map_err(|e| Error::io("removing", &path, e))?;
                }
            }
        }
        Ok(Self { dir: dir.to_owned(), _lock: lock })
    }

    /// The folder written to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn atomically(&self, name: &str, write: impl FnOnce(&File) -> WriteResult) -> Result<PathBuf> {
        let path = self.dir.join(name);
        atomically(&path, write)?;
        Ok(path)
    }

    /// Writes a text file (the report).
    pub fn text(&self, name: &str, text: &str) -> Result<PathBuf> {
        let path = self.dir.join(name);
        text_atomically(&path, text)?;
        Ok(path)
    }

    /// Writes a table as Parquet ([`write_parquet`]).
    pub fn parquet(&self, name: &str, df: &mut DataFrame) -> Result<PathBuf> {
        self.atomically(name, |f| {
            let mut buf = BufWriter::with_capacity(1 << 20, f);
            write_parquet(&mut buf, df)?;
            buf.flush()?;
            Ok(())
        })
    }

    /// Writes part `file` of `phase`, creating the phase's folder when needed.
    pub fn part(&self, phase: Phase, file: &str, df: &mut DataFrame) -> Result<PathBuf> {
        let folder = self.dir.join(phase.dir());
        std::fs::create_dir_all(&folder).map_err(|e| Error::io("creating", &folder, e))?;
        self.parquet(&format!("{}/{file}", phase.dir()), df)
    }

    /// Copies the file `from` as part `file` of `phase`.
    pub fn copy_part(&self, phase: Phase, from: &Path, file: &str) -> Result<PathBuf> {
        let folder = self.dir.join(phase.dir());
        std::fs::create_dir_all(&folder).map_err(|e| Error::io("creating", &folder, e))?;
        let mut src = File::open(from).map_err(|e| Error::io("opening", from, e))?;
        self.atomically(&format!("{}/{file}", phase.dir()), |mut f| {
            std::io::copy(&mut src, &mut f)?;
            Ok(())
        })
    }

    /// Writes the manifest.
    pub fn manifest(&self, m: &Manifest) -> Result<PathBuf> {
        self.json(MANIFEST, m)
    }

    /// Writes the summary.
    pub fn summary(&self, s: &crate::summary::Summary) -> Result<PathBuf> {
        self.json(crate::layout::SUMMARY, s)
    }

    /// Writes `value` as pretty-printed JSON.
    fn json(&self, name: &str, value: &impl Serialize) -> Result<PathBuf> {
        self.atomically(name, |f| {
            let mut buf = BufWriter::new(f);
            serde_json::to_writer_pretty(&mut buf, value)?;
            buf.write_all(b"\n")?;
            buf.flush()?;
            Ok(())
        })
    }
}

/// Writes `df` as LZ4-compressed Parquet (LZ4_RAW: read by polars, pandas with
/// pyarrow, DuckDB), one row group per chunk of `df`, with min, max and null-count
/// statistics (for readers' predicate pushdown). Numbers and Booleans are written
/// plain: polars' own writer tries a dictionary for every number column and, to decide,
/// estimates the column's distinct values, which for these floats (all distinct) cost
/// as much as the rest of the encoding and never pays. Strings (`status`,
/// `violations`, the modes' coordinates: a few distinct values) keep the dictionary.
/// LZ4 encodes several times faster than zstd, and these floats compress little
/// either way (a 388 311-configuration grid: 208 MB against 185 MB).
pub fn write_parquet(
    w: impl std::io::Write,
    df: &mut DataFrame,
) -> Result<(), polars::prelude::PolarsError> {
    use polars::prelude::{CompatLevel, SchemaExt as _};
    use polars_parquet::write::{
        CompressionOptions, Encoding, FileWriter, StatisticsOptions, Version, WriteOptions,
        get_dtype_encoding, row_group_iter, to_parquet_schema,
    };
    df.rechunk_mut();
    let level = CompatLevel::newest();
    let schema = df.schema().to_arrow(level);
    let encodings: Vec<Vec<Encoding>> = schema
        .iter_values()
        .map(|f| {
            if f.dtype.is_numeric() || f.dtype == polars_arrow::datatypes::ArrowDataType::Boolean {
                vec![Encoding::Plain]
            } else {
                get_dtype_encoding(&f.dtype)
            }
        })
        .collect();
    let encodings = polars_buffer::Buffer::from(encodings);
    let options = WriteOptions {
        statistics: StatisticsOptions::default(),
        version: Version::V1,
        compression: CompressionOptions::Lz4Raw,
        data_page_size: None,
    };
    let parquet_schema = to_parquet_schema(&schema)?;
    let fields = parquet_schema.fields().to_vec();
    let mut file = FileWriter::new_with_parquet_schema(w, schema, parquet_schema, options);
    for batch in df.iter_chunks(level, false) {
        let rows = batch.len() as u64;
        file.write(rows, row_group_iter(batch, encodings.clone(), fields.clone(), options))?;
    }
    file.end(None)?;
    Ok(())
}

/// Writes `text` to `path` [`atomically`].
pub fn text_atomically(path: &Path, text: &str) -> Result<()> {
    atomically(path, |mut f| Ok(f.write_all(text.as_bytes())?))
}

/// Writes `path` as [`ResultsWriter`] writes every file: under a temporary name
/// (unique to the process), synced, then renamed, the folder's entry synced too. For
/// a file written into a folder whose lock the caller holds without a writer
/// (`cabsweep report`).
pub fn atomically(path: &Path, write: impl FnOnce(&File) -> WriteResult) -> Result<()> {
    let file_name = path.file_name().unwrap_or_default().display().to_string();
    let tmp = path.with_file_name(format!(".{file_name}.{}.partial", std::process::id()));
    let file = File::create(&tmp).map_err(|e| Error::io("creating", &tmp, e))?;
    write(&file).map_err(|source| Error::Write { path: tmp.clone(), source })?;
    file.sync_all().map_err(|e| Error::io("syncing", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io("renaming into place", &tmp, e))?;
    // The rename itself reaches the disk with the folder's entry.
    if let Some(parent) = path.parent() {
        File::open(parent)
            .and_then(|d| d.sync_all())
            .map_err(|e| Error::io("syncing", parent, e))?;
    }
    Ok(())
}

/// What a function that writes a file's content returns: any error, which
/// [`atomically`] reports as [`Error::Write`] of the file.
pub type WriteResult = std::result::Result<(), Box<dyn std::error::Error + Send + Sync>>;
