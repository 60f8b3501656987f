//! The Pareto scatter of `[rank] pareto`: the study's configurations over the first
//! two objectives, the front highlighted and the baseline marked.

use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use results::schema::{FEASIBLE, column_name};
use results::store::read_configs;

use super::{Drawn, Sources, axis, drawing, extent};

/// Configurations drawn at most: every k-th of a larger study (its front whole).
pub const MAX_POINTS: usize = 5_000;

/// One scatter: per drum point when an objective depends on it.
#[derive(Clone, Debug)]
pub struct Scatter {
    /// The objectives' columns (x, y).
    pub columns: (String, String),
    /// Their axis labels, with units.
    pub labels: (String, String),
    /// The drum point's tag, for objectives that have one.
    pub drum: Option<String>,
    /// `(x, y, feasible)` of the configurations drawn.
    pub points: Vec<(f64, f64, bool)>,
    /// Every `step`-th configuration is drawn (1: all of them).
    pub step: usize,
    /// The configurations with both values.
    pub total: usize,
    /// The front, by x.
    pub front: Vec<(f64, f64)>,
    /// The baseline, when it could be evaluated.
    pub baseline: Option<(f64, f64)>,
}

/// The scatters of the folder: none unless `[rank] pareto` names two or more
/// objectives (with three or more, the front drawn is that of the first two), and
/// none of a drum point where no configuration has both values. The points are the
/// folder's configurations; the front and the baseline, the summary's.
pub fn load(src: &Sources<'_>) -> Result<Vec<Scatter>> {
    let (study, summary) = (src.study, src.summary);
    let objectives = &study.rank.pareto;
    if objectives.len() < 2 {
        return Ok(Vec::new());
    }
    let per_drum = objectives.iter().any(|m| m.per_drum());
    let drums = if per_drum { study.drum_tags.len() } else { 1 };
    let mut out = Vec::new();
    for d in 0..drums {
        let (x, y) = (column_name(study, objectives[0], d), column_name(study, objectives[1], d));
        let df = read_configs(src.dir, Some(&[x.clone(), y.clone(), FEASIBLE.to_owned()]))?;
        let (xs, ys, fe) =
            (df.column(&x)?.f64()?, df.column(&y)?.f64()?, df.column(FEASIBLE)?.bool()?);
        let all: Vec<(f64, f64, bool)> = (0..df.height())
            .filter_map(|i| Some((xs.get(i)?, ys.get(i)?, fe.get(i).unwrap_or(false))))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if all.is_empty() {
            // Nothing evaluated has both values: no scatter to draw.
            continue;
        }
        let step = all.len().div_ceil(MAX_POINTS).max(1);
        let points = all.iter().step_by(step).copied().collect();
        let drum = per_drum.then(|| study.drum_tags[d].clone());
        let listed = summary
            .pareto
            .iter()
            .find(|f| f.drum.as_ref().map(|p| &p.tag) == drum.as_ref() && f.objectives.len() >= 2);
        // The summary's front is over every objective; drawn over the first two, the
        // members that the first two alone leave undominated.
        let members: Vec<(f64, f64)> = listed
            .into_iter()
            .flat_map(|f| &f.front)
            .filter_map(|m| {
                Some((m.objectives.get(&x).copied()??, m.objectives.get(&y).copied()??))
            })
            .collect();
        let front = two_objective_front(&members);
        let baseline = summary.baseline.value(&x).zip(summary.baseline.value(&y));
        out.push(Scatter {
            labels: (super::column_label(study, &x), super::column_label(study, &y)),
            columns: (x, y),
            drum,
            points,
            step,
            total: all.len(),
            front,
            baseline,
        });
    }
    Ok(out)
}

/// The points of `xy` that no other dominates in both coordinates (both
/// minimised), by x.
fn two_objective_front(xy: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let (xs, ys): (Vec<f64>, Vec<f64>) = xy.iter().copied().unzip();
    let mut front: Vec<(f64, f64)> =
        analysis::pareto::front(&[&xs, &ys]).into_iter().map(|i| xy[i]).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    front
}

impl Scatter {
    /// The corner of the chart with the fewest of the points `xy` in its
    /// quarter-by-third box, the points spanning `x` and `y`: where the legend hides
    /// the least.
    fn emptiest_corner(xy: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
        let ((x0, x1), (y0, y1)) = (x, y);
        let (wx, wy) = ((x1 - x0) * 0.35, (y1 - y0) * 0.3);
        let corners = [
            (SeriesLabelPosition::UpperRight, x1 - wx, x1, y1 - wy, y1),
            (SeriesLabelPosition::UpperLeft, x0, x0 + wx, y1 - wy, y1),
            (SeriesLabelPosition::LowerRight, x1 - wx, x1, y0, y0 + wy),
            (SeriesLabelPosition::LowerLeft, x0, x0 + wx, y0, y0 + wy),
        ];
        let count = |&(_, a, b, c, d): &(SeriesLabelPosition, f64, f64, f64, f64)| {
            xy.iter().filter(|p| p.0 >= a && p.0 <= b && p.1 >= c && p.1 <= d).count()
        };
        corners.into_iter().min_by_key(count).map_or(SeriesLabelPosition::UpperRight, |c| c.0)
    }

    fn size(&self) -> (u32, u32) {
        (900, 650)
    }

    /// Draws the scatter.
    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let xy = self.points.iter().map(|p| (p.0, p.1)).chain(self.front.iter().copied());
        let xy: Vec<(f64, f64)> = xy.chain(self.baseline).collect();
        let (x, y) = (extent(xy.iter().map(|p| p.0)), extent(xy.iter().map(|p| p.1)));
        let padded = |(lo, hi): (f64, f64)| {
            let pad = ((hi - lo) * 0.05).max(hi.abs() * 1e-3).max(1e-12);
            axis(lo - pad, hi + pad, false).map(|(a, b)| a..b)
        };
        let shown = if self.step > 1 {
            format!("1 in {} of {} configurations", self.step, self.total)
        } else {
            format!("all {} configurations", self.total)
        };
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Pareto front, {shown}"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(padded(x)?, padded(y)?)?;
        chart
            .configure_mesh()
            .x_desc(self.labels.0.as_str())
            .y_desc(self.labels.1.as_str())
            .x_label_formatter(&|v| super::short(*v))
            .y_label_formatter(&|v| super::short(*v))
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(WHITE)
            .draw()?;
        let size = match self.points.len() {
            0..200 => 5,
            200..2000 => 3,
            _ => 2,
        };
        let (grey, blue, red) =
            (RGBColor(170, 170, 170), RGBColor(31, 119, 180), RGBColor(214, 39, 40));
        for (feasible, colour, name) in [(false, grey, "infeasible"), (true, blue, "feasible")] {
            let pts: Vec<(f64, f64)> =
                self.points.iter().filter(|p| p.2 == feasible).map(|p| (p.0, p.1)).collect();
            if pts.is_empty() {
                continue;
            }
            let style = colour.mix(0.6).filled();
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, size, style)))?
                .label(format!("{name} ({})", pts.len()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        }
        // The front as a staircase: every point on it is no worse in one objective.
        let mut stairs = Vec::new();
        for w in self.front.windows(2) {
            stairs.extend([w[0], (w[1].0, w[0].1)]);
        }
        stairs.extend(self.front.last());
        chart.draw_series([PathElement::new(stairs, red.stroke_width(2))])?;
        chart
            .draw_series(self.front.iter().map(|&p| Circle::new(p, 5, red.filled())))?
            .label(format!("front ({})", self.front.len()))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, red.filled()));
        if let Some(b) = self.baseline {
            chart
                .draw_series([Cross::new(b, 8, BLACK.stroke_width(3))])?
                .label("baseline")
                .legend(|(x, y)| Cross::new((x + 10, y), 6, BLACK.stroke_width(3)));
        }
        super::legend(&mut chart, Self::emptiest_corner(&xy, x, y))?;
        Ok(())
    }
}

drawing!(Scatter);
