//! `report.html`: one self-contained page per results folder for a design review.
//!
//! It is rendered from what the folder already holds: the [`Summary`] (counts,
//! verification, rankings, exposure, constraints, Pareto fronts, sensitivity), the
//! study stored in the manifest, and the figures' SVG files ([`Figure`]), inlined.
//! The page makes no request of its own: no external script, style sheet, font or
//! image, and no URL anywhere in it (the SVGs' namespace attribute is dropped,
//! which HTML does not need). A few lines of inline script sort a table by a click
//! on its header; the page reads the same without them and prints on A4.
//!
//! Every number on the page is one of the summary's, a ratio of two of them (the
//! change against the baseline, a parameter's factor from the study's baseline), or
//! a sum of the summary's indices (the sensitivity sentence, `analysis::shares`).
//!
//! [`format`] writes numbers and words, [`assets`] holds the style sheet and the
//! script; each section of the page is a module of its own.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, Result};
use results::figures::{Figure, Section};
use results::layout::PLOTS;
use results::summary::Summary;
use study_spec::Study;
use study_spec::columns::{MetricColumn, metric_columns};

pub mod assets;
mod exposure;
mod findings;
pub mod format;
mod measured;
mod optimize;
mod pareto;
mod rankings;
mod robust;
mod run;
mod sensitivity;
mod study;

use format::{esc, num, plural};

/// A value within this fraction of its bound "binds" (on a grid the optimum sits
/// near, not on, the bound that stops it).
pub const BINDS_WITHIN: f64 = 0.05;

/// Renders the report of the complete results folder `dir` of `study`.
pub fn render(dir: &Path, study: &Study) -> Result<String> {
    let summary = Summary::read(dir)?;
    let figures = figures(dir)?;
    Ok(page(study, &summary, figures))
}

/// The report of `study` from its `summary` and its `figures`.
pub fn page(study: &Study, summary: &Summary, figures: Vec<Inlined>) -> String {
    Page { study, columns: metric_columns(study), s: summary, figures }.html()
}

/// An inlined drawing of a figure: the figure, its file stem and its SVG markup.
pub struct Inlined {
    /// The figure.
    pub figure: Figure,
    /// Its file stem (`heatmap-a8`).
    pub stem: String,
    /// Its SVG, ready to sit in the page.
    pub svg: String,
}

/// The figures' SVGs in the `plots/` of results folder `dir`, in [`Figure::ALL`]
/// order: those its manifest lists ([`results::manifest::Manifest::plots`]), each
/// read through its digest (none when no plots were drawn); a file the manifest
/// does not list is left out.
fn figures(dir: &Path) -> Result<Vec<Inlined>> {
    let m = results::manifest::Manifest::read(dir)?;
    let mut found: Vec<Inlined> = Vec::new();
    for name in m.plots.keys() {
        let Some(stem) = name.strip_suffix(".svg") else { continue };
        let Some((figure, _)) = Figure::of_stem(stem) else { continue };
        let bytes = results::store::read_plot(dir, &m, name)?;
        let path = dir.join(PLOTS).join(name);
        let svg = String::from_utf8(bytes).map_err(|e| {
            Error::Inconsistent(format!("reading {}: not UTF-8 text ({e})", path.display()))
        })?;
        found.push(Inlined { figure, stem: stem.to_owned(), svg: inline_svg(&svg) });
    }
    let order = |f: &Inlined| Figure::ALL.iter().position(|x| *x == f.figure);
    found.sort_by(|a, b| order(a).cmp(&order(b)).then(a.stem.cmp(&b.stem)));
    Ok(found)
}

/// `svg` ready to sit in HTML: no XML declaration, no namespace URL, and scaling with
/// the page (its viewBox kept, its width and height left to the style sheet).
pub fn inline_svg(svg: &str) -> String {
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

/// The page being written.
struct Page<'a> {
    study: &'a Study,
    /// The study's metric columns (their units).
    columns: Vec<MetricColumn>,
    s: &'a Summary,
    figures: Vec<Inlined>,
}

impl Page<'_> {
    fn html(&self) -> String {
        let st = self.study;
        let mut h = String::with_capacity(1 << 20);
        let title = format!("{}: cabsweep report", st.name);
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>{}</style>\n</head>\n<body>\n<main>\n",
            esc(&title),
            assets::STYLE
        );
        self.header(&mut h);
        self.findings(&mut h);
        self.measured(&mut h);
        self.rankings(&mut h);
        self.optimize(&mut h);
        self.robust(&mut h);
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
            esc(&self.s.cabsweep_version)
        );
        let _ = write!(h, "</main>\n<script>{}</script>\n</body>\n</html>\n", assets::SCRIPT);
        h
    }

    fn header(&self, h: &mut String) {
        let (st, s) = (self.study, self.s);
        let _ = writeln!(h, "<header>\n<h1>{}</h1>", esc(&st.name));
        if let Some(d) = &st.description {
            let _ = writeln!(h, "<p>{}</p>", esc(d));
        }
        let c = &s.compute;
        let _ = writeln!(
            h,
            "<p class=\"meta\">cabsweep {} · {} · computed on {} with {} threads in {} s · study hash {}</p>",
            esc(&s.cabsweep_version),
            plural(s.counts.configurations, "configuration"),
            esc(&c.host),
            c.threads,
            num(c.wall_time_s),
            esc(&s.study_hash),
        );
        let ranked = if self.baseline_alone() { "The baseline" } else { "Best configurations" };
        let mut nav = vec![("findings", "Findings")];
        if s.measurements.is_some() {
            nav.push(("measured", "Model against measurement"));
        }
        nav.push(("rankings", ranked));
        if s.optimize.is_some() {
            nav.push(("optimize", "What it takes"));
        }
        if s.robust.is_some() {
            nav.push(("robust", "Robustness"));
        }
        if !st.excitation.operations.is_empty() {
            nav.push(("exposure", "Daily exposure"));
        }
        if st.sensitivity.is_some() {
            nav.push(("sensitivity", "Sensitivity"));
        }
        if !s.pareto.is_empty() {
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

    /// Whether the study is its baseline alone (no grid, no samples): nothing to rank.
    fn baseline_alone(&self) -> bool {
        self.study.len() == 1 && self.study.axes.is_empty()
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
        self.figures_of(h, Section::Responses);
    }

    /// Inlines the figures the report shows in `section`, in [`Figure::ALL`] order.
    fn figures_of(&self, h: &mut String, section: Section) {
        let oat = matches!(self.study.sensitivity, Some(study_spec::Sensitivity::Oat { .. }));
        for f in self.figures.iter().filter(|f| f.figure.section() == section) {
            let _ = writeln!(
                h,
                "<figure id=\"fig-{}\">\n{}\n<figcaption><b>{}</b>. {}</figcaption>\n</figure>",
                esc(&f.stem),
                f.svg,
                esc(&f.stem),
                esc(f.figure.caption(oat))
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use results::summary::*;
    use solver_core::exposure::Verdict;
    use std::collections::BTreeMap;

    /// A study of one axis, one bound and one operation, ranked by A(8).
    fn study() -> Study {
        Study::from_toml(
            r#"
            name = "by-hand"
            [model]
            preset = "reference"
            [[drum]]
            frequency = 28.0
            amplitude = 1.9e-3
            [[operation]]
            name = "compaction"
            speed_kmh = 4.0
            road = "D"
            drum = "28hz"
            hours = 5.0
            [[axis]]
            name = "mount_scale"
            values = [0.5, 1.0]
            scale = { k_c1 = 1, k_c2 = 1 }
            [rank]
            by = "a8"
            [constraints]
            sag_c1 = { max = 0.06 }
            "#,
            "by-hand.toml",
        )
        .unwrap()
    }

    fn configuration(id: Option<u64>, rank: Option<u64>, a8: f64, sag: f64) -> Configuration {
        // The day set by the vertical axis, A_x(8) at 0.7 of it; VDV 20 times A(8).
        let metrics: BTreeMap<String, Option<f64>> = [
            ("a8", a8),
            ("a8_z", a8),
            ("a8_x", 0.7 * a8),
            ("vdv_z", 20.0 * a8),
            ("vdv_x", 14.0 * a8),
            ("op_compaction_seat_z_aw", a8),
            ("op_compaction_seat_x_aw", 0.5 * a8),
            ("sag_c1", sag),
        ]
        .map(|(k, v)| (k.to_owned(), Some(v)))
        .into();
        let c = Configuration {
            config_id: id,
            rank,
            status: "ok".to_owned(),
            axes: id.map(|_| ("mount_scale".to_owned(), 0.5)).into_iter().collect(),
            metrics,
            modes: vec![ModeSummary { natural_hz: 1.8, zeta: 0.27, dominant: "cab".to_owned() }],
            a8: Some(a8),
            a8_verdict: Some(Verdict::of(a8)),
            verdict: None,
        };
        let verdict =
            id.and_then(|_| crate::verdict::judge(&study(), study_spec::Metric::A8, 0, &c));
        Configuration { verdict, ..c }
    }

    /// A summary written by hand: the baseline at A(8) 0.9, its sag 5 cm; one best,
    /// configuration 0 (the mounts at 0.5), A(8) 0.45 and a sag of 5.9 cm.
    fn summary() -> Summary {
        let baseline = configuration(None, None, 0.9, 0.05);
        let best = configuration(Some(0), Some(1), 0.45, 0.059);
        Summary {
            format: FORMAT,
            study: "by-hand".to_owned(),
            description: None,
            study_hash: "0123456789abcdef".to_owned(),
            cabsweep_version: "9.9.9".to_owned(),
            counts: Counts { configurations: 2, ok: 2, failed: 0 },
            failures: Vec::new(),
            compute: Compute {
                wall_time_s: 1.5,
                threads: 2,
                host: "bench-host".to_owned(),
                shards: Vec::new(),
                merge_wall_time_s: None,
            },
            axes: Vec::new(),
            sampling: None,
            excitation: Excitation { road_amplitude_m: 0.01, road_band_hz: [0.1, 10.0] },
            exposure: Some(Exposure {
                operations: vec![Operation {
                    name: "compaction".to_owned(),
                    speed_kmh: 4.0,
                    gd0_m3: 1.024e-3,
                    waviness: 2.0,
                    direction: "drum_first".to_owned(),
                    drum_hz: Some(28.0),
                    hours: 5.0,
                }],
                action_value_m_s2: 0.5,
                limit_value_m_s2: 1.15,
                vdv_action_value_m_s1_75: 9.1,
                vdv_limit_value_m_s1_75: 21.0,
                verdicts: String::new(),
            }),
            constraints: Constraints {
                rule: String::new(),
                bounds: vec![BoundSummary {
                    name: "sag_c1<=0.06".to_owned(),
                    column: "sag_c1".to_owned(),
                    min: None,
                    max: Some(0.06),
                    removed: 1,
                }],
                feasible: 1,
                infeasible: 1,
            },
            rank: Rank {
                by: "a8".to_owned(),
                order: study_spec::Order::Asc,
                top: 10,
                unit: "m/s^2".to_owned(),
            },
            rankings: vec![Ranking {
                rank_column: "rank_a8".to_owned(),
                metric_column: "a8".to_owned(),
                drum: None,
                best: vec![best.clone()],
                nearest_misses: None,
            }],
            baseline: baseline.clone(),
            curves: vec![baseline, best],
            verification: Verification {
                tolerance: 1e-6,
                rule: String::new(),
                fraction: 0.0,
                checked: 3,
                sampled: 1,
                robust_cases: 0,
                max_relative_deviation: BTreeMap::new(),
                worst: Some(Worst {
                    config_id: 1,
                    quantity: "a8".to_owned(),
                    relative_deviation: Deviation(2.5e-10),
                    resolution: 1e-12,
                    replaced: false,
                }),
                replaced: 0,
                replaced_ids: Vec::new(),
            },
            fallbacks: Fallbacks {
                definition: String::new(),
                configs: FallbackCounts { qr_spectra: 7, ..FallbackCounts::default() },
                sensitivity: None,
            },
            pareto: Vec::new(),
            sensitivity: None,
            optimize: None,
            robust: None,
            measurements: None,
            calibration: None,
        }
    }

    #[test]
    fn the_page_shows_the_values_of_the_summary_it_is_given() {
        let html = page(&study(), &summary(), Vec::new());
        // The finding: the best, its change from the baseline in words and numbers, its
        // verdict; the baseline's; the bounds; the verification.
        assert!(
            html.contains("Best feasible by <b>a8</b>: configuration 0, k_c1, k_c2 ×0.5: a8 −50 % (0.9 → 0.45 m/s²); A(8) 0.45 m/s², below the action value 0.5"),
            "{html}"
        );
        // The answer first: the baseline's day, its axis, its VDV against 9.1 and 21,
        // then the best's.
        let answer = "<li><b>The baseline: A(8) 0.9 m/s², set by the vertical axis, A_z(8) (A_x(8) = 1.4 a_w,x over the day is 0.63), above the action value 0.5, below the limit value 1.15; VDV 18 m/s^1.75 (VDV_z), above the VDV action value 9.1, below its limit value 21</b>.</li>\n<li><b>The best feasible configuration by a8, config 0: A(8) 0.45 m/s², set by the vertical axis, A_z(8) (A_x(8) = 1.4 a_w,x over the day is 0.315), below the action value 0.5; VDV 9 m/s^1.75 (VDV_z), below the VDV action value 9.1</b>.</li>";
        assert!(html.contains(answer), "{html}");
        assert!(html.contains("1 of 2 configurations meet every bound; the bounds that remove configurations: sag_c1&lt;=0.06 (1)."));
        assert!(html.contains("The reference route re-evaluated 3 configurations; the largest relative deviation was 2.5e-10 (tolerance 1e-6), 0 replaced."));
        // The ranking's table: the baseline's row, then the best's, the sag in mm, the
        // best's binding (within 5 % of 60 mm), the verdicts.
        assert!(html.contains("<td class=\"\" data-v=\"0.05\">50</td>"), "the baseline's sag");
        assert!(html.contains("<td class=\"binds\" data-v=\"0.059\">59</td>"), "the best's sag");
        assert!(
            html.contains("<td class=\"text verdict between_action_and_limit\">above action</td>")
        );
        assert!(html.contains("<td class=\"text verdict below_action\">passes</td>"));
        assert!(html.contains("<th>≤ 60</th>"));
        // The run: its host, threads and time; the fallbacks by name.
        assert!(html.contains("computed on bench-host with 2 threads in 1.5 s"));
        assert!(html.contains("qr spectra 7"));
        // The day: the operation's row.
        // What enters A(8): a_w,z and 1.4 a_w,x of the baseline and the best, and the
        // one operation's share, all of it.
        assert!(html.contains("<td class=\"text\">compaction</td><td>4</td><td>0.001024</td><td class=\"text\">drum first</td><td>28</td><td>5</td><td>0.9</td><td>0.63</td><td>100 %</td><td>0.45</td><td>0.315</td><td>100 %</td></tr>"), "{html}");
    }

    #[test]
    fn inlined_svg_names_no_url() {
        let svg = "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"10\" viewBox=\"0 0 10 10\" xmlns=\"http://www.w3.org/2000/svg\">\n</svg>";
        let out = inline_svg(svg);
        assert!(out.starts_with("<svg role=\"img\" width=\"10\""), "{out}");
        assert!(!out.contains("http"), "{out}");
    }
}
