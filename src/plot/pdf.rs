//! A figure's SVG as a PDF (cargo feature `pdf`): svg2pdf converts it, with the plot font as
//! the `sans-serif` family, so the text is embedded, vector and selectable.

use std::path::Path;

/// Writes `svg` (a figure drawn by plotters' SVG backend) to `path` as a PDF, its text in the
/// TrueType font `font`.
#[cfg(feature = "pdf")]
pub(super) fn write(path: &Path, svg: &str, font: &[u8]) -> Result<(), String> {
    use std::sync::Arc;

    use svg2pdf::usvg::{self, fontdb};

    let mut db = fontdb::Database::new();
    db.load_font_data(font.to_vec());
    let family = db
        .faces()
        .next()
        .and_then(|face| face.families.first())
        .map(|(name, _)| name.clone())
        .ok_or("the plot font has no family name")?;
    db.set_sans_serif_family(family);
    let options = usvg::Options {
        fontdb: Arc::new(db),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| format!("the SVG: {e}"))?;
    let pdf = svg2pdf::to_pdf(
        &tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions::default(),
    )
    .map_err(|e| format!("the PDF: {e}"))?;
    std::fs::write(path, pdf).map_err(|e| e.to_string())
}

/// Without the `pdf` feature: the error that says how to get it.
#[cfg(not(feature = "pdf"))]
pub(super) fn write(_path: &Path, _svg: &str, _font: &[u8]) -> Result<(), String> {
    Err(crate::config::PDF_NEEDS_FEATURE.into())
}
