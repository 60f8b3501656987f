//! `manifest.json`: what a results folder holds, so that a run can be resumed,
//! shards merged and the tables read without guessing.

use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};
use study_spec::{LoadOptions, Study};

use crate::error::{Error, Result};
use crate::layout::{MANIFEST, Phase};

/// Format version of the results folder (2: phases, numerics fingerprint, compute
/// record; 3: the day's and the travel's columns, `h_s`, `feasible` and `violations`,
/// the summary's `rankings`; 4: the ranks in `ranks.parquet`, not in the parts; 5:
/// every part's and table's content digest; 6: `summary.json`'s and the figures'
/// digests too, and the study text checked against the study hash on every read).
pub const FORMAT: u32 = 6;

/// Shard `index` of `count` of every phase of a study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole of every phase.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Its slice of a design of `total` evaluations: contiguous, balanced (sizes of
    /// the shards differ by at most one), deterministic.
    pub fn slice(self, total: u64) -> Range<u64> {
        let bound = |i: u64| ((u128::from(i) * u128::from(total)) / u128::from(self.count)) as u64;
        bound(self.index)..bound(self.index + 1)
    }

    /// Whether this is the whole study, unsharded.
    pub fn is_whole(self) -> bool {
        self.count == 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// One finished part: consecutive evaluations of a phase in one Parquet file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// File name inside the phase's folder.
    pub file: String,
    /// Number of rows.
    pub rows: u64,
    /// Id of the first row.
    pub first_id: u64,
    /// Id of the last row.
    pub last_id: u64,
    /// How often the fast route fell back to a safer computation over its rows, by
    /// name (`summary::FallbackCounts::named`).
    #[serde(default)]
    pub fallbacks: std::collections::BTreeMap<String, u64>,
    /// The digest of the file's bytes as written ([`crate::store::digest`]): a part
    /// whose content no longer has it is damaged.
    pub digest: String,
}

/// The evaluations of one phase that a folder covers, and the parts finished.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhaseParts {
    /// Evaluations of the whole design (all shards).
    pub evaluations: u64,
    /// First id of this folder's slice.
    pub start: u64,
    /// One past its last id.
    pub end: u64,
    /// Finished parts, in id order.
    pub parts: Vec<Part>,
}

impl PhaseParts {
    /// The slice `shard` of a design of `evaluations`, with no part yet.
    pub fn new(evaluations: u64, shard: Shard) -> Self {
        let r = shard.slice(evaluations);
        Self { evaluations, start: r.start, end: r.end, parts: Vec::new() }
    }

    /// The slice of the `[robust]` cases of `configs` (`per_config` cases each).
    pub fn cases_of(configs: &PhaseParts, per_config: u64) -> Self {
        Self {
            evaluations: configs.evaluations * per_config,
            start: configs.start * per_config,
            end: configs.end * per_config,
            parts: Vec::new(),
        }
    }

    /// Evaluations in the slice.
    pub fn len(&self) -> u64 {
        self.end - self.start
    }

    /// Whether the slice is empty.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }

    /// The fallbacks of the finished parts, summed by name.
    pub fn fallbacks(&self) -> std::collections::BTreeMap<String, u64> {
        let mut sum = std::collections::BTreeMap::new();
        for (k, v) in self.parts.iter().flat_map(|p| &p.fallbacks) {
            *sum.entry(k.clone()).or_insert(0) += v;
        }
        sum
    }

    /// Rows in the finished parts.
    pub fn rows(&self) -> u64 {
        self.parts.iter().map(|p| p.rows).sum()
    }

    /// The chunks still to evaluate: the gaps of the slice that no finished part
    /// covers, cut into chunks of at most `chunk` from the start of each gap (so a
    /// resumed run cuts the same chunks as the run it continues).
    pub fn missing_chunks(&self, chunk: u64) -> Vec<Range<u64>> {
        let chunk = chunk.max(1);
        let mut covered: Vec<(u64, u64)> =
            self.parts.iter().map(|p| (p.first_id, p.last_id + 1)).collect();
        covered.sort_unstable();
        let mut out = Vec::new();
        let mut at = self.start;
        let cut = |from: u64, to: u64, out: &mut Vec<Range<u64>>| {
            let mut a = from;
            while a < to {
                let b = a.saturating_add(chunk).min(to);
                out.push(a..b);
                a = b;
            }
        };
        for (a, b) in covered {
            if a > at {
                cut(at, a.min(self.end), &mut out);
            }
            at = at.max(b);
        }
        cut(at, self.end, &mut out);
        out
    }
}

/// What the computing took: summed over the sessions that wrote the folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compute {
    /// Wall time of the sessions, s.
    pub wall_time_s: f64,
    /// Worker threads of the last session.
    pub threads: usize,
    /// The host of the last session.
    pub host: String,
}

/// The manifest of a results folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Format version.
    pub format: u32,
    /// The study's name.
    pub study: String,
    /// `Study::hash` of the resolved study.
    pub study_hash: String,
    /// The study file's text, so that merge and resume need nothing else.
    pub study_toml: String,
    /// The parameters `[calibrate]` fitted, by name: the study the folder holds is
    /// the text's with these in its baseline ([`Manifest::study_at`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fitted: Option<std::collections::BTreeMap<String, f64>>,
    /// The cabsweep version that wrote the parts.
    pub cabsweep_version: String,
    /// The fingerprint of the numbers that version computes on this machine (see
    /// `runner::numerics`): parts of two fingerprints are never mixed.
    pub numerics: String,
    /// The shard of every phase this folder covers (0/1: all of it).
    pub shard: Shard,
    /// Evaluations per part.
    pub chunk_size: u64,
    /// The configurations of the grid or samples.
    pub configs: PhaseParts,
    /// The evaluations of `[sensitivity]`, if the study has one.
    pub sensitivity: Option<PhaseParts>,
    /// The evaluations of `[optimize]`'s searches, once a finish has run them.
    #[serde(default)]
    pub optimize: Option<PhaseParts>,
    /// The `[robust]` cases kept (`keep_cases`): `K` per configuration, the slice
    /// `K` times the configurations', each part beside the configurations part of
    /// the same configurations.
    #[serde(default)]
    pub cases: Option<PhaseParts>,
    /// What the computing took.
    pub compute: Compute,
    /// The digests of the files written from the parts, by file name
    /// ([`crate::layout::DIGESTED`]: `ranks.parquet`, `curves.parquet`,
    /// `sensitivity.parquet`, `optimum.parquet`, `summary.json`): each is read
    /// through it.
    #[serde(default)]
    pub tables: std::collections::BTreeMap<String, String>,
    /// The digests of the figures of `plots/` as last drawn (SVG and PNG), by file
    /// name: the report inlines a figure only through its digest, and one not listed
    /// not at all.
    #[serde(default)]
    pub plots: std::collections::BTreeMap<String, String>,
    /// True once every part is written and ranked, and the tables and the summary
    /// from them are written: the results can be read.
    pub ranked: bool,
    /// True once every file of the run is written: the parts, ranked, the tables,
    /// the summary, the plots and the report. A folder ranked but not complete (a run
    /// stopped while drawing) is finished by `--resume`.
    pub complete: bool,
}

impl Manifest {
    /// Reads the manifest of results folder `dir`, its study text checked against
    /// its study hash ([`Manifest::read_with_study`]).
    pub fn read(dir: &Path) -> Result<Self> {
        Ok(Self::read_with_study(dir)?.0)
    }

    /// Reads the manifest of results folder `dir` and the study its text holds: a
    /// manifest whose study text does not hash to its `study_hash`
    /// ([`Error::StudyMismatch`]), or is no valid study, is refused.
    pub fn read_with_study(dir: &Path) -> Result<(Self, Study)> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
            action: "reading the manifest (is it a results folder?)",
            path: path.clone(),
            source: e,
        })?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| Error::json(&path, e))?;
        let format = value.get("format").and_then(serde_json::Value::as_u64);
        if format != Some(u64::from(FORMAT)) {
            let by = value
                .get("cabsweep_version")
                .and_then(|v| v.as_str())
                .unwrap_or("an older cabsweep")
                .to_owned();
            return Err(Error::Format {
                path,
                found: format.map_or_else(|| "unknown".to_owned(), |f| f.to_string()),
                expected: FORMAT,
                fix: format!(
                    "it was written by {by}; compute the study again with `cabsweep run STUDY --force`"
                ),
            });
        }
        let m: Self = serde_json::from_value(value).map_err(|e| Error::json(&path, e))?;
        m.check().map_err(|what| Error::Manifest { path: path.clone(), what })?;
        let study = m.study_at(&path)?;
        Ok((m, study))
    }

    /// The study its text holds (with the parameters `[calibrate]` fitted in its
    /// baseline), read as the run that wrote it read it (values
    /// outside what any roller has allowed: that run accepted the study, with
    /// `--allow-implausible` if it needed it; the leniency changes no field the hash
    /// covers), which must hash to its `study_hash`; `path` is the manifest's, for
    /// the messages.
    pub fn study_at(&self, path: &Path) -> Result<Study> {
        let origin = path.display().to_string();
        let study =
            Study::from_toml_with(&self.study_toml, &origin, &LoadOptions::ALLOW_IMPLAUSIBLE)?;
        let found = study.hash();
        if found != self.study_hash {
            return Err(Error::StudyMismatch {
                path: path.to_owned(),
                found,
                expected: self.study_hash.clone(),
            });
        }
        Ok(self.fitted_study(study))
    }

    /// `study` (of this manifest's text) with the fitted parameters in its baseline.
    pub fn fitted_study(&self, mut study: Study) -> Study {
        for (name, &v) in self.fitted.iter().flatten() {
            if let Some(p) = solver_core::Param::from_name(name) {
                study.base.set(p, v);
            }
        }
        study
    }

    /// What a manifest read back must hold for its folder to be read or resumed: a
    /// chunk size above 0, parts that are plain file names of this folder's naming
    /// within their phase's slice, each of as many rows as ids, tables of the
    /// folder's names, digests and a study hash of their form.
    fn check(&self) -> std::result::Result<(), String> {
        let hex = |s: &str, n: usize| s.len() == n && s.bytes().all(|b| b.is_ascii_hexdigit());
        if self.chunk_size == 0 {
            return Err("chunk_size is 0; a part holds at least one evaluation".to_owned());
        }
        for (name, v) in self.fitted.iter().flatten() {
            if solver_core::Param::from_name(name).is_none() || !v.is_finite() {
                return Err(format!("fitted parameter {name} = {v} is no parameter's value"));
            }
        }
        if !hex(&self.study_hash, 16) {
            return Err(format!("study_hash {:?} is not 16 hexadecimal digits", self.study_hash));
        }
        if self.shard.count == 0 || self.shard.index >= self.shard.count {
            return Err(format!("shard {} is not I/N with I < N", self.shard));
        }
        for phase in Phase::EVERY {
            let Some(p) = self.phase(phase) else { continue };
            if p.start > p.end || p.end > p.evaluations {
                return Err(format!(
                    "{}: the slice {}..{} is not within 0..{}",
                    phase.dir(),
                    p.start,
                    p.end,
                    p.evaluations
                ));
            }
            for part in &p.parts {
                let named = crate::layout::part_file(part.first_id);
                if part.file != named {
                    return Err(format!(
                        "{}: part {:?} is not a file of this folder (a part of first id {} is {named})",
                        phase.dir(),
                        part.file,
                        part.first_id
                    ));
                }
                if part.last_id < part.first_id
                    || part.rows != part.last_id - part.first_id + 1
                    || part.first_id < p.start
                    || part.last_id >= p.end
                {
                    return Err(format!(
                        "{}/{}: {} rows, ids {}..={}, outside the slice {}..{} or not one row per id",
                        phase.dir(),
                        part.file,
                        part.rows,
                        part.first_id,
                        part.last_id,
                        p.start,
                        p.end
                    ));
                }
                if !hex(&part.digest, 16) {
                    return Err(format!("{}/{}: digest {:?}", phase.dir(), part.file, part.digest));
                }
            }
        }
        for (name, digest) in &self.tables {
            if !crate::layout::DIGESTED.contains(&name.as_str()) || !hex(digest, 16) {
                return Err(format!(
                    "tables: {name:?} = {digest:?} is no digested file of this folder"
                ));
            }
        }
        for (name, digest) in &self.plots {
            let figure =
                !name.starts_with('.') && crate::layout::is_ours(crate::layout::PLOTS, name);
            if !figure || !hex(digest, 16) {
                return Err(format!("plots: {name:?} = {digest:?} is no figure of this folder"));
            }
        }
        Ok(())
    }

    /// Reads the manifest of results folder `dir`, which must hold results: every
    /// part written and ranked ([`Manifest::ranked`]; its plots and report may still
    /// be being drawn, by the run that holds the folder).
    pub fn read_complete(dir: &Path) -> Result<Self> {
        let m = Self::read(dir)?;
        if !m.ranked {
            let shard =
                if m.shard.is_whole() { String::new() } else { format!(" --shard {}", m.shard) };
            return Err(Error::Unfinished {
                dir: dir.to_owned(),
                done: m.evaluations() - m.missing(),
                total: m.evaluations(),
                fix: format!("cabsweep run STUDY --resume --out {}{shard}", dir.display()),
            });
        }
        Ok(m)
    }

    /// The parts record of `phase` (`None`: the study has no such phase).
    pub fn phase(&self, phase: Phase) -> Option<&PhaseParts> {
        match phase {
            Phase::Configs => Some(&self.configs),
            Phase::Sensitivity => self.sensitivity.as_ref(),
            Phase::Optimize => self.optimize.as_ref(),
            Phase::Cases => self.cases.as_ref(),
        }
    }

    /// The parts record of `phase`, to add parts to.
    pub fn phase_mut(&mut self, phase: Phase) -> Option<&mut PhaseParts> {
        match phase {
            Phase::Configs => Some(&mut self.configs),
            Phase::Sensitivity => self.sensitivity.as_mut(),
            Phase::Optimize => self.optimize.as_mut(),
            Phase::Cases => self.cases.as_mut(),
        }
    }

    /// Evaluations still to compute, over every phase.
    pub fn missing(&self) -> u64 {
        Phase::ALL
            .iter()
            .filter_map(|&p| self.phase(p))
            .map(|p| p.missing_chunks(u64::MAX).iter().map(|r| r.end - r.start).sum::<u64>())
            .sum()
    }

    /// Evaluations in this folder's slices, over every phase.
    pub fn evaluations(&self) -> u64 {
        Phase::ALL.iter().filter_map(|&p| self.phase(p)).map(PhaseParts::len).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(first: u64, last: u64) -> Part {
        Part {
            file: format!("p{first}"),
            rows: last + 1 - first,
            first_id: first,
            last_id: last,
            fallbacks: Default::default(),
            digest: "0123456789abcdef".to_owned(),
        }
    }

    #[test]
    fn a_manifest_of_another_format_is_refused_with_what_to_do() {
        let tmp = tempfile::tempdir().unwrap();
        let old = r#"{"format": 1, "study": "s", "cabsweep_version": "0.1.0", "parts": []}"#;
        std::fs::write(tmp.path().join(MANIFEST), old).unwrap();
        let err = format!("{:#}", Manifest::read(tmp.path()).unwrap_err());
        assert!(err.contains("format 1") && err.contains("--force"), "{err}");
    }

    #[test]
    fn missing_chunks_are_the_gaps_cut_from_their_start() {
        let mut p = PhaseParts { evaluations: 100, start: 10, end: 60, parts: Vec::new() };
        assert_eq!(p.missing_chunks(20), [10..30, 30..50, 50..60]);
        // Parts of another chunking (a merged folder's) leave no gap: nothing to redo.
        p.parts = vec![part(10, 24), part(25, 59)];
        assert!(p.missing_chunks(20).is_empty());
        // Gaps before, between and after the parts, whatever the parts' order.
        p.parts = vec![part(40, 44), part(15, 19)];
        assert_eq!(p.missing_chunks(20), [10..15, 20..40, 45..60]);
        assert_eq!(p.missing_chunks(3)[..3], [10..13, 13..15, 20..23]);
    }

    #[test]
    fn shards_are_contiguous_balanced_and_cover_the_design() {
        for (total, count) in [(10u64, 3u64), (9261, 7), (2, 5), (1_000_000_007, 64)] {
            let slices: Vec<Range<u64>> =
                (0..count).map(|index| Shard { index, count }.slice(total)).collect();
            assert_eq!(slices[0].start, 0);
            assert_eq!(slices.last().unwrap().end, total);
            for w in slices.windows(2) {
                assert_eq!(w[0].end, w[1].start);
            }
            let lens: Vec<u64> = slices.iter().map(|r| r.end - r.start).collect();
            assert!(lens.iter().max().unwrap() - lens.iter().min().unwrap() <= 1);
        }
    }
}
