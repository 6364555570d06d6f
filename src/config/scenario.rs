//! `[scenario.*]`: what acts on the plant or on the signals during a run (see
//! [`crate::scenario`]). Every table is optional and off when absent; any number of them may be
//! on at once. Every key has a default, so `--set scenario.payload.mass_kg=2` alone turns the
//! payload on. The range checks run in [`ScenarioConfig::validate`] (with the config) and,
//! for what needs the arm, in [`ScenarioConfig::bind`].

use std::path::Path;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::value::{check_each, check_range, Range};
use super::{registry, show, ConfigError, PerJoint};
use crate::robot::Robot;
use crate::scenario::payload::PayloadSpec;
use crate::scenario::{
    ActuatorModel, Disturbance, DisturbanceKind, Friction, Payload, ScenarioSet, SensorNoise,
};

/// The scenario tables.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// A payload on the distal link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadConfig>,
    /// Joint friction added to the model's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionConfig>,
    /// An external joint torque.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<DisturbanceConfig>,
    /// Noise (and a filter) on the measured state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_noise: Option<SensorNoiseConfig>,
    /// Torque limits, lag and delay between controller and motors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<ActuatorConfig>,
    /// What computed torque believes: an alias of `[computed_torque]`'s `mass_scale` and
    /// `informed`, kept where it was given so that the summary echoes it (see
    /// [`ModelErrorConfig`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_error: Option<ModelErrorConfig>,
    /// The tables of the registered scenarios that are on
    /// ([`crate::config::registry::register_scenario`]), by name.
    #[serde(flatten, skip_deserializing)]
    pub registered: super::tables::Tables,
}

/// `[scenario.payload]`: the distal link (the body the last joint moves) takes on `mass_kg` at
/// its centre of mass at time `at_s`, in the engine's model; nothing is told to the controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadConfig {
    /// Added mass (kg, default 1; negative removes mass, the link keeps > 0).
    #[serde(default = "one")]
    pub mass_kg: f64,
    /// When it arrives (s, default 0: present from the start).
    #[serde(default)]
    pub at_s: f64,
    /// Rotational inertia added about the centre of mass, the same about every axis (kg m²).
    /// Absent (the default): the link's inertia grows with its mass, I·(m + Δm)/m, as if the
    /// payload were shaped like the link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<f64>,
}

/// `[scenario.friction]`: viscous damping and Coulomb friction added to every joint's own
/// (MuJoCo's `damping` and `frictionloss`), from the start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// Added damping D per joint (N m s/rad, default 0): τ_passive = −D q̇.
    #[serde(default = "zero")]
    pub damping: PerJoint,
    /// Added friction loss per joint (N m, default 0): MuJoCo's dry-friction constraint.
    #[serde(default = "zero")]
    pub frictionloss_nm: PerJoint,
}

/// `[scenario.disturbance]`: an external joint torque through `qfrc_applied`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// "step" (default), "impulse", "sinusoid" or "noise".
    #[serde(default)]
    pub kind: DisturbanceKind,
    /// Per joint: the step's torque, the impulse's torque over its duration, the sinusoid's
    /// amplitude, the noise's standard deviation per control step (N m, default 10).
    #[serde(default = "ten")]
    pub torque_nm: PerJoint,
    /// When it starts (s, default 0).
    #[serde(default)]
    pub start_s: f64,
    /// How long it lasts (s). Absent: to the end of the run; an impulse: one control period.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// The sinusoid's frequency (Hz, default 1).
    #[serde(default = "one")]
    pub frequency_hz: f64,
    /// Seed of the noise (default 1).
    #[serde(default = "seed_one")]
    pub seed: u64,
}

/// `[scenario.sensor_noise]`: Gaussian noise on the q and q̇ the controller sees (the log keeps
/// the true state too), then an optional first-order low-pass filter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorNoiseConfig {
    /// Standard deviation on q per joint (rad, default 0.001).
    #[serde(default = "milli")]
    pub q_std_rad: PerJoint,
    /// Standard deviation on q̇ per joint (rad/s, default 0.01).
    #[serde(default = "centi")]
    pub dq_std_rad_s: PerJoint,
    /// Cut-off of the low-pass filter on the noisy q and q̇ (Hz). Absent (the default): none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cutoff_hz: Option<f64>,
    /// Seed of the noise (default 1).
    #[serde(default = "seed_one")]
    pub seed: u64,
}

/// `[scenario.actuator]`: between the controller and the motors, in this order: a delay of
/// `delay_steps` control steps, a first-order lag, a torque limit. The MJCF `ctrlrange`, where
/// the model has one, clamps after these as always.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorConfig {
    /// Torque limit per joint (N m), |τ| ≤ limit. Absent (the default): only the MJCF's
    /// `ctrlrange`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit_nm: Option<PerJoint>,
    /// Time constant of the first-order lag τ̇_applied = (τ_cmd − τ_applied)/T (s, default 0:
    /// none), discretised exactly over a control step.
    #[serde(default)]
    pub lag_s: f64,
    /// Delay (control steps, default 0): the command of step k acts at step k + delay; zero
    /// torque before.
    #[serde(default)]
    pub delay_steps: usize,
}

/// `[scenario.model_error]`, a documented alias of computed torque's own belief config: not a
/// scenario (nothing acts on the plant or the signals), but what computed torque believes.
/// `mass_scale` multiplies `computed_torque.mass_scale`, `informed` is
/// `computed_torque.informed` (either one on tells the model); a run with
/// `scenario.model_error = {mass_scale = 0.7, informed = true}` gives the same trajectory as one
/// with `computed_torque.mass_scale = 0.7` and `computed_torque.informed = true`. It is kept
/// under `[scenario]` so that the summaries of the runs that use it (and compare's
/// `model_error` cells) stay as they were, listed among the active scenarios.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelErrorConfig {
    /// Belief per link (the body joint j moves), as a multiple of the truth (default 1).
    #[serde(default = "one_all")]
    pub mass_scale: PerJoint,
    /// Tell the model the truth about the other scenarios it can model: a payload present
    /// from the start (`at_s = 0`) and the added viscous damping (default false). A payload
    /// that arrives later, and Coulomb friction, stay unknown.
    #[serde(default)]
    pub informed: bool,
}

fn one() -> f64 {
    1.0
}
fn seed_one() -> u64 {
    1
}
fn zero() -> PerJoint {
    PerJoint::All(0.0)
}
fn ten() -> PerJoint {
    PerJoint::All(10.0)
}
fn milli() -> PerJoint {
    PerJoint::All(0.001)
}
fn centi() -> PerJoint {
    PerJoint::All(0.01)
}
fn one_all() -> PerJoint {
    PerJoint::All(1.0)
}

/// The longest delay `scenario.actuator.delay_steps` may ask for.
pub const MAX_DELAY_STEPS: usize = 100_000;

impl ScenarioConfig {
    /// Takes the registered scenarios' tables out of a `[scenario]` table (a study file's
    /// named scenario), read and checked as the loader reads them.
    pub fn take_registered(
        table: &mut toml::Table,
        origin: &str,
    ) -> Result<super::tables::Tables, ConfigError> {
        let mut outer = toml::Table::new();
        outer.insert("scenario".into(), toml::Value::Table(std::mem::take(table)));
        let taken = super::tables::take(&mut outer, &registry::tables(), origin);
        if let Some(toml::Value::Table(rest)) = outer.remove("scenario") {
            *table = rest;
        }
        Ok(taken?.scenario)
    }

    /// Whether no table is on.
    pub fn is_off(&self) -> bool {
        self == &ScenarioConfig::default()
    }

    /// The names of the tables that are on, in the order of the struct.
    pub fn active(&self) -> Vec<&'static str> {
        let mut on = Vec::new();
        let mut add = |cond: bool, name| {
            if cond {
                on.push(name)
            }
        };
        add(self.payload.is_some(), "payload");
        add(self.friction.is_some(), "friction");
        add(self.disturbance.is_some(), "disturbance");
        add(self.sensor_noise.is_some(), "sensor_noise");
        add(self.actuator.is_some(), "actuator");
        add(self.model_error.is_some(), "model_error");
        on.extend(
            self.registered
                .iter()
                .filter_map(|(name, _)| registry::scenario(name).map(|e| e.name)),
        );
        on
    }

    /// Range checks that need no arm; the first violation is reported with its key.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| {
            Err(ConfigError::Key {
                origin: origin.to_string(),
                key: format!("scenario.{key}"),
                message,
            })
        };
        let check = |key: &str, v: f64, range| {
            check_range(origin, &format!("scenario.{key}"), v, range, None)
        };
        let each = |key: &str, values: &PerJoint, range| {
            check_each(origin, &format!("scenario.{key}"), values, range)
        };
        let (non_negative, positive) = (Range::NonNegative, Range::Positive);
        if let Some(p) = &self.payload {
            check("payload.mass_kg", p.mass_kg, Range::Finite("(kg)"))?;
            check("payload.at_s", p.at_s, non_negative)?;
            if let Some(i) = p.inertia_kgm2 {
                check("payload.inertia_kgm2", i, non_negative)?;
            }
        }
        if let Some(f) = &self.friction {
            each("friction.damping", &f.damping, non_negative)?;
            each("friction.frictionloss_nm", &f.frictionloss_nm, non_negative)?;
        }
        if let Some(d) = &self.disturbance {
            each(
                "disturbance.torque_nm",
                &d.torque_nm,
                Range::Finite("(N m)"),
            )?;
            check("disturbance.start_s", d.start_s, non_negative)?;
            if let Some(t) = d.duration_s {
                check("disturbance.duration_s", t, positive)?;
            }
            check("disturbance.frequency_hz", d.frequency_hz, positive)?;
        }
        if let Some(n) = &self.sensor_noise {
            each("sensor_noise.q_std_rad", &n.q_std_rad, non_negative)?;
            each("sensor_noise.dq_std_rad_s", &n.dq_std_rad_s, non_negative)?;
            if let Some(fc) = n.cutoff_hz {
                check("sensor_noise.cutoff_hz", fc, positive)?;
            }
        }
        if let Some(a) = &self.actuator {
            if let Some(limit) = &a.torque_limit_nm {
                each("actuator.torque_limit_nm", limit, positive)?;
            }
            check("actuator.lag_s", a.lag_s, non_negative)?;
            if a.delay_steps > MAX_DELAY_STEPS {
                return bad(
                    "actuator.delay_steps",
                    format!(
                        "must be at most {MAX_DELAY_STEPS} control steps, got {}",
                        a.delay_steps
                    ),
                );
            }
        }
        if let Some(m) = &self.model_error {
            each("model_error.mass_scale", &m.mass_scale, positive)?;
        }
        Ok(())
    }

    /// The scenarios for the arm `robot` (from `model`) with control period `dt_s`; per-joint
    /// lists must have one value per joint, and a payload must leave the link a positive mass.
    pub fn bind(
        &self,
        origin: &str,
        model: &Path,
        robot: &Robot,
        dt_s: f64,
    ) -> Result<ScenarioSet, ConfigError> {
        let joints = robot.joint_names();
        let r = |key: &str, v: &PerJoint| -> Result<DVector<f64>, ConfigError> {
            v.resolve(origin, &format!("scenario.{key}"), model, &joints)
        };
        let vec = |v: DVector<f64>| v.as_slice().to_vec();
        let n = robot.dof();
        let mut set = ScenarioSet::default();
        if let Some(p) = &self.payload {
            let joint = n - 1;
            let m = robot.bodies[robot.joints[joint].body].mass;
            if m + p.mass_kg <= 0.0 {
                return Err(ConfigError::Key {
                    origin: origin.into(),
                    key: "scenario.payload.mass_kg".into(),
                    message: format!(
                        "{} kg would leave the distal link '{}' of {} kg with no mass",
                        show(p.mass_kg),
                        robot.bodies[robot.joints[joint].body].name,
                        show(m)
                    ),
                });
            }
            let spec = match p.inertia_kgm2 {
                Some(i) => PayloadSpec::isotropic(joint, p.mass_kg, i),
                None => PayloadSpec::like_the_link(joint, p.mass_kg, m),
            };
            set.payload = Some(Payload::at(spec, p.at_s));
        }
        if let Some(f) = &self.friction {
            set.friction = Some(Friction::new(
                vec(r("friction.damping", &f.damping)?),
                vec(r("friction.frictionloss_nm", &f.frictionloss_nm)?),
            ));
        }
        if let Some(d) = &self.disturbance {
            let duration = match (d.kind, d.duration_s) {
                (_, Some(t)) => Some(t),
                (DisturbanceKind::Impulse, None) => Some(dt_s),
                (_, None) => None,
            };
            set.disturbance = Some(Disturbance::new(
                d.kind,
                vec(r("disturbance.torque_nm", &d.torque_nm)?),
                d.start_s,
                duration,
                d.frequency_hz,
                d.seed,
            ));
        }
        if let Some(s) = &self.sensor_noise {
            set.sensor_noise = Some(SensorNoise::new(
                vec(r("sensor_noise.q_std_rad", &s.q_std_rad)?),
                vec(r("sensor_noise.dq_std_rad_s", &s.dq_std_rad_s)?),
                s.cutoff_hz,
                dt_s,
                s.seed,
            ));
        }
        if let Some(a) = &self.actuator {
            let limit = match &a.torque_limit_nm {
                Some(l) => Some(vec(r("actuator.torque_limit_nm", l)?)),
                None => None,
            };
            set.actuator = Some(ActuatorModel::new(n, limit, a.lag_s, a.delay_steps, dt_s));
        }
        let ctx = registry::ScenarioContext {
            origin,
            model,
            robot,
            joint_names: &joints,
            dt_s,
        };
        for (name, value) in self.registered.iter() {
            let entry = registry::scenario(name).ok_or_else(|| ConfigError::Key {
                origin: origin.into(),
                key: format!("scenario.{name}"),
                message: "is not a registered scenario".into(),
            })?;
            set.registered.push(entry.build(value, &ctx)?);
        }
        Ok(set)
    }

    /// The alias `model_error.mass_scale` per joint (1 when the table is off), which multiplies
    /// `computed_torque.mass_scale`.
    pub fn belief_scale(
        &self,
        origin: &str,
        model: &Path,
        joints: &[String],
    ) -> Result<DVector<f64>, ConfigError> {
        match &self.model_error {
            Some(m) => {
                m.mass_scale
                    .resolve(origin, "scenario.model_error.mass_scale", model, joints)
            }
            None => Ok(DVector::from_element(joints.len(), 1.0)),
        }
    }
}
