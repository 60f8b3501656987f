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
        let _ = write!(
            h,
            "<div class=\"table-wrap\"><table>\n<thead><tr><th class=\"text\">operation</th><th>speed<br>(km/h)</th><th>road G_d(n0)<br>(m³)</th><th class=\"text\">direction</th><th>drum<br>(Hz)</th><th>hours</th><th>baseline a_v<br>(m/s²)</th></tr></thead>\n<tbody>\n"
        );
        for (o, op) in exposure.operations.iter().enumerate() {
            let av = self.base_value(&column_name(st, Metric::OpAv(o), 0));
            let _ = writeln!(
                h,
                "<tr><td class=\"text\">{}</td><td>{}</td><td>{}</td><td class=\"text\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&op.name),
                num(op.speed_kmh),
                num(op.gd0_m3),
                esc(&op.direction.replace('_', " ")),
                op.drum_hz.map_or_else(|| "off".to_owned(), num),
                num(op.hours),
                num(av)
            );
        }
        let _ = writeln!(h, "</tbody></table></div>");
        self.figures_of(h, Section::Exposure);
    }
}
