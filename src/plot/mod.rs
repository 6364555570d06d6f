//! Figures of a run, drawn from its `trajectory.csv` (so they show exactly what was logged):
//!
//! * `fig4_tracking.png`, the paper's Fig. 4: desired (dashed) and actual (solid) angles, τc,
//!   and τn with τ, per joint;
//! * `fig5_phase.png`, the paper's Fig. 5: the phase plane e–ė per joint with the line s_p = 0;
//! * `network.png`, drawn from `network.csv` when `log.network = true`: weight norms,
//!   saturation, Σ A_i w2_i² and the two terms of identity (15) per joint;
//! * `robustness_curves.png` of `smfel compare --levels`: RMS e against each criterion's
//!   magnitude ([`robustness_curves`]).
//!
//! Any figure is drawn as PNG, SVG or PDF, by its file's extension ([`FigureFormat`]).
//!
//! Text uses DejaVu Sans (Debian's `fonts-dejavu-core`, installed by `scripts/setup.sh`),
//! loaded from disk, so no fontconfig is needed on a headless machine. `SMFEL_FONT` names
//! another TTF file.

mod backend;
mod compare;
mod data;
mod heatmap;
mod long_horizon;
mod network;
mod paper;
mod pdf;
mod robustness;
mod style;

pub use self::backend::FigureFormat;
pub use self::compare::{compare_errors, CompareCurve, CompareErrors};
pub use self::data::{PlotData, PlotRecorder};
pub use self::heatmap::{heatmap, HeatCell, HeatMap};
pub use self::long_horizon::{long_horizon, LongRun};
pub use self::network::{network_figure, network_figure_columns, ColumnCurves};
pub use self::paper::{fig4, fig5};
pub use self::robustness::{robustness_curves, RobustnessCurves, RobustnessPanel};
pub use self::style::{ensure_font, PlotError, DEFAULT_FONT};
