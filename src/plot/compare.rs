//! The error-over-time figure of `smfel compare`.

use std::path::Path;

use plotters::prelude::*;

use super::style::{draw_legend, draw_log_time_mesh, figure, legend_swatch, range};
use super::PlotError;

/// One controller's curve in a [`CompareErrors`] panel.
#[derive(Debug, Clone)]
pub struct CompareCurve<'a> {
    /// Legend text.
    pub label: String,
    /// (t in s, value > 0).
    pub points: &'a [(f64, f64)],
}

/// The error-over-time figure of `smfel compare`: one panel per scenario, every controller
/// overlaid, log y axis.
#[derive(Debug, Clone)]
pub struct CompareErrors<'a> {
    /// The figure's title.
    pub title: &'a str,
    /// The y axis' name.
    pub y_label: &'a str,
    /// (panel title, curves), one per scenario.
    pub panels: Vec<(String, Vec<CompareCurve<'a>>)>,
}

/// A colour per curve (tab10).
pub(super) fn compare_color(i: usize) -> RGBColor {
    const TAB10: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let c = TAB10[i % TAB10.len()];
    RGBColor(c.0, c.1, c.2)
}

/// Draws [`CompareErrors`] as a PNG, panels in a grid of two columns; values ≤ 0 or not finite
/// are left out (the log axis cannot show them).
pub fn compare_errors(png: &Path, fig: &CompareErrors<'_>) -> Result<(), PlotError> {
    let n = fig.panels.len().max(1);
    let cols = if n == 1 { 1 } else { 2 };
    let rows = n.div_ceil(cols);
    let size = (760 * cols as u32, 60 + 380 * rows as u32);
    figure(png, size, fig.title, (rows, cols), |areas| {
        for ((title, curves), area) in fig.panels.iter().zip(areas) {
            let ok = |p: &&(f64, f64)| p.1.is_finite() && p.1 > 0.0 && p.0.is_finite();
            let all = || curves.iter().flat_map(|c| c.points.iter().filter(ok));
            let xr = range(all().map(|p| p.0));
            let lo = all().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = all().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let (lo, hi) = if lo.is_finite() {
                (lo, hi.max(lo * 10.0))
            } else {
                (1e-6, 1.0)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(xr, (lo..hi).log_scale())
                .map_err(|e| e.to_string())?;
            draw_log_time_mesh(&mut chart, fig.y_label)?;
            for (i, c) in curves.iter().enumerate() {
                let color = compare_color(i);
                let pts: Vec<(f64, f64)> = c.points.iter().filter(ok).copied().collect();
                chart
                    .draw_series(LineSeries::new(
                        pts,
                        ShapeStyle::from(color).stroke_width(1),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(c.label.clone())
                    .legend(legend_swatch(color));
            }
            draw_legend(&mut chart, SeriesLabelPosition::LowerLeft, 13)?;
        }
        Ok(())
    })
}
