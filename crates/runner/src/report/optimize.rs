//! "What it takes": the optimum of `[optimize]` beside the grid's best and the
//! baseline, the bounds it binds and what relaxing each buys, and the trade-off along
//! the front's bound with the sentence a reviewer reads.

use std::fmt::Write as _;

use results::figures::Section;
use results::summary::{Configuration, OptimizeSummary, Optimum};

use super::Page;
use super::format::{change, changes, column_head, esc, num, plural, pretty, unit_of};

impl Page<'_> {
    /// The finding of the optimisation, for the top of the page.
    pub(super) fn optimize_finding(&self) -> Option<String> {
        let o = self.s.optimize.as_ref()?;
        let metric = &o.objective;
        Some(match &o.best {
            Some(b) if b.feasible => {
                let v = b.configuration.value(metric).unwrap_or(f64::NAN);
                let grid = o.grid_best.as_ref().and_then(|g| g.value(metric));
                let against = grid.map_or_else(String::new, |g| {
                    format!(" against the grid's best {} ({})", num(g), change(v, g))
                });
                format!(
                    "The best design between the grid points, within every bound, gives <b>{}</b> {}{against}{}.",
                    esc(metric),
                    num(v),
                    self.verdict_clause(&b.configuration)
                )
            }
            _ => "No design within the variables' ranges meets every bound (see What it takes): the searches' best is infeasible.".to_owned(),
        })
    }

    /// `; its A(8) ... passes` where the study has operations.
    fn verdict_clause(&self, c: &Configuration) -> String {
        c.verdict.as_ref().map_or_else(String::new, |v| format!("; {}", esc(&v.words)))
    }

    pub(super) fn optimize(&self, h: &mut String) {
        let Some(o) = &self.s.optimize else { return };
        let _ = writeln!(h, "<h2 id=\"optimize\">What it takes</h2>");
        let _ = writeln!(
            h,
            "<p>The best design between the grid points: {} {} over {}, each continuous within its range, under every bound of the study. {} searches, {} evaluations in {} s{}.</p>",
            esc(&o.objective),
            if o.order == study_spec::Order::Asc { "minimised" } else { "maximised" },
            esc(&o
                .variables
                .iter()
                .map(|v| format!("{} ({} to {})", v.name, num(v.values[0]), num(v.values[1])))
                .collect::<Vec<_>>()
                .join(", ")),
            o.searches,
            o.evaluations,
            num(o.wall_time_s),
            if o.unconverged > 0 {
                format!(
                    "; {} stopped at their evaluation limit before the tolerance",
                    plural(o.unconverged, "search")
                )
            } else {
                String::new()
            }
        );
        let Some(best) = &o.best else {
            let _ = writeln!(h, "<p>Nothing was evaluated.</p>");
            return;
        };
        self.optimum_table(h, o, best);
        self.optimum_words(h, o, best);
        self.front(h, o);
        self.figures_of(h, Section::Optimize);
    }

    /// The baseline, the grid's best and the optimum side by side.
    fn optimum_table(&self, h: &mut String, o: &OptimizeSummary, best: &Optimum) {
        let names: Vec<String> = o.variables.iter().map(|v| v.name.clone()).collect();
        let mut cols = vec![o.objective.clone()];
        if o.objective != "a8" && best.configuration.a8.is_some() {
            cols.push("a8".to_owned());
        }
        for b in &self.study.constraints {
            if !cols.contains(&b.column) {
                cols.push(b.column.clone());
            }
        }
        let _ = write!(
            h,
            "<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">design</th>"
        );
        for n in &names {
            let _ = write!(h, "<th>{}</th>", esc(n));
        }
        for c in &cols {
            let _ = write!(h, "<th>{}</th>", column_head(&self.columns, c));
        }
        let _ = writeln!(h, "<th class=\"text\">verdict</th></tr></thead>\n<tbody>");
        let row = |h: &mut String,
                   what: &str,
                   vars: Vec<Option<f64>>,
                   c: &Configuration,
                   binding: &[String]| {
            let _ = write!(h, "<tr><td class=\"text\">{what}</td>");
            for v in vars {
                let _ = write!(h, "<td>{}</td>", v.map_or_else(|| "–".to_owned(), num));
            }
            for col in &cols {
                let v = c.value(col).unwrap_or(f64::NAN);
                let k = unit_of(&self.columns, col).1;
                let binds = self
                    .study
                    .constraints
                    .iter()
                    .any(|b| b.column == *col && binding.contains(&b.name()));
                let cls = if binds { "binds" } else { "" };
                let _ = write!(h, "<td class=\"{cls}\" data-v=\"{v}\">{}</td>", num(v * k));
            }
            let _ = writeln!(h, "{}</tr>", super::format::verdict_cell(c));
        };
        // A variable's value at a design that is no search's point: its axis's value,
        // else the parameter it sets (a scale's 1: the baseline's).
        let value_at = |c: &Configuration, params: &solver_core::Params| -> Vec<Option<f64>> {
            let Some(opt) = &self.study.optimize else { return vec![None; names.len()] };
            opt.variables
                .iter()
                .map(|v| match (c.axes.get(&v.name), &v.effect) {
                    (Some(&x), _) => Some(x),
                    (None, study_spec::Effect::Set(ps)) => Some(params.get(ps[0])),
                    (None, study_spec::Effect::Scale(_)) => Some(1.0),
                })
                .collect()
        };
        row(h, "baseline", value_at(&self.s.baseline, &self.study.base), &self.s.baseline, &[]);
        if let Some(g) = &o.grid_best {
            let params = self.study.config(g.config_id.unwrap_or(0)).params;
            let vars = value_at(g, &params);
            let what = format!("grid's best (configuration {})", g.config_id.unwrap_or(0));
            row(h, &what, vars, g, &[]);
        }
        let vars = names.iter().map(|n| best.variables.get(n).copied()).collect();
        let what = if best.feasible { "optimum" } else { "optimum (infeasible)" };
        row(h, what, vars, &best.configuration, &best.binding);
        let _ = writeln!(h, "</tbody></table></div>");
    }

    /// The optimum in words: what changed, what binds, what relaxing buys.
    fn optimum_words(&self, h: &mut String, o: &OptimizeSummary, best: &Optimum) {
        let Some(opt) = &self.study.optimize else { return };
        let x: Vec<f64> = opt
            .variables
            .iter()
            .map(|v| best.variables.get(&v.name).copied().unwrap_or(f64::NAN))
            .collect();
        let params = opt.params(self.study, &x);
        let what = changes(&self.study.base, &params, &self.set_params());
        let v = best.configuration.value(&o.objective).unwrap_or(f64::NAN);
        let base = self.base_value(&o.objective);
        let (unit, k) = unit_of(&self.columns, &o.objective);
        let _ = writeln!(h, "<ul>");
        let _ = writeln!(
            h,
            "<li>From the baseline: {}: {} {} ({} → {} {}){}.</li>",
            esc(&if what.is_empty() {
                "the baseline's parameters".to_owned()
            } else {
                what.join("; ")
            }),
            esc(&o.objective),
            change(v, base),
            num(base * k),
            num(v * k),
            esc(&pretty(unit)),
            if best.feasible {
                String::new()
            } else {
                " — it does not meet every bound by the reference route, and is not feasible"
                    .to_owned()
            }
        );
        let at_ends: Vec<String> = o
            .variables
            .iter()
            .filter_map(|v| {
                let x = *best.variables.get(&v.name)?;
                let (lo, hi) = (v.values[0], v.values[1]);
                let near = |e: f64| (x - e).abs() <= 1e-6 * (hi - lo);
                let end = if near(lo) {
                    "bottom"
                } else if near(hi) {
                    "top"
                } else {
                    return None;
                };
                Some(format!("{} at the {end} of its range ({})", v.name, num(x)))
            })
            .collect();
        if !at_ends.is_empty() {
            let _ = writeln!(
                h,
                "<li>{}: the objective falls towards it, so a wider range there may do better still.</li>",
                esc(&super::format::list(&at_ends))
            );
        }
        if best.binding.is_empty() {
            let _ = writeln!(h, "<li>It binds no bound: the optimum lies inside the bounds.</li>");
        } else {
            let _ = writeln!(h, "<li>It binds {}.</li>", esc(&super::format::list(&best.binding)));
        }
        for r in &o.relaxations {
            let (unit, k) = unit_of(&self.columns, &r.column);
            let gain = match (r.objective, r.change) {
                (Some(obj), Some(d)) => format!(
                    "gives {} {} ({}{})",
                    esc(&o.objective),
                    num(obj),
                    if d <= 0.0 { "−" } else { "+" },
                    num(d.abs())
                ),
                _ => "finds nothing feasible".to_owned(),
            };
            let _ = writeln!(
                h,
                "<li>Relaxing {} by 10 % (to {} {}) {gain}.</li>",
                esc(&r.bound),
                num(r.relaxed * k),
                esc(&pretty(unit))
            );
        }
        let _ = writeln!(h, "</ul>");
    }

    /// The trade-off along the front's bound: the sentence and the table.
    fn front(&self, h: &mut String, o: &OptimizeSummary) {
        let Some(f) = &o.front else { return };
        let columns = f.columns.join(", ");
        let (unit, k) = unit_of(&self.columns, &f.columns[0]);
        let _ = writeln!(
            h,
            "<h3>The trade-off: {} against the bound on {}</h3>",
            esc(&o.objective),
            esc(&columns)
        );
        if let Some(t) = &f.target {
            let sentence = match (t.reached_at, t.reached_by) {
                (Some(at), _) => format!(
                    "To reach {} {} ({}), {} must be allowed {} {} {}.",
                    esc(&o.objective),
                    num(t.objective),
                    esc(&t.what),
                    esc(&columns),
                    if f.side == study_spec::Side::Min { "down to" } else { "up to" },
                    num(at * k),
                    esc(unit)
                ),
                (None, Some(by)) => format!(
                    "{} is at most {} ({}) once {} is allowed {} {} {}; at the front's value before, no design meets the study's other bounds, so the crossing lies between the two.",
                    esc(&o.objective),
                    num(t.objective),
                    esc(&t.what),
                    esc(&columns),
                    if f.side == study_spec::Side::Min { "down to" } else { "up to" },
                    num(by * k),
                    esc(unit)
                ),
                (None, None) => format!(
                    "No value of the bound on {} from {} to {} {} reaches {} {} ({}).",
                    esc(&columns),
                    num(f.points.first().map_or(f64::NAN, |p| p.value) * k),
                    num(f.points.last().map_or(f64::NAN, |p| p.value) * k),
                    esc(unit),
                    esc(&o.objective),
                    num(t.objective),
                    esc(&t.what)
                ),
            };
            let _ = writeln!(h, "<p class=\"findings\"><b>{sentence}</b></p>");
        }
        if !f.monotone {
            let _ = writeln!(
                h,
                "<p class=\"note\">The front is not monotone as the bound relaxes: a search stopped short of an optimum another found.</p>"
            );
        }
        let _ = writeln!(
            h,
            "<div class=\"table-wrap\"><table>\n<thead><tr><th>bound ({})</th><th>optimum</th><th>grid's best</th><th class=\"text\">binds</th></tr></thead>\n<tbody>",
            esc(unit)
        );
        let value = |c: &str, v: f64| {
            let (u, k) = unit_of(&self.columns, c);
            format!("{} {}", num(v * k), pretty(u))
        };
        for p in &f.points {
            let opt = p.optimum.as_ref().filter(|q| q.feasible);
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td class=\"text\">{}</td><td>{}</td><td class=\"text\">{}</td></tr>",
                num(p.value * k),
                esc(&super::format::front_point(p, &o.objective, &value)),
                p.grid_best.map_or_else(|| "–".to_owned(), num),
                esc(&opt.map_or_else(String::new, |q| q.binding.join(", ")))
            );
        }
        let _ = writeln!(h, "</tbody></table></div>");
    }
}
