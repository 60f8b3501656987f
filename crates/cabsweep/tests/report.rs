//! report.html: one self-contained page per results folder (issue-level checks of
//! its structure; scripts/report-screenshot.sh looks at it in a browser).

mod common;

use std::path::Path;

use common::{cabsweep, repo, run, study_path, summary};
use polars::prelude::*;
use results::summary::Summary;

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

/// Every element the report opens, it closes.
fn assert_balanced(html: &str) {
    for tag in [
        "table",
        "thead",
        "tbody",
        "tr",
        "td",
        "figure",
        "figcaption",
        "section",
        "ul",
        "li",
        "h2",
        "h3",
        "p",
        "dl",
        "svg",
        "script",
        "style",
    ] {
        let opens =
            html.matches(&format!("<{tag}>")).count() + html.matches(&format!("<{tag} ")).count();
        assert_eq!(opens, html.matches(&format!("</{tag}>")).count(), "<{tag}> opened and closed");
    }
    let th = html.matches("<th>").count() + html.matches("<th ").count();
    assert_eq!(th, html.matches("</th>").count(), "<th> opened and closed");
}

/// Checks the table of ranking `k` of summary `s` under `heading`: the baseline, then
/// every one of the summary's best, in order; the best are feasible, so none of their
/// cells is past a bound; a cell binds where its value is within 5 % of its bound
/// (docs/study-format.md), whichever side the bound is on. Returns the best.
fn check_ranking_table(
    html: &str,
    s: &Summary,
    heading: &str,
    k: usize,
) -> Vec<results::summary::Configuration> {
    let best = s.rankings[k].best.clone();
    let rows = body_rows(html, heading);
    assert_eq!(rows.len(), best.len() + 1);
    assert!(rows[0].contains("class=\"baseline\""));
    let bounds: Vec<(String, f64, bool)> = s
        .constraints
        .bounds
        .iter()
        .flat_map(|b| {
            let max = b.max.map(|v| (b.column.clone(), v, true));
            let min = b.min.map(|v| (b.column.clone(), v, false));
            max.into_iter().chain(min)
        })
        .collect();
    assert!(!bounds.is_empty());
    let mut binds = 0;
    for (row, b) in rows[1..].iter().zip(&best) {
        let id = b.config_id.unwrap();
        assert!(row.contains(&format!("<td>{id}</td>")), "row of {id}: {row}");
        assert!(!row.contains("violates"), "a feasible configuration is past a bound: {row}");
        for (c, bound, max) in &bounds {
            let v = b.value(c).unwrap_or_else(|| panic!("the summary holds {c} of {id}"));
            assert!(if *max { v <= *bound } else { v >= *bound });
            binds += usize::from((v - bound).abs() <= 0.05 * bound.abs());
        }
    }
    let marked: usize = rows[1..].iter().map(|r| r.matches("class=\"binds\"").count()).sum();
    assert_eq!(marked, binds);
    best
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
    assert_balanced(&html);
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

    let ranking = &s.rankings[0];
    assert_eq!(ranking.metric_column, "a8");
    let best = check_ranking_table(&html, &s, "<h3>By a8</h3>", 0);
    for (row, b) in body_rows(&html, "<h3>By a8</h3>")[1..].iter().zip(&best) {
        let verdict = b.a8_verdict.unwrap().name();
        assert!(row.contains(&format!("class=\"text verdict {verdict}\"")), "verdict: {row}");
    }
    // The bounds head their columns in the table's units (mm for sags).
    assert!(html.contains("<th>≤ 60</th>") && html.contains("<th>≤ 110</th>"));
    // What changed, in words, from the axes' values as the study defines them:
    // mount_scale scales k_c1 and k_c2, mount_eta sets eta_c1 and eta_c2 (0 in the
    // baseline), seat_scale scales k_s.
    for b in &best {
        let id = b.config_id.unwrap();
        let at = html.find(&format!("(configuration {id}): ")).expect("a sentence per best");
        let words = &html[at..at + html[at..].find("</li>").unwrap()];
        let axis = |n: &str| b.axes[n];
        let expect = [
            (axis("seat_scale"), 1.0, format!("k_s ×{}", axis("seat_scale"))),
            (axis("mount_scale"), 1.0, format!("k_c1, k_c2 ×{}", axis("mount_scale"))),
            (axis("mount_eta"), 0.0, format!("eta_c1, eta_c2 0 → {}", axis("mount_eta"))),
        ];
        for (v, base, text) in expect {
            assert_eq!(words.contains(&text), (v - base).abs() > 1e-12, "{text:?} in {words:?}");
        }
    }

    // The front: its size in the table's heading and in the scatter's legend.
    let front = s.pareto[0].front.len();
    assert!(html.contains(&format!("front ({front})")), "the scatter's legend");
    let plural = if front == 1 { "configuration" } else { "configurations" };
    assert!(html.contains(&format!(": {front} {plural}")));
    // The day, operation by operation.
    for op in ["compaction", "finishing", "transport"] {
        assert!(html.contains(&format!("<td class=\"text\">{op}</td>")));
    }
}

#[test]
fn a_bound_on_a_mode_is_judged_from_the_modes_and_min_bounds_bind_from_below() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    run(&study_path("design-grid"), dir, &["--no-plots"]);
    let html = report(dir);
    assert_self_contained(&html);
    assert_balanced(&html);
    let s = summary(dir);
    assert!(s.constraints.bounds.iter().any(|b| b.column == "mode1_hz"));
    for (k, tag) in ["28", "35"].iter().enumerate() {
        check_ranking_table(&html, &s, &format!("<h3>With the drum at {tag} Hz"), k);
    }
    assert!(html.contains("<th>≥ 1</th>"));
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
    // parameters by decreasing S1 until their sum reaches 0.9; short of that, by
    // decreasing ST until the others' ST sum to at most 0.1.
    let file = std::fs::File::open(dir.join("sensitivity.parquet")).unwrap();
    let df = ParquetReader::new(file).finish().unwrap();
    let col = |n: &str| df.column(n).unwrap().clone();
    let (metric, param, s1, st) = (col("metric"), col("param"), col("s1"), col("st"));
    let (metric, param) = (metric.str().unwrap(), param.str().unwrap());
    let (s1, st) = (s1.f64().unwrap(), st.f64().unwrap());
    let mut metrics: Vec<&str> = (0..df.height()).filter_map(|i| metric.get(i)).collect();
    metrics.dedup();
    assert_eq!(metrics.len(), 2);
    let mut branches = (0, 0);
    for m in metrics {
        let rows = |of: &polars::prelude::Float64Chunked| -> Vec<(&str, f64)> {
            let mut r: Vec<(&str, f64)> = (0..df.height())
                .filter(|&i| metric.get(i) == Some(m))
                .map(|i| (param.get(i).unwrap(), of.get(i).unwrap().max(0.0)))
                .collect();
            r.sort_by(|a, b| b.1.total_cmp(&a.1));
            r
        };
        let (mut sum, mut named) = (0.0, Vec::new());
        for (p, v) in rows(s1) {
            if sum >= 0.9 - 1e-12 {
                break;
            }
            sum += v;
            named.push(p);
        }
        let at = html.find(&format!("the variance of <b>{m}</b>"));
        let at = at.unwrap_or_else(|| panic!("no sentence for {m}"));
        let start = html[..at].rfind("<li>").unwrap();
        let sentence = &html[start..at + html[at..].find("</li>").unwrap()];
        if sum >= 0.9 - 1e-12 {
            branches.0 += 1;
            for p in &named {
                assert!(sentence.contains(&format!("{p} (")), "{m}: {p} missing from {sentence:?}");
            }
            assert_eq!(sentence.matches(" (").count(), named.len() + 1, "{sentence:?}");
        } else {
            branches.1 += 1;
            let totals = rows(st);
            let mut left: f64 = totals.iter().map(|t| t.1).sum();
            let mut kept = Vec::new();
            for (p, t) in &totals {
                if left <= 0.1 + 1e-12 {
                    break;
                }
                left -= t;
                kept.push(*p);
            }
            for (p, _) in &totals {
                let named = sentence.contains(&format!("{p} (ST"));
                assert_eq!(named, kept.contains(p), "{m}: {p} in {sentence:?}");
            }
        }
    }
    // sobol-small has one metric of each kind.
    assert_eq!(branches, (1, 1));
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

/// A grid past the heat maps' raster threshold: design-grid's study over alpha (60
/// values) and the mounts (50), the cab mass at the reference's, 3000 configurations
/// and a heat map per drum point. Each heat map is one image of its cells in an SVG
/// under 150 kB, inlined in a page under 1.5 MB that still asks for nothing beyond
/// itself. (Drawn a rectangle per cell, each heat map's SVG was 791 kB and the page
/// 2.47 MB; with the image, 66 kB and 1.02 MB, the two Pareto scatters of 3000
/// points 303 kB each.)
#[test]
fn a_fine_grid_draws_each_heat_map_as_one_image_and_the_page_stays_small() {
    let tmp = tempfile::tempdir().unwrap();
    let mut text = std::fs::read_to_string(study_path("design-grid")).unwrap();
    for (from, to) in [
        ("linspace = [0.5, 1.5, 21]", "linspace = [0.5, 1.5, 60]"),
        ("linspace = [0.6, 1.4, 21]", "linspace = [0.6, 1.4, 50]"),
        ("linspace = [0.8, 1.2, 21]", "values = [1.0]"),
    ] {
        assert!(text.contains(from), "design-grid has {from}");
        text = text.replace(from, to);
    }
    let file = tmp.path().join("fine-grid.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("out");
    run(&file, &dir, &[]);
    assert!(summary(&dir).counts.configurations >= runner::plots::heatmap::RASTER_FROM as u64);
    let maps: Vec<std::path::PathBuf> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_str().unwrap();
            name.starts_with("heatmap-") && name.ends_with(".svg")
        })
        .collect();
    assert_eq!(maps.len(), 2, "one per drum point: {maps:?}");
    for map in &maps {
        let svg = std::fs::read_to_string(map).unwrap();
        assert_eq!(svg.matches("<image ").count(), 1, "{}", map.display());
        assert!(svg.len() < 150_000, "{}: {} bytes", map.display(), svg.len());
    }
    let html = report(&dir);
    assert_self_contained(&html);
    assert_balanced(&html);
    assert_eq!(html.matches("<image ").count(), 2);
    assert_eq!(html.matches("href=\"data:image/png;base64,").count(), 2);
    assert!(html.len() < 1_500_000, "report.html: {} bytes", html.len());
}
