//! What every figure shares: the font, the error type, the panel and figure frames, the
//! legend swatch and the colours of a run's curves.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::combinators::LogCoord;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::backend::AnyBackend;

/// Default font file.
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// A figure that could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// No usable font.
    #[error(
        "{}: cannot load the plot font ({reason}); install fonts-dejavu-core \
         (scripts/setup.sh) or set SMFEL_FONT to a TTF file",
        path.display()
    )]
    Font {
        /// The font file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The CSV could not be read back.
    #[error("{}: cannot read the trajectory for plotting: {reason}", path.display())]
    Read {
        /// The CSV file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Drawing or encoding failed.
    #[error("{}: cannot draw the figure: {reason}", path.display())]
    Draw {
        /// The PNG file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// The largest font file read (64 MiB; DejaVu Sans is 0.7 MiB, the largest CJK fonts ~30 MiB).
pub const MAX_FONT_BYTES: u64 = 64 << 20;

static FONT: OnceLock<Result<&'static [u8], PlotError>> = OnceLock::new();

/// Loads the plot font once (from `SMFEL_FONT` or the default path); an error names the file.
/// A run calls it before it starts, so a missing font is found before the simulation.
pub fn ensure_font() -> Result<(), PlotError> {
    ensure_font_bytes().map(|_| ())
}

/// [`ensure_font`], and the font file's bytes (a PDF embeds them).
fn ensure_font_bytes() -> Result<&'static [u8], PlotError> {
    let result = FONT.get_or_init(|| {
        let path = std::env::var_os("SMFEL_FONT")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(DEFAULT_FONT));
        let fail = |reason: String| PlotError::Font {
            path: path.clone(),
            reason,
        };
        // A regular file of a sane size only: SMFEL_FONT=/dev/zero would read until the
        // memory ran out, and a FIFO would block before any signal could stop the command.
        let bytes = crate::output::read_regular_file(&path, MAX_FONT_BYTES)
            .map_err(|e| fail(e.to_string()))?;
        // Registered once per process for the lifetime of the program.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| fail("not a TrueType font".into()))?;
        Ok(bytes)
    });
    match result {
        Ok(bytes) => Ok(bytes),
        Err(PlotError::Font { path, reason }) => Err(PlotError::Font {
            path: path.clone(),
            reason: reason.clone(),
        }),
        Err(_) => unreachable!("only font errors are cached"),
    }
}

pub(super) fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.06).max(1e-9);
    (lo - pad)..(hi + pad)
}

pub(super) type Area<'a> = DrawingArea<AnyBackend<'a>, Shift>;

pub(super) struct Series<'s> {
    pub(super) label: String,
    color: RGBColor,
    dashed: bool,
    points: &'s [(f64, f64)],
}

impl<'s> Series<'s> {
    pub(super) fn new(
        label: String,
        color: RGBColor,
        dashed: bool,
        points: &'s [(f64, f64)],
    ) -> Self {
        Series {
            label,
            color,
            dashed,
            points,
        }
    }
}

pub(super) fn panel(
    area: &Area<'_>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
    x_range: Option<std::ops::Range<f64>>,
) -> Result<(), String> {
    let xr =
        x_range.unwrap_or_else(|| range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0))));
    let yr = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for s in series {
        // Plotters joins thick polylines with miters, which spike at the sharp reversals of a
        // chattering signal; dense curves are drawn one pixel wide instead.
        let width = if s.points.len() > 800 { 1 } else { 2 };
        let style = ShapeStyle::from(s.color).stroke_width(width);
        let pts = s.points.iter().copied();
        let drawn = if s.points.len() == 1 {
            chart.draw_series(pts.map(|p| Circle::new(p, 6, ShapeStyle::from(s.color).filled())))
        } else if s.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 6, style))
        } else {
            chart.draw_series(LineSeries::new(pts, style))
        }
        .map_err(|e| e.to_string())?;
        let color = s.color;
        drawn.label(s.label.clone()).legend(legend_swatch(color));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 15)
}

/// The legend of a chart's labelled series at `position`, in the house style: a white box,
/// half-transparent, with a grey border, its text `font_px` high.
pub(super) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_px: u32,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", font_px))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| e.to_string())
}

/// The mesh of a chart over time (s) with a log-scale y axis labelled `y_label`, in the house
/// style of the comparison and long-horizon figures: light grid, ticks as `1e-3`.
pub(super) fn draw_log_time_mesh(
    chart: &mut ChartContext<'_, AnyBackend<'_>, Cartesian2d<RangedCoordf64, LogCoord<f64>>>,
    y_label: &str,
) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())
}

/// A legend entry's swatch: a short thick line in the series' colour.
pub(super) fn legend_swatch(color: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| {
        PathElement::new(
            vec![(x, y), (x + 24, y)],
            ShapeStyle::from(color).stroke_width(3),
        )
    }
}

pub(super) const ACTUAL: RGBColor = RGBColor(31, 119, 180);
pub(super) const DESIRED: RGBColor = RGBColor(214, 39, 40);
pub(super) const TAU_N: RGBColor = RGBColor(44, 160, 44);
pub(super) const TAU: RGBColor = RGBColor(148, 103, 189);

/// One figure (PNG, SVG or PDF by `png`'s extension: [`super::FigureFormat::of_path`]): white
/// background, a title, a grid of `(rows, cols)` panels filled by `body`.
pub(super) fn figure(
    png: &Path,
    size: (u32, u32),
    title: &str,
    grid: (usize, usize),
    body: impl FnOnce(&[Area<'_>]) -> Result<(), String>,
) -> Result<(), PlotError> {
    let font = ensure_font_bytes()?;
    let draw = |backend: AnyBackend<'_>| -> Result<(), String> {
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 26))
            .map_err(|e| e.to_string())?;
        body(&root.split_evenly(grid))?;
        root.present().map_err(|e| e.to_string())
    };
    match super::FigureFormat::of_path(png) {
        super::FigureFormat::Png => draw(AnyBackend::png(png, size)),
        super::FigureFormat::Svg => draw(AnyBackend::svg(png, size)),
        super::FigureFormat::Pdf => {
            let mut svg = String::new();
            draw(AnyBackend::svg_string(&mut svg, size))
                .and_then(|()| super::pdf::write(png, &svg, font))
        }
    }
    .map_err(|reason| PlotError::Draw {
        path: png.to_path_buf(),
        reason,
    })
}
