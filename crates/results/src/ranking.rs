//! Ranking configurations by one metric (nulls last, ties in grid order), and the
//! ranking pass that writes every configuration's rank in each ranking into
//! `ranks.parquet` ([`RANKS`]), reading only the ranking columns of the parts and
//! writing again only the parts that hold replaced rows.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use polars::prelude::{DataFrame, IntoColumn, UInt64Chunked};
use study_spec::{Order, Study};

use crate::error::{Error, Result};
use crate::layout::{Phase, RANKS};
use crate::manifest::Part;
use crate::schema::{FEASIBLE, OK, Record, Schema, VIOLATIONS, rankings};
use crate::store::{Source, map_parts, part_path, read_source};
use crate::writer::ResultsWriter;

/// Indices of `values` from best to worst under `order`; NaN (a missing value) last;
/// ties (and the missing values) keep their index order.
pub fn order_indices(values: &[f64], order: Order) -> Vec<usize> {
    order_by(values.len(), |i| (false, order_key(values[i], order)))
}

/// [`order_indices`] with the feasible positions first: the infeasible follow them,
/// in their own order by value.
pub fn order_feasible_first(values: &[f64], feasible: &[bool], order: Order) -> Vec<usize> {
    order_by(values.len(), |i| (!feasible[i], order_key(values[i], order)))
}

/// The positions `0..n` by `key`, ties in position order: an unstable sort of
/// `(key, position)`, a total order, so the result is that of a stable sort by `key`.
/// Each key is computed once and packed with its position into one integer
/// (`bool` in bit 127, the `u64` in bits 63-126, the position below), so that the
/// sort compares integers in place instead of looking the keys up at every
/// comparison.
fn order_by(n: usize, key: impl Fn(usize) -> (bool, u64)) -> Vec<usize> {
    const POSITION: u128 = (1 << 63) - 1;
    let mut packed: Vec<u128> = (0..n)
        .map(|i| {
            let (last, k) = key(i);
            u128::from(last) << 127 | u128::from(k) << 63 | i as u128 & POSITION
        })
        .collect();
    packed.sort_unstable();
    packed.into_iter().map(|p| (p & POSITION) as usize).collect()
}

/// An integer that orders the values as `order` ranks them (`f64::total_cmp`'s
/// order, reversed for [`Order::Desc`]), with every NaN (missing) after them all.
fn order_key(x: f64, order: Order) -> u64 {
    if x.is_nan() {
        return u64::MAX;
    }
    // `ascending` is below u64::MAX for any number (+inf gives 0xfff0...) and above
    // zero (-inf gives 0x000f...), so its complement for descending is below u64::MAX
    // too.
    let ascending = analysis::pareto::total_order_bits(x);
    match order {
        Order::Asc => ascending,
        Order::Desc => !ascending,
    }
}

/// The 1-based rank of each position of `values` (1 = best; NaN = missing, last).
pub fn ranks(values: &[f64], order: Order) -> Vec<u64> {
    ranks_from_order(&order_indices(values, order))
}

/// The 1-based rank of each position, from the positions in rank order
/// (as [`order_indices`] returns them).
pub fn ranks_from_order(order: &[usize]) -> Vec<u64> {
    let mut r = vec![0; order.len()];
    for (pos, &i) in order.iter().enumerate() {
        r[i] = pos as u64 + 1;
    }
    r
}

/// What pass 1 read from one part: the failures (config_id, status), the values of
/// each ranking's metric (NaN where missing), per bound the rows that violate it, and
/// whether each row is feasible.
#[derive(Default)]
struct PassOne {
    statuses: Vec<(u64, String)>,
    values: Vec<Vec<f64>>,
    removed: Vec<i64>,
    feasible: Vec<bool>,
}

/// What pass 2 found in one part: per bound, the change its replacements make to the
/// rows that violate it; the best rows it holds (by position over all parts); the
/// digest of the part written again, if it was.
type Handled = (Vec<i64>, Vec<(usize, Record)>, Option<String>);

/// What the ranking pass found, for the summary and the curves.
pub struct Ranked {
    /// The parts written, in order (a part written again with its new digest).
    pub parts: Vec<Part>,
    /// The digest of `ranks.parquet`.
    pub ranks_digest: String,
    /// Configurations in all.
    pub rows: u64,
    /// Failed configurations in all.
    pub failed: u64,
    /// The first failures (config_id, status).
    pub first_failures: Vec<(u64, String)>,
    /// Per ranking ([`rankings`]), the best feasible configurations in rank order, as
    /// records.
    pub best: Vec<Vec<Record>>,
    /// Evaluated configurations that meet every bound.
    pub feasible: u64,
    /// Per bound of the study, the evaluated configurations that violate it.
    pub removed: Vec<u64>,
}

/// Ranks the configurations of `sources` (parts in config_id order, possibly in
/// several folders) over all of them and writes their ranks into [`RANKS`] of `out`;
/// the configurations folder of `out` ends up with one part per source part: a part
/// with replaced rows written again, one in another folder copied, the others left
/// alone. Keeps in memory the ranking metrics of every configuration and one part
/// per thread.
///
/// `replaced` holds records that take the place of the stored rows (the reference
/// route's, where the fast route was found off). `check` is asked about the best
/// `keep_best` of every ranking not asked about before, and returns the records that
/// replace some of them; the ranking is redone until the best are all checked.
pub fn rank_into(
    study: &Study,
    sources: &[Source],
    out: &ResultsWriter,
    keep_best: usize,
    failures_listed: usize,
    replaced: &mut BTreeMap<u64, Record>,
    check: &mut dyn FnMut(&[u64]) -> Result<Vec<Record>>,
) -> Result<Ranked> {
    let schema = Schema::configs(study);
    let metric_cols: Vec<String> = rankings(study).into_iter().map(|r| r.metric_column).collect();
    let nrank = metric_cols.len();
    let metric_index: Vec<usize> = metric_cols
        .iter()
        .map(|n| schema.metrics.iter().position(|c| &c.name == n).expect("a metric column"))
        .collect();
    let first_id = sources.first().map_or(0, |s| s.part.first_id);
    let rank_names: Vec<String> = rankings(study).into_iter().map(|r| r.name).collect();
    let bound_names: Vec<String> = schema.bounds.iter().map(|(b, _)| b.name()).collect();
    // Per bound, the configurations that violate it: counted as stored, then changed
    // by the replacements in pass 2.
    let mut removed = vec![0i64; bound_names.len()];
    // Pass 1: the ranking metric of every configuration, its violations, and the
    // failures; the parts read on as many threads as the machine has, then joined in
    // their order.
    let mut want = vec!["config_id".to_owned(), "status".to_owned(), FEASIBLE.to_owned()];
    want.push(VIOLATIONS.to_owned());
    want.extend(metric_cols.iter().cloned());
    let read = |k: usize| -> Result<PassOne> {
        let Source { path, part } = &sources[k];
        let df = read_source(&sources[k], Some(want.clone()))?;
        if df.height() as u64 != part.rows {
            let why = format!("{} rows, the manifest says {}", df.height(), part.rows);
            return Err(Error::damaged(path, why));
        }
        let ids = df.column("config_id")?.u64()?;
        let status = df.column("status")?.str()?;
        let mut one = PassOne { removed: vec![0; bound_names.len()], ..PassOne::default() };
        for (id, s) in ids.iter().zip(status.iter()) {
            let s = s.unwrap_or("missing status");
            if s != OK {
                one.statuses.push((id.unwrap_or(u64::MAX), s.to_owned()));
            }
        }
        for name in &metric_cols {
            let ca = df.column(name)?.f64()?;
            one.values.push(ca.iter().map(|v| v.unwrap_or(f64::NAN)).collect());
        }
        for v in df.column(VIOLATIONS)?.str()?.iter().flatten() {
            count_violations(&bound_names, v, &mut one.removed, 1);
        }
        one.feasible = df.column(FEASIBLE)?.bool()?.iter().map(|v| v.unwrap_or(false)).collect();
        Ok(one)
    };
    // Sized once for all the rows: each part's vectors are freed as they are joined.
    let total = sources.iter().map(|s| s.part.rows as usize).sum();
    let mut values: Vec<Vec<f64>> = (0..nrank).map(|_| Vec::with_capacity(total)).collect();
    let mut feasible: Vec<bool> = Vec::with_capacity(total);
    let mut statuses: Vec<(u64, String)> = Vec::new();
    let mut rows = 0u64;
    for (one, Source { part, .. }) in map_parts(sources.len(), read)?.into_iter().zip(sources) {
        statuses.extend(one.statuses);
        for (all, part_values) in values.iter_mut().zip(one.values) {
            all.extend(part_values);
        }
        for (total, n) in removed.iter_mut().zip(one.removed) {
            *total += n;
        }
        feasible.extend(one.feasible);
        rows += part.rows;
    }
    let apply = |values: &mut Vec<Vec<f64>>, feasible: &mut Vec<bool>, r: &Record| {
        let at = (r.id - first_id) as usize;
        for (d, &j) in metric_index.iter().enumerate() {
            values[d][at] = r.values[j].unwrap_or(f64::NAN);
        }
        feasible[at] = schema.feasible(r);
    };
    for r in replaced.values() {
        apply(&mut values, &mut feasible, r);
    }
    let mut asked: BTreeSet<u64> = BTreeSet::new();
    let (rank_cols, wanted) = loop {
        // The rankings sorted side by side, one per thread.
        let sorted = map_parts(nrank, |d| {
            let order = order_feasible_first(&values[d], &feasible, study.rank.order);
            let best: Vec<usize> =
                order.iter().copied().filter(|&i| feasible[i]).take(keep_best).collect();
            Ok((ranks_from_order(&order), best))
        })?;
        let (rank_cols, wanted): (Vec<Vec<u64>>, Vec<Vec<usize>>) = sorted.into_iter().unzip();
        let new: Vec<u64> = wanted
            .iter()
            .flatten()
            .map(|&i| first_id + i as u64)
            .filter(|id| asked.insert(*id))
            .collect();
        if new.is_empty() {
            break (rank_cols, wanted);
        }
        let fixes = check(&new)?;
        if fixes.is_empty() {
            break (rank_cols, wanted);
        }
        for r in fixes {
            apply(&mut values, &mut feasible, &r);
            replaced.insert(r.id, r);
        }
    };
    drop(values);
    let feasible_count = feasible.iter().filter(|&&f| f).count() as u64;
    drop(feasible);
    // The failures, with the replacements' statuses.
    statuses.retain(|(id, _)| !replaced.contains_key(id));
    statuses.extend(replaced.values().filter(|r| !r.is_ok()).map(|r| (r.id, r.status.clone())));
    statuses.sort();
    let failed = statuses.len() as u64;
    let first_failures = statuses.into_iter().take(failures_listed).collect();

    let needed: BTreeSet<usize> = wanted.iter().flatten().copied().collect();

    // Pass 2, each part on its own, on as many threads as the machine has: a part
    // that holds replacements is written again with them, the others stay as they
    // are (or are copied, into another folder); the best rows are read from the
    // parts that hold them.
    let offsets: Vec<usize> = sources
        .iter()
        .scan(0usize, |at, s| {
            let o = *at;
            *at += s.part.rows as usize;
            Some(o)
        })
        .collect();
    let handle = |k: usize| -> Result<Handled> {
        let Source { path, part } = &sources[k];
        let offset = offsets[k];
        let rows = offset..offset + part.rows as usize;
        let mut change = vec![0i64; bound_names.len()];
        let replacements: Vec<(&u64, &Record)> =
            replaced.range(part.first_id..=part.last_id).collect();
        let mut rewritten = None;
        let df = if replacements.is_empty() {
            if !same_file(path, &part_path(out.dir(), Phase::Configs, part)) {
                out.copy_part(Phase::Configs, &sources[k], &part.file)?;
            }
            if needed.range(rows.clone()).next().is_none() {
                return Ok((change, Vec::new(), None));
            }
            read_source(&sources[k], None)?
        } else {
            let mut df = read_source(&sources[k], None)?;
            let stored = df.column(VIOLATIONS)?.str()?.clone();
            for (id, r) in replacements {
                let row = (id - part.first_id) as usize;
                count_violations(&bound_names, stored.get(row).unwrap_or(""), &mut change, -1);
                for b in schema.violations(r) {
                    change[b] += 1;
                }
                df = schema.with_row(&df, row, r)?;
            }
            rewritten = Some(out.part(Phase::Configs, &part.file, &mut df)?);
            df
        };
        let best = needed
            .range(rows)
            .map(|&i| Ok((i, schema.record(&df, i - offset, &study.base)?)))
            .collect::<Result<_>>()?;
        Ok((change, best, rewritten))
    };
    // The ranks are written while pass 2 runs.
    let write_ranks = || -> Result<String> {
        let ids: Vec<u64> = (first_id..first_id + rows).collect();
        let mut columns = vec![UInt64Chunked::from_vec("config_id".into(), ids).into_column()];
        for (name, r) in rank_names.iter().zip(rank_cols) {
            columns.push(UInt64Chunked::from_vec(name.as_str().into(), r).into_column());
        }
        out.parquet(RANKS, &mut DataFrame::new(rows as usize, columns)?)
    };
    let (ranks_written, handled) = std::thread::scope(|scope| {
        let ranks = scope.spawn(write_ranks);
        let handled = map_parts(sources.len(), handle);
        (ranks.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)), handled)
    });
    let ranks_digest = ranks_written?;
    let mut best_rows: BTreeMap<usize, Record> = BTreeMap::new();
    let mut parts: Vec<Part> = sources.iter().map(|s| s.part.clone()).collect();
    for ((change, best, rewritten), part) in handled?.into_iter().zip(&mut parts) {
        for (total, n) in removed.iter_mut().zip(change) {
            *total += n;
        }
        best_rows.extend(best);
        if let Some(digest) = rewritten {
            part.digest = digest;
        }
    }

    let best = wanted.iter().map(|w| w.iter().map(|i| best_rows[i].clone()).collect()).collect();
    // Never below 0: a replacement takes off only what its own stored row counted.
    let removed = removed.into_iter().map(|n| u64::try_from(n).unwrap_or(0)).collect();
    Ok(Ranked {
        parts,
        ranks_digest,
        rows,
        failed,
        first_failures,
        best,
        feasible: feasible_count,
        removed,
    })
}

/// Adds `by` to the count of every bound of `names` that `violations` (a row's
/// `violations` value) names.
fn count_violations(names: &[String], violations: &str, counts: &mut [i64], by: i64) {
    for name in violations.split(',').filter(|v| !v.is_empty()) {
        if let Some(b) = names.iter().position(|b| b == name) {
            counts[b] += by;
        }
    }
}

/// Whether `a` and `b` are the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nulls_rank_last_and_ties_keep_grid_order() {
        let v = [3.0, f64::NAN, 1.0, 3.0, f64::NAN, 2.0];
        assert_eq!(ranks(&v, Order::Asc), [3, 5, 1, 4, 6, 2]);
        assert_eq!(ranks(&v, Order::Desc), [1, 5, 4, 2, 6, 3]);
        assert_eq!(order_indices(&v, Order::Asc), [2, 5, 0, 3, 1, 4]);
        // The infeasible (positions 2 and 3) after the feasible, each in value order.
        let feasible = [true, true, false, false, true, true];
        assert_eq!(order_feasible_first(&v, &feasible, Order::Asc), [5, 0, 1, 4, 2, 3]);
    }

    /// The integer keys against `f64::total_cmp` itself, on every pair of a set of
    /// values with both zeros, both infinities, subnormals and the extremes.
    #[test]
    fn order_keys_order_as_total_cmp_does() {
        let v = [
            f64::NEG_INFINITY,
            f64::MIN,
            -1.5,
            -f64::MIN_POSITIVE,
            -5e-324,
            -0.0,
            0.0,
            5e-324,
            f64::MIN_POSITIVE,
            1.0,
            2.5e300,
            f64::MAX,
            f64::INFINITY,
        ];
        for &x in &v {
            for &y in &v {
                let asc = x.total_cmp(&y);
                assert_eq!(order_key(x, Order::Asc).cmp(&order_key(y, Order::Asc)), asc);
                assert_eq!(
                    order_key(x, Order::Desc).cmp(&order_key(y, Order::Desc)),
                    asc.reverse()
                );
            }
            for nan in [f64::NAN, -f64::NAN] {
                assert!(order_key(x, Order::Asc) < order_key(nan, Order::Asc));
                assert!(order_key(x, Order::Desc) < order_key(nan, Order::Desc));
            }
        }
    }
}
