//! `cabsweep rank`: re-rank an existing results folder with polars.

use anyhow::{Result, bail};
use runner::reader::{ranked, summary};
use solver_core::Metric;
use study_spec::Order;

use crate::Outcome;
use crate::cli::{OrderArg, RankArgs};

/// Runs `cabsweep rank`.
pub fn run(args: &RankArgs) -> Result<Outcome> {
    let info = summary(&args.results)?;
    let by_name = args.by.as_deref().unwrap_or(&info.rank_by);
    let Some(by) = Metric::from_name(by_name) else {
        let all: Vec<String> = Metric::all().iter().map(|m| m.name()).collect();
        bail!("unknown metric `{by_name}`; the metrics are {}", all.join(", "));
    };
    let order = match args.order {
        Some(OrderArg::Asc) => Order::Asc,
        Some(OrderArg::Desc) => Order::Desc,
        None => info.order,
    };
    let top = args.top.unwrap_or(info.top);
    let tags: Vec<&String> = match &args.drum {
        Some(t) if info.drum_tags.contains(t) => vec![t],
        Some(t) => bail!("no drum point `{t}`; the results have {}", info.drum_tags.join(", ")),
        None if by.per_drum() => info.drum_tags.iter().collect(),
        None => vec![],
    };
    let columns: Vec<String> = if by.per_drum() {
        tags.iter().map(|t| format!("{}_{t}", by.name())).collect()
    } else {
        vec![by.name()]
    };
    let dir = if order == Order::Asc { "lowest" } else { "highest" };
    for column in columns {
        let df = ranked(&args.results, &column, order, top, &info.axes)?;
        println!("{column} ({}, {dir} first), top {}:", by.unit(), df.height());
        println!("{df}");
    }
    Ok(Outcome::Success)
}
