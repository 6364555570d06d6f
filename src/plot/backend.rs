//! One drawing backend for every figure, chosen by the file's extension: `.svg` draws vector
//! SVG (plotters' SVG backend, text as `<text>` in the sans-serif family), `.pdf` that SVG
//! converted to PDF (svg2pdf, the plot font embedded; cargo feature `pdf`), anything else a
//! PNG (plotters' bitmap backend, text rasterised with the loaded font). Every figure is drawn
//! once, through [`AnyBackend`], so the formats show the same thing.
//!
//! The delegation forwards every method of [`DrawingBackend`], the provided ones included, so a
//! PNG drawn through it is byte for byte the PNG the bitmap backend draws alone (the golden
//! outputs check it).

use std::path::Path;

use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

pub use crate::config::FigureFormat;

/// The bitmap or the SVG backend of plotters, as one type.
pub(super) enum AnyBackend<'a> {
    Bitmap(BitMapBackend<'a>),
    Svg(SVGBackend<'a>),
}

impl<'a> AnyBackend<'a> {
    /// The PNG backend of `path`, `size` pixels.
    pub(super) fn png(path: &'a Path, size: (u32, u32)) -> Self {
        AnyBackend::Bitmap(BitMapBackend::new(path, size))
    }

    /// The SVG backend of `path`, `size` user units.
    pub(super) fn svg(path: &'a Path, size: (u32, u32)) -> Self {
        AnyBackend::Svg(SVGBackend::new(path, size))
    }

    /// The SVG backend writing into `buf`, `size` user units.
    pub(super) fn svg_string(buf: &'a mut String, size: (u32, u32)) -> Self {
        AnyBackend::Svg(SVGBackend::with_string(buf, size))
    }
}

/// An error of either backend.
#[derive(Debug, thiserror::Error)]
pub(super) enum AnyError {
    #[error(transparent)]
    Bitmap(#[from] plotters_bitmap::BitMapBackendError),
    #[error(transparent)]
    Svg(#[from] std::io::Error),
}

fn lift<E: Into<AnyError> + std::error::Error + Send + Sync>(
    e: DrawingErrorKind<E>,
) -> DrawingErrorKind<AnyError> {
    match e {
        DrawingErrorKind::DrawingError(e) => DrawingErrorKind::DrawingError(e.into()),
        DrawingErrorKind::FontError(e) => DrawingErrorKind::FontError(e),
    }
}

/// Forwards one method call to whichever backend is inside, lifting its error.
macro_rules! forward {
    ($self:ident, $b:ident => $call:expr) => {
        match $self {
            AnyBackend::Bitmap($b) => $call.map_err(lift),
            AnyBackend::Svg($b) => $call.map_err(lift),
        }
    };
}

type Res = Result<(), DrawingErrorKind<AnyError>>;

impl DrawingBackend for AnyBackend<'_> {
    type ErrorType = AnyError;

    fn get_size(&self) -> (u32, u32) {
        match self {
            AnyBackend::Bitmap(b) => b.get_size(),
            AnyBackend::Svg(b) => b.get_size(),
        }
    }

    fn ensure_prepared(&mut self) -> Res {
        forward!(self, b => b.ensure_prepared())
    }

    fn present(&mut self) -> Res {
        forward!(self, b => b.present())
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Res {
        forward!(self, b => b.draw_pixel(point, color))
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Res {
        forward!(self, b => b.draw_line(from, to, style))
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Res {
        forward!(self, b => b.draw_rect(upper_left, bottom_right, style, fill))
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Res {
        forward!(self, b => b.draw_path(path, style))
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Res {
        forward!(self, b => b.draw_circle(center, radius, style, fill))
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Res {
        forward!(self, b => b.fill_polygon(vert, style))
    }

    fn draw_text<S: BackendTextStyle>(&mut self, text: &str, style: &S, pos: BackendCoord) -> Res {
        forward!(self, b => b.draw_text(text, style, pos))
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<AnyError>> {
        match self {
            AnyBackend::Bitmap(b) => b.estimate_text_size(text, style).map_err(lift),
            AnyBackend::Svg(b) => b.estimate_text_size(text, style).map_err(lift),
        }
    }

    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Res {
        forward!(self, b => b.blit_bitmap(pos, size, src))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extension_picks_the_format_and_both_draw_the_same_figure() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("t.csv");
        let header = crate::log::columns(2, crate::control::FEL_CHANNELS);
        let mut w = csv::Writer::from_path(&csv).unwrap();
        w.write_record(&header).unwrap();
        for k in 0..500 {
            let t = k as f64 * 1e-3;
            let row: Vec<String> = header
                .iter()
                .map(|name| match name.as_str() {
                    "t" => t,
                    "e1" | "e2" => 1e-3 * (10.0 * t).sin(),
                    "q1" | "q_des1" => t,
                    _ => 0.5,
                })
                .map(|v| v.to_string())
                .collect();
            w.write_record(&row).unwrap();
        }
        w.flush().unwrap();
        let data = crate::plot::PlotData::from_csv(&csv, 2).unwrap();
        let (png, svg) = (dir.path().join("f.png"), dir.path().join("f.SVG"));
        assert_eq!(FigureFormat::of_path(&svg), FigureFormat::Svg);
        assert_eq!(FigureFormat::of_path(&png), FigureFormat::Png);
        crate::plot::fig4(&data, &png, "title").unwrap();
        crate::plot::fig4(&data, &svg, "title").unwrap();
        let png = std::fs::read(png).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(svg).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        // Vector text, not pixels: every panel's title is in the file as text.
        for title in ["Joint 1: angle", "Joint 2: tracking error", "|e2| (mrad)"] {
            assert!(svg.contains(title), "{title} missing from the SVG");
        }
        assert!(svg.contains("<polyline"), "curves are vector paths");
        assert_eq!(
            FigureFormat::Svg.file_name("fig4_tracking.png"),
            "fig4_tracking.svg"
        );
    }
}
