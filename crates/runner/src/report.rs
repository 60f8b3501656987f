//! `report.html`: one self-contained page per results folder for a design review.
//!
//! It is rendered from what the folder already holds: `summary.json` (counts,
//! verification, rankings, exposure, constraints, Pareto fronts, sensitivity), the
//! study stored in the manifest, and the plots' SVG files, inlined. The page makes
//! no request of its own: no external script, style sheet, font or image, and no
//! URL anywhere in it (the SVGs' namespace attribute is dropped, which HTML does not
//! need). A few lines of inline script sort a table by a click on its header; the
//! page reads the same without them and prints on A4.
//!
//! Every number on the page is one of the summary's, a ratio of two of them (the
//! change against the baseline, a parameter's factor from the study's baseline), or
//! a sum of the summary's indices (the sensitivity sentence, `analysis::shares`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;
use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE, Verdict};
use solver_core::{Param, ParamKind, Params};
use study_spec::columns::{MetricColumn, metric_columns};
use study_spec::{Bound, Side, Study};

use results::layout::{PLOTS, SUMMARY};

/// A value within this fraction of its bound "binds" (on a grid the optimum sits
/// near, not on, the bound that stops it).
pub const BINDS_WITHIN: f64 = 0.05;

/// Share of the variance the sensitivity sentence accounts for.
pub const EXPLAINED: f64 = 0.9;

/// Rows of a Pareto front listed in its table.
const FRONT_ROWS: usize = 20;

/// The plots in the order and with the captions the report shows them: (file stem
/// or prefix, caption).
const FIGURES: [(&str, &str); 9] = [
    (
        "daily-exposure",
        "Daily exposure A(8) of the baseline and the best configurations against the action value (dashed) and the limit value (solid) of Directive 2002/44/EC.",
    ),
    (
        "day-spectra",
        "The seat's frequency-weighted acceleration spectrum under each operation of the day: vertical (Wk, solid) and fore-aft (Wd, dashed); the drum's line is marked.",
    ),
    (
        "sensitivity",
        "Sensitivity, largest first: first-order (S1) and total (ST) Sobol indices with their bootstrap intervals, or the one-at-a-time elasticities.",
    ),
    (
        "pareto",
        "Every configuration over the first two objectives of [rank] pareto: the front (red: no other configuration is as good in both and better in one), the feasible (blue), those outside the bounds (grey), and the baseline (cross).",
    ),
    (
        "heatmap-",
        "The ranking metric over the two axes that matter most, the other axes at the best configuration's values; cells outside the bounds are struck through.",
    ),
    (
        "seat-response",
        "Seat acceleration under the road alone (left: the road's amplitude over its band) and with each drum point's response added (the combined peak), for the baseline and the best configurations (every configuration of a small study).",
    ),
    ("cab-pitch-response", "Cab pitch acceleration, as for the seat."),
    (
        "drum-transmissibility",
        "Transmissibility from the drum to the seat and the cab, 0.1 to 60 Hz, with the drum's operating points marked.",
    ),
    (
        "mount-stiffness",
        "The cab mounts' dynamic stiffness |κ| and loss factor from 0.1 to 60 Hz (docs/model.md section 11).",
    ),
];

/// Renders the report of the complete results folder `dir` of `study`.
pub fn render(dir: &Path, study: &Study) -> Result<String> {
    let path = dir.join(SUMMARY);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let summary: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let figures = figures(&dir.join(PLOTS))?;
    Ok(Page { study, columns: metric_columns(study), s: &summary, figures }.html())
}

/// An inlined plot: its file stem and SVG markup.
struct Figure {
    stem: String,
    svg: String,
}

/// The plots' SVGs in `plots`, in [`FIGURES`] order (none when no plots were drawn).
fn figures(plots: &Path) -> Result<Vec<Figure>> {
    if !plots.is_dir() {
        return Ok(Vec::new());
    }
    let mut found: Vec<Figure> = Vec::new();
    for entry in std::fs::read_dir(plots).with_context(|| format!("listing {}", plots.display()))? {
        let path = entry?.path();
        let (Some(stem), Some("svg")) =
            (path.file_stem().and_then(|s| s.to_str()), path.extension().and_then(|e| e.to_str()))
        else {
            continue;
        };
        if stem.starts_with('.') {
            continue;
        }
        let svg = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        found.push(Figure { stem: stem.to_owned(), svg: inline_svg(&svg) });
    }
    let order =
        |stem: &str| FIGURES.iter().position(|(p, _)| stem.starts_with(p)).unwrap_or(FIGURES.len());
    found.sort_by(|a, b| order(&a.stem).cmp(&order(&b.stem)).then(a.stem.cmp(&b.stem)));
    Ok(found)
}

/// `svg` ready to sit in HTML: no XML declaration, no namespace URL, and scaling with
/// the page (its viewBox kept, its width and height left to the style sheet).
fn inline_svg(svg: &str) -> String {
    let body = svg.trim_start();
    let body = match body.strip_prefix("<?xml") {
        Some(rest) => rest.split_once("?>").map_or(rest, |(_, r)| r).trim_start(),
        None => body,
    };
    body.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1).replacen(
        "<svg ",
        "<svg role=\"img\" ",
        1,
    )
}

/// The caption of plot `stem`.
fn caption(stem: &str) -> &'static str {
    FIGURES.iter().find(|(p, _)| stem.starts_with(p)).map_or("", |(_, c)| c)
}

/// A table header for column `c` of `columns`' study: its name, breakable after
/// each `_`, and its unit.
fn column_head(columns: &[MetricColumn], c: &str) -> String {
    match unit_of(columns, c).0 {
        "" | "-" => head(c),
        unit => format!("{}<br>({})", head(c), esc(&pretty(unit))),
    }
}

/// A column name for a table header: escaped, breakable after each `_`.
fn head(name: &str) -> String {
    esc(name).replace('_', "_<wbr>")
}

/// Escapes text for HTML.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `v` to four significant digits, plainly (no exponent between 1e-3 and 1e6).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "–".to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        // 3.100e6 -> 3.1e6, 1.000e-6 -> 1e-6.
        let e = format!("{v:.3e}");
        return match e.split_once('e') {
            Some((m, x)) if m.contains('.') => {
                format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => e,
        };
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
}

/// The relative change from `base` to `v`, as a signed percentage.
fn change(v: f64, base: f64) -> String {
    if !(v.is_finite() && base.is_finite()) || base == 0.0 {
        return String::new();
    }
    let pct = (v - base) / base.abs() * 100.0;
    if pct.abs() < 0.005 {
        return "±0 %".to_owned();
    }
    let sign = if pct < 0.0 { "−" } else { "+" };
    format!("{sign}{} %", num(pct.abs()).trim_end_matches(".0"))
}

/// A unit as printed: `m/s^2` as `m/s²`.
fn pretty(unit: &str) -> String {
    unit.replace("^2", "²")
}

/// How a column is shown, given the study's metric columns: its unit and the factor
/// from SI (sags and strokes in mm).
fn unit_of(columns: &[MetricColumn], column: &str) -> (&'static str, f64) {
    if let Some(c) = columns.iter().find(|c| c.name == column) {
        let unit = c.metric.unit();
        return if unit == "m" { ("mm", 1e3) } else { (unit, 1.0) };
    }
    if column.ends_with("_hz") {
        return ("Hz", 1.0);
    }
    if let Some(p) = Param::from_name(column) {
        return (p.kind().unit(), 1.0);
    }
    ("", 1.0)
}

/// Whether two parameter values differ by more than rounding (1e-12 relative).
fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-12 * a.abs().max(b.abs())
}

/// What changed from the baseline to `params`, in words: the parameters grouped by
/// their common factor (`k_c1, k_c2 ×0.6`), or their new value where a factor says
/// little (a loss factor from 0, a distance).
pub fn changes(base: &Params, params: &Params) -> Vec<String> {
    let mut groups: Vec<(String, Vec<&'static str>)> = Vec::new();
    for p in Param::ALL {
        let (b, v) = (base.get(p), params.get(p));
        if !differs(v, b) {
            continue;
        }
        let ratio = matches!(
            p.kind(),
            ParamKind::Mass
                | ParamKind::Inertia
                | ParamKind::Stiffness
                | ParamKind::Damping
                | ParamKind::Height
        ) && b != 0.0;
        let what = if ratio {
            format!("×{}", num(v / b))
        } else {
            let unit = match p.kind().unit() {
                "-" => String::new(),
                u => format!(" {u}"),
            };
            format!("{} → {}{unit}", num(b), num(v))
        };
        match groups.iter_mut().find(|g| g.0 == what) {
            Some(g) => g.1.push(p.name()),
            None => groups.push((what, vec![p.name()])),
        }
    }
    groups.into_iter().map(|(what, names)| format!("{} {what}", names.join(", "))).collect()
}

/// One analysed metric of the summary's sensitivity section ([`Page::analysed`]).
struct Analysed {
    metric: String,
    params: Vec<String>,
    /// First-order Sobol indices, or the elasticities of a one-at-a-time analysis.
    first: Vec<f64>,
    /// Total Sobol indices (none one at a time).
    total: Option<Vec<f64>>,
}

/// The page being written.
struct Page<'a> {
    study: &'a Study,
    /// The study's metric columns (their units).
    columns: Vec<MetricColumn>,
    s: &'a Value,
    figures: Vec<Figure>,
}

/// The style sheet: readable on a laptop, printable on A4.
const STYLE: &str = r#"
:root { --ink: #1d2430; --muted: #5b6472; --rule: #d8dce3; --band: #f4f6f9; --good: #1e7d32; --warn: #b25e00; --bad: #b3261e; }
* { box-sizing: border-box; }
body { font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; color: var(--ink); margin: 0; background: #fff; }
main { max-width: 1240px; margin: 0 auto; padding: 24px 20px 60px; }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 20px; margin: 36px 0 10px; padding-bottom: 4px; border-bottom: 2px solid var(--rule); }
h3 { font-size: 16px; margin: 22px 0 8px; }
p { margin: 6px 0 10px; max-width: 80ch; }
.meta, .note, figcaption { color: var(--muted); font-size: 13px; }
nav { margin: 14px 0 0; font-size: 14px; }
nav a { margin-right: 14px; color: #24588f; text-decoration: none; }
.findings { background: var(--band); border-left: 4px solid #24588f; padding: 10px 16px; margin: 18px 0; }
.findings li { margin: 4px 0; }
.table-wrap { overflow-x: auto; margin: 8px 0 14px; }
table { border-collapse: collapse; font-size: 12.5px; font-variant-numeric: tabular-nums; }
th, td { padding: 3px 4px; border-bottom: 1px solid var(--rule); text-align: right; white-space: nowrap; }
th { background: var(--band); font-weight: 600; vertical-align: bottom; white-space: normal; min-width: 3.2em; }
th.sort { cursor: pointer; }
th.sort::after { content: " ⇅"; color: var(--muted); font-weight: 400; font-size: 10px; }
td.text, th.text { text-align: left; white-space: normal; }
td.verdict { white-space: nowrap; }
tr.baseline td { background: #fff8e1; font-style: italic; }
tr.bounds th { font-weight: 400; color: var(--muted); font-size: 12px; }
td.binds { background: #fff1d6; font-weight: 600; }
td.violates { background: #fde2df; color: var(--bad); font-weight: 600; }
.below_action { color: var(--good); font-weight: 600; }
.between_action_and_limit { color: var(--warn); font-weight: 600; }
.above_limit { color: var(--bad); font-weight: 600; }
figure { margin: 16px 0 24px; page-break-inside: avoid; break-inside: avoid; }
figure svg { width: 100%; height: auto; max-width: 100%; border: 1px solid var(--rule); }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 16px; margin: 8px 0; font-size: 14px; }
dl.facts dt { color: var(--muted); }
dl.facts dd { margin: 0; }
code { font-size: 13px; background: var(--band); padding: 1px 4px; border-radius: 3px; }
@media print {
  body { font-size: 11pt; }
  main { max-width: none; padding: 0; }
  nav { display: none; }
  h2 { page-break-after: avoid; break-after: avoid; }
  .table-wrap { overflow: visible; }
  th.sort::after { content: ""; }
}
@page { size: A4; margin: 14mm; }
"#;

/// Sorts a table by the column whose header is clicked (numbers by `data-v`).
const SCRIPT: &str = r#"
document.querySelectorAll("table.sortable").forEach(function (table) {
  var head = table.tHead.rows[0];
  Array.prototype.forEach.call(head.cells, function (th, i) {
    th.classList.add("sort");
    th.addEventListener("click", function () {
      var body = table.tBodies[0];
      var rows = Array.prototype.filter.call(body.rows, function (r) { return !r.classList.contains("baseline"); });
      var up = th.dataset.dir !== "asc";
      th.dataset.dir = up ? "asc" : "desc";
      var key = function (r) {
        var c = r.cells[i];
        var v = c.dataset.v !== undefined ? parseFloat(c.dataset.v) : NaN;
        return isNaN(v) ? c.textContent.trim() : v;
      };
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (typeof x !== typeof y) { return typeof x === "number" ? -1 : 1; }
        return (x > y ? 1 : x < y ? -1 : 0) * (up ? 1 : -1);
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"#;

impl Page<'_> {
    fn html(&self) -> String {
        let st = self.study;
        let mut h = String::with_capacity(1 << 20);
        let title = format!("{}: cabsweep report", st.name);
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n",
            esc(&title)
        );
        self.header(&mut h);
        self.findings(&mut h);
        self.rankings(&mut h);
        self.exposure(&mut h);
        self.sensitivity(&mut h);
        self.pareto(&mut h);
        self.plots(&mut h);
        self.study_section(&mut h);
        self.run(&mut h);
        let _ = write!(
            h,
            "<h2 id=\"data\">The data</h2>\n<p>Every number here is in this folder: \
             <code>summary.json</code>, one row per configuration in <code>configs/</code> \
             (Parquet; polars: <code>pl.scan_parquet(\"configs/*.parquet\")</code>, DuckDB: \
             <code>SELECT * FROM 'configs/*.parquet'</code>), their ranks in \
             <code>ranks.parquet</code> (join on <code>config_id</code>), the curves of the best in \
             <code>curves.parquet</code>{}, and the plots as SVG and PNG in <code>plots/</code>. \
             The model is docs/model.md of cabsweep {}.</p>\n",
            if st.sensitivity.is_some() {
                ", the indices in <code>sensitivity.parquet</code>"
            } else {
                ""
            },
            esc(self.s["cabsweep_version"].as_str().unwrap_or("?"))
        );
        let _ = write!(h, "</main>\n<script>{SCRIPT}</script>\n</body>\n</html>\n");
        h
    }

    fn header(&self, h: &mut String) {
        let (st, s) = (self.study, self.s);
        let _ = writeln!(h, "<header>\n<h1>{}</h1>", esc(&st.name));
        if let Some(d) = &st.description {
            let _ = writeln!(h, "<p>{}</p>", esc(d));
        }
        let c = &s["compute"];
        let _ = writeln!(
            h,
            "<p class=\"meta\">cabsweep {} · {} · computed on {} with {} threads in {} s · study hash {}</p>",
            esc(s["cabsweep_version"].as_str().unwrap_or("?")),
            plural(s["counts"]["configurations"].as_u64().unwrap_or(0) as usize, "configuration"),
            esc(c["host"].as_str().unwrap_or("?")),
            c["threads"].as_u64().unwrap_or(0),
            num(c["wall_time_s"].as_f64().unwrap_or(f64::NAN)),
            esc(s["study_hash"].as_str().unwrap_or("?")),
        );
        let ranked = if self.baseline_alone() { "The baseline" } else { "Best configurations" };
        let mut nav = vec![("findings", "Findings"), ("rankings", ranked)];
        if !st.excitation.operations.is_empty() {
            nav.push(("exposure", "Daily exposure"));
        }
        if st.sensitivity.is_some() {
            nav.push(("sensitivity", "Sensitivity"));
        }
        if s["pareto"].as_array().is_some_and(|p| !p.is_empty()) {
            nav.push(("pareto", "Pareto front"));
        }
        nav.extend([
            ("plots", "Responses"),
            ("study", "The study"),
            ("run", "The run"),
            ("data", "The data"),
        ]);
        let links: Vec<String> =
            nav.iter().map(|(id, t)| format!("<a href=\"#{id}\">{t}</a>")).collect();
        let _ = writeln!(h, "<nav>{}</nav>\n</header>", links.join(""));
    }

    /// The baseline's value of metric column `c`.
    fn base_value(&self, c: &str) -> f64 {
        value_of(&self.s["baseline"], c)
    }

    /// The sentence of what changed from the baseline to configuration `id`, and what
    /// it did to metric column `metric`.
    fn change_words(&self, id: u64, metric: &str, value: f64) -> String {
        let st = self.study;
        let params = st.config(id).params;
        let what = changes(&st.base, &params);
        let what =
            if what.is_empty() { "the baseline's parameters".to_owned() } else { what.join("; ") };
        let base = self.base_value(metric);
        let (unit, k) = unit_of(&self.columns, metric);
        format!(
            "{what}: {metric} {} ({} → {} {})",
            change(value, base),
            num(base * k),
            num(value * k),
            pretty(unit)
        )
    }

    fn findings(&self, h: &mut String) {
        let (st, s) = (self.study, self.s);
        let mut items: Vec<String> = Vec::new();
        for r in s["rankings"].as_array().into_iter().flatten().filter(|_| !self.baseline_alone()) {
            let metric = r["metric_column"].as_str().unwrap_or("?");
            let Some(best) = r["best"].as_array().and_then(|b| b.first()) else {
                items.push(format!(
                    "No configuration is feasible for <b>{}</b>: every one breaks a bound (see the constraints below).",
                    esc(metric)
                ));
                continue;
            };
            let id = best["config_id"].as_u64().unwrap_or(0);
            let v = best["metrics"][metric].as_f64().unwrap_or(f64::NAN);
            let feasible = if st.constraints.is_empty() { "Best" } else { "Best feasible" };
            let day = match best["a8"].as_f64() {
                Some(a8) => format!(
                    "; its A(8) is {} m/s², {}",
                    num(a8),
                    verdict_words(&best["a8_verdict"])
                ),
                None => String::new(),
            };
            items.push(format!(
                "{feasible} by <b>{}</b>: configuration {id}, {}{day}.",
                esc(metric),
                esc(&self.change_words(id, metric, v))
            ));
        }
        if !st.excitation.operations.is_empty() {
            let b = &s["baseline"];
            let a8 = b["a8"].as_f64().unwrap_or(f64::NAN);
            items.push(format!(
                "The baseline's daily exposure A(8) is {} m/s², {} (Directive 2002/44/EC).",
                num(a8),
                verdict_words(&b["a8_verdict"])
            ));
        }
        let c = &s["constraints"];
        if !st.constraints.is_empty() {
            let binding: Vec<String> = c["bounds"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|b| b["removed"].as_u64().unwrap_or(0) > 0)
                .map(|b| format!("{} ({})", esc(b["name"].as_str().unwrap_or("?")), b["removed"]))
                .collect();
            items.push(format!(
                "{} of {} configurations meet every bound; the bounds that remove configurations: {}.",
                c["feasible"],
                s["counts"]["configurations"],
                if binding.is_empty() { "none".to_owned() } else { binding.join(", ") }
            ));
        }
        let strongest = self.strongest();
        if !strongest.is_empty() {
            items.push(format!(
                "The strongest influences ({}): {} (see Sensitivity).",
                if s["sensitivity"]["method"].as_str() == Some("sobol") {
                    "total Sobol index"
                } else {
                    "elasticity at the baseline"
                },
                strongest.join("; ")
            ));
        }
        let v = &s["verification"];
        items.push(format!(
            "The reference route re-evaluated {}; the largest relative deviation was {} (tolerance {}), {} replaced.",
            plural(v["checked"].as_u64().unwrap_or(0) as usize, "configuration"),
            deviation(&v["worst"]),
            num(v["tolerance"].as_f64().unwrap_or(f64::NAN)),
            v["replaced"]
        ));
        let _ = writeln!(h, "<section class=\"findings\" id=\"findings\">\n<ul>");
        for i in items {
            let _ = writeln!(h, "<li>{i}</li>");
        }
        let _ = writeln!(h, "</ul>\n</section>");
    }

    /// The columns of a ranking's table beyond the axes: the ranking metric, the
    /// combined peaks, A(8), the sags, the peak strokes (unless strokes are bounded)
    /// and every bounded column, each once.
    fn ranking_columns(&self, metric: &str, drum: Option<&str>) -> Vec<String> {
        let st = self.study;
        let mut cols = vec![metric.to_owned()];
        let tags: Vec<&str> = match drum {
            Some(t) => vec![t],
            None => st.drum_tags.iter().map(String::as_str).collect(),
        };
        for t in &tags {
            cols.push(format!("seat_combined_peak_{t}"));
            if drum.is_some() {
                cols.push(format!("cab_pitch_combined_peak_{t}"));
            }
        }
        if !st.excitation.operations.is_empty() {
            cols.push("a8".to_owned());
        }
        cols.extend(["sag_s", "sag_c1", "sag_c2"].map(String::from));
        // The peak strokes, unless the study bounds strokes of its own choosing.
        if !st.constraints.iter().any(|b| b.column.contains("stroke")) {
            cols.extend(["stroke_s_peak", "stroke_c1_peak", "stroke_c2_peak"].map(String::from));
        }
        for b in &st.constraints {
            cols.push(b.column.clone());
        }
        let mut seen = Vec::new();
        cols.retain(|c| {
            let known = self.columns.iter().any(|m| m.name == *c) || c.starts_with("mode");
            let keep = !seen.contains(c) && known;
            seen.push(c.clone());
            keep
        });
        cols
    }

    /// Whether the study is its baseline alone (no grid, no samples): nothing to rank.
    fn baseline_alone(&self) -> bool {
        self.study.len() == 1 && self.study.axes.is_empty()
    }

    /// The metrics of the summary's sensitivity analysis, each with its parameters'
    /// indices: every metric of a Sobol analysis; the ranking metrics of a one-at-a-time
    /// analysis (it covers every metric), their elasticities in `first`.
    fn analysed(&self) -> Vec<Analysed> {
        let sens = &self.s["sensitivity"];
        let floats = |v: &Value, key: &str| v[key].as_f64().unwrap_or(f64::NAN);
        match sens["method"].as_str() {
            Some("sobol") => sens["indices"]
                .as_object()
                .into_iter()
                .flatten()
                .filter_map(|(metric, v)| {
                    let idx = v["indices"].as_object()?;
                    Some(Analysed {
                        metric: metric.clone(),
                        params: idx.keys().cloned().collect(),
                        first: idx.values().map(|e| floats(e, "first")).collect(),
                        total: Some(idx.values().map(|e| floats(e, "total")).collect()),
                    })
                })
                .collect(),
            Some("oat") => study_spec::columns::rankings(self.study)
                .into_iter()
                .filter_map(|rc| {
                    let e = sens["elasticities"][rc.metric_column.as_str()].as_object()?;
                    Some(Analysed {
                        metric: rc.metric_column,
                        params: e.keys().cloned().collect(),
                        first: e.values().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect(),
                        total: None,
                    })
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    /// Per analysed metric, its three strongest parameters (by total Sobol index, or
    /// by the elasticity's size): `metric: a 0.38, b 0.21`.
    fn strongest(&self) -> Vec<String> {
        self.analysed()
            .into_iter()
            .map(|a| {
                let size = a.total.as_ref().unwrap_or(&a.first);
                let mut order: Vec<usize> =
                    (0..size.len()).filter(|&i| size[i].is_finite()).collect();
                order.sort_by(|&x, &y| size[y].abs().total_cmp(&size[x].abs()));
                let top: Vec<String> = order
                    .iter()
                    .take(3)
                    .map(|&i| format!("{} {}", a.params[i], num(size[i])))
                    .collect();
                format!("<b>{}</b>: {}", esc(&a.metric), esc(&top.join(", ")))
            })
            .collect()
    }

    fn rankings(&self, h: &mut String) {
        let (st, s) = (self.study, self.s);
        if self.baseline_alone() {
            let _ = writeln!(h, "<h2 id=\"rankings\">The baseline</h2>");
            let _ =
                writeln!(h, "<p>The study evaluates its baseline alone: nothing is ranked.</p>");
            for r in s["rankings"].as_array().into_iter().flatten() {
                let metric = r["metric_column"].as_str().unwrap_or("?");
                let drum = r["drum"]["tag"].as_str();
                let cols = self.ranking_columns(metric, drum);
                self.ranking_table(h, &[], &cols, metric, &[]);
            }
            return;
        }
        let _ = writeln!(h, "<h2 id=\"rankings\">Best configurations</h2>");
        let order = match st.rank.order {
            study_spec::Order::Asc => "lowest first",
            study_spec::Order::Desc => "highest first",
        };
        let _ = writeln!(
            h,
            "<p>Ranked by <b>{}</b> ({order}){}. The baseline is the first row. Values within {} % of a bound <span class=\"note\">(highlighted)</span> bind; values past one are red. Click a header to sort.</p>",
            esc(&st.metric_label(st.rank.by)),
            if st.constraints.is_empty() {
                String::new()
            } else {
                ", the feasible configurations only".to_owned()
            },
            BINDS_WITHIN * 100.0
        );
        for r in s["rankings"].as_array().into_iter().flatten() {
            let metric = r["metric_column"].as_str().unwrap_or("?");
            let drum = r["drum"]["tag"].as_str();
            let title = match (drum, r["drum"]["frequency_hz"].as_f64()) {
                (Some(_), Some(f)) => format!("With the drum at {} Hz ({})", num(f), esc(metric)),
                _ => format!("By {}", esc(metric)),
            };
            let _ = writeln!(h, "<h3>{title}</h3>");
            let best = r["best"].as_array().cloned().unwrap_or_default();
            let axes: Vec<String> = st.axes.iter().map(|a| a.name.clone()).collect();
            let cols = self.ranking_columns(metric, drum);
            self.ranking_table(h, &axes, &cols, metric, &best);
            if !best.is_empty() {
                let _ = writeln!(h, "<ul class=\"changes\">");
                for b in &best {
                    let id = b["config_id"].as_u64().unwrap_or(0);
                    let v = b["metrics"][metric].as_f64().unwrap_or(f64::NAN);
                    let _ = writeln!(
                        h,
                        "<li><b>#{}</b> (configuration {id}): {}</li>",
                        b["rank"],
                        esc(&self.change_words(id, metric, v))
                    );
                }
                let _ = writeln!(h, "</ul>");
            }
        }
    }

    fn ranking_table(
        &self,
        h: &mut String,
        axes: &[String],
        cols: &[String],
        metric: &str,
        best: &[Value],
    ) {
        let st = self.study;
        // Per column, once: its factor from SI and its bounds.
        let scale: Vec<f64> = cols.iter().map(|c| unit_of(&self.columns, c).1).collect();
        let bounds: Vec<Vec<&Bound>> = cols
            .iter()
            .map(|c| st.constraints.iter().filter(|b| b.column == *c).collect())
            .collect();
        let has_ops = !st.excitation.operations.is_empty();
        let _ = write!(
            h,
            "<div class=\"table-wrap\"><table class=\"sortable\">\n<thead><tr><th>rank</th><th>config</th>"
        );
        for a in axes {
            let _ = write!(h, "<th>{}</th>", head(a));
        }
        for c in cols {
            let _ = write!(h, "<th>{}</th>", column_head(&self.columns, c));
            if c == metric {
                let _ = write!(h, "<th>vs baseline</th>");
            }
            if c == "a8" && has_ops {
                let _ = write!(h, "<th class=\"text\">verdict</th>");
            }
        }
        let _ = writeln!(h, "</tr>");
        if !st.constraints.is_empty() {
            let _ = write!(h, "<tr class=\"bounds\"><th>bound</th><th></th>");
            for _ in axes {
                let _ = write!(h, "<th></th>");
            }
            for (j, c) in cols.iter().enumerate() {
                let k = scale[j];
                let text: Vec<String> = bounds[j]
                    .iter()
                    .map(|b| {
                        format!(
                            "{} {}",
                            if b.side == Side::Max { "≤" } else { "≥" },
                            num(b.value * k)
                        )
                    })
                    .collect();
                let _ = write!(h, "<th>{}</th>", text.join(", "));
                if c == metric {
                    let _ = write!(h, "<th></th>");
                }
                if c == "a8" && has_ops {
                    let _ = write!(h, "<th></th>");
                }
            }
            let _ = writeln!(h, "</tr>");
        }
        let _ = writeln!(h, "</thead>\n<tbody>");
        let row = |h: &mut String,
                   class: &str,
                   rank: String,
                   id: String,
                   axis: Vec<String>,
                   record: &Value,
                   verdict: &str| {
            let _ = write!(h, "<tr class=\"{class}\"><td>{rank}</td><td>{id}</td>");
            for a in axis {
                let _ = write!(h, "<td>{a}</td>");
            }
            for (j, c) in cols.iter().enumerate() {
                let (v, k) = (value_of(record, c), scale[j]);
                let mut cls = "";
                // A value the summary does not hold is shown as such, not judged.
                for b in bounds[j].iter().filter(|_| v.is_finite()) {
                    if !b.admits(Some(v)) {
                        cls = "violates";
                    } else if cls.is_empty() && (v - b.value).abs() <= BINDS_WITHIN * b.value.abs()
                    {
                        cls = "binds";
                    }
                }
                let _ = write!(h, "<td class=\"{cls}\" data-v=\"{v}\">{}</td>", num(v * k));
                if c == metric {
                    let base = self.base_value(metric);
                    let d = if class == "baseline" { String::new() } else { change(v, base) };
                    let _ = write!(h, "<td data-v=\"{}\">{d}</td>", (v - base) / base);
                }
                if c == "a8" && has_ops {
                    let _ = write!(
                        h,
                        "<td class=\"text verdict {}\">{}</td>",
                        esc(verdict),
                        verdict_short(verdict)
                    );
                }
            }
            let _ = writeln!(h, "</tr>");
        };
        let base = &self.s["baseline"];
        let base_axes = vec![String::new(); axes.len()];
        row(
            h,
            "baseline",
            "–".into(),
            "baseline".into(),
            base_axes,
            base,
            base["a8_verdict"].as_str().unwrap_or(""),
        );
        for b in best {
            let axis = axes
                .iter()
                .map(|a| num(b["axes"][a.as_str()].as_f64().unwrap_or(f64::NAN)))
                .collect();
            let id = b["config_id"].as_u64().map_or_else(String::new, |i| i.to_string());
            row(h, "", b["rank"].to_string(), id, axis, b, b["a8_verdict"].as_str().unwrap_or(""));
        }
        let _ = writeln!(h, "</tbody></table></div>");
        if best.is_empty() && !self.baseline_alone() {
            let _ = writeln!(h, "<p>No configuration meets every bound.</p>");
        }
    }

    fn exposure(&self, h: &mut String) {
        let st = self.study;
        if st.excitation.operations.is_empty() {
            return;
        }
        let _ = writeln!(h, "<h2 id=\"exposure\">Daily exposure</h2>");
        let _ = writeln!(
            h,
            "<p>A(8) = max(A_x(8), A_z(8)) of the day below against Directive 2002/44/EC: the action value {ACTION_VALUE} m/s² and the limit value {LIMIT_VALUE} m/s² (docs/model.md section 13).</p>"
        );
        let _ = write!(
            h,
            "<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">operation</th><th>speed<br>(km/h)</th><th>road G_d(n0)<br>(m³)</th><th class=\"text\">direction</th><th>drum<br>(Hz)</th><th>hours</th><th>baseline a_v<br>(m/s²)</th></tr></thead>\n<tbody>\n"
        );
        for op in self.s["exposure"]["operations"].as_array().into_iter().flatten() {
            let name = op["name"].as_str().unwrap_or("?");
            let av = self.base_value(&format!("op_{name}_av"));
            let _ = writeln!(
                h,
                "<tr><td class=\"text\">{}</td><td>{}</td><td>{}</td><td class=\"text\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(name),
                num(op["speed_kmh"].as_f64().unwrap_or(f64::NAN)),
                num(op["gd0_m3"].as_f64().unwrap_or(f64::NAN)),
                esc(&op["direction"].as_str().unwrap_or("?").replace('_', " ")),
                op["drum_hz"].as_f64().map_or_else(|| "off".to_owned(), num),
                num(op["hours"].as_f64().unwrap_or(f64::NAN)),
                num(av)
            );
        }
        let _ = writeln!(h, "</tbody></table></div>");
        self.figures_matching(h, &["daily-exposure", "day-spectra"]);
    }

    /// The sentences naming the parameters that explain [`EXPLAINED`] of each
    /// analysed metric's variance.
    fn sensitivity_sentences(&self) -> Vec<String> {
        let pct = EXPLAINED * 100.0;
        let mut out = Vec::new();
        for a in self.analysed() {
            let (names, first, metric) = (&a.params, &a.first, &a.metric);
            let Some(total) = &a.total else {
                // One at a time: the elasticities' linear shares.
                let shares = analysis::shares::linear_shares(first);
                let Some(set) = analysis::shares::fewest_reaching(&shares, EXPLAINED) else {
                    continue;
                };
                let named: Vec<String> =
                    set.iter().map(|&i| format!("{} ({})", names[i], num(first[i]))).collect();
                out.push(format!(
                    "At the baseline, <b>{}</b> responds most to {} (elasticities, d ln metric / d ln parameter): under equal small relative changes of every parameter, a linear estimate puts {} % of its variance on them.",
                    esc(metric),
                    esc(&list(&named)),
                    pct
                ));
                continue;
            };
            let sum: f64 = first.iter().filter(|x| x.is_finite()).map(|x| x.max(0.0)).sum();
            let sentence = match analysis::shares::fewest_reaching(first, EXPLAINED) {
                Some(set) => {
                    let named: Vec<String> =
                        set.iter().map(|&i| format!("{} ({})", names[i], num(first[i]))).collect();
                    let got: f64 = set.iter().map(|&i| first[i].max(0.0)).sum();
                    format!(
                        "Of the variance of <b>{}</b>, {} explain {} % by their first-order effects alone (their S1 indices), the fewest parameters that reach {} %.",
                        esc(metric),
                        esc(&list(&named)),
                        num(got * 100.0),
                        pct
                    )
                }
                None => {
                    // The fewest whose complement's total indices sum to at most the
                    // rest: the group explains at least 90 % with its own interactions.
                    let set = analysis::shares::fewest_leaving(total, 1.0 - EXPLAINED);
                    let left: f64 = (0..total.len())
                        .filter(|i| !set.contains(i))
                        .map(|i| total[i].max(0.0))
                        .filter(|t| t.is_finite())
                        .sum();
                    let named: Vec<String> = set
                        .iter()
                        .map(|&i| format!("{} (ST {})", names[i], num(total[i])))
                        .collect();
                    format!(
                        "First-order effects explain {} % of the variance of <b>{}</b>, short of {} %: the rest is in the parameters' interactions (and the estimates' spread). With their interactions, {} explain at least {} % (the total indices of the others sum to {}).",
                        num(sum * 100.0),
                        esc(metric),
                        pct,
                        esc(&list(&named)),
                        pct,
                        num(left)
                    )
                }
            };
            out.push(sentence);
        }
        out
    }

    fn sensitivity(&self, h: &mut String) {
        let st = self.study;
        let Some(_) = &st.sensitivity else { return };
        let sens = &self.s["sensitivity"];
        let _ = writeln!(h, "<h2 id=\"sensitivity\">Sensitivity</h2>");
        let _ =
            writeln!(h, "<p class=\"note\">{}</p>", esc(sens["definition"].as_str().unwrap_or("")));
        if sens["method"].as_str() == Some("sobol") {
            let ranges: Vec<String> = sens["ranges"]
                .as_object()
                .into_iter()
                .flatten()
                .map(|(p, r)| {
                    format!(
                        "{p} {} to {}",
                        num(r[0].as_f64().unwrap_or(f64::NAN)),
                        num(r[1].as_f64().unwrap_or(f64::NAN))
                    )
                })
                .collect();
            let _ = writeln!(
                h,
                "<p>{} base samples, {} evaluations, {} bootstrap resamples, {} % intervals; {} failed. Each parameter uniform over: {}.</p>",
                sens["samples"],
                sens["evaluations"],
                sens["bootstrap"],
                num(sens["confidence"].as_f64().unwrap_or(f64::NAN) * 100.0),
                sens["failed"],
                esc(&ranges.join(", "))
            );
        }
        let _ = writeln!(h, "<ul>");
        for sentence in self.sensitivity_sentences() {
            let _ = writeln!(h, "<li>{sentence}</li>");
        }
        let _ = writeln!(h, "</ul>");
        self.figures_matching(h, &["sensitivity"]);
    }

    fn pareto(&self, h: &mut String) {
        let fronts = self.s["pareto"].as_array().cloned().unwrap_or_default();
        if fronts.is_empty() {
            return;
        }
        let _ = writeln!(h, "<h2 id=\"pareto\">Pareto front</h2>");
        let _ = writeln!(
            h,
            "<p>The configurations that no other dominates in the objectives of <code>[rank] pareto</code> (all minimised): none is as good in every objective and better in one{}.</p>",
            if self.study.constraints.is_empty() { "" } else { ", among the feasible" }
        );
        self.figures_matching(h, &["pareto"]);
        for f in &fronts {
            let objectives: Vec<String> = f["objectives"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|o| o.as_str().map(String::from))
                .collect();
            let rows = f["front"].as_array().cloned().unwrap_or_default();
            let drum = f["drum"].as_str().map_or_else(String::new, |d| format!(", drum {d}"));
            let _ = writeln!(
                h,
                "<h3>Front of {}{drum}: {}{}</h3>",
                esc(&objectives.join(" and ")),
                plural(rows.len(), "configuration"),
                if rows.len() > FRONT_ROWS {
                    format!(" (the first {FRONT_ROWS} by {})", esc(&objectives[0]))
                } else {
                    String::new()
                }
            );
            let axes: Vec<String> = self.study.axes.iter().map(|a| a.name.clone()).collect();
            let _ = write!(
                h,
                "<div class=\"table-wrap\"><table class=\"sortable\">\n<thead><tr><th>config</th>"
            );
            for c in axes.iter().chain(&objectives) {
                let _ = write!(h, "<th>{}</th>", column_head(&self.columns, c));
            }
            let _ = writeln!(h, "</tr></thead>\n<tbody>");
            for r in rows.iter().take(FRONT_ROWS) {
                let _ = write!(h, "<tr><td>{}</td>", r["config_id"]);
                for c in axes.iter().chain(&objectives) {
                    let v = r[c.as_str()].as_f64().unwrap_or(f64::NAN);
                    let k = unit_of(&self.columns, c).1;
                    let _ = write!(h, "<td data-v=\"{v}\">{}</td>", num(v * k));
                }
                let _ = writeln!(h, "</tr>");
            }
            let _ = writeln!(h, "</tbody></table></div>");
        }
    }

    fn plots(&self, h: &mut String) {
        let _ = writeln!(h, "<h2 id=\"plots\">Responses</h2>");
        if self.figures.is_empty() {
            let _ = writeln!(
                h,
                "<p>No plots were drawn for this folder (<code>--no-plots</code>, or a shard): <code>cabsweep plot</code> draws them, then <code>cabsweep report</code> puts them here.</p>"
            );
            return;
        }
        self.figures_matching(
            h,
            &[
                "heatmap-",
                "seat-response",
                "cab-pitch-response",
                "drum-transmissibility",
                "mount-stiffness",
            ],
        );
    }

    /// Inlines the plots whose stems start with one of `prefixes`, in [`FIGURES`] order.
    fn figures_matching(&self, h: &mut String, prefixes: &[&str]) {
        for f in self.figures.iter().filter(|f| prefixes.iter().any(|p| f.stem.starts_with(p))) {
            let _ = writeln!(
                h,
                "<figure id=\"fig-{}\">\n{}\n<figcaption><b>{}</b>. {}</figcaption>\n</figure>",
                esc(&f.stem),
                f.svg,
                esc(&f.stem),
                esc(self.caption(&f.stem))
            );
        }
    }

    /// The caption of plot `stem`: as [`FIGURES`] has it (for the sensitivity chart,
    /// Sobol's), the one-at-a-time sensitivity chart's of its own.
    fn caption(&self, stem: &str) -> &'static str {
        match (stem, &self.study.sensitivity) {
            ("sensitivity", Some(study_spec::Sensitivity::Oat { .. })) => {
                "Elasticities d ln(metric) / d ln(parameter) at the baseline, largest in size first: a bar to the right, the metric grows with the parameter."
            }
            _ => caption(stem),
        }
    }

    fn study_section(&self, h: &mut String) {
        let st = self.study;
        let ex = &st.excitation;
        let _ = writeln!(h, "<h2 id=\"study\">The study</h2>\n<dl class=\"facts\">");
        let _ = writeln!(
            h,
            "<dt>road</dt><dd>harmonic, amplitude {} m, over {} to {} Hz</dd>",
            num(ex.road_amplitude),
            num(ex.band.lo_hz),
            num(ex.band.hi_hz)
        );
        for (d, tag) in ex.drums.iter().zip(&st.drum_tags) {
            let _ = writeln!(
                h,
                "<dt>drum {}</dt><dd>{} Hz at {} mm</dd>",
                esc(tag),
                num(d.freq_hz),
                num(d.amplitude * 1e3)
            );
        }
        match &st.sampling {
            Some(sd) => {
                let spec = sd.spec();
                let _ = writeln!(
                    h,
                    "<dt>sampling</dt><dd>{}, {} samples, seed {}</dd>",
                    match spec.method {
                        study_spec::SamplingMethod::Lhs => "Latin hypercube",
                        study_spec::SamplingMethod::Sobol => "Sobol sequence",
                    },
                    spec.samples,
                    spec.seed
                );
            }
            None => {
                let _ = writeln!(
                    h,
                    "<dt>grid</dt><dd>{}</dd>",
                    plural(st.len() as usize, "configuration")
                );
            }
        }
        let _ = writeln!(h, "</dl>");
        if !st.axes.is_empty() {
            let _ = writeln!(
                h,
                "<h3>Axes</h3>\n<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">axis</th><th class=\"text\">what it does at value v</th><th>values</th></tr></thead>\n<tbody>"
            );
            for a in &st.axes {
                let values = if st.sampling.is_some() {
                    let (lo, hi) = a.range();
                    let log = if a.log { ", uniform in ln v" } else { "" };
                    format!("sampled from {} to {}{log}", num(lo), num(hi))
                } else if a.values.len() <= 12 {
                    a.values.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
                } else {
                    let (lo, hi) = a.range();
                    format!(
                        "{} values, {} to {}{}",
                        a.values.len(),
                        num(lo),
                        num(hi),
                        if a.log { ", log-spaced" } else { "" }
                    )
                };
                let _ = writeln!(
                    h,
                    "<tr><td class=\"text\">{}</td><td class=\"text\">{}</td><td class=\"text\">{}</td></tr>",
                    esc(&a.name),
                    esc(&a.effect.to_string()),
                    values
                );
            }
            let _ = writeln!(h, "</tbody></table></div>");
        }
        if !st.constraints.is_empty() {
            let _ = writeln!(
                h,
                "<h3>Constraints</h3>\n<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">bound</th><th>configurations it removes</th></tr></thead>\n<tbody>"
            );
            for b in self.s["constraints"]["bounds"].as_array().into_iter().flatten() {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"text\">{}</td><td>{}</td></tr>",
                    esc(b["name"].as_str().unwrap_or("?")),
                    b["removed"]
                );
            }
            let _ = writeln!(h, "</tbody></table></div>");
        }
        let _ = writeln!(
            h,
            "<h3>The baseline roller</h3>\n<p class=\"note\">Parameters that differ from the embedded reference roller are in bold.</p>\n<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">parameter</th><th>value</th><th class=\"text\">unit</th><th class=\"text\">what it is</th></tr></thead>\n<tbody>"
        );
        let laws = Param::ALL
            .iter()
            .any(|&p| p.kind().is_law() && differs(st.base.get(p), Params::REFERENCE.get(p)));
        for p in Param::ALL {
            if p.kind().is_law() && !laws {
                continue;
            }
            let v = st.base.get(p);
            let (b0, b1) =
                if differs(v, Params::REFERENCE.get(p)) { ("<b>", "</b>") } else { ("", "") };
            let _ = writeln!(
                h,
                "<tr><td class=\"text\">{b0}{}{b1}</td><td>{b0}{}{b1}</td><td class=\"text\">{}</td><td class=\"text\">{}</td></tr>",
                p.name(),
                num(v),
                esc(&pretty(p.kind().unit())),
                esc(&pretty(p.description()))
            );
        }
        let _ = writeln!(h, "</tbody></table></div>");
        if !laws {
            let _ = writeln!(
                h,
                "<p class=\"note\">The elements are viscous (no element law of docs/model.md section 11).</p>"
            );
        }
    }

    fn run(&self, h: &mut String) {
        let s = self.s;
        let counts = &s["counts"];
        let _ = writeln!(h, "<h2 id=\"run\">The run</h2>\n<dl class=\"facts\">");
        let _ = writeln!(
            h,
            "<dt>configurations</dt><dd>{} evaluated, {} failed</dd>",
            counts["ok"], counts["failed"]
        );
        let v = &s["verification"];
        let _ = writeln!(
            h,
            "<dt>verification</dt><dd>{} re-evaluated by the reference route ({} sampled, the rest the best of each ranking and the fronts); largest relative deviation {} ({} of configuration {}), tolerance {}; {} replaced by the reference route's numbers</dd>",
            plural(v["checked"].as_u64().unwrap_or(0) as usize, "configuration"),
            v["sampled"],
            deviation(&v["worst"]),
            esc(v["worst"]["quantity"].as_str().unwrap_or("–")),
            v["worst"]["config_id"],
            num(v["tolerance"].as_f64().unwrap_or(f64::NAN)),
            v["replaced"]
        );
        let fb: Vec<String> = s["fallbacks"]["configs"]
            .as_object()
            .into_iter()
            .flatten()
            .map(|(k, n)| format!("{} {n}", k.replace('_', " ")))
            .collect();
        let _ = writeln!(h, "<dt>fallbacks</dt><dd>{}</dd>", esc(&fb.join(", ")));
        let _ = writeln!(h, "</dl>");
        let failures = s["failures"].as_array().cloned().unwrap_or_default();
        if !failures.is_empty() {
            let _ = writeln!(
                h,
                "<h3>Failed configurations (the first {} of {})</h3>\n<ul>",
                failures.len(),
                counts["failed"]
            );
            for f in &failures {
                let _ = writeln!(
                    h,
                    "<li>configuration {}: {}</li>",
                    f["config_id"],
                    esc(f["status"].as_str().unwrap_or("?"))
                );
            }
            let _ = writeln!(h, "</ul>");
        }
    }
}

/// Column `c` of a summary record (a best configuration or the baseline): among its
/// metrics, else its modes; NaN when it holds neither.
fn value_of(record: &Value, c: &str) -> f64 {
    record["metrics"][c].as_f64().or_else(|| record["modes"][c].as_f64()).unwrap_or(f64::NAN)
}

/// `1 configuration`, `3 configurations`.
fn plural(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// `a, b and c`.
fn list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// The verification's worst relative deviation: a number, `inf` (one route gave no
/// value where the other did) or none (nothing was checked).
fn deviation(worst: &Value) -> String {
    match &worst["relative_deviation"] {
        Value::Number(n) => num(n.as_f64().unwrap_or(f64::NAN)),
        Value::String(s) if s == "inf" => "infinite (one route gave no value)".to_owned(),
        _ => "none (nothing checked)".to_owned(),
    }
}

/// A summary's `a8_verdict` in words ([`Verdict::words`]).
fn verdict_words(v: &Value) -> String {
    v.as_str()
        .and_then(Verdict::from_name)
        .map_or_else(|| "not evaluated".to_owned(), Verdict::words)
}

/// A summary's `a8_verdict` in a table cell.
fn verdict_short(v: &str) -> &'static str {
    match Verdict::from_name(v) {
        Some(Verdict::BelowAction) => "passes",
        Some(Verdict::BetweenActionAndLimit) => "above action",
        Some(Verdict::AboveLimit) => "above limit",
        None => "–",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        for (v, want) in [
            (11.387434, "11.39"),
            (0.0498046, "0.0498"),
            (1.0, "1"),
            (1200.0, "1200"),
            (0.9, "0.9"),
            (-38.26, "-38.26"),
            (3.1e6, "3.1e6"),
            (2.2e-9, "2.2e-9"),
            (1e-6, "1e-6"),
            (6.268012e-11, "6.268e-11"),
        ] {
            assert_eq!(num(v), want, "{v}");
        }
    }

    #[test]
    fn changes_group_parameters_by_their_factor() {
        let base = Params::REFERENCE;
        let mut p = base;
        p.k_c1 *= 0.6;
        p.k_c2 *= 0.6;
        p.m_c *= 1.1;
        p.eta_c1 = 0.3;
        p.l1 = 0.3;
        assert_eq!(
            changes(&base, &p),
            ["m_c ×1.1", "k_c1, k_c2 ×0.6", "l1 0.25 → 0.3 m", "eta_c1 0 → 0.3"]
        );
        assert!(changes(&base, &base).is_empty());
    }

    #[test]
    fn inlined_svg_names_no_url() {
        let svg = "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"10\" viewBox=\"0 0 10 10\" xmlns=\"http://www.w3.org/2000/svg\">\n</svg>";
        let out = inline_svg(svg);
        assert!(out.starts_with("<svg role=\"img\" width=\"10\""), "{out}");
        assert!(!out.contains("http"), "{out}");
    }
}
