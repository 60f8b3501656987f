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

use super::legend::{Legend, Swatch};
use super::{Drawn, Sources, axis, colour, drawing, frequency_mesh, marker, short};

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
    /// Below each panel: each configuration's colour and weighted rms values.
    legends: Vec<Legend>,
}

/// A panel's width, pixels.
const PANEL_WIDTH: u32 = 600;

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
            .collect::<Vec<Panel>>();
        let legends = panels
            .iter()
            .map(|(_, _, curves)| {
                let entries = curves
                    .iter()
                    .enumerate()
                    .map(|(j, c)| (Swatch::Line(colour(j), 2), c.0.clone()));
                let heading = "a_w,z (Wk, solid) / a_w,x (Wd, dashed), m/s²".to_owned();
                Legend::new(Some(heading), entries.collect(), PANEL_WIDTH)
            })
            .collect();
        Self { panels, legends }
    }

    fn size(&self) -> (u32, u32) {
        let legend = self.legends.iter().map(Legend::height).max().unwrap_or(0);
        (PANEL_WIDTH * self.panels.len() as u32, 500 + legend)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (lo, hi) = BAND_HZ;
        if self.panels.iter().all(|p| p.2.iter().all(|c| c.1.is_empty())) {
            return Err(DrawingAreaErrorKind::LayoutError);
        }
        let areas = root.split_evenly((1, self.panels.len()));
        for ((area, (name, op, curves)), legend) in
            areas.iter().zip(&self.panels).zip(&self.legends)
        {
            let area = legend.below(area)?;
            let all = curves.iter().flat_map(|(_, d)| d.iter().flat_map(|p| [p.1, p.2]));
            let (y_lo, y_hi) = axis(0.0, all.clone().fold(0.0, f64::max).max(1e-12) * 3.0, false)?;
            // Six decades below the largest: what lies lower adds nothing to a_w, and is
            // not drawn (no curve runs along the axis' floor).
            let y_lo = y_lo.max(y_hi * 1e-6);
            let drum = op
                .drum
                .map_or_else(|| "drum off".to_owned(), |d| format!("drum {} Hz", short(d.freq_hz)));
            let mut chart = ChartBuilder::on(&area)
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
            for (j, (_, psd)) in curves.iter().enumerate() {
                let col = colour(j);
                for run in above(psd.iter().map(|p| (p.0, p.1)), y_lo) {
                    chart.draw_series(LineSeries::new(run, col.stroke_width(2)))?;
                }
                for run in above(psd.iter().map(|p| (p.0, p.2)), y_lo) {
                    chart.draw_series(DashedLineSeries::new(run, 5, 4, col.stroke_width(1)))?;
                }
            }
            if let Some(d) = op.drum {
                let label = format!("drum line {} Hz", short(d.freq_hz));
                marker(&mut chart, d.freq_hz, (y_lo, y_hi), label, y_lo * 3.0)?;
            }
        }
        Ok(())
    }
}

/// The runs of `points` at or above `floor`, each a curve of its own.
fn above(points: impl Iterator<Item = (f64, f64)>, floor: f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for p in points {
        if p.1 >= floor && p.1.is_finite() {
            if let Some(r) = runs.last_mut() {
                r.push(p);
            }
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| r.len() > 1);
    runs
}

drawing!(DaySpectra);
