//! The best configurations of each ranking beside the baseline: a table of the axes,
//! the ranking metric and its change, the combined peaks, A(8) and its verdict, the
//! sags and strokes under the study's bounds, and each one's change in words.

use std::fmt::Write as _;

use results::summary::{Configuration, NearestMisses};
use solver_core::Dof;
use solver_core::travel::Isolator;
use study_spec::Metric;
use study_spec::columns::column_name;
use study_spec::{Bound, Side};

use super::format::{change, column_head, esc, head, num, pretty, unit_of};
use super::{BINDS_WITHIN, Page};

impl Page<'_> {
    /// The columns of a ranking's table beyond the axes: the ranking metric, the
    /// combined peaks (at the ranking's drum point, or at every one), A(8), the sags,
    /// the peak strokes (unless strokes are bounded) and every bounded column, each
    /// once.
    fn ranking_columns(&self, metric: &str, drum: Option<usize>) -> Vec<String> {
        let st = self.study;
        let mut cols = vec![metric.to_owned()];
        let drums: Vec<usize> = match drum {
            Some(d) => vec![d],
            None => (0..st.drum_tags.len()).collect(),
        };
        for d in drums {
            cols.push(column_name(st, Metric::CombinedPeak(Dof::Seat), d));
            if drum.is_some() {
                cols.push(column_name(st, Metric::CombinedPeak(Dof::CabPitch), d));
            }
        }
        if !st.excitation.operations.is_empty() {
            cols.push(column_name(st, Metric::A8, 0));
        }
        cols.extend(Isolator::ALL.map(|e| column_name(st, Metric::Sag(e), 0)));
        // The peak strokes, unless the study bounds strokes of its own choosing.
        if !st.constraints.iter().any(|b| b.column.contains("stroke")) {
            cols.extend(Isolator::ALL.map(|e| column_name(st, Metric::StrokePeak(e), 0)));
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

    /// The index of the drum point tagged `tag`.
    fn drum_index(&self, tag: &str) -> Option<usize> {
        self.study.drum_tags.iter().position(|t| t == tag)
    }

    pub(super) fn rankings(&self, h: &mut String) {
        let (st, s) = (self.study, self.s);
        if self.baseline_alone() {
            let _ = writeln!(h, "<h2 id=\"rankings\">The baseline</h2>");
            let _ =
                writeln!(h, "<p>The study evaluates its baseline alone: nothing is ranked.</p>");
            for r in &s.rankings {
                let drum = r.drum.as_ref().and_then(|d| self.drum_index(&d.tag));
                let cols = self.ranking_columns(&r.metric_column, drum);
                self.ranking_table(h, &[], &cols, &r.metric_column, &[]);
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
        for r in &s.rankings {
            let metric = &r.metric_column;
            let title = match &r.drum {
                Some(d) => format!("With the drum at {} Hz ({})", num(d.frequency_hz), esc(metric)),
                None => format!("By {}", esc(metric)),
            };
            let _ = writeln!(h, "<h3>{title}</h3>");
            let axes: Vec<String> = st.axes.iter().map(|a| a.name.clone()).collect();
            let drum = r.drum.as_ref().and_then(|d| self.drum_index(&d.tag));
            let cols = self.ranking_columns(metric, drum);
            self.ranking_table(h, &axes, &cols, metric, &r.best);
            if let Some(m) = &r.nearest_misses {
                self.misses(h, m, metric, &axes);
            }
            if !r.best.is_empty() {
                let _ = writeln!(h, "<ul class=\"changes\">");
                for b in &r.best {
                    let id = b.config_id.unwrap_or(0);
                    let v = b.value(metric).unwrap_or(f64::NAN);
                    let _ = writeln!(
                        h,
                        "<li><b>#{}</b> (configuration {id}): {}</li>",
                        b.rank.map_or_else(String::new, |r| r.to_string()),
                        esc(&self.change_words(id, metric, v))
                    );
                }
                let _ = writeln!(h, "</ul>");
            }
        }
    }

    /// The nearest misses of a ranking with nothing feasible, and how close each
    /// bound's column comes.
    fn misses(&self, h: &mut String, m: &NearestMisses, metric: &str, axes: &[String]) {
        let _ = writeln!(
            h,
            "<p><b>No configuration meets every bound.</b> The nearest misses: the fewest bounds broken, then the smallest total relative violation (how far past its limit each value is, over the limit, summed).</p>"
        );
        let bounded: Vec<String> =
            self.study.constraints.iter().map(|b| b.column.clone()).fold(Vec::new(), |mut v, c| {
                if !v.contains(&c) {
                    v.push(c);
                }
                v
            });
        let _ = write!(h, "<div class=\"table-wrap\"><table>\n<thead><tr><th>config</th>");
        for a in axes {
            let _ = write!(h, "<th>{}</th>", head(a));
        }
        let _ = write!(h, "<th>{}</th>", column_head(&self.columns, metric));
        for c in &bounded {
            let _ = write!(h, "<th>{}</th>", column_head(&self.columns, c));
        }
        let _ = writeln!(
            h,
            "<th class=\"text\">breaks</th><th>past its limits</th></tr></thead>\n<tbody>"
        );
        for x in &m.misses {
            let _ = write!(h, "<tr><td>{}</td>", x.config_id);
            for a in axes {
                let _ = write!(
                    h,
                    "<td>{}</td>",
                    x.axes.get(a).map_or_else(|| "–".to_owned(), |v| num(*v))
                );
            }
            let (_, k) = unit_of(&self.columns, metric);
            let _ =
                write!(h, "<td>{}</td>", x.metric.map_or_else(|| "–".to_owned(), |v| num(v * k)));
            for c in &bounded {
                let (_, k) = unit_of(&self.columns, c);
                let v = x.values.get(c).copied().flatten();
                let broken = self.study.constraints.iter().any(|b| b.column == *c && !b.admits(v));
                let class = if broken { " class=\"violates\"" } else { "" };
                let _ = write!(
                    h,
                    "<td{class}>{}</td>",
                    v.map_or_else(|| "–".to_owned(), |v| num(v * k))
                );
            }
            let _ = writeln!(
                h,
                "<td class=\"text\">{}</td><td>{}</td></tr>",
                esc(&x.violated.join(", ")),
                super::format::violation(x.violation)
            );
        }
        let _ = writeln!(h, "</tbody>\n</table></div>");
        let reach: Vec<String> = m
            .reach
            .iter()
            .map(|r| {
                let (unit, k) = unit_of(&self.columns, &r.column);
                let others: Vec<String> = r
                    .values
                    .iter()
                    .filter(|(c, _)| **c != r.column)
                    .map(|(c, v)| {
                        let (unit, k) = unit_of(&self.columns, c);
                        let v = v.map_or_else(|| "–".to_owned(), |v| num(v * k));
                        format!("{} {v} {}", esc(c), esc(&pretty(unit)))
                    })
                    .collect();
                let with = if others.is_empty() {
                    String::new()
                } else {
                    format!(", with {}", others.join(", "))
                };
                match (r.best, r.config_id) {
                    (Some(v), Some(id)) => format!(
                        "{} (limit {} {}): {} at best (configuration {id}{with})",
                        esc(&r.column),
                        num(r.limit * k),
                        esc(&pretty(unit)),
                        num(v * k)
                    ),
                    _ => format!("{}: no value", esc(&r.column)),
                }
            })
            .collect();
        let _ = writeln!(
            h,
            "<p>What each bound's column reaches at best, whatever the other bounds: {}.</p>",
            reach.join("; ")
        );
    }

    fn ranking_table(
        &self,
        h: &mut String,
        axes: &[String],
        cols: &[String],
        metric: &str,
        best: &[Configuration],
    ) {
        let st = self.study;
        let a8 = column_name(st, Metric::A8, 0);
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
            if *c == a8 && has_ops {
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
                if *c == a8 && has_ops {
                    let _ = write!(h, "<th></th>");
                }
            }
            let _ = writeln!(h, "</tr>");
        }
        let _ = writeln!(h, "</thead>\n<tbody>");
        // The baseline's place on the grid, if it has one.
        let on_grid = st.baseline_point();
        let row = |h: &mut String, class: &str, rank: String, id: String, r: &Configuration| {
            let _ = write!(h, "<tr class=\"{class}\"><td>{rank}</td><td>{id}</td>");
            for (k, a) in axes.iter().enumerate() {
                let cell = match (r.config_id, &on_grid) {
                    (Some(_), _) => num(r.axes.get(a).copied().unwrap_or(f64::NAN)),
                    // The baseline's values where it is a point of the grid.
                    (None, Some((_, values))) => num(values[k]),
                    (None, None) => String::new(),
                };
                let _ = write!(h, "<td>{cell}</td>");
            }
            for (j, c) in cols.iter().enumerate() {
                let (v, k) = (r.value(c).unwrap_or(f64::NAN), scale[j]);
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
                if *c == a8 && has_ops {
                    let _ = write!(h, "{}", super::format::verdict_cell(r));
                }
            }
            let _ = writeln!(h, "</tr>");
        };
        let id = on_grid
            .as_ref()
            .map_or_else(|| "baseline".to_owned(), |(id, _)| format!("baseline (grid point {id})"));
        row(h, "baseline", "–".into(), id, &self.s.baseline);
        for b in best {
            let rank = b.rank.map_or_else(String::new, |r| r.to_string());
            let id = b.config_id.map_or_else(String::new, |i| i.to_string());
            row(h, "", rank, id, b);
        }
        let _ = writeln!(h, "</tbody></table></div>");
        if best.is_empty() && !self.baseline_alone() {
            let _ = writeln!(h, "<p>No configuration meets every bound.</p>");
        }
    }
}
