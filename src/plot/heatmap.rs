//! The heat map of `smfel sweep`: annotated cells on a log colour scale, with a colour bar.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::figure;
use super::PlotError;

/// One cell of a [`HeatMap`].
#[derive(Debug, Clone, PartialEq)]
pub struct HeatCell {
    /// The cell's value (positive, for the log colour scale); `None` draws a grey `n/a` cell.
    pub value: Option<f64>,
    /// A second line under the value, e.g. how many runs it averages.
    pub note: Option<String>,
}

/// A grid of annotated cells: `cells[i][j]` is row `y_ticks[i]` (top to bottom), column
/// `x_ticks[j]`.
#[derive(Debug, Clone)]
pub struct HeatMap<'a> {
    /// The figure's title.
    pub title: &'a str,
    /// The horizontal axis' name.
    pub x_label: &'a str,
    /// One label per column.
    pub x_ticks: &'a [String],
    /// The vertical axis' name.
    pub y_label: &'a str,
    /// One label per row.
    pub y_ticks: &'a [String],
    /// The cells, one line per row.
    pub cells: &'a [Vec<HeatCell>],
}

/// Viridis at `t` in [0, 1] (a few stops, linearly interpolated).
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Where `v` lies between `lo` and `hi` on a log scale, in [0, 1].
fn log_position(v: f64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
    } else {
        0.5
    }
}

/// A colour-bar tick: three significant digits at most, no trailing point ("1000", "12.5",
/// "1", "0.05").
fn bar_tick(v: f64) -> String {
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let text = format!("{v:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// The colour-bar values that get a label, between `lo` and `hi`: the 1-2-5 values of each
/// decade, or every 1…9 when fewer than two of those fall in the range; empty when even
/// those are fewer than two (then every tick is labelled). Log ticks at 2…9 of a decade are
/// 17 px apart and less near its top, so labelling all of them piles them up.
fn bar_labels(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return Vec::new();
    }
    let pick = |mantissas: &[f64]| -> Vec<f64> {
        let mut out = Vec::new();
        let mut decade = 10f64.powi(lo.log10().floor() as i32);
        while decade <= hi * 1.000_001 {
            for m in mantissas {
                let v = m * decade;
                if v >= lo * 0.999_999 && v <= hi * 1.000_001 {
                    out.push(v);
                }
            }
            decade *= 10.0;
        }
        out
    };
    let wide = pick(&[1.0, 2.0, 5.0]);
    if wide.len() >= 2 {
        return wide;
    }
    let all = pick(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    if all.len() >= 2 {
        all
    } else {
        Vec::new()
    }
}

/// Draws `map` as a PNG: one coloured, annotated cell per value (log colour scale, viridis,
/// from the smallest value to the largest), with a colour bar.
pub fn heatmap(png: &Path, map: &HeatMap<'_>) -> Result<(), PlotError> {
    let (ny, nx) = (map.y_ticks.len(), map.x_ticks.len());
    let positive: Vec<f64> = map
        .cells
        .iter()
        .flatten()
        .filter_map(|c| c.value)
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    let lo = positive.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = positive.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (1.0, 1.0) };
    let width = (360 + 170 * nx.max(1) as u32).max(14 * map.title.chars().count() as u32 + 60);
    let height = 220 + 110 * ny.max(1) as u32;
    figure(png, (width, height), map.title, (1, 1), |areas| {
        let (left, right) = areas[0].split_horizontally(width - 150);
        // Room for the longest row name beside the axis title (about 10 px a character at
        // 17 px), so the title never runs into the names.
        let longest = map
            .y_ticks
            .iter()
            .map(|t| t.chars().count())
            .max()
            .unwrap_or(0);
        let y_area = (50 + 10 * longest as u32).max(120);
        let mut chart = ChartBuilder::on(&left)
            .margin(16)
            .x_label_area_size(60)
            .y_label_area_size(y_area)
            .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
            .map_err(|e| e.to_string())?;
        let tick = |ticks: &[String], v: f64, flip: bool| {
            let i = v - 0.5;
            let k = i.round();
            if (i - k).abs() > 1e-6 || k < 0.0 || k as usize >= ticks.len() {
                return String::new();
            }
            let k = k as usize;
            ticks[if flip { ticks.len() - 1 - k } else { k }].clone()
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(map.x_label)
            .y_desc(map.y_label)
            .x_labels(nx * 2 + 1)
            .y_labels(ny * 2 + 1)
            .x_label_formatter(&|v| tick(map.x_ticks, *v, false))
            .y_label_formatter(&|v| tick(map.y_ticks, *v, true))
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 19))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, line) in map.cells.iter().enumerate() {
            // Row 0 at the top.
            let y0 = (ny - 1 - i) as f64;
            for (j, cell) in line.iter().enumerate() {
                let x0 = j as f64;
                let value = cell.value.filter(|v| v.is_finite() && *v > 0.0);
                let t = value.map(|v| log_position(v, lo, hi));
                let fill = t.map_or(RGBColor(200, 200, 200), viridis);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x0 + 1.0, y0 + 1.0)],
                        fill.filled(),
                    )))
                    .map_err(|e| e.to_string())?;
                let ink = if t.is_some_and(|t| t > 0.6) {
                    BLACK
                } else if t.is_some() {
                    WHITE
                } else {
                    BLACK
                };
                let text = cell.value.map_or("n/a".to_string(), |v| format!("{v:.3}"));
                let style = ("sans-serif", 20)
                    .into_font()
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                let y_text = if cell.note.is_some() { 0.62 } else { 0.5 };
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (x0 + 0.5, y0 + y_text),
                        style.clone(),
                    )))
                    .map_err(|e| e.to_string())?;
                if let Some(note) = &cell.note {
                    let small = ("sans-serif", 14)
                        .into_font()
                        .color(&ink)
                        .pos(Pos::new(HPos::Center, VPos::Center));
                    chart
                        .draw_series(std::iter::once(Text::new(
                            note.clone(),
                            (x0 + 0.5, y0 + 0.32),
                            small,
                        )))
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        // The colour bar: the log scale from the smallest value (bottom) to the largest.
        let labels = bar_labels(lo, hi.max(lo * 1.0001));
        let mut bar = ChartBuilder::on(&right)
            .caption(format!("{lo:.3}–{hi:.3}"), ("sans-serif", 14))
            .margin(16)
            .margin_top(20)
            .x_label_area_size(60)
            .y_label_area_size(0)
            .right_y_label_area_size(76)
            .build_cartesian_2d(0.0..1.0, (lo..hi.max(lo * 1.0001)).log_scale())
            .map_err(|e| e.to_string())?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(12)
            .y_label_formatter(&|v| {
                let labelled =
                    labels.is_empty() || labels.iter().any(|l| ((v - l) / l).abs() < 1e-6);
                if labelled {
                    bar_tick(*v)
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|e| e.to_string())?;
        let steps = 100;
        let top = hi.max(lo * 1.0001);
        bar.draw_series((0..steps).map(|k| {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            let at = |t: f64| (lo.ln() + t * (top.ln() - lo.ln())).exp();
            Rectangle::new([(0.0, at(a)), (1.0, at(b))], viridis(a).filled())
        }))
        .map_err(|e| e.to_string())?;
        Ok(())
    })
}

#[cfg(test)]
mod heatmap_tests {
    use super::*;

    #[test]
    fn colour_bar_ticks_are_short_and_never_end_in_a_point() {
        assert_eq!(bar_tick(1000.0), "1000");
        assert_eq!(bar_tick(100.0), "100");
        assert_eq!(bar_tick(10.0), "10");
        assert_eq!(bar_tick(1.0), "1");
        assert_eq!(bar_tick(12.5), "12.5");
        assert_eq!(bar_tick(0.05), "0.05");
    }

    #[test]
    fn colour_bar_labels_are_few_and_spread() {
        assert_eq!(bar_labels(1.0, 40.968), [1.0, 2.0, 5.0, 10.0, 20.0]);
        assert_eq!(bar_labels(6.41, 33.799), [10.0, 20.0]);
        assert_eq!(bar_labels(2.1, 4.5), [3.0, 4.0]);
        assert_eq!(bar_labels(0.004, 0.3), [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]);
        assert!(bar_labels(1.0, 1.0001).is_empty());
        assert!(bar_labels(0.0, 1.0).is_empty());
    }

    #[test]
    fn the_log_scale_and_the_colours_span_the_range() {
        assert_eq!(log_position(1.0, 1.0, 100.0), 0.0);
        assert!((log_position(10.0, 1.0, 100.0) - 0.5).abs() < 1e-12);
        assert_eq!(log_position(100.0, 1.0, 100.0), 1.0);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(2.0), viridis(1.0));
    }
}
