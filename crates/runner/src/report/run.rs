//! The run: counts, the verification, the fallbacks, the failed configurations.

use std::fmt::Write as _;

use super::Page;
use super::format::{deviation, esc, num, plural};

impl Page<'_> {
    pub(super) fn run(&self, h: &mut String) {
        let s = self.s;
        let counts = &s.counts;
        let _ = writeln!(h, "<h2 id=\"run\">The run</h2>\n<dl class=\"facts\">");
        let _ = writeln!(
            h,
            "<dt>configurations</dt><dd>{} evaluated, {} failed</dd>",
            counts.ok, counts.failed
        );
        let v = &s.verification;
        let (worst, quantity, at) = match &v.worst {
            Some(w) => {
                let at = format!(
                    "{}{}",
                    w.config_id,
                    crate::verify::within_resolution_words(w, v.tolerance)
                );
                (deviation(w.relative_deviation.0), w.quantity.clone(), at)
            }
            None => ("none (nothing checked)".to_owned(), "–".to_owned(), "–".to_owned()),
        };
        let cases = crate::verify::cases_words(v.robust_cases);
        let _ = writeln!(
            h,
            "<dt>verification</dt><dd>{} re-evaluated by the reference route ({} sampled, the rest the best of each ranking and the fronts){cases}; largest relative deviation {worst} ({} of configuration {at}), tolerance {}; {} replaced by the reference route's numbers</dd>",
            plural(v.checked, "configuration"),
            v.sampled,
            esc(&quantity),
            num(v.tolerance),
            v.replaced
        );
        let fb: Vec<String> = s
            .fallbacks
            .configs
            .named()
            .iter()
            .map(|(k, n)| format!("{} {n}", k.replace('_', " ")))
            .collect();
        let _ = writeln!(h, "<dt>fallbacks</dt><dd>{}</dd>", esc(&fb.join(", ")));
        let _ = writeln!(h, "</dl>");
        if !s.failures.is_empty() {
            let _ = writeln!(
                h,
                "<h3>Failed configurations (the first {} of {})</h3>\n<ul>",
                s.failures.len(),
                counts.failed
            );
            for f in &s.failures {
                let _ = writeln!(h, "<li>configuration {}: {}</li>", f.config_id, esc(&f.status));
            }
            let _ = writeln!(h, "</ul>");
        }
    }
}
