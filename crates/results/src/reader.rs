//! Reading a results folder back (polars, through the manifest): what `rank`,
//! `plot`, `compare`, `merge` and the tests use.

use std::path::Path;

use anyhow::{Context, Result, bail};
use polars::prelude::{DataFrame, Expr, IdxCa, IdxSize, SortMultipleOptions, col, lit};
use study_spec::{Bound, Order, Side, Study};

use crate::layout::{MANIFEST, Phase, RANKS, SENSITIVITY};
use crate::manifest::Manifest;
use crate::schema::{FEASIBLE, OK};
use crate::store::{read_part, scan, scan_sources, sources};

/// The study a results folder was computed from (kept in its manifest).
pub fn study(dir: &Path) -> Result<Study> {
    let m = Manifest::read(dir)?;
    let origin = dir.join(MANIFEST).display().to_string();
    Ok(Study::from_toml(&m.study_toml, &origin)?)
}

/// Every configuration of a complete results folder, in config_id order, with its
/// ranks: the parts' columns, then those of `ranks.parquet` but its `config_id`.
pub fn configs(dir: &Path) -> Result<DataFrame> {
    let mut df = scan(dir)?
        .collect()
        .with_context(|| format!("reading the configurations of {}", dir.display()))?;
    let ranks = ranks(dir)?;
    let ids = |d: &DataFrame| d.column("config_id").map(|c| c.as_materialized_series().clone());
    if !ids(&df)?.equals(&ids(&ranks)?) {
        bail!("{} does not list the configurations of {}", RANKS, Phase::Configs.dir());
    }
    for c in ranks.columns().iter().skip(1) {
        df.with_column(c.clone())?;
    }
    Ok(df)
}

/// The ranks of a complete results folder (`ranks.parquet`): `config_id`, then one
/// rank column per ranking (1 = best, the feasible first).
pub fn ranks(dir: &Path) -> Result<DataFrame> {
    Manifest::read_complete(dir)?;
    read_part(&dir.join(RANKS), None)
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
    let lf = scan(dir)?.filter(rows.expr());
    let schema =
        lf.clone().collect_schema().with_context(|| format!("reading {}", dir.display()))?;
    if schema.get(column).is_none() {
        let names: Vec<&str> = schema.iter_names().map(|n| n.as_str()).collect();
        bail!("{} has no column `{column}`; its columns are {}", dir.display(), names.join(", "));
    }
    let mut select = vec![col("config_id")];
    select.extend(keep.iter().map(|k| col(k.as_str())));
    select.push(col(column));
    let opts = SortMultipleOptions::default()
        .with_order_descending_multi([order == Order::Desc, false])
        .with_nulls_last(true)
        .with_maintain_order(true);
    lf.select(select)
        .sort_by_exprs([col(column), col("config_id")], opts)
        .limit(top as IdxSize)
        .collect()
        .with_context(|| format!("ranking {}", dir.display()))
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
    front_of(scan(dir)?.filter(rows.expr()), &dir.display().to_string(), objectives, keep, top)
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
    /// The filter as a polars expression.
    pub fn expr(&self) -> Expr {
        let evaluated = || col("status").eq(lit(OK));
        match self {
            Rows::All => lit(true),
            Rows::Evaluated => evaluated(),
            Rows::Feasible => col(FEASIBLE),
            Rows::Within(bounds) => bounds.iter().fold(evaluated(), |e, b| {
                let c = col(b.column.as_str());
                let ok = match b.side {
                    Side::Min => c.gt_eq(lit(b.value)),
                    Side::Max => c.lt_eq(lit(b.value)),
                };
                e.and(ok.fill_null(lit(false)))
            }),
        }
    }
}

/// [`front`] of the configurations `lf` (`what` names them in messages).
pub fn front_of(
    lf: polars::prelude::LazyFrame,
    what: &str,
    objectives: &[String],
    keep: &[String],
    top: Option<usize>,
) -> Result<DataFrame> {
    let schema = lf.clone().collect_schema().with_context(|| format!("reading {what}"))?;
    if let Some(c) = objectives.iter().find(|c| schema.get(c.as_str()).is_none()) {
        let names: Vec<&str> = schema.iter_names().map(|n| n.as_str()).collect();
        bail!("{what} has no column `{c}`; its columns are {}", names.join(", "));
    }
    let mut select = vec![col("config_id")];
    select.extend(keep.iter().map(|k| col(k.as_str())));
    select.extend(objectives.iter().map(|k| col(k.as_str())));
    let df = lf.select(select).collect().with_context(|| format!("reading {what}"))?;
    let values: Vec<Vec<f64>> = objectives
        .iter()
        .map(|c| {
            let s = df.column(c)?.f64()?;
            Ok((0..s.len()).map(|i| s.get(i).unwrap_or(f64::NAN)).collect())
        })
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

/// Every evaluation of the sensitivity design of a complete results folder, in id
/// order (`None`: the study has no `[sensitivity]`).
pub fn sensitivity_evaluations(dir: &Path) -> Result<Option<DataFrame>> {
    let m = Manifest::read_complete(dir)?;
    if m.sensitivity.is_none() {
        return Ok(None);
    }
    let lf = scan_sources(&sources(dir, &m, Phase::Sensitivity))?;
    Ok(Some(lf.collect().with_context(|| format!("reading {}", dir.display()))?))
}

/// Where two complete results folders differ in what they computed: the
/// configurations (every column), the sensitivity evaluations and
/// `sensitivity.parquet`, each column of the same type and value for value (nulls
/// equal nulls; floats compared by their bits). `None` when they hold the same
/// results. The timings, thread counts and host in the summaries are not compared.
pub fn compare(a: &Path, b: &Path) -> Result<Option<String>> {
    let (ca, cb) = (configs(a)?, configs(b)?);
    if let Some(why) = frame_difference(&ca, &cb) {
        return Ok(Some(format!("configs/: {why}")));
    }
    let (sa, sb) = (sensitivity_evaluations(a)?, sensitivity_evaluations(b)?);
    match (&sa, &sb) {
        (Some(x), Some(y)) => {
            if let Some(why) = frame_difference(x, y) {
                return Ok(Some(format!("{}/: {why}", Phase::Sensitivity.dir())));
            }
        }
        (None, None) => {}
        _ => return Ok(Some("only one of them has a sensitivity analysis".to_owned())),
    }
    let table = |d: &Path| -> Result<Option<DataFrame>> {
        let p = d.join(SENSITIVITY);
        if p.exists() { read_part(&p, None).map(Some) } else { Ok(None) }
    };
    match (table(a)?, table(b)?) {
        (Some(x), Some(y)) => Ok(frame_difference(&x, &y).map(|w| format!("{SENSITIVITY}: {w}"))),
        (None, None) => Ok(None),
        _ => Ok(Some(format!("only one of them has {SENSITIVITY}"))),
    }
}

/// How two tables differ (shape, columns, or the first column whose values differ,
/// nulls equal to nulls), or `None` when they are equal.
fn frame_difference(a: &DataFrame, b: &DataFrame) -> Option<String> {
    if a.shape() != b.shape() {
        return Some(format!("shape {:?} against {:?}", a.shape(), b.shape()));
    }
    if a.schema() != b.schema() {
        return Some("the columns or their types differ".to_owned());
    }
    for (x, y) in a.columns().iter().zip(b.columns()) {
        let same = match (x.f64(), y.f64()) {
            (Ok(p), Ok(q)) => {
                p.iter().zip(q.iter()).all(|(u, v)| u.map(f64::to_bits) == v.map(f64::to_bits))
            }
            _ => x.equals_missing(y),
        };
        if !same {
            return Some(format!("column `{}` differs", x.name()));
        }
    }
    None
}
