//! The parts of a phase: where they are, whether they are whole, and reading them
//! as one table, in the order of their ids (possibly across the folders of several
//! shards). Every part is read through its digest: a file whose bytes are not
//! those the manifest records is a damaged part, whatever it would decode to.

use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::{DataFrame, ParquetReader, SerReader};

use crate::error::{Error, Result};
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

/// The content digest of a file's bytes, as the manifest records it: XXH3 (64 bits)
/// in 16 hexadecimal digits.
pub fn digest(bytes: &[u8]) -> String {
    format!("{:016x}", xxhash_rust::xxh3::xxh3_64(bytes))
}

/// Reads a Parquet file, only `columns` when given, without checking its content
/// (for a file of no manifest: one a test or a user wrote).
pub fn read_part(path: &Path, columns: Option<Vec<String>>) -> Result<DataFrame> {
    let f = File::open(path).map_err(|e| Error::io("opening", path, e))?;
    ParquetReader::new(f).with_columns(columns).finish().map_err(|e| Error::table(path, e))
}

/// The bytes of `path`, which must have digest `expected`; `what` makes the error of
/// other bytes ([`Error::damaged`] for a part, [`Error::damaged_file`] for another
/// file).
fn bytes_checked(path: &Path, expected: &str, what: fn(&Path, String) -> Error) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
    let found = digest(&bytes);
    if found != expected {
        return Err(what(path, changed(&found, expected)));
    }
    Ok(bytes)
}

/// Why a file of digest `found` is not the one written, of digest `expected`.
fn changed(found: &str, expected: &str) -> String {
    format!(
        "its content changed since it was written (digest {found}, the manifest says {expected})"
    )
}

/// Reads the Parquet part `path`, whose bytes must have digest `expected`, only
/// `columns` when given: a file of other bytes is a damaged part ([`Error::Damaged`]).
pub fn read_checked(
    path: &Path,
    expected: &str,
    columns: Option<Vec<String>>,
) -> Result<DataFrame> {
    let bytes = bytes_checked(path, expected, Error::damaged)?;
    parquet(path, bytes, columns)
}

/// Decodes the Parquet bytes of `path`, only `columns` when given.
fn parquet(path: &Path, bytes: Vec<u8>, columns: Option<Vec<String>>) -> Result<DataFrame> {
    ParquetReader::new(std::io::Cursor::new(bytes))
        .with_columns(columns)
        .finish()
        .map_err(|e| Error::table(path, e))
}

/// Reads part `source`, checked against its digest, only `columns` when given.
pub fn read_source(source: &Source, columns: Option<Vec<String>>) -> Result<DataFrame> {
    read_checked(&source.path, &source.part.digest, columns)
}

/// The digest manifest `m` of results folder `dir` records of file `name` (one of
/// [`crate::layout::DIGESTED`]); a manifest that records none is refused.
fn recorded<'a>(dir: &Path, m: &'a Manifest, name: &str) -> Result<&'a str> {
    m.tables.get(name).map(String::as_str).ok_or_else(|| Error::Manifest {
        path: dir.join(crate::layout::MANIFEST),
        what: format!("records no digest of {name}"),
    })
}

/// The bytes of file `name` of results folder `dir` (one of
/// [`crate::layout::DIGESTED`]), checked against the digest manifest `m` records:
/// other bytes, or none recorded, are refused ([`Error::DamagedFile`],
/// [`Error::Manifest`]).
pub fn read_file(dir: &Path, m: &Manifest, name: &str) -> Result<Vec<u8>> {
    let expected = recorded(dir, m, name)?;
    bytes_checked(&dir.join(name), expected, Error::damaged_file)
}

/// The bytes of figure `name` of the `plots/` of results folder `dir`, checked
/// against the digest manifest `m` records ([`Manifest::plots`]): other bytes, or
/// none recorded, are refused ([`Error::DamagedFile`], [`Error::Manifest`]).
pub fn read_plot(dir: &Path, m: &Manifest, name: &str) -> Result<Vec<u8>> {
    let Some(expected) = m.plots.get(name) else {
        return Err(Error::Manifest {
            path: dir.join(crate::layout::MANIFEST),
            what: format!("records no digest of {}/{name}", crate::layout::PLOTS),
        });
    };
    bytes_checked(&dir.join(crate::layout::PLOTS).join(name), expected, Error::damaged_file)
}

/// The digests of the figures `files` (paths in a `plots/` folder), by file name:
/// what the manifest records of them ([`Manifest::plots`]).
pub fn plot_digests(files: &[PathBuf]) -> Result<std::collections::BTreeMap<String, String>> {
    files
        .iter()
        .map(|path| {
            let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
            let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
            Ok((name, digest(&bytes)))
        })
        .collect()
}

/// Reads table `name` of results folder `dir` (one of [`crate::layout::TABLES`]),
/// checked against the digest manifest `m` records ([`read_file`]).
pub fn read_table(dir: &Path, m: &Manifest, name: &str) -> Result<DataFrame> {
    parquet(&dir.join(name), read_file(dir, m, name)?, None)
}

/// Checks the digest of the file at `path` (streamed: the memory does not depend on
/// its size); `what` makes the error of other bytes.
fn check_digest(path: &Path, expected: &str, what: fn(&Path, String) -> Error) -> Result<()> {
    let mut f = File::open(path).map_err(|e| Error::io("opening", path, e))?;
    let mut state = xxhash_rust::xxh3::Xxh3::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = std::io::Read::read(&mut f, &mut buf).map_err(|e| Error::io("reading", path, e))?;
        if n == 0 {
            break;
        }
        state.update(&buf[..n]);
    }
    let found = format!("{:016x}", state.digest());
    if found != expected {
        return Err(what(path, changed(&found, expected)));
    }
    Ok(())
}

/// What [`check_folder`] checked: the files by name and the parts by phase.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Checked {
    /// The files of [`crate::layout::DIGESTED`] the manifest lists, by name.
    pub files: Vec<String>,
    /// Per phase with parts, its folder and how many parts.
    pub parts: Vec<(Phase, usize)>,
    /// The figures of `plots/` the manifest lists.
    pub plots: usize,
}

impl std::fmt::Display for Checked {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts = self.parts.iter().map(|(phase, n)| {
            format!("{}/ ({n} part{})", phase.dir(), if *n == 1 { "" } else { "s" })
        });
        let mut all: Vec<String> = parts.chain(self.files.iter().cloned()).collect();
        if self.plots > 0 {
            all.push(format!("{}/ ({} files)", crate::layout::PLOTS, self.plots));
        }
        f.write_str(&all.join(", "))
    }
}

/// Checks that every part, every digested file and every figure manifest `m` of
/// results folder `dir` lists has the bytes it was written with (digests only, each file streamed,
/// the parts on every core): what was checked, or the first file that is not
/// whole, named ([`Error::Damaged`], [`Error::DamagedFile`]).
pub fn check_folder(dir: &Path, m: &Manifest) -> Result<Checked> {
    let mut checked = Checked::default();
    for phase in Phase::EVERY {
        let all = sources(dir, m, phase);
        if all.is_empty() {
            continue;
        }
        map_parts(all.len(), |k| check_digest(&all[k].path, &all[k].part.digest, Error::damaged))?;
        checked.parts.push((phase, all.len()));
    }
    for name in crate::layout::DIGESTED {
        if let Some(expected) = m.tables.get(name) {
            check_digest(&dir.join(name), expected, Error::damaged_file)?;
            checked.files.push(name.to_owned());
        }
    }
    for (name, expected) in &m.plots {
        check_digest(&plot_path(dir, name), expected, Error::damaged_file)?;
    }
    checked.plots = m.plots.len();
    Ok(checked)
}

/// The files of [`crate::layout::DIGESTED`] and the figures manifest `m` of results
/// folder `dir` lists whose bytes are not those written (or that are missing), each
/// as the error that says so: what `--resume` writes again by finishing again.
pub fn damaged_files(dir: &Path, m: &Manifest) -> Vec<Error> {
    let tables = crate::layout::DIGESTED.iter().filter_map(|name| {
        let expected = m.tables.get(*name)?;
        check_digest(&dir.join(name), expected, Error::damaged_file).err()
    });
    let plots = m
        .plots
        .iter()
        .filter_map(|(name, d)| check_digest(&plot_path(dir, name), d, Error::damaged_file).err());
    tables.chain(plots).collect()
}

/// Where figure file `name` of results folder `dir` lives.
fn plot_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(crate::layout::PLOTS).join(name)
}

/// Checks that a part of `phase` is whole: its bytes those it was written with,
/// readable to the end, with the rows and ids the manifest says. The reason it is
/// not, otherwise.
pub fn verify(source: &Source, phase: Phase) -> Result<()> {
    let (path, part) = (&source.path, &source.part);
    // Every column is decoded, so damage anywhere in the file is found here.
    let df = read_source(source, None).map_err(|e| match e {
        Error::Damaged { .. } => e,
        other => Error::damaged(path, other.to_string()),
    })?;
    let ids = df
        .column(phase.id_column())
        .and_then(|c| c.u64().cloned())
        .map_err(|e| Error::damaged(path, e.to_string()))?;
    let (first, last) = (ids.get(0), ids.get(ids.len().saturating_sub(1)));
    if ids.len() as u64 != part.rows || first != Some(part.first_id) || last != Some(part.last_id) {
        return Err(Error::damaged(
            path,
            format!(
                "{} rows, ids {first:?}..{last:?}; expected {} rows, ids {}..{}",
                ids.len(),
                part.rows,
                part.first_id,
                part.last_id
            ),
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
        let tiling = |from, to, how, in_file| Error::Tiling {
            what: what.to_owned(),
            from,
            to,
            how,
            in_file,
        };
        if a > next {
            return Err(tiling(next, a, "missing", None));
        }
        if a < next {
            return Err(tiling(a, next.min(b), "covered twice", Some(s.path.clone())));
        }
        next = b;
    }
    if next != range.end {
        return Err(Error::Tiling {
            what: what.to_owned(),
            from: next,
            to: range.end,
            how: "missing",
            in_file: None,
        });
    }
    Ok(())
}

/// The configurations of a complete results folder as stored in its parts (without
/// the ranks), in id order: only `columns` when given.
pub fn read_configs(dir: &Path, columns: Option<&[String]>) -> Result<DataFrame> {
    let m = Manifest::read_complete(dir)?;
    read_sources(&sources(dir, &m, Phase::Configs), columns)
}

/// The column names of the parts of a complete results folder (its first part, read
/// through its digest).
pub fn config_columns(dir: &Path) -> Result<Vec<String>> {
    let m = Manifest::read_complete(dir)?;
    let first = sources(dir, &m, Phase::Configs).into_iter().next();
    let Some(Source { path, part }) = first else {
        return Err(Error::Manifest {
            path: dir.join(crate::layout::MANIFEST),
            what: "lists no configuration part".to_owned(),
        });
    };
    // Read through its digest too: nothing of a part is taken unchecked.
    let bytes = bytes_checked(&path, &part.digest, Error::damaged)?;
    let schema = ParquetReader::new(std::io::Cursor::new(bytes))
        .schema()
        .map_err(|e| Error::table(&path, e))?;
    Ok(schema.iter_names().map(|n| n.to_string()).collect())
}

/// The `sources` as one table, in their order: only `columns` when given. The
/// parts are read on as many threads as the machine has ([`map_parts`]).
pub fn read_sources(sources: &[Source], columns: Option<&[String]>) -> Result<DataFrame> {
    if sources.is_empty() {
        return Err(Error::NoParts);
    }
    let want = columns.map(<[String]>::to_vec);
    let mut frames =
        map_parts(sources.len(), |k| read_source(&sources[k], want.clone()))?.into_iter();
    let mut out = frames.next().expect("at least one part");
    for df in frames {
        out.vstack_mut(&df)?;
    }
    out.rechunk_mut();
    Ok(out)
}

/// `f` of every part index `0..n`, in index order, the parts shared out among as many
/// threads as the machine has, each thread taking the next part when it is done; the
/// first error by index, if any.
pub(crate) fn map_parts<T: Send>(
    n: usize,
    f: impl Fn(usize) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let workers = std::thread::available_parallelism().map_or(1, usize::from).min(n.max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut done: Vec<(usize, Result<T>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= n {
                            break mine;
                        }
                        mine.push((k, f(k)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    done.sort_by_key(|(k, _)| *k);
    done.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use polars::prelude::{Column, DataFrame, ParquetWriter};

    use super::*;

    fn source(first_id: u64, last_id: u64, file: &str) -> Source {
        let part = Part {
            file: file.to_owned(),
            rows: last_id + 1 - first_id,
            first_id,
            last_id,
            fallbacks: Default::default(),
            digest: String::new(),
        };
        Source { path: PathBuf::from(file), part }
    }

    #[test]
    fn a_tiling_holds_every_id_once_or_says_where_it_does_not() {
        // 0..4 and 4..10 tile 0..10; a gap, an overlap and a short end are each named
        // with the ids, and an overlap with the file that covers them again.
        let (a, b) = (source(0, 3, "a.parquet"), source(4, 9, "b.parquet"));
        assert!(check_tiling(&[a.clone(), b.clone()], 0..10, "configurations").is_ok());
        let gap = check_tiling(&[a.clone(), source(5, 9, "c")], 0..10, "configurations");
        assert_eq!(gap.unwrap_err().to_string(), "configurations 4..5 are missing");
        let twice = check_tiling(&[a.clone(), source(2, 9, "d.parquet")], 0..10, "cases");
        assert_eq!(twice.unwrap_err().to_string(), "cases 2..4 are covered twice (d.parquet)");
        let short = check_tiling(&[a, b], 0..12, "configurations");
        assert_eq!(short.unwrap_err().to_string(), "configurations 10..12 are missing");
    }

    #[test]
    fn the_digest_is_xxh3_and_a_changed_part_is_refused() {
        // XXH3-64 of no bytes is 2d06800538d394c2 (the algorithm's published test
        // vector). A part read against the digest of its bytes reads; one byte
        // changed, it is refused as damaged, naming the file.
        assert_eq!(digest(b""), "2d06800538d394c2");
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("part-0.parquet");
        let mut df = DataFrame::new(3, vec![Column::new("x".into(), [1.0f64, 2.0, 3.0])]).unwrap();
        ParquetWriter::new(std::fs::File::create(&path).unwrap()).finish(&mut df).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let read = read_checked(&path, &digest(&bytes), None).unwrap();
        assert!(read.equals(&df));
        let mut changed = bytes.clone();
        let k = changed.len() / 2;
        changed[k] ^= 1;
        std::fs::write(&path, &changed).unwrap();
        let e = read_checked(&path, &digest(&bytes), None).unwrap_err().to_string();
        assert!(e.contains("part-0.parquet") && e.contains("content changed"), "{e}");
    }
}
