//! Reading a results folder back (polars): what `rank` and the tests use.

use std::path::Path;

use anyhow::{Context, Result, bail};
use polars::prelude::{
    DataFrame, IdxSize, LazyFrame, PlRefPath, ScanArgsParquet, SortMultipleOptions, col,
};
use serde_json::Value;
use study_spec::Order;

use crate::output::{CONFIGS, SUMMARY};

/// The parts of `summary.json` that readers need.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryInfo {
    /// Axis names, in order.
    pub axes: Vec<String>,
    /// Drum tags, in order.
    pub drum_tags: Vec<String>,
    /// The study's ranking metric (without a drum tag).
    pub rank_by: String,
    /// Its order.
    pub order: Order,
    /// Its `top`.
    pub top: usize,
}

/// Reads `summary.json` of a results folder.
pub fn summary(dir: &Path) -> Result<SummaryInfo> {
    let path = dir.join(SUMMARY);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!("reading {} (is {} a results folder?)", path.display(), dir.display())
    })?;
    let v: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let strings = |key: &str, field: &str| -> Vec<String> {
        v[key]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|x| x[field].as_str().map(str::to_owned))
            .collect()
    };
    let order = match v["rank"]["order"].as_str() {
        Some("desc") => Order::Desc,
        Some("asc") => Order::Asc,
        other => bail!("{}: rank.order is {other:?}", path.display()),
    };
    Ok(SummaryInfo {
        axes: strings("axes", "name"),
        drum_tags: strings("drums", "tag"),
        rank_by: v["rank"]["by"].as_str().unwrap_or("seat_combined_peak").to_owned(),
        order,
        top: v["rank"]["top"].as_u64().unwrap_or(10) as usize,
    })
}

/// Reads `configs.parquet` of a results folder, whole.
pub fn configs(dir: &Path) -> Result<DataFrame> {
    let path = dir.join(CONFIGS);
    scan(&path)?.collect().with_context(|| format!("reading {}", path.display()))
}

fn scan(path: &Path) -> Result<LazyFrame> {
    if !path.exists() {
        bail!("{} does not exist", path.display());
    }
    let p = PlRefPath::try_from_path(path)?;
    LazyFrame::scan_parquet(p, ScanArgsParquet::default())
        .with_context(|| format!("opening {}", path.display()))
}

/// The best `top` rows of `configs.parquet` by `column` (nulls last, ties in grid
/// order), with `config_id`, the `keep` columns and `column`.
pub fn ranked(
    dir: &Path,
    column: &str,
    order: Order,
    top: usize,
    keep: &[String],
) -> Result<DataFrame> {
    let path = dir.join(CONFIGS);
    let lf = scan(&path)?;
    let schema =
        lf.clone().collect_schema().with_context(|| format!("reading {}", path.display()))?;
    if schema.get(column).is_none() {
        let names: Vec<&str> = schema.iter_names().map(|n| n.as_str()).collect();
        bail!("{} has no column `{column}`; its columns are {}", path.display(), names.join(", "));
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
        .with_context(|| format!("ranking {}", path.display()))
}
