//! The Pareto fronts of `[rank] pareto`: the figure, and each front as a table.

use std::fmt::Write as _;

use results::figures::Section;

use super::Page;
use super::format::{column_head, esc, num, plural, unit_of};

/// Rows of a Pareto front listed in its table.
const FRONT_ROWS: usize = 20;

impl Page<'_> {
    pub(super) fn pareto(&self, h: &mut String) {
        let fronts = &self.s.pareto;
        if fronts.is_empty() {
            return;
        }
        let _ = writeln!(h, "<h2 id=\"pareto\">Pareto front</h2>");
        let _ = writeln!(
            h,
            "<p>The configurations that no other dominates in the objectives of <code>[rank] pareto</code> (all minimised): none is as good in every objective and better in one{}.</p>",
            if self.study.constraints.is_empty() { "" } else { ", among the feasible" }
        );
        self.figures_of(h, Section::Pareto);
        for f in fronts {
            let objectives = &f.objectives;
            let rows = &f.front;
            let drum = f.drum.as_ref().map_or_else(String::new, |d| format!(", drum {}", d.tag));
            let _ = writeln!(
                h,
                "<h3>Front of {}{drum}: {}{}</h3>",
                esc(&objectives.join(" and ")),
                plural(rows.len() as u64, "configuration"),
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
            for c in axes.iter().chain(objectives) {
                let _ = write!(h, "<th>{}</th>", column_head(&self.columns, c));
            }
            let _ = writeln!(h, "</tr></thead>\n<tbody>");
            for r in rows.iter().take(FRONT_ROWS) {
                let _ = write!(h, "<tr><td>{}</td>", r.config_id);
                let values = axes
                    .iter()
                    .map(|a| r.axes.get(a).copied())
                    .chain(objectives.iter().map(|o| r.objectives.get(o).copied().flatten()));
                for (c, v) in axes.iter().chain(objectives).zip(values) {
                    let v = v.unwrap_or(f64::NAN);
                    let k = unit_of(&self.columns, c).1;
                    let _ = write!(h, "<td data-v=\"{v}\">{}</td>", num(v * k));
                }
                let _ = writeln!(h, "</tr>");
            }
            let _ = writeln!(h, "</tbody></table></div>");
        }
    }
}
