//! The controller a run drives, chosen at run time: the built-in controllers as an enum that
//! forwards [`Controller`] with a static match (no dynamic dispatch on the per-step path), and
//! a user's controller behind a box. Its name is the one it was registered under
//! ([`crate::config::registry`]), not its own.

use super::computed_torque::ComputedTorque;
use super::fel::any_law::AnyLaw;
use super::fel::network::NetworkWeights;
use super::fel::{Fel, TheoremBounds};
use super::integrator::Integrator;
use super::pd::Pd;
use super::pid::Pid;
use super::smc::Smc;
use super::{ControlInput, ControlOutput, Controller};

/// A controller of a run: a built-in one or a user's, under the name `sim.controller` gives.
#[derive(Debug)]
pub struct AnyController {
    name: &'static str,
    inner: Inner,
}

enum Inner {
    /// Feedback-error learning, PD + NNFC, under any learning law.
    Fel(Box<Fel<AnyLaw>>),
    /// PD alone.
    Pd(Pd),
    /// Computed torque on the (believed) analytic model.
    ComputedTorque(Box<ComputedTorque>),
    /// PD + the bias-only sliding-mode integrator.
    Integrator(Integrator),
    /// PID.
    Pid(Pid),
    /// Boundary-layer sliding-mode control.
    Smc(Smc),
    /// A user's controller.
    Custom(Box<dyn Controller + Send>),
}

impl std::fmt::Debug for Inner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Inner::Fel(c) => c.fmt(f),
            Inner::Pd(c) => c.fmt(f),
            Inner::ComputedTorque(c) => c.fmt(f),
            Inner::Integrator(c) => c.fmt(f),
            Inner::Pid(c) => c.fmt(f),
            Inner::Smc(c) => c.fmt(f),
            Inner::Custom(c) => write!(f, "Custom({})", c.name()),
        }
    }
}

impl AnyController {
    fn from_inner(inner: Inner) -> Self {
        let mut c = AnyController { name: "", inner };
        c.name = c.inner().name();
        c
    }

    /// A feedback-error-learning controller.
    pub fn fel(c: Fel<AnyLaw>) -> Self {
        Self::from_inner(Inner::Fel(Box::new(c)))
    }
    /// PD alone.
    pub fn pd(c: Pd) -> Self {
        Self::from_inner(Inner::Pd(c))
    }
    /// Computed torque.
    pub fn computed_torque(c: ComputedTorque) -> Self {
        Self::from_inner(Inner::ComputedTorque(Box::new(c)))
    }
    /// The bias-only integrator.
    pub fn integrator(c: Integrator) -> Self {
        Self::from_inner(Inner::Integrator(c))
    }
    /// PID.
    pub fn pid(c: Pid) -> Self {
        Self::from_inner(Inner::Pid(c))
    }
    /// Boundary-layer sliding-mode control.
    pub fn smc(c: Smc) -> Self {
        Self::from_inner(Inner::Smc(c))
    }
    /// A user's controller (any [`Controller`]; called through one dynamic dispatch per step).
    pub fn custom(c: impl Controller + Send + 'static) -> Self {
        Self::from_inner(Inner::Custom(Box::new(c)))
    }

    /// The same controller under another name (the registry names it after its entry).
    pub fn named(mut self, name: &'static str) -> Self {
        self.name = name;
        self
    }

    /// The networks' weights, for the feedback-error-learning controllers.
    pub fn weights(&self) -> Option<Vec<NetworkWeights>> {
        match &self.inner {
            Inner::Fel(s) => Some(s.weights()),
            _ => None,
        }
    }

    /// The networks' weight norms (‖W1‖_F, ‖w2‖), joint 1 first, into `out`, for the
    /// feedback-error-learning controllers; `false` (and `out` untouched) for the others.
    /// Allocates nothing.
    pub fn weight_norms(&self, out: &mut [(f64, f64)]) -> bool {
        let Inner::Fel(s) = &self.inner else {
            return false;
        };
        for (o, n) in out.iter_mut().zip(s.networks()) {
            *o = (n.w1().norm(), n.w2().norm());
        }
        true
    }

    /// Theorem 2.2's bounds as measured so far, for the controllers trained by law (10).
    pub fn theorem_bounds(&self) -> Option<&[TheoremBounds]> {
        match &self.inner {
            Inner::Fel(s) if s.laws().first().is_some_and(AnyLaw::has_theorem) => Some(s.bounds()),
            _ => None,
        }
    }

    fn inner(&self) -> &dyn Controller {
        match &self.inner {
            Inner::Fel(c) => c.as_ref(),
            Inner::Pd(c) => c,
            Inner::ComputedTorque(c) => c.as_ref(),
            Inner::Integrator(c) => c,
            Inner::Pid(c) => c,
            Inner::Smc(c) => c,
            Inner::Custom(c) => c.as_ref(),
        }
    }
}

impl Controller for AnyController {
    fn name(&self) -> &'static str {
        self.name
    }
    fn dof(&self) -> usize {
        self.inner().dof()
    }
    fn channels(&self) -> &'static [&'static str] {
        self.inner().channels()
    }
    fn diagnostics(&self) -> &'static [&'static str] {
        self.inner().diagnostics()
    }
    // A static match, not `inner_mut`: the per-step path of the built-in controllers stays free
    // of dynamic dispatch.
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        match &mut self.inner {
            Inner::Fel(c) => c.update(input, out),
            Inner::Pd(c) => c.update(input, out),
            Inner::ComputedTorque(c) => c.update(input, out),
            Inner::Integrator(c) => c.update(input, out),
            Inner::Pid(c) => c.update(input, out),
            Inner::Smc(c) => c.update(input, out),
            Inner::Custom(c) => c.update(input, out),
        }
    }
}
