//! `manifest.json`: what a results folder holds, so that a sweep can be resumed,
//! shards merged and the dataset read without guessing.

use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

/// File name of the manifest in a results folder.
pub const MANIFEST: &str = "manifest.json";
/// Folder of the configuration parts in a results folder.
pub const PARTS_DIR: &str = "configs";
/// Format version of the manifest.
pub const FORMAT: u32 = 1;

/// A contiguous slice `[start, end)` of the grid, shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
    /// First config_id of the slice.
    pub start: u64,
    /// One past the last config_id.
    pub end: u64,
}

impl Shard {
    /// Shard `index` of `count` of a grid of `total`: contiguous, balanced (sizes differ
    /// by at most one), deterministic.
    pub fn of(index: u64, count: u64, total: u64) -> Self {
        let bound = |i: u64| ((u128::from(i) * u128::from(total)) / u128::from(count)) as u64;
        Self { index, count, start: bound(index), end: bound(index + 1) }
    }

    /// Number of configurations in the slice.
    pub fn len(&self) -> u64 {
        self.end - self.start
    }

    /// Whether the slice is empty.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// One finished part: a chunk of consecutive configurations in one Parquet file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// File name inside the parts folder.
    pub file: String,
    /// Number of rows.
    pub rows: u64,
    /// config_id of the first row.
    pub first_id: u64,
    /// config_id of the last row.
    pub last_id: u64,
}

/// The manifest of a results folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub format: u32,
    /// The study's name.
    pub study: String,
    /// `Study::hash` of the resolved study.
    pub study_hash: String,
    /// The study file's text, so that merge and resume need nothing else.
    pub study_toml: String,
    /// The cabsweep version that wrote it.
    pub cabsweep_version: String,
    /// Size of the whole grid.
    pub grid_size: u64,
    /// The slice of the grid this folder covers (the whole grid unless sharded).
    pub shard: Shard,
    /// Configurations per part.
    pub chunk_size: u64,
    /// Finished parts, in config_id order.
    pub parts: Vec<Part>,
    /// True once every part is written and ranked, and the summary is written.
    pub complete: bool,
}

impl Manifest {
    /// The manifest of a sweep of `shard` of `study` (parsed from `study_toml`) that has
    /// no part yet.
    pub fn new(
        study: &study_spec::Study,
        study_toml: String,
        shard: Shard,
        chunk_size: u64,
    ) -> Self {
        Self {
            format: FORMAT,
            study: study.name.clone(),
            study_hash: study.hash(),
            study_toml,
            cabsweep_version: env!("CARGO_PKG_VERSION").to_owned(),
            grid_size: study.len(),
            shard,
            chunk_size,
            parts: Vec::new(),
            complete: false,
        }
    }

    /// Reads the manifest of results folder `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!("reading {} (is {} a results folder?)", path.display(), dir.display())
        })?;
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
    }

    /// Reads the manifest of results folder `dir`, which must hold a finished sweep.
    pub fn read_complete(dir: &Path) -> Result<Self> {
        let m = Self::read(dir)?;
        if !m.complete {
            anyhow::bail!(
                "{} holds an unfinished sweep ({} of {} configurations); finish it with `cabsweep run STUDY --resume`",
                dir.display(),
                m.rows(),
                m.shard.len()
            );
        }
        Ok(m)
    }

    /// Rows listed in the manifest.
    pub fn rows(&self) -> u64 {
        self.parts.iter().map(|p| p.rows).sum()
    }
}

/// The file name of the part whose first configuration is `first_id`: unique across
/// the shards of a grid, and in config_id order when sorted by name.
pub fn part_file(first_id: u64) -> String {
    format!("part-{first_id:012}.parquet")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_contiguous_balanced_and_cover_the_grid() {
        for (total, count) in [(10u64, 3u64), (9261, 7), (2, 5), (1_000_000_007, 64)] {
            let shards: Vec<Shard> = (0..count).map(|i| Shard::of(i, count, total)).collect();
            assert_eq!(shards[0].start, 0);
            assert_eq!(shards.last().unwrap().end, total);
            for w in shards.windows(2) {
                assert_eq!(w[0].end, w[1].start);
            }
            let (min, max) =
                (shards.iter().map(Shard::len).min(), shards.iter().map(Shard::len).max());
            assert!(max.unwrap() - min.unwrap() <= 1);
        }
    }
}
