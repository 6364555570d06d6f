//! Figures of a run, drawn from its `trajectory.csv` (so they show exactly what was logged):
//!
//! * `fig4_tracking.png`, the paper's Fig. 4: desired (dashed) and actual (solid) angles, τc,
//!   and τn with τ, per joint;
//! * `fig5_phase.png`, the paper's Fig. 5: the phase plane e–ė per joint with the line s_p = 0;
//! * `network.png`, drawn from `network.csv` when `log.network = true`: weight norms,
//!   saturation, Σ A_i w2_i² and the two terms of identity (15) per joint.
//!
//! Text uses DejaVu Sans (Debian's `fonts-dejavu-core`, installed by `scripts/setup.sh`),
//! loaded from disk, so no fontconfig is needed on a headless machine. `SMFEL_FONT` names
//! another TTF file.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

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

/// Loads the plot font once (from `SMFEL_FONT` or the default path); an error names the file.
/// A run calls it before it starts, so a missing font is found before the simulation.
pub fn ensure_font() -> Result<(), PlotError> {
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

/// Curves are cut into at most this many buckets; each bucket keeps its minimum and its
/// maximum sample, so chattering survives decimation instead of aliasing away.
const MAX_BUCKETS: usize = 2000;

/// Decimates one curve by min/max buckets.
#[derive(Debug, Clone, Default, PartialEq)]
struct Curve {
    points: Vec<(f64, f64)>,
    lo: (f64, f64),
    hi: (f64, f64),
}

impl Curve {
    fn add(&mut self, first_in_bucket: bool, t: f64, v: f64) {
        if first_in_bucket {
            self.lo = (t, v);
            self.hi = (t, v);
        } else {
            if v < self.lo.1 {
                self.lo = (t, v);
            }
            if v > self.hi.1 {
                self.hi = (t, v);
            }
        }
    }

    fn close_bucket(&mut self) {
        let (a, b) = if self.lo.0 <= self.hi.0 {
            (self.lo, self.hi)
        } else {
            (self.hi, self.lo)
        };
        self.points.push(a);
        if b.0 != a.0 {
            self.points.push(b);
        }
    }
}

/// A run's curves, decimated by min/max buckets, read from its CSV by column name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotData {
    dof: usize,
    /// (column name, curve), for every plotted column present in the CSV.
    series: Vec<(String, Curve)>,
    /// (t, e, ė) per joint: each bucket's extreme samples in e and in ė.
    phase: Vec<Vec<(f64, f64, f64)>>,
    t_first: f64,
    t_last: f64,
}

impl PlotData {
    /// Reads a run's `trajectory.csv` for an arm of `dof` joints (two passes: count, then
    /// bucket). Columns `q_j, q_des_j, tau_j, e_j, de_j` must be there; `tau_c_j`, `tau_n_j`
    /// are drawn when present.
    pub fn from_csv(csv: &Path, dof: usize) -> Result<Self, PlotError> {
        let fail = |reason: String| PlotError::Read {
            path: csv.to_path_buf(),
            reason,
        };
        let open = || csv::Reader::from_path(csv).map_err(|e| fail(e.to_string()));
        let n = open()?.records().count();
        let bucket = n.div_ceil(MAX_BUCKETS).max(1);
        let mut reader = open()?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| fail(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        let col = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| col(name).ok_or_else(|| fail(format!("no column `{name}`")));
        let t_col = need("t")?;
        let mut wanted: Vec<(String, usize)> = Vec::new();
        let mut phase_cols = Vec::with_capacity(dof);
        for j in 1..=dof {
            for prefix in ["q", "q_des", "tau"] {
                let name = format!("{prefix}{j}");
                wanted.push((name.clone(), need(&name)?));
            }
            for prefix in ["tau_c", "tau_n"] {
                let name = format!("{prefix}{j}");
                if let Some(c) = col(&name) {
                    wanted.push((name, c));
                }
            }
            phase_cols.push((need(&format!("e{j}"))?, need(&format!("de{j}"))?));
        }
        let mut data = PlotData {
            dof,
            series: wanted
                .iter()
                .map(|(name, _)| (name.clone(), Curve::default()))
                .collect(),
            phase: vec![Vec::new(); dof],
            ..PlotData::default()
        };
        let mut phase_ext: Vec<[Option<(f64, f64, f64)>; 4]> = vec![[None; 4]; dof];
        let mut record = csv::StringRecord::new();
        let mut i = 0usize;
        while reader
            .read_record(&mut record)
            .map_err(|e| fail(e.to_string()))?
        {
            let get = |c: usize| -> Result<f64, PlotError> {
                record
                    .get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .ok_or_else(|| fail(format!("row {}: not a number in column {c}", i + 1)))
            };
            let t = get(t_col)?;
            if i == 0 {
                data.t_first = t;
            }
            data.t_last = t;
            let first_in_bucket = i.is_multiple_of(bucket);
            for ((_, c), (_, curve)) in wanted.iter().zip(data.series.iter_mut()) {
                curve.add(first_in_bucket, t, get(*c)?);
            }
            for (j, slots) in phase_ext.iter_mut().enumerate() {
                let (e, de) = (get(phase_cols[j].0)?, get(phase_cols[j].1)?);
                let p = (t, e, de);
                if first_in_bucket {
                    *slots = [Some(p); 4];
                } else {
                    let keep = |slot: &mut Option<(f64, f64, f64)>, better: bool| {
                        if better {
                            *slot = Some(p);
                        }
                    };
                    let cur = *slots;
                    keep(&mut slots[0], cur[0].is_some_and(|c| e < c.1));
                    keep(&mut slots[1], cur[1].is_some_and(|c| e > c.1));
                    keep(&mut slots[2], cur[2].is_some_and(|c| de < c.2));
                    keep(&mut slots[3], cur[3].is_some_and(|c| de > c.2));
                }
            }
            let last_in_bucket = (i + 1).is_multiple_of(bucket) || i + 1 == n;
            if last_in_bucket {
                for (_, curve) in data.series.iter_mut() {
                    curve.close_bucket();
                }
                for (j, slots) in phase_ext.iter().enumerate() {
                    let mut pts: Vec<(f64, f64, f64)> = slots.iter().flatten().copied().collect();
                    pts.sort_by(|x, y| x.0.total_cmp(&y.0));
                    pts.dedup_by(|x, y| x.0 == y.0);
                    data.phase[j].extend(pts);
                }
            }
            i += 1;
        }
        Ok(data)
    }

    fn series(&self, name: &str) -> Option<&[(f64, f64)]> {
        self.series
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| c.points.as_slice())
    }
}

/// Where a curve of [`PlotRecorder`] takes its values from.
#[derive(Debug, Clone, Copy)]
enum Source {
    Q,
    QDes,
    Tau,
    Channel(usize),
}

/// Builds a run's [`PlotData`] while the loop runs, from every step, so that the figures need
/// no log on disk (any `log.every`, any `log.trajectory`) and the log is never read back. Its
/// buckets are those [`PlotData::from_csv`] makes of a complete log of `steps` rows (the same
/// curves, sample for sample); memory is bounded by the bucket count, not the duration, and it
/// allocates nothing per step (every curve is reserved for its buckets at creation).
#[derive(Debug)]
pub struct PlotRecorder {
    data: PlotData,
    sources: Vec<(Source, usize)>,
    bucket: u64,
    phase_ext: Vec<[(f64, f64, f64); 4]>,
    i: u64,
    open: bool,
}

impl PlotRecorder {
    /// A recorder for a run of `steps` control steps of an arm of `dof` joints whose
    /// controller has `channels` (`tau_c`, `tau_n` are drawn when present).
    pub fn new(dof: usize, steps: u64, channels: &[&str]) -> Self {
        let bucket = (steps as usize).div_ceil(MAX_BUCKETS).max(1) as u64;
        let buckets = (steps.div_ceil(bucket) as usize).max(1) + 1;
        let channel = |name: &str| channels.iter().position(|c| *c == name);
        let mut sources = Vec::new();
        let mut series = Vec::new();
        for j in 0..dof {
            let mut add = |name: &str, source: Source| {
                sources.push((source, j));
                series.push((
                    format!("{name}{}", j + 1),
                    Curve {
                        points: Vec::with_capacity(2 * buckets),
                        ..Curve::default()
                    },
                ));
            };
            add("q", Source::Q);
            add("q_des", Source::QDes);
            add("tau", Source::Tau);
            for name in ["tau_c", "tau_n"] {
                if let Some(k) = channel(name) {
                    add(name, Source::Channel(k));
                }
            }
        }
        PlotRecorder {
            data: PlotData {
                dof,
                series,
                phase: (0..dof).map(|_| Vec::with_capacity(4 * buckets)).collect(),
                ..PlotData::default()
            },
            sources,
            bucket,
            phase_ext: vec![[(0.0, 0.0, 0.0); 4]; dof],
            i: 0,
            open: false,
        }
    }

    fn close_bucket(&mut self) {
        for (_, curve) in self.data.series.iter_mut() {
            curve.close_bucket();
        }
        for (j, slots) in self.phase_ext.iter_mut().enumerate() {
            slots.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
            let phase = &mut self.data.phase[j];
            for (k, p) in slots.iter().enumerate() {
                if k == 0 || p.0 != slots[k - 1].0 {
                    phase.push(*p);
                }
            }
        }
        self.open = false;
    }

    /// The curves, the last bucket closed.
    pub fn finish(mut self) -> PlotData {
        if self.open {
            self.close_bucket();
        }
        self.data
    }
}

impl crate::sim::Observer for PlotRecorder {
    fn observe(&mut self, step: &crate::sim::Step<'_>) -> Result<(), crate::sim::WriteError> {
        let input = step.input;
        let t = input.t_s;
        if self.i == 0 {
            self.data.t_first = t;
        }
        self.data.t_last = t;
        let first = self.i.is_multiple_of(self.bucket);
        for ((source, j), (_, curve)) in self.sources.iter().zip(self.data.series.iter_mut()) {
            let v = match source {
                // The plant's true angle, as trajectory.csv logs it (the controller may have
                // seen a noisy one).
                Source::Q => step.q_true[*j],
                Source::QDes => input.q_des[*j],
                Source::Tau => step.applied[*j],
                Source::Channel(k) => step.output.channel(*k)[*j],
            };
            curve.add(first, t, v);
        }
        for (j, slots) in self.phase_ext.iter_mut().enumerate() {
            // The true error, as trajectory.csv logs it: what the controller saw when its
            // measurement was exact, else q_des − q from the plant's true state.
            let true_error = |d: f64, x: f64, seen_x: f64, seen_e: f64| {
                if x == seen_x {
                    seen_e
                } else {
                    d - x
                }
            };
            let p = (
                t,
                true_error(input.q_des[j], step.q_true[j], input.q[j], input.e[j]),
                true_error(input.dq_des[j], step.dq_true[j], input.dq[j], input.de[j]),
            );
            if first {
                *slots = [p; 4];
            } else {
                if p.1 < slots[0].1 {
                    slots[0] = p;
                }
                if p.1 > slots[1].1 {
                    slots[1] = p;
                }
                if p.2 < slots[2].2 {
                    slots[2] = p;
                }
                if p.2 > slots[3].2 {
                    slots[3] = p;
                }
            }
        }
        self.open = true;
        self.i += 1;
        if self.i.is_multiple_of(self.bucket) {
            self.close_bucket();
        }
        Ok(())
    }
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
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| e.to_string())
}

/// A legend entry's swatch: a short thick line in the series' colour.
fn legend_swatch(color: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| {
        PathElement::new(
            vec![(x, y), (x + 24, y)],
            ShapeStyle::from(color).stroke_width(3),
        )
    }
}

const ACTUAL: RGBColor = RGBColor(31, 119, 180);
const DESIRED: RGBColor = RGBColor(214, 39, 40);
const TAU_N: RGBColor = RGBColor(44, 160, 44);
const TAU: RGBColor = RGBColor(148, 103, 189);

/// One PNG: white background, a title, a grid of `(rows, cols)` panels filled by `body`.
fn figure(
    png: &Path,
    size: (u32, u32),
    title: &str,
    grid: (usize, usize),
    body: impl FnOnce(&[Area<'_>]) -> Result<(), String>,
) -> Result<(), PlotError> {
    ensure_font()?;
    let draw = || -> Result<(), String> {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 26))
            .map_err(|e| e.to_string())?;
        body(&root.split_evenly(grid))?;
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(|reason| PlotError::Draw {
        path: png.to_path_buf(),
        reason,
    })
}

/// Draws Fig. 4 (tracking and torques) of a run: one row of panels per joint (angle, τc,
/// τn with τ).
pub fn fig4(data: &PlotData, png: &Path, title: &str) -> Result<(), PlotError> {
    let rows = data.dof;
    let height = 60 + 400 * rows as u32;
    figure(png, (1800, height), title, (rows, 3), |cells| {
        let t_range = data.t_first..data.t_last.max(data.t_first + 1e-9);
        let none: &[(f64, f64)] = &[];
        for j in 0..rows {
            let n = j + 1;
            let get = |prefix: &str| data.series(&format!("{prefix}{n}"));
            let s = Series::new;
            panel(
                &cells[3 * j],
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
                &cells[3 * j + 1],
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
                &cells[3 * j + 2],
                &format!("Joint {n}: network and applied torque"),
                "t (s)",
                "torque (N·m)",
                &torques,
                Some(t_range.clone()),
            )?;
        }
        Ok(())
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_extremes_of_a_chattering_signal() {
        // 10 000 rows of a period-2 chatter: a stride would alias it to a constant.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let header = crate::log::columns(2, crate::control::FEL_CHANNELS);
        let mut w = csv::Writer::from_path(&path).unwrap();
        w.write_record(&header).unwrap();
        for k in 0..10_000 {
            let chatter = if k % 2 == 0 { 100.0 } else { -100.0 };
            let row: Vec<String> = header
                .iter()
                .map(|name| match name.as_str() {
                    "t" => k as f64 * 1e-3,
                    "e1" => chatter * 1e-3,
                    "tau_c1" | "tau1" => chatter,
                    _ => 0.0,
                })
                .map(|v| v.to_string())
                .collect();
            w.write_record(&row).unwrap();
        }
        w.flush().unwrap();
        let data = PlotData::from_csv(&path, 2).unwrap();
        let tc = data.series("tau_c1").unwrap();
        assert!(tc.len() <= 2 * MAX_BUCKETS);
        assert!(tc.iter().filter(|p| p.1 == 100.0).count() >= MAX_BUCKETS - 1);
        assert!(tc.iter().filter(|p| p.1 == -100.0).count() >= MAX_BUCKETS - 1);
        assert!(tc.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        let e = &data.phase[0];
        assert!(e.iter().any(|p| p.1 > 0.0) && e.iter().any(|p| p.1 < 0.0));
        assert_eq!((data.t_first, data.t_last), (0.0, 9.999));
        assert!(
            PlotData::from_csv(&path, 3).is_err(),
            "a missing joint's columns"
        );
    }
}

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
        let mut chart = ChartBuilder::on(&left)
            .margin(16)
            .x_label_area_size(60)
            .y_label_area_size(120)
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
        let mut bar = ChartBuilder::on(&right)
            .caption(format!("{lo:.3}–{hi:.3}"), ("sans-serif", 14))
            .margin(16)
            .margin_top(20)
            .x_label_area_size(60)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, (lo..hi.max(lo * 1.0001)).log_scale())
            .map_err(|e| e.to_string())?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(12)
            .y_label_formatter(&|v| {
                let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
                format!("{v:.digits$}")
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
    fn the_log_scale_and_the_colours_span_the_range() {
        assert_eq!(log_position(1.0, 1.0, 100.0), 0.0);
        assert!((log_position(10.0, 1.0, 100.0) - 0.5).abs() < 1e-12);
        assert_eq!(log_position(100.0, 1.0, 100.0), 1.0);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(2.0), viridis(1.0));
    }
}

/// Named columns of a CSV, each decimated by min/max buckets like [`PlotData`]; non-finite
/// samples (a diagnostic that is undefined at the first step) are left out.
#[derive(Debug, Clone, Default)]
pub struct ColumnCurves {
    curves: Vec<(String, Vec<(f64, f64)>)>,
}

impl ColumnCurves {
    /// Reads `names` (and `t`) from `csv`; a missing column is an error naming it.
    pub fn from_csv(csv: &Path, names: &[String]) -> Result<Self, PlotError> {
        let fail = |reason: String| PlotError::Read {
            path: csv.to_path_buf(),
            reason,
        };
        let open = || csv::Reader::from_path(csv).map_err(|e| fail(e.to_string()));
        let n = open()?.records().count();
        let bucket = n.div_ceil(MAX_BUCKETS).max(1);
        let mut reader = open()?;
        let header = reader.headers().map_err(|e| fail(e.to_string()))?.clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| fail(format!("no column `{name}`")))
        };
        let t_col = col("t")?;
        let cols = names
            .iter()
            .map(|n| col(n))
            .collect::<Result<Vec<_>, _>>()?;
        // Per column: the current bucket's (min, max) samples, then the closed points.
        type Extremes = Option<((f64, f64), (f64, f64))>;
        let mut open_bucket: Vec<Extremes> = vec![None; cols.len()];
        let mut points: Vec<Vec<(f64, f64)>> = vec![Vec::new(); cols.len()];
        let mut record = csv::StringRecord::new();
        let mut i = 0usize;
        while reader
            .read_record(&mut record)
            .map_err(|e| fail(e.to_string()))?
        {
            let get = |c: usize| record.get(c).and_then(|v| v.parse::<f64>().ok());
            let t = get(t_col).ok_or_else(|| fail(format!("row {}: no time", i + 1)))?;
            for (k, c) in cols.iter().enumerate() {
                let Some(v) = get(*c).filter(|v| v.is_finite()) else {
                    continue;
                };
                let slot = &mut open_bucket[k];
                *slot = Some(match *slot {
                    None => ((t, v), (t, v)),
                    Some((lo, hi)) => (
                        if v < lo.1 { (t, v) } else { lo },
                        if v > hi.1 { (t, v) } else { hi },
                    ),
                });
            }
            if (i + 1).is_multiple_of(bucket) || i + 1 == n {
                for (slot, pts) in open_bucket.iter_mut().zip(points.iter_mut()) {
                    if let Some((lo, hi)) = slot.take() {
                        let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
                        pts.push(a);
                        if b.0 != a.0 {
                            pts.push(b);
                        }
                    }
                }
            }
            i += 1;
        }
        Ok(ColumnCurves {
            curves: names.iter().cloned().zip(points).collect(),
        })
    }

    /// The decimated points of column `name` (empty when it was not read).
    pub fn get(&self, name: &str) -> &[(f64, f64)] {
        self.curves
            .iter()
            .find(|(n, _)| n == name)
            .map_or(&[], |(_, p)| p.as_slice())
    }
}

/// The columns of `network.csv` that [`network_figure`] draws, for joints 1..=`dof`.
pub fn network_figure_columns(dof: usize) -> Vec<String> {
    let mut out = Vec::new();
    for j in 1..=dof {
        for name in [
            "w1_norm",
            "w2_norm",
            "saturated_fraction",
            "sum_a_w2_sq",
            "dtau_n_weights",
            "dtau_n_inputs",
        ] {
            out.push(format!("{name}{j}"));
        }
    }
    out
}

/// Draws what the networks do along a run from its `network.csv`, one row of panels per joint:
/// the weight norms ‖W1‖ and ‖w2‖, the fraction of saturated hidden neurons (A_i below
/// `threshold` · B_A), Σ A_i w2_i², and the change of τn per step split as in identity (15)
/// into the output-weight (learning) term and the input-driven term.
pub fn network_figure(
    data: &ColumnCurves,
    dof: usize,
    threshold: f64,
    png: &Path,
    title: &str,
) -> Result<(), PlotError> {
    let height = 60 + 380 * dof as u32;
    figure(png, (2200, height), title, (dof, 4), |cells| {
        for j in 0..dof {
            let n = j + 1;
            let get = |name: &str| data.get(&format!("{name}{n}"));
            let s = Series::new;
            // The norms span orders of magnitude over a long run: drawn as log10.
            let log10 = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
                pts.iter()
                    .filter(|p| p.1 > 0.0)
                    .map(|&(t, v)| (t, v.log10()))
                    .collect()
            };
            let (w1, w2) = (log10(get("w1_norm")), log10(get("w2_norm")));
            panel(
                &cells[4 * j],
                &format!("Joint {n}: weight norms"),
                "t (s)",
                "log10 of the Frobenius norm",
                &[
                    s(format!("‖W1‖ joint {n}"), ACTUAL, false, &w1),
                    s(format!("‖w2‖ joint {n}"), DESIRED, true, &w2),
                ],
                None,
            )?;
            panel(
                &cells[4 * j + 1],
                &format!("Joint {n}: saturated hidden neurons"),
                "t (s)",
                "fraction",
                &[s(
                    format!("f′ < {threshold} B_A"),
                    TAU,
                    false,
                    get("saturated_fraction"),
                )],
                None,
            )?;
            panel(
                &cells[4 * j + 2],
                &format!("Joint {n}: effective gain factor"),
                "t (s)",
                "Σ A_i w2_i²",
                &[s("Σ A_i w2_i²".into(), TAU_N, false, get("sum_a_w2_sq"))],
                None,
            )?;
            panel(
                &cells[4 * j + 3],
                &format!("Joint {n}: Δτn per step, identity (15)"),
                "t (s)",
                "N·m per step",
                &[
                    s(
                        "input-driven term".into(),
                        DESIRED,
                        false,
                        get("dtau_n_inputs"),
                    ),
                    s(
                        "output-weight term".into(),
                        ACTUAL,
                        false,
                        get("dtau_n_weights"),
                    ),
                ],
                None,
            )?;
        }
        Ok(())
    })
}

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
fn compare_color(i: usize) -> RGBColor {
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
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(fig.y_label)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 16))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| e.to_string())?;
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
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .label_font(("sans-serif", 13))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.4))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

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
                chart
                    .configure_mesh()
                    .x_desc("t (s)")
                    .y_desc(*unit)
                    .y_label_formatter(&|v| format!("{v:.0e}"))
                    .label_style(("sans-serif", 14))
                    .axis_desc_style(("sans-serif", 16))
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(|e| e.to_string())?;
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
                    chart
                        .configure_series_labels()
                        .position(SeriesLabelPosition::UpperLeft)
                        .label_font(("sans-serif", 14))
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK.mix(0.4))
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod column_curve_tests {
    use super::*;

    #[test]
    fn buckets_keep_each_columns_extremes_and_skip_undefined_samples() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("n.csv");
        let mut text = String::from("t,a,b\n0,NaN,1\n");
        // 4999 more rows: more than MAX_BUCKETS, so rows are bucketed in pairs or more.
        for k in 1..5000 {
            let spike = if k == 2345 { 1e6 } else { 0.0 };
            text.push_str(&format!("{k},{},{}\n", k as f64 + spike, -(k as f64)));
        }
        std::fs::write(&path, text).unwrap();
        let c = ColumnCurves::from_csv(&path, &["a".into(), "b".into()]).unwrap();
        let a = c.get("a");
        assert!(a.iter().all(|p| p.1.is_finite()), "NaN left out");
        assert!(a.len() <= 2 * MAX_BUCKETS);
        assert!(
            a.contains(&(2345.0, 2345.0 + 1e6)),
            "a one-row spike survives"
        );
        assert_eq!(c.get("b").first(), Some(&(0.0, 1.0)));
        assert_eq!(c.get("b").last(), Some(&(4999.0, -4999.0)));
        assert!(ColumnCurves::from_csv(&path, &["zz".into()]).is_err());
    }
}
