//! "Model against measurement": the study's measurements beside the model
//! (docs/model.md section 15): measured and predicted a_w per channel, the
//! measured day against the predicted one, each measurement's log error, the modes
//! as a table, and with `[calibrate]` the estimates with their intervals and what
//! the measurements do not determine, in a sentence.

use std::fmt::Write as _;

use results::figures::Section;

use super::Page;
use super::format::{esc, num};

impl Page<'_> {
    pub(super) fn measured(&self, h: &mut String) {
        let Some(m) = &self.s.measurements else { return };
        let fitted = self.s.calibration.is_some();
        let _ = writeln!(h, "<h2 id=\"measured\">Model against measurement</h2>");
        let _ = writeln!(
            h,
            "<p>{} measurements of the roller compared with the model{}. {}</p>",
            m.measurements.len(),
            if fitted {
                ", before and after the fit of [calibrate]; the rest of this report is of the fitted roller"
            } else {
                ""
            },
            esc(&m.definition)
        );
        if !m.channels.is_empty() {
            let _ = writeln!(
                h,
                "<table>\n<tr><th>measurement</th><th>channel</th><th>operation</th><th>measured a_w</th><th>VDV (record)</th><th>baseline a_w</th>{}</tr>",
                if fitted { "<th>fitted a_w</th>" } else { "" }
            );
            for c in &m.channels {
                let rel =
                    |p: f64| format!("{} ({:+.1} %)", num(p), (p / c.measured_aw - 1.0) * 100.0);
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}</tr>",
                    esc(&c.measurement),
                    esc(&c.channel),
                    esc(&c.operation),
                    num(c.measured_aw),
                    c.measured_vdv.map_or_else(|| "–".to_owned(), num),
                    rel(c.predicted_aw_baseline),
                    c.predicted_aw_fitted
                        .map_or_else(String::new, |f| format!("<td>{}</td>", rel(f)))
                );
            }
            let _ = writeln!(h, "</table>");
        }
        match (&m.measured_day, &m.predicted_day_baseline) {
            (Some(d), Some(b)) => {
                let _ = writeln!(
                    h,
                    "<p>The measured day: A(8) {} m/s² (A_z(8) {}, A_x(8) {}), from the records and the operations' hours; the baseline predicts {} m/s²{}.</p>",
                    num(d.a8),
                    num(d.a8_z),
                    num(d.a8_x),
                    num(b.a8),
                    m.predicted_day_fitted.map_or_else(String::new, |f| format!(
                        ", the fitted roller {} m/s²",
                        num(f.a8)
                    ))
                );
            }
            _ if !m.operations_without_records.is_empty() => {
                let _ = writeln!(
                    h,
                    "<p>The measured day is not formed: no record of seat_z and seat_x in {}.</p>",
                    esc(&m.operations_without_records.join(", "))
                );
            }
            _ => {}
        }
        let _ = writeln!(
            h,
            "<table>\n<tr><th>measurement</th><th>kind</th><th>file</th><th>points compared</th><th>rms log error, baseline</th>{}</tr>",
            if fitted { "<th>fitted</th>" } else { "" }
        );
        for e in &m.measurements {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td>{}</tr>",
                esc(&e.name),
                esc(&e.kind),
                esc(&e.file),
                e.residuals,
                e.rms_log_error_baseline.map_or_else(|| "–".to_owned(), num),
                e.rms_log_error_fitted.map_or_else(String::new, |f| format!("<td>{}</td>", num(f)))
            );
        }
        let _ = writeln!(h, "</table>");
        if !m.modes.is_empty() {
            let _ = writeln!(
                h,
                "<table>\n<tr><th>modes of</th><th>dominant</th><th>measured Hz</th><th>baseline Hz</th>{}<th>measured zeta</th><th>baseline zeta</th>{}</tr>",
                if fitted { "<th>fitted Hz</th>" } else { "" },
                if fitted { "<th>fitted zeta</th>" } else { "" }
            );
            let opt = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), num);
            for p in &m.modes {
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}<td>{}</td><td>{}</td>{}</tr>",
                    esc(&p.measurement),
                    esc(&p.dominant),
                    num(p.measured_hz),
                    num(p.baseline_hz),
                    if fitted { format!("<td>{}</td>", opt(p.fitted_hz)) } else { String::new() },
                    opt(p.measured_zeta),
                    opt(p.baseline_zeta),
                    if fitted { format!("<td>{}</td>", opt(p.fitted_zeta)) } else { String::new() },
                );
            }
            let _ = writeln!(h, "</table>");
        }
        if let Some(c) = &self.s.calibration {
            let _ = writeln!(
                h,
                "<h3>The fit</h3>\n<p>Phi from {} at the baseline to {} at the estimate over {} residuals ({} evaluations, {}). {}</p>",
                c.phi_start.map_or_else(|| "–".to_owned(), num),
                num(c.phi),
                c.residuals,
                c.evaluations,
                if c.converged { "converged" } else { "<b>not converged</b>" },
                esc(&capitalised(&c.words))
            );
            let _ = writeln!(
                h,
                "<table>\n<tr><th>parameter</th><th>range</th><th>start</th><th>estimate</th><th>sigma (in u)</th><th>95 % interval</th><th>identifiable</th></tr>"
            );
            for e in &c.parameters {
                let interval = match (e.ci_low, e.ci_high, e.at_bound) {
                    (_, _, true) => "at the bound of its range".to_owned(),
                    (Some(lo), Some(hi), _) => format!("{} .. {}", num(lo), num(hi)),
                    _ => "–".to_owned(),
                };
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{} .. {}</td><td>{}</td><td><b>{}</b></td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    esc(&e.parameter),
                    num(e.lo),
                    num(e.hi),
                    num(e.start),
                    num(e.estimate),
                    e.sigma.map_or_else(|| "–".to_owned(), num),
                    interval,
                    match e.identifiable {
                        Some(true) => "yes",
                        Some(false) => "no",
                        None => "–",
                    }
                );
            }
            let _ = writeln!(h, "</table>\n<p>{}</p>", esc(&c.definition));
        }
        self.figures_of(h, Section::Measured);
    }
}

/// `s` with its first letter a capital.
fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or_else(String::new, |f| f.to_uppercase().collect::<String>() + c.as_str())
}
