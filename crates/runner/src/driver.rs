//! The one driver: every evaluation a study asks for, in every phase, goes through
//! [`Driver::run_phase`]. It walks the folder's slice of a [`Design`] in chunks,
//! evaluates each missing chunk on the rayon pool, has a writer thread write it as
//! a part and list it in the manifest as soon as it is done, and stops between
//! chunks when asked to.
//! Resume, shards, interruption and failures-as-data therefore hold for every phase
//! alike.

use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Context, Result, fail};
use results::layout::{Phase, part_file};
use results::lock::host_name;
use results::manifest::{Compute, FORMAT, Manifest, Part, PhaseParts, Shard};
use results::schema::{Rows, Schema};
use results::store::{Source, part_path, verify};
use results::writer::ResultsWriter;
use study_spec::Study;

use crate::design::Design;
use crate::evaluate::{Evaluator, Reporter, evaluate_range};
use crate::numerics::fingerprint;

/// Evaluations per chunk (and rows per part) unless the run says otherwise.
pub const DEFAULT_CHUNK: u64 = 8192;

/// The chunk of a run of `study` asked to cut chunks of `evaluations`: as many
/// configurations as make about that many evaluations with their `[robust]` cases
/// (at least one), so that a chunk's memory and time do not grow with the cases.
pub fn chunk_for(study: &Study, evaluations: u64) -> u64 {
    (evaluations / study.evaluations_per_config()).max(1)
}

/// How a phase ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Every evaluation of the folder's slice is saved.
    Done,
    /// Stopped on request between two chunks, or among the `[robust]` cases of a
    /// chunk of one configuration (that chunk dropped); every finished chunk is saved.
    Stopped,
}

/// What the driver evaluates with.
pub struct Driver<'a> {
    /// The study (its excitation is applied to every evaluation).
    pub study: &'a Study,
    /// The worker threads.
    pub pool: &'a rayon::ThreadPool,
    /// Progress.
    pub reporter: &'a dyn Reporter,
    /// Set (by a signal handler) to stop before the next chunk.
    pub stop: &'a AtomicBool,
}

impl Driver<'_> {
    /// Evaluates the evaluations of `phase` that no part listed by `manifest` holds,
    /// chunk by chunk (`PhaseParts::missing_chunks` of `manifest.chunk_size`, so a
    /// resumed run cuts the same chunks), writing each into `writer` with its
    /// manifest entry as soon as it is done, on a thread of its own while the next
    /// chunk is evaluated. Returns once every chunk evaluated is written.
    pub fn run_phase(
        &self,
        phase: Phase,
        design: &dyn Design,
        schema: &Schema,
        writer: &ResultsWriter,
        manifest: &mut Manifest,
    ) -> Result<Progress> {
        let chunk = manifest.chunk_size.max(1);
        let Some(slice) = manifest.phase(phase).cloned() else {
            fail!(Inconsistent, "the manifest has no {} phase", phase.noun())
        };
        if slice.evaluations != design.len() {
            fail!(
                Inconsistent,
                "the manifest lists {} {}, the study has {}",
                slice.evaluations,
                phase.noun(),
                design.len()
            );
        }
        let missing = slice.missing_chunks(chunk);
        if !missing.is_empty() {
            self.reporter.phase(phase.noun());
        }
        let eval = Evaluator::of(self.study, schema).for_chunks_of(chunk, Some(self.stop));
        // The `[robust]` cases kept, beside the configurations: their schema and how
        // many per configuration.
        let cases = (phase == Phase::Configs && manifest.cases.is_some())
            .then(|| (Schema::cases(self.study), eval.weight() - 1));
        // One thread writes the finished chunks (building the frame, Parquet, sync,
        // rename, manifest) while the pool evaluates the next. One finished chunk may
        // wait for the writer, so that a slow sync does not stall the pool: at most
        // three chunks are unsaved (one being written, one waiting, one being
        // evaluated). A part is listed only once it is whole on disk. The writer hands
        // each chunk's rows back, to be filled again: three buffers at most.
        let (tx, rx) = std::sync::mpsc::sync_channel::<(Range<u64>, Rows, Rows)>(1);
        let (spare_tx, spare_rx) = std::sync::mpsc::channel::<(Rows, Rows)>();
        let cases = cases.as_ref();
        let mut store = |rx: std::sync::mpsc::Receiver<(Range<u64>, Rows, Rows)>| -> Result<()> {
            for (range, rows, case_rows) in rx {
                let file = part_file(range.start);
                let mut df = schema.frame_of(&rows).context("building a part")?;
                let total = rows.fallbacks();
                // The chunk's cases first: a configurations part is listed only with
                // its cases part, in one write of the manifest.
                let case_part = match cases {
                    None => None,
                    Some((case_schema, per)) => {
                        let (first_id, rows) = (range.start * per, (range.end - range.start) * per);
                        let file = part_file(first_id);
                        let mut df = case_schema.frame_of(&case_rows).context("building a part")?;
                        let digest = writer.part(Phase::Cases, &file, &mut df)?;
                        let last_id = first_id + rows - 1;
                        let fallbacks = Default::default();
                        Some(Part { file, rows, first_id, last_id, fallbacks, digest })
                    }
                };
                // A closed channel: the pool has no more chunks to fill.
                let _ = spare_tx.send((rows, case_rows));
                let digest = writer.part(phase, &file, &mut df)?;
                if let (Some(part), Some(entry)) = (case_part, manifest.cases.as_mut()) {
                    entry.parts.push(part);
                    entry.parts.sort_by_key(|p| p.first_id);
                }
                let entry = manifest.phase_mut(phase).expect("the phase exists");
                let (first_id, last_id) = (range.start, range.end - 1);
                let fallbacks = results::summary::FallbackCounts::from(total)
                    .named()
                    .map(|(name, n)| (name.to_owned(), n))
                    .into();
                let rows = range.end - range.start;
                entry.parts.push(Part { file, rows, first_id, last_id, fallbacks, digest });
                entry.parts.sort_by_key(|p| p.first_id);
                writer.manifest(manifest)?;
            }
            Ok(())
        };
        let mut progress = Progress::Done;
        std::thread::scope(|scope| {
            let storing = scope.spawn(move || store(rx));
            for range in missing {
                if self.stop.load(Ordering::SeqCst) {
                    progress = Progress::Stopped;
                    break;
                }
                let (mut rows, mut case_rows) = spare_rx.try_recv().unwrap_or_else(|_| {
                    let case_rows = cases.map_or_else(|| schema.rows(0), |(c, _)| c.rows(0));
                    (schema.rows(0), case_rows)
                });
                let whole = evaluate_range(
                    &eval,
                    design,
                    range.clone(),
                    self.pool,
                    self.reporter,
                    &mut rows,
                    cases.map(|(c, _)| (c, &mut case_rows)),
                );
                // Stopped among a configuration's cases: the chunk (that configuration)
                // is not kept.
                if !whole {
                    progress = Progress::Stopped;
                    break;
                }
                // A closed channel: the writer failed; its error is returned below.
                if tx.send((range, rows, case_rows)).is_err() {
                    break;
                }
            }
            drop(tx);
            storing.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })?;
        Ok(progress)
    }
}

/// The manifest of a new run of `shard` of `study` (parsed from `study_toml`), with
/// no part yet: the slice of every phase the study has (`sensitivity`: the number
/// of evaluations of its `[sensitivity]` design), this build's version and numerics.
pub fn new_manifest(
    study: &Study,
    study_toml: String,
    shard: Shard,
    chunk_size: u64,
    sensitivity: Option<u64>,
) -> Manifest {
    Manifest {
        format: FORMAT,
        study: study.name.clone(),
        study_hash: study.hash(),
        study_toml,
        fitted: None,
        cabsweep_version: env!("CARGO_PKG_VERSION").to_owned(),
        numerics: fingerprint(),
        shard,
        chunk_size,
        configs: PhaseParts::new(study.len(), shard),
        sensitivity: sensitivity.map(|n| PhaseParts::new(n, shard)),
        optimize: None,
        cases: study
            .robust
            .as_ref()
            .filter(|r| r.keep_cases)
            .map(|r| PhaseParts::cases_of(&PhaseParts::new(study.len(), shard), r.cases() as u64)),
        compute: Compute { wall_time_s: 0.0, threads: 0, host: host_name() },
        tables: Default::default(),
        plots: Default::default(),
        ranked: false,
        complete: false,
    }
}

/// The numbers a set of parts was computed by: the cabsweep version and the
/// numerics fingerprint.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Numbers {
    /// `cabsweep_version`.
    pub version: String,
    /// `numerics`.
    pub numerics: String,
}

impl Numbers {
    /// This build's, on this machine.
    pub fn this_build() -> Self {
        Self { version: env!("CARGO_PKG_VERSION").to_owned(), numerics: fingerprint() }
    }

    /// Those of the parts listed by `m`.
    pub fn of(m: &Manifest) -> Self {
        Self { version: m.cabsweep_version.clone(), numerics: m.numerics.clone() }
    }
}

/// Why the parts listed by manifest `earlier` must not be joined with parts of the
/// study of hash `study_hash` computed by `numbers`: another study, or other
/// numbers. `what` says where they are, e.g. the folder. (Which shard they are is
/// for the caller: resume wants the same one, merge every one.)
pub fn check_compatible(
    earlier: &Manifest,
    study_hash: &str,
    numbers: &Numbers,
    what: &str,
) -> Result<()> {
    if earlier.study_hash != study_hash {
        fail!(
            Inconsistent,
            "{what} was computed from a different study (study hash {} there, {study_hash} now): joining them would mix two studies",
            earlier.study_hash,
        );
    }
    if Numbers::of(earlier) != *numbers {
        fail!(
            Inconsistent,
            "{what} was computed by cabsweep {} (numerics {}), not by cabsweep {} (numerics {}): joining them would mix numbers from two builds",
            earlier.cabsweep_version,
            earlier.numerics,
            numbers.version,
            numbers.numerics
        );
    }
    Ok(())
}

/// Drops from `m` (the manifest of `dir`) every part that is not whole, so that a
/// resumed run computes it again; returns why each was dropped.
pub fn drop_damaged(dir: &Path, m: &mut Manifest) -> Vec<String> {
    let mut notes = Vec::new();
    for phase in Phase::EVERY {
        let Some(p) = m.phase_mut(phase) else { continue };
        p.parts.retain(|part| {
            let source = Source { path: part_path(dir, phase, part), part: part.clone() };
            match verify(&source, phase) {
                Ok(()) => true,
                Err(e) => {
                    notes.push(format!("{e}; computing it again"));
                    false
                }
            }
        });
    }
    keep_cases_with_their_configs(m);
    notes
}

/// Keeps only the configurations parts whose `[robust]` cases part is listed too,
/// and the other way round (a part dropped as damaged takes its partner with it, so
/// that the chunk is computed again whole).
fn keep_cases_with_their_configs(m: &mut Manifest) {
    let Some(cases) = &m.cases else { return };
    let per = cases.evaluations / m.configs.evaluations.max(1);
    let case_firsts: std::collections::BTreeSet<(u64, u64)> =
        cases.parts.iter().map(|p| (p.first_id, p.rows)).collect();
    m.configs.parts.retain(|p| case_firsts.contains(&(p.first_id * per, p.rows * per)));
    let config_firsts: std::collections::BTreeSet<(u64, u64)> =
        m.configs.parts.iter().map(|p| (p.first_id * per, p.rows * per)).collect();
    if let Some(cases) = &mut m.cases {
        cases.parts.retain(|p| config_firsts.contains(&(p.first_id, p.rows)));
    }
}
