//! # study-spec
//!
//! The cabsweep study file: a TOML document naming a baseline roller, the
//! excitation and grids of parameters. Parsing is two-stage: a raw serde form
//! that rejects unknown keys, then validation into solver-core types.
//!
//! (The format and its validation arrive with the sweep; see ARCHITECTURE.md.)
