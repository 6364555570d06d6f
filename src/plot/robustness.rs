//! The robustness curves of `smfel compare --levels`: RMS e against a criterion's magnitude,
//! one panel per criterion, one line per controller, the success threshold drawn.

use std::path::Path;

use plotters::prelude::*;

use super::compare::compare_color;
use super::style::{draw_legend, figure, legend_swatch, range};
use super::PlotError;

/// One criterion's panel of [`RobustnessCurves`].
#[derive(Debug, Clone)]
pub struct RobustnessPanel {
    /// Its title (the criterion).
    pub title: String,
    /// The x axis' name (the magnitude's key and unit).
    pub x_label: String,
    /// (legend text, (magnitude, RMS e > 0) in magnitude order), one per controller.
    pub curves: Vec<(String, Vec<(f64, f64)>)>,
}

/// The figure: panels in a grid of three columns, log y axis.
#[derive(Debug, Clone)]
pub struct RobustnessCurves<'a> {
    /// The figure's title.
    pub title: &'a str,
    /// The y axis' name.
    pub y_label: &'a str,
    /// The success threshold (drawn as a dashed line in every panel).
    pub threshold: f64,
    /// One per criterion.
    pub panels: Vec<RobustnessPanel>,
}

/// Draws [`RobustnessCurves`] as a PNG; values ≤ 0 or not finite are left out (the log axis
/// cannot show them).
pub fn robustness_curves(png: &Path, fig: &RobustnessCurves<'_>) -> Result<(), PlotError> {
    let n = fig.panels.len().max(1);
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    let size = (560 * cols as u32, 60 + 400 * rows as u32);
    figure(png, size, fig.title, (rows, cols), |areas| {
        for (p, area) in fig.panels.iter().zip(areas) {
            let ok = |q: &&(f64, f64)| q.1.is_finite() && q.1 > 0.0 && q.0.is_finite();
            let all = || p.curves.iter().flat_map(|c| c.1.iter().filter(ok));
            let xr = range(all().map(|q| q.0));
            let lo = all()
                .map(|q| q.1)
                .fold(fig.threshold, f64::min)
                .max(f64::MIN_POSITIVE);
            let hi = all().map(|q| q.1).fold(fig.threshold, f64::max);
            let (lo, hi) = (lo / 1.5, (hi * 1.5).max(lo * 10.0));
            let mut chart = ChartBuilder::on(area)
                .caption(&p.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(xr.clone(), (lo..hi).log_scale())
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(p.x_label.as_str())
                .x_label_formatter(&|v| tick(*v, xr.end - xr.start))
                .y_desc(fig.y_label)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 15))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| e.to_string())?;
            let line = ShapeStyle::from(BLACK.mix(0.6)).stroke_width(1);
            chart
                .draw_series(DashedLineSeries::new(
                    [(xr.start, fig.threshold), (xr.end, fig.threshold)],
                    6,
                    4,
                    line,
                ))
                .map_err(|e| e.to_string())?
                .label("threshold")
                .legend(legend_swatch(RGBColor(110, 110, 110)));
            for (i, (label, points)) in p.curves.iter().enumerate() {
                let color = compare_color(i);
                let pts: Vec<(f64, f64)> = points.iter().filter(ok).copied().collect();
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().copied(),
                        ShapeStyle::from(color).stroke_width(2),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(label.clone())
                    .legend(legend_swatch(color));
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&q| Circle::new(q, 3, ShapeStyle::from(color).filled())),
                    )
                    .map_err(|e| e.to_string())?;
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)?;
        }
        Ok(())
    })
}

/// A tick label of an axis spanning `span`: enough decimals to tell ticks a tenth of the span
/// apart (a 0–0.04 s delay axis reads 0.010, not 0.0), never "-0".
fn tick(v: f64, span: f64) -> String {
    let digits = if span > 0.0 && span.is_finite() {
        (1.0 - span.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        1
    };
    let text = format!("{v:.digits$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_of_a_narrow_axis_keep_their_digits_and_no_minus_zero() {
        assert_eq!(tick(0.01, 0.04), "0.010");
        assert_eq!(tick(-1e-12, 0.04), "0.000");
        assert_eq!(tick(0.75, 0.5), "0.75");
        assert_eq!(tick(20.0, 40.0), "20");
        assert_eq!(tick(1.0, 0.0), "1.0");
    }
}
