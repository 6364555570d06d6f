//! The learning law a [`super::Fel`] controller runs, chosen at run time: one enum over the
//! laws, so that every feedback-error-learning controller is the same `Fel<AnyLaw>`. The
//! built-in laws dispatch with a static match (no allocation, no dynamic call); any other law
//! (a user's, or a new one in the crate) runs behind a box ([`AnyLaw::custom`]), one dynamic
//! call per joint and step.

use super::law::{Gradient, LearningLaw};
use super::network::Network;
use super::robust::Robust;

/// A learning law of a feedback-error-learning controller.
#[derive(Debug)]
pub enum AnyLaw {
    /// The paper's sliding-mode law (10), with the robust variants of `nn.robust` around it
    /// (none of them: the paper's law).
    SlidingMode(Robust),
    /// Gomi and Kawato's gradient law.
    Gradient(Gradient),
    /// Any other law.
    Custom(Box<dyn LearningLaw + Send>),
}

impl AnyLaw {
    /// Any other law, behind a box.
    pub fn custom(law: impl LearningLaw + Send + 'static) -> Self {
        AnyLaw::Custom(Box::new(law))
    }

    /// Whether Theorem 2.2 (condition (11)) is about this law: law (10).
    pub fn has_theorem(&self) -> bool {
        matches!(self, AnyLaw::SlidingMode(_))
    }
}

impl LearningLaw for AnyLaw {
    fn name(&self) -> &'static str {
        match self {
            AnyLaw::SlidingMode(l) => l.name(),
            AnyLaw::Gradient(l) => l.name(),
            AnyLaw::Custom(l) => l.name(),
        }
    }
    #[inline]
    fn learn(&mut self, net: &mut Network, s_c: f64, dt_s: f64) {
        match self {
            AnyLaw::SlidingMode(l) => l.learn(net, s_c, dt_s),
            AnyLaw::Gradient(l) => l.learn(net, s_c, dt_s),
            AnyLaw::Custom(l) => l.learn(net, s_c, dt_s),
        }
    }
    fn alpha(&self) -> f64 {
        match self {
            AnyLaw::SlidingMode(l) => LearningLaw::alpha(l),
            AnyLaw::Gradient(l) => l.alpha(),
            AnyLaw::Custom(l) => l.alpha(),
        }
    }
}
