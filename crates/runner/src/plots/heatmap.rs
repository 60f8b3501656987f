//! A ranking metric over two axes of a grid ([`Figure::HeatMap`], one per ranking),
//! the other axes at the best configuration's values, the best feasible marked (or
//! "no feasible configuration" said), the cells outside the bounds hatched, and on
//! an exposure the contours of the action and limit values.
//!
//! A slice of fewer than [`RASTER_FROM`] cells draws each cell as a rectangle; a
//! larger one draws them as one image ([`Raster`]) of the plotting area's pixels,
//! each pixel the colour of the cell under its centre (hatched where the cell is
//! infeasible), embedded in the SVG as a PNG: the file's size is then bounded by the
//! figure's pixels, not the grid's cells. The axes, labels, contours, best mark,
//! colour bar and legend stay vector.
//!
//! [`Figure::HeatMap`]: results::figures::Figure::HeatMap

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::{FEASIBLE, rankings};
use results::store::read_configs;
use study_spec::{Order, Study};

use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE};

use super::legend::{Legend, Swatch};
use super::raster::{PLACEHOLDER, Raster};
use super::{Drawn, Sources, axis, axis_label, column_label, extent, short};

/// Slices of this many cells or more are drawn as one image ([`Raster`]), fewer as
/// a rectangle per cell. A vector cell costs about 100 bytes of SVG, an infeasible
/// one about 400 with its hatching: up to ~400 kB below this; the image costs what
/// its pixels compress to, whatever the number of cells (a 201 x 201 grid's: see
/// docs/benchmarks.md).
pub const RASTER_FROM: usize = 1024;

/// An infeasible cell's pixels are hatched along the diagonals `x + y = k HATCH`
/// (pixels), as the rectangles' hatching runs from their lower left to upper right.
const HATCH: i32 = 6;

/// What the hatching darkens a cell's colour by, as the rectangles' black lines of
/// opacity 0.45 do.
const HATCH_SHADE: f64 = 0.45;

/// Whether `study` gets heat maps: a grid of two or more axes of two or more values.
pub fn applies(study: &Study) -> bool {
    study.sampling.is_none() && study.axes.iter().filter(|a| a.values.len() > 1).count() >= 2
}

/// The heat map of each ranking's metric; `named`: its two axes (default: the two
/// that matter most).
pub fn load(src: &Sources<'_>, named: Option<(&str, &str)>) -> Result<Vec<HeatMap>> {
    rankings(src.study).into_iter().map(|r| HeatMap::load(src, r.metric_column, named)).collect()
}

/// The positions of axes `a` and `b` of `study`, checked to be two different axes of
/// two or more values each: what a heat map over them needs.
pub fn heat_map_axes(study: &Study, a: &str, b: &str) -> Result<(usize, usize)> {
    let refuse = |why: String| Error::HeatMapAxes { a: a.to_owned(), b: b.to_owned(), why };
    if study.sampling.is_some() || study.axes.iter().filter(|a| a.values.len() > 1).count() < 2 {
        return Err(refuse("a heat map needs a grid of two or more axes".to_owned()));
    }
    let names: Vec<&str> = study.axes.iter().map(|x| x.name.as_str()).collect();
    let pick = |n: &str| {
        let k = names
            .iter()
            .position(|x| *x == n)
            .ok_or_else(|| refuse(format!("no axis `{n}`; the axes are {}", names.join(", "))))?;
        if study.axes[k].values.len() < 2 {
            return Err(refuse(format!("axis `{n}` has one value; a heat map needs two or more")));
        }
        Ok(k)
    };
    if a == b {
        return Err(refuse("name two different axes".to_owned()));
    }
    Ok((pick(a)?, pick(b)?))
}

/// The ranking metric over two axes of a grid, the others at the best configuration.
pub struct HeatMap {
    /// The metric column.
    pub column: String,
    /// The two axes drawn (x, y).
    xy: (study_spec::Axis, study_spec::Axis),
    /// The metric's unit.
    unit: &'static str,
    /// (value of axis a, value of axis b, metric, feasible), for the slice through the
    /// best.
    cells: Vec<(f64, f64, Option<f64>, bool)>,
    best: (f64, f64, f64),
    /// Whether the study has bounds.
    bounded: bool,
    /// Whether some configuration meets them.
    any_feasible: bool,
    fixed: Vec<(String, f64)>,
    /// The axes' labels (x, y) and the metric's.
    labels: (String, String, String),
    /// Whether the metric is a daily exposure (its contours at the action and limit
    /// values drawn).
    exposure: bool,
    legend: Legend,
    /// The image of the cells drawn on the SVG, until it replaces its placeholder
    /// ([`super::Drawing::finish_svg`]).
    image: std::cell::RefCell<Option<Raster>>,
}

/// The backend a heat map is drawn on: its cells' image, when it has one, is copied
/// into a bitmap, or stands as a placeholder in an SVG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Svg,
    Bitmap,
}

/// The figure's width, pixels.
const WIDTH: u32 = 900;

impl HeatMap {
    fn load(src: &Sources<'_>, column: String, named: Option<(&str, &str)>) -> Result<Self> {
        let (dir, study) = (src.dir, src.study);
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
            .ok_or_else(|| {
                Error::NothingToDraw(format!("no configuration has a value of {column}"))
            })?;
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
        let cells: Vec<(f64, f64, Option<f64>, bool)> = (0..metric.len())
            .filter(|&i| on_slice(i))
            .map(|i| (axis_values[axes.0][i], axis_values[axes.1][i], metric[i], feasible[i]))
            .collect();
        let fixed = (0..names.len())
            .filter(|&k| k != axes.0 && k != axes.1)
            .map(|k| (names[k].clone(), axis_values[k][best.0]))
            .collect();
        let best = (axis_values[axes.0][best.0], axis_values[axes.1][best.0], best.1);
        let bounded = !study.constraints.is_empty();
        let xy = (study.axes[axes.0].clone(), study.axes[axes.1].clone());
        let unit = study.metric_unit(study.rank.by);
        let labels = (axis_label(&xy.0), axis_label(&xy.1), column_label(study, &column));
        let exposure = study.is_exposure(study.rank.by);
        let mut entries = Vec::new();
        if bounded && any_feasible {
            let what = format!("best feasible: {} = {}", column, short(best.2));
            entries.push((Swatch::Cross(RED), what));
        } else if bounded {
            entries.push((
                Swatch::Struck,
                "no feasible configuration: every cell outside [constraints] (the nearest misses are in the report)".to_owned(),
            ));
        } else {
            entries.push((Swatch::Cross(RED), format!("best: {} = {}", column, short(best.2))));
        }
        let infeasible = cells.iter().any(|c| !c.3);
        if bounded && any_feasible && infeasible {
            entries.push((Swatch::Struck, "infeasible (outside [constraints])".to_owned()));
        }
        // A contour where the slice has values on both sides of it.
        let (lo, hi) = extent(cells.iter().filter_map(|c| c.2));
        if exposure && (lo..=hi).contains(&ACTION_VALUE) {
            entries.push((Swatch::Line(BLACK, 3), format!("{column} = 0.5 m/s² (action value)")));
        }
        if exposure && (lo..=hi).contains(&LIMIT_VALUE) {
            entries.push((Swatch::Dashed(BLACK, 3), format!("{column} = 1.15 m/s² (limit value)")));
        }
        let legend = Legend::new(None, entries, WIDTH);
        Ok(Self {
            column,
            xy,
            unit,
            cells,
            best,
            bounded,
            any_feasible,
            fixed,
            labels,
            exposure,
            legend,
            image: std::cell::RefCell::new(None),
        })
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH, 660 + self.legend.height())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, target: Target) -> Drawn<DB> {
        let (a, b) = (&self.xy.0, &self.xy.1);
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
        let root = self.legend.below(root)?;
        let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 150);
        let mut caption = format!("{} ({})", self.column, self.unit.replace("^2", "²"));
        if !self.fixed.is_empty() {
            let f: Vec<String> =
                self.fixed.iter().map(|(n, v)| format!("{n} = {}", short(*v))).collect();
            let whose =
                if self.bounded && !self.any_feasible { "the lowest's" } else { "the best's" };
            caption.push_str(&format!(", at {} ({whose})", f.join(", ")));
        }
        if self.bounded && !self.any_feasible {
            caption.push_str(": no feasible configuration");
        }
        let mut chart = ChartBuilder::on(&main)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(
                axis(ea[0], ea[ea.len() - 1], false).map(|(a, b)| a..b)?,
                axis(eb[0], eb[eb.len() - 1], false).map(|(a, b)| a..b)?,
            )?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.labels.0.as_str())
            .y_desc(self.labels.1.as_str())
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let shade = |v: f64| {
            let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
            ViridisRGB::get_color(t)
        };
        if self.cells.len() >= RASTER_FROM {
            let image = self.raster(|x, y| chart.backend_coord(&(x, y)), &ea, &eb, &shade);
            match target {
                Target::Bitmap => image.blit(&main)?,
                Target::Svg => {
                    let base = main.get_base_pixel();
                    let (x, y) = (image.at.0 - base.0, image.at.1 - base.1);
                    let (w, h) = (image.size.0 as i32, image.size.1 as i32);
                    main.draw(&Rectangle::new([(x, y), (x + w, y + h)], PLACEHOLDER.filled()))?;
                    *self.image.borrow_mut() = Some(image);
                }
            }
        } else {
            chart.draw_series(self.cells.iter().filter_map(|&(x, y, v, _)| {
                let (i, j) = (cell(&ea, x)?, cell(&eb, y)?);
                let style = match v {
                    Some(v) => shade(v).filled(),
                    None => RGBColor(200, 200, 200).filled(),
                };
                Some(Rectangle::new([(ea[i], eb[j]), (ea[i + 1], eb[j + 1])], style))
            }))?;
            // Infeasible cells (outside the study's bounds): their colour kept, hatched.
            let struck: Vec<(usize, usize)> = self
                .cells
                .iter()
                .filter(|c| self.bounded && !c.3)
                .filter_map(|&(x, y, _, _)| Some((cell(&ea, x)?, cell(&eb, y)?)))
                .collect();
            let stroke = BLACK.mix(0.45).stroke_width(1);
            for &(i, j) in &struck {
                let (x0, x1, y0, y1) = (ea[i], ea[i + 1], eb[j], eb[j + 1]);
                // Three diagonals, from corner to corner and halfway either side.
                let hatch = [
                    [(x0, y0), (x1, y1)],
                    [(x0, (y0 + y1) / 2.0), ((x0 + x1) / 2.0, y1)],
                    [((x0 + x1) / 2.0, y0), (x1, (y0 + y1) / 2.0)],
                ];
                chart.draw_series(hatch.map(|h| PathElement::new(h.to_vec(), stroke)))?;
            }
        }
        if self.exposure {
            for (v, dashed) in [(ACTION_VALUE, false), (LIMIT_VALUE, true)] {
                for line in chain(&self.contour(v)) {
                    let style = BLACK.stroke_width(3);
                    if dashed {
                        chart.draw_series(DashedLineSeries::new(line, 10, 6, style))?;
                    } else {
                        chart.draw_series(LineSeries::new(line, style))?;
                    }
                }
            }
        }
        let (bx, by, _) = self.best;
        if !self.bounded || self.any_feasible {
            chart.draw_series([Cross::new((bx, by), 9, RED.stroke_width(3))])?;
        }
        // Colour bar.
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(57)
            .margin_right(10)
            .y_label_area_size(90)
            .build_cartesian_2d(
                0.0..1.0,
                axis(lo, hi.max(lo + lo.abs() * 1e-9 + f64::MIN_POSITIVE), false)
                    .map(|(a, b)| a..b)?,
            )?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(self.labels.2.as_str())
            .y_label_formatter(&|v| short(*v))
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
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

impl HeatMap {
    /// The contour of the metric at `level` over the grid of cell centres
    /// ([`contour`]).
    fn contour(&self, level: f64) -> Vec<[(f64, f64); 2]> {
        let (mut xs, mut ys) = (self.xy.0.values.clone(), self.xy.1.values.clone());
        xs.sort_by(f64::total_cmp);
        ys.sort_by(f64::total_cmp);
        // The cells by their centre's bits: one look-up per corner, not a search.
        let values: std::collections::HashMap<(u64, u64), Option<f64>> =
            self.cells.iter().rev().map(|c| ((c.0.to_bits(), c.1.to_bits()), c.2)).collect();
        let at = |x: f64, y: f64| values.get(&(x.to_bits(), y.to_bits())).copied().flatten();
        contour(&xs, &ys, at, level)
    }

    /// The cells as an image of the plotting area: `pixel(x, y)` places a point of
    /// the chart in the figure's pixels, `ea` and `eb` are the cells' edges along x
    /// and y, `shade` a value's colour. Each pixel takes the colour of the cell its
    /// column and row fall in, as a cell's rectangle covers the pixels from its lower
    /// edge's to its upper edge's (a cell narrower than a pixel has none); a cell
    /// without a value is grey, a place without a cell white, and the pixels of an
    /// infeasible cell on every [`HATCH`]-th diagonal darkened by [`HATCH_SHADE`].
    fn raster(
        &self,
        pixel: impl Fn(f64, f64) -> (i32, i32),
        ea: &[f64],
        eb: &[f64],
        shade: &dyn Fn(f64) -> RGBColor,
    ) -> Raster {
        let (na, nb) = (ea.len() - 1, eb.len() - 1);
        let px: Vec<i32> = ea.iter().map(|&x| pixel(x, eb[0]).0).collect();
        let py: Vec<i32> = eb.iter().map(|&y| pixel(ea[0], y).1).collect();
        let cell = |e: &[f64], v: f64| e.windows(2).position(|w| v >= w[0] && v <= w[1]);
        // Each cell's colour and whether it is hatched, by its place in the grid.
        let mut grid: Vec<Option<([u8; 3], bool)>> = vec![None; na * nb];
        for &(x, y, v, feasible) in &self.cells {
            let (Some(i), Some(j)) = (cell(ea, x), cell(eb, y)) else { continue };
            let RGBColor(r, g, b) = v.map_or(RGBColor(200, 200, 200), shade);
            grid[j * na + i] = Some(([r, g, b], self.bounded && !feasible));
        }
        // The cell of each column (left to right) and row (top to bottom): the
        // columns from the first edge's pixel to the last's, y downwards from the
        // last edge's.
        let columns: Vec<usize> =
            (px[0]..px[na]).map(|x| px[1..na].iter().take_while(|&&e| e <= x).count()).collect();
        let rows: Vec<usize> = (py[nb]..py[0])
            .map(|y| nb - 1 - py[1..nb].iter().rev().take_while(|&&e| e <= y).count())
            .collect();
        let mut rgb = Vec::with_capacity(3 * columns.len() * rows.len());
        for (r, &j) in rows.iter().enumerate() {
            for (c, &i) in columns.iter().enumerate() {
                let colour = match grid[j * na + i] {
                    None => [255; 3],
                    Some((colour, true))
                        if (px[0] + c as i32 + py[nb] + r as i32).rem_euclid(HATCH) == 0 =>
                    {
                        colour.map(|v| (f64::from(v) * (1.0 - HATCH_SHADE)).round() as u8)
                    }
                    Some((colour, _)) => colour,
                };
                rgb.extend_from_slice(&colour);
            }
        }
        let size = (columns.len() as u32, rows.len() as u32);
        Raster { at: (px[0], py[nb]), size, rgb }
    }
}

impl super::Drawing for HeatMap {
    fn size(&self) -> (u32, u32) {
        HeatMap::size(self)
    }
    fn svg<'b>(&self, root: &DrawingArea<SVGBackend<'b>, Shift>) -> Drawn<SVGBackend<'b>> {
        root.fill(&WHITE)?;
        self.draw(root, Target::Svg)
    }
    fn png<'b>(
        &self,
        root: &DrawingArea<super::png::Png<'b>, Shift>,
    ) -> Drawn<super::png::Png<'b>> {
        root.fill(&WHITE)?;
        self.draw(root, Target::Bitmap)
    }
    /// The cells' image in place of its placeholder, when the cells were drawn as one.
    fn finish_svg(&self, svg: String) -> Result<String> {
        match self.image.take() {
            Some(image) => image.replace_in(&svg),
            None => Ok(svg),
        }
    }
}

/// `segments` joined end to end into polylines: segments that share an end, bit for
/// bit, are one line (a closed contour ends where it starts), so that a dashed
/// line's pattern runs on along the contour rather than starting again in every
/// square (on a fine grid a square is a few pixels, shorter than a dash). A segment
/// of no length (a square touching the level at a corner only) draws nothing and is
/// left out.
fn chain(segments: &[[(f64, f64); 2]]) -> Vec<Vec<(f64, f64)>> {
    let key = |p: (f64, f64)| (p.0.to_bits(), p.1.to_bits());
    let segments: Vec<[(f64, f64); 2]> =
        segments.iter().copied().filter(|s| key(s[0]) != key(s[1])).collect();
    let mut ends: std::collections::HashMap<(u64, u64), Vec<usize>> = Default::default();
    for (k, s) in segments.iter().enumerate() {
        for &p in s {
            ends.entry(key(p)).or_default().push(k);
        }
    }
    let mut used = vec![false; segments.len()];
    let mut out = Vec::new();
    for first in 0..segments.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut line: std::collections::VecDeque<(f64, f64)> = segments[first].into();
        // On from its last point, then back from its first.
        for forward in [true, false] {
            loop {
                let end = if forward { line.back() } else { line.front() };
                let end = *end.expect("a line has points");
                let next = ends.get(&key(end)).and_then(|ks| ks.iter().find(|&&k| !used[k]));
                let Some(&k) = next else { break };
                used[k] = true;
                let s = segments[k];
                let other = if key(s[0]) == key(end) { s[1] } else { s[0] };
                if forward {
                    line.push_back(other);
                } else {
                    line.push_front(other);
                }
            }
        }
        out.push(line.into());
    }
    out
}

/// The contour at `level` of a field `at(x, y)` known on the grid `xs` x `ys` (both
/// increasing), by marching squares: each square of four valued points crossed
/// linearly on its edges; a saddle resolved by the mean of its corners. Segments in
/// the field's coordinates.
fn contour(
    xs: &[f64],
    ys: &[f64],
    at: impl Fn(f64, f64) -> Option<f64>,
    level: f64,
) -> Vec<[(f64, f64); 2]> {
    let mut out = Vec::new();
    for i in 0..xs.len().saturating_sub(1) {
        for j in 0..ys.len().saturating_sub(1) {
            let corners =
                [(xs[i], ys[j]), (xs[i + 1], ys[j]), (xs[i + 1], ys[j + 1]), (xs[i], ys[j + 1])];
            let Some(v) = corners.iter().map(|&(x, y)| at(x, y)).collect::<Option<Vec<f64>>>()
            else {
                continue;
            };
            // Where the level crosses each edge of the square, in order round it.
            // Each edge taken from its lower corner to its upper (edges 2 and 3 against
            // the way round), as the square beside it takes it: a crossing is the same
            // point, bit for bit, from both squares ([`chain`] joins them there).
            let crossings: Vec<(f64, f64)> = (0..4)
                .filter_map(|e| {
                    let (a, b) = if e < 2 { (e, e + 1) } else { ((e + 1) % 4, e) };
                    if (v[a] < level) == (v[b] < level) {
                        return None;
                    }
                    let t = (level - v[a]) / (v[b] - v[a]);
                    let (p, q) = (corners[a], corners[b]);
                    // A corner at the level is the crossing itself, bit for bit, for
                    // every edge that ends there (`p + 1 (q - p)` need not be `q`);
                    // `t` is at most 1, `level` lying between the corners' values.
                    if t >= 1.0 {
                        return Some(q);
                    }
                    Some((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)))
                })
                .collect();
            match crossings.len() {
                2 => out.push([crossings[0], crossings[1]]),
                4 => {
                    let mean = v.iter().sum::<f64>() / 4.0;
                    if (mean < level) == (v[0] < level) {
                        // Corners 0 and 2 joined through the centre: 1 and 3 cut off.
                        out.push([crossings[0], crossings[1]]);
                        out.push([crossings[2], crossings[3]]);
                    } else {
                        out.push([crossings[0], crossings[3]]);
                        out.push([crossings[1], crossings[2]]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a field linear in each square the contour is exact: every end of every
    /// segment of `x + 2 y = 2.5` on an uneven grid satisfies it to 1e-12, and each
    /// square the line crosses gives one segment.
    #[test]
    fn the_contour_of_a_plane_lies_on_its_line() {
        let (xs, ys) = ([0.0, 0.5, 1.5, 3.0], [0.0, 0.4, 1.0, 2.0]);
        let segments = contour(&xs, &ys, |x, y| Some(x + 2.0 * y), 2.5);
        assert!(!segments.is_empty());
        for s in &segments {
            for (x, y) in s {
                assert!((x + 2.0 * y - 2.5).abs() < 1e-12, "({x}, {y})");
            }
        }
        // The squares the line crosses: those whose corners lie on both sides of it.
        let crossed = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let v = [
                    (xs[i], ys[j]),
                    (xs[i + 1], ys[j]),
                    (xs[i + 1], ys[j + 1]),
                    (xs[i], ys[j + 1]),
                ]
                .map(|(x, y)| x + 2.0 * y < 2.5);
                v.iter().any(|&b| b) && v.iter().any(|&b| !b)
            })
            .count();
        assert_eq!(segments.len(), crossed);
        // A square with a corner missing draws nothing.
        assert!(
            contour(&xs, &ys, |x, y| (x < 1.0).then_some(x + 2.0 * y), 2.5)
                .iter()
                .all(|s| s.iter().all(|p| p.0 <= 0.5))
        );
    }

    /// A saddle (corners 1, 0, 1, 0 round the square about a level of 0.5) gives two
    /// segments, each cutting off the corners the centre's mean does not join.
    #[test]
    fn a_saddle_is_split_by_its_mean() {
        let (xs, ys) = ([0.0, 1.0], [0.0, 1.0]);
        // Corners in order (0,0), (1,0), (1,1), (0,1): 1, 0, 1, 0; mean 0.5 >= 0.5
        // joins corners 0 and 2 (the high ones): corners 1 and 3 are cut off.
        let v = |x: f64, y: f64| Some(if (x + y - 1.0).abs() < 0.5 { 0.0 } else { 1.0 });
        let s = contour(&xs, &ys, v, 0.5);
        assert_eq!(s.len(), 2);
        let near = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).abs() + (p.1 - q.1).abs() < 1e-12;
        // Around corner 1 = (1, 0): crossings on edge 0 at (0.5, 0) and edge 1 at (1, 0.5).
        assert!(near(s[0][0], (0.5, 0.0)) && near(s[0][1], (1.0, 0.5)), "{s:?}");
        assert!(near(s[1][0], (0.5, 1.0)) && near(s[1][1], (0.0, 0.5)), "{s:?}");
    }

    /// The contour of a circle on a fine grid is one closed line, every square's
    /// segment in it once; that of a plane across the grid one open line from edge to
    /// edge. (Drawn segment by segment, a dash of 10 pixels never fits a square of a
    /// fine grid, and the limit value's dashed contour would look solid.)
    #[test]
    fn a_contour_is_chained_into_whole_lines() {
        let g: Vec<f64> = (0..41).map(|k| -1.0 + k as f64 / 20.0).collect();
        let circle = contour(&g, &g, |x, y| Some(x * x + y * y), 0.5);
        let lines = chain(&circle);
        assert_eq!(lines.len(), 1, "{} lines", lines.len());
        let line = &lines[0];
        // The circle x^2 + y^2 = 0.5 passes through the grid's points (+-0.5, +-0.5):
        // the squares that touch it there alone give segments of no length, left out.
        let drawn = |segments: &[[(f64, f64); 2]]| {
            let point = |p: (f64, f64)| (p.0.to_bits(), p.1.to_bits());
            segments.iter().filter(|s| point(s[0]) != point(s[1])).count()
        };
        assert!(drawn(&circle) < circle.len(), "the test passes through grid points");
        assert_eq!(line.len(), drawn(&circle) + 1);
        assert_eq!(line[0].0.to_bits(), line[line.len() - 1].0.to_bits(), "closed");
        assert_eq!(line[0].1.to_bits(), line[line.len() - 1].1.to_bits(), "closed");
        // Consecutive points are a segment's two ends: within one square (0.05, to
        // 1e-12 for the rounding of the grid's values).
        let apart = |w: &[(f64, f64)]| (w[0].0 - w[1].0).abs().max((w[0].1 - w[1].1).abs());
        assert!(line.windows(2).all(|w| apart(w) <= 0.05 + 1e-12));
        let plane = contour(&g, &g, |x, y| Some(x + 2.0 * y), 0.3);
        let lines = chain(&plane);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].len(), drawn(&plane) + 1);
        let ends = [lines[0][0], lines[0][drawn(&plane)]];
        // Both ends on the grid's border (|x| or |y| = 1), to 1e-12.
        for (x, y) in ends {
            assert!(((x.abs() - 1.0).abs()).min((y.abs() - 1.0).abs()) < 1e-12, "({x}, {y})");
        }
    }

    /// A heat map of `nx` x `ny` cells over [0.5, 1.5] x [0.5, 1.5], the metric
    /// `x + 2 y` (1.5 to 4.5), the cells of `x > 1` infeasible.
    fn synthetic(nx: usize, ny: usize) -> HeatMap {
        let axis = |name: &str, n: usize| study_spec::Axis {
            name: name.to_owned(),
            values: (0..n).map(|k| 0.5 + k as f64 / (n - 1) as f64).collect(),
            effect: study_spec::Effect::Set(vec![solver_core::Param::ALL[0]]),
            log: false,
        };
        let xy = (axis("a", nx), axis("b", ny));
        let cells: Vec<(f64, f64, Option<f64>, bool)> = xy
            .0
            .values
            .iter()
            .flat_map(|&x| xy.1.values.iter().map(move |&y| (x, y, Some(x + 2.0 * y), x <= 1.0)))
            .collect();
        let entries = vec![
            (Swatch::Cross(RED), "best feasible: m = 1.5".to_owned()),
            (Swatch::Struck, "infeasible (outside [constraints])".to_owned()),
        ];
        HeatMap {
            column: "m".to_owned(),
            xy,
            unit: "m/s^2",
            cells,
            best: (0.5, 0.5, 1.5),
            bounded: true,
            any_feasible: true,
            fixed: Vec::new(),
            labels: ("a".to_owned(), "b".to_owned(), "m (m/s²)".to_owned()),
            exposure: false,
            legend: Legend::new(None, entries, WIDTH),
            image: std::cell::RefCell::new(None),
        }
    }

    /// The `(width, height, pixels)` of PNG `bytes`, RGB.
    fn decode(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width as usize, info.height as usize, buf)
    }

    /// A grid of 64 x 48 = 3072 cells (past [`RASTER_FROM`]; drawn a rectangle and,
    /// for the infeasible half, three hatching lines each, its SVG is 743 kB) is one
    /// image in an SVG of under 100 kB; each cell's pixels are its value's colour
    /// (one pixel in six hatched in an infeasible cell), and the figure's PNG holds the same pixels at
    /// the same place. A grid of 31 x 32 = 992 cells keeps a rectangle per cell.
    #[test]
    fn a_large_grid_is_one_image_of_its_cells() {
        use base64::Engine as _;
        super::super::register_font().unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let map = synthetic(64, 48);
        assert!(map.cells.len() >= RASTER_FROM);
        super::super::write(tmp.path(), "big", &map).unwrap();
        let svg = std::fs::read_to_string(tmp.path().join("big.svg")).unwrap();
        assert!(svg.len() < 100_000, "{} bytes", svg.len());
        assert_eq!(svg.matches("<image ").count(), 1);
        assert!(!svg.contains("#010203"), "the placeholder is replaced");
        // No rectangle per cell: the background, the legend's swatch, the colour bar's
        // 100 steps.
        assert!(svg.matches("<rect").count() < 110, "{} rectangles", svg.matches("<rect").count());
        let attr = |name: &str| -> i64 {
            let at = svg.find("<image ").unwrap();
            let rest = &svg[at..];
            let from = rest.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
            rest[from..from + rest[from..].find('"').unwrap()].parse().unwrap()
        };
        let (x0, y0, w, h) =
            (attr("x"), attr("y"), attr("width") as usize, attr("height") as usize);
        let data = svg.split("base64,").nth(1).unwrap().split('"').next().unwrap();
        let png = base64::engine::general_purpose::STANDARD.decode(data).unwrap();
        let (iw, ih, pixels) = decode(&png);
        assert_eq!((iw, ih), (w, h));
        assert!(w > 500 && h > 400, "the plotting area's pixels: {w} x {h}");
        let pixel = |c: usize, r: usize| -> [u8; 3] {
            let k = 3 * (r * w + c);
            [pixels[k], pixels[k + 1], pixels[k + 2]]
        };
        // The centre of cell (i, j) of the 64 x 48: the image spans the cells' outer
        // edges, so it lies (i + 0.5) / 64 of the width from the left, (j + 0.5) / 48
        // of the height from the bottom. The six pixels of its row from two left of it
        // to three right (inside the cell, some 10 pixels wide) are the viridis shade
        // of x + 2 y over [1.5, 4.5]; in an infeasible cell, the one on a hatching
        // diagonal is that shade darkened by 0.45.
        for (i, j) in [(0, 0), (5, 40), (31, 20), (32, 20), (50, 3), (63, 47)] {
            let (x, y) = (0.5 + i as f64 / 63.0, 0.5 + j as f64 / 47.0);
            let c = ((i as f64 + 0.5) / 64.0 * w as f64) as usize;
            let r = h - 1 - ((j as f64 + 0.5) / 48.0 * h as f64) as usize;
            let RGBColor(red, green, blue) = ViridisRGB::get_color((x + 2.0 * y - 1.5) / 3.0);
            let shade = [red, green, blue];
            let dark = shade.map(|v| (f64::from(v) * (1.0 - HATCH_SHADE)).round() as u8);
            let seen: Vec<[u8; 3]> = (c - 2..=c + 3).map(|c| pixel(c, r)).collect();
            let hatched = seen.iter().filter(|&&p| p == dark).count();
            let plain = seen.iter().filter(|&&p| p == shade).count();
            let want = if x > 1.0 { (1, 5) } else { (0, 6) };
            assert_eq!((hatched, plain), want, "cell ({i}, {j}) at column {c}, row {r}: {seen:?}");
        }
        // The figure's PNG: the same pixels where nothing is drawn over them (the
        // best's cross, 9 pixels from its centre, at cell (0, 0)).
        let (fw, _, figure) = decode(&std::fs::read(tmp.path().join("big.png")).unwrap());
        let mut differ = 0;
        for r in 0..h {
            for c in 0..w {
                let k = 3 * ((y0 as usize + r) * fw + x0 as usize + c);
                differ += usize::from(figure[k..k + 3] != pixel(c, r));
            }
        }
        assert!(differ <= 20 * 20, "{differ} pixels differ");

        let small = synthetic(31, 32);
        assert!(small.cells.len() < RASTER_FROM);
        super::super::write(tmp.path(), "small", &small).unwrap();
        let svg = std::fs::read_to_string(tmp.path().join("small.svg")).unwrap();
        assert!(!svg.contains("<image") && svg.matches("<rect").count() >= 992);
    }
}
