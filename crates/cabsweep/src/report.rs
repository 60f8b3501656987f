//! What `run` and `merge` print: where the results are, the best configuration per
//! drum point, the failures, and the strongest influences of a sensitivity analysis.

use std::path::Path;

use results::layout::{
    CALIBRATION, CURVES, FIT, FITTED, MANIFEST, MEASUREMENTS, OPTIMUM, PLOTS, Phase, RANKS, REPORT,
    SENSITIVITY, SUMMARY,
};
use results::schema::{metric_columns, rankings};
use results::summary::SensitivitySummary;
use runner::finish::Finished;
use runner::sensitivity::Analysis;
use study_spec::{Order, Study};

/// Prints the strongest influences found by the sensitivity analysis.
pub fn sensitivity(dir: &Path, a: &Analysis, rank_by: &str) {
    let method = match &a.summary {
        SensitivitySummary::Oat(_) => "oat",
        SensitivitySummary::Sobol(_) => "sobol",
    };
    println!("sensitivity ({method}): {}/{SENSITIVITY}", dir.display());
    let strongest = |entries: Vec<(f64, String)>| {
        let mut e = entries;
        e.sort_by(|x, y| y.0.abs().total_cmp(&x.0.abs()));
        e.into_iter().take(4).map(|(_, t)| t).collect::<Vec<_>>().join(", ")
    };
    match &a.summary {
        SensitivitySummary::Sobol(s) => {
            for (metric, m) in &s.indices {
                let entries = m
                    .indices
                    .iter()
                    .filter_map(|(p, x)| {
                        let x = x.as_ref()?;
                        Some((x.total, format!("{p} ST {:.3} S1 {:.3}", x.total, x.first)))
                    })
                    .collect();
                println!("  {metric}: {}", strongest(entries));
            }
        }
        SensitivitySummary::Oat(o) => {
            // The ranking metric's columns first.
            let mut keys: Vec<&String> = o.elasticities.keys().collect();
            keys.sort_by_key(|k| !k.starts_with(rank_by));
            let shown = keys.len().min(6);
            for metric in keys.into_iter().take(shown) {
                let entries = o.elasticities[metric]
                    .iter()
                    .filter_map(|(p, x)| Some((x.as_ref().copied()?, format!("{p} {:+.3}", (*x)?))))
                    .collect();
                println!("  {metric}: {}", strongest(entries));
            }
            if o.elasticities.len() > shown {
                println!(
                    "  ... and {} more metrics in {SENSITIVITY}",
                    o.elasticities.len() - shown
                );
            }
        }
    }
    if a.failed > 0 {
        eprintln!("warning: {} sensitivity evaluations failed; see summary.json", a.failed);
    }
}

/// `n` and `noun`, plural unless `n` is 1.
fn plural(n: u64, noun: &str) -> String {
    runner::report::format::plural(n, noun)
}

/// Prints what was computed, where it is, and the best configuration per drum point.
pub fn finished(study: &Study, dir: &Path, f: &Finished, wall: f64) {
    let r = &f.ranked;
    let kept = f.manifest.sensitivity.as_ref().map_or(0, |p| p.rows());
    let sensitivity = match &f.analysis {
        Some(a) => format!(
            " and {} ({} failed)",
            plural(a.summary.evaluations(), "sensitivity evaluation"),
            a.failed
        ),
        None if kept > 0 => format!(
            " and {} of this shard, kept for `cabsweep merge`",
            plural(kept, "sensitivity evaluation")
        ),
        None => String::new(),
    };
    println!(
        "{}: {} ({} ok, {} failed){sensitivity} in {wall:.2} s",
        study.name,
        plural(r.rows, "configuration"),
        r.rows - r.failed,
        r.failed
    );
    let answer = runner::verdict::answer(study, &f.summary);
    for line in &answer {
        println!("  {line}");
    }
    if !answer.is_empty() {
        println!("  ({})", runner::report::format::VERDICT_SCOPE);
    }
    let mut files = vec![format!("{}/", Phase::Configs.dir()), RANKS.to_owned()];
    if f.summary.measurements.is_some() {
        files.extend([MEASUREMENTS, FIT].map(str::to_owned));
    }
    if f.summary.calibration.is_some() {
        files.extend([CALIBRATION, FITTED].map(str::to_owned));
    }
    if f.analysis.is_some() {
        files.extend([format!("{}/", Phase::Sensitivity.dir()), SENSITIVITY.to_owned()]);
    }
    if f.summary.optimize.is_some() {
        files.extend([format!("{}/", Phase::Optimize.dir()), OPTIMUM.to_owned()]);
    }
    if f.summary.robust.as_ref().is_some_and(|r| r.kept) {
        files.push(format!("{}/", Phase::Cases.dir()));
    }
    files.extend([CURVES, SUMMARY, MANIFEST].map(str::to_owned));
    println!("results: {}/{{{}}}", dir.display(), files.join(", "));
    let order = if study.rank.order == Order::Asc { "lowest" } else { "highest" };
    if !study.constraints.is_empty() {
        let removed: Vec<String> = study
            .constraints
            .iter()
            .zip(&r.removed)
            .map(|(b, n)| format!("{} removes {n}", b.name()))
            .collect();
        println!(
            "constraints: {} of {} evaluated configurations feasible ({})",
            r.feasible,
            r.rows - r.failed,
            removed.join(", ")
        );
    }
    let feasible = if study.constraints.is_empty() { "" } else { "feasible " };
    if r.rows == 0 {
        println!(
            "this shard's slice holds none of the study's {}: the merge ranks them",
            plural(study.len(), "configuration")
        );
        return;
    }
    println!(
        "best {feasible}configuration by {} ({order} first):",
        study.metric_label(study.rank.by)
    );
    let columns = metric_columns(study);
    for (k, (ranking, best)) in rankings(study).iter().zip(&r.best).enumerate() {
        let Some(b) = best.first() else {
            println!("  {}: no {feasible}configuration", ranking.name);
            if let Some(m) = f.summary.rankings.get(k).and_then(|r| r.nearest_misses.as_ref()) {
                misses(m, &ranking.metric_column);
            }
            continue;
        };
        let name = &ranking.metric_column;
        let j = columns.iter().position(|c| &c.name == name).expect("ranking metric is a column");
        let axes: Vec<String> = study
            .axes
            .iter()
            .zip(&b.design_values)
            .map(|(a, &v)| format!("{} = {}", a.name, crate::table::float(v)))
            .collect();
        let value = b.values[j].map_or_else(|| "null".to_owned(), |v| format!("{v:.6}"));
        let at =
            ranking.drum.map_or_else(String::new, |d| format!("drum {}: ", study.drum_tags[d]));
        let verdict = f.summary.rankings.get(k).and_then(|r| r.best.first()?.verdict.as_ref());
        let day = verdict.map_or_else(String::new, |v| format!("; {}", v.words));
        println!(
            "  {at}config {} ({}): {name} = {value} {}{day}",
            b.id,
            if axes.is_empty() { "baseline".to_owned() } else { axes.join(", ") },
            study.metric_unit(study.rank.by)
        );
    }
    if let Some(o) = &f.summary.optimize {
        optimized(study, o);
    }
    if let Some(robust) = &f.summary.robust {
        robustness(study, robust, f.summary.rankings.first().and_then(|r| r.best.first()));
    }
    let v = &f.summary.verification;
    let worst = match &v.worst {
        Some(w) => format!(
            "largest relative deviation {} ({} of config {}){}",
            runner::report::format::deviation(w.relative_deviation.0),
            w.quantity,
            w.config_id,
            runner::verify::within_resolution_words(w, v.tolerance),
        ),
        None => "nothing to compare".to_owned(),
    };
    let reported = v.checked.saturating_sub(v.sampled);
    let cases = runner::verify::cases_words(v.robust_cases);
    println!(
        "verified by the reference route: {} ({} sampled, {} reported: the best of each ranking and the fronts){cases}; {worst}",
        plural(v.checked, "configuration"),
        v.sampled,
        reported,
    );
    if let (replayed @ 1.., all) = f.searches_replayed {
        eprintln!(
            "note: {replayed} of {all} optimisation searches replayed from the parts an earlier finish wrote (the same steps, the best evaluated again)"
        );
    }
    if f.replaced > 0 {
        eprintln!(
            "warning: the fast route was off by more than {} in {} (first: {:?}); they hold the reference route's numbers; see `verification` in summary.json",
            v.tolerance,
            plural(f.replaced, "configuration"),
            v.replaced_ids
        );
    }
    if let Some((id, status)) = r.first_failures.first() {
        eprintln!(
            "warning: {} failed (first: config {id}: {status}); see the status column and summary.json",
            plural(r.failed, "configuration")
        );
    }
}

/// The nearest misses of a ranking with nothing feasible, and how close each bound
/// comes.
pub fn misses(m: &results::summary::NearestMisses, metric: &str) {
    println!(
        "  the nearest misses (fewest bounds broken, then the smallest total relative violation):"
    );
    for x in &m.misses {
        let axes: Vec<String> =
            x.axes.iter().map(|(a, v)| format!("{a} = {}", crate::table::float(*v))).collect();
        let values: Vec<String> = x
            .values
            .iter()
            .filter(|(c, _)| c.as_str() != metric)
            .map(|(c, v)| format!("{c} = {}", text(*v)))
            .collect();
        println!(
            "    config {} ({}): {metric} = {}; breaks {} ({} past its limits in all); {}",
            x.config_id,
            axes.join(", "),
            text(x.metric),
            x.violated.join(", "),
            runner::report::format::violation(x.violation),
            values.join(", ")
        );
    }
    let reach: Vec<String> = m
        .reach
        .iter()
        .map(|r| {
            let best = r.best.zip(r.config_id);
            reach_words(&r.bound, &r.column, best, r.values.iter().map(|(c, v)| (c.as_str(), *v)))
        })
        .collect();
    println!("  the best each bound's column reaches, whatever the others: {}", reach.join("; "));
}

/// One bound's best value over the configurations, the configuration that has it,
/// and that configuration's value of each other bounded column (`values`, by column).
fn reach_words<'a>(
    bound: &str,
    column: &str,
    best: Option<(f64, u64)>,
    values: impl Iterator<Item = (&'a str, Option<f64>)>,
) -> String {
    let Some((v, id)) = best else { return format!("{bound}: no value") };
    let others: Vec<String> =
        values.filter(|(c, _)| *c != column).map(|(c, v)| format!("{c} = {}", text(v))).collect();
    let at =
        if others.is_empty() { String::new() } else { format!(", with {}", others.join(", ")) };
    format!("{bound}: {} (config {id}{at})", crate::table::float(v))
}

/// What `[robust]` evaluated, and the best configuration's robust statistics.
fn robustness(
    study: &Study,
    r: &results::summary::RobustSummary,
    best: Option<&results::summary::Configuration>,
) {
    let failed =
        if r.failed_cases > 0 { format!(", {} failed", r.failed_cases) } else { String::new() };
    println!(
        "robust: {} cases per configuration ({} in all{failed}), the statistics over {}",
        r.cases_per_configuration, r.cases, r.statistics_over
    );
    let Some(best) = best else { return };
    for m in &r.metrics {
        let mut stats = vec![format!("{m} = {}", text(best.value(m)))];
        let mut names = vec![format!("{m}_best"), format!("{m}_worst")];
        names.extend(
            r.quantiles.iter().map(|&q| format!("{m}_{}", study_spec::robust::quantile_name(q))),
        );
        if r.exceed.contains_key(m) {
            names.push(format!("{m}_p_exceed"));
        }
        stats.extend(names.iter().map(|n| format!("{n} = {}", text(best.value(n)))));
        println!("  best, config {}: {}", best.config_id.unwrap_or(0), stats.join(", "));
    }
    let shares = case_shares(study, best);
    if !shares.is_empty() {
        println!(
            "  best, config {}, its cases against the bounds: {}",
            best.config_id.unwrap_or(0),
            shares.join(", ")
        );
    }
}

/// The shares of `c`'s `[robust]` cases that meet the study's bounds
/// (`p_feasible`) and that break each column's (`{column}_p_break`), in words.
fn case_shares(study: &Study, c: &results::summary::Configuration) -> Vec<String> {
    let Some(r) = &study.robust else { return Vec::new() };
    r.bound_columns()
        .filter_map(|k| {
            Some(format!("{} = {} %", k.name, crate::table::float(c.value(&k.name)? * 100.0)))
        })
        .collect()
}

/// A value as the summary lines print it: 6 significant digits, or `null`.
fn text(v: Option<f64>) -> String {
    v.map_or_else(|| "null".to_owned(), crate::table::float)
}

/// Draws the plots (`plots`) and writes the report (`report`) of the finished folder
/// of `writer`, saying where they are unless `quiet`; a figure that cannot be drawn
/// is skipped with a note. The figures' digests, listed in the folder's manifest
/// (before the report is rendered: it inlines them through them), for the caller's
/// last write of the manifest.
pub fn draw(
    writer: &results::writer::ResultsWriter,
    study: &Study,
    plots: bool,
    report: bool,
    quiet: bool,
) -> anyhow::Result<std::collections::BTreeMap<String, String>> {
    use anyhow::Context as _;
    let dir = writer.dir();
    let mut digests = std::collections::BTreeMap::new();
    if plots {
        let plotted = runner::plots::write_all(dir, study, None)
            .with_context(|| format!("plotting into {}", dir.join(PLOTS).display()))?;
        // Listed in the manifest before the report inlines them through their digests.
        digests = results::store::plot_digests(&plotted.files)?;
        let mut m = results::manifest::Manifest::read(dir)?;
        m.plots = digests.clone();
        writer.manifest(&m)?;
        for note in &plotted.skipped {
            eprintln!("note: {note}");
        }
        if !quiet {
            println!("plots: {} files in {}", plotted.files.len(), dir.join(PLOTS).display());
        }
    }
    if report {
        let html = runner::report::render(dir, study).context("rendering the report")?;
        let path = writer.text(REPORT, &html)?;
        if !quiet {
            println!("report: {}", path.display());
        }
    }
    Ok(digests)
}

/// Prints what the optimisation found: the optimum beside the grid's best, what it
/// binds and what relaxing each binding bound buys, the trade-off.
fn optimized(study: &Study, o: &results::summary::OptimizeSummary) {
    let metric = &o.objective;
    println!(
        "optimum by {metric} ({} searches, {} evaluations, {:.1} s{}):",
        o.searches,
        o.evaluations,
        o.wall_time_s,
        if o.unconverged > 0 {
            format!("; {} stopped at their limit", o.unconverged)
        } else {
            String::new()
        }
    );
    let Some(b) = &o.best else {
        println!("  nothing evaluated");
        return;
    };
    let vars: Vec<String> = b
        .variables
        .iter()
        // To every digit: a value to enter again (`rank --optimum --format toml`).
        .map(|(n, v)| format!("{n} = {v:?}"))
        .collect();
    let value =
        b.configuration.value(metric).map_or_else(|| "null".to_owned(), |v| format!("{v:.6}"));
    let grid = o
        .grid_best
        .as_ref()
        .and_then(|g| g.value(metric))
        .map_or_else(|| "no feasible configuration".to_owned(), |v| format!("{v:.6}"));
    let day =
        b.configuration.verdict.as_ref().map_or_else(String::new, |v| format!("; {}", v.words));
    println!(
        "  {}{}: {metric} = {value} (the grid's best {grid}){day}",
        if b.feasible { "" } else { "INFEASIBLE " },
        vars.join(", ")
    );
    if !b.binding.is_empty() {
        println!("  binds {}", b.binding.join(", "));
    }
    let shares = case_shares(study, &b.configuration);
    if !shares.is_empty() {
        println!("  its cases against the bounds: {}", shares.join(", "));
    }
    for r in &o.relaxations {
        match (r.objective, r.change) {
            (Some(v), Some(d)) => println!(
                "  relaxing {} by 10 % to {}: {metric} = {v:.6} ({d:+.6})",
                r.bound,
                crate::table::float(r.relaxed)
            ),
            _ => println!(
                "  relaxing {} by 10 % to {}: nothing feasible",
                r.bound,
                crate::table::float(r.relaxed)
            ),
        }
    }
    if let Some(t) = &o.front {
        use runner::report::format::{crossing_words, front_point};
        let value = |_: &str, v: f64| crate::table::float(v);
        let points: Vec<String> = t
            .points
            .iter()
            .map(|p| {
                format!("{} -> {}", crate::table::float(p.value), front_point(p, metric, &value))
            })
            .collect();
        println!("  front of {} ({}): {}", t.columns.join(", "), t.side, points.join("; "));
        if let Some(g) = &t.target {
            let at = |v: f64| crate::table::float(round4(v));
            println!("  {}", crossing_words(g, metric, &t.columns.join(", "), &at));
        }
    }
}

/// `v` to four significant digits (for printing, not storing).
fn round4(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(3 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}
