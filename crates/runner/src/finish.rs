//! The end of a run, shared by `run` and `merge`: rank every configuration, run
//! the sensitivity analysis's streaming pass, write the curves of the best, the
//! summary, and mark the manifest complete.

use anyhow::{Context, Result};
use polars::prelude::{Column, DataFrame};
use results::layout::Phase;
use results::layout::{CURVES, SENSITIVITY, SUMMARY};
use results::manifest::Manifest;
use results::ranking::{Ranked, rank_into};
use results::reader::{Rows, front_columns, front_of};
use results::schema::Record;
use results::schema::{Schema, column_name, rankings};
use results::store::{Source, check_tiling, part_sources};
use results::writer::ResultsWriter;
use serde_json::{Value, json};
use solver_core::exposure::{
    ACTION_VALUE, LIMIT_VALUE, VDV_ACTION_VALUE, VDV_LIMIT_VALUE, Verdict,
};
use solver_core::frf::frf;
use solver_core::peaks::Band;
use solver_core::{Dof, Input, Metric, Model, Params};
use study_spec::{Order, Study};

use std::collections::{BTreeMap, BTreeSet};

use rayon::prelude::*;
use solver_core::fast::Scratch;

use crate::design::{Design, Grid};
use crate::evaluate::baseline_record;
use crate::sensitivity::{Analysis, analyse};
use crate::verify::{self, Check, check};

/// Frequencies per curve: over the road band, and for the drum up to [`DRUM_CURVE_MAX_HZ`].
pub const CURVE_POINTS: usize = 300;
/// Upper end of the drum transmissibility curves, Hz.
pub const DRUM_CURVE_MAX_HZ: f64 = 60.0;

/// How many failed configurations the summary lists.
pub const FAILURES_LISTED: usize = 10;

/// What was finished, for the caller to report.
pub struct Finished {
    /// The ranking pass's findings.
    pub ranked: Ranked,
    /// The sensitivity analysis, if the study has one.
    pub analysis: Option<Analysis>,
    /// The `verification` section of the summary.
    pub verification: Value,
    /// Configurations whose fast-route numbers were off and were replaced by the
    /// reference route's.
    pub replaced: u64,
}

/// Where the parts to finish are, and what computing them took.
pub struct Inputs<'a> {
    /// The configurations' parts, in id order (possibly in several shard folders).
    pub configs: &'a [Source],
    /// The sensitivity evaluations' parts, in id order.
    pub sensitivity: &'a [Source],
    /// The `compute` section of the summary (wall time, threads, hosts; per shard for
    /// a merge).
    pub compute: Value,
    /// What the verification checks (see [`crate::verify`]).
    pub verify: verify::Settings,
}

/// Verifies the fast route on the sample, the best and the Pareto fronts (see
/// [`crate::verify`]), ranks the configurations into `out` with the corrections,
/// runs the sensitivity pass and writes its table, writes curves and summary, and
/// writes `manifest` with the ranked parts, marked complete.
pub fn finish(
    study: &Study,
    inputs: &Inputs<'_>,
    out: &ResultsWriter,
    mut manifest: Manifest,
    pool: &rayon::ThreadPool,
) -> Result<Finished> {
    let keep = study.rank.top.max(study.curves_top);
    let slice = manifest.configs.start..manifest.configs.end;
    check_tiling(inputs.configs, slice.clone(), "configurations")?;

    // Verification: the keyed sample first, then the best of each ranking and the
    // members of the fronts, each by both routes; where the fast route is off, the
    // reference route's record. The results depend on the sample and the ranking
    // alone, so finishing again (a resume, a merge) holds the same.
    let columns = Schema::configs(study).metrics;
    let sampled = verify::sample(slice, study.len(), inputs.verify.fraction);
    let mut v = Verifier {
        study,
        columns: &columns,
        pool,
        tolerance: inputs.verify.tolerance,
        // A shard's ranking and fronts are only of its slice: the best of the whole are
        // checked by the merge (so that a merge holds what an unsharded run holds).
        reported: manifest.shard.is_whole(),
        checks: Vec::new(),
    };
    let mut replaced: BTreeMap<u64, Record> =
        v.check_new(&sampled, true).into_iter().map(|r| (r.id, r)).collect();
    let mut ranked =
        rank_into(study, inputs.configs, out, keep, FAILURES_LISTED, &mut replaced, &mut |ids| {
            Ok(v.check_new(ids, false))
        })?;
    // The Pareto fronts, over the ranked parts: a member the fast route got wrong
    // takes the reference route's record, and the ranking and fronts are redone.
    let mut pareto = None;
    if !study.rank.pareto.is_empty() && !ranked.parts.is_empty() {
        loop {
            let written = part_sources(out.dir(), Phase::Configs, &ranked.parts);
            let (fronts, members) = pareto_json(study, &written, pool)?;
            let fixes = v.check_new(&members, false);
            if fixes.is_empty() {
                pareto = Some(fronts);
                break;
            }
            replaced.extend(fixes.into_iter().map(|r| (r.id, r)));
            ranked = rank_into(
                study,
                &written,
                out,
                keep,
                FAILURES_LISTED,
                &mut replaced,
                &mut |ids| Ok(v.check_new(ids, false)),
            )?;
        }
    }
    let mut checks = v.checks;
    checks.sort_by_key(|c| c.id);
    let verification = verify::summary(&checks, sampled.len(), inputs.verify, &columns);
    // The analysis needs the whole design: a shard leaves it to the merge.
    let analysis = if manifest.shard.is_whole() {
        analyse(study, inputs.sensitivity, pool).context("sensitivity analysis")?
    } else {
        None
    };
    if let Some(a) = &analysis {
        let mut table = a.table.clone();
        out.parquet(SENSITIVITY, &mut table)?;
    }

    let mut curve_configs = vec![(None, study.base)];
    for best in &ranked.best {
        for r in best.iter().filter(|r| r.is_ok()).take(study.curves_top) {
            if !curve_configs.iter().any(|(id, _)| *id == Some(r.id)) {
                curve_configs.push((Some(r.id), r.params));
            }
        }
    }
    out.parquet(CURVES, &mut curves_frame(study, &curve_configs)?)?;
    let mut summary = summary_json(study, &ranked, &inputs.compute);
    summary["verification"] = verification.clone();
    summary["fallbacks"] = fallbacks_json(&manifest);
    if let Some(fronts) = pareto {
        summary["pareto"] = fronts;
    }
    if let Some(a) = &analysis {
        summary["sensitivity"] = a.summary.clone();
    }
    out.json(SUMMARY, &summary)?;
    manifest.configs.parts = ranked.parts.clone();
    manifest.complete = true;
    out.manifest(&manifest)?;
    let replaced = replaced.len() as u64;
    Ok(Finished { ranked, analysis, verification, replaced })
}

/// The `fallbacks` section of the summary: per phase, how often the fast route fell
/// back to a safer computation, summed over the parts.
fn fallbacks_json(m: &Manifest) -> Value {
    let phase = |p: &results::manifest::PhaseParts| {
        let mut counts: serde_json::Map<String, Value> = solver_core::Fallbacks::default()
            .named()
            .iter()
            .map(|(k, v)| ((*k).to_owned(), json!(v)))
            .collect();
        for (k, v) in p.fallbacks() {
            counts.insert(k, json!(v));
        }
        Value::Object(counts)
    };
    json!({
        "definition": "per phase, over its evaluations: pivoted_lanes, frequencies whose L D L^T failed its pivot test and were solved again by the pivoted LU; qr_spectra, spectra the Rayleigh functional iteration could not vouch for, computed by Francis QR; faer_spectra, spectra handed on from QR to faer; unconverged_refinements, peak refinements stopped at the iteration limit (the best point so far reported); unconverged_integrals, days whose integrals stopped at the panel limit (the sums so far reported)",
        "configs": phase(&m.configs),
        "sensitivity": m.sensitivity.as_ref().map(phase),
    })
}

fn summary_json(study: &Study, ranked: &Ranked, compute: &Value) -> Value {
    let schema = Schema::configs(study);
    let axes: Vec<Value> = study
        .axes
        .iter()
        .map(|a| json!({ "name": a.name, "values": a.values, "effect": a.effect.to_string() }))
        .collect();
    let sampling = study.sampling.as_ref().map(|s| {
        let s = s.spec();
        json!({ "method": format!("{:?}", s.method).to_lowercase(), "samples": s.samples, "seed": s.seed })
    });
    let verdict = |r: &results::schema::Record, json: &mut Value| {
        let a8 = schema.metrics.iter().position(|c| c.metric == Metric::A8);
        if let Some(a8) = a8.and_then(|j| r.values[j]) {
            json["a8"] = json!(a8);
            json["a8_verdict"] = json!(Verdict::of(a8).name());
        }
    };
    let rankings: Vec<Value> = rankings(study)
        .into_iter()
        .zip(&ranked.best)
        .map(|(rc, best)| {
            let top: Vec<Value> = best
                .iter()
                .take(study.rank.top)
                .enumerate()
                .map(|(k, r)| {
                    let mut j = schema.record_json(r, Some(k as u64 + 1), rc.drum);
                    verdict(r, &mut j);
                    j
                })
                .collect();
            let drum = rc.drum.map(|d| {
                let p = study.excitation.drums[d];
                json!({ "tag": study.drum_tags[d], "frequency_hz": p.freq_hz, "amplitude_m": p.amplitude })
            });
            json!({
                "rank_column": rc.name,
                "metric_column": rc.metric_column,
                "drum": drum,
                "best": top,
            })
        })
        .collect();
    let base_record = baseline_record(study, &schema);
    let mut baseline = schema.record_json(&base_record, None, None);
    baseline["config_id"] = Value::Null;
    baseline.as_object_mut().map(|o| o.remove("axes"));
    verdict(&base_record, &mut baseline);
    let operations: Vec<Value> = study
        .excitation
        .operations
        .iter()
        .zip(&study.operation_names)
        .map(|(o, name)| {
            json!({
                "name": name,
                "speed_kmh": o.speed * 3.6,
                "gd0_m3": o.gd0,
                "waviness": o.waviness,
                "direction": o.direction.name(),
                "drum_hz": o.drum.map(|d| d.freq_hz),
                "hours": o.hours,
            })
        })
        .collect();
    let exposure = (!operations.is_empty()).then(|| {
        json!({
            "operations": operations,
            "action_value_m_s2": ACTION_VALUE,
            "limit_value_m_s2": LIMIT_VALUE,
            "vdv_action_value_m_s1_75": VDV_ACTION_VALUE,
            "vdv_limit_value_m_s1_75": VDV_LIMIT_VALUE,
            "verdicts": "a8_verdict of a configuration: below_action (A(8) <= 0.5 m/s^2), between_action_and_limit (<= 1.15), above_limit (Directive 2002/44/EC)",
        })
    });
    json!({
        "study": study.name,
        "description": study.description,
        "study_hash": study.hash(),
        "cabsweep_version": env!("CARGO_PKG_VERSION"),
        "counts": {
            "configurations": ranked.rows,
            "ok": ranked.rows - ranked.failed,
            "failed": ranked.failed,
        },
        "failures": ranked.first_failures.iter()
            .map(|(id, s)| json!({ "config_id": id, "status": s })).collect::<Vec<_>>(),
        "wall_time_s": compute["wall_time_s"],
        "threads": compute["threads"],
        "compute": compute,
        "axes": axes,
        "sampling": sampling,
        "excitation": {
            "road_amplitude_m": study.excitation.road_amplitude,
            "road_band_hz": [study.excitation.band.lo_hz, study.excitation.band.hi_hz],
        },
        "exposure": exposure,
        "constraints": constraints_json(study, ranked),
        "rank": {
            "by": study.metric_label(study.rank.by),
            "order": if study.rank.order == Order::Asc { "asc" } else { "desc" },
            "top": study.rank.top,
            "unit": study.rank.by.unit(),
        },
        "rankings": rankings,
        "baseline": baseline,
    })
}

/// The `constraints` section of the summary: each bound and how many evaluated
/// configurations it removed (one that violates two bounds counts for both), and
/// how many are feasible.
fn constraints_json(study: &Study, ranked: &Ranked) -> Value {
    let bounds: Vec<Value> = study
        .constraints
        .iter()
        .zip(&ranked.removed)
        .map(|(b, n)| {
            let side = if b.side == study_spec::Side::Min { "min" } else { "max" };
            json!({ "name": b.name(), "column": b.column, side: b.value, "removed": n })
        })
        .collect();
    json!({
        "rule": "a configuration is feasible when it was evaluated and every bound holds (a missing value holds none); rankings list the feasible first (rank 1 the best feasible), then the infeasible by the same metric; the best lists and the Pareto fronts are of the feasible alone",
        "bounds": bounds,
        "feasible": ranked.feasible,
        "infeasible": ranked.rows - ranked.failed - ranked.feasible,
    })
}

/// The checks of the verification so far, and how to run more.
struct Verifier<'a> {
    study: &'a Study,
    columns: &'a [results::schema::MetricColumn],
    pool: &'a rayon::ThreadPool,
    tolerance: f64,
    /// Whether the configurations reported (best, fronts) are checked here.
    reported: bool,
    checks: Vec<Check>,
}

impl Verifier<'_> {
    /// Checks those of `ids` not checked before (reported ones only where `reported`
    /// allows, the sample always when `sample`); returns the reference route's records
    /// of those the fast route got wrong.
    fn check_new(&mut self, ids: &[u64], sample: bool) -> Vec<Record> {
        if !sample && !self.reported {
            return Vec::new();
        }
        let done: BTreeSet<u64> = self.checks.iter().map(|c| c.id).collect();
        let new: Vec<u64> = ids.iter().copied().filter(|id| !done.contains(id)).collect();
        let (study, columns, grid) = (self.study, self.columns, Grid(self.study));
        let found: Vec<Check> = self.pool.install(|| {
            new.par_iter()
                .map_init(Scratch::default, |scratch, &id| {
                    let (values, params) = grid.point(id);
                    check(&study.excitation, columns, id, values, params, scratch)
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

/// The Pareto front of `[rank] pareto` at each drum point, as JSON rows, and the ids
/// of their members.
fn pareto_json(
    study: &Study,
    configs: &[Source],
    pool: &rayon::ThreadPool,
) -> Result<(Value, Vec<u64>)> {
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
            .collect::<Result<Vec<DataFrame>>>()
    })?;
    let (mut out, mut members) = (Vec::new(), Vec::new());
    for ((d, columns), df) in objectives.iter().enumerate().zip(fronts) {
        let ids = df.column("config_id")?.u64()?;
        let value = |c: &str, i: usize| -> Result<Option<f64>> { Ok(df.column(c)?.f64()?.get(i)) };
        let mut rows = Vec::new();
        for i in 0..df.height() {
            let mut row = serde_json::Map::new();
            members.extend(ids.get(i));
            row.insert("config_id".into(), json!(ids.get(i)));
            for c in axes.iter().chain(columns) {
                row.insert(c.clone(), json!(value(c, i)?));
            }
            rows.push(Value::Object(row));
        }
        out.push(json!({
            "drum": if per_drum { json!(study.drum_tags[d]) } else { Value::Null },
            "objectives": columns,
            "front": rows,
        }));
    }
    Ok((Value::Array(out), members))
}

/// The `curves.parquet` table (long format) for `configs`: `(config_id, params)`,
/// `None` for the baseline. Road over the study's band, drum from the band's lower
/// edge to [`DRUM_CURVE_MAX_HZ`]; `acc_per_unit = w^2 |H|`, `re`/`im` of H.
pub fn curves_frame(study: &Study, configs: &[(Option<u64>, Params)]) -> Result<DataFrame> {
    let road_f = study.excitation.band.log_grid(CURVE_POINTS);
    let drum_band = Band::new(study.excitation.band.lo_hz.min(0.1), DRUM_CURVE_MAX_HZ)?;
    let drum_f = drum_band.log_grid(CURVE_POINTS);
    let (mut id, mut input, mut output) = (Vec::new(), Vec::new(), Vec::new());
    let (mut freq, mut acc, mut re, mut im) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &(cid, params) in configs {
        let Ok(model) = Model::new(params) else { continue };
        for (inp, freqs) in [(Input::Road, &road_f), (Input::Drum, &drum_f)] {
            let points = frf(&model, inp, freqs);
            for dof in Dof::ALL {
                let i = dof.index();
                for p in &points {
                    id.push(cid);
                    input.push(inp.name());
                    output.push(dof.name());
                    freq.push(p.freq_hz);
                    acc.push(p.acc[i]);
                    re.push(p.h[i].re);
                    im.push(p.h[i].im);
                }
            }
        }
    }
    let n = id.len();
    Ok(DataFrame::new(
        n,
        vec![
            Column::new("config_id".into(), id),
            Column::new("input".into(), input),
            Column::new("output".into(), output),
            Column::new("freq_hz".into(), freq),
            Column::new("acc_per_unit".into(), acc),
            Column::new("re".into(), re),
            Column::new("im".into(), im),
        ],
    )?)
}
