//! Ranking configurations by one metric (nulls last, ties in grid order), and the
//! streaming ranking pass that writes the `rank_*` columns into every part.

use std::collections::{BTreeMap, BTreeSet};

use anyhow::{Result, bail};
use polars::prelude::Column;
use study_spec::{Order, Study};

use crate::layout::Phase;
use crate::manifest::Part;
use crate::schema::{FEASIBLE, OK, Record, Schema, VIOLATIONS, rankings};
use crate::store::{Source, read_part};
use crate::writer::ResultsWriter;

/// Indices of `values` from best to worst under `order`; NaN (a missing value) last;
/// ties (and the missing values) keep their index order.
pub fn order_indices(values: &[f64], order: Order) -> Vec<usize> {
    let present = |x: f64| if x.is_nan() { None } else { Some(x) };
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| match (present(values[a]), present(values[b])) {
        (Some(x), Some(y)) => match order {
            Order::Asc => x.total_cmp(&y),
            Order::Desc => y.total_cmp(&x),
        },
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    idx
}

/// [`order_indices`] with the feasible positions first: the infeasible follow them,
/// in their own order by value.
pub fn order_feasible_first(values: &[f64], feasible: &[bool], order: Order) -> Vec<usize> {
    let all = order_indices(values, order);
    let (mut first, rest): (Vec<usize>, Vec<usize>) = all.into_iter().partition(|&i| feasible[i]);
    first.extend(rest);
    first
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

/// What rewriting one part found: per bound, the rows that violate it; the best rows
/// it holds (by position over all parts).
type Rewritten = (Vec<u64>, Vec<(usize, Record)>);

/// What the ranking pass found, for the summary and the curves.
pub struct Ranked {
    /// The parts written, in order.
    pub parts: Vec<Part>,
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
/// several folders) over all of them, and writes them with their `rank_*` columns into
/// the configurations folder of `out`, one output part per source part. Keeps in
/// memory only the ranking metric of every configuration and one part at a time.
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
    // Pass 1: the ranking metric of every configuration, and the failures.
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); nrank];
    let mut feasible: Vec<bool> = Vec::new();
    let mut statuses: Vec<(u64, String)> = Vec::new();
    let mut rows = 0u64;
    for Source { path, part } in sources {
        let mut want = vec!["config_id".to_owned(), "status".to_owned(), FEASIBLE.to_owned()];
        want.extend(metric_cols.iter().cloned());
        let df = read_part(path, Some(want))?;
        if df.height() as u64 != part.rows {
            bail!("{}: {} rows, the manifest says {}", path.display(), df.height(), part.rows);
        }
        let ids = df.column("config_id")?.u64()?.clone();
        let status = df.column("status")?.str()?.clone();
        for i in 0..df.height() {
            let s = status.get(i).unwrap_or("missing status");
            if s != OK {
                statuses.push((ids.get(i).unwrap_or(u64::MAX), s.to_owned()));
            }
        }
        for (d, name) in metric_cols.iter().enumerate() {
            let ca = df.column(name)?.f64()?;
            values[d].extend((0..ca.len()).map(|i| ca.get(i).unwrap_or(f64::NAN)));
        }
        let fe = df.column(FEASIBLE)?.bool()?;
        feasible.extend((0..fe.len()).map(|i| fe.get(i).unwrap_or(false)));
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
        let mut rank_cols: Vec<Vec<u64>> = Vec::with_capacity(nrank);
        let mut wanted: Vec<Vec<usize>> = Vec::with_capacity(nrank);
        for v in &values {
            let order = order_feasible_first(v, &feasible, study.rank.order);
            wanted.push(order.iter().copied().filter(|&i| feasible[i]).take(keep_best).collect());
            rank_cols.push(ranks_from_order(&order));
        }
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
    let bound_names: Vec<String> = schema.bounds.iter().map(|(b, _)| b.name()).collect();
    let mut removed = vec![0u64; bound_names.len()];
    // The failures, with the replacements' statuses.
    statuses.retain(|(id, _)| !replaced.contains_key(id));
    statuses.extend(replaced.values().filter(|r| !r.is_ok()).map(|r| (r.id, r.status.clone())));
    statuses.sort();
    let failed = statuses.len() as u64;
    let first_failures = statuses.into_iter().take(failures_listed).collect();

    let needed: BTreeSet<usize> = wanted.iter().flatten().copied().collect();

    // Pass 2: each part with its replacements and ranks, into the output folder, on
    // as many threads as the machine has (each part read, ranked and written on its
    // own; polars' encoding of one part is mostly one thread's work).
    let offsets: Vec<usize> = sources
        .iter()
        .scan(0usize, |at, s| {
            let o = *at;
            *at += s.part.rows as usize;
            Some(o)
        })
        .collect();
    let rewrite = |k: usize| -> Result<Rewritten> {
        let Source { path, part } = &sources[k];
        let offset = offsets[k];
        let mut df = read_part(path, None)?;
        let n = df.height();
        for (id, r) in replaced.range(part.first_id..=part.last_id) {
            df = schema.with_row(&df, (id - part.first_id) as usize, r)?;
        }
        for (d, name) in schema.ranks.iter().enumerate() {
            let slice = rank_cols[d][offset..offset + n].to_vec();
            df.with_column(Column::new(name.as_str().into(), slice))?;
        }
        let mut removed = vec![0u64; bound_names.len()];
        let violations = df.column(VIOLATIONS)?.str()?;
        for v in (0..violations.len()).filter_map(|i| violations.get(i)).filter(|v| !v.is_empty()) {
            for name in v.split(',') {
                if let Some(b) = bound_names.iter().position(|b| b == name) {
                    removed[b] += 1;
                }
            }
        }
        let best = needed
            .range(offset..offset + n)
            .map(|&i| Ok((i, schema.record(&df, i - offset, &study.base)?)))
            .collect::<Result<_>>()?;
        out.part(Phase::Configs, &part.file, &mut df)?;
        Ok((removed, best))
    };
    let workers =
        std::thread::available_parallelism().map_or(1, usize::from).min(sources.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: Vec<Vec<(usize, Result<Rewritten>)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= sources.len() {
                            break mine;
                        }
                        mine.push((k, rewrite(k)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    let mut results: Vec<(usize, Result<Rewritten>)> = done.into_iter().flatten().collect();
    results.sort_by_key(|(k, _)| *k);
    let mut best_rows: BTreeMap<usize, Record> = BTreeMap::new();
    for (_, r) in results {
        let (part_removed, best) = r?;
        for (total, n) in removed.iter_mut().zip(part_removed) {
            *total += n;
        }
        best_rows.extend(best);
    }
    let parts: Vec<Part> = sources.iter().map(|s| s.part.clone()).collect();
    let best = wanted.iter().map(|w| w.iter().map(|i| best_rows[i].clone()).collect()).collect();
    Ok(Ranked { parts, rows, failed, first_failures, best, feasible: feasible_count, removed })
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
}
