//! The runner's errors, typed: what failed and what was being done. The binary
//! adds its flags' names and maps them, with the other crates' errors, to messages
//! and exit codes.

use std::path::PathBuf;

/// An error of a run's steps.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a results folder.
    #[error(transparent)]
    Results(#[from] results::Error),
    /// A table operation.
    #[error(transparent)]
    Polars(#[from] polars::prelude::PolarsError),
    /// A sensitivity design that cannot be built.
    #[error(transparent)]
    Design(#[from] analysis::design::DesignError),
    /// A file of the runner's own: a figure, a figure the report inlines.
    #[error("{action} {}", path.display())]
    Io {
        /// `reading`, `writing`, `creating`, `renaming`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// What a folder holds does not agree with its manifest or its study.
    #[error("{0}")]
    Inconsistent(String),
    /// Two axes a heat map cannot be drawn over (`a` and `b` as asked); the
    /// message says why, the caller names where they were asked.
    #[error("{why}")]
    HeatMapAxes {
        /// The first axis asked.
        a: String,
        /// The second.
        b: String,
        /// Why not.
        why: String,
    },
    /// A figure that cannot be drawn or encoded.
    #[error("{0}")]
    Drawing(String),
    /// A figure with nothing to draw: a note, not a failure ([`crate::plots`]).
    #[error("{0}")]
    NothingToDraw(String),
    /// While doing `what`.
    #[error("{what}")]
    During {
        /// What was being done (`sensitivity analysis`, `drawing seat_peaks`).
        what: String,
        /// What failed.
        #[source]
        source: Box<Error>,
    },
}

impl Error {
    /// Whether this error, or the one it wraps, is a figure with nothing to draw.
    pub fn is_nothing_to_draw(&self) -> bool {
        match self {
            Error::NothingToDraw(_) => true,
            Error::During { source, .. } => source.is_nothing_to_draw(),
            _ => false,
        }
    }

    /// This error and each it wraps, joined by `: ` (what the binary prints).
    pub fn chain(&self) -> String {
        let mut out = self.to_string();
        let mut at: Option<&dyn std::error::Error> = std::error::Error::source(self);
        while let Some(e) = at {
            let text = e.to_string();
            if !out.ends_with(&text) {
                out.push_str(": ");
                out.push_str(&text);
            }
            at = e.source();
        }
        out
    }
}

/// A result of the runner.
pub type Result<T> = std::result::Result<T, Error>;

/// What was being done, added to an error ([`Error::During`]).
pub trait Context<T> {
    /// The error, while doing `what`.
    fn context(self, what: impl Into<String>) -> Result<T>;
    /// The error, while doing what `what` says (computed only on error).
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, what: impl Into<String>) -> Result<T> {
        self.map_err(|e| Error::During { what: what.into(), source: Box::new(e.into()) })
    }

    fn with_context(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| Error::During { what: what(), source: Box::new(e.into()) })
    }
}

/// An error of the runner's own files, `action` on `path`.
pub(crate) fn io(
    action: &'static str,
    path: impl Into<PathBuf>,
) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.into();
    move |source| Error::Io { action, path, source }
}

/// Returns `Err(Error::$variant(format!(...)))`: the runner's `bail!`.
macro_rules! fail {
    ($variant:ident, $($arg:tt)*) => {
        return Err($crate::error::Error::$variant(format!($($arg)*)))
    };
}
pub(crate) use fail;
