//! The end of a run, shared by `run` and `merge`: verify, rank every
//! configuration, run the sensitivity analysis's streaming pass, write the curves
//! of the best and the summary, and mark the manifest ranked (the binary marks it
//! complete once the plots and the report are drawn).

use crate::error::{Context, Error, Result};
use polars::prelude::DataFrame;
use rayon::prelude::*;
use results::layout::Phase;
use results::layout::{CURVES, OPTIMUM, RANKS, SENSITIVITY, SUMMARY};
use results::manifest::{Manifest, Part, PhaseParts};
use results::ranking::{Ranked, rank_into};
use results::reader::{Rows, front_columns, front_of};
use results::schema::Record;
use results::schema::{Schema, column_name, rankings};
use results::store::{Source, check_tiling, part_sources};
use results::summary::{self, Summary};
use results::tables::{Curve, CurvesTable};
use results::writer::ResultsWriter;
use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE, VDV_ACTION_VALUE, VDV_LIMIT_VALUE};
use solver_core::fast::Scratch;
use solver_core::frf::frf;
use solver_core::{Dof, Input, Model, Params};
use study_spec::Study;

use std::collections::{BTreeMap, BTreeSet};

use crate::design::{Design, Grid};
use crate::evaluate::Evaluator;
use crate::evaluate::baseline_record;
use crate::sensitivity::{Analysis, analyse};
use crate::verify::{self, Check, check, check_record};

/// How many failed configurations the summary lists.
pub const FAILURES_LISTED: usize = 10;

/// What was finished, for the caller to report.
pub struct Finished {
    /// The ranking pass's findings.
    pub ranked: Ranked,
    /// The sensitivity analysis, if the study has one.
    pub analysis: Option<Analysis>,
    /// The summary written.
    pub summary: Summary,
    /// Configurations whose fast-route numbers were off and were replaced by the
    /// reference route's.
    pub replaced: u64,
    /// `[optimize]`'s searches replayed from an earlier finish's parts, of all its
    /// searches (`(0, 0)` without).
    pub searches_replayed: (u64, u64),
    /// The manifest written, ranked: the caller marks it complete once the plots and
    /// the report are drawn too.
    pub manifest: Manifest,
}

/// Where the parts to finish are, and what computing them took.
pub struct Inputs<'a> {
    /// The configurations' parts, in id order (possibly in several shard folders).
    pub configs: &'a [Source],
    /// The sensitivity evaluations' parts, in id order.
    pub sensitivity: &'a [Source],
    /// The `compute` section of the summary (wall time, threads, hosts; per shard for
    /// a merge).
    pub compute: summary::Compute,
    /// What the verification checks (see [`crate::verify`]).
    pub verify: verify::Settings,
    /// The measurements phase, run before the sweep (none without measurements,
    /// and in a merge: a study with measurements is not sharded).
    pub measured: Option<&'a crate::calibrate::Outcome>,
}

/// Verifies the fast route on the sample, the best and the Pareto fronts (see
/// [`crate::verify`]), ranks the configurations into `out` with the corrections,
/// runs the sensitivity pass and writes its table, writes curves and summary, and
/// writes `manifest` with the ranked parts and the tables' digests, marked ranked
/// (not yet complete: the caller draws the plots and the report first).
pub fn finish(
    study: &Study,
    inputs: &Inputs<'_>,
    out: &ResultsWriter,
    mut manifest: Manifest,
    pool: &rayon::ThreadPool,
) -> Result<Finished> {
    let slice = manifest.configs.start..manifest.configs.end;
    check_tiling(inputs.configs, slice.clone(), "configurations")?;
    let schema = Schema::configs(study);
    let sampled = verify::sample(slice, study.len(), inputs.verify.fraction);
    let mut checked = Checked {
        study,
        out,
        keep: study.rank.top.max(study.curves_top),
        verifier: Verifier {
            study,
            schema: &schema,
            pool,
            tolerance: inputs.verify.tolerance,
            // A shard's ranking and fronts are only of its slice: the best of the
            // whole are checked by the merge (so that a merge holds what an unsharded
            // run holds).
            reported: manifest.shard.is_whole(),
            checks: Vec::new(),
        },
        replaced: BTreeMap::new(),
    };
    let ranked = checked.rank_verified(&sampled, inputs.configs)?;
    let ranked = checked.robust_best(ranked)?;
    let (ranked, pareto) = checked.fronts(ranked, pool)?;
    let Checked { verifier, replaced, .. } = checked;
    let mut checks = verifier.checks;
    checks.sort_by_key(|c| c.id);
    let verification = verify::summary(&checks, sampled.len(), inputs.verify, &schema.metrics);

    let mut tables = BTreeMap::new();
    // The analysis and the optimisation need the whole design (the optimisation
    // starts from its best): a shard leaves them to the merge.
    let whole = manifest.shard.is_whole();
    let analysis = if whole {
        analyse(study, inputs.sensitivity, pool).context("sensitivity analysis")?
    } else {
        None
    };
    if let Some(a) = &analysis {
        tables.insert(SENSITIVITY.to_owned(), out.parquet(SENSITIVITY, &mut a.table.frame()?)?);
    }
    let written = part_sources(out.dir(), Phase::Configs, &ranked.parts);
    let optimized = if whole {
        // Each search's part is listed as the search ends, so that a finish cut short
        // replays the searches that ended.
        let earlier = manifest.optimize.take().map(|p| p.parts).unwrap_or_default();
        let listed = std::sync::Mutex::new(&mut manifest);
        let list = |part: &Part| -> Result<()> {
            let mut m = listed.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let o = m.optimize.get_or_insert_with(|| PhaseParts {
                evaluations: 0,
                start: 0,
                end: 0,
                parts: Vec::new(),
            });
            o.parts.push(part.clone());
            o.parts.sort_by_key(|p| p.first_id);
            o.end = o.end.max(part.last_id + 1);
            o.evaluations = o.end;
            Ok(out.manifest(&m)?)
        };
        let listing = crate::optimize::Listing { earlier, list: &list };
        crate::optimize::optimize(study, &written, out, pool, inputs.verify, &listing)
            .context("optimisation")?
    } else {
        None
    };
    if let Some(o) = &optimized {
        tables.insert(OPTIMUM.to_owned(), o.optimum_digest.clone());
    }
    let (baseline, curves) = curves(study, &ranked, out, pool, &mut tables)?;
    tables.insert(RANKS.to_owned(), ranked.ranks_digest.clone());
    let found = Found {
        baseline,
        curves,
        verification,
        fallbacks: fallbacks(&manifest)?,
        pareto: pareto.unwrap_or_default(),
        sensitivity: analysis.as_ref().map(|a| a.summary.clone()),
        optimize: optimized.as_ref().map(|o| o.summary.clone()),
    };
    let mut summary = summary_of(study, &ranked, &inputs.compute, found);
    if let Some(m) = inputs.measured {
        summary.measurements = Some(m.measurements.clone());
        summary.calibration = m.calibration.clone();
        tables.extend(m.tables.clone());
    }
    misses_and_cases(study, &ranked, &written, &mut summary)?;
    tables.insert(SUMMARY.to_owned(), out.summary(&summary)?);
    manifest.configs.parts = ranked.parts.clone();
    manifest.tables = tables;
    let searches_replayed = optimized.as_ref().map_or((0, 0), |o| o.replayed);
    manifest.optimize = optimized.map(|o| o.parts);
    manifest.ranked = true;
    out.manifest(&manifest)?;
    let replaced = replaced.len() as u64;
    Ok(Finished { ranked, analysis, summary, replaced, searches_replayed, manifest })
}

/// The ranking with the verification beside it: the configurations the fast route
/// got wrong replaced by the reference route's records, ranked again until every
/// reported configuration is checked.
struct Checked<'a> {
    study: &'a Study,
    out: &'a ResultsWriter,
    /// Configurations listed per ranking (the best and the curves).
    keep: usize,
    verifier: Verifier<'a>,
    /// The reference route's records of the configurations it corrected.
    replaced: BTreeMap<u64, Record>,
}

impl Checked<'_> {
    /// Step 1: the keyed sample `sampled` checked, then `configs` ranked into the
    /// folder, each ranking's best checked as the pass finds it.
    fn rank_verified(&mut self, sampled: &[u64], configs: &[Source]) -> Result<Ranked> {
        let fixes = self.verifier.check_new(sampled, true, false);
        self.replaced.extend(fixes.into_iter().map(|r| (r.id, r)));
        self.rank(configs)
    }

    /// Ranks `configs` into the folder with the replacements so far, checking each
    /// ranking's best on its own evaluation.
    fn rank(&mut self, configs: &[Source]) -> Result<Ranked> {
        let Checked { study, out, keep, verifier, replaced } = self;
        let check = &mut |ids: &[u64]| Ok(verifier.check_new(ids, false, false));
        Ok(rank_into(study, configs, out, *keep, FAILURES_LISTED, replaced, check)?)
    }

    /// The ranking again over its own parts, with `fixes` replacing their records.
    fn rerank(&mut self, ranked: &Ranked, fixes: Vec<Record>) -> Result<Ranked> {
        self.replaced.extend(fixes.into_iter().map(|r| (r.id, r)));
        let written = part_sources(self.out.dir(), Phase::Configs, &ranked.parts);
        self.rank(&written)
    }

    /// Step 2, with `[robust]`: each ranking's best has its cases checked by the
    /// reference route too (as many evaluations again as it has cases: the best
    /// alone), ranked again until the best are checked.
    fn robust_best(&mut self, mut ranked: Ranked) -> Result<Ranked> {
        if self.study.robust.is_none() {
            return Ok(ranked);
        }
        loop {
            let best: Vec<u64> =
                ranked.best.iter().filter_map(|b| b.first()).map(|r| r.id).collect();
            let fixes = self.verifier.check_new(&best, false, true);
            if fixes.is_empty() {
                return Ok(ranked);
            }
            ranked = self.rerank(&ranked, fixes)?;
        }
    }

    /// Step 3, with `[rank] pareto`: the fronts over the ranked parts, their members
    /// checked; one the fast route got wrong takes the reference route's record, and
    /// the ranking and the fronts are redone.
    fn fronts(
        &mut self,
        mut ranked: Ranked,
        pool: &rayon::ThreadPool,
    ) -> Result<(Ranked, Option<Vec<summary::Front>>)> {
        if self.study.rank.pareto.is_empty() || ranked.parts.is_empty() {
            return Ok((ranked, None));
        }
        loop {
            let written = part_sources(self.out.dir(), Phase::Configs, &ranked.parts);
            let (fronts, members) = pareto_fronts(self.study, &written, pool)?;
            let fixes = self.verifier.check_new(&members, false, false);
            if fixes.is_empty() {
                return Ok((ranked, Some(fronts)));
            }
            ranked = self.rerank(&ranked, fixes)?;
        }
    }
}

/// The curves step: `curves.parquet` of the baseline and each ranking's best
/// (`[output] curves_top` of each, each once) written into `out` and its digest
/// into `tables`; the baseline (evaluated once, its `[robust]` cases as many as a
/// configuration's) and the configurations drawn, as the summary lists them.
fn curves(
    study: &Study,
    ranked: &Ranked,
    out: &ResultsWriter,
    pool: &rayon::ThreadPool,
    tables: &mut BTreeMap<String, String>,
) -> Result<(summary::Configuration, Vec<summary::Configuration>)> {
    let schema = Schema::configs(study);
    let mut curve_configs = vec![(None, study.base)];
    let record = pool.install(|| baseline_record(study, &schema));
    let baseline = summary::Configuration::of(&schema, &record, None, None);
    let mut curve_records = vec![baseline.clone()];
    for best in &ranked.best {
        for r in best.iter().filter(|r| r.is_ok()).take(study.curves_top) {
            if !curve_configs.iter().any(|(id, _)| *id == Some(r.id)) {
                curve_configs.push((Some(r.id), r.params));
                curve_records.push(summary::Configuration::of(&schema, r, Some(r.id), None));
            }
        }
    }
    let digest = out.parquet(CURVES, &mut curves_table(study, &curve_configs).frame()?)?;
    tables.insert(CURVES.to_owned(), digest);
    Ok((baseline, curve_records))
}

/// The summary's sections over the ranked parts `written`: a ranking with nothing
/// feasible says how close it came (a shard whose slice is empty has no part and
/// nothing to miss by), and `[robust]` what its cases were.
fn misses_and_cases(
    study: &Study,
    ranked: &Ranked,
    written: &[Source],
    summary: &mut Summary,
) -> Result<()> {
    if !study.constraints.is_empty() && !ranked.parts.is_empty() {
        for r in summary.rankings.iter_mut().filter(|r| r.best.is_empty()) {
            r.nearest_misses = Some(nearest_misses(study, written, &r.metric_column)?);
        }
    }
    if let Some(r) = &study.robust {
        let ok = ranked.rows - ranked.failed;
        summary.robust = Some(crate::robust::summary(r, written, ok).context("[robust]")?);
    }
    Ok(())
}

/// How many nearest misses a ranking with nothing feasible lists.
pub const MISSES_LISTED: usize = 5;

/// How close the configurations of `configs` come to meeting `study`'s bounds, by
/// ranking column `metric` ([`results::reader::nearest_misses`]).
pub fn nearest_misses(
    study: &Study,
    configs: &[Source],
    metric: &str,
) -> Result<summary::NearestMisses> {
    let axes: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    let (order, bounds) = (study.rank.order, &study.constraints);
    Ok(results::reader::nearest_misses(configs, metric, order, &axes, bounds, MISSES_LISTED)?)
}

/// The `fallbacks` section of the summary: per phase, how often the fast route fell
/// back to a safer computation, summed over the parts.
fn fallbacks(m: &Manifest) -> Result<summary::Fallbacks> {
    let phase = |p: &results::manifest::PhaseParts| {
        summary::FallbackCounts::from_named(&p.fallbacks()).map_err(Error::Inconsistent)
    };
    Ok(summary::Fallbacks {
        definition: "per phase, over its evaluations: pivoted_lanes, frequencies whose L D L^T failed its pivot test and were solved again by the pivoted LU; qr_spectra, spectra the Rayleigh functional iteration could not vouch for, computed by Francis QR; faer_spectra, spectra handed on from QR to faer; unconverged_refinements, peak refinements stopped at the iteration limit (the best point so far reported); unconverged_integrals, days whose integrals stopped at the panel limit (the sums so far reported); quadrature_days, days with a closed form whose sums would have lost more than 1e-9, integrated by quadrature instead".to_owned(),
        configs: phase(&m.configs)?,
        sensitivity: m.sensitivity.as_ref().map(phase).transpose()?,
    })
}

/// A drum point of `study` as the summary lists it.
fn drum_point(study: &Study, d: usize) -> summary::DrumPoint {
    let p = study.excitation.drums[d];
    summary::DrumPoint {
        tag: study.drum_tags[d].clone(),
        frequency_hz: p.freq_hz,
        amplitude_m: p.amplitude,
    }
}

/// The summary's sections that are found after the ranking pass.
struct Found {
    /// The baseline, as the summary lists it (before its verdict).
    baseline: summary::Configuration,
    curves: Vec<summary::Configuration>,
    verification: summary::Verification,
    fallbacks: summary::Fallbacks,
    pareto: Vec<summary::Front>,
    sensitivity: Option<summary::SensitivitySummary>,
    optimize: Option<summary::OptimizeSummary>,
}

/// The summary of `study` from the ranking pass, what the computing took and the
/// rest that was `found`.
fn summary_of(study: &Study, ranked: &Ranked, compute: &summary::Compute, found: Found) -> Summary {
    let schema = Schema::configs(study);
    let axes = study
        .axes
        .iter()
        .map(|a| summary::Axis {
            name: a.name.clone(),
            values: a.values.clone(),
            effect: a.effect.to_string(),
        })
        .collect();
    let sampling = study.sampling.as_ref().map(|s| {
        let s = s.spec();
        summary::Sampling { method: s.method, samples: s.samples, seed: s.seed }
    });
    let rankings = rankings(study)
        .into_iter()
        .zip(&ranked.best)
        .map(|(rc, best)| summary::Ranking {
            best: best
                .iter()
                .take(study.rank.top)
                .enumerate()
                .map(|(k, r)| {
                    let mut c =
                        summary::Configuration::of(&schema, r, Some(r.id), Some(k as u64 + 1));
                    c.verdict =
                        crate::verdict::judge(study, study.rank.by, rc.drum.unwrap_or(0), &c);
                    c
                })
                .collect(),
            drum: rc.drum.map(|d| drum_point(study, d)),
            rank_column: rc.name,
            metric_column: rc.metric_column,
            nearest_misses: None,
        })
        .collect();
    let mut baseline = found.baseline;
    baseline.verdict = crate::verdict::judge(study, study.rank.by, 0, &baseline);
    let operations: Vec<summary::Operation> = study
        .excitation
        .operations
        .iter()
        .zip(&study.operation_names)
        .map(|(o, name)| summary::Operation {
            name: name.clone(),
            speed_kmh: o.speed * 3.6,
            gd0_m3: o.gd0,
            waviness: o.waviness,
            direction: o.direction.name().to_owned(),
            drum_hz: o.drum.map(|d| d.freq_hz),
            hours: o.hours,
        })
        .collect();
    let exposure = (!operations.is_empty()).then(|| summary::Exposure {
        operations,
        action_value_m_s2: ACTION_VALUE,
        limit_value_m_s2: LIMIT_VALUE,
        vdv_action_value_m_s1_75: VDV_ACTION_VALUE,
        vdv_limit_value_m_s1_75: VDV_LIMIT_VALUE,
        verdicts: "a8_verdict of a configuration: below_action (A(8) <= 0.5 m/s^2), between_action_and_limit (<= 1.15), above_limit (Directive 2002/44/EC)".to_owned(),
    });
    Summary {
        format: summary::FORMAT,
        study: study.name.clone(),
        description: study.description.clone(),
        study_hash: study.hash(),
        cabsweep_version: env!("CARGO_PKG_VERSION").to_owned(),
        counts: summary::Counts {
            configurations: ranked.rows,
            ok: ranked.rows - ranked.failed,
            failed: ranked.failed,
        },
        failures: ranked
            .first_failures
            .iter()
            .map(|(id, s)| summary::Failure { config_id: *id, status: s.clone() })
            .collect(),
        compute: compute.clone(),
        axes,
        sampling,
        excitation: summary::Excitation {
            road_amplitude_m: study.excitation.road_amplitude,
            road_band_hz: [study.excitation.band.lo_hz, study.excitation.band.hi_hz],
        },
        exposure,
        constraints: constraints(study, ranked),
        rank: summary::Rank {
            by: study.metric_label(study.rank.by),
            order: study.rank.order,
            top: study.rank.top,
            unit: study.metric_unit(study.rank.by).to_owned(),
        },
        rankings,
        baseline,
        curves: found.curves,
        verification: found.verification,
        fallbacks: found.fallbacks,
        pareto: found.pareto,
        sensitivity: found.sensitivity,
        optimize: found.optimize,
        robust: None,
        measurements: None,
        calibration: None,
    }
}

/// The `constraints` section of the summary: each bound and how many evaluated
/// configurations it removed (one that violates two bounds counts for both), and
/// how many are feasible.
fn constraints(study: &Study, ranked: &Ranked) -> summary::Constraints {
    let bounds = study
        .constraints
        .iter()
        .zip(&ranked.removed)
        .map(|(b, n)| {
            let min = (b.side == study_spec::Side::Min).then_some(b.value);
            let max = (b.side == study_spec::Side::Max).then_some(b.value);
            summary::BoundSummary {
                name: b.name(),
                column: b.column.clone(),
                min,
                max,
                removed: *n,
            }
        })
        .collect();
    summary::Constraints {
        rule: "a configuration is feasible when it was evaluated and every bound holds (a missing value holds none); rankings list the feasible first (rank 1 the best feasible), then the infeasible by the same metric; the best lists and the Pareto fronts are of the feasible alone".to_owned(),
        bounds,
        feasible: ranked.feasible,
        infeasible: ranked.rows - ranked.failed - ranked.feasible,
    }
}

/// The checks of the verification so far, and how to run more.
struct Verifier<'a> {
    study: &'a Study,
    schema: &'a Schema,
    pool: &'a rayon::ThreadPool,
    tolerance: f64,
    /// Whether the configurations reported (best, fronts) are checked here.
    reported: bool,
    checks: Vec<Check>,
}

impl Verifier<'_> {
    /// Checks those of `ids` not checked before (reported ones only where `reported`
    /// allows, the sample always when `sample`), with their `[robust]` cases by the
    /// reference route too where `robust`; returns the reference route's records of
    /// those the fast route got wrong.
    fn check_new(&mut self, ids: &[u64], sample: bool, robust: bool) -> Vec<Record> {
        if !sample && !self.reported {
            return Vec::new();
        }
        // A configuration checked without its cases is checked again with them (its
        // fast route's record, its cases' statistics with it, taken from that check).
        let done: BTreeSet<u64> =
            self.checks.iter().filter(|c| !robust || c.robust_checked).map(|c| c.id).collect();
        // Each once (two rankings may have one best).
        let new: Vec<u64> = ids
            .iter()
            .copied()
            .filter(|id| !done.contains(id))
            .collect::<BTreeSet<u64>>()
            .into_iter()
            .collect();
        let mut before: BTreeMap<u64, Record> = BTreeMap::new();
        self.checks.retain(|c| {
            let again = new.contains(&c.id);
            if again {
                before.insert(c.id, c.fast.clone());
            }
            !again
        });
        let (schema, grid) = (self.schema, Grid(self.study));
        let eval = Evaluator::of(self.study, schema).cases_in_parallel();
        let found: Vec<Check> = self.pool.install(|| {
            new.par_iter()
                .map_init(Scratch::default, |scratch, &id| match before.get(&id) {
                    Some(fast) => check_record(&eval, id, fast.clone(), robust),
                    None => {
                        let (values, params) = grid.point(id);
                        check(&eval, id, id, values, params, scratch, robust)
                    }
                })
                .collect()
        });
        let fixes = found
            .iter()
            .filter(|c| c.deviates(self.tolerance))
            .map(|c| c.reference.clone())
            .collect();
        self.checks.extend(found);
        fixes
    }
}

/// The Pareto front of `[rank] pareto` at each drum point, and the ids of their
/// members.
fn pareto_fronts(
    study: &Study,
    configs: &[Source],
    pool: &rayon::ThreadPool,
) -> Result<(Vec<summary::Front>, Vec<u64>)> {
    let axes: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    let per_drum = study.rank.pareto.iter().any(|m| m.per_drum());
    let drums = if per_drum { study.drum_tags.len() } else { 1 };
    let objectives: Vec<Vec<String>> = (0..drums)
        .map(|d| study.rank.pareto.iter().map(|&m| column_name(study, m, d)).collect())
        .collect();
    // Over the feasible configurations (all, without bounds), read once for every drum.
    let mut all: Vec<String> = Vec::new();
    for c in objectives.iter().flatten() {
        if !all.contains(c) {
            all.push(c.clone());
        }
    }
    let feasible = Rows::Feasible.read_sources(configs, &front_columns(&all, &axes))?;
    // The drum points' fronts side by side.
    let fronts = pool.install(|| {
        objectives
            .par_iter()
            .map(|columns| front_of(&feasible, columns, &axes, None))
            .collect::<results::Result<Vec<DataFrame>>>()
    })?;
    let (mut out, mut members) = (Vec::new(), Vec::new());
    for ((d, columns), df) in objectives.iter().enumerate().zip(fronts) {
        let ids = df.column("config_id")?.u64()?;
        let value = |c: &str, i: usize| -> Result<Option<f64>> { Ok(df.column(c)?.f64()?.get(i)) };
        let mut front = Vec::new();
        for i in 0..df.height() {
            let Some(id) = ids.get(i) else { continue };
            members.push(id);
            let mut axis_values = BTreeMap::new();
            for a in &axes {
                axis_values.insert(a.clone(), value(a, i)?.unwrap_or(f64::NAN));
            }
            let mut values = BTreeMap::new();
            for c in columns {
                values.insert(c.clone(), value(c, i)?);
            }
            front.push(summary::FrontMember {
                config_id: id,
                axes: axis_values,
                objectives: values,
            });
        }
        out.push(summary::Front {
            drum: per_drum.then(|| drum_point(study, d)),
            objectives: columns.clone(),
            front,
        });
    }
    Ok((out, members))
}

/// The `curves.parquet` table for `configs`: `(config_id, params)`, `None` for the
/// baseline; the road over the study's band, the drum over the table's drum band
/// ([`CurvesTable`]).
pub fn curves_table(study: &Study, configs: &[(Option<u64>, Params)]) -> CurvesTable {
    let mut curves = Vec::new();
    for &(config_id, params) in configs {
        let Ok(model) = Model::new(params) else { continue };
        for input in [Input::Road, Input::Drum] {
            let points = frf(&model, input, &CurvesTable::frequencies(study, input));
            for output in Dof::ALL {
                let i = output.index();
                curves.push(Curve {
                    config_id,
                    input,
                    output,
                    freq_hz: points.iter().map(|p| p.freq_hz).collect(),
                    acc_per_unit: points.iter().map(|p| p.acc[i]).collect(),
                    re: points.iter().map(|p| p.h[i].re).collect(),
                    im: points.iter().map(|p| p.h[i].im).collect(),
                });
            }
        }
    }
    CurvesTable { curves }
}

#[cfg(test)]
mod tests {
    use super::*;
    use results::manifest::Shard;
    use solver_core::frf::{omega, transfer_state_space};

    fn paper() -> Study {
        Study::from_toml(include_str!("../../../studies/paper-alpha.toml"), "paper-alpha.toml")
            .unwrap()
    }

    fn part(first_id: u64, fallbacks: &[(&str, u64)]) -> Part {
        Part {
            file: format!("part-{first_id}.parquet"),
            rows: 1,
            first_id,
            last_id: first_id,
            fallbacks: fallbacks.iter().map(|&(k, v)| (k.to_owned(), v)).collect(),
            digest: String::new(),
        }
    }

    #[test]
    fn the_fallbacks_section_sums_each_phase_s_parts_and_refuses_a_count_it_does_not_know() {
        let study = paper();
        let whole = Shard { index: 0, count: 1 };
        let mut m = crate::driver::new_manifest(&study, String::new(), whole, 4, Some(2));
        m.configs.parts = vec![
            part(0, &[("pivoted_lanes", 2)]),
            part(4, &[("pivoted_lanes", 3), ("qr_spectra", 1)]),
        ];
        let f = fallbacks(&m).unwrap();
        assert_eq!(
            (f.configs.pivoted_lanes, f.configs.qr_spectra, f.configs.faer_spectra),
            (5, 1, 0)
        );
        assert_eq!(f.sensitivity.map(|s| s.pivoted_lanes), Some(0));
        m.configs.parts.push(part(8, &[("lost_frames", 1)]));
        let e = fallbacks(&m).unwrap_err().to_string();
        assert!(e.contains("lost_frames"), "{e}");
    }

    #[test]
    fn the_curves_are_the_state_space_route_s_transfers_and_skip_a_roller_that_is_none() {
        // Each curve against the transfer of the first-order (state-space) form,
        // a second solution route: re and im within 1e-9 of the largest magnitude,
        // the acceleration w^2 |H| within 1e-12 relative of the curve's own H.
        let study = paper();
        let good = study.base;
        let mut bad = study.base;
        bad.set(solver_core::Param::ALL[0], -1.0);
        let table = curves_table(&study, &[(None, good), (Some(7), bad)]);
        assert_eq!(table.curves.len(), 2 * Dof::ALL.len(), "the invalid roller has no curves");
        let model = Model::new(good).unwrap();
        for c in &table.curves {
            assert_eq!(c.config_id, None);
            assert_eq!(c.freq_hz, CurvesTable::frequencies(&study, c.input));
            let i = c.output.index();
            let refs: Vec<_> = c
                .freq_hz
                .iter()
                .map(|&f| transfer_state_space(&model, c.input, omega(f))[i])
                .collect();
            let scale = refs.iter().map(|h| h.norm()).fold(0.0, f64::max);
            for (k, h) in refs.iter().enumerate() {
                assert!(
                    (c.re[k] - h.re).abs() <= 1e-9 * scale,
                    "{:?} {:?} re at {}",
                    c.input,
                    c.output,
                    c.freq_hz[k]
                );
                assert!(
                    (c.im[k] - h.im).abs() <= 1e-9 * scale,
                    "{:?} {:?} im at {}",
                    c.input,
                    c.output,
                    c.freq_hz[k]
                );
                let acc = omega(c.freq_hz[k]).powi(2) * c.re[k].hypot(c.im[k]);
                assert!((c.acc_per_unit[k] - acc).abs() <= 1e-12 * acc, "acc at {}", c.freq_hz[k]);
            }
        }
    }
}
