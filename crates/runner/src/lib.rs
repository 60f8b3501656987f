//! # runner
//!
//! Everything a run does between the validated study and the results folder,
//! as a library the `cabsweep` binary calls:
//!
//! - [`design`]: every set of evaluations a study asks for (grid points or
//!   samples, a Saltelli design, the +-step points of a one-at-a-time analysis),
//!   numbered `0..n`, each index mapped to its parameters;
//! - [`evaluate`]: solver-core's fast route over a range of a design on the rayon
//!   pool, and the [`evaluate::Reporter`] trait for progress;
//! - [`driver`]: the one chunked loop that evaluates every phase into parts,
//!   resumable, shardable and interruptible between chunks;
//! - [`sensitivity`]: the designs of `[sensitivity]` and the streaming passes
//!   over their evaluations that give the indices or elasticities;
//! - [`measured`] and [`calibrate`]: the model against the study's measurements,
//!   and the fit of its parameters to them (run first: the rest runs on the fit);
//! - [`finish`]: ranking, the sensitivity pass, curves and summary, shared by
//!   `run` and `merge`;
//! - [`numerics`]: the fingerprint of the numbers this build computes;
//! - [`instruction_set`]: the sweep's instruction set, chosen once by timing;
//! - [`verify`]: the fast route checked against the reference route at run time;
//! - [`plots`]: the figures of a results folder;
//! - [`error`]: the typed errors every step returns.
//!
//! Invariants: no physics here (solver-core computes every number), no study
//! parsing (study-spec does), no knowledge of the folder's file names or table
//! layout beyond the `results` crate's API; no terminal output: progress goes
//! through [`evaluate::Reporter`].

pub mod calibrate;
pub mod design;
pub mod driver;
pub mod error;
pub mod evaluate;
pub mod finish;
pub mod instruction_set;
pub mod measured;
pub mod numerics;
pub mod optimize;
pub mod plots;
pub mod report;
pub mod robust;
pub mod sensitivity;
pub mod verdict;
pub mod verify;
