//! `cabsweep rank`: re-rank an existing results folder with polars.

use anyhow::{Result, bail};
use runner::columns::column_name;
use runner::reader::{ranked, study};
use solver_core::Metric;
use study_spec::Order;

use crate::Outcome;
use crate::cli::{OrderArg, RankArgs};

/// Runs `cabsweep rank`.
pub fn run(args: &RankArgs) -> Result<Outcome> {
    let s = study(&args.results)?;
    let by = match args.by.as_deref() {
        None => s.rank.by,
        Some(name) => match Metric::from_name(name) {
            Some(m) => m,
            None => {
                let all: Vec<String> = Metric::all().iter().map(|m| m.name()).collect();
                bail!("unknown metric `{name}`; the metrics are {}", all.join(", "));
            }
        },
    };
    let order = match args.order {
        Some(OrderArg::Asc) => Order::Asc,
        Some(OrderArg::Desc) => Order::Desc,
        None => s.rank.order,
    };
    let top = args.top.unwrap_or(s.rank.top);
    let drums: Vec<usize> = match &args.drum {
        Some(t) => match s.drum_tags.iter().position(|x| x == t) {
            Some(d) => vec![d],
            None => bail!("no drum point `{t}`; the results have {}", s.drum_tags.join(", ")),
        },
        None if by.per_drum() => (0..s.drum_tags.len()).collect(),
        None => vec![0],
    };
    let columns: Vec<String> = drums.iter().map(|&d| column_name(&s, by, d)).collect();
    let axes: Vec<String> = s.axes.iter().map(|a| a.name.clone()).collect();
    let dir = if order == Order::Asc { "lowest" } else { "highest" };
    for column in columns {
        let df = ranked(&args.results, &column, order, top, &axes)?;
        println!("{column} ({}, {dir} first), top {}:", by.unit(), df.height());
        println!("{df}");
    }
    Ok(Outcome::Success)
}
