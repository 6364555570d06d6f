//! The keys added after the first configs, with defaults in code so that a complete config
//! file written before them (such as `configs/paper.toml`) still reads: `[log]`, `nn.eta`,
//! `nn.freeze_after_s`. Their range checks run with the config's ([`check`]). The ablation
//! controllers' tables (`[pid]`, `[smc]`) are their own ([`crate::config::Table`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::value::{check_each, check_range, Range};
use super::{Config, ConfigError, PerJoint};
pub use crate::control::pid::PidConfig;
pub use crate::control::smc::SmcConfig;

/// `[log]`: optional per-step files beside `trajectory.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// Compute the networks' diagnostics: write `network.csv` per step and the summary's
    /// `network` key (default false; only the `smfel` and `fel_gradient` controllers have
    /// them; they cost one more forward pass per joint and step).
    #[serde(default)]
    pub network: bool,
    /// Write `seconds.csv`: per second and joint, max |τ|, RMS and max |e|, the τc share and
    /// the weight norms at the end of the second, over every step (default false; see
    /// [`crate::log::seconds`]). Turns on the networks' diagnostics, as `network` does.
    #[serde(default)]
    pub seconds: bool,
    /// Write one trajectory row every `every` control steps: steps 0, N, 2N, … (default 1,
    /// every step; `--log-every N`). Metrics, claims and figures still see every step.
    #[serde(default = "every_step", skip_serializing_if = "is_every_step")]
    pub every: u64,
    /// The trajectory log's format (default "csv"; `--log-format`).
    #[serde(default, skip_serializing_if = "is_csv")]
    pub trajectory: crate::log::binary::TrajectoryFormat,
    /// The run's figures' format: "png" (default), "svg" or "pdf" (a build with the cargo
    /// feature `pdf`); `fig4_tracking.svg` and so on.
    #[serde(default, skip_serializing_if = "is_png")]
    pub figures: FigureFormat,
}

/// What a build without the `pdf` feature says about a PDF figure.
pub const PDF_NEEDS_FEATURE: &str = "PDF figures need smfel built with the `pdf` feature \
     (cargo install --locked --path . --features pdf); \"svg\" needs nothing";

/// A figure's file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureFormat {
    /// PNG, raster (the default).
    #[default]
    Png,
    /// SVG, vector, for papers.
    Svg,
    /// PDF, vector, for papers: the SVG converted by svg2pdf (cargo feature `pdf`).
    Pdf,
}

impl FigureFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            FigureFormat::Png => "png",
            FigureFormat::Svg => "svg",
            FigureFormat::Pdf => "pdf",
        }
    }

    /// The format a figure file's extension asks for: `svg` and `pdf` (any case) are SVG and
    /// PDF, everything else PNG.
    pub fn of_path(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("svg") => FigureFormat::Svg,
            Some(e) if e.eq_ignore_ascii_case("pdf") => FigureFormat::Pdf,
            _ => FigureFormat::Png,
        }
    }

    /// Whether this build can draw the format; the reason when it cannot.
    pub fn available(self) -> Result<(), String> {
        if self == FigureFormat::Pdf && !cfg!(feature = "pdf") {
            return Err(PDF_NEEDS_FEATURE.into());
        }
        Ok(())
    }

    /// `name` (a figure's PNG file name, e.g. `fig4_tracking.png`) with this format's
    /// extension.
    pub fn file_name(self, name: &str) -> String {
        let stem = name.strip_suffix(".png").unwrap_or(name);
        format!("{stem}.{}", self.extension())
    }
}

fn every_step() -> u64 {
    1
}
fn is_every_step(n: &u64) -> bool {
    *n == 1
}
fn is_png(f: &FigureFormat) -> bool {
    *f == FigureFormat::Png
}
fn is_csv(f: &crate::log::binary::TrajectoryFormat) -> bool {
    *f == crate::log::binary::TrajectoryFormat::Csv
}

impl Default for LogConfig {
    fn default() -> Self {
        LogConfig {
            network: false,
            seconds: false,
            every: every_step(),
            trajectory: crate::log::binary::TrajectoryFormat::Csv,
            figures: FigureFormat::Png,
        }
    }
}

/// Default of `nn.eta`.
pub(crate) fn nn_eta() -> PerJoint {
    PerJoint::All(DEFAULT_ETA)
}

/// The default learning rate η of `fel_gradient` (see `nn.eta`), from a sweep on the paper's
/// arm (MuJoCo, default config, η in 0.1, 1, 2, 3, 5, 10, 15, 20, 30, 100): η ≥ 10 diverges
/// within 12 s (η ≥ 30 within 4 s); η = 2, 3, 5 run 30 s with the weight norms not growing
/// over the last quarter. The default is a third of the smallest diverging value; RMS e after
/// the transient at 4 s is then 3.6e-5 and 2.6e-4 rad (η = 5: 1.4e-5, 5.2e-5; η = 1: 3.9e-3,
/// 6.6e-3).
pub const DEFAULT_ETA: f64 = 3.0;

/// Range checks of these keys, run with the config's own ([`Config::validate`]); the first
/// violation is reported with its key.
pub fn check(config: &Config, origin: &str) -> Result<(), ConfigError> {
    let bad = |key: String, message: String| ConfigError::Key {
        origin: origin.to_string(),
        key,
        message,
    };
    check_each(origin, "nn.eta", &config.nn.eta, Range::NonNegative)?;
    if let Some(t) = config.nn.freeze_after_s {
        check_range(origin, "nn.freeze_after_s", t, Range::NonNegative, None)?;
    }
    if config.log.every == 0 {
        return Err(bad(
            "log.every".into(),
            "must be a whole number >= 1 (1 logs every step), got 0".into(),
        ));
    }
    Ok(())
}
