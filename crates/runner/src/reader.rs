//! Reading a results folder back (polars, through the manifest): what `rank`,
//! `merge` and the tests use.

use std::path::Path;

use anyhow::{Context, Result, bail};
use polars::prelude::{DataFrame, IdxSize, SortMultipleOptions, col};
use study_spec::{Order, Study};

use crate::dataset::scan;
use crate::manifest::{MANIFEST, Manifest};

/// The study a results folder was computed from (kept in its manifest).
pub fn study(dir: &Path) -> Result<Study> {
    let m = Manifest::read(dir)?;
    let origin = dir.join(MANIFEST).display().to_string();
    Ok(Study::from_toml(&m.study_toml, &origin)?)
}

/// Every configuration of a complete results folder, in config_id order.
pub fn configs(dir: &Path) -> Result<DataFrame> {
    scan(dir)?.collect().with_context(|| format!("reading the configurations of {}", dir.display()))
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
    let lf = scan(dir)?;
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
