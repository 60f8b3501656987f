//! A legend drawn beside the data, not over it: below a figure's panels (or one
//! panel), an optional heading, then each entry's swatch and label in as many
//! columns as the width holds, the labels measured with the font that renders them.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::Drawn;

/// The legend's text.
const TEXT: (&str, u32) = ("sans-serif", 14);
/// A row's height, pixels.
const ROW: u32 = 20;
/// The space from the left edge, and from the top, pixels.
const INSET: u32 = 16;
/// A swatch's width and the gap before its label, pixels.
const SWATCH: u32 = 26;
const GAP: u32 = 8;

/// How an entry is drawn beside its label.
#[derive(Clone, Copy, Debug)]
pub enum Swatch {
    /// A line of this colour and width.
    Line(RGBColor, u32),
    /// A dashed line of this colour and width.
    Dashed(RGBColor, u32),
    /// A cross, as a marked point.
    Cross(RGBColor),
    /// A filled circle, as a point of a scatter.
    Dot(RGBColor),
    /// A cell struck through, as an infeasible cell of a heat map.
    Struck,
}

/// A legend: a heading and entries, laid out for a width.
pub struct Legend {
    heading: Option<String>,
    entries: Vec<(Swatch, String)>,
    columns: usize,
    column_width: u32,
}

impl Legend {
    /// The legend of `entries` under `heading`, in as many columns as `width` pixels
    /// hold (at least one).
    pub fn new(heading: Option<String>, entries: Vec<(Swatch, String)>, width: u32) -> Self {
        let font = FontDesc::new(FontFamily::SansSerif, f64::from(TEXT.1), FontStyle::Normal);
        let measured = |s: &str| font.box_size(s).map_or(8 * s.len() as u32, |(w, _)| w);
        let widest = entries.iter().map(|(_, l)| measured(l)).max().unwrap_or(0);
        let column_width = SWATCH + GAP + widest + 24;
        let room = width.saturating_sub(2 * INSET) / column_width.max(1);
        let columns = (room as usize).clamp(1, entries.len().max(1));
        Self { heading, entries, columns, column_width }
    }

    /// Its height, pixels (0 without entries or heading).
    pub fn height(&self) -> u32 {
        let rows =
            self.entries.len().div_ceil(self.columns) as u32 + u32::from(self.heading.is_some());
        if rows == 0 { 0 } else { rows * ROW + INSET }
    }

    /// `area` split into the part above the legend, for the data, and the legend's,
    /// where the legend is drawn.
    pub fn below<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
        let h = area.dim_in_pixel().1;
        if self.height() == 0 || self.height() >= h {
            return Ok(area.clone());
        }
        let (top, bottom) = area.split_vertically(h - self.height());
        self.draw(&bottom)?;
        Ok(top)
    }

    /// Draws it on `area`, from its top left.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let mut y = (INSET / 2) as i32;
        let x0 = INSET as i32;
        if let Some(h) = &self.heading {
            area.draw(&Text::new(h.clone(), (x0, y), TEXT))?;
            y += ROW as i32;
        }
        for (k, (swatch, label)) in self.entries.iter().enumerate() {
            let x = x0 + (k % self.columns) as i32 * self.column_width as i32;
            let top = y + (k / self.columns) as i32 * ROW as i32;
            let mid = top + (ROW / 2) as i32 - 3;
            let (a, b) = ((x, mid), (x + SWATCH as i32, mid));
            match *swatch {
                Swatch::Line(c, w) => {
                    area.draw(&PathElement::new(vec![a, b], c.stroke_width(w)))?
                }
                Swatch::Dashed(c, w) => {
                    for s in (0..SWATCH as i32).step_by(9) {
                        let end = (s + 5).min(SWATCH as i32);
                        area.draw(&PathElement::new(
                            vec![(x + s, mid), (x + end, mid)],
                            c.stroke_width(w),
                        ))?;
                    }
                }
                Swatch::Cross(c) => {
                    area.draw(&Cross::new((x + SWATCH as i32 / 2, mid), 6, c.stroke_width(3)))?
                }
                Swatch::Dot(c) => {
                    area.draw(&Circle::new((x + SWATCH as i32 / 2, mid), 5, c.filled()))?
                }
                Swatch::Struck => {
                    let (l, t, r, btm) = (x + 4, mid - 7, x + SWATCH as i32 - 4, mid + 7);
                    area.draw(&Rectangle::new([(l, t), (r, btm)], BLACK.mix(0.5)))?;
                    area.draw(&PathElement::new(vec![(l, btm), (r, t)], BLACK.stroke_width(1)))?;
                }
            }
            area.draw(&Text::new(label.clone(), (x + (SWATCH + GAP) as i32, top), TEXT))?;
        }
        Ok(())
    }
}
