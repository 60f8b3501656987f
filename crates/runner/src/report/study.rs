//! The study: its road, drum points, design, axes, bounds and baseline roller.

use std::fmt::Write as _;

use solver_core::{Param, Params};

use super::Page;
use super::format::{differs, esc, num, plural, pretty};

impl Page<'_> {
    pub(super) fn study_section(&self, h: &mut String) {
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
                let _ = writeln!(h, "<dt>grid</dt><dd>{}</dd>", plural(st.len(), "configuration"));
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
            for b in &self.s.constraints.bounds {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"text\">{}</td><td>{}</td></tr>",
                    esc(&b.name),
                    b.removed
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
}
