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

/// Runs `cabsweep run study --out out -q` with `extra` arguments; it must succeed.
pub fn run(study: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", study.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"];
    args.extend(extra);
    let o = cabsweep(&args);
    assert!(o.status.success(), "failed: {}", String::from_utf8_lossy(&o.stderr));
}

/// The `summary.json` of results folder `dir`.
pub fn summary(dir: &Path) -> results::summary::Summary {
    results::summary::Summary::read(dir).expect("a summary of this format")
}

/// The f64 column `name` of `df`, nulls as `None`.
pub fn f64s(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    let c = df.column(name).unwrap().f64().unwrap();
    (0..c.len()).map(|i| c.get(i)).collect()
}

/// Runs `study` in two shards (`--shard 0/2`, `1/2`) into `dir/s0`, `dir/s1` with
/// `--chunk-size chunk` and `extra` arguments, merges them into `dir/merged`
/// (with `merge_extra`), and returns the merged folder.
pub fn sharded_and_merged(
    study: &Path,
    dir: &Path,
    chunk: &str,
    extra: &[&str],
    merge_extra: &[&str],
) -> PathBuf {
    let text = |p: &Path| p.to_str().expect("a UTF-8 path").to_owned();
    let shards: Vec<PathBuf> = (0..2).map(|i| dir.join(format!("s{i}"))).collect();
    for (i, shard_dir) in shards.iter().enumerate() {
        let shard = format!("{i}/2");
        let (s, d) = (text(study), text(shard_dir));
        let mut args = vec!["run", &s, "--out", &d, "-q", "--chunk-size", chunk, "--shard", &shard];
        args.extend(extra);
        let o = cabsweep(&args);
        assert!(o.status.success(), "shard {i}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = dir.join("merged");
    let (a, b, m) = (text(&shards[0]), text(&shards[1]), text(&merged));
    let mut args = vec!["merge", &a, &b, "--out", &m];
    args.extend(merge_extra);
    let o = cabsweep(&args);
    assert!(o.status.success(), "merge: {}", String::from_utf8_lossy(&o.stderr));
    merged
}

/// Marks the results folder `dir` as a run whose finish did not end (neither ranked
/// nor complete), as a kill during the finish leaves it; returns its manifest.
pub fn unfinish(dir: &Path) -> serde_json::Value {
    let path = dir.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    m["ranked"] = false.into();
    m["complete"] = false.into();
    std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    m
}
