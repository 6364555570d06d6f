//! Plants: what the control loop drives. One trait, two implementations:
//!
//! * [`mujoco::MujocoPlant`], the real physics engine (MuJoCo 2.2) stepping an MJCF model;
//! * [`analytic::AnalyticPlant`], an analytic [`crate::dynamics::Dynamics`] model
//!   M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_passive integrated by classical RK4 with τ held over
//!   each step.
//!
//! The analytic plant exists to cross-check the engine and to test the rest of the program
//! without it; it never stands in for the engine in a result.
//!
//! A plant separates setting the controls ([`Plant::set_torque`], [`Plant::set_external_torque`])
//! from stepping ([`Plant::step`]), and can save and restore its state ([`Plant::snapshot`],
//! [`Plant::restore`]). It reports the torque its actuators really apply
//! ([`Plant::applied_torque`]): the command clamped to the motor's `ctrlrange` when the MJCF
//! limits it, and through its gear, exactly as the engine computes it.

pub mod analytic;
pub mod any;
pub mod mujoco;

pub use self::analytic::AnalyticPlant;
pub use self::any::{AnyPlant, PlantKind};
pub use self::mujoco::MujocoPlant;
pub use crate::robot::ModelError;

use crate::dynamics::payload::PayloadSpec;
use crate::mujoco::MjError;
use crate::robot::Robot;

/// An error while stepping a plant.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlantError {
    /// The engine raised a warning (it may have reset the state).
    #[error(transparent)]
    Engine(#[from] MjError),
    /// The plant cannot do what a scenario asks (e.g. Coulomb friction on the analytic plant).
    #[error("{0}")]
    Unsupported(String),
}

/// A saved plant state: everything a later [`Plant::step`] depends on.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Simulated time (s).
    pub time_s: f64,
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub dq: Vec<f64>,
    /// The commanded torques in force (N m).
    pub torque: Vec<f64>,
    /// The external joint torques in force (N m).
    pub external: Vec<f64>,
    /// Engine-internal state the plant needs to continue bit for bit (e.g. solver warm start).
    pub engine: Vec<f64>,
    /// The model parameters the scenarios change (masses, inertias, damping, friction loss),
    /// so that a restore also undoes a payload or friction change.
    pub params: Vec<f64>,
}

/// Something the control loop can drive: one torque per joint in, joint state out.
pub trait Plant {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Physics timestep (s).
    fn timestep_s(&self) -> f64;
    /// Simulated time (s).
    fn time_s(&self) -> f64;
    /// Joint angles (rad).
    fn q(&self) -> &[f64];
    /// Joint velocities (rad/s).
    fn dq(&self) -> &[f64];
    /// Puts the plant in the state (q, q̇) at time 0, with zero torques.
    fn reset(&mut self, q: &[f64], dq: &[f64]);
    /// Sets the joint torques the motors are commanded from the next step on (N m).
    fn set_torque(&mut self, tau_nm: &[f64]);
    /// The joint torques the motors apply for the command in force (N m): clamped to the
    /// motors' control range where the model limits it.
    fn applied_torque(&self) -> &[f64];
    /// Sets external joint torques added at every step until changed (N m; MuJoCo's
    /// `qfrc_applied`), for disturbances.
    fn set_external_torque(&mut self, tau_nm: &[f64]);
    /// Advances one physics timestep with the torques in force.
    fn step(&mut self) -> Result<(), PlantError>;
    /// Saves the state into `into` (which keeps its allocations).
    fn snapshot(&self, into: &mut Snapshot);
    /// Restores a state saved by [`Plant::snapshot`] of the same plant.
    fn restore(&mut self, from: &Snapshot);

    /// A payload on the body joint `payload.joint` moves (see
    /// [`crate::dynamics::Dynamics::add_payload`]): mass + `mass_kg` at the centre of mass,
    /// rotational inertia → `inertia_factor` · I + `inertia_iso_kgm2` · 1. The default refuses.
    fn add_payload(&mut self, payload: &PayloadSpec) -> Result<(), PlantError> {
        let _ = payload;
        Err(PlantError::Unsupported(
            "this plant cannot change its masses".into(),
        ))
    }
    /// Joint `joint`'s viscous damping D (N m s/rad) and Coulomb friction loss (N m) as the
    /// plant has them now.
    fn joint_friction(&self, joint: usize) -> (f64, f64) {
        let _ = joint;
        (0.0, 0.0)
    }
    /// Sets joint `joint`'s damping D (N m s/rad) and friction loss (N m). The default refuses.
    fn set_joint_friction(
        &mut self,
        joint: usize,
        damping: f64,
        frictionloss_nm: f64,
    ) -> Result<(), PlantError> {
        let _ = (joint, damping, frictionloss_nm);
        Err(PlantError::Unsupported(
            "this plant cannot change its friction".into(),
        ))
    }
}

/// How the motors of `robot` turn a joint-torque command into applied joint torque, as the
/// engine computes it: ctrl = τ / gear, clamped to `ctrlrange` when limited, applied torque =
/// gear · ctrl. Writes the controls (by actuator order of `robot.actuators`) and the applied
/// torques.
pub(crate) fn actuate(robot: &Robot, command: &[f64], ctrl: &mut [f64], applied: &mut [f64]) {
    for (j, act) in robot.actuators.iter().enumerate() {
        let mut c = command[j] / act.gear;
        if let Some((lo, hi)) = act.ctrl_range {
            c = c.clamp(lo, hi);
        }
        ctrl[j] = c;
        applied[j] = act.gear * c;
    }
}
