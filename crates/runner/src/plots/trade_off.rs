//! The trade-off of `[optimize.front]` ([`Figure::TradeOff`]): the optimum's
//! objective against the bound's value (the summary's front), the grid's best under
//! each value marked, and for an exposure the Directive's action and limit values.
//!
//! [`Figure::TradeOff`]: results::figures::Figure::TradeOff

use plotters::coord::Shift;
use plotters::prelude::*;
use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE};

use super::{Drawn, Sources, axis, drawing, legend, short};

/// The trade-off figure.
pub struct TradeOff {
    /// The bound's columns and their unit, for the axis.
    x_label: String,
    /// The objective's column, for the axis.
    y_label: String,
    /// Per front value: the optimum's objective (feasible ones only).
    optimum: Vec<(f64, f64)>,
    /// Per front value: the grid's best objective.
    grid: Vec<(f64, f64)>,
    /// Whether the objective is an exposure (the Directive's values drawn).
    exposure: bool,
}

impl TradeOff {
    /// The figure of the summary's front, if the study asks for one.
    pub fn load(src: &Sources<'_>) -> Option<Self> {
        let o = src.summary.optimize.as_ref()?;
        let f = o.front.as_ref()?;
        let metric_unit = |c: &str| {
            study_spec::columns::metric_columns(src.study)
                .into_iter()
                .find(|m| m.name == c)
                .map(|m| m.unit)
        };
        let unit = metric_unit(&f.columns[0]).unwrap_or("");
        // Lengths in mm, as the report's tables write them.
        let (x_scale, unit) = if unit == "m" { (1e3, "mm") } else { (1.0, unit) };
        let y_unit = metric_unit(&o.objective).unwrap_or("").replace("^2", "²");
        let value = |p: &results::summary::FrontPoint| {
            p.optimum
                .as_ref()
                .filter(|q| q.feasible)
                .and_then(|q| q.configuration.value(&o.objective))
        };
        let optimum =
            f.points.iter().filter_map(|p| Some((p.value * x_scale, value(p)?))).collect();
        let grid =
            f.points.iter().filter_map(|p| Some((p.value * x_scale, p.grid_best?))).collect();
        let side = if f.side == study_spec::Side::Min { "≥" } else { "≤" };
        Some(Self {
            x_label: format!("{} {side} value ({unit})", f.columns.join(", ")),
            y_label: format!("{} ({y_unit})", o.objective),
            optimum,
            grid,
            exposure: src.study.is_exposure_column(&o.objective),
        })
    }

    fn size(&self) -> (u32, u32) {
        (900, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        if self.optimum.is_empty() && self.grid.is_empty() {
            return Err(DrawingAreaErrorKind::LayoutError);
        }
        let xs = self.optimum.iter().chain(&self.grid).map(|p| p.0);
        let (x_lo, x_hi) = super::extent(xs);
        let pad = ((x_hi - x_lo) * 0.05).max(1e-9);
        let (x_lo, x_hi) = axis(x_lo - pad, x_hi + pad, false)?;
        let mut ys: Vec<f64> = self.optimum.iter().chain(&self.grid).map(|p| p.1).collect();
        if self.exposure {
            ys.push(ACTION_VALUE);
        }
        let (y_lo, y_hi) = super::extent(ys);
        let (y_lo, y_hi) = axis((y_lo * 0.9).min(y_lo - 1e-9), y_hi * 1.1 + 1e-9, false)?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("What it takes: {} against the bound", self.y_label),
                ("sans-serif", 18),
            )
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()?;
        let blue = RGBColor(31, 119, 180);
        chart
            .draw_series(LineSeries::new(self.optimum.iter().copied(), blue.stroke_width(2)))?
            .label("optimum (between the grid points)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
            });
        chart.draw_series(self.optimum.iter().map(|&p| Circle::new(p, 5, blue.filled())))?;
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(self.grid.iter().map(|&p| Cross::new(p, 6, grey.stroke_width(2))))?
            .label("best configuration of the grid")
            .legend(move |(x, y)| Cross::new((x + 10, y), 5, grey.stroke_width(2)));
        if self.exposure {
            for (v, name, dashed) in
                [(ACTION_VALUE, "action value 0.5", true), (LIMIT_VALUE, "limit value 1.15", false)]
            {
                if v < y_lo || v > y_hi {
                    continue;
                }
                let style = BLACK.mix(0.7).stroke_width(1);
                let line = [(x_lo, v), (x_hi, v)];
                if dashed {
                    chart.draw_series(DashedLineSeries::new(line, 8, 5, style))?;
                } else {
                    chart.draw_series(LineSeries::new(line, style))?;
                }
                chart.draw_series([Text::new(name, (x_lo + pad * 0.3, v), ("sans-serif", 13))])?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

drawing!(TradeOff);
