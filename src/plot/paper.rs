//! The paper's Fig. 4 (tracking and torques) and Fig. 5 (phase plane).

use std::path::Path;

use plotters::prelude::*;

use super::style::{draw_legend, draw_log_time_mesh, figure, legend_swatch, panel, range};
use super::style::{Area, Series, ACTUAL, DESIRED, TAU, TAU_N};
use super::{PlotData, PlotError};

/// The smallest |e| the tracking-error panel's log axis shows (rad): an exact zero (the first
/// step) would have no place on it.
const ERROR_FLOOR_RAD: f64 = 1e-9;

/// Draws Fig. 4 (tracking and torques) of a run: one row of panels per joint (angle, τc,
/// τn with τ, and the tracking error |e| on a log scale, so that a 1 mrad error is seen).
pub fn fig4(data: &PlotData, png: &Path, title: &str) -> Result<(), PlotError> {
    let rows = data.dof;
    let height = 60 + 400 * rows as u32;
    figure(png, (2400, height), title, (rows, 4), |cells| {
        let t_range = data.t_first..data.t_last.max(data.t_first + 1e-9);
        let none: &[(f64, f64)] = &[];
        for j in 0..rows {
            let n = j + 1;
            let get = |prefix: &str| data.series(&format!("{prefix}{n}"));
            let s = Series::new;
            panel(
                &cells[4 * j],
                &format!("Joint {n}: angle"),
                "t (s)",
                &format!("q{n} (rad)"),
                &[
                    s(
                        format!("q{n} actual"),
                        ACTUAL,
                        false,
                        get("q").unwrap_or(none),
                    ),
                    s(
                        format!("q_des{n} desired"),
                        DESIRED,
                        true,
                        get("q_des").unwrap_or(none),
                    ),
                ],
                Some(t_range.clone()),
            )?;
            let tc: Vec<Series<'_>> = get("tau_c")
                .map(|tc| vec![s(format!("τc{n}"), ACTUAL, false, tc)])
                .unwrap_or_default();
            panel(
                &cells[4 * j + 1],
                &format!("Joint {n}: PD (CFC) torque"),
                "t (s)",
                &format!("τc{n} (N·m)"),
                &tc,
                Some(t_range.clone()),
            )?;
            let mut torques = vec![s(
                format!("τ{n} applied"),
                TAU,
                false,
                get("tau").unwrap_or(none),
            )];
            if let Some(tn) = get("tau_n") {
                torques[0].label = format!("τ{n} = τc{n} − τn{n}");
                torques.push(s(format!("τn{n}"), TAU_N, true, tn));
            }
            panel(
                &cells[4 * j + 2],
                &format!("Joint {n}: network and applied torque"),
                "t (s)",
                "torque (N·m)",
                &torques,
                Some(t_range.clone()),
            )?;
            error_panel(&cells[4 * j + 3], n, &data.abs_e[j], t_range.clone())?;
        }
        Ok(())
    })
}

/// Joint `n`'s tracking error |e| (mrad) over time on a log axis: each bucket's largest |e|.
fn error_panel(
    area: &Area<'_>,
    n: usize,
    abs_e: &[(f64, f64)],
    t_range: std::ops::Range<f64>,
) -> Result<(), String> {
    let pts: Vec<(f64, f64)> = abs_e
        .iter()
        .map(|&(t, e)| (t, 1e3 * e.max(ERROR_FLOOR_RAD)))
        .filter(|p| p.1.is_finite())
        .collect();
    let lo = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (lo / 1.5, (hi * 1.5).max(lo * 10.0))
    } else {
        (1e-3, 1e3)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(format!("Joint {n}: tracking error"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(t_range, (lo..hi).log_scale())
        .map_err(|e| e.to_string())?;
    draw_log_time_mesh(&mut chart, &format!("|e{n}| (mrad)"))?;
    let width = if pts.len() > 800 { 1 } else { 2 };
    chart
        .draw_series(LineSeries::new(
            pts,
            ShapeStyle::from(ACTUAL).stroke_width(width),
        ))
        .map_err(|e| e.to_string())?
        .label(format!("|e{n}|, largest per bucket"))
        .legend(legend_swatch(ACTUAL));
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 15)
}

/// Draws Fig. 5 (phase plane e–ė with s_p = 0) of a run, one panel per joint, the transient
/// (t < `transient_s`) and the rest of the run in two colours.
pub fn fig5(
    data: &PlotData,
    png: &Path,
    lambda: &[f64],
    transient_s: f64,
    title: &str,
) -> Result<(), PlotError> {
    let cols = data.dof.clamp(1, 3);
    let rows = data.dof.div_ceil(cols);
    let size = (800 * cols as u32, 60 + 640 * rows as u32);
    figure(png, size, title, (rows, cols), |cells| {
        for j in 0..data.dof {
            let n = j + 1;
            let phase = &data.phase[j];
            let pts: Vec<(f64, f64)> = phase.iter().map(|p| (p.1, p.2)).collect();
            let er = range(pts.iter().map(|p| p.0));
            let der = range(pts.iter().map(|p| p.1));
            // s_p = ė + λ e = 0, clipped to the ė range of the trajectory.
            let l = lambda[j];
            let line: Vec<(f64, f64)> = (0..=200)
                .map(|i| er.start + (er.end - er.start) * f64::from(i) / 200.0)
                .map(|e| (e, -l * e))
                .filter(|p| der.contains(&p.1))
                .collect();
            let split = phase
                .iter()
                .position(|p| p.0 >= transient_s)
                .unwrap_or(phase.len());
            let (before, after) = pts.split_at(split);
            let start = [pts.first().copied().unwrap_or((0.0, 0.0))];
            let s = Series::new;
            panel(
                &cells[j],
                &format!("Joint {n}: phase plane (λ = {l})"),
                &format!("e{n} (rad)"),
                &format!("ė{n} (rad/s)"),
                &[
                    s(format!("t < {transient_s} s"), ACTUAL, false, before),
                    s(format!("t ≥ {transient_s} s"), TAU_N, false, after),
                    s(format!("s_p{n} = ė{n} + λ e{n} = 0"), DESIRED, true, &line),
                    s("start (t = 0)".into(), BLACK, false, &start),
                ],
                Some(er),
            )?;
        }
        Ok(())
    })
}
