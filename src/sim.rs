//! The control loop: measure → reference → controller → scenario → plant.step → observers.
//!
//! Control step k starts at t_k = k · dt, with dt = [`SimParams::dt_s`], the one control
//! period of a run (the controller sees it as [`ControlInput::dt_s`]). The loop reads the
//! plant's state, lets the scenario change what is measured, samples the reference, asks the
//! controller for τ, lets the scenario change the command, hands it to the plant (which reports
//! the torque its motors really apply), lets the scenario act on the plant, shows the step to
//! the observers (the state at the start of the step and the torque applied over it), then
//! steps the plant `substeps` physics steps with that torque held. The loop knows the
//! [`Plant`], [`Controller`], [`Reference`], [`Scenario`] and [`Observer`] traits, never MuJoCo
//! itself; it allocates nothing per step.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DVector;

use crate::control::{ControlInput, ControlOutput, Controller};
use crate::plant::Plant;
use crate::scenario::Scenario;
use crate::trajectory::Reference;

/// Loop parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    /// Control period dt (s): the one time step of controller, learning law and metrics.
    pub dt_s: f64,
    /// Number of control steps.
    pub steps: u64,
    /// Divergence bound on |q̇| (rad/s).
    pub max_abs_dq_rad_s: f64,
    /// Slope λ per joint of the logged sliding line s_p = ė + λ e (3); λ = kP / kD per (20).
    pub lambda: DVector<f64>,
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
    /// A signal (Ctrl-C, SIGTERM) stopped the run before `step`, in `phase`.
    Interrupted {
        /// First control step not run (`steps` when the loop had finished). A signal between
        /// the physics substeps of control step k stops the run with `step` = k + 1: that step's
        /// row is in the CSV, but the plant did not finish it.
        step: u64,
        /// Its start time (s).
        t_s: f64,
        /// What the run was doing: the loop, the PD-alone baseline, or the figures.
        #[serde(default)]
        phase: Phase,
    },
}

/// The phases of a run, for [`Status::Interrupted`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The control loop.
    #[default]
    Loop,
    /// The PD-alone comparison run.
    Baseline,
    /// Drawing the figures.
    Figures,
}

impl Status {
    /// The state's name as written in `summary.json` and `sweep.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Diverged { .. } => "diverged",
            Status::OutputFailed { .. } => "output_failed",
            Status::Interrupted { .. } => "interrupted",
        }
    }
}

/// What a finished loop reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Steps shown to the observers.
    pub rows: u64,
}

/// A failed write, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// The OS error.
    #[source]
    pub source: std::io::Error,
}

impl WriteError {
    /// The map from an I/O error on `path` to a [`WriteError`] naming it:
    /// `File::create(path).map_err(WriteError::at(path))`.
    pub fn at(path: &Path) -> impl Fn(std::io::Error) -> WriteError + Copy + '_ {
        move |source| WriteError {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// One control step as the observers see it.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// The step's index k.
    pub k: u64,
    /// What the controller saw (its `t_s` is the step's start time).
    pub input: &'a ControlInput,
    /// What the controller wrote (its torque command and channels).
    pub output: &'a ControlOutput,
    /// The joint torques the motors apply over the step (N m): the command after the scenario,
    /// as the plant's actuators realise it.
    pub applied: &'a [f64],
    /// s_p = ė + λ e (3), per joint (rad/s).
    pub s_p: &'a DVector<f64>,
    /// The plant's true joint angles at the start of the step (rad): `input.q` unless a
    /// scenario changes what is measured (sensor noise).
    pub q_true: &'a [f64],
    /// The plant's true joint velocities at the start of the step (rad/s).
    pub dq_true: &'a [f64],
}

impl<'a> Step<'a> {
    /// Step `k` as a plant without a scenario shows it: the motors apply the command
    /// (`applied` = `output.tau`) and the measured state is the true one (`q_true` = `input.q`,
    /// `dq_true` = `input.dq`). For observers fed by hand (tests, examples, replays).
    pub fn unperturbed(
        k: u64,
        input: &'a ControlInput,
        output: &'a ControlOutput,
        s_p: &'a DVector<f64>,
    ) -> Self {
        Step {
            k,
            input,
            output,
            applied: output.tau.as_slice(),
            s_p,
            q_true: input.q.as_slice(),
            dq_true: input.dq.as_slice(),
        }
    }

    /// The true tracking error e_j = q_des,j − q_j of joint `j` (rad), from the plant's true
    /// angle: the error the controller saw (`input.e`) unless a scenario changed what is
    /// measured (sensor noise). The one definition every log, metric and figure reads.
    ///
    /// # Panics
    /// If `j` is not a joint index.
    #[inline]
    pub fn e_true(&self, j: usize) -> f64 {
        self.input.q_des[j] - self.q_true[j]
    }

    /// The true velocity error ė_j = q̇_des,j − q̇_j of joint `j` (rad/s), from the plant's
    /// true velocity (see [`Step::e_true`]).
    ///
    /// # Panics
    /// If `j` is not a joint index.
    #[inline]
    pub fn de_true(&self, j: usize) -> f64 {
        self.input.dq_des[j] - self.dq_true[j]
    }
}

/// Per-step bookkeeping: logs, metrics, progress bars. Must not allocate per step.
pub trait Observer {
    /// Sees one step.
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError>;
}

impl Observer for () {
    fn observe(&mut self, _step: &Step<'_>) -> Result<(), WriteError> {
        Ok(())
    }
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        self.0.observe(step)?;
        self.1.observe(step)
    }
}

impl<O: Observer> Observer for Option<O> {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        match self {
            Some(o) => o.observe(step),
            None => Ok(()),
        }
    }
}

impl<R: Observer + ?Sized> Observer for &mut R {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        (**self).observe(step)
    }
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
    /// Plant, controller, reference and parameters disagree on the number of joints.
    #[error("joint counts disagree: plant {plant}, controller {controller}, reference {reference}, λ {lambda}")]
    Dof {
        /// The plant's.
        plant: usize,
        /// The controller's.
        controller: usize,
        /// The reference's.
        reference: usize,
        /// `SimParams::lambda`'s.
        lambda: usize,
    },
    /// An observer failed.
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

/// `v` for a message: with `digits` decimals (all if `usize::MAX`), or in exponent form when
/// very large or small, so that 1e300 does not print as 301 digits.
fn short(v: f64, digits: usize) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e15).contains(&v.abs()) {
        format!("{v:.3e}")
    } else if digits == usize::MAX {
        format!("{v}")
    } else {
        format!("{v:.digits$}")
    }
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
///
/// # Example
///
/// The paper's arm on MuJoCo under PD alone (its preset's gains and reference) for 0.5 s,
/// each step shown to the observer, here one that keeps the largest true error:
///
/// ```
/// use std::sync::{atomic::AtomicBool, Arc};
///
/// use smfel::config::Config;
/// use smfel::control::pd::Pd;
/// use smfel::mujoco::Model;
/// use smfel::plant::{MujocoPlant, Plant};
/// use smfel::robot::Robot;
/// use smfel::sim::{self, Observer, SimParams, Status, Step, WriteError};
///
/// let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml"));
/// let model = Arc::new(Model::from_xml(path)?);
/// let robot = Arc::new(Robot::from_model(&model)?);
/// let (config, _) = Config::load_for_model(path, None, &[])?;
/// let bound = config.bind(path, &robot.joint_names())?;
/// let mut plant = MujocoPlant::new(model, robot)?;
/// plant.reset(bound.reference.start().as_slice(), &[0.0; 2]);
/// let mut pd = Pd { kp: bound.pd.kp.clone(), kd: bound.pd.kd.clone() };
/// let params = SimParams {
///     dt_s: config.sim.dt_s,
///     steps: 500,
///     max_abs_dq_rad_s: config.sim.max_abs_dq_rad_s,
///     lambda: bound.pd.lambda(),
/// };
///
/// struct MaxError(f64);
/// impl Observer for MaxError {
///     fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
///         for j in 0..step.q_true.len() {
///             self.0 = self.0.max(step.e_true(j).abs());
///         }
///         Ok(())
///     }
/// }
/// let mut worst = MaxError(0.0);
/// let stop = AtomicBool::new(false);
/// let outcome = sim::run(&mut plant, &mut pd, &bound.reference, &mut (), &params, &mut worst, &stop)?;
/// assert_eq!(outcome.status, Status::Completed);
/// assert_eq!(outcome.rows, 500);
/// // Started on the reference at rest, PD alone stays within a few degrees of it.
/// assert!(worst.0 > 0.0 && worst.0 < 0.1, "{}", worst.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run<P: Plant>(
    plant: &mut P,
    controller: &mut (impl Controller + ?Sized),
    reference: &(impl Reference + ?Sized),
    scenario: &mut (impl Scenario + ?Sized),
    params: &SimParams,
    observer: &mut (impl Observer + ?Sized),
    stop: &AtomicBool,
) -> Result<Outcome, SimError> {
    let n = plant.dof();
    if controller.dof() != n || reference.dof() != n || params.lambda.len() != n {
        return Err(SimError::Dof {
            plant: n,
            controller: controller.dof(),
            reference: reference.dof(),
            lambda: params.lambda.len(),
        });
    }
    let n_sub = substeps(params.dt_s, plant.timestep_s())?;
    let mut input = ControlInput::new(n, params.dt_s);
    let mut output = ControlOutput::for_controller(controller);
    let mut command = DVector::zeros(n);
    let mut s_p = DVector::zeros(n);
    let mut rows = 0;
    for k in 0..params.steps {
        let t_s = k as f64 * params.dt_s;
        if stop.load(Ordering::Relaxed) {
            return Ok(Outcome {
                status: Status::Interrupted {
                    step: k,
                    t_s,
                    phase: Phase::Loop,
                },
                rows,
            });
        }
        input.t_s = t_s;
        input.q.copy_from_slice(plant.q());
        input.dq.copy_from_slice(plant.dq());
        scenario.measure(t_s, input.q.as_mut_slice(), input.dq.as_mut_slice());
        reference.sample(
            t_s,
            input.q_des.as_mut_slice(),
            input.dq_des.as_mut_slice(),
            input.ddq_des.as_mut_slice(),
        );
        input.update_errors();
        controller.update(&input, &mut output);
        command.copy_from(&output.tau);
        scenario.command(t_s, command.as_mut_slice());
        plant.set_torque(command.as_slice());
        if let Err(e) = scenario.before_step(t_s, plant as &mut dyn Plant) {
            return Ok(Outcome {
                status: diverged(k, params.dt_s, format!("scenario: {e}")),
                rows,
            });
        }
        for j in 0..n {
            s_p[j] = input.de[j] + params.lambda[j] * input.e[j];
        }
        let step = Step {
            k,
            input: &input,
            output: &output,
            applied: plant.applied_torque(),
            s_p: &s_p,
            q_true: plant.q(),
            dq_true: plant.dq(),
        };
        observer
            .observe(&step)
            .map_err(|source| SimError::Record { source, rows })?;
        rows += 1;
        if !command.iter().all(|v| v.is_finite()) {
            let reason = format!(
                "controller produced a non-finite torque {:?}",
                command.as_slice()
            );
            return Ok(Outcome {
                status: diverged(k, params.dt_s, reason),
                rows,
            });
        }
        for sub in 0..n_sub {
            if sub > 0 && stop.load(Ordering::Relaxed) {
                return Ok(Outcome {
                    status: Status::Interrupted {
                        step: k + 1,
                        t_s: (k + 1) as f64 * params.dt_s,
                        phase: Phase::Loop,
                    },
                    rows,
                });
            }
            if let Err(e) = plant.step() {
                return Ok(Outcome {
                    status: diverged(k, params.dt_s, format!("physics engine: {e}")),
                    rows,
                });
            }
        }
        let (q, dq) = (plant.q(), plant.dq());
        if !q.iter().chain(dq.iter()).all(|v| v.is_finite()) {
            let reason = format!("state became non-finite: q = {q:?}, dq = {dq:?}");
            return Ok(Outcome {
                status: diverged(k, params.dt_s, reason),
                rows,
            });
        }
        let speed = dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if speed > params.max_abs_dq_rad_s {
            let reason = format!(
                "|dq| = {} rad/s exceeds sim.max_abs_dq_rad_s = {}",
                short(speed, 3),
                short(params.max_abs_dq_rad_s, usize::MAX)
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

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn messages_show_huge_and_tiny_numbers_in_exponent_form() {
        assert_eq!(short(118.2519, 3), "118.252");
        assert_eq!(short(100.0, usize::MAX), "100");
        assert_eq!(short(1e-300, usize::MAX), "1.000e-300");
        assert_eq!(short(1e300, 3), "1.000e300");
        assert_eq!(short(f64::INFINITY, 3), "inf");
    }
}
