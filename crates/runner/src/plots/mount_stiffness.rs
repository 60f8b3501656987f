//! The cab mounts' dynamic stiffness `|kappa(w)|` (N/m) and loss factor
//! `Im kappa / Re kappa` (docs/model.md section 11) over the drum curves' band
//! ([`Figure::MountStiffness`]): mount 1 solid, mount 2 dashed where it differs. No
//! table holds `kappa`: solver-core's element laws give it from each drawn
//! configuration's parameters.
//!
//! [`Figure::MountStiffness`]: results::figures::Figure::MountStiffness

use num_complex::Complex64 as C64;
use plotters::coord::Shift;
use plotters::prelude::*;
use results::tables::{CURVE_POINTS, CurvesTable};
use solver_core::Model;
use solver_core::frf::omega;

use super::legend::{Legend, Swatch};
use super::{
    Drawn, Sources, axis, colour, drawing, drum_markers, drums_hz, frequency_mesh, line,
    nice_log_range,
};

/// A configuration's label and, per mount (1, 2), `kappa` over the band.
type Kappas = (String, [Vec<(f64, C64)>; 2]);

/// The mounts' figure.
pub struct MountStiffness {
    drums_hz: Vec<f64>,
    /// The band, Hz.
    band: (f64, f64),
    /// Per configuration drawn.
    kappas: Vec<Kappas>,
    /// Below the panels: each configuration's colour.
    legend: Legend,
}

impl MountStiffness {
    /// The mounts of the configurations `src` shows.
    pub fn new(src: &Sources<'_>) -> Self {
        let band = CurvesTable::drum_band(src.study);
        let freqs = band.log_grid(CURVE_POINTS);
        let kappas = src
            .shown
            .iter()
            .map(|c| {
                let k = match Model::new(c.params) {
                    Ok(model) => [1, 2].map(|e| {
                        let el = model.elements[e];
                        freqs.iter().map(|&f| (f, el.kappa(omega(f)).0)).collect()
                    }),
                    Err(_) => [Vec::new(), Vec::new()],
                };
                (c.label.clone(), k)
            })
            .collect();
        Self::with(drums_hz(src.study), (band.lo_hz, band.hi_hz), kappas)
    }

    fn with(drums_hz: Vec<f64>, band: (f64, f64), kappas: Vec<Kappas>) -> Self {
        let entries =
            kappas.iter().enumerate().map(|(j, k)| (Swatch::Line(colour(j), 2), k.0.clone()));
        let heading = "mount 1 (front) solid, mount 2 dashed where it differs; a loss factor \
                       below the axis (a spring of no loss: 0) drawn at its bottom";
        let legend = Legend::new(Some(heading.to_owned()), entries.collect(), WIDTH);
        Self { drums_hz, band, kappas, legend }
    }

    /// The figure of `kappas`, over the default band and drum points (for tests).
    #[cfg(test)]
    pub(super) fn of(kappas: Vec<Kappas>) -> Self {
        Self::with(vec![28.0], (0.1, 60.0), kappas)
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH, 480 + self.legend.height())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let (lo, hi) = self.band;
        let root = self.legend.below(root)?;
        let panels = root.split_evenly((1, 2));
        let magnitude = |z: C64| z.norm();
        let loss = |z: C64| z.im / z.re;
        let all = |f: &dyn Fn(C64) -> f64| {
            self.kappas
                .iter()
                .flat_map(|(_, k)| k.iter().flatten())
                .map(|(_, z)| f(*z))
                .filter(|v| v.is_finite())
                .collect::<Vec<_>>()
        };
        let mags = all(&magnitude);
        if mags.is_empty() {
            return Err(DrawingAreaErrorKind::LayoutError);
        }
        let y_lo =
            mags.iter().copied().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min).max(1.0) / 1.2;
        let y_hi = mags.iter().copied().fold(0.0, f64::max).max(y_lo * 10.0) * 1.2;
        let (y_lo, y_hi) = axis(y_lo, y_hi, true)?;
        let (y_lo, y_hi) = nice_log_range(y_lo, y_hi);
        let mut chart = ChartBuilder::on(&panels[0])
            .caption("Cab mounts: dynamic stiffness |κ|", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((lo..hi).log_scale(), (y_lo..y_hi).log_scale())?;
        frequency_mesh(&mut chart, "|κ| (N/m)")?;
        self.lines(&mut chart, magnitude)?;
        drum_markers(&mut chart, &self.drums_hz, y_lo, y_hi, |d| {
            y_hi / 1.2 / 1.6f64.powi(d as i32)
        })?;

        // On a log axis: a dashpot's loss factor grows with the frequency (8.7 at 60 Hz
        // on the reference) and would flatten a rubber's 0.1-0.3 on a linear one. Three
        // decades below the largest, at least down to the smallest above zero.
        let losses = all(&loss);
        let l_hi = losses.iter().copied().fold(0.0, f64::max).max(0.01) * 1.5;
        let smallest = losses.iter().copied().filter(|v| *v > 0.0).fold(l_hi, f64::min);
        let (l_lo, l_hi) = axis((smallest / 1.5).min(l_hi * 1e-3).max(l_hi * 1e-6), l_hi, true)?;
        let mut chart = ChartBuilder::on(&panels[1])
            .caption("Cab mounts: loss factor Im κ / Re κ", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((lo..hi).log_scale(), (l_lo..l_hi).log_scale())?;
        frequency_mesh(&mut chart, "loss factor (-)")?;
        self.lines(&mut chart, |z| loss(z).max(l_lo))?;
        drum_markers(&mut chart, &self.drums_hz, l_lo, l_hi, |d| {
            l_hi / 1.3 / 1.6f64.powi(d as i32)
        })?;
        Ok(())
    }

    /// `f` of each configuration's mount 1 as a labelled line, and of mount 2 dashed
    /// where it differs from mount 1.
    fn lines<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
        f: impl Fn(C64) -> f64,
    ) -> Drawn<DB> {
        for (j, (_, k)) in self.kappas.iter().enumerate() {
            let col = colour(j);
            line(chart, k[0].iter().map(|(x, z)| (*x, f(*z))), col)?;
            if k[0].iter().zip(&k[1]).any(|(a, b)| (a.1 - b.1).norm() > 1e-12 * a.1.norm()) {
                let dashed = k[1].iter().map(|(x, z)| (*x, f(*z)));
                chart.draw_series(DashedLineSeries::new(dashed, 8, 4, col.stroke_width(2)))?;
            }
        }
        Ok(())
    }
}

/// The figure's width, pixels.
const WIDTH: u32 = 1100;

drawing!(MountStiffness);
