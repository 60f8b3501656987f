//! # runner
//!
//! The library half of the `cabsweep` binary: the parallel sweep over a
//! study's grid, the results schema, ranking and the writer of the results
//! folder. The binary (`main.rs`) parses the command line and calls these.
//!
//! Invariants: no physics here (solver-core computes every number), no study
//! parsing (study-spec does); progress goes through [`sweep::Reporter`], so
//! only the binary knows about terminals.

pub mod columns;
pub mod dataset;
pub mod finish;
pub mod manifest;
pub mod output;
pub mod plots;
pub mod ranking;
pub mod reader;
pub mod sensitivity;
pub mod sweep;
