//! The seat's weighted acceleration PSD under each operation of the day
//! ([`Figure::DaySpectra`], docs/model.md sections 12-13), one panel each: the
//! vertical (Wk, solid) and the fore-aft (Wd, dashed), the drum's line marked, each
//! configuration's weighted rms (the summary's `op_{name}_seat_z_aw` and
//! `_seat_x_aw`) in the legend. No table holds the spectra: solver-core gives them
//! from each drawn configuration's parameters.
//!
//! [`Figure::DaySpectra`]: results::figures::Figure::DaySpectra

use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::column_name;
use solver_core::Model;
use solver_core::exposure::{BAND_HZ, Operation, day_psd};
use solver_core::peaks::Band;
use study_spec::Metric;

use super::{
    Drawn, Sources, axis, colour, drawing, frequency_mesh, labelled_line, legend, marker, short,
};

/// Frequencies per spectrum.
const POINTS: usize = 600;

/// `(f, vertical, fore-aft)` weighted PSDs over a frequency grid.
type Spectrum = Vec<(f64, f64, f64)>;

/// One operation's panel: its name, the operation, and per configuration drawn its
/// legend label and spectrum.
type Panel = (String, Operation, Vec<(String, Spectrum)>);

/// The day's spectra.
pub struct DaySpectra {
    /// Per operation.
    panels: Vec<Panel>,
}

impl DaySpectra {
    /// The spectra of the configurations `src` shows under each operation.
    pub fn new(src: &Sources<'_>) -> Self {
        let study = src.study;
        let (lo, hi) = BAND_HZ;
        let freqs = Band { lo_hz: lo, hi_hz: hi }.log_grid(POINTS);
        let ops = study.excitation.operations.iter().zip(&study.operation_names).enumerate();
        let panels = ops
            .map(|(o, (op, name))| {
                let curves = src
                    .shown
                    .iter()
                    .map(|c| {
                        let psd = match Model::new(c.params) {
                            Ok(model) => freqs
                                .iter()
                                .map(|&f| {
                                    let [z, x, ..] = day_psd(&model, op, c.params.h_s, f);
                                    (f, z, x)
                                })
                                .collect(),
                            Err(_) => Vec::new(),
                        };
                        let rms = |m: Metric| c.record.value(&column_name(study, m, 0));
                        let label = match (rms(Metric::OpSeatZAw(o)), rms(Metric::OpSeatXAw(o))) {
                            (Some(z), Some(x)) => {
                                format!("{}: {} / {}", c.short, short(z), short(x))
                            }
                            _ => c.short.clone(),
                        };
                        (label, psd)
                    })
                    .collect();
                (name.clone(), *op, curves)
            })
            .collect();
        Self { panels }
    }

    fn size(&self) -> (u32, u32) {
        (600 * self.panels.len() as u32, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (lo, hi) = BAND_HZ;
        if self.panels.iter().all(|p| p.2.iter().all(|c| c.1.is_empty())) {
            return Err(DrawingAreaErrorKind::LayoutError);
        }
        let areas = root.split_evenly((1, self.panels.len()));
        for (area, (name, op, curves)) in areas.iter().zip(&self.panels) {
            let all = curves.iter().flat_map(|(_, d)| d.iter().flat_map(|p| [p.1, p.2]));
            let (y_lo, y_hi) = axis(0.0, all.clone().fold(0.0, f64::max).max(1e-12) * 3.0, false)?;
            let y_lo = y_lo.max(y_hi * 1e-6);
            let drum = op
                .drum
                .map_or_else(|| "drum off".to_owned(), |d| format!("drum {} Hz", short(d.freq_hz)));
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{name}: {} km/h, {} h, {drum}",
                        short(op.speed * 3.6),
                        short(op.hours)
                    ),
                    ("sans-serif", 20),
                )
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(75)
                .build_cartesian_2d((lo..hi).log_scale(), (y_lo..y_hi).log_scale())?;
            frequency_mesh(&mut chart, "Seat weighted acceleration PSD ((m/s²)²/Hz)")?;
            let clamp = |v: f64| v.max(y_lo);
            for (j, (label, psd)) in curves.iter().enumerate() {
                let col = colour(j);
                labelled_line(&mut chart, psd.iter().map(|p| (p.0, clamp(p.1))), col, label)?;
                chart.draw_series(DashedLineSeries::new(
                    psd.iter().map(|p| (p.0, clamp(p.2))),
                    5,
                    4,
                    col.stroke_width(1),
                ))?;
            }
            if let Some(d) = op.drum {
                let label = format!("drum line {} Hz", short(d.freq_hz));
                marker(&mut chart, d.freq_hz, (y_lo, y_hi), label, y_lo * 3.0)?;
            }
            // The legend's heading, just above it (the legend sits at 57 % of the width,
            // where 9.5 Hz is on this axis).
            chart.draw_series([Text::new(
                "a_w,z (Wk, solid) / a_w,x (Wd, dashed), m/s²",
                (9.5, y_hi / 1.3),
                ("sans-serif", 13),
            )])?;
            let x = (area.dim_in_pixel().0 as f64 * 0.5) as i32;
            legend(&mut chart, SeriesLabelPosition::Coordinate(x, 30))?;
        }
        Ok(())
    }
}

drawing!(DaySpectra);
