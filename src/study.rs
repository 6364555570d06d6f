//! Parameter sweeps (`smfel sweep`): one full experiment per value of one config key, run in
//! parallel, each in its own folder, with one `sweep.csv` row per run.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use rayon::prelude::*;
use serde::Serialize;

use crate::config::{Config, ConfigError};
use crate::experiment::{self, PlantKind, RunError, RunOptions};
use crate::record::WriteError;
use crate::sim::Status;

/// A sweep to run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The MJCF model.
    pub model: PathBuf,
    /// Config file laid over the defaults.
    pub config: Option<PathBuf>,
    /// `--set key=value` overrides applied before the swept key.
    pub sets: Vec<String>,
    /// The dotted key to sweep, e.g. `nn.alpha`.
    pub param: String,
    /// Its values, as `--set` would take them.
    pub values: Vec<String>,
    /// Output folder: `sweep.csv` and one sub-folder per value.
    pub out_dir: PathBuf,
    /// Overwrite existing results.
    pub force: bool,
    /// Plant to drive.
    pub plant: PlantKind,
    /// Draw each run's figures.
    pub plots: bool,
}

/// One row of `sweep.csv` (empty cells where a metric does not exist).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(missing_docs)]
pub struct SweepRow {
    pub param: String,
    pub value: String,
    pub status: String,
    pub rows: u64,
    pub rms_e1_rad: Option<f64>,
    pub rms_e2_rad: Option<f64>,
    pub tau_c_share1: Option<f64>,
    pub tau_c_share2: Option<f64>,
    pub tau_c_eliminated_from1_s: Option<f64>,
    pub tau_c_eliminated_from2_s: Option<f64>,
    pub hitting_time1_s: Option<f64>,
    pub hitting_time2_s: Option<f64>,
    pub condition_11_holds1: Option<bool>,
    pub condition_11_holds2: Option<bool>,
    pub pd_rms_e1_rad: Option<f64>,
    pub pd_rms_e2_rad: Option<f64>,
    pub folder: String,
}

/// Why a sweep could not run or save.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// No values, or a malformed parameter.
    #[error("sweep: {0}")]
    Usage(String),
    /// A value makes an invalid config.
    #[error("sweep value {value}: {source}")]
    Config {
        /// The value.
        value: String,
        /// The config error, naming the key.
        source: ConfigError,
    },
    /// A run could not start or save.
    #[error("sweep value {value}: {source}")]
    Run {
        /// The value.
        value: String,
        /// The run error.
        source: RunError,
    },
    /// sweep.csv already exists.
    #[error("{}: already exists; pass --force to overwrite it or choose another --out", path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// Writing sweep.csv failed.
    #[error(transparent)]
    Output(#[from] WriteError),
}

/// What a sweep reports.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// One row per value, in the order given.
    pub rows: Vec<SweepRow>,
    /// Where `sweep.csv` is.
    pub csv: PathBuf,
    /// Whether a signal stopped any run.
    pub interrupted: bool,
}

fn folder_name(param: &str, value: &str) -> String {
    let clean: String = format!("{param}={value}")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "=.-_".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    clean
}

fn row_of(param: &str, value: &str, folder: &Path, summary: &crate::record::Summary) -> SweepRow {
    let m = &summary.metrics;
    let th = summary.theorem.as_ref();
    let base = summary.baseline.as_ref().map(|b| &b.metrics);
    let status = match &summary.status {
        Status::Completed => "completed",
        Status::Diverged { .. } => "diverged",
        Status::OutputFailed { .. } => "output_failed",
        Status::Interrupted { .. } => "interrupted",
    };
    SweepRow {
        param: param.to_string(),
        value: value.to_string(),
        status: status.to_string(),
        rows: summary.rows,
        rms_e1_rad: m[0].rms_e_after_rad,
        rms_e2_rad: m[1].rms_e_after_rad,
        tau_c_share1: m[0].tau_c_share_after,
        tau_c_share2: m[1].tau_c_share_after,
        tau_c_eliminated_from1_s: m[0].tau_c_eliminated_from_s,
        tau_c_eliminated_from2_s: m[1].tau_c_eliminated_from_s,
        hitting_time1_s: m[0].hitting_time_s,
        hitting_time2_s: m[1].hitting_time_s,
        condition_11_holds1: th.map(|t| t[0].condition_11_holds),
        condition_11_holds2: th.map(|t| t[1].condition_11_holds),
        pd_rms_e1_rad: base.and_then(|b| b[0].rms_e_after_rad),
        pd_rms_e2_rad: base.and_then(|b| b[1].rms_e_after_rad),
        folder: folder.display().to_string(),
    }
}

/// Runs the sweep. Every value's config is resolved (and validated) before any run starts.
pub fn sweep(opts: &SweepOptions, stop: &AtomicBool) -> Result<SweepReport, SweepError> {
    if opts.values.is_empty() {
        return Err(SweepError::Usage(
            "--values needs at least one value".into(),
        ));
    }
    if opts.param.is_empty() || opts.param.contains('=') {
        return Err(SweepError::Usage(format!(
            "--param `{}` must be a dotted key such as nn.alpha",
            opts.param
        )));
    }
    let mut configs: Vec<(String, Config)> = Vec::with_capacity(opts.values.len());
    for value in &opts.values {
        let mut sets = opts.sets.clone();
        sets.push(format!("{}={value}", opts.param));
        let config =
            Config::load(opts.config.as_deref(), &sets).map_err(|source| SweepError::Config {
                value: value.clone(),
                source,
            })?;
        configs.push((value.clone(), config));
    }
    let csv_path = opts.out_dir.join("sweep.csv");
    if csv_path.exists() && !opts.force {
        return Err(SweepError::Exists { path: csv_path });
    }
    std::fs::create_dir_all(&opts.out_dir).map_err(|source| WriteError {
        path: opts.out_dir.clone(),
        source,
    })?;

    let results: Vec<Result<SweepRow, SweepError>> = configs
        .into_par_iter()
        .map(|(value, config)| {
            let folder = opts.out_dir.join(folder_name(&opts.param, &value));
            let run = RunOptions {
                model: opts.model.clone(),
                config,
                out_dir: folder.clone(),
                force: opts.force,
                plant: opts.plant,
                plots: opts.plots,
            };
            match experiment::run(&run, stop, &mut ()) {
                Ok(report) => Ok(row_of(&opts.param, &value, &folder, &report.summary)),
                Err(source) => Err(SweepError::Run { value, source }),
            }
        })
        .collect();

    // Rows of every run that finished are saved even when another run failed.
    let mut rows = Vec::with_capacity(results.len());
    let mut first_error = None;
    for result in results {
        match result {
            Ok(row) => rows.push(row),
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    write_rows(&csv_path, &rows)?;
    if let Some(e) = first_error {
        return Err(e);
    }
    let interrupted = rows.iter().any(|r| r.status == "interrupted");
    Ok(SweepReport {
        rows,
        csv: csv_path,
        interrupted,
    })
}

fn write_rows(path: &Path, rows: &[SweepRow]) -> Result<(), WriteError> {
    let err = |source: std::io::Error| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let to_io = |e: csv::Error| match e.into_kind() {
        csv::ErrorKind::Io(io) => io,
        other => std::io::Error::other(format!("{other:?}")),
    };
    let mut writer = csv::Writer::from_path(path).map_err(|e| err(to_io(e)))?;
    for row in rows {
        writer.serialize(row).map_err(|e| err(to_io(e)))?;
    }
    writer.flush().map_err(err)
}
