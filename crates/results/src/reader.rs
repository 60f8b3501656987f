//! Reading a results folder back (polars, through the manifest): what `rank`,
//! `plot`, `compare`, `merge` and the tests use.

use std::path::Path;

use polars::prelude::{
    BooleanChunked, DataFrame, IdxCa, IdxSize, NewChunkedArray, SortMultipleOptions,
};
use study_spec::{Bound, Order, Study};

use crate::error::{Error, Result};
use crate::layout::{
    CALIBRATION, CURVES, FIT, MEASUREMENTS, OPTIMUM, Phase, RANKS, SENSITIVITY, SUMMARY,
};
use crate::manifest::Manifest;
use crate::schema::{FEASIBLE, OK};
use crate::store::{
    Source, config_columns, read_configs, read_source, read_sources, read_table, sources,
};
use crate::summary::{Miss, NearestMisses, Reach};

/// The study a results folder was computed from (kept in its manifest), read with
/// values outside what any roller has allowed: the run that wrote the folder
/// accepted the study (with `--allow-implausible`, if it needed it). Its text must
/// hash to the manifest's `study_hash` ([`Manifest::study_at`]).
pub fn study(dir: &Path) -> Result<Study> {
    Ok(Manifest::read_with_study(dir)?.1)
}

/// Every configuration of a complete results folder, in config_id order, with its
/// ranks: the parts' columns, then those of `ranks.parquet` but its `config_id`.
pub fn configs(dir: &Path) -> Result<DataFrame> {
    let mut df = read_configs(dir, None)?;
    let ranks = ranks(dir)?;
    let ids = |d: &DataFrame| d.column("config_id").map(|c| c.as_materialized_series().clone());
    if !ids(&df)?.equals(&ids(&ranks)?) {
        return Err(Error::damaged(
            &dir.join(RANKS),
            format!("it does not list the configurations of {}", Phase::Configs.dir()),
        ));
    }
    for c in ranks.columns().iter().skip(1) {
        df.with_column(c.clone())?;
    }
    Ok(df)
}

/// The ranks of a complete results folder (`ranks.parquet`): `config_id`, then one
/// rank column per ranking (1 = best, the feasible first).
pub fn ranks(dir: &Path) -> Result<DataFrame> {
    let m = Manifest::read_complete(dir)?;
    read_table(dir, &m, RANKS)
}

/// The best `top` rows of a results folder by `column` (nulls last, ties in grid
/// order), with `config_id`, the `keep` columns and `column`.
pub fn ranked(
    dir: &Path,
    column: &str,
    order: Order,
    top: usize,
    keep: &[String],
) -> Result<DataFrame> {
    ranked_where(dir, column, order, top, keep, &Rows::All)
}

/// [`ranked`] over `rows`.
pub fn ranked_where(
    dir: &Path,
    column: &str,
    order: Order,
    top: usize,
    keep: &[String],
    rows: &Rows,
) -> Result<DataFrame> {
    has_columns(dir, std::slice::from_ref(&column.to_owned()))?;
    let select = id_and_each_once(keep.iter().map(String::as_str).chain([column]));
    let df = rows.read(dir, &select)?;
    let opts = SortMultipleOptions::default()
        .with_order_descending_multi([order == Order::Desc, false])
        .with_nulls_last(true)
        .with_maintain_order(true);
    let sorted = df.select(select)?.sort([column, "config_id"], opts)?;
    Ok(sorted.head(Some(top)))
}

/// `config_id`, then each of `columns` once, in order: two bounds on one column, or
/// a bound on the metric itself, name it twice, and polars refuses a column twice.
fn id_and_each_once<'a>(columns: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut select = vec!["config_id".to_owned()];
    for c in columns {
        if !select.iter().any(|s| s == c) {
            select.push(c.to_owned());
        }
    }
    select
}

/// Fails, naming the columns there are, unless the parts of `dir` have `columns`.
fn has_columns(dir: &Path, columns: &[String]) -> Result<()> {
    let names = config_columns(dir)?;
    if let Some(c) = columns.iter().find(|c| !names.contains(c)) {
        return Err(Error::NoColumn {
            dir: dir.to_owned(),
            column: c.clone(),
            columns: names.join(", "),
        });
    }
    Ok(())
}

/// The Pareto front of a results folder over `objectives` (columns, all minimised):
/// `config_id`, the `keep` columns and the objectives of every non-dominated row, by
/// the first objective; at most `top` rows when given.
pub fn front(
    dir: &Path,
    objectives: &[String],
    keep: &[String],
    top: Option<usize>,
    rows: &Rows,
) -> Result<DataFrame> {
    has_columns(dir, objectives)?;
    let df = rows.read(dir, &front_columns(objectives, keep))?;
    front_of(&df, objectives, keep, top)
}

/// The columns [`front_of`] reads: `config_id`, `keep`, the objectives.
pub fn front_columns(objectives: &[String], keep: &[String]) -> Vec<String> {
    std::iter::once("config_id".to_owned())
        .chain(keep.iter().cloned())
        .chain(objectives.iter().cloned())
        .collect()
}

/// Which configurations a ranking or a front is taken over.
#[derive(Clone, Debug, PartialEq)]
pub enum Rows {
    /// Every row.
    All,
    /// The evaluated rows.
    Evaluated,
    /// The rows the study's own bounds admit (evaluated and `feasible`).
    Feasible,
    /// The evaluated rows that meet every one of these bounds (a null meets none),
    /// in place of the study's: `cabsweep rank --constraint`.
    Within(Vec<Bound>),
}

impl Rows {
    /// The columns the filter reads.
    pub fn columns(&self) -> Vec<String> {
        match self {
            Rows::All => Vec::new(),
            Rows::Evaluated => vec!["status".to_owned()],
            Rows::Feasible => vec![FEASIBLE.to_owned()],
            Rows::Within(bounds) => {
                let mut columns = vec!["status".to_owned()];
                for b in bounds {
                    if !columns.contains(&b.column) {
                        columns.push(b.column.clone());
                    }
                }
                columns
            }
        }
    }

    /// Which rows of `df` (a table with [`Rows::columns`]) pass the filter.
    pub fn mask(&self, df: &DataFrame) -> Result<BooleanChunked> {
        let n = df.height();
        let evaluated = || -> Result<Vec<bool>> {
            let status = df.column("status")?.str()?;
            Ok((0..n).map(|i| status.get(i) == Some(OK)).collect())
        };
        let keep: Vec<bool> = match self {
            Rows::All => vec![true; n],
            Rows::Evaluated => evaluated()?,
            Rows::Feasible => {
                let f = df.column(FEASIBLE)?.bool()?;
                (0..n).map(|i| f.get(i).unwrap_or(false)).collect()
            }
            Rows::Within(bounds) => {
                let mut keep = evaluated()?;
                for b in bounds {
                    let c = df.column(&b.column)?.f64()?;
                    for (i, k) in keep.iter_mut().enumerate() {
                        *k &= b.admits(c.get(i));
                    }
                }
                keep
            }
        };
        Ok(BooleanChunked::from_slice("rows".into(), &keep))
    }

    /// The rows of the configurations of `dir` that pass, with `columns`.
    pub fn read(&self, dir: &Path, columns: &[String]) -> Result<DataFrame> {
        self.read_sources(&sources(dir, &Manifest::read_complete(dir)?, Phase::Configs), columns)
    }

    /// The rows of the parts `sources` that pass, with `columns` (and those the
    /// filter reads).
    pub fn read_sources(&self, sources: &[Source], columns: &[String]) -> Result<DataFrame> {
        let mut want: Vec<String> = columns.to_vec();
        want.extend(self.columns().into_iter().filter(|c| !columns.contains(c)));
        let df = read_sources(sources, Some(&want))?;
        Ok(df.filter(&self.mask(&df)?)?)
    }
}

/// The Pareto front of the rows of `df` (with the [`front_columns`]) over
/// `objectives`, all minimised, by the first objective; at most `top` rows.
pub fn front_of(
    df: &DataFrame,
    objectives: &[String],
    keep: &[String],
    top: Option<usize>,
) -> Result<DataFrame> {
    let df = df.select(front_columns(objectives, keep))?;
    let values: Vec<Vec<f64>> = objectives
        .iter()
        .map(|c| Ok(df.column(c)?.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect()))
        .collect::<Result<_>>()?;
    let refs: Vec<&[f64]> = values.iter().map(Vec::as_slice).collect();
    let rows: Vec<IdxSize> =
        analysis::pareto::front(&refs).into_iter().map(|r| r as IdxSize).collect();
    let picked = df.take(&IdxCa::from_vec("rows".into(), rows))?;
    let opts = SortMultipleOptions::default().with_maintain_order(true);
    let sorted = picked.sort([objectives[0].as_str()], opts)?;
    Ok(match top {
        Some(t) => sorted.head(Some(t)),
        None => sorted,
    })
}

/// How far `value` is past `bound`, relative to its limit (0 within it; a missing
/// value counts 1).
pub fn relative_violation(bound: &Bound, value: Option<f64>) -> f64 {
    let Some(v) = value else { return 1.0 };
    let past = match bound.side {
        study_spec::Side::Max => v - bound.value,
        study_spec::Side::Min => bound.value - v,
    };
    let scale = if bound.value == 0.0 { 1.0 } else { bound.value.abs() };
    (past / scale).max(0.0)
}

/// How the nearest misses are ordered, in words (the summary's `rule`).
pub const NEAREST_MISSES_RULE: &str = "the evaluated configurations that break the fewest bounds, then by the smallest sum of relative violations (how far past its limit each value is, over the limit), then by the ranking metric; reach: per bound, the best value any evaluated configuration has, whatever the other bounds";

/// The nearest misses of the configurations in `sources` under `bounds` (at most
/// `n`, with their `axes` values), and how close each bound comes
/// ([`NearestMisses`]); `metric` in `order` breaks ties.
pub fn nearest_misses(
    sources: &[Source],
    metric: &str,
    order: Order,
    axes: &[String],
    bounds: &[Bound],
    n: usize,
) -> Result<NearestMisses> {
    let keep = axes;
    let columns = keep.iter().map(String::as_str).chain([metric]);
    let select = id_and_each_once(columns.chain(bounds.iter().map(|b| b.column.as_str())));
    let df = Rows::Evaluated.read_sources(sources, &select)?;
    let ids: Vec<u64> = df.column("config_id")?.u64()?.iter().map(|v| v.unwrap_or(0)).collect();
    let value = |c: &str| -> Result<Vec<Option<f64>>> { Ok(df.column(c)?.f64()?.iter().collect()) };
    let columns: Vec<Vec<Option<f64>>> =
        bounds.iter().map(|b| value(&b.column)).collect::<Result<_>>()?;
    let metric_values = value(metric)?;
    let rows = df.height();
    let mut violated = vec![0u32; rows];
    let mut violation = vec![0.0f64; rows];
    let mut reach: Vec<Reach> = Vec::new();
    for (b, values) in bounds.iter().zip(&columns) {
        let mut best: Option<(f64, usize)> = None;
        for (i, v) in values.iter().enumerate() {
            let r = relative_violation(b, *v);
            if r > 0.0 || v.is_none() {
                violated[i] += 1;
                violation[i] += r;
            }
            if let Some(v) = *v {
                let better = match (best, b.side) {
                    (None, _) => true,
                    (Some((x, _)), study_spec::Side::Max) => v < x,
                    (Some((x, _)), study_spec::Side::Min) => v > x,
                };
                if better {
                    best = Some((v, i));
                }
            }
        }
        let mut at = Vec::new();
        for (c, values) in bounds.iter().map(|b| &b.column).zip(&columns) {
            if !at.iter().any(|(name, _)| name == c) {
                at.push((c.clone(), best.and_then(|(_, i)| values[i])));
            }
        }
        reach.push(Reach {
            bound: b.name(),
            column: b.column.clone(),
            limit: b.value,
            best: best.map(|(v, _)| v),
            config_id: best.map(|(_, i)| ids[i]),
            values: if best.is_some() { at.into_iter().collect() } else { Default::default() },
        });
    }
    let sign = if order == Order::Asc { 1.0 } else { -1.0 };
    let mut idx: Vec<usize> = (0..rows).collect();
    idx.sort_by(|&a, &b| {
        let m = |i: usize| metric_values[i].map_or(f64::INFINITY, |v| sign * v);
        violated[a]
            .cmp(&violated[b])
            .then(violation[a].total_cmp(&violation[b]))
            .then(m(a).total_cmp(&m(b)))
            .then(ids[a].cmp(&ids[b]))
    });
    idx.truncate(n);
    let axis_values: Vec<Vec<Option<f64>>> =
        axes.iter().map(|a| value(a)).collect::<Result<_>>()?;
    let misses = idx
        .iter()
        .map(|&i| Miss {
            config_id: ids[i],
            axes: axes
                .iter()
                .zip(&axis_values)
                .filter_map(|(a, v)| Some((a.clone(), v[i]?)))
                .collect(),
            metric: metric_values[i],
            violated: bounds
                .iter()
                .zip(&columns)
                .filter(|(b, v)| !b.admits(v[i]))
                .map(|(b, _)| b.name())
                .collect(),
            violation: violation[i],
            values: bounds.iter().zip(&columns).map(|(b, v)| (b.column.clone(), v[i])).collect(),
        })
        .collect();
    Ok(NearestMisses { rule: NEAREST_MISSES_RULE.to_owned(), misses, reach })
}

/// [`nearest_misses`] over the configurations of the complete results folder `dir`.
pub fn nearest_misses_in(
    dir: &Path,
    metric: &str,
    order: Order,
    keep: &[String],
    bounds: &[Bound],
    n: usize,
) -> Result<NearestMisses> {
    let m = Manifest::read_complete(dir)?;
    nearest_misses(&sources(dir, &m, Phase::Configs), metric, order, keep, bounds, n)
}

/// Every evaluation of phase `phase` of a complete results folder, in id order
/// (`None`: the folder has no such phase).
pub fn phase_evaluations(dir: &Path, phase: Phase) -> Result<Option<DataFrame>> {
    let m = Manifest::read_complete(dir)?;
    match m.phase(phase) {
        Some(p) if !p.parts.is_empty() => Ok(Some(read_sources(&sources(dir, &m, phase), None)?)),
        _ => Ok(None),
    }
}

/// Every evaluation of the sensitivity design of a complete results folder, in id
/// order (`None`: the study has no `[sensitivity]`).
pub fn sensitivity_evaluations(dir: &Path) -> Result<Option<DataFrame>> {
    phase_evaluations(dir, Phase::Sensitivity)
}

/// Table `name` of a complete results folder (one of [`crate::layout::TABLES`]),
/// checked against its digest; `None` when the folder has none.
pub fn table(dir: &Path, name: &str) -> Result<Option<DataFrame>> {
    let m = Manifest::read_complete(dir)?;
    if m.tables.contains_key(name) { read_table(dir, &m, name).map(Some) } else { Ok(None) }
}

/// What [`compare`] found: the first difference, if any, and what it compared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comparison {
    /// Where the two folders differ first (`None`: they hold the same results).
    pub difference: Option<String>,
    /// What was compared before the difference (or in all), by name, in order: the
    /// parts' folders with their counts, then the tables.
    pub compared: Vec<String>,
}

/// What [`compare`] compares, in its order, by name: every table of a folder but the
/// summary, which is checked (its digest), not compared.
pub const COMPARED: [&str; 11] = [
    "configs/",
    RANKS,
    "sensitivity-evaluations/",
    "optimize-evaluations/",
    "cases/",
    SENSITIVITY,
    OPTIMUM,
    CURVES,
    MEASUREMENTS,
    FIT,
    CALIBRATION,
];

/// Where two complete results folders differ in what they computed: the
/// configurations (every column), their ranks, the sensitivity and optimisation
/// evaluations, the `[robust]` cases kept, `sensitivity.parquet`, `optimum.parquet`
/// and `curves.parquet` ([`COMPARED`]), each column of the same type and value for
/// value (nulls equal nulls; floats compared by their bits). Every file is read
/// through its digest, so a damaged one is refused, named, whatever the other
/// holds; `summary.json` is checked too (it holds the runs' timings, thread counts
/// and hosts, so it is not compared). The parts are compared a part of each at a
/// time, so that the memory does not depend on the number of evaluations.
pub fn compare(a: &Path, b: &Path) -> Result<Comparison> {
    compare_within(a, b, 0.0)
}

/// [`compare`] with two floats the same also where both are finite and within
/// `tolerance` of each other, relative to the larger in magnitude (0: by their
/// bits alone).
pub fn compare_within(a: &Path, b: &Path, tolerance: f64) -> Result<Comparison> {
    let (ma, mb) = (Manifest::read_complete(a)?, Manifest::read_complete(b)?);
    for (dir, m) in [(a, &ma), (b, &mb)] {
        crate::store::read_file(dir, m, SUMMARY)?;
    }
    let mut compared = Vec::new();
    let differs = |why: String, compared: Vec<String>| -> Result<Comparison> {
        Ok(Comparison { difference: Some(why), compared })
    };
    // A phase's folder and its parts, as compared: `configs/ (3 parts)`.
    let parts = |phase: Phase, m: &Manifest| {
        let n = m.phase(phase).map_or(0, |p| p.parts.len());
        format!("{}/ ({n} part{})", phase.dir(), if n == 1 { "" } else { "s" })
    };
    let frame_difference =
        |x: &DataFrame, y: &DataFrame, first: usize| frame_difference(x, y, first, tolerance);
    if let Some(why) = compare_parts(a, &ma, b, &mb, Phase::Configs, tolerance)? {
        return differs(format!("{}/: {why}", Phase::Configs.dir()), compared);
    }
    compared.push(parts(Phase::Configs, &ma));
    if let Some(why) = frame_difference(&read_table(a, &ma, RANKS)?, &read_table(b, &mb, RANKS)?, 0)
    {
        return differs(format!("{RANKS}: {why}"), compared);
    }
    compared.push(RANKS.to_owned());
    for phase in [Phase::Sensitivity, Phase::Optimize, Phase::Cases] {
        let has = |m: &Manifest| m.phase(phase).is_some_and(|p| !p.parts.is_empty());
        match (has(&ma), has(&mb)) {
            (true, true) => {
                if let Some(why) = compare_parts(a, &ma, b, &mb, phase, tolerance)? {
                    return differs(format!("{}/: {why}", phase.dir()), compared);
                }
                compared.push(parts(phase, &ma));
            }
            (false, false) => {}
            _ => return differs(format!("only one of them has {}", phase.noun()), compared),
        }
    }
    for name in [SENSITIVITY, OPTIMUM, CURVES, MEASUREMENTS, FIT, CALIBRATION] {
        match (table(a, name)?, table(b, name)?) {
            (Some(x), Some(y)) => {
                if let Some(w) = frame_difference(&x, &y, 0) {
                    return differs(format!("{name}: {w}"), compared);
                }
                compared.push(name.to_owned());
            }
            (None, None) => {}
            _ => return differs(format!("only one of them has {name}"), compared),
        }
    }
    Ok(Comparison { difference: None, compared })
}

/// How the parts of `phase` of folders `a` and `b` (manifests `ma`, `mb`) differ, read
/// a part of each at a time (their chunkings may differ), or `None`.
fn compare_parts(
    a: &Path,
    ma: &Manifest,
    b: &Path,
    mb: &Manifest,
    phase: Phase,
    tolerance: f64,
) -> Result<Option<String>> {
    let (sa, sb) = (sources(a, ma, phase), sources(b, mb, phase));
    let rows = |s: &[Source]| s.iter().map(|x| x.part.rows).sum::<u64>();
    if rows(&sa) != rows(&sb) {
        return Ok(Some(format!("{} rows against {}", rows(&sa), rows(&sb))));
    }
    // The current part of each, and how far into it the comparison is.
    let (mut ia, mut ib) = (0, 0);
    let (mut fa, mut fb): (Option<DataFrame>, Option<DataFrame>) = (None, None);
    let (mut oa, mut ob, mut done) = (0usize, 0usize, 0usize);
    loop {
        if fa.is_none() {
            let Some(s) = sa.get(ia) else { break };
            fa = Some(read_source(s, None)?);
            oa = 0;
        }
        if fb.is_none() {
            let Some(s) = sb.get(ib) else { break };
            fb = Some(read_source(s, None)?);
            ob = 0;
        }
        let (da, db) = (fa.as_ref().expect("read"), fb.as_ref().expect("read"));
        let n = (da.height() - oa).min(db.height() - ob);
        let (x, y) = (da.slice(oa as i64, n), db.slice(ob as i64, n));
        if let Some(why) = frame_difference(&x, &y, done, tolerance) {
            return Ok(Some(why));
        }
        (oa, ob, done) = (oa + n, ob + n, done + n);
        if oa == da.height() {
            (fa, ia) = (None, ia + 1);
        }
        if ob == db.height() {
            (fb, ib) = (None, ib + 1);
        }
    }
    Ok(None)
}

/// How two tables differ (shape, columns, or the first column whose values differ,
/// nulls equal to nulls, and its first row that differs, counted from `first_row`,
/// with the row's id), or `None` when they are equal.
/// Whether floats `u` and `v` are the same: the same bits, or both finite and within
/// `tolerance` relative to the larger in magnitude.
fn same_float(u: Option<f64>, v: Option<f64>, tolerance: f64) -> bool {
    match (u, v) {
        (Some(u), Some(v)) => {
            u.to_bits() == v.to_bits()
                || (tolerance > 0.0
                    && u.is_finite()
                    && v.is_finite()
                    && (u - v).abs() <= tolerance * u.abs().max(v.abs()))
        }
        (None, None) => true,
        _ => false,
    }
}

fn frame_difference(
    a: &DataFrame,
    b: &DataFrame,
    first_row: usize,
    tolerance: f64,
) -> Option<String> {
    if a.shape() != b.shape() {
        return Some(format!("shape {:?} against {:?}", a.shape(), b.shape()));
    }
    if a.schema() != b.schema() {
        return Some("the columns or their types differ".to_owned());
    }
    let id = |row: usize| -> String {
        let named = ["config_id", "eval_id"].into_iter().find_map(|n| {
            let v = a.column(n).ok()?.u64().ok()?.get(row)?;
            Some(format!(" ({n} {v})"))
        });
        named.unwrap_or_default()
    };
    for (x, y) in a.columns().iter().zip(b.columns()) {
        let row = match (x.f64(), y.f64()) {
            (Ok(p), Ok(q)) => p
                .iter()
                .zip(q.iter())
                .position(|(u, v)| !same_float(u, v, tolerance))
                .map(|r| (r, format!("{:?} against {:?}", p.get(r), q.get(r)))),
            _ if x.equals_missing(y) => None,
            _ => (0..x.len())
                .find(|&r| x.get(r).ok() != y.get(r).ok())
                .map(|r| (r, format!("{:?} against {:?}", x.get(r).ok(), y.get(r).ok()))),
        };
        if let Some((r, values)) = row {
            let at = first_row + r;
            return Some(format!("column `{}` differs at row {at}{}: {values}", x.name(), id(r)));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use polars::prelude::{Column, ParquetWriter};
    use study_spec::Side;

    use super::*;
    use crate::manifest::Part;

    #[test]
    fn floats_are_the_same_by_their_bits_or_within_the_tolerance_when_finite() {
        let x = 0.1f64;
        let near = x * (1.0 + 1e-12);
        assert!(same_float(Some(x), Some(x), 0.0));
        assert!(!same_float(Some(x), Some(near), 0.0), "by their bits without a tolerance");
        assert!(same_float(Some(x), Some(near), 1e-9));
        assert!(!same_float(Some(x), Some(x * (1.0 + 1e-8)), 1e-9));
        assert!(same_float(Some(f64::NAN), Some(f64::NAN), 1e-9), "the same NaN bits");
        assert!(!same_float(Some(f64::NAN), Some(x), 1e-9));
        assert!(!same_float(Some(f64::INFINITY), Some(f64::MAX), 1.0));
        assert!(!same_float(None, Some(0.0), 1.0));
        assert!(same_float(Some(0.0), Some(-0.0), 1e-9) && !same_float(Some(0.0), Some(-0.0), 0.0));
    }

    #[test]
    fn the_nearest_misses_break_the_fewest_bounds_by_the_least_and_each_bound_reaches_its_best() {
        // Five configurations under a8 <= 0.5 and sag <= 0.05, by hand:
        //   id  a8    sag    breaks          relative violation
        //   0   0.60  0.040  a8              0.2
        //   1   0.45  0.060  sag             0.2 (0.01 / 0.05)
        //   2   0.90  0.080  a8, sag         0.8 + 0.6
        //   3   0.52  0.045  a8              0.04
        //   4   (failed, not evaluated)
        // Nearest first: 3 (one bound, 0.04), then 0 and 1 (one bound, 0.2 each; the
        // metric a8 ascending breaks the tie: 1 at 0.45 before 0 at 0.60), then 2.
        // Reach: a8's best 0.45 (config 1, with sag 0.06), sag's 0.04 (config 0).
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("part-0.parquet");
        let mut df = DataFrame::new(
            5,
            vec![
                Column::new("config_id".into(), [0u64, 1, 2, 3, 4]),
                Column::new("status".into(), ["ok", "ok", "ok", "ok", "not physical"]),
                Column::new("scale".into(), [0.5f64, 0.6, 0.7, 0.8, 0.9]),
                Column::new("a8".into(), [Some(0.6f64), Some(0.45), Some(0.9), Some(0.52), None]),
                Column::new(
                    "sag".into(),
                    [Some(0.04f64), Some(0.06), Some(0.08), Some(0.045), None],
                ),
            ],
        )
        .unwrap();
        ParquetWriter::new(std::fs::File::create(&path).unwrap()).finish(&mut df).unwrap();
        let digest = crate::store::digest(&std::fs::read(&path).unwrap());
        let part = Part {
            file: "part-0.parquet".to_owned(),
            rows: 5,
            first_id: 0,
            last_id: 4,
            fallbacks: Default::default(),
            digest,
        };
        let bound =
            |column: &str, value: f64| Bound { column: column.to_owned(), side: Side::Max, value };
        let bounds = [bound("a8", 0.5), bound("sag", 0.05)];
        let m = nearest_misses(
            &[Source { path, part }],
            "a8",
            Order::Asc,
            &["scale".to_owned()],
            &bounds,
            10,
        )
        .unwrap();
        let ids: Vec<u64> = m.misses.iter().map(|x| x.config_id).collect();
        assert_eq!(ids, [3, 1, 0, 2]);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12;
        for (x, want) in m.misses.iter().zip([0.04, 0.2, 0.2, 1.4]) {
            assert!(
                close(x.violation, want),
                "config {}: {} against {want}",
                x.config_id,
                x.violation
            );
        }
        assert_eq!(m.misses[3].violated, ["a8<=0.5", "sag<=0.05"]);
        assert_eq!(m.misses[0].axes["scale"].to_bits(), 0.8f64.to_bits());
        assert_eq!((m.reach[0].best, m.reach[0].config_id), (Some(0.45), Some(1)));
        assert_eq!(m.reach[0].values["sag"], Some(0.06));
        assert_eq!((m.reach[1].best, m.reach[1].config_id), (Some(0.04), Some(0)));
    }
}
