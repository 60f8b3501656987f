//! A ranking metric over two axes of a grid ([`Figure::HeatMap`], one per ranking),
//! the other axes at the best configuration's values, the best marked and the cells
//! outside the bounds struck through.
//!
//! [`Figure::HeatMap`]: results::figures::Figure::HeatMap

use anyhow::{Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::{FEASIBLE, rankings};
use results::store::read_configs;
use study_spec::{Order, Study};

use super::{Drawn, Sources, axis, drawing, extent, legend, short};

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
    /// Whether the best is the best feasible (the study has bounds, and some
    /// configuration meets them).
    feasible_best: bool,
    fixed: Vec<(String, f64)>,
}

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
                anyhow::Error::new(super::NothingToDraw(format!(
                    "no configuration has a value of {column}"
                )))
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
        let xy = (study.axes[axes.0].clone(), study.axes[axes.1].clone());
        let unit = study.metric_unit(study.rank.by);
        Ok(Self { column, xy, unit, cells, best, feasible_best, fixed })
    }

    fn size(&self) -> (u32, u32) {
        (900, 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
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
        let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 130);
        let mut caption = format!("{} ({})", self.column, self.unit);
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
            .build_cartesian_2d(
                axis(ea[0], ea[ea.len() - 1], false).map(|(a, b)| a..b)?,
                axis(eb[0], eb[eb.len() - 1], false).map(|(a, b)| a..b)?,
            )?;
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
            .build_cartesian_2d(
                0.0..1.0,
                axis(lo, hi.max(lo + lo.abs() * 1e-9 + f64::MIN_POSITIVE), false)
                    .map(|(a, b)| a..b)?,
            )?;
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

drawing!(HeatMap);
