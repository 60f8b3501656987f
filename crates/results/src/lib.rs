//! # results
//!
//! The results folder of a cabsweep study as a format, in one place: what its
//! files are called ([`layout`]), what `manifest.json` records ([`manifest`]),
//! the columns of its tables and the mapping between a [`schema::Record`] and a
//! row ([`schema`], one definition for writing and reading), the atomic writer
//! ([`writer`]), the exclusive lock a writer holds on the folder ([`lock`]), the
//! parts of a phase ([`store`]: verification, reading them as one table), reading back
//! ([`reader`]: the study, the configurations, rankings, Pareto fronts,
//! comparison of two folders), the streaming ranking pass ([`ranking`]) and the
//! model against the user's measurements ([`measured`]).
//!
//! Invariants: no physics (nothing here evaluates a roller; solver-core types are
//! only stored and read), no terminal output; every file the writer writes
//! reaches its final name whole (written under a temporary name, synced,
//! renamed).

pub mod error;
pub mod figures;
pub mod layout;
pub mod lock;
pub mod manifest;
pub mod measured;
pub mod ranking;
pub mod reader;
pub mod schema;
pub mod store;
pub mod summary;
pub mod tables;
pub mod writer;

pub use error::{Error, Kind, Result};
