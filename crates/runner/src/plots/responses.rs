//! The seat's and the cab pitch's responses ([`Figure::SeatResponse`],
//! [`Figure::CabPitchResponse`]): the road's acceleration over its band (the road
//! curves of `curves.parquet`), and the same with each drum point's response (the
//! summary's `{output}_drum_acc_{tag}`) marked, as the combined peak adds them.
//!
//! [`Figure::SeatResponse`]: results::figures::Figure::SeatResponse
//! [`Figure::CabPitchResponse`]: results::figures::Figure::CabPitchResponse

use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::column_name;
use solver_core::{Dof, Input};
use study_spec::Metric;

use super::legend::{Legend, Swatch};
use super::{Drawn, Sources, axis, colour, dof_title, drawing, frequency_mesh, line, short};

/// A configuration's label, its road acceleration curve, and its drum response at
/// each drum point.
type Curve = (String, Vec<(f64, f64)>, Vec<Option<f64>>);

/// One coordinate's responses.
pub struct Responses {
    dof: Dof,
    /// The road's amplitude, m.
    q0: f64,
    /// The road band, Hz.
    band: (f64, f64),
    /// Per drum point: its frequency and amplitude.
    drums: Vec<(f64, f64)>,
    /// Per configuration drawn.
    curves: Vec<Curve>,
    /// Below the panels: each configuration's colour.
    legend: Legend,
}

impl Responses {
    /// The responses of `dof` of the configurations `src` shows.
    pub fn new(src: &Sources<'_>, dof: Dof) -> Self {
        let study = src.study;
        let q0 = study.excitation.road_amplitude;
        let curves: Vec<Curve> = src
            .shown
            .iter()
            .map(|c| {
                let road = src.curves.curve(c.id, Input::Road, dof).map_or_else(Vec::new, |k| {
                    k.freq_hz.iter().zip(&k.acc_per_unit).map(|(f, a)| (*f, q0 * a)).collect()
                });
                let drum = (0..study.excitation.drums.len())
                    .map(|d| c.record.value(&column_name(study, Metric::DrumAcc(dof), d)))
                    .collect();
                (c.label.clone(), road, drum)
            })
            .collect();
        let band = study.excitation.band;
        let entries: Vec<(Swatch, String)> = curves
            .iter()
            .enumerate()
            .map(|(j, c)| (Swatch::Line(colour(j), 2), c.0.clone()))
            .collect();
        let legend = Legend::new(
            Some("drum: each configuration's response at the operating point (dot)".to_owned()),
            entries,
            WIDTH,
        );
        Self {
            dof,
            q0,
            band: (band.lo_hz, band.hi_hz),
            drums: study.excitation.drums.iter().map(|p| (p.freq_hz, p.amplitude)).collect(),
            curves,
            legend,
        }
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH, 500 + self.legend.height())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let dof = self.dof;
        if self.curves.iter().all(|c| c.1.is_empty()) {
            return Err(DrawingAreaErrorKind::LayoutError);
        }
        let root = self.legend.below(root)?;
        let panels = root.split_evenly((1, 1 + self.drums.len()));
        let road_max = self.curves.iter().flat_map(|c| &c.1).map(|p| p.1).fold(0.0, f64::max);
        for (k, area) in panels.iter().enumerate() {
            let (title, hi, points): (String, f64, Vec<Option<(f64, f64)>>) = if k == 0 {
                (
                    format!("{}, road only ({} m)", dof_title(dof), short(self.q0)),
                    self.band.1,
                    vec![None; self.curves.len()],
                )
            } else {
                let (f, amplitude) = self.drums[k - 1];
                (
                    format!(
                        "{}, road + drum at {} Hz ({} mm)",
                        dof_title(dof),
                        short(f),
                        short(amplitude * 1e3)
                    ),
                    (f * 1.4).max(self.band.1),
                    self.curves.iter().map(|c| c.2[k - 1].map(|a| (f, a))).collect(),
                )
            };
            // Log scale, five decades: the drum's response is orders of magnitude below
            // the road's resonant peaks and would vanish on a linear scale.
            let y_max =
                points.iter().flatten().map(|p| p.1).fold(road_max, f64::max).max(1e-12) * 2.0;
            let y_min = (y_max * 1e-5)
                .min(points.iter().flatten().map(|p| p.1 / 3.0).fold(y_max, f64::min));
            let (y_min, y_max) = axis(y_min, y_max, true)?;
            let (x_lo, x_hi) = axis(self.band.0, hi, true)?;
            let clamp = |(f, a): (f64, f64)| (f, a.max(y_min));
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(75)
                .build_cartesian_2d((x_lo..x_hi).log_scale(), (y_min..y_max).log_scale())?;
            let unit = if dof.acc_unit() == "rad/s^2" { "rad/s²" } else { "m/s²" };
            frequency_mesh(&mut chart, &format!("{} acceleration ({unit})", dof_title(dof)))?;
            for (j, (_, road, _)) in self.curves.iter().enumerate() {
                let col = colour(j);
                line(&mut chart, road.iter().copied().map(clamp), col)?;
                if let Some((f, a)) = points[j] {
                    chart.draw_series(LineSeries::new(
                        [(f, y_min), clamp((f, a))],
                        col.stroke_width(2),
                    ))?;
                    chart.draw_series([Circle::new(clamp((f, a)), 5, col.filled())])?;
                }
            }
            if k > 0 {
                let f = self.drums[k - 1].0;
                let top = points.iter().flatten().map(|p| p.1).fold(y_min, f64::max);
                chart.draw_series([Text::new("drum", (f / 1.5, top * 4.0), ("sans-serif", 14))])?;
            }
        }
        Ok(())
    }
}

/// The figure's width, pixels.
const WIDTH: u32 = 1500;

drawing!(Responses);
