//! A ranking metric over two axes of a grid ([`Figure::HeatMap`], one per ranking),
//! the other axes at the best configuration's values, the best feasible marked (or
//! "no feasible configuration" said), the cells outside the bounds hatched, and on
//! an exposure the contours of the action and limit values.
//!
//! [`Figure::HeatMap`]: results::figures::Figure::HeatMap

use anyhow::{Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::{FEASIBLE, rankings};
use results::store::read_configs;
use study_spec::{Order, Study};

use solver_core::exposure::{ACTION_VALUE, LIMIT_VALUE};

use super::legend::{Legend, Swatch};
use super::{Drawn, Sources, axis, axis_label, column_label, drawing, extent, short};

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
}

/// The figure's width, pixels.
const WIDTH: u32 = 900;

/// Whether `column` is a daily exposure or a statistic of one over scenarios and
/// tolerances (`a8`, `a8_q95`, `sc_cold_a8_z`): an A(8), set against the Directive.
fn exposure_column(column: &str) -> bool {
    use crate::report::format::is_exposure;
    // A statistic over the cases: `{m}_worst`, `{m}_mean`, `{m}_q{digits}`.
    let stat = ["_worst", "_mean"].iter().find_map(|s| column.strip_suffix(s)).or_else(|| {
        let (m, q) = column.rsplit_once("_q")?;
        (!q.is_empty() && q.chars().all(|c| c.is_ascii_digit())).then_some(m)
    });
    // A scenario's own value: `sc_{name}_{m}`.
    let scenario = column.strip_prefix("sc_").is_some_and(|r| {
        ["a8", "a8_z", "a8_x"].iter().any(|m| r.strip_suffix(m).is_some_and(|n| n.ends_with('_')))
    });
    is_exposure(column) || stat.is_some_and(is_exposure) || scenario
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
        let exposure = exposure_column(&column);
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
        })
    }

    fn size(&self) -> (u32, u32) {
        (WIDTH, 660 + self.legend.height())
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
        if self.exposure {
            for (v, dashed) in [(ACTION_VALUE, false), (LIMIT_VALUE, true)] {
                for segment in self.contour(v) {
                    let style = BLACK.stroke_width(3);
                    if dashed {
                        chart.draw_series(DashedLineSeries::new(segment, 10, 6, style))?;
                    } else {
                        chart.draw_series(LineSeries::new(segment, style))?;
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
        let at = |x: f64, y: f64| {
            self.cells
                .iter()
                .find(|c| c.0.to_bits() == x.to_bits() && c.1.to_bits() == y.to_bits())
                .and_then(|c| c.2)
        };
        contour(&xs, &ys, at, level)
    }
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
            let crossings: Vec<(f64, f64)> = (0..4)
                .filter_map(|e| {
                    let (a, b) = (e, (e + 1) % 4);
                    if (v[a] < level) == (v[b] < level) {
                        return None;
                    }
                    let t = (level - v[a]) / (v[b] - v[a]);
                    let (p, q) = (corners[a], corners[b]);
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

    #[test]
    fn exposures_and_their_statistics_are_recognised() {
        for c in
            ["a8", "a8_z", "a8_x", "a8_q95", "a8_worst", "a8_mean", "sc_cold_a8", "sc_heavy_a8_z"]
        {
            assert!(exposure_column(c), "{c}");
        }
        for c in ["a8_p_exceed", "seat_aw_28hz", "op_compaction_av", "sag_c1", "sc_cold_sag_c1"] {
            assert!(!exposure_column(c), "{c}");
        }
    }
}

drawing!(HeatMap);
