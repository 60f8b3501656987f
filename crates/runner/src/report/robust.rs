//! "Robustness": what `[robust]` evaluated each configuration in, and for the
//! baseline and the best of the first ranking each summarised metric nominally, in
//! each scenario, at its worst, mean and quantiles and its exceedance share, with
//! the sentences a review reads (how many of the best still pass at the highest
//! quantile, what each scenario does to the best).

use std::fmt::Write as _;

use results::figures::Section;
use results::summary::{Configuration, RobustSummary};
use solver_core::exposure::ACTION_VALUE;
use study_spec::robust::{Distribution, quantile_name};

use super::Page;
use super::format::{change, column_head, esc, head, num, ordinal, plural, pretty, unit_of};

impl Page<'_> {
    /// The configurations the robustness table lists: the baseline, then the best of
    /// the first ranking.
    fn robust_rows(&self) -> Vec<(String, &Configuration)> {
        let mut rows = vec![("baseline".to_owned(), &self.s.baseline)];
        if let Some(r) = self.s.rankings.first() {
            for c in &r.best {
                let label = format!("#{} (rank {})", c.config_id.unwrap_or(0), c.rank.unwrap_or(0));
                rows.push((label, c));
            }
        }
        rows
    }

    /// The finding of `[robust]` for the top of the page: for an exposure summarised
    /// with quantiles, how many of the best pass the action value at the highest.
    pub(super) fn robust_finding(&self) -> Option<String> {
        let r = self.s.robust.as_ref()?;
        let q = *r.quantiles.last()?;
        let m = r.metrics.iter().find(|m| self.study.is_exposure_column(m))?;
        let best = &self.s.rankings.first()?.best;
        if best.is_empty() {
            return None;
        }
        let column = format!("{m}_{}", quantile_name(q));
        let passing: Vec<String> = best
            .iter()
            .filter(|c| c.value(&column).is_some_and(|v| v <= ACTION_VALUE))
            .map(|c| format!("#{}", c.config_id.unwrap_or(0)))
            .collect();
        Some(format!(
            "Over {} cases per configuration ({}), {} of the {} best configurations keep {} at or below the action value {} m/s² at their {} percentile{}.",
            r.statistics_over,
            esc(&self.cases_words(r)),
            passing.len(),
            best.len(),
            esc(m),
            num(ACTION_VALUE),
            ordinal(q),
            if passing.is_empty() { String::new() } else { format!(" ({})", passing.join(", ")) }
        ))
    }

    /// The cases in words: the scenarios and the tolerances.
    fn cases_words(&self, r: &RobustSummary) -> String {
        let mut parts = Vec::new();
        if !r.scenarios.is_empty() {
            let names: Vec<&str> = r.scenarios.iter().map(|s| s.name.as_str()).collect();
            parts.push(format!("scenarios {}", names.join(", ")));
        }
        if r.samples > 0 {
            let tolerances: Vec<String> = r
                .tolerances
                .iter()
                .map(|t| {
                    let how = if t.distribution == Distribution::Normal { "sd" } else { "±" };
                    format!("{} {how} {} %", t.params.join(" and "), num(t.relative * 100.0))
                })
                .collect();
            let mut drawn = tolerances;
            if !r.from_calibration.is_empty() {
                drawn.push(format!(
                    "{} from the calibration's distribution",
                    r.from_calibration.join(", ")
                ));
            }
            parts.push(format!("{} draws of {}", r.samples, drawn.join(", ")));
        }
        parts.join("; ")
    }

    pub(super) fn robust(&self, h: &mut String) {
        let Some(r) = &self.s.robust else { return };
        let _ = writeln!(h, "<h2 id=\"robust\">Robustness</h2>");
        let over = if r.samples > 0 {
            if r.scenarios.is_empty() {
                format!("{} draws of the production tolerances", r.samples)
            } else {
                format!("{} draws of the tolerances in each scenario", r.samples)
            }
        } else {
            "the scenarios".to_owned()
        };
        let _ = writeln!(
            h,
            "<p>Every configuration was evaluated in {} besides itself ({}): {} in all{}. The statistics are over {}, {} per configuration; a scenario's own column (<code>sc_…</code>) is the scenario without tolerances. The draws: {}.</p>",
            plural(r.cases_per_configuration, "case"),
            esc(&self.cases_words(r)),
            plural(r.cases, "case"),
            if r.failed_cases > 0 {
                format!(
                    ", {} of them could not be evaluated (each configuration's statistics are over its <code>robust_cases</code>)",
                    r.failed_cases
                )
            } else {
                String::new()
            },
            over,
            r.statistics_over,
            esc(&r.sampler),
        );
        let rows = self.robust_rows();
        for m in &r.metrics {
            self.robust_table(h, r, m, &rows);
        }
        self.robust_bounds(h, &rows);
        self.figures_of(h, Section::Robust);
    }

    /// The study's bounds over the cases: for each row, the share of its cases that
    /// meet every bound on a metric column, and the share that break each column's.
    fn robust_bounds(&self, h: &mut String, rows: &[(String, &Configuration)]) {
        use study_spec::robust::Stat;
        let Some(robust) = &self.study.robust else { return };
        let columns: Vec<(&str, String)> = robust
            .bound_columns()
            .map(|c| match &c.stat {
                Stat::Breaks(column) => {
                    let names: Vec<String> = robust
                        .bounds
                        .iter()
                        .filter(|b| b.bound.column == *column)
                        .map(|b| b.bound.name())
                        .collect();
                    (c.name.as_str(), format!("break {}", names.join(", ")))
                }
                _ => (c.name.as_str(), "meet every bound".to_owned()),
            })
            .collect();
        if columns.is_empty() {
            return;
        }
        let _ = writeln!(
            h,
            "<h3>The bounds over the cases</h3>
<p>The share of each configuration's cases that meet every bound of the study on a metric column (<code>p_feasible</code>), and that break the bounds on each column (<code>…_p_break</code>): a design on its bound nominally may break it in many cases.</p>
<div class=\"table-wrap\"><table class=\"sortable\">
<thead><tr><th class=\"text\">configuration</th>"
        );
        for (name, what) in &columns {
            let _ = write!(h, "<th>{}<br>({})</th>", head(name), esc(what));
        }
        let _ = writeln!(
            h,
            "</tr></thead>
<tbody>"
        );
        for (label, c) in rows {
            let _ = write!(h, "<tr><td class=\"text\">{}</td>", esc(label));
            for (name, _) in &columns {
                let v = c.value(name);
                let _ = write!(
                    h,
                    "<td>{}</td>",
                    v.map_or_else(|| "–".to_owned(), |v| format!("{} %", num(v * 100.0)))
                );
            }
            let _ = writeln!(h, "</tr>");
        }
        let _ = writeln!(
            h,
            "</tbody>
</table></div>"
        );
    }

    /// The table of metric `m` for `rows`, and what the scenarios do to the best.
    fn robust_table(
        &self,
        h: &mut String,
        r: &RobustSummary,
        m: &str,
        rows: &[(String, &Configuration)],
    ) {
        let (unit, k) = unit_of(&self.columns, m);
        let mut columns: Vec<(String, String)> = vec![(m.to_owned(), "nominal".to_owned())];
        for s in r.scenarios.iter().filter(|s| s.name != study_spec::robust::NOMINAL) {
            columns.push((format!("sc_{}_{m}", s.name), s.name.clone()));
        }
        columns.push((format!("{m}_best"), "best".to_owned()));
        columns.push((format!("{m}_worst"), "worst".to_owned()));
        columns.push((format!("{m}_mean"), "mean".to_owned()));
        for &q in &r.quantiles {
            columns.push((format!("{m}_{}", quantile_name(q)), quantile_name(q)));
        }
        let exceed = r.exceed.get(m);
        let _ = writeln!(
            h,
            "<h3>{}{}</h3>\n<div class=\"table-wrap\"><table class=\"sortable\">\n<thead><tr><th class=\"text\">configuration</th>",
            esc(m),
            if unit.is_empty() { String::new() } else { format!(" ({})", esc(&pretty(unit))) }
        );
        for (_, label) in &columns {
            let _ = write!(h, "<th>{}</th>", head(label));
        }
        if let Some(v) = exceed {
            let _ = write!(h, "<th>share above {}</th>", num(v * k));
        }
        let _ = writeln!(
            h,
            "<th>{}</th></tr></thead>\n<tbody>",
            column_head(&self.columns, "robust_cases")
        );
        let action = self.study.is_exposure_column(m);
        for (label, c) in rows {
            let _ = write!(h, "<tr><td class=\"text\">{}</td>", esc(label));
            for (column, _) in &columns {
                let v = c.value(column);
                let class = if action && v.is_some_and(|v| v > ACTION_VALUE) {
                    " class=\"violates\""
                } else {
                    ""
                };
                let _ = write!(
                    h,
                    "<td{class}>{}</td>",
                    v.map_or_else(|| "–".to_owned(), |v| num(v * k))
                );
            }
            if exceed.is_some() {
                let share = c.value(&format!("{m}_p_exceed"));
                let _ = write!(
                    h,
                    "<td>{}</td>",
                    share.map_or_else(|| "–".to_owned(), |v| format!("{} %", num(v * 100.0)))
                );
            }
            let cases = c.value("robust_cases").map_or_else(|| "–".to_owned(), num);
            let _ = writeln!(h, "<td>{cases}</td></tr>");
        }
        let _ = writeln!(h, "</tbody>\n</table></div>");
        // What each scenario does to the best configuration.
        let Some((_, best)) = rows.get(1) else { return };
        let Some(nominal) = best.value(m) else { return };
        let effects: Vec<String> = r
            .scenarios
            .iter()
            .filter_map(|s| {
                let v = best.value(&format!("sc_{}_{m}", s.name))?;
                Some(format!(
                    "{} {} ({} {})",
                    esc(&s.name),
                    change(v, nominal),
                    num(v * k),
                    esc(&pretty(unit))
                ))
            })
            .collect();
        if !effects.is_empty() {
            let _ = writeln!(
                h,
                "<p>On the best configuration (#{}, {} {} {}): {}.</p>",
                best.config_id.unwrap_or(0),
                esc(m),
                num(nominal * k),
                esc(&pretty(unit)),
                effects.join("; ")
            );
        }
    }
}
