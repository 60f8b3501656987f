//! A(8) against Directive 2002/44/EC ([`Figure::DailyExposure`]): a horizontal bar
//! for the baseline (the summary's A(8)) and for every configuration of a small
//! study or the best by A(8) of a large one (their stored A(8)), coloured by where
//! each stands against the action value (dashed) and the limit value (solid); a
//! study whose bounds nothing meets says so in a row of its own.
//!
//! [`Figure::DailyExposure`]: results::figures::Figure::DailyExposure

use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use results::reader::{Rows, ranked_where};
use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE, Verdict};
use study_spec::Metric;
use study_spec::Order;

use super::{Drawn, Sources, axis, axis_values_text, drawing};

/// Studies up to this size get a bar of A(8) for every configuration; larger ones
/// for their best [`BEST_BARS`].
pub const ALL_BARS_UP_TO: u64 = 40;

/// Configurations (besides the baseline) with a bar in a larger study: the best by A(8).
pub const BEST_BARS: usize = 20;

/// The bars: `(label, A(8))`, from the top; a row without a value is a note.
pub struct ExposureBars {
    bars: Vec<(String, Option<f64>)>,
}

impl ExposureBars {
    /// The baseline's bar, then every feasible configuration of a small study (in id
    /// order) or the best by A(8) of a large one.
    pub fn load(src: &Sources<'_>) -> Result<Self> {
        let study = src.study;
        let a8 = Metric::A8.name();
        let small = study.len() <= ALL_BARS_UP_TO;
        let top = if small { study.len() as usize } else { BEST_BARS };
        let df = ranked_where(src.dir, &a8, Order::Asc, top, &[], &Rows::Feasible)?;
        let (ids, values) = (df.column("config_id")?.u64()?, df.column(&a8)?.f64()?);
        let mut rows: Vec<(u64, f64)> =
            (0..df.height()).filter_map(|i| Some((ids.get(i)?, values.get(i)?))).collect();
        if small {
            rows.sort_by_key(|r| r.0);
        }
        let mut bars = Vec::new();
        if let Some(v) = src.summary.baseline.a8 {
            bars.push(("baseline".to_owned(), Some(v)));
        }
        if rows.is_empty() && !study.constraints.is_empty() {
            let note = "no feasible configuration (the nearest misses are in the report)";
            bars.push((note.to_owned(), None));
        }
        for (id, v) in rows {
            let label = axis_values_text(study, id, " ");
            bars.push((format!("#{id}: {}", label.join(", ")), Some(v)));
        }
        Ok(Self { bars })
    }

    fn size(&self) -> (u32, u32) {
        (1100, 166 + 26 * self.bars.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let bars = &self.bars;
        let n = bars.len() as u32;
        let (_, x_hi) =
            axis(0.0, bars.iter().filter_map(|b| b.1).fold(LIMIT_VALUE, f64::max) * 1.3, false)?;
        let mut chart = ChartBuilder::on(root)
            .caption("Daily exposure A(8) against Directive 2002/44/EC", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(420)
            .build_cartesian_2d(0.0..x_hi, (0..n + 1).into_segmented())?;
        // Bar k (from the top) is segment n - 1 - k; segment n, above them, holds the
        // names of the action and limit values, clear of every bar.
        let label = |v: &SegmentValue<u32>| match v {
            SegmentValue::CenterOf(s) if *s < n => bars[(n - 1 - s) as usize].0.clone(),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_labels(12)
            .y_labels(n as usize + 1)
            .y_label_formatter(&label)
            .x_desc("A(8) (m/s²)")
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        for (k, (_, v)) in bars.iter().enumerate() {
            let Some(v) = v else { continue };
            let col = match Verdict::of(*v) {
                Verdict::BelowAction => RGBColor(44, 160, 44),
                Verdict::BetweenActionAndLimit => RGBColor(255, 127, 14),
                Verdict::AboveLimit => RGBColor(214, 39, 40),
            };
            let s = n - 1 - k as u32;
            let mut bar = Rectangle::new(
                [(0.0, SegmentValue::Exact(s)), (*v, SegmentValue::Exact(s + 1))],
                col.filled(),
            );
            bar.set_margin(3, 3, 0, 0);
            chart.draw_series([bar])?;
            chart.draw_series([Text::new(
                format!("{v:.3}"),
                (*v + x_hi * 0.005, SegmentValue::CenterOf(s)),
                ("sans-serif", 12),
            )])?;
        }
        for (x, name, dashed) in
            [(ACTION_VALUE, "action value 0.5", true), (LIMIT_VALUE, "limit value 1.15", false)]
        {
            let (lo, hi) = (SegmentValue::Exact(0), SegmentValue::Exact(n + 1));
            let style = BLACK.stroke_width(2);
            if dashed {
                chart.draw_series(DashedLineSeries::new([(x, lo), (x, hi)], 8, 5, style))?;
            } else {
                chart.draw_series(LineSeries::new([(x, lo), (x, hi)], style))?;
            }
            chart.draw_series([Text::new(
                name,
                (x + x_hi * 0.005, SegmentValue::CenterOf(n)),
                ("sans-serif", 13),
            )])?;
        }
        Ok(())
    }
}

drawing!(ExposureBars);
