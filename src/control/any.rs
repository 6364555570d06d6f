//! The controller a run drives, chosen at run time: an enum over the built-in controllers that
//! forwards [`Controller`] with a static match (no dynamic dispatch on the per-step path).

use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::computed_torque::{ComputedTorque, ToldPayload};
use super::fel::law::{Gradient, LearningLaw, SlidingMode};
use super::fel::network::{Network, NetworkWeights};
use super::fel::robust::Robust;
use super::fel::{Fel, TheoremBounds};
use super::integrator::Integrator;
use super::pd::Pd;
use super::pid::Pid;
use super::smc::Smc;
use super::{ControlInput, ControlOutput, Controller};
use crate::config::{Bound, Config, ControllerKind};
use crate::dynamics::Dynamics;
use crate::mujoco::Model;
use crate::plant::any::{analytic_model, AnalyticModel};
use crate::plant::ModelError;

/// The controller a config asks for.
#[derive(Debug)]
pub enum AnyController {
    /// The paper's scheme: PD + NNFC trained by the sliding-mode law (10).
    Smfel(Box<Fel<Robust>>),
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
    /// PD + NNFC trained by the gradient law.
    FelGradient(Box<Fel<Gradient>>),
}

impl AnyController {
    /// Builds the controller of `config` for the arm in `model` (initial weights drawn from
    /// `nn.seed`, joint 1 first; computed torque reads its analytic model from the MJCF).
    pub fn from_config(config: &Config, bound: &Bound, model: &Model) -> Result<Self, ModelError> {
        let pd = bound.pd.clone();
        let dof = pd.kp.len();
        Ok(match config.sim.controller {
            ControllerKind::Pd => AnyController::Pd(pd),
            ControllerKind::ComputedTorque => {
                let mut belief = analytic_model(model)?;
                scale_links(&mut belief, &bound.mass_scale);
                let later = inform(&mut belief, config, model);
                let mut ct = ComputedTorque::new(Box::new(belief), pd);
                if let Some(p) = later {
                    ct = ct.told_of(p);
                }
                AnyController::ComputedTorque(Box::new(ct))
            }
            ControllerKind::Smfel => {
                let laws = (0..dof)
                    .map(|j| {
                        let law = SlidingMode {
                            alpha: bound.alpha[j],
                            delta: bound.delta[j],
                        };
                        match &config.nn.robust {
                            Some(r) => r.law(law),
                            None => Robust::paper(law),
                        }
                    })
                    .collect();
                AnyController::Smfel(Box::new(fel(config, pd, laws)))
            }
            ControllerKind::FelGradient => {
                let laws = (0..dof).map(|j| Gradient { eta: bound.eta[j] }).collect();
                AnyController::FelGradient(Box::new(fel(config, pd, laws)))
            }
            ControllerKind::Integrator => {
                let c = Integrator::new(pd, bound.alpha.clone(), bound.delta.clone());
                AnyController::Integrator(match config.nn.freeze_after_s {
                    Some(t) => c.frozen_after(t),
                    None => c,
                })
            }
            ControllerKind::Pid => AnyController::Pid(Pid::new(pd, bound.ki.clone())),
            ControllerKind::Smc => AnyController::Smc(Smc {
                pd,
                gain: bound.smc_gain.clone(),
                phi: bound.smc_phi.clone(),
            }),
        })
    }

    /// The PD part (the CFC; computed torque's outer-loop gains).
    pub fn pd(&self) -> &Pd {
        match self {
            AnyController::Smfel(s) => s.pd(),
            AnyController::FelGradient(s) => s.pd(),
            AnyController::Pd(p) => p,
            AnyController::ComputedTorque(c) => &c.pd,
            AnyController::Integrator(c) => &c.pd,
            AnyController::Pid(c) => &c.pd,
            AnyController::Smc(c) => &c.pd,
        }
    }

    /// The networks' weights, for the feedback-error-learning controllers.
    pub fn weights(&self) -> Option<Vec<NetworkWeights>> {
        match self {
            AnyController::Smfel(s) => Some(s.weights()),
            AnyController::FelGradient(s) => Some(s.weights()),
            _ => None,
        }
    }

    /// The networks' weight norms (‖W1‖_F, ‖w2‖), joint 1 first, into `out`, for the
    /// feedback-error-learning controllers; `false` (and `out` untouched) for the others.
    /// Allocates nothing.
    pub fn weight_norms(&self, out: &mut [(f64, f64)]) -> bool {
        let nets = match self {
            AnyController::Smfel(s) => s.networks(),
            AnyController::FelGradient(s) => s.networks(),
            _ => return false,
        };
        for (o, n) in out.iter_mut().zip(nets) {
            *o = (n.w1().norm(), n.w2().norm());
        }
        true
    }

    /// Theorem 2.2's bounds as measured so far, for the sliding-mode controller.
    pub fn theorem_bounds(&self) -> Option<&[TheoremBounds]> {
        match self {
            AnyController::Smfel(s) => Some(s.bounds()),
            _ => None,
        }
    }

    fn inner(&self) -> &dyn Controller {
        match self {
            AnyController::Smfel(c) => c.as_ref(),
            AnyController::Pd(c) => c,
            AnyController::ComputedTorque(c) => c.as_ref(),
            AnyController::Integrator(c) => c,
            AnyController::Pid(c) => c,
            AnyController::Smc(c) => c,
            AnyController::FelGradient(c) => c.as_ref(),
        }
    }
}

/// A feedback-error-learning controller of `config` with one law per joint: initial weights
/// drawn from `nn.seed`, joint 1 first, frozen after `nn.freeze_after_s` if given.
fn fel<L: LearningLaw>(config: &Config, pd: Pd, laws: Vec<L>) -> Fel<L> {
    let nn = &config.nn;
    let mut rng = ChaCha8Rng::seed_from_u64(nn.seed);
    let nets = (0..laws.len())
        .map(|_| {
            Network::random(
                nn.activation,
                nn.hidden,
                nn.inputs.len(),
                nn.init_range,
                &mut rng,
            )
        })
        .collect();
    let mut fel = Fel::new(pd, laws, nn.inputs.clone(), nets);
    if config.log.network || config.log.seconds {
        fel = fel.with_diagnostics();
    }
    match nn.freeze_after_s {
        Some(t) => fel.frozen_after(t),
        None => fel,
    }
}

/// With `scenario.model_error.informed`, tells the believed model what it can model of the
/// other scenarios: a payload present from the start and the added viscous damping. A payload
/// that arrives later is returned, for the controller to take on at its time.
fn inform(belief: &mut AnalyticModel, config: &Config, model: &Model) -> Option<ToldPayload> {
    let informed = config
        .scenario
        .model_error
        .as_ref()
        .is_some_and(|m| m.informed);
    let set = config.scenario.bind(
        &config.origin,
        model.path(),
        &belief.robot().clone(),
        config.sim.dt_s,
    );
    let (true, Ok(set)) = (informed, set) else {
        return None;
    };
    let mut later = None;
    if let Some(p) = set.payload {
        if p.at_s <= 0.0 {
            Dynamics::add_payload(
                belief,
                p.joint,
                p.mass_kg,
                p.inertia_factor,
                p.inertia_iso_kgm2,
            );
        } else {
            later = Some(ToldPayload {
                at_s: p.at_s,
                joint: p.joint,
                mass_kg: p.mass_kg,
                inertia_factor: p.inertia_factor,
                inertia_iso_kgm2: p.inertia_iso_kgm2,
            });
        }
    }
    if let Some(f) = set.friction {
        for (j, d) in f.damping.iter().enumerate() {
            let now = belief.damping_nominal(j);
            Dynamics::set_damping(belief, j, now + d);
        }
    }
    later
}

fn scale_links(model: &mut AnalyticModel, scale: &DVector<f64>) {
    for (j, &factor) in scale.iter().enumerate() {
        if factor != 1.0 {
            model.scale_link(j, factor);
        }
    }
}

impl Controller for AnyController {
    fn name(&self) -> &'static str {
        self.inner().name()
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
    // A static match, not `inner_mut`: the per-step path stays free of dynamic dispatch.
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        match self {
            AnyController::Smfel(c) => c.update(input, out),
            AnyController::Pd(c) => c.update(input, out),
            AnyController::ComputedTorque(c) => c.update(input, out),
            AnyController::Integrator(c) => c.update(input, out),
            AnyController::Pid(c) => c.update(input, out),
            AnyController::Smc(c) => c.update(input, out),
            AnyController::FelGradient(c) => c.update(input, out),
        }
    }
}
