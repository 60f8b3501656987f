//! The day's operations and the exposure figures.

use std::fmt::Write as _;

use results::figures::Section;
use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE};
use study_spec::Metric;
use study_spec::columns::column_name;

use super::Page;
use super::format::{VERDICT_SCOPE, esc, num};

impl Page<'_> {
    pub(super) fn exposure(&self, h: &mut String) {
        let st = self.study;
        let Some(exposure) = &self.s.exposure else { return };
        let _ = writeln!(h, "<h2 id=\"exposure\">Daily exposure</h2>");
        let _ = writeln!(
            h,
            "<p>A(8) = max(A_x(8), A_z(8)) of the day below against Directive 2002/44/EC: the action value {ACTION_VALUE} m/s² and the limit value {LIMIT_VALUE} m/s² (docs/model.md section 13). {VERDICT_SCOPE}.</p>"
        );
        // The configurations whose day is tabled: the baseline, and the first
        // ranking's best.
        let mut shown = vec![("baseline", &self.s.baseline)];
        if let Some(b) = self.s.rankings.first().and_then(|r| r.best.first()) {
            shown.push(("best", b));
        }
        let _ = write!(
            h,
            "<p>What enters A(8), operation by operation: the seat's weighted rms a_w,z and 1.4 a_w,x, the hours, and the operation's share of the governing axis's A(8) (its a_w² T over the day's sum; the axis is the one that sets A(8)).</p>\n<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">operation</th><th>speed<br>(km/h)</th><th>road G_d(n0)<br>(m³)</th><th class=\"text\">direction</th><th>drum<br>(Hz)</th><th>hours</th>"
        );
        for (label, _) in &shown {
            let _ = write!(
                h,
                "<th>{label} a_w,z<br>(m/s²)</th><th>{label} 1.4 a_w,x<br>(m/s²)</th><th>{label} share of A(8)</th>"
            );
        }
        let _ = writeln!(h, "</tr></thead>\n<tbody>");
        // Per configuration shown: each operation's (a_w,z, 1.4 a_w,x) and its share.
        let days: Vec<Vec<(f64, f64, f64)>> = shown
            .iter()
            .map(|(_, c)| {
                let value =
                    |m: Metric, o: usize| c.value(&column_name(st, m, o)).unwrap_or(f64::NAN);
                let ops: Vec<(f64, f64, f64)> = exposure
                    .operations
                    .iter()
                    .enumerate()
                    .map(|(o, op)| {
                        (
                            value(Metric::OpSeatZAw(o), 0),
                            1.4 * value(Metric::OpSeatXAw(o), 0),
                            op.hours,
                        )
                    })
                    .collect();
                let vertical = c.value("a8_z").unwrap_or(0.0) >= c.value("a8_x").unwrap_or(0.0);
                let dose =
                    |&(z, x, t): &(f64, f64, f64)| if vertical { z * z * t } else { x * x * t };
                let total: f64 = ops.iter().map(dose).sum();
                ops.iter().map(|o| (o.0, o.1, dose(o) / total)).collect()
            })
            .collect();
        for (o, op) in exposure.operations.iter().enumerate() {
            let _ = write!(
                h,
                "<tr><td class=\"text\">{}</td><td>{}</td><td>{}</td><td class=\"text\">{}</td><td>{}</td><td>{}</td>",
                esc(&op.name),
                num(op.speed_kmh),
                num(op.gd0_m3),
                esc(&op.direction.replace('_', " ")),
                op.drum_hz.map_or_else(|| "off".to_owned(), num),
                num(op.hours),
            );
            for day in &days {
                let (z, x, share) = day[o];
                let _ = write!(
                    h,
                    "<td>{}</td><td>{}</td><td>{} %</td>",
                    num(z),
                    num(x),
                    num(share * 100.0)
                );
            }
            let _ = writeln!(h, "</tr>");
        }
        let _ = writeln!(h, "</tbody></table></div>");
        self.figures_of(h, Section::Exposure);
    }
}
