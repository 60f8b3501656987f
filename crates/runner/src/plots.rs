//! The pictures of a results folder (plotters; SVG and PNG into `plots/`):
//!
//! - the acceleration-frequency response of the seat and of the cab pitch for the
//!   configurations of a small study (every one) or the best of a large one, under
//!   the road alone and with the drum's response at each operating point added (the
//!   combined-peak metric is the road peak plus that drum response);
//! - the drum transmissibility from 0.1 to 60 Hz with the operating points marked;
//! - the cab mounts' dynamic stiffness `|kappa|` and loss factor `Im kappa / Re kappa`
//!   (docs/model.md section 11) from 0.1 to 60 Hz, the operating points marked;
//! - for a grid of two or more axes, a heat map of the ranking metric over the two
//!   axes that matter most (or those asked for), the other axes at the best
//!   configuration's values, the best configuration marked;
//! - with operations (docs/model.md sections 12-13): the weighted acceleration
//!   spectrum at the seat under each operation (vertical Wk and fore-aft Wd, the
//!   drum's line marked), and a bar chart of A(8) against the action and limit
//!   values for every configuration of a small study (the best of a large one) and
//!   the baseline;
//! - with `[sensitivity]`: the first-order and total Sobol indices with their
//!   intervals, or the elasticities, per metric, largest first ([`sensitivity`]);
//! - with `[rank] pareto`: the configurations over the first two objectives, the
//!   front highlighted and the baseline marked ([`pareto`]).
//!
//! Every curve is computed here by solver-core from the configuration's parameters
//! (the study rebuilds them from the id), so the plots need only the manifest and
//! the configurations dataset.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use num_complex::Complex64 as C64;
use plotters::coord::Shift;
use plotters::prelude::*;
use solver_core::exposure::{
    ACTION_VALUE, BAND_HZ, Exposure, LIMIT_VALUE, OperationRms, Verdict, day_psd, operation_rms,
};
use solver_core::frf::{frf, omega};
use solver_core::peaks::Band;
use solver_core::{Dof, Input, Metric, Model, Params};
use study_spec::{Order, Study};

use results::layout::PLOTS;
use results::reader::{Rows, ranked_where};
use results::schema::FEASIBLE;
use results::schema::{column_name, rankings};
use results::store::read_configs;

use crate::finish::DRUM_CURVE_MAX_HZ;

pub mod pareto;
pub mod sensitivity;

/// Studies up to this size get a curve for every configuration.
pub const ALL_CURVES_UP_TO: u64 = 8;

/// Configurations (besides the baseline) drawn for a larger study: the best.
pub const BEST_CURVES: usize = 5;

/// Frequencies per drawn curve.
const POINTS: usize = 600;

/// The embedded font (DejaVu Sans, Bitstream Vera licence: assets/DejaVuSans-LICENSE.txt),
/// so that text renders the same on any machine, with no system fonts.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() -> Result<()> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok { Ok(()) } else { bail!("the embedded font could not be loaded") }
}

/// A configuration to draw: its legend label and parameters.
struct Curve {
    label: String,
    /// `#id`, or `baseline`: for legends with no room for the axes' values.
    short: String,
    params: Params,
}

/// The configurations whose responses are drawn.
fn curves(dir: &Path, study: &Study) -> Result<Vec<Curve>> {
    let label = |id: u64| {
        let parts = axis_values_text(study, id, " = ");
        if parts.is_empty() { "baseline".to_owned() } else { parts.join(", ") }
    };
    let mut ids: Vec<u64> = Vec::new();
    if study.len() <= ALL_CURVES_UP_TO {
        ids.extend(0..study.len());
    } else {
        let axes: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
        let column = column_name(study, study.rank.by, 0);
        let best =
            ranked_where(dir, &column, study.rank.order, BEST_CURVES, &axes, &Rows::Feasible)?;
        let col = best.column("config_id")?.u64()?;
        ids.extend((0..col.len()).filter_map(|i| col.get(i)));
    }
    let mut out: Vec<Curve> = ids
        .iter()
        .map(|&id| Curve {
            label: label(id),
            short: format!("#{id}"),
            params: study.config(id).params,
        })
        .collect();
    if !out.iter().any(|c| c.params == study.base) {
        let short = "baseline".to_owned();
        out.insert(0, Curve { label: short.clone(), short, params: study.base });
    }
    Ok(out)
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

/// Draws every plot of the results folder `dir` into `dir/plots`; `axes` names the
/// heat map's two axes (default: the two that matter most). Returns the files written.
pub fn write_all(dir: &Path, study: &Study, axes: Option<(&str, &str)>) -> Result<Vec<PathBuf>> {
    register_font()?;
    let out = dir.join(PLOTS);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let curves = curves(dir, study)?;
    let mut written = Vec::new();
    for dof in [Dof::Seat, Dof::CabPitch] {
        let name = format!("{}-response", dof.name().replace('_', "-"));
        written.extend(Figure::Responses(&curves, dof).write(study, &out, &name, (1500, 500))?);
    }
    let size = (1100, 480);
    written.extend(Figure::Transmissibility(&curves).write(
        study,
        &out,
        "drum-transmissibility",
        size,
    )?);
    written.extend(Figure::MountStiffness(&curves).write(study, &out, "mount-stiffness", size)?);
    if study.sampling.is_none() && study.axes.iter().filter(|a| a.values.len() > 1).count() >= 2 {
        for ranking in rankings(study) {
            let map = HeatMap::load(dir, study, ranking.metric_column, axes)?;
            let name = format!("heatmap-{}", map.column);
            written.extend(Figure::HeatMap(&map).write(study, &out, &name, (900, 700))?);
        }
    } else if let Some((a, b)) = axes {
        bail!("--axes {a},{b}: a heat map needs a grid of two or more axes");
    }
    let ops = study.excitation.operations.len();
    if ops > 0 {
        let size = (600 * ops as u32, 560);
        written.extend(Figure::DaySpectra(&curves).write(study, &out, "day-spectra", size)?);
        let bars = exposure_bars_of(dir, study)?;
        let size = (1100, 140 + 26 * bars.len() as u32);
        written.extend(Figure::Exposure(&bars).write(study, &out, "daily-exposure", size)?);
    }
    if let Some(chart) = sensitivity::load(dir, study)?.filter(|c| !c.panels.is_empty()) {
        let size = chart.size();
        written.extend(Figure::Sensitivity(&chart).write(study, &out, "sensitivity", size)?);
    }
    for scatter in pareto::load(dir, study)? {
        let name = scatter.name();
        written.extend(Figure::Pareto(&scatter).write(study, &out, &name, (900, 650))?);
    }
    Ok(written)
}

/// Studies up to this size get a bar of A(8) for every configuration; larger ones
/// for their best [`BEST_BARS`].
pub const ALL_BARS_UP_TO: u64 = 40;

/// Configurations (besides the baseline) with a bar in a larger study: the best by A(8).
pub const BEST_BARS: usize = 20;

/// The bars of the A(8) chart: the baseline (computed here), then every
/// configuration of a small study or the best by A(8) of a large one, in that order,
/// with their stored A(8).
fn exposure_bars_of(dir: &Path, study: &Study) -> Result<Vec<(String, f64)>> {
    let a8 = Metric::A8.name();
    let small = study.len() <= ALL_BARS_UP_TO;
    let top = if small { study.len() as usize } else { BEST_BARS };
    let df = ranked_where(dir, &a8, Order::Asc, top, &[], &Rows::Feasible)?;
    let (ids, values) = (df.column("config_id")?.u64()?, df.column(&a8)?.f64()?);
    let mut rows: Vec<(u64, f64)> =
        (0..df.height()).filter_map(|i| Some((ids.get(i)?, values.get(i)?))).collect();
    if small {
        rows.sort_by_key(|r| r.0);
    }
    let mut bars = Vec::new();
    if let Ok(model) = Model::new(study.base) {
        let modes: Vec<f64> = solver_core::modes::modes(&model)
            .map(|m| m.iter().map(|m| m.natural_hz).collect())
            .unwrap_or_default();
        let day: Vec<(OperationRms, f64)> = study
            .excitation
            .operations
            .iter()
            .map(|op| (operation_rms(&model, op, study.base.h_s, &modes), op.hours))
            .collect();
        bars.push(("baseline".to_owned(), Exposure::of(&day).a8()));
    }
    for (id, v) in rows {
        let label = axis_values_text(study, id, " ");
        bars.push((format!("#{id}: {}", label.join(", ")), v));
    }
    Ok(bars)
}

/// `(f, vertical, fore-aft)` weighted PSDs over a frequency grid.
type Spectrum = Vec<(f64, f64, f64)>;

/// The seat's weighted acceleration PSD under each operation, one panel each: the
/// vertical (Wk, solid) and the fore-aft (Wd, dashed), the drum's frequency marked,
/// each curve's weighted rms in the legend.
fn day_spectra<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    study: &Study,
    curves: &[Curve],
) -> Drawn<DB> {
    let (lo, hi) = BAND_HZ;
    let freqs = Band { lo_hz: lo, hi_hz: hi }.log_grid(POINTS);
    let ops = &study.excitation.operations;
    let panels = root.split_evenly((1, ops.len()));
    for ((area, op), name) in panels.iter().zip(ops).zip(&study.operation_names) {
        // Per curve: (z, x) PSDs over the grid and the operation's weighted rms.
        let data: Vec<(Spectrum, Option<OperationRms>)> = curves
            .iter()
            .map(|c| {
                let Ok(model) = Model::new(c.params) else { return (Vec::new(), None) };
                let h_s = c.params.h_s;
                let psd = freqs
                    .iter()
                    .map(|&f| {
                        let [z, x, ..] = day_psd(&model, op, h_s, f);
                        (f, z, x)
                    })
                    .collect();
                let modes: Vec<f64> = solver_core::modes::modes(&model)
                    .map(|m| m.iter().map(|m| m.natural_hz).collect())
                    .unwrap_or_default();
                (psd, Some(operation_rms(&model, op, h_s, &modes)))
            })
            .collect();
        let all = data.iter().flat_map(|(d, _)| d.iter().flat_map(|p| [p.1, p.2]));
        let y_hi = all.clone().fold(0.0, f64::max).max(1e-12) * 3.0;
        let y_lo = y_hi * 1e-6;
        let drum = op
            .drum
            .map_or_else(|| "drum off".to_owned(), |d| format!("drum {} Hz", short(d.freq_hz)));
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{name}: {} km/h, {} h, {drum}", short(op.speed * 3.6), short(op.hours)),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d((lo..hi).log_scale(), (y_lo..y_hi).log_scale())?;
        frequency_mesh(&mut chart, "Seat weighted acceleration PSD ((m/s²)²/Hz)")?;
        let clamp = |v: f64| v.max(y_lo);
        for (j, (c, (psd, rms))) in curves.iter().zip(&data).enumerate() {
            let col = colour(j);
            let label = match rms {
                Some(r) => format!("{}: {} / {}", c.short, short(r.seat_z), short(r.seat_x)),
                None => c.short.clone(),
            };
            labelled_line(&mut chart, psd.iter().map(|p| (p.0, clamp(p.1))), col, &label)?;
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

/// A horizontal bar per `(label, A(8))`, coloured by where it stands against the
/// action value (dashed) and the limit value (solid) of Directive 2002/44/EC.
fn exposure_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bars: &[(String, f64)],
) -> Drawn<DB> {
    let n = bars.len() as u32;
    let x_hi = bars.iter().map(|b| b.1).fold(LIMIT_VALUE, f64::max) * 1.3;
    let mut chart = ChartBuilder::on(root)
        .caption("Daily exposure A(8) against Directive 2002/44/EC", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(420)
        .build_cartesian_2d(0.0..x_hi, (0..n).into_segmented())?;
    // Bar k (from the top) is segment n - 1 - k.
    let label = |v: &SegmentValue<u32>| match v {
        SegmentValue::CenterOf(s) if *s < n => bars[(n - 1 - s) as usize].0.clone(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_labels(12)
        .y_labels(n as usize)
        .y_label_formatter(&label)
        .x_desc("A(8) (m/s²)")
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    for (k, (_, v)) in bars.iter().enumerate() {
        let col = match Verdict::of(*v) {
            Verdict::BelowAction => RGBColor(44, 160, 44),
            Verdict::BetweenActionAndLimit => RGBColor(255, 127, 14),
            Verdict::AboveLimit => RGBColor(214, 39, 40),
        };
        let s = n - 1 - k as u32;
        let mut bar = Rectangle::new(
            [(0.0, SegmentValue::Exact(s)), (*v, SegmentValue::Exact(s + 1))],
            col.filled(),
        );
        bar.set_margin(3, 3, 0, 0);
        chart.draw_series([bar])?;
        chart.draw_series([Text::new(
            format!("{v:.3}"),
            (*v + x_hi * 0.005, SegmentValue::CenterOf(s)),
            ("sans-serif", 12),
        )])?;
    }
    for (x, name, dashed) in
        [(ACTION_VALUE, "action value 0.5", true), (LIMIT_VALUE, "limit value 1.15", false)]
    {
        let (lo, hi) = (SegmentValue::Exact(0), SegmentValue::Exact(n));
        let style = BLACK.stroke_width(2);
        if dashed {
            chart.draw_series(DashedLineSeries::new([(x, lo), (x, hi)], 8, 5, style))?;
        } else {
            chart.draw_series(LineSeries::new([(x, lo), (x, hi)], style))?;
        }
        chart.draw_series([Text::new(
            name,
            (x + x_hi * 0.005, SegmentValue::CenterOf(n - 1)),
            ("sans-serif", 13),
        )])?;
    }
    Ok(())
}

type Drawn<DB> = std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// One figure, drawn on either backend.
enum Figure<'a> {
    Responses(&'a [Curve], Dof),
    Transmissibility(&'a [Curve]),
    MountStiffness(&'a [Curve]),
    HeatMap(&'a HeatMap),
    DaySpectra(&'a [Curve]),
    Exposure(&'a [(String, f64)]),
    Sensitivity(&'a sensitivity::Chart),
    Pareto(&'a pareto::Scatter),
}

impl Figure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, study: &Study) -> Drawn<DB> {
        root.fill(&WHITE)?;
        match self {
            Figure::Responses(curves, dof) => responses(root, study, curves, *dof),
            Figure::Transmissibility(curves) => transmissibility(root, study, curves),
            Figure::MountStiffness(curves) => mount_stiffness(root, study, curves),
            Figure::HeatMap(map) => map.draw(root, study),
            Figure::DaySpectra(curves) => day_spectra(root, study, curves),
            Figure::Exposure(bars) => exposure_bars(root, bars),
            Figure::Sensitivity(chart) => chart.draw(root),
            Figure::Pareto(scatter) => scatter.draw(root),
        }
    }

    /// Writes `name.svg` and `name.png` of `size` pixels into `out`, each under a
    /// temporary name renamed when complete.
    fn write(
        &self,
        study: &Study,
        out: &Path,
        name: &str,
        size: (u32, u32),
    ) -> Result<Vec<PathBuf>> {
        let (svg, png) = (out.join(format!("{name}.svg")), out.join(format!("{name}.png")));
        let (svg_tmp, png_tmp) =
            (out.join(format!(".{name}.partial.svg")), out.join(format!(".{name}.partial.png")));
        {
            let root = SVGBackend::new(&svg_tmp, size).into_drawing_area();
            self.draw(&root, study).map_err(|e| anyhow!("drawing {name}.svg: {e}"))?;
            root.present().map_err(|e| anyhow!("writing {name}.svg: {e}"))?;
        }
        {
            let root = BitMapBackend::new(&png_tmp, size).into_drawing_area();
            self.draw(&root, study).map_err(|e| anyhow!("drawing {name}.png: {e}"))?;
            root.present().map_err(|e| anyhow!("writing {name}.png: {e}"))?;
        }
        for (tmp, dst) in [(&svg_tmp, &svg), (&png_tmp, &png)] {
            std::fs::rename(tmp, dst).with_context(|| format!("renaming {}", tmp.display()))?;
        }
        Ok(vec![svg, png])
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
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    Ok(())
}

/// A curve of `points` in `col`, with `label` in the legend.
fn labelled_line<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    points: impl IntoIterator<Item = (f64, f64)>,
    col: RGBColor,
    label: &str,
) -> Drawn<DB> {
    chart
        .draw_series(LineSeries::new(points, col.stroke_width(2)))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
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

/// The road acceleration of `dof` (the road amplitude times `w^2 |H|`) over `freqs`.
fn road_curve(params: Params, dof: Dof, q0: f64, freqs: &[f64]) -> Vec<(f64, f64)> {
    let Ok(model) = Model::new(params) else { return Vec::new() };
    frf(&model, Input::Road, freqs).iter().map(|p| (p.freq_hz, q0 * p.acc[dof.index()])).collect()
}

/// The drum's acceleration of `dof` at drum point `d` (amplitude times `w^2 |H|`).
fn drum_point(params: Params, dof: Dof, study: &Study, d: usize) -> Option<(f64, f64)> {
    let model = Model::new(params).ok()?;
    let p = study.excitation.drums[d];
    let r = frf(&model, Input::Drum, &[p.freq_hz]);
    Some((p.freq_hz, p.amplitude * r[0].acc[dof.index()]))
}

fn dof_title(dof: Dof) -> &'static str {
    match dof {
        Dof::Seat => "Seat",
        Dof::CabPitch => "Cab pitch",
        Dof::Cab => "Cab",
        Dof::Body => "Body",
        Dof::BodyPitch => "Body pitch",
    }
}

fn dof_axis(dof: Dof) -> String {
    let unit = if dof.acc_unit() == "rad/s^2" { "rad/s²" } else { "m/s²" };
    format!("{} acceleration ({unit})", dof_title(dof))
}

/// The responses of `dof`: road alone over the band, then the road response with the
/// drum's response added at each operating point.
fn responses<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    study: &Study,
    curves: &[Curve],
    dof: Dof,
) -> Drawn<DB> {
    let band = study.excitation.band;
    let q0 = study.excitation.road_amplitude;
    let freqs = band.log_grid(POINTS);
    let road: Vec<Vec<(f64, f64)>> =
        curves.iter().map(|c| road_curve(c.params, dof, q0, &freqs)).collect();
    let drums = study.excitation.drums.len();
    let panels = root.split_evenly((1, 1 + drums));
    let road_max = road.iter().flatten().map(|p| p.1).fold(0.0, f64::max);
    for (k, area) in panels.iter().enumerate() {
        let (title, hi, points): (String, f64, Vec<Option<(f64, f64)>>) = if k == 0 {
            (
                format!("{}, road only ({} m)", dof_title(dof), short(q0)),
                band.hi_hz,
                vec![None; curves.len()],
            )
        } else {
            let d = k - 1;
            let p = study.excitation.drums[d];
            (
                format!(
                    "{}, road + drum at {} Hz ({} mm)",
                    dof_title(dof),
                    short(p.freq_hz),
                    short(p.amplitude * 1e3)
                ),
                (p.freq_hz * 1.4).max(band.hi_hz),
                curves.iter().map(|c| drum_point(c.params, dof, study, d)).collect(),
            )
        };
        // Log scale, five decades: the drum's response is orders of magnitude below
        // the road's resonant peaks and would vanish on a linear scale.
        let y_max = points.iter().flatten().map(|p| p.1).fold(road_max, f64::max).max(1e-12) * 2.0;
        let y_min =
            (y_max * 1e-5).min(points.iter().flatten().map(|p| p.1 / 3.0).fold(y_max, f64::min));
        let clamp = |(f, a): (f64, f64)| (f, a.max(y_min));
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d((band.lo_hz..hi).log_scale(), (y_min..y_max).log_scale())?;
        frequency_mesh(&mut chart, &dof_axis(dof))?;
        for (j, (c, r)) in curves.iter().zip(&road).enumerate() {
            let col = colour(j);
            labelled_line(&mut chart, r.iter().copied().map(clamp), col, &c.label)?;
            if let Some((f, a)) = points[j] {
                chart.draw_series(LineSeries::new(
                    [(f, y_min), clamp((f, a))],
                    col.stroke_width(2),
                ))?;
                chart.draw_series([Circle::new(clamp((f, a)), 5, col.filled())])?;
            }
        }
        if k > 0 {
            let f = study.excitation.drums[k - 1].freq_hz;
            let top = points.iter().flatten().map(|p| p.1).fold(y_min, f64::max);
            chart.draw_series([Text::new("drum", (f / 1.5, top * 4.0), ("sans-serif", 14))])?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
    }
    Ok(())
}

/// |H| of the drum input for the seat (m/m) and the cab pitch (rad/m), 0.1 to 60 Hz.
fn transmissibility<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    study: &Study,
    curves: &[Curve],
) -> Drawn<DB> {
    let lo = study.excitation.band.lo_hz.min(0.1);
    let band = Band { lo_hz: lo, hi_hz: DRUM_CURVE_MAX_HZ };
    let freqs = band.log_grid(POINTS);
    let panels = root.split_evenly((1, 2));
    for (area, dof, unit) in
        [(&panels[0], Dof::Seat, "(m/m)"), (&panels[1], Dof::CabPitch, "(rad/m)")]
    {
        let data: Vec<Vec<(f64, f64)>> = curves
            .iter()
            .map(|c| {
                let Ok(model) = Model::new(c.params) else { return Vec::new() };
                frf(&model, Input::Drum, &freqs)
                    .iter()
                    .map(|p| (p.freq_hz, p.h[dof.index()].norm()))
                    .collect()
            })
            .collect();
        let pos = data.iter().flatten().map(|p| p.1).filter(|v| *v > 0.0);
        let y_lo = pos.clone().fold(f64::INFINITY, f64::min).max(1e-12) / 2.0;
        let y_hi = pos.fold(0.0, f64::max).max(y_lo * 10.0) * 2.0;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("Drum transmissibility to the {}", dof_title(dof).to_lowercase()),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((lo..DRUM_CURVE_MAX_HZ).log_scale(), (y_lo..y_hi).log_scale())?;
        frequency_mesh(&mut chart, &format!("|{} / drum displacement| {unit}", dof_title(dof)))?;
        for (j, (c, r)) in curves.iter().zip(&data).enumerate() {
            let col = colour(j);
            labelled_line(&mut chart, r.iter().copied(), col, &c.label)?;
        }
        drum_markers(&mut chart, study, y_lo, y_hi, |d| y_hi / 1.5 / 3f64.powi(d as i32))?;
        legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
    }
    Ok(())
}

/// A dashed vertical line at every drum operating point from `y_lo` to `y_hi`, its
/// frequency written at height `label_y(d)`.
fn drum_markers<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    study: &Study,
    y_lo: f64,
    y_hi: f64,
    label_y: impl Fn(usize) -> f64,
) -> Drawn<DB> {
    for (d, p) in study.excitation.drums.iter().enumerate() {
        // Labels stacked downwards so that neighbouring operating points stay legible.
        marker(chart, p.freq_hz, (y_lo, y_hi), format!("{} Hz", short(p.freq_hz)), label_y(d))?;
    }
    Ok(())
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

/// The cab mounts' dynamic stiffness `|kappa(w)|` (N/m) and loss factor
/// `Im kappa / Re kappa` (docs/model.md section 11), 0.1 to 60 Hz: mount 1 solid,
/// mount 2 dashed where it differs.
fn mount_stiffness<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    study: &Study,
    curves: &[Curve],
) -> Drawn<DB> {
    let band = Band { lo_hz: 0.1, hi_hz: DRUM_CURVE_MAX_HZ };
    let freqs = band.log_grid(POINTS);
    // Per curve, per mount (1, 2): kappa over the grid.
    let kappas: Vec<[Vec<(f64, C64)>; 2]> = curves
        .iter()
        .map(|c| {
            let Ok(model) = Model::new(c.params) else { return [Vec::new(), Vec::new()] };
            [1, 2].map(|e| {
                let el = model.elements[e];
                freqs.iter().map(|&f| (f, el.kappa(omega(f)).0)).collect()
            })
        })
        .collect();
    let panels = root.split_evenly((1, 2));
    let magnitude = |z: C64| z.norm();
    let loss = |z: C64| z.im / z.re;
    let all = |f: &dyn Fn(C64) -> f64| {
        kappas
            .iter()
            .flatten()
            .flatten()
            .map(|(_, z)| f(*z))
            .filter(|v| v.is_finite())
            .collect::<Vec<_>>()
    };
    let mags = all(&magnitude);
    let y_lo =
        mags.iter().copied().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min).max(1.0) / 1.5;
    let y_hi = mags.iter().copied().fold(0.0, f64::max).max(y_lo * 10.0) * 1.5;
    let mut chart = ChartBuilder::on(&panels[0])
        .caption("Cab mounts: dynamic stiffness |κ|", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((0.1..DRUM_CURVE_MAX_HZ).log_scale(), (y_lo..y_hi).log_scale())?;
    frequency_mesh(&mut chart, "|κ| (N/m)")?;
    mount_lines(&mut chart, curves, &kappas, magnitude)?;
    drum_markers(&mut chart, study, y_lo, y_hi, |d| y_hi / 1.2 / 1.6f64.powi(d as i32))?;
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;

    let losses = all(&loss);
    let l_hi = losses.iter().copied().fold(0.0, f64::max).max(0.01) * 1.1;
    let mut chart = ChartBuilder::on(&panels[1])
        .caption("Cab mounts: loss factor Im κ / Re κ", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((0.1..DRUM_CURVE_MAX_HZ).log_scale(), 0.0..l_hi)?;
    chart
        .configure_mesh()
        .x_desc("Frequency (Hz)")
        .y_desc("loss factor (-)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    mount_lines(&mut chart, curves, &kappas, loss)?;
    drum_markers(&mut chart, study, 0.0, l_hi, |d| l_hi * (0.95 - 0.06 * d as f64))?;
    Ok(())
}

/// `f` of each curve's mount 1 `kappas` as a labelled line, and of mount 2 dashed where
/// it differs from mount 1.
fn mount_lines<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, Y>>,
    curves: &[Curve],
    kappas: &[[Vec<(f64, C64)>; 2]],
    f: impl Fn(C64) -> f64,
) -> Drawn<DB> {
    for (j, (c, k)) in curves.iter().zip(kappas).enumerate() {
        let col = colour(j);
        labelled_line(chart, k[0].iter().map(|(x, z)| (*x, f(*z))), col, &c.label)?;
        if k[0].iter().zip(&k[1]).any(|(a, b)| (a.1 - b.1).norm() > 1e-12 * a.1.norm()) {
            let dashed = k[1].iter().map(|(x, z)| (*x, f(*z)));
            chart.draw_series(DashedLineSeries::new(dashed, 8, 4, col.stroke_width(2)))?;
        }
    }
    Ok(())
}

/// The positions of axes `a` and `b` of `study`, checked to be two different axes of
/// two or more values each: what a heat map over them needs.
pub fn heat_map_axes(study: &Study, a: &str, b: &str) -> Result<(usize, usize)> {
    if study.sampling.is_some() || study.axes.iter().filter(|a| a.values.len() > 1).count() < 2 {
        bail!("--axes {a},{b}: a heat map needs a grid of two or more axes");
    }
    let names: Vec<&str> = study.axes.iter().map(|x| x.name.as_str()).collect();
    let pick = |n: &str| {
        let k = names
            .iter()
            .position(|x| *x == n)
            .ok_or_else(|| anyhow!("--axes: no axis `{n}`; the axes are {}", names.join(", ")))?;
        if study.axes[k].values.len() < 2 {
            bail!("--axes: axis `{n}` has one value; a heat map needs two or more");
        }
        Ok(k)
    };
    if a == b {
        bail!("--axes {a},{b}: name two different axes");
    }
    Ok((pick(a)?, pick(b)?))
}

/// The ranking metric over two axes of a grid, the others at the best configuration.
struct HeatMap {
    column: String,
    axes: (usize, usize),
    /// (value of axis a, value of axis b, metric, feasible), for the slice through the
    /// best.
    cells: Vec<(f64, f64, Option<f64>, bool)>,
    best: (f64, f64, f64),
    /// Whether the best is the best feasible (the study has bounds, and some
    /// configuration meets them).
    feasible_best: bool,
    fixed: Vec<(String, f64)>,
}

impl HeatMap {
    fn load(
        dir: &Path,
        study: &Study,
        column: String,
        named: Option<(&str, &str)>,
    ) -> Result<Self> {
        let names: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
        let mut select = names.clone();
        select.extend([column.clone(), FEASIBLE.to_owned()]);
        let df = read_configs(dir, Some(&select))?;
        let floats = |name: &str| -> Result<Vec<Option<f64>>> {
            let c = df.column(name)?.f64()?;
            Ok((0..c.len()).map(|i| c.get(i)).collect())
        };
        let axis_values: Vec<Vec<f64>> = names
            .iter()
            .map(|n| Ok(floats(n)?.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect()))
            .collect::<Result<_>>()?;
        let metric = floats(&column)?;
        let fe = df.column(FEASIBLE)?.bool()?;
        let feasible: Vec<bool> = (0..fe.len()).map(|i| fe.get(i).unwrap_or(false)).collect();
        let better = |a: f64, b: f64| if study.rank.order == Order::Asc { a < b } else { a > b };
        // The best feasible configuration, or the best of all when none is.
        let any_feasible = feasible.iter().any(|&f| f);
        let best = metric
            .iter()
            .enumerate()
            .filter(|&(i, _)| feasible[i] || !any_feasible)
            .filter_map(|(i, v)| v.map(|v| (i, v)))
            .reduce(|x, y| if better(y.1, x.1) { y } else { x })
            .ok_or_else(|| anyhow!("no configuration has a value of {column}"))?;
        let axes = match named {
            Some((a, b)) => heat_map_axes(study, a, b)?,
            None => {
                // The spread of the metric's mean over each value of an axis (its main
                // effect): the two largest matter most.
                let mut effect: Vec<(usize, f64)> = (0..names.len())
                    .filter(|&k| study.axes[k].values.len() > 1)
                    .map(|k| {
                        let means: Vec<f64> = study.axes[k]
                            .values
                            .iter()
                            .map(|&v| {
                                let (s, n) = axis_values[k]
                                    .iter()
                                    .zip(&metric)
                                    .filter(|(x, m)| {
                                        (*x - v).abs() <= 1e-12 * v.abs() && m.is_some()
                                    })
                                    .fold((0.0, 0usize), |(s, n), (_, m)| {
                                        (s + m.unwrap_or(0.0), n + 1)
                                    });
                                if n > 0 { s / n as f64 } else { f64::NAN }
                            })
                            .filter(|m| m.is_finite())
                            .collect();
                        let (lo, hi) = extent(means);
                        (k, hi - lo)
                    })
                    .collect();
                effect.sort_by(|x, y| y.1.total_cmp(&x.1));
                (effect[0].0, effect[1].0)
            }
        };
        let on_slice = |i: usize| {
            (0..names.len()).all(|k| {
                k == axes.0
                    || k == axes.1
                    || axis_values[k][i].to_bits() == axis_values[k][best.0].to_bits()
            })
        };
        let cells = (0..metric.len())
            .filter(|&i| on_slice(i))
            .map(|i| (axis_values[axes.0][i], axis_values[axes.1][i], metric[i], feasible[i]))
            .collect();
        let fixed = (0..names.len())
            .filter(|&k| k != axes.0 && k != axes.1)
            .map(|k| (names[k].clone(), axis_values[k][best.0]))
            .collect();
        let best = (axis_values[axes.0][best.0], axis_values[axes.1][best.0], best.1);
        let feasible_best = any_feasible && !study.constraints.is_empty();
        Ok(Self { column, axes, cells, best, feasible_best, fixed })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, study: &Study) -> Drawn<DB> {
        let (a, b) = (&study.axes[self.axes.0], &study.axes[self.axes.1]);
        let edges = |values: &[f64]| -> Vec<f64> {
            let mut v = values.to_vec();
            v.sort_by(f64::total_cmp);
            let mut e = Vec::with_capacity(v.len() + 1);
            e.push(v[0] - (v[1] - v[0]) / 2.0);
            e.extend(v.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            e.push(v[v.len() - 1] + (v[v.len() - 1] - v[v.len() - 2]) / 2.0);
            e
        };
        let (ea, eb) = (edges(&a.values), edges(&b.values));
        let cell = |e: &[f64], x: f64| e.windows(2).position(|w| x >= w[0] && x <= w[1]);
        let (lo, hi) = extent(self.cells.iter().filter_map(|c| c.2));
        let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 130);
        let mut caption = format!("{} ({})", self.column, study.rank.by.unit());
        if !self.fixed.is_empty() {
            let f: Vec<String> =
                self.fixed.iter().map(|(n, v)| format!("{n} = {}", short(*v))).collect();
            caption.push_str(&format!(", at {}", f.join(", ")));
        }
        let mut chart = ChartBuilder::on(&main)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(ea[0]..ea[ea.len() - 1], eb[0]..eb[eb.len() - 1])?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(a.name.as_str())
            .y_desc(b.name.as_str())
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let shade = |v: f64| {
            let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
            ViridisRGB::get_color(t)
        };
        chart.draw_series(self.cells.iter().filter_map(|&(x, y, v, _)| {
            let (i, j) = (cell(&ea, x)?, cell(&eb, y)?);
            let style = match v {
                Some(v) => shade(v).filled(),
                None => RGBColor(200, 200, 200).filled(),
            };
            Some(Rectangle::new([(ea[i], eb[j]), (ea[i + 1], eb[j + 1])], style))
        }))?;
        // Infeasible cells (outside the study's bounds): faded and struck through.
        let struck: Vec<(usize, usize)> = self
            .cells
            .iter()
            .filter(|c| !c.3)
            .filter_map(|&(x, y, _, _)| Some((cell(&ea, x)?, cell(&eb, y)?)))
            .collect();
        chart.draw_series(struck.iter().map(|&(i, j)| {
            Rectangle::new([(ea[i], eb[j]), (ea[i + 1], eb[j + 1])], WHITE.mix(0.55).filled())
        }))?;
        let stroke = BLACK.mix(0.55).stroke_width(1);
        let drawn = chart.draw_series(struck.iter().map(|&(i, j)| {
            PathElement::new(vec![(ea[i], eb[j]), (ea[i + 1], eb[j + 1])], stroke)
        }))?;
        if !struck.is_empty() {
            drawn.label("infeasible (outside [constraints])").legend(move |(x, y)| {
                PathElement::new(vec![(x, y + 6), (x + 20, y - 6)], BLACK.mix(0.55).stroke_width(1))
            });
        }
        let (bx, by, bv) = self.best;
        let what = if self.feasible_best { "best feasible" } else { "best" };
        chart
            .draw_series([Cross::new((bx, by), 9, RED.stroke_width(3))])?
            .label(format!("{what}: {} = {bv:.4}", self.column))
            .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(3)));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        // Colour bar.
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(57)
            .margin_right(10)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo..hi.max(lo + f64::EPSILON))?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 13))
            .draw()?;
        let steps = 100;
        scale.draw_series((0..steps).map(|k| {
            let (y0, y1) = (
                lo + (hi - lo) * k as f64 / steps as f64,
                lo + (hi - lo) * (k + 1) as f64 / steps as f64,
            );
            Rectangle::new([(0.0, y0), (1.0, y1)], shade((y0 + y1) / 2.0).filled())
        }))?;
        Ok(())
    }
}
