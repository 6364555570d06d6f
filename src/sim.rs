//! The control loop: state → reference → controller → plant.step → record.
//!
//! Control step k starts at t_k = k · dt. The loop reads the plant's state, samples the
//! reference, asks the controller for τ, records the row (the state at the start of the step
//! and the torques applied over it), then steps the plant `substeps` physics steps with τ held.
//! The loop knows the [`Plant`], [`Controller`], [`Reference`] and [`Recorder`] traits, never
//! MuJoCo itself.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector2;

use crate::control::{ControlInput, Controller};
use crate::plant::Plant;
use crate::record::{Recorder, Row, WriteError};
use crate::trajectory::Reference;

/// Loop parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParams {
    /// Control period dt (s).
    pub dt_s: f64,
    /// Number of control steps.
    pub steps: u64,
    /// Divergence bound on |q̇| (rad/s).
    pub max_abs_dq_rad_s: f64,
    /// Slope λ of the logged sliding line s_p = ė + λ e (3); λ = kP / kD per (20).
    pub lambda: Vector2<f64>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum Status {
    /// All steps ran.
    Completed,
    /// The run blew up during control step `step`: its torque was non-finite, or the engine
    /// failed, or the state it led to was non-finite or too fast. Its row, the last one in
    /// the CSV, shows the state at its start and the torque that was applied.
    Diverged {
        /// The control step that diverged.
        step: u64,
        /// Its start time (s).
        t_s: f64,
        /// What was detected.
        reason: String,
    },
    /// Writing the outputs failed after `rows` rows; the files on disk are incomplete.
    OutputFailed {
        /// Rows handed to the writer before the failure.
        rows: u64,
        /// The write error.
        error: String,
    },
    /// A signal (Ctrl-C, SIGTERM) stopped the run before `step`.
    Interrupted {
        /// First control step not run.
        step: u64,
        /// Its start time (s).
        t_s: f64,
    },
}

/// What a finished loop reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Rows handed to the recorder.
    pub rows: u64,
}

/// A loop that could not run or record.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// dt is not a whole multiple of the plant's timestep.
    #[error(
        "control period sim.dt_s = {dt_s} s is not a whole multiple of the model timestep \
         {timestep_s} s"
    )]
    Substeps {
        /// Control period.
        dt_s: f64,
        /// Physics timestep.
        timestep_s: f64,
    },
    /// The recorder failed.
    #[error("{source}")]
    Record {
        /// The failed write.
        source: WriteError,
        /// Rows recorded before the failure.
        rows: u64,
    },
}

/// Physics steps per control step: dt / timestep, which must be a whole number.
pub fn substeps(dt_s: f64, timestep_s: f64) -> Result<u32, SimError> {
    let ratio = dt_s / timestep_s;
    let n = ratio.round();
    if !(ratio.is_finite() && n >= 1.0 && (ratio - n).abs() <= 1e-9 * n && n <= u32::MAX as f64) {
        return Err(SimError::Substeps { dt_s, timestep_s });
    }
    Ok(n as u32)
}

fn diverged(step: u64, dt_s: f64, reason: String) -> Status {
    Status::Diverged {
        step,
        t_s: step as f64 * dt_s,
        reason,
    }
}

/// Runs the loop from the plant's current state until `params.steps` steps have run, the
/// state diverges, or `stop` is raised.
pub fn run(
    plant: &mut impl Plant,
    controller: &mut impl Controller,
    reference: &impl Reference,
    params: &SimParams,
    recorder: &mut impl Recorder,
    stop: &AtomicBool,
) -> Result<Outcome, SimError> {
    let n_sub = substeps(params.dt_s, plant.timestep_s())?;
    let mut rows = 0;
    for k in 0..params.steps {
        let t_s = k as f64 * params.dt_s;
        if stop.load(Ordering::Relaxed) {
            return Ok(Outcome {
                status: Status::Interrupted { step: k, t_s },
                rows,
            });
        }
        let r = reference.sample(t_s);
        let input = ControlInput {
            t_s,
            q: plant.q(),
            dq: plant.dq(),
            q_des: r.q,
            dq_des: r.dq,
            ddq_des: r.ddq,
        };
        let out = controller.update(&input);
        let row = Row::new(&input, &out, &params.lambda);
        recorder
            .record(&row)
            .map_err(|source| SimError::Record { source, rows })?;
        rows += 1;
        if !(out.tau[0].is_finite() && out.tau[1].is_finite()) {
            let reason = format!(
                "controller produced a non-finite torque {:?}",
                out.tau.as_slice()
            );
            return Ok(Outcome {
                status: diverged(k, params.dt_s, reason),
                rows,
            });
        }
        for _ in 0..n_sub {
            if let Err(e) = plant.step(&out.tau) {
                return Ok(Outcome {
                    status: diverged(k, params.dt_s, format!("physics engine: {e}")),
                    rows,
                });
            }
        }
        let (q, dq) = (plant.q(), plant.dq());
        if !q.iter().chain(dq.iter()).all(|v| v.is_finite()) {
            let reason = format!(
                "state became non-finite: q = {:?}, dq = {:?}",
                q.as_slice(),
                dq.as_slice()
            );
            return Ok(Outcome {
                status: diverged(k, params.dt_s, reason),
                rows,
            });
        }
        let speed = dq.amax();
        if speed > params.max_abs_dq_rad_s {
            let reason = format!(
                "|dq| = {speed:.3} rad/s exceeds sim.max_abs_dq_rad_s = {}",
                params.max_abs_dq_rad_s
            );
            return Ok(Outcome {
                status: diverged(k, params.dt_s, reason),
                rows,
            });
        }
    }
    Ok(Outcome {
        status: Status::Completed,
        rows,
    })
}
