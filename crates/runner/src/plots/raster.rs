//! A figure's image: pixels drawn by the figure itself (a heat map's cells past
//! [`super::heatmap::RASTER_FROM`]), placed on it in its own pixels. On the PNG
//! backend they are copied into the bitmap ([`Raster::blit`]); in the SVG they are
//! one `<image>` element holding the pixels as a PNG in a `data:` URI
//! ([`Raster::svg_element`]), so that the file, and the report that inlines it,
//! still ask for nothing beyond themselves. The axes, labels, contours and legends
//! around it stay vector.

use crate::error::{Error, Result, fail};
use base64::Engine as _;
use plotters::coord::Shift;
use plotters::element::BitMapElement;
use plotters::prelude::*;

use super::Drawn;

/// An RGB image at a place of a figure.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Raster {
    /// Its upper left corner, in the figure's pixels.
    pub at: (i32, i32),
    /// Its width and height, pixels.
    pub size: (u32, u32),
    /// Its pixels, row by row from the top, three bytes (red, green, blue) each.
    pub rgb: Vec<u8>,
}

/// The colour of the rectangle that stands where a [`Raster`] goes in a figure's SVG
/// while plotters draws it, replaced by the image after ([`Raster::replace_in`]): no
/// colour of a heat map's palette, its grey or its hatching.
pub const PLACEHOLDER: RGBColor = RGBColor(1, 2, 3);

impl Raster {
    /// The image as a PNG file: 8-bit RGB, each row filtered by the filter that
    /// suits it best, deflated at the encoder's highest level.
    pub fn png(&self) -> Result<Vec<u8>> {
        let (w, h) = self.size;
        if self.rgb.len() != 3 * w as usize * h as usize {
            fail!(
                Drawing,
                "an image of {w} x {h} pixels holds {} bytes, not {}",
                self.rgb.len(),
                3 * w * h
            );
        }
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Best);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let encoding = |e: png::EncodingError| Error::Drawing(format!("encoding an image: {e}"));
        let mut writer = encoder.write_header().map_err(encoding)?;
        writer.write_image_data(&self.rgb).map_err(encoding)?;
        writer.finish().map_err(encoding)?;
        Ok(out)
    }

    /// The SVG element that shows it at its place: an `<image>` of its PNG as a
    /// `data:` URI (SVG 2's `href`, so no namespace URL is needed), drawn pixel for
    /// pixel (`image-rendering: pixelated`: its cells keep sharp edges when the page
    /// is zoomed).
    pub fn svg_element(&self) -> Result<String> {
        let data = base64::engine::general_purpose::STANDARD.encode(self.png()?);
        let ((x, y), (w, h)) = (self.at, self.size);
        Ok(format!(
            "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" preserveAspectRatio=\"none\" \
             style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{data}\"/>"
        ))
    }

    /// Copies its pixels into the bitmap behind `area` (the PNG backend).
    pub fn blit<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let base = area.get_base_pixel();
        let at = (self.at.0 - base.0, self.at.1 - base.1);
        let element: BitMapElement<'_, (i32, i32)> =
            BitMapElement::with_owned_buffer(at, self.size, self.rgb.clone())
                .ok_or(DrawingAreaErrorKind::LayoutError)?;
        area.draw(&element)
    }

    /// `svg` with its one [`PLACEHOLDER`] rectangle (plotters' `<rect .../>` of that
    /// fill) replaced by [`Raster::svg_element`]: the image where the figure drew it,
    /// above what was drawn before and below what was drawn after.
    pub fn replace_in(&self, svg: &str) -> Result<String> {
        let fill =
            format!("fill=\"#{:02X}{:02X}{:02X}\"", PLACEHOLDER.0, PLACEHOLDER.1, PLACEHOLDER.2);
        let mut found = svg.match_indices(&fill).map(|(i, _)| i);
        let (Some(at), None) = (found.next(), found.next()) else {
            fail!(Drawing, "the SVG does not hold exactly one place for its image");
        };
        let start = svg[..at]
            .rfind("<rect")
            .ok_or_else(|| Error::Drawing("the image's place is not a rectangle".to_owned()))?;
        let closed = svg[at..].find("/>");
        let end = at
            + closed.ok_or_else(|| Error::Drawing("the image's place is not closed".to_owned()))?
            + 2;
        Ok(format!("{}{}{}", &svg[..start], self.svg_element()?, &svg[end..]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 x 2 image of six distinct colours.
    fn image() -> Raster {
        let rgb = vec![
            255, 0, 0, 0, 255, 0, 0, 0, 255, //
            10, 20, 30, 40, 50, 60, 70, 80, 90,
        ];
        Raster { at: (7, 11), size: (3, 2), rgb }
    }

    /// The PNG decodes (by the `png` crate's decoder, another code path than its
    /// encoder) to the same size and the same bytes, row by row from the top.
    #[test]
    fn the_png_holds_the_pixels_it_was_given() {
        let r = image();
        let png = r.png().unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], &r.rgb[..]);
        // A buffer of the wrong length is refused, not encoded.
        assert!(Raster { rgb: vec![0; 17], ..image() }.png().is_err());
    }

    /// The placeholder is replaced by an image at the raster's place, its data the
    /// base64 of the PNG (decoded back by the base64 crate's decoder), and nothing
    /// around it changes; a document without exactly one placeholder is refused.
    #[test]
    fn the_placeholder_becomes_the_image() {
        let r = image();
        let svg = "<svg><rect x=\"0\" y=\"0\" width=\"9\" height=\"9\" fill=\"#FFFFFF\"/>\
                   <rect x=\"7\" y=\"11\" width=\"3\" height=\"2\" opacity=\"1\" fill=\"#010203\" stroke=\"none\"/>\
                   <text>after</text></svg>";
        let out = r.replace_in(svg).unwrap();
        let head = "<svg><rect x=\"0\" y=\"0\" width=\"9\" height=\"9\" fill=\"#FFFFFF\"/>";
        assert!(
            out.starts_with(&format!("{head}<image x=\"7\" y=\"11\" width=\"3\" height=\"2\""))
        );
        assert!(out.ends_with("\"/><text>after</text></svg>"), "{out}");
        assert!(!out.contains("#010203"));
        let data = out.split("base64,").nth(1).unwrap().split('"').next().unwrap();
        let png = base64::engine::general_purpose::STANDARD.decode(data).unwrap();
        assert_eq!(png, r.png().unwrap());
        assert!(r.replace_in("<svg></svg>").is_err());
        let twice = svg.replace("<text>after</text>", "<rect fill=\"#010203\"/>");
        assert!(r.replace_in(&twice).is_err());
    }
}
