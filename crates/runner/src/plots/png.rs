//! The PNG backend: plotters' bitmap backend with its text drawn where the font puts
//! each glyph. plotters 0.3.7 draws ab_glyph text at whole-pixel pen positions and
//! drops each glyph's left side bearing (`px_bounds().min.x`), so a PNG's digits
//! stand unevenly ("0.453 1"); [`Png`] draws the same glyphs of the same embedded
//! font at their advance, kerning and bearing, and hands everything else to the
//! bitmap backend as it is. Its layout is plotters' own (the same advances and
//! kerning), so labels are placed as on the SVG.

use ab_glyph::{Font as _, FontRef, ScaleFont as _, point};
use plotters::prelude::BitMapBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

use super::FONT;

/// The bitmap backend with text drawn glyph by glyph at its place.
pub struct Png<'a> {
    inner: BitMapBackend<'a>,
    font: FontRef<'static>,
}

impl<'a> Png<'a> {
    /// A PNG of `size` pixels written to `path` on [`DrawingBackend::present`].
    pub fn new(path: &'a std::path::Path, size: (u32, u32)) -> Self {
        let font = FontRef::try_from_slice(FONT).expect("the embedded font parses");
        Self { inner: BitMapBackend::new(path, size), font }
    }
}

type Result<E> = std::result::Result<(), DrawingErrorKind<E>>;

impl DrawingBackend for Png<'_> {
    type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<Self::ErrorType> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<Self::ErrorType> {
        self.inner.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<Self::ErrorType> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<Self::ErrorType> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<Self::ErrorType> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<Self::ErrorType> {
        self.inner.blit_bitmap(pos, size, src)
    }

    /// plotters' `draw_text` (the anchor, the rotation, the clipping to the image),
    /// with the glyphs placed by [`glyph_pixels`].
    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<Self::ErrorType> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) =
            style.layout_box(text).map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let mut pixels = Vec::new();
        glyph_pixels(&self.font, style.size(), text, |x, y, coverage| {
            pixels.push((x, y, coverage));
        });
        for (x, y, coverage) in pixels {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let alpha = color.alpha * f64::from(coverage);
                self.inner.draw_pixel((x, y), BackendColor { alpha, rgb: color.rgb })?;
            }
        }
        Ok(())
    }
}

/// Each pixel of `text` in `font` at `size` (plotters' size: the font's height in
/// pixels) with its coverage, relative to the text's origin: each glyph at its pen
/// position (the advances and kerning summed, fractions kept) offset by its bearing,
/// its baseline where plotters puts it (half the size down).
fn glyph_pixels(font: &FontRef<'_>, size: f64, text: &str, mut pixel: impl FnMut(i32, i32, f32)) {
    let scaled = font.as_scaled(size as f32);
    let mut pen = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(scaled.scale(), point(pen, 0.0));
        if let Some(outline) = scaled.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            let x0 = bounds.min.x as i32;
            let y0 = (size as f32 / 2.0 + bounds.min.y) as i32;
            outline.draw(|x, y, coverage| pixel(x0 + x as i32, y0 + y as i32, coverage));
        }
        pen += scaled.h_advance(id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each glyph's ink starts at its pen position plus its bearing: a lone "1" at its
    /// bearing, the "1" of "01" one advance of "0" further (within a pixel, the
    /// rounding of a fractional position), where plotters' own drawing puts it at the
    /// advance alone.
    #[test]
    fn each_glyph_starts_at_its_advance_and_bearing() {
        let font = FontRef::try_from_slice(FONT).unwrap();
        let left_edges = |text: &str| {
            let mut columns = std::collections::BTreeMap::<i32, f32>::new();
            glyph_pixels(&font, 40.0, text, |x, _, c| *columns.entry(x).or_default() += c);
            columns.into_iter().filter(|(_, c)| *c > 0.5).map(|(x, _)| x).collect::<Vec<_>>()
        };
        let one = left_edges("1");
        let scaled = font.as_scaled(40.0);
        let bearing = scaled.h_side_bearing(scaled.glyph_id('1'));
        // The ink of a lone "1" starts at its bearing, within a pixel.
        assert!((one[0] as f32 - bearing).abs() <= 1.0, "{} against {bearing}", one[0]);
        // "01": the "1" starts one advance of "0" plus its bearing right of the origin.
        let zero_one = left_edges("01");
        let zero = scaled.h_advance(scaled.glyph_id('0'));
        let second = zero_one.iter().copied().find(|&x| x as f32 >= zero).unwrap();
        assert!(
            (second as f32 - (zero + bearing)).abs() <= 1.0,
            "{second} against {}",
            zero + bearing
        );
    }
}
