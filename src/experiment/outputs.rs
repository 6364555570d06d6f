//! What a run writes after its loop: the figures and the summary, each recorded with its
//! state (written, skipped, failed) in the summary's `outputs`.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DVector;

use super::observers::Staged;
use super::{
    output_error, RunError, RunOptions, RunReport, FIG4_PNG, FIG5_PNG, NETWORK_CSV, NETWORK_PNG,
    REPORT_HTML, SECONDS_CSV, SUMMARY_JSON, TRAJECTORY_CSV,
};
use crate::config::{Config, PerJoint};
use crate::control::fel::SATURATION_THRESHOLD;
use crate::control::pd::Pd;
use crate::log::NetworkSummary;
use crate::output::OutputDir;
use crate::plot::{self, PlotData, PlotError};
use crate::report::summary::OutputState;
use crate::report::Summary;
use crate::sim::{Phase, SimParams, Status, WriteError};

/// `summary.json` with the `network` key after the summary's own keys, for the controllers
/// with networks. (The key would belong in [`Summary`] itself; it is added here so that the
/// report module, which another line of work is changing, stays untouched. [`Summary`] reads
/// such a file back, ignoring the key.)
pub(super) fn write_summary(
    summary: &Summary,
    network: Option<&NetworkSummary>,
    mut file: std::fs::File,
    path: &Path,
) -> Result<(), WriteError> {
    use std::io::Write;
    if network.is_none() {
        return summary.write_to(file, path);
    };
    let err = WriteError::at(path);
    let text = summary_text(summary, network).map_err(|e| err(std::io::Error::other(e)))?;
    file.write_all(&text).map_err(err)?;
    file.sync_all().map_err(err)
}

/// The text of `summary.json`, its last newline included: the summary's keys, then `network`
/// when there is one.
pub(super) fn summary_text(
    summary: &Summary,
    network: Option<&NetworkSummary>,
) -> serde_json::Result<Vec<u8>> {
    #[derive(serde::Serialize)]
    struct WithNetwork<'a> {
        #[serde(flatten)]
        summary: &'a Summary,
        #[serde(skip_serializing_if = "Option::is_none")]
        network: Option<&'a NetworkSummary>,
    }
    let mut text = match network {
        None => serde_json::to_vec_pretty(summary)?,
        Some(_) => serde_json::to_vec_pretty(&WithNetwork { summary, network })?,
    };
    text.push(b'\n');
    Ok(text)
}

pub(super) fn written(name: &str, failure: Option<&WriteError>) -> OutputState {
    OutputState {
        file: name.into(),
        state: if failure.is_some() {
            "failed"
        } else {
            "written"
        }
        .into(),
        reason: failure.map(|e| e.to_string()),
    }
}

pub(super) fn status_allows_figures(status: &Status) -> bool {
    !matches!(
        status,
        Status::Interrupted { .. } | Status::OutputFailed { .. }
    )
}

pub(super) fn interrupted(rows: u64, dt_s: f64, phase: Phase) -> Status {
    Status::Interrupted {
        step: rows,
        t_s: rows as f64 * dt_s,
        phase,
    }
}

/// Draws Fig. 4 and Fig. 5 from the run's curves into staged PNGs; a figure that fails is
/// recorded (and its file discarded), a signal skips the rest.
#[allow(clippy::too_many_arguments)]
pub(super) fn draw_figures(
    opts: &RunOptions,
    name: &str,
    pd: &Pd,
    data: Result<PlotData, PlotError>,
    params: &SimParams,
    dof: usize,
    out: &mut OutputDir,
    stop: &AtomicBool,
) -> Vec<OutputState> {
    let config = &opts.config;
    // The controllers whose gain `nn.alpha` is say so in their registry entry.
    let alpha_in_titles = crate::config::registry::get(config.sim.controller.name())
        .is_some_and(|e| e.alpha_in_titles);
    let alpha = match (&config.nn.alpha, alpha_in_titles) {
        (PerJoint::All(a), true) => format!(", α = {a}"),
        (PerJoint::Each(a), true) => format!(", α = {a:?}"),
        (_, false) => String::new(),
    };
    let gains = |v: &DVector<f64>| format!("{:?}", v.as_slice());
    let tag = if dof <= 2 {
        format!(
            "{} on {}{alpha}, kP = {}, kD = {}",
            name,
            opts.model.display(),
            gains(&pd.kp),
            gains(&pd.kd)
        )
    } else {
        format!(
            "{} on {} (gains in summary.json)",
            name,
            opts.model.display()
        )
    };
    let mut states = Vec::new();
    for png in [FIG4_PNG, FIG5_PNG] {
        let name = super::figure_file(png, config.log.figures);
        if stop.load(Ordering::Relaxed) {
            states.push(OutputState {
                file: name.into(),
                state: "skipped".into(),
                reason: Some("interrupted".into()),
            });
            continue;
        }
        let drawn = out.draw(name, |tmp| {
            let data = data.as_ref().map_err(|e| e.to_string())?;
            let result = if png == FIG4_PNG {
                plot::fig4(data, tmp, &format!("Tracking (Fig. 4): {tag}"))
            } else {
                plot::fig5(
                    data,
                    tmp,
                    params.lambda.as_slice(),
                    config.metrics.transient_s,
                    &format!("Phase plane (Fig. 5): {tag}"),
                )
            };
            result.map_err(|e| e.to_string())
        });
        states.push(match drawn {
            Ok(_) => OutputState {
                file: name.into(),
                state: "written".into(),
                reason: None,
            },
            Err(reason) => OutputState {
                file: name.into(),
                state: "failed".into(),
                reason: Some(reason),
            },
        });
    }
    states
}

/// Draws `network.png` from the staged `network.csv`; a failure is recorded and its file
/// discarded, a signal skips it.
pub(super) fn draw_network_figure(
    network_csv: &Path,
    dof: usize,
    format: plot::FigureFormat,
    out: &mut OutputDir,
    stop: &AtomicBool,
) -> OutputState {
    let name = super::figure_file(NETWORK_PNG, format);
    let state = |state: &str, reason: Option<String>| OutputState {
        file: name.into(),
        state: state.into(),
        reason,
    };
    if stop.load(Ordering::Relaxed) {
        return state("skipped", Some("interrupted".into()));
    }
    let drawn = out.draw(name, |tmp| {
        let data = plot::ColumnCurves::from_csv(network_csv, &plot::network_figure_columns(dof))?;
        plot::network_figure(
            &data,
            dof,
            SATURATION_THRESHOLD,
            tmp,
            "What the networks do (network.csv)",
        )
    });
    match drawn {
        Ok(_) => state("written", None),
        Err(reason) => state("failed", Some(reason)),
    }
}

pub(super) fn output_failed(rows: u64, e: &WriteError) -> Status {
    Status::OutputFailed {
        rows,
        error: e.to_string(),
    }
}

/// The states of the logs a run wrote: the trajectory (or why not), `network.csv` and
/// `seconds.csv` when asked for; failed when `failure` is about their file.
pub(super) fn log_states(
    config: &Config,
    staged: &Staged,
    failure: Option<&WriteError>,
    has_networks: bool,
) -> Vec<OutputState> {
    let failed_file = |path: &Path| failure.filter(|e| e.path == path);
    let mut outputs = vec![match staged.traj_file {
        Some(name) => written(name, failed_file(&staged.csv_path)),
        None => OutputState {
            file: TRAJECTORY_CSV.into(),
            state: "skipped".into(),
            reason: Some("log.trajectory = \"none\"".into()),
        },
    }];
    if config.log.network && has_networks {
        outputs.push(written(NETWORK_CSV, failed_file(&staged.network_csv)));
    }
    if config.log.seconds {
        outputs.push(written(SECONDS_CSV, failed_file(&staged.seconds_csv)));
    }
    outputs
}

/// Stages `report.html` from the summary and the staged figures.
fn write_page(summary: &Summary, out: &mut OutputDir) -> Result<(), WriteError> {
    let value = serde_json::to_value(summary).unwrap_or_default();
    let page = crate::report::html::run_page(&value, |name| {
        out.staged(name).and_then(|p| std::fs::read(p).ok())
    });
    let path = out.path(REPORT_HTML);
    let (mut file, _) = out.create(REPORT_HTML)?;
    let err = WriteError::at(&path);
    let written = file
        .write_all(page.as_bytes())
        .and_then(|()| file.sync_all())
        .map_err(err);
    if written.is_err() {
        out.discard(REPORT_HTML);
    }
    written
}

/// Writes `summary.json` and puts every staged file into place (whatever was computed is kept,
/// even when one file failed); the run's error when a write failed.
pub(super) fn save(
    opts: &RunOptions,
    summary: Summary,
    network: Option<NetworkSummary>,
    mut out: OutputDir,
    failure: Option<WriteError>,
) -> Result<RunReport, RunError> {
    let summary_path = out.path(SUMMARY_JSON);
    let written = out
        .create(SUMMARY_JSON)
        .and_then(|(file, _)| write_summary(&summary, network.as_ref(), file, &summary_path));
    if written.is_err() {
        out.discard(SUMMARY_JSON);
    }
    let page = if opts.plots && written.is_ok() {
        write_page(&summary, &mut out)
    } else {
        Ok(())
    };
    // Whatever was computed is kept: the staged files go into place even when one failed.
    let committed = out.finish();
    if let Some(source) = failure {
        return Err(RunError::Output {
            source,
            summary_written: written.is_ok() && committed.is_ok(),
        });
    }
    written.and(page).and(committed).map_err(output_error)?;
    if let Some(failed) = summary.outputs.iter().find(|o| o.state == "failed") {
        return Err(RunError::Output {
            source: WriteError {
                path: opts.out_dir.join(&failed.file),
                source: std::io::Error::other(failed.reason.clone().unwrap_or_default()),
            },
            summary_written: true,
        });
    }
    Ok(RunReport {
        summary,
        out_dir: opts.out_dir.clone(),
        network,
    })
}
