//! `computed_torque`: computed torque on the believed analytic model (`[computed_torque]`),
//! the classical model-based alternative.

use crate::config::registry::{BuildError, Entry};
use crate::config::{Bound, Config, Joints};
use crate::control::any::AnyController;
use crate::control::computed_torque::{ComputedTorque, ComputedTorqueConfig, ToldPayload};
use crate::dynamics::chain::Chain;
use crate::dynamics::Dynamics;
use crate::mujoco::Model;

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new(
        "computed_torque",
        "computed torque on the believed analytic model ([computed_torque])",
        |c, b, m| {
            Ok(AnyController::computed_torque(ComputedTorque::from_config(
                c, b, m,
            )?))
        },
    )
    .table::<ComputedTorqueConfig>()
}

impl ComputedTorque {
    /// The controller of `[computed_torque]` for the arm in `model`, with the outer-loop gains
    /// of `computed_torque.kp`, `kd` (the `[pd]` gains where absent): its belief is the analytic
    /// model read from the MJCF with each link scaled by `computed_torque.mass_scale` (times
    /// the alias `scenario.model_error.mass_scale`), told of the other scenarios when
    /// `computed_torque.informed` (or the alias `scenario.model_error.informed`).
    pub fn from_config(config: &Config, bound: &Bound, model: &Model) -> Result<Self, BuildError> {
        let table: ComputedTorqueConfig = config.table()?;
        let joints = Joints {
            origin: &config.origin,
            model: model.path(),
            names: &bound.joints,
        };
        let scale = table.mass_scale(&joints)?.component_mul(
            &config
                .scenario
                .belief_scale(&config.origin, model.path(), &bound.joints)?,
        );
        let mut belief = Chain::from_model(model)?;
        for (j, &factor) in scale.iter().enumerate() {
            if factor != 1.0 {
                belief.scale_link(j, factor);
            }
        }
        let later = inform(&mut belief, config, table.informed, model);
        let gains = table.gains(&bound.pd, &joints)?;
        let ct = ComputedTorque::new(Box::new(belief), gains);
        Ok(match later {
            Some(p) => ct.told_of(p),
            None => ct,
        })
    }
}

/// Whether computed torque is told the truth about the other scenarios:
/// `computed_torque.informed`, or its alias `scenario.model_error.informed`.
fn informed(config: &Config, own: bool) -> bool {
    own || config
        .scenario
        .model_error
        .as_ref()
        .is_some_and(|m| m.informed)
}

/// When [`informed`], tells the believed model what it can model of the other scenarios: a
/// payload present from the start and the added viscous damping. A payload that arrives later
/// is returned, for the controller to take on at its time.
fn inform(belief: &mut Chain, config: &Config, own: bool, model: &Model) -> Option<ToldPayload> {
    let set = config.scenario.bind(
        &config.origin,
        model.path(),
        &belief.robot().clone(),
        config.sim.dt_s,
    );
    let (true, Ok(set)) = (informed(config, own), set) else {
        return None;
    };
    let mut later = None;
    if let Some(p) = set.payload {
        if p.at_s <= 0.0 {
            Dynamics::add_payload(belief, &p.spec);
        } else {
            later = Some(ToldPayload {
                at_s: p.at_s,
                spec: p.spec,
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
