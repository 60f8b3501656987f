//! A metric's spread over the `[robust]` cases ([`Figure::RobustSpread`]): for the
//! baseline and the best of the first ranking, one row each, the band from the
//! lowest case to the highest with a tick at every quantile, the worst case marked,
//! the configuration itself and each written scenario without tolerances, all from
//! the summary's configurations; an exposure against the Directive's values.
//!
//! [`Figure::RobustSpread`]: results::figures::Figure::RobustSpread

use plotters::coord::Shift;
use plotters::prelude::*;
use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE};
use study_spec::robust::quantile_name;

use super::{Drawn, Sources, axis, drawing, extent, legend, short};

/// One row: a configuration's values of the metric.
struct Row {
    label: String,
    nominal: Option<f64>,
    quantiles: Vec<f64>,
    /// The other end of the cases from the worst.
    best: Option<f64>,
    worst: Option<f64>,
    scenarios: Vec<Option<f64>>,
}

/// The spread of one metric.
pub struct Spread {
    /// The metric's column: the figure's variant.
    pub column: String,
    /// Whether it is a daily exposure (the action value drawn).
    exposure: bool,
    unit: String,
    /// The factor from SI to the unit drawn (sags and strokes in mm).
    factor: f64,
    scenarios: Vec<String>,
    rows: Vec<Row>,
}

/// The spread of every metric `[robust]` summarises (none without it).
pub fn load(src: &Sources<'_>) -> Vec<Spread> {
    let Some(r) = &src.summary.robust else { return Vec::new() };
    let columns = study_spec::columns::metric_columns(src.study);
    // The written scenarios (the nominal one is the configuration itself).
    let scenarios: Vec<&str> = r
        .scenarios
        .iter()
        .map(|s| s.name.as_str())
        .filter(|&n| n != study_spec::robust::NOMINAL)
        .collect();
    let mut shown = vec![("baseline".to_owned(), &src.summary.baseline)];
    if let Some(ranking) = src.summary.rankings.first() {
        for c in &ranking.best {
            shown
                .push((format!("#{} (rank {})", c.config_id.unwrap_or(0), c.rank.unwrap_or(0)), c));
        }
    }
    r.metrics
        .iter()
        .map(|m| {
            let unit = columns.iter().find(|c| &c.name == m).map_or("", |c| c.unit);
            let (unit, factor) = if unit == "m" { ("mm", 1e3) } else { (unit, 1.0) };
            let rows = shown
                .iter()
                .map(|(label, c)| Row {
                    label: label.clone(),
                    nominal: c.value(m),
                    quantiles: r
                        .quantiles
                        .iter()
                        .filter_map(|&q| c.value(&format!("{m}_{}", quantile_name(q))))
                        .collect(),
                    best: c.value(&format!("{m}_best")),
                    worst: c.value(&format!("{m}_worst")),
                    scenarios: scenarios.iter().map(|s| c.value(&format!("sc_{s}_{m}"))).collect(),
                })
                .collect();
            Spread {
                exposure: src.study.is_exposure_column(m),
                column: m.clone(),
                unit: unit.replace("^2", "²"),
                factor,
                scenarios: scenarios.iter().map(|&s| s.to_owned()).collect(),
                rows,
            }
        })
        .collect()
}

/// The colours of the scenarios' markers, in turn.
const PALETTE: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
];

impl Spread {
    fn size(&self) -> (u32, u32) {
        (1100, 184 + 34 * self.rows.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let k = self.factor;
        let mut xs: Vec<f64> = Vec::new();
        for r in &self.rows {
            let ends = r.best.iter().chain(&r.worst);
            xs.extend(r.nominal.iter().chain(&r.quantiles).chain(ends).map(|v| v * k));
            xs.extend(r.scenarios.iter().flatten().map(|v| v * k));
        }
        if self.exposure {
            xs.push(ACTION_VALUE);
        }
        let (lo, hi) = extent(xs);
        let pad = ((hi - lo) * 0.06).max(hi.abs() * 1e-6).max(1e-12);
        // Room on the right for the legend, clear of the rows.
        let (x_lo, x_hi) = axis(lo - pad, hi + pad + (hi - lo) * 0.3, false)?;
        let n = self.rows.len() as u32;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{} over the cases of each configuration", self.column),
                ("sans-serif", 19),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(150)
            // Segment n, above the rows, holds the names of the action and limit values.
            .build_cartesian_2d(x_lo..x_hi, (0..n + 1).into_segmented())?;
        let rows = &self.rows;
        let label = |v: &SegmentValue<u32>| match v {
            SegmentValue::CenterOf(s) if *s < n => rows[(n - 1 - s) as usize].label.clone(),
            _ => String::new(),
        };
        let unit = if self.unit.is_empty() { String::new() } else { format!(" ({})", self.unit) };
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_labels(10)
            .y_labels(n as usize + 1)
            .y_label_formatter(&label)
            .x_label_formatter(&|v| short(*v))
            .x_desc(format!("{}{unit}", self.column))
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .draw()?;
        let band = RGBColor(31, 119, 180);
        // Row i (from the top) is segment n - 1 - i.
        let at = |i: usize| n - 1 - i as u32;
        let mid = |i: usize| SegmentValue::CenterOf(at(i));
        let bands = rows.iter().enumerate().filter_map(|(i, r)| {
            let (a, b) = (r.best?.min(r.worst?), r.best?.max(r.worst?));
            let (lo, hi) = (SegmentValue::Exact(at(i)), SegmentValue::Exact(at(i) + 1));
            let mut bar = Rectangle::new([(a * k, lo), (b * k, hi)], band.mix(0.35).filled());
            bar.set_margin(9, 9, 0, 0);
            Some(bar)
        });
        chart.draw_series(bands)?.label("lowest to highest case").legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 18, y + 5)], band.mix(0.35).filled())
        });
        let ticks = rows.iter().enumerate().flat_map(|(i, r)| {
            r.quantiles.iter().map(move |&q| {
                let (lo, hi) = (SegmentValue::Exact(at(i)), SegmentValue::Exact(at(i) + 1));
                let mut tick = Rectangle::new([(q * k, lo), (q * k, hi)], band.stroke_width(2));
                tick.set_margin(7, 7, 0, 0);
                tick
            })
        });
        chart.draw_series(ticks)?.label("the quantiles").legend(move |(x, y)| {
            Rectangle::new([(x + 9, y - 6), (x + 9, y + 6)], band.stroke_width(2))
        });
        let worst = rows.iter().enumerate().filter_map(|(i, r)| {
            Some(Cross::new((r.worst? * k, mid(i)), 6, BLACK.stroke_width(2)))
        });
        chart
            .draw_series(worst)?
            .label("worst case")
            .legend(|(x, y)| Cross::new((x + 9, y), 5, BLACK.stroke_width(2)));
        let nominal = rows
            .iter()
            .enumerate()
            .filter_map(|(i, r)| Some(Circle::new((r.nominal? * k, mid(i)), 5, BLACK.filled())));
        chart
            .draw_series(nominal)?
            .label("the configuration itself")
            .legend(|(x, y)| Circle::new((x + 9, y), 4, BLACK.filled()));
        for (j, name) in self.scenarios.iter().enumerate() {
            let c = PALETTE[j % PALETTE.len()];
            let marks = rows.iter().enumerate().filter_map(|(i, r)| {
                Some(TriangleMarker::new((r.scenarios[j]? * k, mid(i)), 6, c.filled()))
            });
            chart
                .draw_series(marks)?
                .label(name.as_str())
                .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 5, c.filled()));
        }
        if self.exposure {
            for (x, name, dashed) in
                [(ACTION_VALUE, "action value 0.5", true), (LIMIT_VALUE, "limit value 1.15", false)]
            {
                if x < x_lo || x > x_hi {
                    continue;
                }
                let (a, b) = (SegmentValue::Exact(0), SegmentValue::Exact(n + 1));
                let style = BLACK.mix(0.7).stroke_width(1);
                if dashed {
                    chart.draw_series(DashedLineSeries::new([(x, a), (x, b)], 8, 5, style))?;
                } else {
                    chart.draw_series(LineSeries::new([(x, a), (x, b)], style))?;
                }
                chart.draw_series([Text::new(
                    name,
                    (x + (x_hi - x_lo) * 0.004, SegmentValue::CenterOf(n)),
                    ("sans-serif", 12),
                )])?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

drawing!(Spread);
