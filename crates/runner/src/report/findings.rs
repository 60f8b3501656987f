//! The findings at the top of the page: the best of each ranking and what changed
//! from the baseline, the baseline's A(8), what the bounds removed, the strongest
//! influences, the verification.

use std::fmt::Write as _;

use results::summary::SensitivitySummary;

use super::Page;
use super::format::{change, changes, deviation, esc, num, plural, pretty, unit_of};

impl Page<'_> {
    /// The baseline's value of column `c` (NaN when it holds none).
    pub(super) fn base_value(&self, c: &str) -> f64 {
        self.s.baseline.value(c).unwrap_or(f64::NAN)
    }

    /// The parameters the study sets to values (by an axis or an `[optimize]`
    /// variable): written as the values they take, not as a factor.
    pub(super) fn set_params(&self) -> Vec<solver_core::Param> {
        let st = self.study;
        let variables = st.optimize.iter().flat_map(|o| &o.variables);
        st.axes
            .iter()
            .chain(variables)
            .filter_map(|a| match &a.effect {
                study_spec::Effect::Set(ps) => Some(ps.iter().copied()),
                study_spec::Effect::Scale(_) => None,
            })
            .flatten()
            .collect()
    }

    /// The sentence of what changed from the baseline to configuration `id`, and what
    /// it did to metric column `metric`.
    pub(super) fn change_words(&self, id: u64, metric: &str, value: f64) -> String {
        let st = self.study;
        let params = st.config(id).params;
        let what = changes(&st.base, &params, &self.set_params());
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

    pub(super) fn findings(&self, h: &mut String) {
        let (st, s) = (self.study, self.s);
        // The answer first: the baseline's day, the best's, the share of cases that pass.
        let mut items: Vec<String> = crate::verdict::answer(st, s)
            .into_iter()
            .map(|line| {
                let mut c = line.chars();
                let first = c.next().map(|f| f.to_uppercase().collect::<String>());
                format!("<b>{}</b>.", esc(&(first.unwrap_or_default() + c.as_str())))
            })
            .collect();
        if !items.is_empty() {
            items.push(format!("{} (Directive 2002/44/EC).", super::format::VERDICT_SCOPE));
        }
        for r in s.rankings.iter().filter(|_| !self.baseline_alone()) {
            let metric = &r.metric_column;
            let Some(best) = r.best.first() else {
                let nearest = r.nearest_misses.as_ref().and_then(|m| m.misses.first());
                let how = nearest.map_or_else(String::new, |x| {
                    let (unit, k) = unit_of(&self.columns, metric);
                    format!(
                        ": the nearest, configuration {}, breaks {} ({} past its limits in all) with {} {} {}",
                        x.config_id,
                        esc(&x.violated.join(", ")),
                        super::format::violation(x.violation),
                        esc(metric),
                        x.metric.map_or_else(|| "–".to_owned(), |v| num(v * k)),
                        pretty(unit)
                    )
                });
                items.push(format!(
                    "No configuration meets every bound for <b>{}</b>{how} (the nearest misses are under Best configurations).",
                    esc(metric)
                ));
                continue;
            };
            let id = best.config_id.unwrap_or(0);
            let v = best.value(metric).unwrap_or(f64::NAN);
            let feasible = if st.constraints.is_empty() { "Best" } else { "Best feasible" };
            let day =
                best.verdict.as_ref().map_or_else(String::new, |v| format!("; {}", esc(&v.words)));
            items.push(format!(
                "{feasible} by <b>{}</b>: configuration {id}, {}{day}.",
                esc(metric),
                esc(&self.change_words(id, metric, v))
            ));
        }
        items.extend(self.optimize_finding());
        items.extend(self.robust_finding());
        let c = &s.constraints;
        if !st.constraints.is_empty() {
            let binding: Vec<String> = c
                .bounds
                .iter()
                .filter(|b| b.removed > 0)
                .map(|b| format!("{} ({})", esc(&b.name), b.removed))
                .collect();
            items.push(format!(
                "{} of {} configurations meet every bound; the bounds that remove configurations: {}.",
                c.feasible,
                s.counts.configurations,
                if binding.is_empty() { "none".to_owned() } else { binding.join(", ") }
            ));
        }
        let strongest = self.strongest();
        if !strongest.is_empty() {
            items.push(format!(
                "The strongest influences ({}): {} (see Sensitivity).",
                if matches!(s.sensitivity, Some(SensitivitySummary::Sobol(_))) {
                    "total Sobol index"
                } else {
                    "elasticity at the baseline"
                },
                strongest.join("; ")
            ));
        }
        let v = &s.verification;
        items.push(format!(
            "The reference route re-evaluated {}; the largest relative deviation was {} (tolerance {}), {} replaced.",
            plural(v.checked, "configuration"),
            v.worst.as_ref().map_or_else(
                || "none (nothing checked)".to_owned(),
                |w| deviation(w.relative_deviation.0)
            ),
            num(v.tolerance),
            v.replaced
        ));
        let _ = writeln!(h, "<section class=\"findings\" id=\"findings\">\n<ul>");
        for i in items {
            let _ = writeln!(h, "<li>{i}</li>");
        }
        let _ = writeln!(h, "</ul>\n</section>");
    }
}
