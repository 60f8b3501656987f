//! A measurement against the model ([`Figure::Measured`], one per record,
//! spectrum or transmissibility: `measured-{name}`): the measured points (a wide
//! grey line; those left out of the fit pale dots), the baseline's prediction
//! (blue) and the fitted roller's (red), on log axes; a panel per channel.
//!
//! [`Figure::Measured`]: results::figures::Figure::Measured

use plotters::coord::Shift;
use plotters::prelude::*;
use results::measured::{FitSeries, FitTable};

use super::legend::{Legend, Swatch};
use super::{Drawn, Sources, axis, colour, drawing, frequency_mesh, line};

/// One measurement's figure.
pub struct Measured {
    /// The measurement's name (the figure's variant).
    pub name: String,
    panels: Vec<FitSeries>,
    legend: Legend,
}

/// The figure's width, pixels.
const WIDTH: u32 = 1100;

/// Each measurement of `src` drawn against the model (modes are a table of the
/// report, not a figure).
pub fn load(src: &Sources<'_>) -> crate::error::Result<Vec<Measured>> {
    let Some(t) = FitTable::read(src.dir)? else { return Ok(Vec::new()) };
    let mut out: Vec<Measured> = Vec::new();
    for s in t.series.into_iter().filter(|s| s.quantity == "psd" || s.quantity == "magnitude") {
        match out.last_mut() {
            Some(m) if m.name == s.measurement => m.panels.push(s),
            _ => {
                let fitted = s.fitted.is_some();
                let mut entries = vec![
                    (Swatch::Line(RGBColor(150, 150, 150), 4), "measured".to_owned()),
                    (Swatch::Line(colour(0), 2), "baseline".to_owned()),
                ];
                if fitted {
                    entries.push((Swatch::Line(colour(1), 2), "fitted".to_owned()));
                }
                let legend = Legend::new(None, entries, WIDTH);
                out.push(Measured { name: s.measurement.clone(), panels: vec![s], legend });
            }
        }
    }
    Ok(out)
}

impl Measured {
    fn size(&self) -> (u32, u32) {
        (WIDTH, 480 + self.legend.height())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let root = self.legend.below(root)?;
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for (area, s) in areas.iter().zip(&self.panels) {
            let positive = |v: &[f64]| {
                v.iter().copied().filter(|v| v.is_finite() && *v > 0.0).collect::<Vec<_>>()
            };
            let mut ys = positive(&s.measured);
            ys.extend(positive(&s.baseline));
            if let Some(f) = &s.fitted {
                ys.extend(positive(f));
            }
            let xs = positive(&s.x);
            if ys.is_empty() || xs.len() < 2 {
                return Err(DrawingAreaErrorKind::LayoutError);
            }
            let (x_lo, x_hi) =
                xs.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            let (y_lo, y_hi) =
                ys.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &y| (a.min(y), b.max(y)));
            let (x_lo, x_hi) = axis(x_lo, x_hi, true)?;
            let (y_lo, y_hi) = axis((y_lo / 2.0).max(y_hi * 1e-12), y_hi * 2.0, true)?;
            let title = match &s.channel {
                Some(c) => format!("{}: {c}", s.measurement),
                None => s.measurement.clone(),
            };
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d((x_lo..x_hi).log_scale(), (y_lo..y_hi).log_scale())?;
            let unit =
                if s.quantity == "psd" { "PSD ((m/s²)²/Hz)" } else { "|transmissibility|" };
            frequency_mesh(&mut chart, unit)?;
            let points = |v: &[f64], keep: &dyn Fn(usize) -> bool| -> Vec<(f64, f64)> {
                (0..s.x.len()).filter(|&k| keep(k) && v[k] > 0.0).map(|k| (s.x[k], v[k])).collect()
            };
            chart.draw_series(
                points(&s.measured, &|k| !s.used[k])
                    .into_iter()
                    .map(|p| Circle::new(p, 1, RGBColor(210, 210, 210).filled())),
            )?;
            chart.draw_series(LineSeries::new(
                points(&s.measured, &|k| s.used[k]),
                RGBColor(150, 150, 150).stroke_width(4),
            ))?;
            line(&mut chart, points(&s.baseline, &|_| true), colour(0))?;
            if let Some(f) = &s.fitted {
                line(&mut chart, points(f, &|_| true), colour(1))?;
            }
        }
        Ok(())
    }
}

drawing!(Measured);
