//! [`ResultsWriter`], the one way the tables, the summary and the manifest reach
//! the disk (plots are drawn into `plots/` by the runner while the writer, and so
//! the folder's lock, is held).
//!
//! It holds the folder's lock for as long as it lives. Each file is written under a
//! temporary name (unique to the process), synced, and renamed when complete, as
//! soon as its content is ready: a failure later in the run loses nothing already
//! written and never leaves a half-written file under a final name.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::layout::{LOCK, MANIFEST, PLOTS, Phase, entries};
use crate::lock::FolderLock;
use crate::manifest::{Manifest, Shard};

/// What to do with results already in the folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to touch them (the default of `run` and `merge`); the message ends with
    /// this hint, the options that would (e.g. "pass --force to replace them").
    Refuse(&'static str),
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

/// Files in `dir` (a results folder, or one that is to be) that cabsweep did not
/// write ([`crate::layout::is_ours`]), as paths relative to it; at most `max`.
pub fn foreign_files(dir: &Path, max: usize) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let list = |d: &Path| -> Result<Vec<(String, bool)>> {
        if !d.is_dir() {
            return Ok(Vec::new());
        }
        let mut v = Vec::new();
        for entry in std::fs::read_dir(d).map_err(|e| Error::io("listing", d, e))? {
            let entry = entry.map_err(|e| Error::io("listing", d, e))?;
            let is_dir = entry.file_type().map_err(|e| Error::io("listing", d, e))?.is_dir();
            v.push((entry.file_name().to_string_lossy().into_owned(), is_dir));
        }
        v.sort();
        Ok(v)
    };
    let subs: Vec<&str> = Phase::EVERY.iter().map(|p| p.dir()).chain([PLOTS]).collect();
    for (name, is_dir) in list(dir)? {
        if is_dir && subs.contains(&name.as_str()) {
            for (inner, inner_dir) in list(&dir.join(&name))? {
                if inner_dir || !crate::layout::is_ours(&name, &inner) {
                    out.push(format!("{name}/{inner}"));
                }
            }
        } else if is_dir || !crate::layout::is_ours("", &name) {
            out.push(name);
        }
        if out.len() >= max {
            out.truncate(max);
            break;
        }
    }
    Ok(out)
}

/// Removes the files of `dir` that cabsweep writes: with `all`, every one of them
/// (`--force`), else only the temporary files of a killed run; then the folders of
/// parts and plots left empty. Another's files stay where they are.
fn remove_ours(dir: &Path, all: bool) -> Result<()> {
    let remove = |sub: &str, d: &Path| -> Result<()> {
        if !d.is_dir() {
            return Ok(());
        }
        for entry in std::fs::read_dir(d).map_err(|e| Error::io("listing", d, e))? {
            let entry = entry.map_err(|e| Error::io("listing", d, e))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let path = entry.path();
            let ours = crate::layout::is_ours(sub, &name) && name != LOCK;
            let temporary = ours && name.starts_with('.');
            if path.is_file() && (temporary || (all && ours)) {
                std::fs::remove_file(&path).map_err(|e| Error::io("removing", &path, e))?;
            }
        }
        Ok(())
    };
    remove("", dir)?;
    for sub in Phase::EVERY.iter().map(|p| p.dir()).chain([PLOTS]) {
        let d = dir.join(sub);
        remove(sub, &d)?;
        if all && d.is_dir() && std::fs::read_dir(&d).is_ok_and(|mut e| e.next().is_none()) {
            std::fs::remove_dir(&d).map_err(|e| Error::io("removing", &d, e))?;
        }
    }
    Ok(())
}

impl ResultsWriter {
    /// Locks `dir` (creating it) and prepares it for the results of `shard`, dealing
    /// with earlier results as `existing` says. Only a folder of cabsweep's own is
    /// written: one that holds a manifest, or nothing but files cabsweep writes; a
    /// folder with another's files and no manifest is refused before anything is
    /// written into it (no lock file either). `--force` removes only the files
    /// cabsweep writes, and never the results of another shard of a sharded run:
    /// each shard needs a folder of its own.
    pub fn create(dir: &Path, existing: Existing, shard: Shard) -> Result<Self> {
        let has_manifest = dir.join(MANIFEST).exists();
        if !has_manifest {
            let foreign = foreign_files(dir, 6)?;
            if !foreign.is_empty() {
                return Err(Error::Refused(format!(
                    "{} holds files that cabsweep did not write ({}{}) and no cabsweep manifest; cabsweep writes only into a folder of its own results: choose another folder",
                    dir.display(),
                    foreign[..foreign.len().min(5)].join(", "),
                    if foreign.len() > 5 { ", ..." } else { "" }
                )));
            }
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::io("creating", dir, e))?;
        let lock = FolderLock::acquire(dir)?;
        let found: Vec<&str> = entries().into_iter().filter(|f| dir.join(f).exists()).collect();
        if !found.is_empty() {
            match existing {
                Existing::Keep => {}
                Existing::Refuse(hint) => {
                    return Err(Error::Refused(format!(
                        "{} already holds results ({}); {hint}",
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
                        Err(e) if !shard.is_whole() && has_manifest => {
                            return Err(Error::Refused(format!(
                                "{} holds results whose manifest cannot be read ({e}); a shard does not remove them with --force: remove them by hand or choose another folder",
                                dir.display()
                            )));
                        }
                        _ => {}
                    }
                    remove_ours(dir, true)?;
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
        remove_ours(dir, false)?;
        Ok(Self { dir: dir.to_owned(), _lock: lock })
    }

    /// The folder written to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes `name` [`atomically`]; the digest of what was written.
    fn atomically(
        &self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> WriteResult,
    ) -> Result<String> {
        atomically(&self.dir.join(name), write)
    }

    /// Writes a text file (the report).
    pub fn text(&self, name: &str, text: &str) -> Result<PathBuf> {
        let path = self.dir.join(name);
        text_atomically(&path, text)?;
        Ok(path)
    }

    /// Writes a table as Parquet ([`write_parquet`]); the digest of its bytes, for
    /// the manifest.
    pub fn parquet(&self, name: &str, df: &mut DataFrame) -> Result<String> {
        self.atomically(name, |f| Ok(write_parquet(f, df)?))
    }

    /// Writes part `file` of `phase`, creating the phase's folder when needed; the
    /// digest of its bytes, for the manifest.
    pub fn part(&self, phase: Phase, file: &str, df: &mut DataFrame) -> Result<String> {
        let folder = self.dir.join(phase.dir());
        std::fs::create_dir_all(&folder).map_err(|e| Error::io("creating", &folder, e))?;
        self.parquet(&format!("{}/{file}", phase.dir()), df)
    }

    /// Copies part `from` of another folder as part `file` of `phase`, its bytes
    /// checked against its digest on the way (a damaged part is refused).
    pub fn copy_part(&self, phase: Phase, from: &crate::store::Source, file: &str) -> Result<()> {
        let folder = self.dir.join(phase.dir());
        std::fs::create_dir_all(&folder).map_err(|e| Error::io("creating", &folder, e))?;
        let path = &from.path;
        let mut src = File::open(path).map_err(|e| Error::io("opening", path, e))?;
        let written = self.atomically(&format!("{}/{file}", phase.dir()), |f| {
            std::io::copy(&mut src, f)?;
            Ok(())
        })?;
        if written != from.part.digest {
            let dst = self.dir.join(phase.dir()).join(file);
            let _ = std::fs::remove_file(&dst);
            return Err(Error::damaged(
                path,
                format!(
                    "its content changed since it was written (digest {written}, the manifest says {})",
                    from.part.digest
                ),
            ));
        }
        Ok(())
    }

    /// Writes the manifest.
    pub fn manifest(&self, m: &Manifest) -> Result<()> {
        manifest_atomically(&self.dir, m)
    }

    /// Writes the summary; the digest of its bytes, for the manifest (every read of
    /// it is checked against it: [`crate::summary::Summary::read`]).
    pub fn summary(&self, s: &crate::summary::Summary) -> Result<String> {
        self.json(crate::layout::SUMMARY, s)
    }

    /// Writes `value` as pretty-printed JSON; the digest of its bytes.
    fn json(&self, name: &str, value: &impl Serialize) -> Result<String> {
        self.atomically(name, |f| {
            serde_json::to_writer_pretty(&mut *f, value)?;
            f.write_all(b"\n")?;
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

/// Writes `m` as the manifest of results folder `dir` [`atomically`]: for a caller
/// that holds the folder's lock without a writer (`cabsweep plot`).
pub fn manifest_atomically(dir: &Path, m: &Manifest) -> Result<()> {
    atomically(&dir.join(MANIFEST), |f| {
        serde_json::to_writer_pretty(&mut *f, m)?;
        f.write_all(b"\n")?;
        Ok(())
    })?;
    Ok(())
}

/// Writes `text` to `path` [`atomically`].
pub fn text_atomically(path: &Path, text: &str) -> Result<()> {
    atomically(path, |f| Ok(f.write_all(text.as_bytes())?))?;
    Ok(())
}

/// A writer that passes every byte on and digests them ([`crate::store::digest`]).
struct Digesting<W: Write> {
    inner: W,
    state: xxhash_rust::xxh3::Xxh3,
}

impl<W: Write> Write for Digesting<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.state.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `path` as [`ResultsWriter`] writes every file: under a temporary name
/// (unique to the process), buffered, synced, then renamed, the folder's entry
/// synced too; returns the digest of the bytes written. For a file written into a
/// folder whose lock the caller holds without a writer (`cabsweep report`).
pub fn atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> WriteResult,
) -> Result<String> {
    let file_name = path.file_name().unwrap_or_default().display().to_string();
    let tmp = path.with_file_name(crate::layout::partial_name(&file_name));
    let file = File::create(&tmp).map_err(|e| Error::io("creating", &tmp, e))?;
    let mut out = Digesting {
        inner: BufWriter::with_capacity(1 << 20, file),
        state: xxhash_rust::xxh3::Xxh3::new(),
    };
    let written = write(&mut out).and_then(|()| Ok(out.flush()?));
    written.map_err(|source| Error::Write { path: tmp.clone(), source })?;
    let digest = format!("{:016x}", out.state.digest());
    let file = out.inner.into_inner().map_err(|e| Error::io("writing", &tmp, e.into_error()))?;
    file.sync_all().map_err(|e| Error::io("syncing", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io("renaming into place", &tmp, e))?;
    // The rename itself reaches the disk with the folder's entry.
    if let Some(parent) = path.parent() {
        File::open(parent)
            .and_then(|d| d.sync_all())
            .map_err(|e| Error::io("syncing", parent, e))?;
    }
    Ok(digest)
}

/// What a function that writes a file's content returns: any error, which
/// [`atomically`] reports as [`Error::Write`] of the file.
pub type WriteResult = std::result::Result<(), Box<dyn std::error::Error + Send + Sync>>;
