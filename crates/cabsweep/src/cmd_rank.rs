//! `cabsweep rank`: re-rank an existing results folder with polars.

use anyhow::Result;
use results::reader::{Rows, front, nearest_misses_in, ranked_where, study};
use results::schema::column_name;
use study_spec::Bound;
use study_spec::Metric;
use study_spec::{Order, Study};

use crate::cli::{Format, OrderArg, RankArgs};
use crate::{Outcome, usage};

/// Runs `cabsweep rank`.
pub fn run(args: &RankArgs) -> Result<Outcome> {
    let s = study(&args.results)?;
    // What the folder found, read (and so checked against its digest) whether or not
    // this ranking prints from it: a folder whose summary changed is not ranked.
    let summary = results::summary::Summary::read(&args.results)?;
    if args.optimum {
        return optimum(args, &s, &summary);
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
    let top = if args.format == Format::Toml {
        1
    } else if args.all {
        usize::MAX
    } else {
        args.top.unwrap_or(s.rank.top)
    };
    let drums = drums(args, &s, by.per_drum())?;
    let columns: Vec<String> = drums.iter().map(|&d| column_name(&s, by, d)).collect();
    one_table(args, &columns)?;
    let axes: Vec<String> = s.axes.iter().map(|a| a.name.clone()).collect();
    let dir = if order == Order::Asc { "lowest" } else { "highest" };
    let (filter, bounds, under) = filter(args, &s)?;
    // The bounded columns beside the metric, so that a row shows why it is in.
    let mut keep = axes.clone();
    keep.extend(bounds.iter().map(|b| b.column.clone()).filter(|c| !axes.contains(c)));
    if args.format == Format::Toml {
        keep.extend(solver_core::Param::ALL.iter().map(|p| p.name().to_owned()));
    }
    // The answer first: the baseline's day, then each table's best's with its verdict.
    let day = args.format == Format::Table && !s.excitation.operations.is_empty();
    if day {
        for c in DAY {
            if !keep.iter().any(|k| k == c) {
                keep.push(c.to_owned());
            }
        }
        if let Some(words) = runner::verdict::day_words(&summary.baseline) {
            println!("the baseline: {words}");
        }
    }
    for (d, column) in drums.iter().zip(columns) {
        keep.retain(|c| *c != column);
        let df = ranked_where(&args.results, &column, order, top, &keep, &filter)?;
        if df.height() == 0 && args.format == Format::Toml {
            return Err(usage(format!(
                "{column}: no configuration{under}: nothing to print as [model.params]"
            )));
        }
        if df.height() == 0 && !bounds.is_empty() {
            let misses =
                nearest_misses_in(&args.results, &column, order, &axes, &bounds, top.min(10))?;
            if args.format == Format::Table {
                println!("{column}: no configuration{under}");
                crate::report::misses(&misses, &column);
            } else {
                print(args, &misses.frame(&axes, &column)?);
            }
            continue;
        }
        if args.format == Format::Table {
            let unit = s.metric_unit(by);
            let n = df.height();
            let shown = if top == usize::MAX {
                format!("all {n}")
            } else if n < top {
                format!("all {n} there are")
            } else {
                format!("top {n}")
            };
            println!("{column} ({unit}, {dir} first){under}, {shown}:");
        }
        let df = if day { judged(&s, by, *d, df)? } else { df };
        print(args, &df);
    }
    Ok(Outcome::Success)
}

/// The day's columns `rank` reads beside the ranked one, for the answer and the
/// verdicts.
const DAY: [&str; 5] = ["a8", "a8_z", "a8_x", "vdv_z", "vdv_x"];

/// `df` (ranked by `by` at drum point `drum`) with a `verdict` column by the one
/// verdict rule (`runner::verdict`), after printing its best's day.
fn judged(
    s: &Study,
    by: Metric,
    drum: usize,
    df: polars::prelude::DataFrame,
) -> Result<polars::prelude::DataFrame> {
    let names: Vec<String> = df.get_column_names().iter().map(|n| n.to_string()).collect();
    let floats: Vec<(String, Vec<Option<f64>>)> = names
        .iter()
        .filter_map(|n| Some((n.clone(), df.column(n).ok()?.f64().ok()?.iter().collect())))
        .collect();
    let row = |i: usize| results::summary::Configuration {
        config_id: df.column("config_id").ok().and_then(|c| c.u64().ok()?.get(i)),
        rank: Some(i as u64 + 1),
        status: "ok".to_owned(),
        axes: Default::default(),
        metrics: floats.iter().map(|(n, v)| (n.clone(), v[i])).collect(),
        modes: Vec::new(),
        a8: floats.iter().find(|(n, _)| n == "a8").and_then(|(_, v)| v[i]),
        a8_verdict: None,
        verdict: None,
    };
    if df.height() > 0 {
        let best = row(0);
        let verdict = runner::verdict::judge(s, by, drum, &best);
        if let Some(words) = runner::verdict::best_words(&best, verdict.as_ref()) {
            println!("the best, config {}: {words}", best.config_id.unwrap_or(0));
        }
    }
    let verdicts: Vec<String> = (0..df.height())
        .map(|i| runner::verdict::judge(s, by, drum, &row(i)).map_or_else(String::new, |j| j.short))
        .collect();
    let mut df = df;
    df.with_column(polars::prelude::Column::new("verdict".into(), verdicts))?;
    Ok(df)
}

/// A table of `rank` as `--format` asks.
fn print(args: &RankArgs, df: &polars::prelude::DataFrame) {
    match args.format {
        Format::Table => print!("{}", crate::table::text(df)),
        Format::Csv => print!("{}", crate::table::csv(df)),
        Format::Json => print!("{}", crate::table::json(df)),
        Format::Toml => print!("{}", params_block(df, "the first row")),
    }
}

/// Row 0 of `df` (a table of the folder's that holds the 37 parameters) as a
/// `[model.params]` block: every parameter that differs from the reference roller,
/// written in the shortest form that reads back to the same bits (`what` names the
/// row in the comment above the block).
pub fn params_block(df: &polars::prelude::DataFrame, what: &str) -> String {
    use solver_core::{Param, Params};
    if df.height() == 0 {
        return "# no row to print\n".to_owned();
    }
    let mut out = format!(
        "# {what}, as a study on the reference roller writes it (preset = \"reference\")\n[model.params]\n"
    );
    for p in Param::ALL {
        let v = df.column(p.name()).ok().and_then(|c| c.f64().ok()?.get(0));
        let Some(v) = v else { continue };
        if v.to_bits() != Params::REFERENCE.get(p).to_bits() {
            // Rust's `{v:?}` of an f64 is its shortest round-trip form, with a `.0`
            // where it is whole: a TOML float.
            out.push_str(&format!("{} = {v:?}\n", p.name()));
        }
    }
    out
}

/// For csv and json, one table: a metric of drum points needs `--drum`.
fn one_table(args: &RankArgs, columns: &[String]) -> Result<()> {
    if args.format != Format::Table && columns.len() > 1 {
        return Err(usage(
            format!(
                "--format {:?} prints one table: pass --drum to choose one of {}",
                args.format,
                columns.join(", ")
            )
            .to_lowercase(),
        ));
    }
    Ok(())
}

/// The rows to rank, the bounds in force and how to say so: with `--unconstrained`
/// every evaluated row; else the study's bounds and the `--constraint`s (the latter
/// alone with `--replace-constraints`).
fn filter(args: &RankArgs, s: &Study) -> Result<(Rows, Vec<Bound>, String)> {
    if args.unconstrained {
        return Ok((
            Rows::Evaluated,
            Vec::new(),
            " (every evaluated configuration, no bound)".to_owned(),
        ));
    }
    let extra: Vec<Bound> = args
        .constraints
        .iter()
        .map(|c| Bound::parse_with(c, s, &args.read.options()).map_err(|e| usage(e.to_string())))
        .collect::<Result<_>>()?;
    let mut bounds = if args.replace_constraints { Vec::new() } else { s.constraints.clone() };
    bounds.extend(extra.iter().cloned());
    let names = |b: &[Bound]| b.iter().map(Bound::name).collect::<Vec<_>>().join(", ");
    let under = match (args.replace_constraints || s.constraints.is_empty(), extra.is_empty()) {
        (true, true) => String::new(),
        (true, false) => format!(" under {}", names(&extra)),
        (false, true) => format!(" under the study's {}", names(&s.constraints)),
        (false, false) => {
            format!(" under the study's {} and {}", names(&s.constraints), names(&extra))
        }
    };
    let rows = if extra.is_empty() && !args.replace_constraints {
        Rows::Feasible
    } else if bounds.is_empty() {
        Rows::Evaluated
    } else {
        Rows::Within(bounds.clone())
    };
    Ok((rows, bounds, under))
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
        if args.format == Format::Table {
            println!(
                "Pareto front of {}{at} (all minimised): {} configurations",
                columns.join(" vs "),
                df.height()
            );
        }
        print(args, &df);
    }
    Ok(Outcome::Success)
}

/// `rank --optimum`: the rows of optimum.parquet.
fn optimum(args: &RankArgs, s: &Study, summary: &results::summary::Summary) -> Result<Outcome> {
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
    if args.format == Format::Toml {
        // The best optimum's row: its search's (the summary names it).
        let Some(best) = summary.optimize.as_ref().and_then(|o| o.best.clone()) else {
            return Err(usage(format!("{} holds no optimum", args.results.display())));
        };
        let starts = df.column("start")?.u64()?.clone();
        let row = (0..df.height()).find(|&i| starts.get(i) == Some(best.search)).unwrap_or(0);
        let what = format!(
            "the optimum of {} (search {}, {})",
            opt.objective,
            best.search,
            if best.feasible { "feasible" } else { "INFEASIBLE" }
        );
        print!("{}", params_block(&df.slice(row as i64, 1), &what));
        return Ok(Outcome::Success);
    }
    let df = df.select(columns)?;
    let top = args.top.unwrap_or(df.height());
    if args.format == Format::Table {
        println!(
            "optima of {} ({}), each search's best, then each front point's: {}",
            opt.objective,
            if opt.order == Order::Asc { "minimised" } else { "maximised" },
            df.height()
        );
    }
    print(args, &df.head(Some(top)));
    Ok(Outcome::Success)
}
