//! report.html: one self-contained page per results folder (issue-level checks of
//! its structure; scripts/report-screenshot.sh looks at it in a browser).

mod common;

use std::path::Path;

use common::{cabsweep, repo, study_path};
use polars::prelude::*;
use serde_json::Value;

fn run(study: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", study.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"];
    args.extend(extra);
    let o = cabsweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn report(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("report.html")).expect("run writes report.html")
}

/// The page asks for nothing beyond itself: no URL of any scheme, no file it would
/// load (image, script, style sheet, frame, font).
fn assert_self_contained(html: &str) {
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    for needle in ["http:", "https:", "//cdn", "src=", "<link", "<iframe", "url(", "@import"] {
        assert!(!html.contains(needle), "report.html contains {needle:?}");
    }
}

/// The rows of the `<tbody>` of the table that follows `heading` in `html`.
fn body_rows<'a>(html: &'a str, heading: &str) -> Vec<&'a str> {
    let at = html.find(heading).unwrap_or_else(|| panic!("no {heading:?}"));
    let rest = &html[at..];
    let body = &rest[rest.find("<tbody>").unwrap()..rest.find("</tbody>").unwrap()];
    body.split("<tr").skip(1).collect()
}

#[test]
fn the_report_of_a_day_holds_every_section_and_asks_for_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    run(&study_path("daily-exposure"), dir, &[]);
    let html = report(dir);
    assert_self_contained(&html);
    let s = summary(dir);
    for id in ["findings", "rankings", "exposure", "pareto", "plots", "study", "run", "data"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "no section {id}");
    }

    // Every plot of the folder is inlined, once.
    let mut stems: Vec<String> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "svg").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    stems.sort();
    assert!(stems.iter().any(|s| s == "daily-exposure") && stems.iter().any(|s| s == "pareto"));
    assert_eq!(html.matches("<svg ").count(), stems.len());
    for stem in &stems {
        assert_eq!(html.matches(&format!("<figure id=\"fig-{stem}\"")).count(), 1, "{stem}");
    }

    // The ranking by a8: the baseline, then every one of the summary's best, in order,
    // each with its verdict; the best are feasible, so none of their cells is past a
    // bound, and a cell binds where its value is within 5 % of its bound.
    let ranking = &s["rankings"][0];
    assert_eq!(ranking["metric_column"], "a8");
    let best = ranking["best"].as_array().unwrap();
    let rows = body_rows(&html, "<h3>By a8</h3>");
    assert_eq!(rows.len(), best.len() + 1);
    assert!(rows[0].contains("class=\"baseline\""));
    let bounds: Vec<(String, f64)> = s["constraints"]["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| (b["column"].as_str().unwrap().to_owned(), b["max"].as_f64().unwrap()))
        .collect();
    let mut binds = 0;
    for (row, b) in rows[1..].iter().zip(best) {
        let id = b["config_id"].as_u64().unwrap();
        assert!(row.contains(&format!("<td>{id}</td>")), "row of {id}: {row}");
        let verdict = b["a8_verdict"].as_str().unwrap();
        assert!(row.contains(&format!("class=\"text verdict {verdict}\"")), "verdict of {id}");
        assert!(!row.contains("violates"), "a feasible configuration is past a bound: {row}");
        for (c, max) in &bounds {
            let v = b["metrics"][c.as_str()].as_f64().unwrap();
            assert!(v <= *max);
            binds += usize::from(max - v <= 0.05 * max);
        }
    }
    assert_eq!(
        rows[1..].iter().map(|r| r.matches("class=\"binds\"").count()).sum::<usize>(),
        binds
    );
    // The bounds head their columns in the table's units (mm for sags).
    assert!(html.contains("<th>≤ 60</th>") && html.contains("<th>≤ 110</th>"));
    // The words of what changed name the parameters the axes move, by their factor.
    let first = best[0]["config_id"].as_u64().unwrap();
    assert!(html.contains(&format!("(configuration {first}): ")));
    assert!(html.contains("eta_c1, eta_c2 0 → 0.3") || html.contains("eta_c1, eta_c2 0 →"));

    // The front: its size in the table's heading and in the scatter's legend.
    let front = s["pareto"][0]["front"].as_array().unwrap().len();
    assert!(html.contains(&format!("front ({front})")), "the scatter's legend");
    let plural = if front == 1 { "configuration" } else { "configurations" };
    assert!(html.contains(&format!(": {front} {plural}")));
    // The day, operation by operation.
    for op in ["compaction", "finishing", "transport"] {
        assert!(html.contains(&format!("<td class=\"text\">{op}</td>")));
    }
}

#[test]
fn the_sensitivity_sentence_names_the_parameters_that_explain_90_percent() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    run(&repo().join("crates/cabsweep/tests/data/sobol-small.toml"), dir, &[]);
    let html = report(dir);
    assert_self_contained(&html);
    assert!(html.contains("<figure id=\"fig-sensitivity\""));
    // From sensitivity.parquet, not the summary the report reads: per metric, the
    // parameters by decreasing S1 until their sum reaches 0.9.
    let file = std::fs::File::open(dir.join("sensitivity.parquet")).unwrap();
    let df = ParquetReader::new(file).finish().unwrap();
    let (metric, param, s1) = (
        df.column("metric").unwrap().str().unwrap(),
        df.column("param").unwrap().str().unwrap(),
        df.column("s1").unwrap().f64().unwrap(),
    );
    let mut metrics: Vec<&str> = (0..df.height()).filter_map(|i| metric.get(i)).collect();
    metrics.dedup();
    assert_eq!(metrics.len(), 2);
    for m in metrics {
        let mut rows: Vec<(&str, f64)> = (0..df.height())
            .filter(|&i| metric.get(i) == Some(m))
            .map(|i| (param.get(i).unwrap(), s1.get(i).unwrap()))
            .collect();
        rows.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut sum = 0.0;
        let mut named = Vec::new();
        for (p, v) in rows {
            if sum >= 0.9 {
                break;
            }
            sum += v.max(0.0);
            named.push(p);
        }
        let at = html.find(&format!("the variance of <b>{m}</b>"));
        let at = at.unwrap_or_else(|| panic!("no sentence for {m}"));
        let start = html[..at].rfind("<li>").unwrap();
        let sentence = &html[start..at + html[at..].find("</li>").unwrap()];
        if sum >= 0.9 {
            for p in &named {
                assert!(sentence.contains(&format!("{p} (")), "{m}: {p} missing from {sentence:?}");
            }
            assert_eq!(sentence.matches(" (").count(), named.len() + 1, "{sentence:?}");
        } else {
            assert!(sentence.contains("interactions"), "{sentence:?}");
        }
    }
}

#[test]
fn report_takes_in_the_plots_drawn_after_a_run_without_them() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    run(&study_path("paper-alpha"), dir, &["--no-plots"]);
    let html = report(dir);
    assert_self_contained(&html);
    assert!(html.contains("No plots were drawn") && !html.contains("<svg"));
    let d = dir.to_str().unwrap();
    assert!(cabsweep(&["plot", d]).status.success());
    let o = cabsweep(&["report", d]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = report(dir);
    assert_self_contained(&html);
    assert!(
        html.contains("<figure id=\"fig-seat-response\"") && !html.contains("No plots were drawn")
    );
    // --no-report leaves none; --force removes an old one with the rest.
    run(&study_path("paper-alpha"), dir, &["--force", "--no-report", "--no-plots"]);
    assert!(!dir.join("report.html").exists());
    // A folder that is not finished gets no report.
    let o = cabsweep(&["report", tmp.path().join("nothing").to_str().unwrap()]);
    assert!(!o.status.success());
}
