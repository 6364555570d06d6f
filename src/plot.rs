//! Figures of a run, drawn from its `trajectory.csv` (so they show exactly what was logged):
//!
//! * `fig4_tracking.png`, the paper's Fig. 4: desired (dashed) and actual (solid) angles, τc,
//!   and τn with τ, per joint;
//! * `fig5_phase.png`, the paper's Fig. 5: the phase plane e–ė per joint with the line s_p = 0.
//!
//! Text uses DejaVu Sans (Debian's `fonts-dejavu-core`, installed by `scripts/setup.sh`),
//! loaded from disk, so no fontconfig is needed on a headless machine. `SMFEL_FONT` names
//! another TTF file.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::record::Row;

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

static FONT: OnceLock<Result<(), PlotError>> = OnceLock::new();

fn ensure_font() -> Result<(), PlotError> {
    let result = FONT.get_or_init(|| {
        let path = std::env::var_os("SMFEL_FONT")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(DEFAULT_FONT));
        let fail = |reason: String| PlotError::Font {
            path: path.clone(),
            reason,
        };
        let bytes = std::fs::read(&path).map_err(|e| fail(e.to_string()))?;
        // Registered once per process for the lifetime of the program.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| fail("not a TrueType font".into()))
    });
    match result {
        Ok(()) => Ok(()),
        Err(PlotError::Font { path, reason }) => Err(PlotError::Font {
            path: path.clone(),
            reason: reason.clone(),
        }),
        Err(_) => unreachable!("only font errors are cached"),
    }
}

/// At most this many points per curve; longer runs are decimated evenly.
const MAX_POINTS: usize = 4000;

/// Reads `csv`, keeping at most [`MAX_POINTS`] evenly spaced rows (and always the last).
pub fn read_rows(csv: &Path) -> Result<Vec<Row>, PlotError> {
    let fail = |reason: String| PlotError::Read {
        path: csv.to_path_buf(),
        reason,
    };
    let mut reader = csv::Reader::from_path(csv).map_err(|e| fail(e.to_string()))?;
    let mut rows = Vec::new();
    for row in reader.deserialize::<Row>() {
        rows.push(row.map_err(|e| fail(e.to_string()))?);
    }
    if rows.len() > MAX_POINTS {
        let stride = rows.len().div_ceil(MAX_POINTS);
        let last = *rows.last().expect("non-empty");
        rows = rows.into_iter().step_by(stride).collect();
        if rows.last() != Some(&last) {
            rows.push(last);
        }
    }
    Ok(rows)
}

fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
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

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

struct Series<'s> {
    label: String,
    color: RGBColor,
    dashed: bool,
    points: &'s [(f64, f64)],
}

impl<'s> Series<'s> {
    fn new(label: String, color: RGBColor, dashed: bool, points: &'s [(f64, f64)]) -> Self {
        Series {
            label,
            color,
            dashed,
            points,
        }
    }
}

fn panel(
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
        let style = ShapeStyle::from(s.color).stroke_width(2);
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
        drawn.label(s.label.clone()).legend(move |(x, y)| {
            PathElement::new(
                vec![(x, y), (x + 24, y)],
                ShapeStyle::from(color).stroke_width(3),
            )
        });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| e.to_string())
}

const ACTUAL: RGBColor = RGBColor(31, 119, 180);
const DESIRED: RGBColor = RGBColor(214, 39, 40);
const TAU_N: RGBColor = RGBColor(44, 160, 44);
const TAU: RGBColor = RGBColor(148, 103, 189);

/// Draws Fig. 4 (tracking and torques) of a run from its rows.
pub fn fig4(rows: &[Row], png: &Path, title: &str) -> Result<(), PlotError> {
    ensure_font()?;
    let draw = || -> Result<(), String> {
        let root = BitMapBackend::new(png, (1600, 1250)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 26))
            .map_err(|e| e.to_string())?;
        let cells = root.split_evenly((3, 2));
        let pick = |f: &dyn Fn(&Row) -> f64| rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
        let t_range =
            rows.first().map(|r| r.t).unwrap_or(0.0)..rows.last().map(|r| r.t).unwrap_or(1.0);
        for j in 0..2 {
            let n = j + 1;
            let q = pick(&|r| if j == 0 { r.q1 } else { r.q2 });
            let qd = pick(&|r| if j == 0 { r.q_des1 } else { r.q_des2 });
            let tc = pick(&|r| if j == 0 { r.tau_c1 } else { r.tau_c2 });
            let tn = pick(&|r| if j == 0 { r.tau_n1 } else { r.tau_n2 });
            let tau = pick(&|r| if j == 0 { r.tau1 } else { r.tau2 });
            let s = Series::new;
            panel(
                &cells[j],
                &format!("Joint {n}: angle"),
                "t (s)",
                &format!("q{n} (rad)"),
                &[
                    s(format!("q{n} actual"), ACTUAL, false, &q),
                    s(format!("q_des{n} desired"), DESIRED, true, &qd),
                ],
                Some(t_range.clone()),
            )?;
            panel(
                &cells[2 + j],
                &format!("Joint {n}: PD (CFC) torque"),
                "t (s)",
                &format!("τc{n} (N·m)"),
                &[s(format!("τc{n}"), ACTUAL, false, &tc)],
                Some(t_range.clone()),
            )?;
            panel(
                &cells[4 + j],
                &format!("Joint {n}: network and applied torque"),
                "t (s)",
                "torque (N·m)",
                &[
                    s(format!("τ{n} = τc{n} − τn{n}"), TAU, false, &tau),
                    s(format!("τn{n}"), TAU_N, true, &tn),
                ],
                Some(t_range.clone()),
            )?;
        }
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(|reason| PlotError::Draw {
        path: png.to_path_buf(),
        reason,
    })
}

/// Draws Fig. 5 (phase plane e–ė with s_p = 0) of a run from its rows, the transient
/// (t < `transient_s`) and the rest of the run in two colours.
pub fn fig5(
    rows: &[Row],
    png: &Path,
    lambda: [f64; 2],
    transient_s: f64,
    title: &str,
) -> Result<(), PlotError> {
    ensure_font()?;
    let draw = || -> Result<(), String> {
        let root = BitMapBackend::new(png, (1600, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 26))
            .map_err(|e| e.to_string())?;
        let cells = root.split_evenly((1, 2));
        for j in 0..2 {
            let n = j + 1;
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| if j == 0 { (r.e1, r.de1) } else { (r.e2, r.de2) })
                .collect();
            let er = range(pts.iter().map(|p| p.0));
            let der = range(pts.iter().map(|p| p.1));
            // s_p = ė + λ e = 0, clipped to the ė range of the trajectory.
            let l = lambda[j];
            let line: Vec<(f64, f64)> = (0..=200)
                .map(|i| er.start + (er.end - er.start) * f64::from(i) / 200.0)
                .map(|e| (e, -l * e))
                .filter(|p| der.contains(&p.1))
                .collect();
            let split = rows
                .iter()
                .position(|r| r.t >= transient_s)
                .unwrap_or(rows.len());
            let (before, after) = pts.split_at(split);
            let start = [pts[0]];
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
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(|reason| PlotError::Draw {
        path: png.to_path_buf(),
        reason,
    })
}
