//! `cabsweep rank`: re-rank an existing results folder with polars.

use anyhow::Result;
use results::reader::{Rows, front, ranked_where, study};
use results::schema::column_name;
use study_spec::Bound;
use study_spec::Metric;
use study_spec::{Order, Study};

use crate::cli::{OrderArg, RankArgs};
use crate::{Outcome, usage};

/// Runs `cabsweep rank`.
pub fn run(args: &RankArgs) -> Result<Outcome> {
    let s = study(&args.results)?;
    if args.optimum {
        return optimum(args, &s);
    }
    if let Some(names) = &args.pareto {
        return pareto(args, &s, names);
    }
    let by = match args.by.as_deref() {
        None => s.rank.by,
        Some(name) => metric(&s, "--by", name)?,
    };
    let order = match args.order {
        Some(OrderArg::Asc) => Order::Asc,
        Some(OrderArg::Desc) => Order::Desc,
        None => s.rank.order,
    };
    let top = args.top.unwrap_or(s.rank.top);
    let drums = drums(args, &s, by.per_drum())?;
    let columns: Vec<String> = drums.iter().map(|&d| column_name(&s, by, d)).collect();
    let axes: Vec<String> = s.axes.iter().map(|a| a.name.clone()).collect();
    let dir = if order == Order::Asc { "lowest" } else { "highest" };
    let (filter, under) = filter(args, &s)?;
    for column in columns {
        let df = ranked_where(&args.results, &column, order, top, &axes, &filter)?;
        println!("{column} ({}, {dir} first){under}, top {}:", s.metric_unit(by), df.height());
        println!("{df}");
    }
    Ok(Outcome::Success)
}

/// The rows to rank, and how to say so: those within `--constraint`s, all evaluated
/// ones with `--unconstrained`, else the study's feasible ones.
fn filter(args: &RankArgs, s: &Study) -> Result<(Rows, String)> {
    if args.unconstrained {
        return Ok((Rows::Evaluated, String::new()));
    }
    if !args.constraints.is_empty() {
        let bounds: Vec<Bound> = args
            .constraints
            .iter()
            .map(|c| Bound::parse(c, s).map_err(|e| usage(e.to_string())))
            .collect::<Result<_>>()?;
        let names: Vec<String> = bounds.iter().map(Bound::name).collect();
        return Ok((Rows::Within(bounds), format!(" under {}", names.join(", "))));
    }
    let names: Vec<String> = s.constraints.iter().map(Bound::name).collect();
    let under = if names.is_empty() {
        String::new()
    } else {
        format!(" under the study's {}", names.join(", "))
    };
    Ok((Rows::Feasible, under))
}

/// The metric `name` of the results' study (`key` is the option that names it).
fn metric(s: &Study, key: &str, name: &str) -> Result<Metric> {
    s.metric_named(key, name).map_err(|e| usage(e.to_string()))
}

/// The drum points asked for: `--drum`, else every one when it matters.
fn drums(args: &RankArgs, s: &Study, per_drum: bool) -> Result<Vec<usize>> {
    Ok(match &args.drum {
        Some(t) => match s.drum_tags.iter().position(|x| x == t) {
            Some(d) => vec![d],
            None => {
                return Err(usage(format!(
                    "no drum point `{t}`; the results have {}",
                    s.drum_tags.join(", ")
                )));
            }
        },
        None if per_drum => (0..s.drum_tags.len()).collect(),
        None => vec![0],
    })
}

/// `rank --pareto`: the non-dominated configurations, per drum point.
fn pareto(args: &RankArgs, s: &Study, names: &[String]) -> Result<Outcome> {
    if names.len() < 2 {
        return Err(usage("--pareto needs two or more metrics, comma-separated".to_owned()));
    }
    let metrics: Vec<Metric> =
        names.iter().map(|n| metric(s, "--pareto", n)).collect::<Result<_>>()?;
    let axes: Vec<String> = s.axes.iter().map(|a| a.name.clone()).collect();
    for d in drums(args, s, metrics.iter().any(|m| m.per_drum()))? {
        let columns: Vec<String> = metrics.iter().map(|&m| column_name(s, m, d)).collect();
        let df = front(&args.results, &columns, &axes, args.top, &filter(args, s)?.0)?;
        let at = if metrics.iter().any(|m| m.per_drum()) {
            format!(" with the drum at {}", s.drum_tags[d])
        } else {
            String::new()
        };
        println!(
            "Pareto front of {}{at} (all minimised): {} configurations",
            columns.join(" vs "),
            df.height()
        );
        println!("{df}");
    }
    Ok(Outcome::Success)
}

/// `rank --optimum`: the rows of optimum.parquet.
fn optimum(args: &RankArgs, s: &Study) -> Result<Outcome> {
    let Some(opt) = &s.optimize else {
        return Err(usage(format!("{} has no [optimize]: there is no optimum to list", s.name)));
    };
    let Some(df) = results::reader::table(&args.results, results::layout::OPTIMUM)? else {
        return Err(usage(format!(
            "{} holds no optimum.parquet (a shard: `cabsweep merge` computes it)",
            args.results.display()
        )));
    };
    let mut columns = vec!["start".to_owned(), "front_value".to_owned()];
    columns.extend(opt.variables.iter().map(|v| v.name.clone()));
    columns.extend([opt.objective.clone(), "feasible".to_owned(), "converged".to_owned()]);
    columns.extend(["evaluations".to_owned(), "binding".to_owned()]);
    let df = df.select(columns)?;
    let top = args.top.unwrap_or(df.height());
    println!(
        "optima of {} ({}), each search's best, then each front point's: {}",
        opt.objective,
        if opt.order == Order::Asc { "minimised" } else { "maximised" },
        df.height()
    );
    println!("{}", crate::table::text(&df.head(Some(top))));
    Ok(Outcome::Success)
}
