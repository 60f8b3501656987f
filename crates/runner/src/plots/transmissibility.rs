//! The drum's transmissibility ([`Figure::DrumTransmissibility`]): `|H|` of the drum
//! input for the seat (m/m) and the cab pitch (rad/m) over the drum curves' band of
//! `curves.parquet`, the drum points marked.
//!
//! [`Figure::DrumTransmissibility`]: results::figures::Figure::DrumTransmissibility

use plotters::coord::Shift;
use plotters::prelude::*;
use results::tables::CurvesTable;
use solver_core::{Dof, Input};

use super::legend::{Legend, Swatch};
use super::{
    Drawn, Sources, axis, colour, dof_title, drawing, drum_markers, drums_hz, frequency_mesh, line,
};

/// A configuration's label and `|H|` over the band.
type Line = (String, Vec<(f64, f64)>);

/// The transmissibility figure.
pub struct Transmissibility {
    /// The drum points, Hz.
    drums_hz: Vec<f64>,
    /// The band, Hz.
    band: (f64, f64),
    /// Per panel (seat, cab pitch), per configuration drawn.
    panels: [Vec<Line>; 2],
    /// Below the panels: each configuration's colour.
    legend: Legend,
}

/// The figure's width, pixels.
const WIDTH: u32 = 1100;

impl Transmissibility {
    /// The transmissibility of the configurations `src` shows.
    pub fn new(src: &Sources<'_>) -> Self {
        let band = CurvesTable::drum_band(src.study);
        let panel = |dof: Dof| {
            src.shown
                .iter()
                .map(|c| {
                    let h = src.curves.curve(c.id, Input::Drum, dof).map_or_else(Vec::new, |k| {
                        k.freq_hz.iter().copied().zip(k.magnitude()).collect()
                    });
                    (c.label.clone(), h)
                })
                .collect()
        };
        Self::with(
            drums_hz(src.study),
            (band.lo_hz, band.hi_hz),
            [panel(Dof::Seat), panel(Dof::CabPitch)],
        )
    }

    fn with(drums_hz: Vec<f64>, band: (f64, f64), panels: [Vec<Line>; 2]) -> Self {
        let entries =
            panels[0].iter().enumerate().map(|(j, l)| (Swatch::Line(colour(j), 2), l.0.clone()));
        let legend = Legend::new(None, entries.collect(), WIDTH);
        Self { drums_hz, band, panels, legend }
    }

    /// The figure of `panels`, over the default band and drum points (for tests).
    #[cfg(test)]
    pub(super) fn of(panels: [Vec<Line>; 2]) -> Self {
        Self::with(vec![28.0], (0.1, 60.0), panels)
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH, 480 + self.legend.height())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (lo, hi) = self.band;
        let root = self.legend.below(root)?;
        let areas = root.split_evenly((1, 2));
        for ((area, data), (dof, unit)) in
            areas.iter().zip(&self.panels).zip([(Dof::Seat, "(m/m)"), (Dof::CabPitch, "(rad/m)")])
        {
            let pos = data.iter().flat_map(|c| &c.1).map(|p| p.1).filter(|v| *v > 0.0);
            let y_lo = pos.clone().fold(f64::INFINITY, f64::min).max(1e-12) / 2.0;
            let y_hi = pos.fold(0.0, f64::max).max(y_lo * 10.0) * 2.0;
            if data.iter().all(|c| c.1.is_empty()) {
                return Err(DrawingAreaErrorKind::LayoutError);
            }
            let (y_lo, y_hi) = axis(y_lo, y_hi, true)?;
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("Drum transmissibility to the {}", dof_title(dof).to_lowercase()),
                    ("sans-serif", 20),
                )
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d((lo..hi).log_scale(), (y_lo..y_hi).log_scale())?;
            frequency_mesh(
                &mut chart,
                &format!("|{} / drum displacement| {unit}", dof_title(dof)),
            )?;
            for (j, (_, h)) in data.iter().enumerate() {
                line(&mut chart, h.iter().copied(), colour(j))?;
            }
            drum_markers(&mut chart, &self.drums_hz, y_lo, y_hi, |d| {
                y_hi / 1.5 / 3f64.powi(d as i32)
            })?;
        }
        Ok(())
    }
}

drawing!(Transmissibility);
