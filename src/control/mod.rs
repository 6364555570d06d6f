//! Controllers: what turns the measured state and the reference into joint torques.
//!
//! * [`pd::Pd`]: the conventional feedback controller (CFC) of the paper, τc = kD ė + kP e (2).
//! * [`fel::Fel`]: feedback-error learning, τ = τc − τn (1): the PD plus one neural feedback
//!   controller (NNFC) per joint, trained online by a [`fel::law::LearningLaw`]; with
//!   [`fel::law::SlidingMode`] it is the paper's scheme (law (10)).
//! * [`computed_torque::ComputedTorque`]: the classical model-based alternative.
//! * Ablations of what the network does, each a PD plus one term, logged with τc and τn so
//!   that τ = τc − τn and the τc metrics mean the same thing: [`integrator::Integrator`] (the
//!   bias-only sliding-mode integrator the network collapses to when it saturates),
//!   [`pid::Pid`] (a PID), [`smc::Smc`] (a classical boundary-layer sliding-mode controller),
//!   and [`fel::Fel`] with [`fel::law::Gradient`] (Gomi and Kawato's gradient law).
//!
//! A controller never touches the engine: it reads a [`ControlInput`] and writes a
//! [`ControlOutput`], both sized once for the arm's joints. Besides the torque, a controller may
//! publish named per-joint channels ([`Controller::channels`]); the feedback-error-learning
//! family publishes τc and τn, which the log writes as `tau_c*` and `tau_n*` columns and the
//! metrics use for the paper's claims.

pub mod any;
pub mod computed_torque;
pub mod fel;
pub mod integrator;
pub mod pd;
pub mod pid;
pub mod smc;

use nalgebra::DVector;

/// What a controller sees at the start of a control step. The loop owns it and overwrites it
/// in place every step; all vectors have one entry per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlInput {
    /// Time t_k = k · dt (s).
    pub t_s: f64,
    /// The control period dt (s): the loop's [`crate::sim::SimParams::dt_s`], repeated here so
    /// that a learning law can integrate over the step it is in.
    pub dt_s: f64,
    /// Measured joint angles q (rad).
    pub q: DVector<f64>,
    /// Measured joint velocities q̇ (rad/s).
    pub dq: DVector<f64>,
    /// Desired joint angles q_des (rad).
    pub q_des: DVector<f64>,
    /// Desired joint velocities q̇_des (rad/s).
    pub dq_des: DVector<f64>,
    /// Desired joint accelerations q̈_des (rad/s²), for model-based controllers.
    pub ddq_des: DVector<f64>,
    /// Tracking error e = q_des − q (rad).
    pub e: DVector<f64>,
    /// Tracking-error rate ė = q̇_des − q̇ (rad/s).
    pub de: DVector<f64>,
}

impl ControlInput {
    /// An input for `dof` joints, all zero.
    pub fn new(dof: usize, dt_s: f64) -> Self {
        let z = || DVector::zeros(dof);
        ControlInput {
            t_s: 0.0,
            dt_s,
            q: z(),
            dq: z(),
            q_des: z(),
            dq_des: z(),
            ddq_des: z(),
            e: z(),
            de: z(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Recomputes e = q_des − q and ė = q̇_des − q̇ from the other fields, in place.
    pub fn update_errors(&mut self) {
        for j in 0..self.q.len() {
            self.e[j] = self.q_des[j] - self.q[j];
            self.de[j] = self.dq_des[j] - self.dq[j];
        }
    }
}

/// What a controller writes for one control step: the joint torques, and the values of the
/// named channels it publishes (one entry per joint each).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlOutput {
    /// The torque command τ (N m), one per joint.
    pub tau: DVector<f64>,
    names: &'static [&'static str],
    channels: Vec<DVector<f64>>,
    diagnostic_names: &'static [&'static str],
    diagnostics: Vec<DVector<f64>>,
}

impl ControlOutput {
    /// An output for `dof` joints with the given channels, all zero.
    pub fn new(dof: usize, channels: &'static [&'static str]) -> Self {
        ControlOutput {
            tau: DVector::zeros(dof),
            names: channels,
            channels: channels.iter().map(|_| DVector::zeros(dof)).collect(),
            diagnostic_names: &[],
            diagnostics: Vec::new(),
        }
    }

    /// The same output with room for the given diagnostics too (one entry per joint each).
    pub fn with_diagnostics(mut self, names: &'static [&'static str]) -> Self {
        let dof = self.dof();
        self.diagnostic_names = names;
        self.diagnostics = names.iter().map(|_| DVector::zeros(dof)).collect();
        self
    }

    /// An output shaped for `controller`: its channels and its diagnostics.
    pub fn for_controller(controller: &(impl Controller + ?Sized)) -> Self {
        Self::new(controller.dof(), controller.channels())
            .with_diagnostics(controller.diagnostics())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.tau.len()
    }

    /// The channel names, in order.
    pub fn channel_names(&self) -> &'static [&'static str] {
        self.names
    }

    /// Index of the channel called `name`.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| *n == name)
    }

    /// Channel `k`'s values.
    pub fn channel(&self, k: usize) -> &DVector<f64> {
        &self.channels[k]
    }

    /// Channel `k`'s values, writable.
    pub fn channel_mut(&mut self, k: usize) -> &mut DVector<f64> {
        &mut self.channels[k]
    }

    /// The torque τ and the feedback-error-learning channels τc, τn, writable at once, for the
    /// controllers that publish [`FEL_CHANNELS`].
    ///
    /// # Panics
    /// If the output's first two channels are not `tau_c`, `tau_n` (a programming error).
    pub fn fel_mut(&mut self) -> (&mut DVector<f64>, &mut DVector<f64>, &mut DVector<f64>) {
        assert_eq!(
            &self.names[..2],
            FEL_CHANNELS,
            "an output with the FEL channels"
        );
        let (tau_c, rest) = self.channels.split_at_mut(1);
        (&mut self.tau, &mut tau_c[0], &mut rest[0])
    }

    /// The torque and every channel, writable at once.
    pub fn parts_mut(&mut self) -> (&mut DVector<f64>, &mut [DVector<f64>]) {
        (&mut self.tau, &mut self.channels)
    }

    /// The diagnostic names, in order (see [`Controller::diagnostics`]).
    pub fn diagnostic_names(&self) -> &'static [&'static str] {
        self.diagnostic_names
    }

    /// Index of the diagnostic called `name`.
    pub fn diagnostic_index(&self, name: &str) -> Option<usize> {
        self.diagnostic_names.iter().position(|n| *n == name)
    }

    /// Diagnostic `k`'s values.
    pub fn diagnostic(&self, k: usize) -> &DVector<f64> {
        &self.diagnostics[k]
    }

    /// The torque, every channel and every diagnostic, writable at once.
    #[allow(clippy::type_complexity)]
    pub fn all_mut(&mut self) -> (&mut DVector<f64>, &mut [DVector<f64>], &mut [DVector<f64>]) {
        (&mut self.tau, &mut self.channels, &mut self.diagnostics)
    }
}

/// The channel names of the feedback-error-learning family: τc (the PD's torque, the learning
/// error s_c of (4)) and τn (the network's output), with τ = τc − τn (1).
pub const FEL_CHANNELS: &[&str] = &["tau_c", "tau_n"];

/// A feedback controller for an arm of [`Controller::dof`] joints.
///
/// `update` runs once per control step on the per-step path: it must not allocate (write into
/// `out`, which is sized by [`ControlOutput::for_controller`]).
///
/// A controller of one's own is this trait and nothing else; a saturated proportional law:
///
/// ```
/// use smfel::control::{ControlInput, ControlOutput, Controller};
///
/// /// τ_j = clamp(k e_j, −limit, limit).
/// struct SaturatedP {
///     k: f64,
///     limit: f64,
///     dof: usize,
/// }
///
/// impl Controller for SaturatedP {
///     fn name(&self) -> &'static str {
///         "saturated_p"
///     }
///     fn dof(&self) -> usize {
///         self.dof
///     }
///     fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
///         for j in 0..self.dof {
///             out.tau[j] = (self.k * input.e[j]).clamp(-self.limit, self.limit);
///         }
///     }
/// }
///
/// let mut c = SaturatedP { k: 500.0, limit: 20.0, dof: 2 };
/// let mut input = ControlInput::new(2, 1e-3);
/// input.q.copy_from_slice(&[0.01, -1.0]);
/// input.update_errors(); // e = q_des − q = [−0.01, 1]
/// let mut out = ControlOutput::for_controller(&c); // sized once, before the loop
/// c.update(&input, &mut out);
/// assert_eq!(out.tau.as_slice(), &[-5.0, 20.0]);
/// ```
pub trait Controller {
    /// Short name, for logs and summaries.
    fn name(&self) -> &'static str;
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Names of the per-joint channels written besides the torque (none by default).
    fn channels(&self) -> &'static [&'static str] {
        &[]
    }
    /// Names of per-joint diagnostics: quantities about the controller's inner workings (the
    /// network's saturation, the split of the change of τn) that are not part of the
    /// trajectory; `network.csv` and the summary's `network` key read them. None by default.
    fn diagnostics(&self) -> &'static [&'static str] {
        &[]
    }
    /// Computes the torques for the step that starts at `input` into `out`, and learns from it.
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput);
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn channels(&self) -> &'static [&'static str] {
        (**self).channels()
    }
    fn diagnostics(&self) -> &'static [&'static str] {
        (**self).diagnostics()
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        (**self).update(input, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A controller with a channel and a diagnostic, so that a forwarding that drops either
    /// shows.
    struct Probe;

    impl Controller for Probe {
        fn name(&self) -> &'static str {
            "probe"
        }
        fn dof(&self) -> usize {
            3
        }
        fn channels(&self) -> &'static [&'static str] {
            &["c"]
        }
        fn diagnostics(&self) -> &'static [&'static str] {
            &["d"]
        }
        fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
            out.tau.copy_from(&input.e);
            out.channel_mut(0).copy_from(&input.de);
        }
    }

    #[test]
    fn inputs_and_boxed_controllers_report_what_they_hold() {
        let mut input = ControlInput::new(3, 1e-3);
        assert_eq!(input.dof(), 3);
        let mut boxed: Box<dyn Controller> = Box::new(Probe);
        assert_eq!(boxed.name(), "probe");
        assert_eq!(boxed.dof(), 3);
        assert_eq!(boxed.channels(), ["c"]);
        assert_eq!(boxed.diagnostics(), ["d"]);
        input.q_des[1] = 0.5;
        input.dq_des[2] = -2.0;
        input.update_errors();
        let mut out = ControlOutput::for_controller(&boxed);
        assert_eq!(out.diagnostic_names(), ["d"]);
        boxed.update(&input, &mut out);
        assert_eq!(out.tau[1], 0.5);
        assert_eq!(out.channel(0)[2], -2.0);
    }
}
