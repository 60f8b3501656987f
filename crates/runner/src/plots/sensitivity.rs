//! The sensitivity chart: per metric, the first-order and total Sobol indices with
//! their bootstrap intervals, or the one-at-a-time elasticities, largest first.

use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::rankings;
use results::tables::SensitivityTable;
use study_spec::Sensitivity;

use super::{Drawn, Sources, axis, drawing};

/// Bars per metric: the largest; the rest are named in the caption's count.
pub const MAX_BARS: usize = 12;

/// One parameter's bar (or pair of bars).
#[derive(Clone, Debug)]
pub struct Bar {
    /// The parameter's name.
    pub param: String,
    /// The first-order index (Sobol) or the elasticity (one at a time).
    pub value: f64,
    /// The value's interval (Sobol only).
    pub value_ci: Option<(f64, f64)>,
    /// The total index and its interval (Sobol only).
    pub total: Option<(f64, (f64, f64))>,
}

/// One metric's bars, largest first, and how many parameters there were in all.
#[derive(Clone, Debug)]
pub struct Panel {
    /// The metric column.
    pub metric: String,
    /// At most [`MAX_BARS`] bars.
    pub bars: Vec<Bar>,
    /// The parameters analysed.
    pub params: usize,
}

/// The chart's data: Sobol indices or elasticities, a panel per metric.
#[derive(Clone, Debug)]
pub struct Chart {
    /// Sobol indices (else one-at-a-time elasticities).
    pub sobol: bool,
    /// The confidence of the Sobol intervals.
    pub confidence: f64,
    /// The panels.
    pub panels: Vec<Panel>,
}

/// The chart of the folder's `sensitivity.parquet`: every metric of a Sobol
/// analysis; the ranking metrics of a one-at-a-time analysis (it covers every
/// metric). `None` when the study has no `[sensitivity]`.
pub fn load(src: &Sources<'_>) -> Result<Option<Chart>> {
    let Some(sensitivity) = &src.study.sensitivity else { return Ok(None) };
    let table = SensitivityTable::read(src.dir)?;
    let confidence = match sensitivity {
        Sensitivity::Sobol { confidence, .. } => *confidence,
        Sensitivity::Oat { .. } => 0.0,
    };
    let mut panels = Vec::new();
    let sobol = match &table {
        SensitivityTable::Sobol(rows) => {
            // Every metric, in the table's order.
            let mut metrics: Vec<&str> = Vec::new();
            for r in rows {
                if !metrics.contains(&r.metric.as_str()) {
                    metrics.push(&r.metric);
                }
            }
            for m in metrics {
                let bars: Vec<Bar> = rows
                    .iter()
                    .filter(|r| r.metric == m)
                    .map(|r| {
                        let v = r.indices.unwrap_or([f64::NAN; 6]);
                        Bar {
                            param: r.param.clone(),
                            value: v[0],
                            value_ci: Some((v[1], v[2])),
                            total: Some((v[3], (v[4], v[5]))),
                        }
                    })
                    .collect();
                panels.push(panel(m, bars, |b| b.total.map_or(b.value, |t| t.0)));
            }
            true
        }
        SensitivityTable::Oat(rows) => {
            for m in rankings(src.study).into_iter().map(|r| r.metric_column) {
                let bars: Vec<Bar> = rows
                    .iter()
                    .filter(|r| r.metric == m)
                    .map(|r| Bar {
                        param: r.param.clone(),
                        value: r.elasticity.unwrap_or(f64::NAN),
                        value_ci: None,
                        total: None,
                    })
                    .collect();
                if !bars.is_empty() {
                    panels.push(panel(&m, bars, |b| b.value.abs()));
                }
            }
            false
        }
    };
    Ok(Some(Chart { sobol, confidence, panels }))
}

/// `bars` sorted by `size` (largest first, NaN last), cut to [`MAX_BARS`].
fn panel(metric: &str, mut bars: Vec<Bar>, size: impl Fn(&Bar) -> f64) -> Panel {
    let key = |b: &Bar| {
        let s = size(b);
        if s.is_nan() { f64::NEG_INFINITY } else { s }
    };
    bars.sort_by(|a, b| key(b).total_cmp(&key(a)));
    let params = bars.len();
    bars.truncate(MAX_BARS);
    Panel { metric: metric.to_owned(), bars, params }
}

impl Chart {
    /// The figure's size: two panels a row, each tall enough for its bars.
    pub fn size(&self) -> (u32, u32) {
        let cols = self.panels.len().clamp(1, 2) as u32;
        let rows = self.panels.len().div_ceil(2).max(1) as u32;
        let tallest = self.panels.iter().map(|p| p.bars.len()).max().unwrap_or(1) as u32;
        (620 * cols, rows * (130 + 30 * tallest))
    }

    /// Draws every panel.
    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let cols = self.panels.len().clamp(1, 2);
        let rows = self.panels.len().div_ceil(2).max(1);
        let areas = root.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(&self.panels) {
            self.draw_panel(area, p)?;
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &Panel,
    ) -> Drawn<DB> {
        let n = p.bars.len().max(1);
        let ends: Vec<f64> = p
            .bars
            .iter()
            .flat_map(|b| {
                let mut v = vec![b.value];
                v.extend(b.value_ci.map(|c| c.1));
                v.extend(b.total.map(|t| t.1.1.max(t.0)));
                v
            })
            .filter(|v| v.is_finite())
            .collect();
        let (x_lo, x_hi) = if self.sobol {
            // Estimates and interval ends below zero (sampling noise) stay in view.
            let lows = p
                .bars
                .iter()
                .flat_map(|b| [Some(b.value), b.value_ci.map(|c| c.0), b.total.map(|t| t.1.0)]);
            let lo = lows.flatten().filter(|v| v.is_finite()).fold(0.0, f64::min);
            (lo * 1.05, ends.iter().copied().fold(0.1, f64::max).min(1.5) * 1.05)
        } else {
            let m = ends.iter().map(|v| v.abs()).fold(0.05, f64::max) * 1.1;
            (-m, m)
        };
        let shown = if p.params > p.bars.len() {
            format!(" (the {} largest of {})", p.bars.len(), p.params)
        } else {
            String::new()
        };
        // Bar k (from the top) is centred on y = n - 1 - k, where the mesh puts a label.
        let top = n as f64 - 0.5;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{}{shown}", p.metric), ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(axis(x_lo, x_hi, false).map(|(a, b)| a..b)?, -0.5..top)?;
        let label = |y: &f64| {
            let k = n as f64 - 1.0 - y;
            if (k - k.round()).abs() < 1e-6 && k >= -0.5 {
                p.bars.get(k.round() as usize).map_or_else(String::new, |b| b.param.clone())
            } else {
                String::new()
            }
        };
        let desc = if self.sobol {
            "Sobol index (share of the variance)"
        } else {
            "elasticity d ln(metric) / d ln(parameter)"
        };
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_labels(8)
            .y_labels(n)
            .y_label_formatter(&label)
            .x_desc(desc)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .draw()?;
        let (first, total) = (RGBColor(31, 119, 180), RGBColor(255, 127, 14));
        for (k, b) in p.bars.iter().enumerate() {
            let y = (n - 1 - k) as f64;
            // First-order above the centre line, total below; one bar for an elasticity.
            let bars = match b.total {
                Some((t, ci)) => {
                    vec![(b.value, b.value_ci, first, y, y + 0.4), (t, Some(ci), total, y - 0.4, y)]
                }
                None => vec![(b.value, None, first, y - 0.35, y + 0.35)],
            };
            for (v, ci, colour, y0, y1) in bars {
                if !v.is_finite() {
                    continue;
                }
                let r = Rectangle::new([(0.0, y0), (v, y1)], colour.filled());
                let drawn = chart.draw_series([r])?;
                if k == 0 && b.total.is_some() {
                    let name = if colour == first { "first-order S1" } else { "total ST" };
                    drawn.label(name).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 16, y + 5)], colour.filled())
                    });
                }
                if let Some((lo, hi)) = ci.filter(|c| c.0.is_finite() && c.1.is_finite()) {
                    let (mid, tick) = ((y0 + y1) / 2.0, (y1 - y0) * 0.3);
                    let line = |pts: Vec<(f64, f64)>| PathElement::new(pts, BLACK.stroke_width(1));
                    chart.draw_series([
                        line(vec![(lo, mid), (hi, mid)]),
                        line(vec![(lo, mid - tick), (lo, mid + tick)]),
                        line(vec![(hi, mid - tick), (hi, mid + tick)]),
                    ])?;
                }
            }
        }
        if x_lo < 0.0 {
            chart.draw_series([PathElement::new(
                vec![(0.0, -0.5), (0.0, top)],
                BLACK.stroke_width(1),
            )])?;
        }
        if self.sobol {
            super::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        Ok(())
    }
}

drawing!(Chart);
