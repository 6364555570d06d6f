//! Controllers: what turns the state and the reference into joint torques.
//!
//! * [`pd::Pd`]: the conventional feedback controller (CFC) of the paper, τc = kD ė + kP e (2).
//! * [`smfel::Smfel`]: the paper's scheme, τ = τc − τn (1), one neural feedback controller
//!   (NNFC) per joint trained online by the sliding-mode learning law (10).
//! * [`computed_torque::ComputedTorque`]: the classical model-based alternative.
//!
//! A controller never touches the engine: it sees a [`ControlInput`] and returns a
//! [`ControlOutput`].

pub mod computed_torque;
pub mod pd;
pub mod smfel;

use nalgebra::Vector2;

/// What a controller sees at the start of a control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlInput {
    /// Time (s).
    pub t_s: f64,
    /// Joint angles q (rad).
    pub q: Vector2<f64>,
    /// Joint velocities q̇ (rad/s).
    pub dq: Vector2<f64>,
    /// Desired joint angles q_des (rad).
    pub q_des: Vector2<f64>,
    /// Desired joint velocities q̇_des (rad/s).
    pub dq_des: Vector2<f64>,
    /// Desired joint accelerations q̈_des (rad/s²), for model-based controllers.
    pub ddq_des: Vector2<f64>,
}

impl ControlInput {
    /// Tracking error e = q_des − q (rad).
    pub fn e(&self) -> Vector2<f64> {
        self.q_des - self.q
    }
    /// Tracking-error rate ė = q̇_des − q̇ (rad/s).
    pub fn de(&self) -> Vector2<f64> {
        self.dq_des - self.dq
    }
}

/// The torques a controller applies over one control step (N m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Conventional feedback (PD) torque τc.
    pub tau_c: Vector2<f64>,
    /// Neural network output τn (subtracted).
    pub tau_n: Vector2<f64>,
    /// Applied torque τ = τc − τn.
    pub tau: Vector2<f64>,
}

/// A feedback controller for the two-link arm.
pub trait Controller {
    /// Short name, for logs and summaries.
    fn name(&self) -> &'static str;
    /// Computes the torques for the step that starts at `input`, and learns from it.
    fn update(&mut self, input: &ControlInput) -> ControlOutput;
}
