//! The default study and study files: every controller under every scenario kind (the
//! magnitudes from [`crate::scenario`]), seeds 1, 2, 3; a study file overrides any part.

use std::path::Path;

use serde::Deserialize;

use super::{CompareError, NamedScenario, Study};
use crate::config::design::HORIZON_S;
use crate::config::scenario::{
    ActuatorConfig, DisturbanceConfig, FrictionConfig, ModelErrorConfig, PayloadConfig,
    SensorNoiseConfig,
};
use crate::config::{Config, ControllerKind, PerJoint, ScenarioConfig};
use crate::experiment::{self, RunError};
use crate::mujoco::Model;
use crate::robot::Robot;
use crate::scenario;

/// A study file (TOML): every key optional; a `[[scenario]]` with only a `name` that is one of
/// [`super::kinds`] takes that kind's default magnitudes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    controllers: Option<Vec<ControllerKind>>,
    seeds: Option<Vec<u64>>,
    #[serde(default)]
    set: Vec<String>,
    scenario: Option<Vec<toml::Table>>,
}

/// The default scenario of `kind` for the arm `robot` under `config`: magnitudes relative to
/// the arm and the run, each kept next to its scenario kind in [`crate::scenario`] (and
/// documented in the README):
///
/// * payload: half the distal link's mass, arriving at half the run (inertia grows with it);
/// * friction: damping 5 N m s/rad and friction loss 5 N m on every joint;
/// * disturbance: a step of 20 N m on every joint from half the run on;
/// * sensor_noise: σ = 1 mrad on q and 10 mrad/s on q̇, no filter;
/// * actuator: a limit of 1.2 × the largest |τ*| the reference needs per joint (when the
///   analytic model accepts the arm), a lag of 5 ms and a delay of 2 control steps;
/// * model_error: the model-based controllers believe 70 % of every link's mass and inertia;
/// * a registered scenario: the table its entry gives for the arm and the run
///   ([`crate::config::registry::ScenarioEntry::in_default_study`]).
pub fn default_scenarios(
    kind: &str,
    config: &Config,
    robot: &Robot,
    tau_star_max_nm: Option<&[f64]>,
) -> Option<ScenarioConfig> {
    let run_s = config.sim.duration_s;
    let mut s = ScenarioConfig::default();
    match kind {
        "nominal" => {}
        "payload" => {
            let m = scenario::PAYLOAD_DEFAULT_MAGNITUDE;
            let distal = robot.joints.last()?.body;
            s.payload = Some(PayloadConfig {
                mass_kg: m.mass_fraction * robot.bodies[distal].mass,
                at_s: m.at_fraction * run_s,
                inertia_kgm2: None,
            })
        }
        "friction" => {
            let m = scenario::friction::DEFAULT_MAGNITUDE;
            s.friction = Some(FrictionConfig {
                damping: PerJoint::All(m.damping),
                frictionloss_nm: PerJoint::All(m.frictionloss_nm),
            })
        }
        "disturbance" => {
            let m = scenario::disturbance::DEFAULT_MAGNITUDE;
            s.disturbance = Some(DisturbanceConfig {
                kind: m.kind,
                torque_nm: PerJoint::All(m.torque_nm),
                start_s: m.start_fraction * run_s,
                duration_s: None,
                frequency_hz: m.frequency_hz,
                seed: 1,
            })
        }
        "sensor_noise" => {
            let m = scenario::noise::DEFAULT_MAGNITUDE;
            s.sensor_noise = Some(SensorNoiseConfig {
                q_std_rad: PerJoint::All(m.q_std_rad),
                dq_std_rad_s: PerJoint::All(m.dq_std_rad_s),
                cutoff_hz: None,
                seed: 1,
            })
        }
        "actuator" => {
            let m = scenario::actuator::DEFAULT_MAGNITUDE;
            s.actuator = Some(ActuatorConfig {
                torque_limit_nm: tau_star_max_nm
                    .map(|t| PerJoint::Each(t.iter().map(|v| m.limit_factor * v).collect())),
                lag_s: m.lag_s,
                delay_steps: m.delay_steps,
            })
        }
        "model_error" => {
            s.model_error = Some(ModelErrorConfig {
                mass_scale: PerJoint::All(scenario::MODEL_ERROR_DEFAULT_MASS_SCALE),
                informed: false,
            })
        }
        other => {
            let entry = crate::config::registry::scenario(other)?;
            s.registered
                .insert(entry.name, entry.magnitude(robot, run_s)?);
        }
    }
    Some(s)
}

/// The largest |τ*_j| of the reference over the run's first [`HORIZON_S`] at most (N m; the
/// design's horizon, so that checking a long study costs no more than a short one's), τ* =
/// M(q_des) q̈_des + C q̇_des + G − τ_passive on the analytic model; `None` when the model
/// refuses the arm.
pub fn tau_star_max(model: &Model, config: &Config) -> Option<Vec<f64>> {
    let chain = experiment::analytic_model(model).ok()?;
    let bound = config
        .bind(model.path(), &chain.robot().joint_names())
        .ok()?;
    let horizon = (HORIZON_S / config.sim.dt_s).round() as u64;
    Some(crate::log::IdealTorque::new(chain).max_abs_over(
        &bound.reference,
        config.steps().min(horizon),
        config.sim.dt_s,
    ))
}

/// The presets the default study runs beside the registered controllers, as `BASE+PRESET`
/// entries: the bounded-learning preset and the derived design (`configs/robust.toml`,
/// `configs/auto.toml`; each only where its file is found, see [`super::preset_file`]).
pub const DEFAULT_PRESETS: [&str; 2] = ["smfel+robust", "smfel+auto"];

/// The default study on `model` under its layered config: every controller and
/// [`DEFAULT_PRESETS`], every kind, seeds 1, 2, 3.
pub fn default_study(model: &Path, config: &Config) -> Result<Study, CompareError> {
    scenarios_by_name(
        model,
        config,
        &super::kinds()
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>(),
    )
    .map(|scenarios| Study {
        controllers: super::controllers()
            .into_iter()
            .chain(
                DEFAULT_PRESETS
                    .iter()
                    .map(|name| ControllerKind::unregistered(name))
                    .filter(|kind| super::preset_of(*kind, model).is_ok()),
            )
            .collect(),
        scenarios,
        seeds: vec![1, 2, 3],
        sets: Vec::new(),
    })
}

/// The default scenarios of these kinds on `model`.
pub fn scenarios_by_name(
    model: &Path,
    config: &Config,
    names: &[String],
) -> Result<Vec<NamedScenario>, CompareError> {
    let m = Model::from_xml(model).map_err(|e| RunError::Model(e.into()))?;
    let robot = Robot::from_model(&m).map_err(RunError::Model)?;
    let tau = tau_star_max(&m, config);
    names
        .iter()
        .map(|name| {
            default_scenarios(name, config, &robot, tau.as_deref())
                .map(|scenario| NamedScenario {
                    name: name.clone(),
                    scenario,
                })
                .ok_or_else(|| {
                    let kinds = super::kinds();
                    let near = crate::config::keys::nearest(name, kinds.iter().copied())
                        .map(|n| format!("; did you mean `{n}`?"))
                        .unwrap_or_default();
                    CompareError::Study(format!(
                        "unknown scenario kind `{}`; the kinds are {}{near}",
                        crate::config::clip(name),
                        kinds.join(", ")
                    ))
                })
        })
        .collect()
}

/// Reads a study file; what it leaves out comes from `fallback`.
pub fn read_study(
    path: &Path,
    model: &Path,
    config: &Config,
    fallback: Study,
) -> Result<Study, CompareError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CompareError::Study(format!("{origin}: cannot read the study: {e}")))?;
    let value: toml::Value = toml::from_str(&text).map_err(|e| {
        CompareError::Study(format!(
            "{origin}: {}",
            crate::config::clip_message(e.message())
        ))
    })?;
    let file: StudyFile = serde_path_to_error::deserialize(value).map_err(|e| {
        CompareError::Study(format!(
            "{origin}: key `{}`: {}",
            crate::config::clip(&e.path().to_string()),
            crate::config::clip_message(e.inner().message())
        ))
    })?;
    let mut study = fallback;
    if let Some(c) = file.controllers {
        if c.is_empty() {
            return Err(CompareError::Study(format!(
                "{origin}: key `controllers`: give at least one"
            )));
        }
        study.controllers = c;
    }
    if let Some(s) = file.seeds {
        if s.is_empty() {
            return Err(CompareError::Study(format!(
                "{origin}: key `seeds`: give at least one"
            )));
        }
        study.seeds = s;
    }
    study.sets = file.set;
    if let Some(entries) = file.scenario {
        let mut scenarios = Vec::new();
        for (i, mut table) in entries.into_iter().enumerate() {
            let name = match table.remove("name") {
                Some(toml::Value::String(n)) if !n.is_empty() => n,
                _ => {
                    return Err(CompareError::Study(format!(
                        "{origin}: key `scenario[{i}].name`: every scenario needs a name (a string)"
                    )))
                }
            };
            let scenario = if table.is_empty() && super::kinds().contains(&name.as_str()) {
                scenarios_by_name(model, config, std::slice::from_ref(&name))?
                    .remove(0)
                    .scenario
            } else {
                let within = format!("{origin}, scenario `{name}`");
                let registered =
                    ScenarioConfig::take_registered(&mut table, &within).map_err(|source| {
                        CompareError::Config {
                            cell: format!("scenario `{name}`"),
                            source,
                        }
                    })?;
                let de = toml::Value::Table(table);
                let mut scenario = serde_path_to_error::deserialize::<_, ScenarioConfig>(de)
                    .map_err(|e| {
                        CompareError::Study(format!(
                            "{origin}: key `scenario[{i}].{}`: {}",
                            e.path(),
                            crate::config::clip_message(e.inner().message())
                        ))
                    })?;
                scenario.registered = registered;
                scenario
            };
            scenario
                .validate(&format!("{origin}, scenario `{name}`"))
                .map_err(|source| CompareError::Config {
                    cell: format!("scenario `{name}`"),
                    source,
                })?;
            if scenarios.iter().any(|s: &NamedScenario| s.name == name) {
                return Err(CompareError::Study(format!(
                    "{origin}: scenario `{name}` is given twice"
                )));
            }
            scenarios.push(NamedScenario { name, scenario });
        }
        if scenarios.is_empty() {
            return Err(CompareError::Study(format!(
                "{origin}: key `scenario`: give at least one"
            )));
        }
        study.scenarios = scenarios;
    }
    Ok(study)
}
