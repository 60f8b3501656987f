//! The errors of the results crate: each names the file or folder, and what was
//! wrong with it, so that the binary can say what to do and choose an exit code by
//! kind ([`Error::kind`]).

use std::path::{Path, PathBuf};

use polars::prelude::PolarsError;

/// A result of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Something the results folder, or writing it, did not allow.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or folder could not be read, written, created, renamed or removed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done (`reading`, `creating`, ...).
        action: &'static str,
        /// On what.
        path: PathBuf,
        /// Why it failed.
        #[source]
        source: std::io::Error,
    },
    /// A Parquet file could not be read or decoded.
    #[error("reading {}: {source}", path.display())]
    Table {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: PolarsError,
    },
    /// A file could not be written whole.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A table operation in memory failed (a column of another type, say).
    #[error(transparent)]
    Polars(#[from] PolarsError),
    /// A JSON file (the manifest, the summary) could not be parsed.
    #[error("parsing {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// A file of another format version.
    #[error("{} is in format {found}, this cabsweep reads format {expected}; {fix}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// The format it is in (`unknown` when it says none).
        found: String,
        /// The format this build reads.
        expected: u32,
        /// What to do.
        fix: String,
    },
    /// A manifest whose content cannot be right (a chunk size of 0, a part outside
    /// its folder).
    #[error("{}: {what}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong, naming the field and its value.
        what: String,
    },
    /// The folder holds a run that has not finished.
    #[error("{} holds an unfinished run ({done} of {total} evaluations done); finish it with `{fix}`", dir.display())]
    Unfinished {
        /// The folder.
        dir: PathBuf,
        /// Evaluations done.
        done: u64,
        /// Evaluations in its slice.
        total: u64,
        /// The command that finishes it.
        fix: String,
    },
    /// Another process is writing the folder.
    #[error("{} is being written by another cabsweep ({holder}); wait for it to finish or stop it, or choose another folder", dir.display())]
    Locked {
        /// The folder.
        dir: PathBuf,
        /// Who holds it, as its lock file says.
        holder: String,
    },
    /// The writer was asked to do what would lose results: overwrite without
    /// `--force`, remove another shard's, or files cabsweep did not write.
    #[error("{0}")]
    Refused(String),
    /// A part is not what the manifest says it is: truncated, unreadable, of other
    /// rows, or its content changed since it was written.
    #[error("damaged part {}: {why}", path.display())]
    Damaged {
        /// The part.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A file of the folder other than a part (a table, `summary.json`) is not what
    /// the manifest says it is: its content changed since it was written, or it is
    /// missing.
    #[error("damaged file {}: {why}", path.display())]
    DamagedFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// The study text a manifest keeps does not hash to the study hash it records:
    /// the text (a bound, an axis) was edited after the run computed the results.
    #[error("{}: its study text (study_toml) hashes to {found}, not to the study_hash {expected} it records: the study was edited after the results were computed from it; compute them again with `cabsweep run STUDY --force`", path.display())]
    StudyMismatch {
        /// The manifest.
        path: PathBuf,
        /// The hash of the study its text reads as.
        found: String,
        /// The hash the manifest records.
        expected: String,
    },
    /// The parts do not hold every evaluation of a slice exactly once.
    #[error("{what} {from}..{to} are {how}{}", in_file.as_ref().map_or_else(String::new, |p| format!(" ({})", p.display())))]
    Tiling {
        /// What the evaluations are ("configurations").
        what: String,
        /// The first id of the gap or overlap.
        from: u64,
        /// One past its last.
        to: u64,
        /// `missing` or `covered twice`.
        how: &'static str,
        /// The part that covers them again.
        in_file: Option<PathBuf>,
    },
    /// A table asked of parts when there are none (an empty shard's).
    #[error("no parts to read")]
    NoParts,
    /// A column asked for that the tables do not have.
    #[error("{} has no column `{column}`; its columns are {columns}", dir.display())]
    NoColumn {
        /// The results folder.
        dir: PathBuf,
        /// The column asked for.
        column: String,
        /// The columns it has, comma-separated.
        columns: String,
    },
    /// The study kept in a manifest is not valid (it was valid when written, so
    /// another cabsweep version wrote it).
    #[error(transparent)]
    Study(#[from] study_spec::StudyError),
    /// A check asked of the writer's caller failed (the verification of a ranking's
    /// best): its message.
    #[error("{0}")]
    Check(String),
}

/// What kind of error it is, for the exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A folder or file could not be read as results (missing, of another format,
    /// unfinished, damaged).
    Unreadable,
    /// The folder is in use, or the writer refused to lose results.
    Refused,
    /// Anything else (a full disk, a failed computation).
    Other,
}

impl Error {
    /// An IO error while `action` on `path`.
    pub fn io(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Error::Io { action, path: path.to_owned(), source }
    }

    /// A Parquet file that could not be read.
    pub fn table(path: &Path, source: PolarsError) -> Self {
        Error::Table { path: path.to_owned(), source }
    }

    /// A JSON file that could not be parsed.
    pub fn json(path: &Path, source: serde_json::Error) -> Self {
        Error::Json { path: path.to_owned(), source }
    }

    /// A damaged part.
    pub fn damaged(path: &Path, why: impl Into<String>) -> Self {
        Error::Damaged { path: path.to_owned(), why: why.into() }
    }

    /// A damaged file that is no part (a table, the summary).
    pub fn damaged_file(path: &Path, why: impl Into<String>) -> Self {
        Error::DamagedFile { path: path.to_owned(), why: why.into() }
    }

    /// Its kind.
    pub fn kind(&self) -> Kind {
        match self {
            Error::Io { action: "reading" | "opening" | "listing", .. }
            | Error::Table { .. }
            | Error::Json { .. }
            | Error::Format { .. }
            | Error::Manifest { .. }
            | Error::Unfinished { .. }
            | Error::Damaged { .. }
            | Error::DamagedFile { .. }
            | Error::StudyMismatch { .. }
            | Error::Tiling { .. }
            | Error::NoColumn { .. }
            | Error::NoParts
            | Error::Study(_) => Kind::Unreadable,
            Error::Locked { .. } | Error::Refused(_) => Kind::Refused,
            Error::Io { .. } | Error::Write { .. } | Error::Polars(_) | Error::Check(_) => {
                Kind::Other
            }
        }
    }
}
