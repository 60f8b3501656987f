//! The figures of a results folder (plotters; SVG and PNG into `plots/`), one module
//! each, each a [`results::figures::Figure`]:
//!
//! - [`responses`]: the acceleration-frequency response of the seat and of the cab
//!   pitch under the road alone and with the drum's response at each operating
//!   point added (the combined-peak metric is the road peak plus that response);
//! - [`transmissibility`]: the drum transmissibility, the operating points marked;
//! - [`mount_stiffness`]: the cab mounts' dynamic stiffness `|kappa|` and loss
//!   factor (docs/model.md section 11), the operating points marked;
//! - [`heatmap`]: for a grid of two or more axes, a ranking metric over the two axes
//!   that matter most (or those asked for), the other axes at the best
//!   configuration's values;
//! - [`day_spectra`] and [`exposure_bars`], with operations (docs/model.md sections
//!   12-13): the weighted spectrum at the seat under each operation, and A(8)
//!   against the action and limit values;
//! - [`sensitivity`]: the Sobol indices with their intervals, or the elasticities;
//! - [`pareto`]: the configurations over the first two objectives of `[rank]
//!   pareto`, the front highlighted.
//!
//! The responses and the transmissibility are the curves of `curves.parquet`; every
//! value marked or written on a figure (a drum point's response, an operation's
//! rms, A(8), a front) is the summary's. The configurations drawn are the
//! summary's `curves` (the baseline and the best), all of them in a small study,
//! the first [`BEST_CURVES`] of a larger one. What no table holds, the mounts'
//! `kappa` and the day's spectra, is computed by solver-core from those
//! configurations' parameters.

use std::path::{Path, PathBuf};

use crate::error::{Context, Error, Result, fail};
use plotters::coord::Shift;
use plotters::prelude::*;
use results::figures::Figure;
use results::layout::PLOTS;
use results::summary::{Configuration, Summary};
use results::tables::CurvesTable;
use solver_core::Params;
use study_spec::Study;

pub mod day_spectra;
pub mod exposure_bars;
pub mod heatmap;
pub mod legend;
pub mod measured;
pub mod mount_stiffness;
pub mod pareto;
pub mod png;
pub mod raster;
pub mod responses;
pub mod robust_spread;
pub mod sensitivity;
pub mod trade_off;
pub mod transmissibility;

pub use heatmap::heat_map_axes;

/// Studies up to this size get a curve for every configuration the summary lists.
pub const ALL_CURVES_UP_TO: u64 = 8;

/// Configurations (besides the baseline) drawn for a larger study: the best.
pub const BEST_CURVES: usize = 5;

/// The embedded font (DejaVu Sans, Bitstream Vera licence: assets/DejaVuSans-LICENSE.txt),
/// so that text renders the same on any machine, with no system fonts.
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() -> Result<()> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if !ok {
        fail!(Drawing, "the embedded font could not be loaded");
    }
    Ok(())
}

/// A configuration drawn: its legend labels, its parameters and its listing in the
/// summary.
pub struct Shown<'a> {
    /// Its id (`None`: the baseline).
    pub id: Option<u64>,
    /// The axes' values, or `baseline`.
    pub label: String,
    /// `#id`, or `baseline`: for legends with no room for the axes' values.
    pub short: String,
    /// Its parameters.
    pub params: Params,
    /// The summary's record of it.
    pub record: &'a Configuration,
}

/// What the figures of a folder are drawn from.
pub struct Sources<'a> {
    /// The folder.
    pub dir: &'a Path,
    /// Its study.
    pub study: &'a Study,
    /// Its summary.
    pub summary: &'a Summary,
    /// Its `curves.parquet`.
    pub curves: &'a CurvesTable,
    /// The configurations drawn, the baseline first (unless a configuration of the
    /// study is the baseline roller).
    pub shown: Vec<Shown<'a>>,
}

/// The configurations of the summary's curves that are drawn.
fn shown<'a>(study: &Study, summary: &'a Summary) -> Vec<Shown<'a>> {
    let listed = summary.curves.iter().filter(|c| c.config_id.is_some());
    let n = if study.len() <= ALL_CURVES_UP_TO { usize::MAX } else { BEST_CURVES };
    let mut out: Vec<Shown<'a>> = listed
        .take(n)
        .filter_map(|c| {
            let id = c.config_id?;
            let parts = axis_values_text(study, id, " = ");
            let label = if parts.is_empty() { "baseline".to_owned() } else { parts.join(", ") };
            Some(Shown {
                id: Some(id),
                label,
                short: format!("#{id}"),
                params: study.config(id).params,
                record: c,
            })
        })
        .collect();
    if !out.iter().any(|c| c.params == study.base) {
        let short = "baseline".to_owned();
        if let Some(base) = summary.curves.iter().find(|c| c.config_id.is_none()) {
            out.insert(
                0,
                Shown { id: None, label: short.clone(), short, params: study.base, record: base },
            );
        }
    }
    out
}

/// Configuration `id`'s axis values as `name{sep}value`, one per axis.
fn axis_values_text(study: &Study, id: u64, sep: &str) -> Vec<String> {
    let c = study.config(id);
    study
        .axes
        .iter()
        .zip(&c.axis_values)
        .map(|(a, v)| format!("{}{sep}{}", a.name, short(*v)))
        .collect()
}

/// An axis's label with what it does and its unit: `seat_damping: c_s (N s/m)`, or for
/// a scale `mount_scale (factor on k_c1, k_c2)`.
fn axis_label(a: &study_spec::Axis) -> String {
    match &a.effect {
        study_spec::Effect::Set(ps) => {
            let names: Vec<&str> = ps.iter().map(|p| p.name()).collect();
            format!("{}: {}{}", a.name, names.join(", "), ps[0].kind().unit_suffix())
        }
        study_spec::Effect::Scale(ps) => {
            let terms: Vec<String> = ps
                .iter()
                .map(|(p, e)| {
                    if (e - 1.0).abs() < 1e-12 {
                        p.name().to_owned()
                    } else {
                        format!("{} × v^{}", p.name(), short(*e))
                    }
                })
                .collect();
            format!("{} (factor on {})", a.name, terms.join(", "))
        }
    }
}

/// A result column's label with its unit (`seat_peak_acc (m/s²)`), as the report
/// shows it but in SI.
fn column_label(study: &Study, column: &str) -> String {
    let columns = study_spec::columns::metric_columns(study);
    match crate::report::format::si_unit(&columns, column) {
        "" | "-" => column.to_owned(),
        u => format!("{column} ({})", crate::report::format::pretty(u)),
    }
}

/// The smallest and the largest of `values` (`(inf, -inf)` when there are none).
fn extent(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// `v` with at most four significant digits.
fn short(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) { format!("{v:.3e}") } else { s.to_owned() }
}

/// What [`write_all`] drew.
#[derive(Debug, Default)]
pub struct Plotted {
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The figures that could not be drawn, each with why (nothing finite to draw,
    /// say: a study whose every configuration failed).
    pub skipped: Vec<String>,
}

/// Draws every figure of the results folder `dir` into `dir/plots`; `axes` names the
/// heat map's two axes (default: the two that matter most). A figure that cannot be
/// drawn is skipped, with why in [`Plotted::skipped`]; the others are drawn.
pub fn write_all(dir: &Path, study: &Study, axes: Option<(&str, &str)>) -> Result<Plotted> {
    register_font()?;
    if let (Some((a, b)), false) = (axes, heatmap::applies(study)) {
        let why = "a heat map needs a grid of two or more axes".to_owned();
        return Err(Error::HeatMapAxes { a: a.to_owned(), b: b.to_owned(), why });
    }
    let out = dir.join(PLOTS);
    std::fs::create_dir_all(&out).map_err(crate::error::io("creating", &out))?;
    let summary = Summary::read(dir)?;
    let curves = CurvesTable::read(dir)?;
    let src =
        Sources { dir, study, summary: &summary, curves: &curves, shown: shown(study, &summary) };
    let mut plotted = Plotted::default();
    // Each figure loaded and drawn on its own: one with nothing to draw is a note;
    // any other error (a damaged part, a full disk) stops the plotting.
    let mut fatal: Option<Error> = None;
    let mut draw = |figure: Figure, variant: Option<&str>, d: Result<&dyn Drawing>| {
        let stem = figure.stem(variant);
        match d.and_then(|d| write(&out, &stem, d)) {
            Ok(files) => plotted.files.extend(files),
            Err(e) if e.is_nothing_to_draw() => {
                plotted.skipped.push(format!("{stem} not drawn: {}", e.chain()));
            }
            Err(e) => {
                let e = Error::During { what: format!("drawing {stem}"), source: Box::new(e) };
                fatal.get_or_insert(e);
            }
        }
    };
    for (dof, figure) in [
        (solver_core::Dof::Seat, Figure::SeatResponse),
        (solver_core::Dof::CabPitch, Figure::CabPitchResponse),
    ] {
        draw(figure, None, Ok(&responses::Responses::new(&src, dof)));
    }
    let transmissibility = transmissibility::Transmissibility::new(&src);
    draw(Figure::DrumTransmissibility, None, Ok(&transmissibility));
    draw(Figure::MountStiffness, None, Ok(&mount_stiffness::MountStiffness::new(&src)));
    if heatmap::applies(study) {
        match heatmap::load(&src, axes) {
            Ok(maps) => {
                for map in maps {
                    let variant = map.column.clone();
                    draw(Figure::HeatMap, Some(&variant), Ok(&map));
                }
            }
            Err(e) => draw(Figure::HeatMap, None, Err(e)),
        }
    }
    if !study.excitation.operations.is_empty() {
        draw(Figure::DaySpectra, None, Ok(&day_spectra::DaySpectra::new(&src)));
        match exposure_bars::ExposureBars::load(&src) {
            Ok(bars) => draw(Figure::DailyExposure, None, Ok(&bars)),
            Err(e) => draw(Figure::DailyExposure, None, Err(e)),
        }
    }
    match sensitivity::load(&src) {
        Ok(Some(chart)) if !chart.panels.is_empty() => draw(Figure::Sensitivity, None, Ok(&chart)),
        Ok(_) => {}
        Err(e) => draw(Figure::Sensitivity, None, Err(e)),
    }
    if let Some(t) = trade_off::TradeOff::load(&src) {
        draw(Figure::TradeOff, None, Ok(&t));
    }
    match measured::load(&src) {
        Ok(figures) => {
            for m in figures {
                let variant = m.name.clone();
                draw(Figure::Measured, Some(&variant), Ok(&m));
            }
        }
        Err(e) => draw(Figure::Measured, None, Err(e)),
    }
    for spread in robust_spread::load(&src) {
        let variant = spread.column.clone();
        draw(Figure::RobustSpread, Some(&variant), Ok(&spread));
    }
    match pareto::load(&src) {
        Ok(scatters) => {
            for scatter in scatters {
                let variant = scatter.drum.clone();
                draw(Figure::Pareto, variant.as_deref(), Ok(&scatter));
            }
        }
        Err(e) => draw(Figure::Pareto, None, Err(e)),
    }
    match fatal {
        Some(e) => Err(e),
        None => Ok(plotted),
    }
}

/// The range `(lo, hi)` of a chart's axis, if it can be drawn: both ends finite,
/// `lo < hi`, and on a logarithmic axis `lo > 0` and at most 30 decades (its lower
/// end raised to `hi / 1e30`); else the drawing stops with a layout error, which
/// [`write_all`] reports as a figure not drawn. plotters takes a range as it is given:
/// one of infinite or NaN ends loops for ever placing its ticks.
fn axis<E: std::error::Error + Send + Sync>(
    lo: f64,
    hi: f64,
    log: bool,
) -> std::result::Result<(f64, f64), DrawingAreaErrorKind<E>> {
    let lo = if log { lo.max(hi * 1e-30) } else { lo };
    if lo.is_finite() && hi.is_finite() && lo < hi && (!log || lo > 0.0) {
        Ok((lo, hi))
    } else {
        Err(DrawingAreaErrorKind::LayoutError)
    }
}

type Drawn<DB> = std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure's drawing, on either backend.
trait Drawing {
    /// Its size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws it on an SVG backend.
    fn svg<'b>(&self, root: &DrawingArea<SVGBackend<'b>, Shift>) -> Drawn<SVGBackend<'b>>;
    /// Draws it on the PNG backend.
    fn png<'b>(&self, root: &DrawingArea<png::Png<'b>, Shift>) -> Drawn<png::Png<'b>>;
    /// The SVG document [`Drawing::svg`] drew, finished: what plotters cannot write
    /// put in (a heat map's image of its cells, [`raster::Raster`]). As drawn unless
    /// the figure says otherwise.
    fn finish_svg(&self, svg: String) -> Result<String> {
        Ok(svg)
    }
}

/// Implements [`Drawing`] for a type with `fn draw<DB>(&self, root) -> Drawn<DB>` and
/// `fn size(&self)`.
macro_rules! drawing {
    ($t:ty) => {
        impl $crate::plots::Drawing for $t {
            fn size(&self) -> (u32, u32) {
                <$t>::size(self)
            }
            fn svg<'b>(
                &self,
                root: &plotters::drawing::DrawingArea<
                    plotters::prelude::SVGBackend<'b>,
                    plotters::coord::Shift,
                >,
            ) -> $crate::plots::Drawn<plotters::prelude::SVGBackend<'b>> {
                root.fill(&plotters::style::WHITE)?;
                self.draw(root)
            }
            fn png<'b>(
                &self,
                root: &plotters::drawing::DrawingArea<
                    $crate::plots::png::Png<'b>,
                    plotters::coord::Shift,
                >,
            ) -> $crate::plots::Drawn<$crate::plots::png::Png<'b>> {
                root.fill(&plotters::style::WHITE)?;
                self.draw(root)
            }
        }
    };
}
use drawing;

/// Writes `{stem}.svg` and `{stem}.png` of `d` into `out`, each under a temporary
/// name renamed when complete.
fn write(out: &Path, stem: &str, d: &dyn Drawing) -> Result<Vec<PathBuf>> {
    let [svg_name, png_name] = Figure::files(stem);
    let (svg, png) = (out.join(&svg_name), out.join(&png_name));
    let (svg_tmp, png_tmp) = (
        out.join(results::layout::partial_name(&svg_name)),
        out.join(results::layout::partial_name(&png_name)),
    );
    let size = d.size();
    if size.0 == 0 || size.1 == 0 || size.0 > 20_000 || size.1 > 20_000 {
        let why = format!("a figure of {} x {} pixels is not drawn", size.0, size.1);
        return Err(Error::NothingToDraw(why));
    }
    let drawn = (|| -> Result<()> {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            d.svg(&root).map_err(|e| drawing_error(&svg_name, &e))?;
            root.present().map_err(|e| Error::Drawing(format!("writing {svg_name}: {e}")))?;
        }
        let text = d.finish_svg(text).with_context(|| format!("writing {svg_name}"))?;
        std::fs::write(&svg_tmp, text).map_err(crate::error::io("writing", &svg_tmp))?;
        let root = png::Png::new(&png_tmp, size).into_drawing_area();
        d.png(&root).map_err(|e| drawing_error(&png_name, &e))?;
        root.present().map_err(|e| Error::Drawing(format!("writing {png_name}: {e}")))?;
        Ok(())
    })();
    if let Err(e) = drawn {
        // Nothing of a figure not drawn is left, under any name.
        let _ = std::fs::remove_file(&svg_tmp);
        let _ = std::fs::remove_file(&png_tmp);
        return Err(e);
    }
    for (tmp, dst) in [(&svg_tmp, &svg), (&png_tmp, &png)] {
        std::fs::rename(tmp, dst).map_err(crate::error::io("renaming", tmp))?;
    }
    Ok(vec![svg, png])
}

/// What stopped the drawing of `name`: nothing finite to draw ([`axis`]), or the
/// backend's error.
fn drawing_error<E: std::error::Error + Send + Sync>(
    name: &str,
    e: &DrawingAreaErrorKind<E>,
) -> Error {
    match e {
        DrawingAreaErrorKind::LayoutError => Error::NothingToDraw(
            "nothing finite to draw (no curve, or values that are not finite)".to_owned(),
        ),
        e => Error::Drawing(format!("drawing {name}: {e}")),
    }
}

/// A log-log chart, as every response and transmissibility figure draws.
type LogLog<'a, DB> = ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// The mesh and axis labels of a response chart: frequency in Hz along x, `y_desc`
/// along a logarithmic y in powers of ten.
fn frequency_mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut LogLog<'a, DB>,
    y_desc: &str,
) -> Drawn<DB> {
    chart
        .configure_mesh()
        .x_desc("Frequency (Hz)")
        .y_desc(y_desc)
        .x_label_formatter(&log_label)
        .y_label_formatter(&log_label)
        // plotters puts up to 99 light lines a decade on a log axis of under two
        // decades, a grey band near its top: ten ticks, and light lines between them.
        .y_labels(10)
        .y_max_light_lines(1)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    Ok(())
}

/// A tick label of a logarithmic axis: the ticks at 1, 2 and 5 times a power of ten
/// labelled (plainly from 1e-3 to 1e5, else as `2e5`), the others left blank, so
/// that the labels of a narrow range of decades do not run into each other.
fn log_label(v: &f64) -> String {
    let v = *v;
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let mantissa = v / 10f64.powf(v.log10().floor());
    if ![1.0, 2.0, 5.0, 10.0].iter().any(|m| (mantissa - m).abs() < 1e-6 * m) {
        return String::new();
    }
    if (1e-3..1e5).contains(&v) { short(v) } else { format!("{v:.0e}") }
}

/// `(lo, hi)` widened to the nearest 1, 2 or 5 times a power of ten below `lo` and
/// above `hi` (both positive): a logarithmic axis whose ends are ticks.
fn nice_log_range(lo: f64, hi: f64) -> (f64, f64) {
    let down = |v: f64| {
        let p = 10f64.powf(v.log10().floor());
        [5.0, 2.0, 1.0].iter().map(|m| m * p).find(|&t| t <= v * (1.0 + 1e-12)).unwrap_or(p)
    };
    let up = |v: f64| {
        let p = 10f64.powf(v.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * p)
            .find(|&t| t >= v * (1.0 - 1e-12))
            .unwrap_or(10.0 * p)
    };
    (down(lo), up(hi))
}

/// A curve of `points` in `col`.
fn line<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    points: impl IntoIterator<Item = (f64, f64)>,
    col: RGBColor,
) -> Drawn<DB> {
    chart.draw_series(LineSeries::new(points, col.stroke_width(2)))?;
    Ok(())
}

/// The legend of `chart`'s labelled series, boxed, at `pos`.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
) -> Drawn<DB> {
    chart
        .configure_series_labels()
        .position(pos)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}

/// A palette that stays readable for up to ten curves.
fn colour(k: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[k % C.len()]
}

/// The title of a coordinate.
fn dof_title(dof: solver_core::Dof) -> &'static str {
    use solver_core::Dof;
    match dof {
        Dof::Seat => "Seat",
        Dof::CabPitch => "Cab pitch",
        Dof::Cab => "Cab",
        Dof::Body => "Body",
        Dof::BodyPitch => "Body pitch",
    }
}

/// A dashed vertical line at every drum operating point (`drums_hz`) from `y_lo` to
/// `y_hi`, its frequency written at height `label_y(d)`.
fn drum_markers<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    drums_hz: &[f64],
    y_lo: f64,
    y_hi: f64,
    label_y: impl Fn(usize) -> f64,
) -> Drawn<DB> {
    for (d, &f) in drums_hz.iter().enumerate() {
        // Labels stacked downwards so that neighbouring operating points stay legible.
        marker(chart, f, (y_lo, y_hi), format!("{} Hz", short(f)), label_y(d))?;
    }
    Ok(())
}

/// The frequencies of the study's drum points, Hz.
fn drums_hz(study: &Study) -> Vec<f64> {
    study.excitation.drums.iter().map(|p| p.freq_hz).collect()
}

/// A dashed vertical line at `f_hz` from `y_lo` to `y_hi`, `label` written at height
/// `label_y` just right of it.
fn marker<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    f_hz: f64,
    (y_lo, y_hi): (f64, f64),
    label: String,
    label_y: f64,
) -> Drawn<DB> {
    let style = BLACK.mix(0.6).stroke_width(1);
    chart.draw_series(DashedLineSeries::new([(f_hz, y_lo), (f_hz, y_hi)], 6, 4, style))?;
    chart.draw_series([Text::new(label, (f_hz * 1.03, label_y), ("sans-serif", 14))])?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64 as C64;

    /// The log axis' labels at 1, 2 and 5 times a power of ten alone, and its ends
    /// widened to such ticks.
    #[test]
    fn log_axes_label_and_end_at_one_two_five() {
        let labels: Vec<String> =
            [1e5, 2e5, 3e5, 5e5, 7e5, 1e6, 0.02, 0.5, 10.0, 30.0].iter().map(log_label).collect();
        assert_eq!(labels, ["1e5", "2e5", "", "5e5", "", "1e6", "0.02", "0.5", "10", ""]);
        let (lo, hi) = nice_log_range(6.4e4, 1.3e6);
        assert!((lo / 5e4 - 1.0).abs() < 1e-12 && (hi / 2e6 - 1.0).abs() < 1e-12, "{lo} {hi}");
        // Ends already on a tick stay.
        let (lo, hi) = nice_log_range(0.1, 10.0);
        assert!((lo / 0.1 - 1.0).abs() < 1e-12 && (hi / 10.0 - 1.0).abs() < 1e-12, "{lo} {hi}");
    }

    /// Figures of nothing, or of values that are not finite (a study whose every
    /// configuration failed, the baseline too), are not drawn: `write` says so at
    /// once instead of handing plotters a range it would place ticks on for ever.
    #[test]
    fn a_figure_of_nothing_finite_is_not_drawn_and_says_why() {
        register_font().unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let nothing = |d: &dyn Drawing| {
            let e = write(tmp.path(), "x", d).unwrap_err();
            assert!(e.is_nothing_to_draw(), "{}", e.chain());
        };
        let label = "baseline".to_owned();
        nothing(&mount_stiffness::MountStiffness::of(vec![(label.clone(), [vec![], vec![]])]));
        let inf = vec![(1.0, C64::new(f64::INFINITY, 0.0)), (2.0, C64::new(f64::NAN, 1.0))];
        nothing(&mount_stiffness::MountStiffness::of(vec![(label.clone(), [inf.clone(), inf])]));
        nothing(&transmissibility::Transmissibility::of([vec![(label.clone(), vec![])], vec![]]));
        let infinite = vec![(1.0, f64::INFINITY), (2.0, f64::INFINITY)];
        nothing(&transmissibility::Transmissibility::of([
            vec![(label.clone(), infinite.clone())],
            vec![(label, infinite)],
        ]));
        // Nothing was left behind under a final or a temporary name.
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    }
}
