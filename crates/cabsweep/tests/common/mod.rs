//! Helpers shared by the end-to-end test files (each includes this module).
#![allow(dead_code, reason = "each test binary uses its own subset")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use polars::prelude::*;

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped study `studies/<name>.toml`.
pub fn study_path(name: &str) -> PathBuf {
    repo().join("studies").join(format!("{name}.toml"))
}

/// Runs the `cabsweep` binary with `args`.
pub fn cabsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cabsweep")).args(args).output().expect("cabsweep runs")
}

/// The f64 column `name` of `df`, nulls as `None`.
pub fn f64s(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    let c = df.column(name).unwrap().f64().unwrap();
    (0..c.len()).map(|i| c.get(i)).collect()
}
