//! The controllers by name: what `sim.controller` accepts. Each entry has a name (as the
//! config spells it), a one-line description, and a factory that builds the controller of a
//! config for an arm from (&[`Config`], &[`Bound`], &[`Model`]).
//!
//! The built-in controllers are registered here, in the order of [`builtin_names`]. A user's
//! crate adds its own with [`register`] before it loads a config; from then on the name works
//! wherever a built-in one does: `sim.controller` in a config or `--set`, `experiment::run`,
//! `study::sweep_with` over `sim.controller`, and a compare study.
//!
//! ```
//! use smfel::control::any::AnyController;
//! use smfel::config::registry::{self, Entry};
//!
//! // PD alone under another name: the factory gets the config, its per-joint values for the
//! // arm and the model.
//! registry::register(Entry::new("my_pd", "PD alone, registered by a user", |_, bound, _| {
//!     Ok(AnyController::custom(bound.pd.clone()))
//! }))
//! .unwrap();
//! assert!(registry::names().contains(&"my_pd"));
//! assert!(registry::register(Entry::new("pd", "again", |_, b, _| {
//!     Ok(AnyController::custom(b.pd.clone()))
//! }))
//! .is_err());
//! ```

use std::sync::{Arc, LazyLock, RwLock};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::{Bound, Config};
use crate::control::any::AnyController;
use crate::control::computed_torque::{ComputedTorque, ToldPayload};
use crate::control::fel::any_law::AnyLaw;
use crate::control::fel::law::{Gradient, SlidingMode};
use crate::control::fel::network::Network;
use crate::control::fel::robust::Robust;
use crate::control::fel::Fel;
use crate::control::integrator::Integrator;
use crate::control::pd::Pd;
use crate::control::pid::Pid;
use crate::control::smc::Smc;
use crate::dynamics::chain::Chain;
use crate::dynamics::Dynamics;
use crate::mujoco::Model;
use crate::plant::ModelError;

/// Builds a registered controller of a config for an arm: the config, its per-joint values for
/// the arm's joints, and the loaded model.
pub type Factory =
    Arc<dyn Fn(&Config, &Bound, &Model) -> Result<AnyController, ModelError> + Send + Sync>;

/// A registered controller.
#[derive(Clone)]
pub struct Entry {
    /// The name `sim.controller` takes for it (and the summary records).
    pub name: &'static str,
    /// What it is, in one line.
    pub description: &'static str,
    /// Whether the figures' titles show `nn.alpha` (the controllers whose gain it is).
    pub alpha_in_titles: bool,
    factory: Factory,
}

impl std::fmt::Debug for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Entry")
            .field("name", &self.name)
            .field("description", &self.description)
            .field("alpha_in_titles", &self.alpha_in_titles)
            .finish_non_exhaustive()
    }
}

impl Entry {
    /// An entry for the controller `name`, built by `factory`.
    pub fn new(
        name: &'static str,
        description: &'static str,
        factory: impl Fn(&Config, &Bound, &Model) -> Result<AnyController, ModelError>
            + Send
            + Sync
            + 'static,
    ) -> Self {
        Entry {
            name,
            description,
            alpha_in_titles: false,
            factory: Arc::new(factory),
        }
    }

    /// The same entry, with `nn.alpha` in the figures' titles.
    pub fn alpha_in_titles(mut self) -> Self {
        self.alpha_in_titles = true;
        self
    }

    /// The controller of `config` for the arm of `bound` in `model`, named after this entry.
    pub fn build(
        &self,
        config: &Config,
        bound: &Bound,
        model: &Model,
    ) -> Result<AnyController, ModelError> {
        Ok((self.factory)(config, bound, model)?.named(self.name))
    }
}

/// A controller that cannot be registered.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RegistryError {
    /// The name is registered already.
    #[error("a controller named `{0}` is registered already")]
    Taken(&'static str),
    /// The name is not one `sim.controller` can spell (empty, or not lowercase letters,
    /// digits and `_`).
    #[error("`{0}` cannot be a controller name: use lowercase letters, digits and `_`")]
    BadName(&'static str),
}

static REGISTRY: LazyLock<RwLock<Vec<Entry>>> = LazyLock::new(|| RwLock::new(builtins()));

fn read() -> std::sync::RwLockReadGuard<'static, Vec<Entry>> {
    // A panic while the lock is held cannot leave the list half-written (pushes only).
    REGISTRY.read().unwrap_or_else(|e| e.into_inner())
}

/// Registers a controller under its name; refuses a name that is taken or malformed.
pub fn register(entry: Entry) -> Result<(), RegistryError> {
    let ok = !entry.name.is_empty()
        && entry
            .name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        return Err(RegistryError::BadName(entry.name));
    }
    let mut list = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if list.iter().any(|e| e.name == entry.name) {
        return Err(RegistryError::Taken(entry.name));
    }
    list.push(entry);
    Ok(())
}

/// The entry called `name`, if registered.
pub fn get(name: &str) -> Option<Entry> {
    read().iter().find(|e| e.name == name).cloned()
}

/// Every registered name, the built-in ones first, then in the order of registration.
pub fn names() -> Vec<&'static str> {
    read().iter().map(|e| e.name).collect()
}

/// The built-in controllers' names, in their table order.
pub fn builtin_names() -> Vec<&'static str> {
    builtins().iter().map(|e| e.name).collect()
}

/// The built-in controllers.
fn builtins() -> Vec<Entry> {
    vec![
        Entry::new(
            "smfel",
            "PD + NNFC trained by the sliding-mode law (10): the paper's scheme",
            |c, b, _| Ok(AnyController::fel(fel(c, b, sliding_mode_laws(c, b)))),
        )
        .alpha_in_titles(),
        Entry::new(
            "pd",
            "the PD law alone (the CFC without the network)",
            |_, b, _| Ok(AnyController::pd(b.pd.clone())),
        ),
        Entry::new(
            "computed_torque",
            "computed torque on the believed analytic model ([computed_torque])",
            |c, b, m| {
                Ok(AnyController::computed_torque(ComputedTorque::from_config(
                    c, b, m,
                )?))
            },
        ),
        Entry::new(
            "integrator",
            "PD + the bias-only sliding-mode integrator (nn.alpha, nn.delta)",
            |c, b, _| {
                let i = Integrator::new(b.pd.clone(), b.alpha.clone(), b.delta.clone());
                Ok(AnyController::integrator(match c.nn.freeze_after_s {
                    Some(t) => i.frozen_after(t),
                    None => i,
                }))
            },
        )
        .alpha_in_titles(),
        Entry::new("pid", "PID ([pd] gains and [pid])", |_, b, _| {
            Ok(AnyController::pid(Pid::new(b.pd.clone(), b.ki.clone())))
        }),
        Entry::new(
            "smc",
            "boundary-layer sliding-mode control ([smc])",
            |_, b, _| {
                Ok(AnyController::smc(Smc {
                    pd: b.pd.clone(),
                    gain: b.smc_gain.clone(),
                    phi: b.smc_phi.clone(),
                }))
            },
        ),
        Entry::new(
            "fel_gradient",
            "PD + NNFC trained by Gomi and Kawato's gradient law (nn.eta)",
            |c, b, _| {
                let laws = b
                    .eta
                    .iter()
                    .map(|&eta| AnyLaw::Gradient(Gradient { eta }))
                    .collect();
                Ok(AnyController::fel(fel(c, b, laws)))
            },
        ),
    ]
}

/// Law (10) per joint, with the robust variants of `nn.robust` when given.
fn sliding_mode_laws(config: &Config, bound: &Bound) -> Vec<AnyLaw> {
    (0..bound.alpha.len())
        .map(|j| {
            let law = SlidingMode {
                alpha: bound.alpha[j],
                delta: bound.delta[j],
            };
            AnyLaw::SlidingMode(match &config.nn.robust {
                Some(r) => r.law(law),
                None => Robust::paper(law),
            })
        })
        .collect()
}

/// A feedback-error-learning controller of `config` with one law per joint: initial weights
/// drawn from `nn.seed`, joint 1 first, frozen after `nn.freeze_after_s` if given.
fn fel(config: &Config, bound: &Bound, laws: Vec<AnyLaw>) -> Fel<AnyLaw> {
    let nn = &config.nn;
    let mut rng = ChaCha8Rng::seed_from_u64(nn.seed);
    let inputs = bound.reference.input_map(&nn.inputs, &nn.input_scale);
    let nets = (0..laws.len())
        .map(|_| {
            Network::random(
                nn.activation,
                nn.hidden,
                inputs.len(),
                nn.init_range,
                &mut rng,
            )
        })
        .collect();
    let pd: Pd = bound.pd.clone();
    let mut fel = Fel::new(pd, laws, nn.inputs.clone(), nets).with_inputs(inputs);
    if config.log.network || config.log.seconds {
        fel = fel.with_diagnostics();
    }
    match nn.freeze_after_s {
        Some(t) => fel.frozen_after(t),
        None => fel,
    }
}

impl AnyController {
    /// Builds the controller `config.sim.controller` names, from its registry entry (see
    /// [this registry](self)), for the arm in `model`.
    pub fn from_config(config: &Config, bound: &Bound, model: &Model) -> Result<Self, ModelError> {
        let name = config.sim.controller.name();
        let entry = get(name).ok_or_else(|| ModelError::Unsupported {
            path: model.path().to_path_buf(),
            reason: format!(
                "sim.controller = \"{name}\" is not registered; the controllers are {}",
                names().join(", ")
            ),
        })?;
        entry.build(config, bound, model)
    }
}

impl ComputedTorque {
    /// The controller of `[computed_torque]` for the arm in `model`: its belief is the analytic
    /// model read from the MJCF with each link scaled by `computed_torque.mass_scale` (times
    /// the alias `scenario.model_error.mass_scale`, see [`Bound::mass_scale`]), told of the
    /// other scenarios when `computed_torque.informed` (or the alias
    /// `scenario.model_error.informed`).
    pub fn from_config(config: &Config, bound: &Bound, model: &Model) -> Result<Self, ModelError> {
        let mut belief = Chain::from_model(model)?;
        for (j, &factor) in bound.mass_scale.iter().enumerate() {
            if factor != 1.0 {
                belief.scale_link(j, factor);
            }
        }
        let later = inform(&mut belief, config, model);
        let ct = ComputedTorque::new(Box::new(belief), bound.pd.clone());
        Ok(match later {
            Some(p) => ct.told_of(p),
            None => ct,
        })
    }
}

/// Whether computed torque is told the truth about the other scenarios:
/// `computed_torque.informed`, or its alias `scenario.model_error.informed`.
pub fn informed(config: &Config) -> bool {
    config.computed_torque.informed
        || config
            .scenario
            .model_error
            .as_ref()
            .is_some_and(|m| m.informed)
}

/// When [`informed`], tells the believed model what it can model of the other scenarios: a
/// payload present from the start and the added viscous damping. A payload that arrives later
/// is returned, for the controller to take on at its time.
fn inform(belief: &mut Chain, config: &Config, model: &Model) -> Option<ToldPayload> {
    let set = config.scenario.bind(
        &config.origin,
        model.path(),
        &belief.robot().clone(),
        config.sim.dt_s,
    );
    let (true, Ok(set)) = (informed(config), set) else {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtins_are_the_config_spellings_in_table_order() {
        assert_eq!(
            builtin_names(),
            [
                "smfel",
                "pd",
                "computed_torque",
                "integrator",
                "pid",
                "smc",
                "fel_gradient"
            ]
        );
        assert!(matches!(
            register(Entry::new("Bad Name", "", |_, b, _| Ok(AnyController::pd(
                b.pd.clone()
            )))),
            Err(RegistryError::BadName(_))
        ));
    }
}
