//! Scenarios: what acts on the plant, or on the signals between plant and controller, while a
//! run goes on (payload changes, friction, disturbances, sensor noise, actuator effects).
//!
//! A scenario is a hook the loop calls at fixed points of every control step (see
//! [`crate::sim`]); it never reaches inside a controller. The no-op scenario is `()`.
//!
//! The scenarios, each in its own file, as data (kind, where, when, how much) bound from the
//! `[scenario.*]` config tables ([`crate::config::scenario`]):
//!
//! * [`payload`]: the distal link's mass and inertia change in the engine's model;
//! * [`friction`]: joint damping and Coulomb friction in the engine's model;
//! * [`disturbance`]: an external joint torque (`qfrc_applied`);
//! * [`noise`]: noise and a low-pass filter on the measured state;
//! * [`actuator`]: delay, lag and torque limit between controller and motors.
//!
//! [`ScenarioSet`] runs any of them together; none allocates per step.
//!
//! Each kind's magnitude in the default study of `smfel compare` is next to it
//! (`DEFAULT_MAGNITUDE` in its file; the payload's and the model error's here), and [`NAMES`]
//! is the one list of the kinds' names.

pub mod actuator;
pub mod disturbance;
pub mod friction;
pub mod noise;
pub mod payload;

pub use self::actuator::ActuatorModel;
pub use self::disturbance::{Disturbance, DisturbanceKind};
pub use self::friction::Friction;
pub use self::noise::SensorNoise;
pub use self::payload::Payload;

use rand::Rng;

use crate::dynamics::payload::PayloadSpec;
use crate::plant::{Plant, PlantError};

/// The scenario kinds by name, as the `[scenario.*]` tables and the studies call them, in the
/// order of the tables. `model_error` is what the model-based controllers believe (not a hook
/// on the plant); it is a kind of the default study all the same.
pub const NAMES: &[&str] = &[
    "payload",
    "friction",
    "disturbance",
    "sensor_noise",
    "actuator",
    "model_error",
];

/// The payload of the default study (`smfel compare`, scenario `payload`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadMagnitude {
    /// Its mass as a fraction of the distal link's (its inertia grows with it).
    pub mass_fraction: f64,
    /// When it arrives, as a fraction of the run's duration.
    pub at_fraction: f64,
}

/// The default study's payload: half the distal link's mass, arriving at half the run.
pub const PAYLOAD_DEFAULT_MAGNITUDE: PayloadMagnitude = PayloadMagnitude {
    mass_fraction: 0.5,
    at_fraction: 0.5,
};

/// The default study's model error: the model-based controllers believe this fraction of
/// every link's mass and inertia (`[scenario.model_error] mass_scale`).
pub const MODEL_ERROR_DEFAULT_MASS_SCALE: f64 = 0.7;

/// One config key a criterion's level sets (`smfel compare --levels`): its value goes from
/// `at_zero` (level 0, no perturbation) to `at_max` at the top level, linearly in the level,
/// or to `at_max_below` with the sign − for a criterion that has a sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelKey {
    /// The key as the config writes it (`scenario.KIND.KEY`).
    pub key: &'static str,
    /// Its unit (what the value is measured in).
    pub unit: &'static str,
    /// Its value at level 0.
    pub at_zero: f64,
    /// Its value at the top level (sign +, or no sign).
    pub at_max: f64,
    /// Its value at the top level with the sign −, when the criterion has a sign.
    pub at_max_below: Option<f64>,
}

impl LevelKey {
    /// The value at the fraction `x` in [0, 1] of the range (level i of N: x = i / (N − 1)),
    /// on the − side when `below`: (1 − x) · at_zero + x · end, so that both ends are exact.
    pub fn value(&self, x: f64, below: bool) -> f64 {
        let end = match (below, self.at_max_below) {
            (true, Some(b)) => b,
            _ => self.at_max,
        };
        (1.0 - x) * self.at_zero + x * end
    }
}

/// How a scenario kind's magnitude grows with the level of `smfel compare --levels`: every
/// key of `keys` moves together; the first is the criterion's magnitude in the tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelMap {
    /// The keys it sets, the magnitude's first.
    pub keys: &'static [LevelKey],
    /// Whether its table has a `seed` key (a registered scenario's: set to each cell's seed).
    pub seeded: bool,
}

impl LevelMap {
    /// Whether the criterion has a sign (its first key has an `at_max_below`).
    pub fn signed(&self) -> bool {
        self.keys.first().is_some_and(|k| k.at_max_below.is_some())
    }
    /// Every key's value at the fraction `x` of the range, on the − side when `below`.
    pub fn values(&self, x: f64, below: bool) -> Vec<f64> {
        self.keys.iter().map(|k| k.value(x, below)).collect()
    }
}

/// The levels of the payload: its mass from 0 to 1 × the distal link's mass, arriving at
/// half the run (as the default study's).
pub const PAYLOAD_LEVELS: LevelMap = LevelMap {
    keys: &[LevelKey {
        key: "scenario.payload.mass_kg",
        unit: "x the distal link's mass",
        at_zero: 0.0,
        at_max: 1.0,
        at_max_below: None,
    }],
    seeded: false,
};

/// Hooks into one control step. Every method defaults to doing nothing; none may allocate.
pub trait Scenario {
    /// After the plant is measured, before the controller sees it: may change the measured
    /// angles and velocities (sensor noise, filtering, delay).
    fn measure(&mut self, t_s: f64, q: &mut [f64], dq: &mut [f64]) {
        let _ = (t_s, q, dq);
    }
    /// Between the controller and the actuators: may change the torque command (lag, delay,
    /// limits).
    fn command(&mut self, t_s: f64, tau_nm: &mut [f64]) {
        let _ = (t_s, tau_nm);
    }
    /// After the command is set, before the plant steps: may act on the plant itself
    /// (external torques, its model).
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        let _ = (t_s, plant);
        Ok(())
    }
    /// Whether [`Scenario::measure`] changes what the controller sees (the log then keeps the
    /// measured state beside the true one). Default: no.
    fn changes_measurement(&self) -> bool {
        false
    }
}

/// No scenario: the plant as modelled, measured exactly, commanded as computed.
impl Scenario for () {}

impl<S: Scenario + ?Sized> Scenario for &mut S {
    fn measure(&mut self, t_s: f64, q: &mut [f64], dq: &mut [f64]) {
        (**self).measure(t_s, q, dq)
    }
    fn command(&mut self, t_s: f64, tau_nm: &mut [f64]) {
        (**self).command(t_s, tau_nm)
    }
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        (**self).before_step(t_s, plant)
    }
    fn changes_measurement(&self) -> bool {
        (**self).changes_measurement()
    }
}

/// A standard normal sample (Box–Muller on two uniform samples), allocation-free.
pub fn gaussian(rng: &mut impl Rng) -> f64 {
    // u1 in (0, 1]: ln never sees 0.
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Any of the scenarios at once. Each control step: the sensor noise changes what is
/// measured; the actuators change the command; then friction (once), the payload (once, at its
/// time), the disturbance and the actuators' saturation count act on the plant. The registered
/// scenarios' hooks run after the built-in ones', in the order of their names.
#[derive(Debug, Default)]
pub struct ScenarioSet {
    /// The payload.
    pub payload: Option<Payload>,
    /// The added friction.
    pub friction: Option<Friction>,
    /// The external torque.
    pub disturbance: Option<Disturbance>,
    /// The sensor noise.
    pub sensor_noise: Option<SensorNoise>,
    /// The actuators.
    pub actuator: Option<ActuatorModel>,
    /// The registered scenarios that are on (`config::registry::register_scenario`).
    pub registered: Registered,
}

/// The registered scenarios of a [`ScenarioSet`], behind boxes.
#[derive(Default)]
pub struct Registered(Vec<Box<dyn Scenario + Send>>);

impl Registered {
    /// Adds one.
    pub fn push(&mut self, scenario: Box<dyn Scenario + Send>) {
        self.0.push(scenario);
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl std::fmt::Debug for Registered {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Registered({} scenarios)", self.0.len())
    }
}

impl ScenarioSet {
    /// Whether no scenario is on.
    pub fn is_empty(&self) -> bool {
        self.payload.is_none()
            && self.friction.is_none()
            && self.disturbance.is_none()
            && self.sensor_noise.is_none()
            && self.actuator.is_none()
            && self.registered.is_empty()
    }

    /// Whether what the controller sees differs from the plant's state.
    pub fn changes_measurement(&self) -> bool {
        self.sensor_noise.is_some() || self.registered.0.iter().any(|s| s.changes_measurement())
    }

    /// Applies what acts from the start (friction, a payload at t = 0) to a plant at its
    /// start, so that a plant that cannot do it fails here, before the loop, not in it.
    /// `Err` names the scenario that failed (`"friction"`, `"payload"`).
    pub fn start(&mut self, plant: &mut dyn Plant) -> Result<(), (&'static str, PlantError)> {
        if let Some(f) = &mut self.friction {
            f.apply(plant).map_err(|e| ("friction", e))?;
        }
        if let Some(p) = &mut self.payload {
            if p.at_s <= 0.0 {
                p.apply(plant).map_err(|e| ("payload", e))?;
            } else {
                // A change that changes nothing, now: a plant that cannot take the payload
                // fails here, and one that must copy a shared model does it before the loop.
                plant
                    .add_payload(&PayloadSpec::nothing(p.joint))
                    .map_err(|e| ("payload", e))?;
            }
        }
        Ok(())
    }

    /// What the summary records about the run.
    pub fn report(&self) -> ScenarioReport {
        ScenarioReport {
            active: Vec::new(),
            payload_applied: self.payload.as_ref().map(Payload::applied),
            saturation_share: self.actuator.as_ref().map(ActuatorModel::saturation_share),
        }
    }
}

impl Scenario for ScenarioSet {
    fn measure(&mut self, t_s: f64, q: &mut [f64], dq: &mut [f64]) {
        if let Some(s) = &mut self.sensor_noise {
            s.measure(t_s, q, dq);
        }
        for s in &mut self.registered.0 {
            s.measure(t_s, q, dq);
        }
    }
    fn command(&mut self, t_s: f64, tau_nm: &mut [f64]) {
        if let Some(a) = &mut self.actuator {
            a.command(t_s, tau_nm);
        }
        for s in &mut self.registered.0 {
            s.command(t_s, tau_nm);
        }
    }
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        if let Some(f) = &mut self.friction {
            f.before_step(t_s, plant)?;
        }
        if let Some(p) = &mut self.payload {
            p.before_step(t_s, plant)?;
        }
        if let Some(d) = &mut self.disturbance {
            d.before_step(t_s, plant)?;
        }
        if let Some(a) = &mut self.actuator {
            a.before_step(t_s, plant)?;
        }
        for s in &mut self.registered.0 {
            s.before_step(t_s, plant)?;
        }
        Ok(())
    }
    fn changes_measurement(&self) -> bool {
        ScenarioSet::changes_measurement(self)
    }
}

/// What a run's scenarios report (`summary.json`, key `scenarios`).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ScenarioReport {
    /// The scenario tables that were on, in config order.
    #[serde(default)]
    pub active: Vec<String>,
    /// Whether the payload arrived during the run (`None`: no payload).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_applied: Option<bool>,
    /// Share of the control steps in which each joint's torque was saturated (the limit or
    /// the MJCF `ctrlrange` cut it), joint 1 first (`None`: no actuator scenario).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation_share: Option<Vec<f64>>,
}
