//! What watches a run's loop: the trajectory log, the networks' log and statistics, the
//! metrics, the per-second record, the figures' curves and the caller's own observer, as one
//! named struct that sees every step in that order.

use std::path::PathBuf;

use super::{output_error, RunError, RunOptions, NETWORK_CSV, SECONDS_CSV, TRAJECTORY_CSV};
use crate::control::fel::SATURATION_THRESHOLD;
use crate::control::{ControlOutput, Controller};
use crate::log::csv::CsvLog;
use crate::log::network::NetworkParams;
use crate::log::phases::PhaseMetrics;
use crate::log::TrajectoryFormat;
use crate::log::{Every, MemoryLog, Metrics, NetworkLog, NetworkStats, SecondsLog, TrajectoryLog};
use crate::output::OutputDir;
use crate::plant::any::AnalyticModel;
use crate::plot::PlotRecorder;
use crate::scenario::ScenarioSet;
use crate::sim::{Observer, SimParams, Step, WriteError};

use super::setup::metrics_params;
use crate::config::Bound;
use crate::config::BoundPhase;

/// A run's observers.
pub(super) struct Observers<'x, X: Observer> {
    /// The trajectory log, seeing every `log.every`-th step.
    pub csv: Every<TrajectoryLog>,
    /// `network.csv`, when asked for and the controller has networks.
    pub network_log: Option<NetworkLog>,
    /// The summary's metrics (every step).
    pub metrics: Metrics,
    /// The summary's `network` key, for the controllers with networks.
    pub network_stats: Option<NetworkStats>,
    /// `seconds.csv`, when asked for.
    pub seconds_log: Option<SecondsLog>,
    /// The figures' curves, kept in memory while the loop runs (no log is read back).
    pub plot_data: Option<PlotRecorder>,
    /// The per-phase metrics, for a run with `[[phases]]`.
    pub phase_metrics: Option<PhaseMetrics>,
    /// The trajectory kept in memory, seeing every `log.every`-th step: a run without an
    /// output folder ([`super::run_in_memory`]) with `log.trajectory` other than `"none"`.
    pub memory: Option<Every<MemoryLog>>,
    /// The motors at their range and the joints at theirs, for the summary's `warnings`
    /// (set by the caller after [`Observers::open`]).
    pub limits: Option<crate::report::summary::LimitWatch>,
    /// The caller's (the CLI's progress bar).
    pub extra: &'x mut X,
}

/// Where the logs are staged.
pub(super) struct Staged {
    /// The trajectory log's file name, `None` with `log.trajectory = "none"`.
    pub traj_file: Option<&'static str>,
    /// Its final path.
    pub csv_path: PathBuf,
    /// Its staged file.
    pub csv_tmp: Option<PathBuf>,
    /// `network.csv`'s final path.
    pub network_csv: PathBuf,
    /// Its staged file, when written.
    pub network_tmp: Option<PathBuf>,
    /// `seconds.csv`'s final path.
    pub seconds_csv: PathBuf,
    /// Its staged file, when written (read back for the long-run claims).
    pub seconds_tmp: Option<PathBuf>,
}

impl<'x, X: Observer> Observers<'x, X> {
    /// Creates the staged logs in `out` and the in-memory observers of a run of `controller`;
    /// without `out` (a run kept in memory) the trajectory is kept in memory, and the other
    /// logs must be off ([`super::run_in_memory`] refuses them).
    #[allow(clippy::too_many_arguments)]
    pub fn open(
        opts: &RunOptions,
        out: Option<&mut OutputDir>,
        controller: &impl Controller,
        bound: &Bound,
        scenarios: &ScenarioSet,
        params: &SimParams,
        ideal: Option<&AnalyticModel>,
        phases: &[BoundPhase],
        extra: &'x mut X,
    ) -> Result<(Self, Staged), RunError> {
        let config = &opts.config;
        let phase_starts = &super::phases::starts(phases)[..];
        let dof = controller.dof();
        let traj_file = config.log.trajectory.file_name();
        let Some(out) = out else {
            let observers = Self::in_memory(
                opts, controller, bound, scenarios, params, ideal, phases, extra, true,
            );
            let nowhere = opts.out_dir.join(TRAJECTORY_CSV);
            let staged = Staged {
                traj_file: None,
                csv_path: nowhere.clone(),
                csv_tmp: None,
                network_csv: nowhere.clone(),
                network_tmp: None,
                seconds_csv: nowhere,
                seconds_tmp: None,
            };
            return Ok((observers, staged));
        };
        let csv_path = out.path(traj_file.unwrap_or(TRAJECTORY_CSV));
        let mut csv_tmp = None;
        let log = match traj_file {
            Some(name) => {
                let (file, tmp) = out.create(name).map_err(output_error)?;
                csv_tmp = Some(tmp);
                if config.log.trajectory == TrajectoryFormat::Csv && !phase_starts.is_empty() {
                    // The `phase` column, only with [[phases]].
                    TrajectoryLog::Csv(
                        CsvLog::from_file_phased(
                            file,
                            &csv_path,
                            dof,
                            controller.channels(),
                            scenarios.changes_measurement(),
                            phase_starts.to_vec(),
                        )
                        .map_err(output_error)?,
                    )
                } else {
                    TrajectoryLog::from_file(
                        config.log.trajectory,
                        file,
                        &csv_path,
                        dof,
                        controller.channels(),
                        scenarios.changes_measurement(),
                    )
                    .map_err(output_error)?
                }
            }
            None => TrajectoryLog::Off,
        };
        // `log.every`: the log sees every N-th step; metrics, claims and figures every step.
        let csv = Every::new(log, config.log.every);
        let mut observers = Self::in_memory(
            opts, controller, bound, scenarios, params, ideal, phases, extra, false,
        );
        observers.csv = csv;
        let tau_c = ControlOutput::for_controller(controller).channel_index("tau_c");
        let diagnostics = controller.diagnostics();
        let network_csv = out.path(NETWORK_CSV);
        let mut network_tmp = None;
        observers.network_log = match (&observers.network_stats, config.log.network) {
            (Some(_), true) => {
                let (file, tmp) = out.create(NETWORK_CSV).map_err(output_error)?;
                network_tmp = Some(tmp);
                Some(
                    NetworkLog::from_file(file, &network_csv, dof, diagnostics)
                        .map_err(output_error)?,
                )
            }
            _ => None,
        };
        let seconds_csv = out.path(SECONDS_CSV);
        let mut seconds_tmp = None;
        observers.seconds_log = if config.log.seconds {
            let (file, tmp) = out.create(SECONDS_CSV).map_err(output_error)?;
            seconds_tmp = Some(tmp);
            let log =
                SecondsLog::from_file(file, &seconds_csv, dof, config.sim.dt_s, diagnostics, tau_c)
                    .map_err(output_error)?;
            Some(match ideal {
                Some(chain) => log.with_ideal_torque(chain.clone()),
                None => log,
            })
        } else {
            None
        };
        let staged = Staged {
            traj_file,
            csv_path,
            csv_tmp,
            network_csv,
            network_tmp,
            seconds_csv,
            seconds_tmp,
        };
        Ok((observers, staged))
    }

    /// The observers that write no file: the metrics, the networks' statistics, the figures'
    /// curves, the per-phase metrics, the caller's, and, with `keep_trajectory`, the trajectory
    /// kept in memory (`log.trajectory` other than `"none"`).
    #[allow(clippy::too_many_arguments)]
    fn in_memory(
        opts: &RunOptions,
        controller: &impl Controller,
        bound: &Bound,
        scenarios: &ScenarioSet,
        params: &SimParams,
        ideal: Option<&AnalyticModel>,
        phases: &[BoundPhase],
        extra: &'x mut X,
        keep_trajectory: bool,
    ) -> Self {
        let config = &opts.config;
        let phase_starts = &super::phases::starts(phases)[..];
        let dof = controller.dof();
        let keep = keep_trajectory && config.log.trajectory != TrajectoryFormat::None;
        let memory = keep.then(|| {
            let every = config.log.every.max(1);
            Every::new(
                MemoryLog::new(
                    dof,
                    controller.channels(),
                    scenarios.changes_measurement(),
                    phase_starts.to_vec(),
                    usize::try_from(params.steps.div_ceil(every)).unwrap_or(0),
                ),
                every,
            )
        });
        let plot_data = opts
            .plots
            .then(|| PlotRecorder::new(dof, params.steps, controller.channels()));
        let tau_c = ControlOutput::for_controller(controller).channel_index("tau_c");
        let mut metrics = Metrics::new(metrics_params(config, bound), dof, params, tau_c);
        // The ideal torque τ* of the reference needs the analytic model; without it (an arm the
        // model refuses) the torque claims read n/a with the reason.
        if let Some(chain) = ideal {
            metrics = metrics.with_ideal_torque(chain.clone());
        }
        let network_stats = NetworkStats::new(
            NetworkParams {
                transient_s: config.metrics.transient_s,
                freeze_after_s: config.nn.freeze_after_s,
                steps: params.steps,
                saturation_threshold: SATURATION_THRESHOLD,
            },
            dof,
            controller.diagnostics(),
            tau_c,
        );
        let out_channels = ControlOutput::for_controller(controller);
        let phase_metrics = (!phase_starts.is_empty()).then(|| {
            let m = PhaseMetrics::new(
                phase_starts.to_vec(),
                config.sim.dt_s,
                config.metrics.transient_s,
                dof,
                tau_c,
                out_channels.channel_index("tau_n"),
            );
            let m = m.with_end_windows(&super::phases::end_windows(
                phases,
                config.sim.dt_s,
                config.metrics.transient_s,
            ));
            match ideal {
                Some(chain) => m.with_ideal_torque(chain.clone()),
                None => m,
            }
        });
        Observers {
            csv: Every::new(TrajectoryLog::Off, config.log.every),
            network_log: None,
            metrics,
            network_stats,
            seconds_log: None,
            plot_data,
            phase_metrics,
            memory,
            limits: None,
            extra,
        }
    }

    /// Flushes the logs: the trajectory, `seconds.csv`, `network.csv`.
    pub fn finish_logs(&mut self) -> Result<(), WriteError> {
        self.csv.inner.finish()?;
        self.seconds_log
            .as_mut()
            .map_or(Ok(()), SecondsLog::finish)?;
        self.network_log.as_mut().map_or(Ok(()), NetworkLog::finish)
    }
}

impl<X: Observer> Observer for Observers<'_, X> {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        self.csv.observe(step)?;
        self.memory.observe(step)?;
        self.network_log.observe(step)?;
        self.metrics.observe(step)?;
        self.network_stats.observe(step)?;
        self.seconds_log.observe(step)?;
        self.plot_data.observe(step)?;
        self.phase_metrics.observe(step)?;
        self.limits.observe(step)?;
        self.extra.observe(step)
    }
}
