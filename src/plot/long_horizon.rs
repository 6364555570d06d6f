//! The long-horizon figure: weight norms, max |τ| and RMS e per second, one line per run.

use std::path::Path;

use plotters::prelude::*;

use super::style::{draw_legend, draw_log_time_mesh, figure, legend_swatch};
use super::PlotError;

/// One run of a long-horizon study for [`long_horizon`]: a label and its `seconds.csv` rows.
#[derive(Debug, Clone)]
pub struct LongRun {
    /// The legend's name of the run (the variant).
    pub label: String,
    /// Its per-second record ([`crate::log::seconds::read_seconds`]).
    pub rows: Vec<crate::log::seconds::SecondRow>,
}

/// The long-horizon figure: for every joint (columns) ‖W1‖_F, ‖w2‖, max |τ| and RMS e per
/// second (rows of panels, log scales), one line per run, each point a whole second's max or
/// RMS over every control step (nothing is sampled).
pub fn long_horizon(
    png: &Path,
    title: &str,
    runs: &[LongRun],
    dof: usize,
) -> Result<(), PlotError> {
    const COLORS: [RGBColor; 10] = [
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
        RGBColor(188, 189, 34),
        RGBColor(0, 0, 0),
    ];
    type Pick = fn(&crate::log::seconds::SecondRow) -> f64;
    let rows: [(&str, &str, Pick); 4] = [
        ("‖W1‖_F at the end of each second", "‖W1‖", |r| {
            r.w1_norm
        }),
        ("‖w2‖ (bias included)", "‖w2‖", |r| r.w2_norm),
        ("max |τ| per second", "N·m", |r| r.max_abs_tau_nm),
        ("RMS e per second", "rad", |r| r.rms_e_rad),
    ];
    let dof = dof.max(1);
    figure(png, (900 * dof as u32, 1500), title, (4, dof), |cells| {
        for (k, (name, unit, pick)) in rows.iter().enumerate() {
            for j in 0..dof {
                let area = &cells[k * dof + j];
                type Line = (String, RGBColor, Vec<(f64, f64)>);
                let lines: Vec<Line> = runs
                    .iter()
                    .enumerate()
                    .map(|(i, run)| {
                        let pts = run
                            .rows
                            .iter()
                            .filter(|r| r.joint == j + 1)
                            .map(|r| (r.t_s + 1.0, pick(r)))
                            .filter(|p| p.1.is_finite() && p.1 > 0.0)
                            .collect();
                        (run.label.clone(), COLORS[i % COLORS.len()], pts)
                    })
                    .collect();
                let all = || lines.iter().flat_map(|l| l.2.iter());
                let t_max = all().map(|p| p.0).fold(1.0, f64::max);
                let lo = all().map(|p| p.1).fold(f64::INFINITY, f64::min);
                let hi = all().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
                let (lo, hi) = if lo.is_finite() {
                    (lo / 1.5, (hi * 1.5).max(lo * 1.01))
                } else {
                    (0.1, 10.0)
                };
                let mut chart = ChartBuilder::on(area)
                    .caption(format!("joint {}: {name}", j + 1), ("sans-serif", 20))
                    .margin(10)
                    .x_label_area_size(40)
                    .y_label_area_size(80)
                    .build_cartesian_2d(0.0..t_max, (lo..hi).log_scale())
                    .map_err(|e| e.to_string())?;
                draw_log_time_mesh(&mut chart, unit)?;
                for (label, color, pts) in &lines {
                    let color = *color;
                    chart
                        .draw_series(LineSeries::new(
                            pts.iter().copied(),
                            ShapeStyle::from(color).stroke_width(1),
                        ))
                        .map_err(|e| e.to_string())?
                        .label(label.clone())
                        .legend(legend_swatch(color));
                }
                if k == 0 && j == 0 {
                    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)?;
                }
            }
        }
        Ok(())
    })
}
