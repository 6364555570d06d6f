//! Run configuration: TOML through serde, validated with errors that name the key.
//!
//! * this module: the schema, and range checks per key;
//! * [`layers`]: where the values come from, later wins: the built-in defaults
//!   (`configs/default.toml`, embedded in the binary), the model's preset
//!   (`configs/NAME.toml` beside `models/NAME.xml`, or `NAME.toml` beside the model file), a
//!   user file (`--config`), then `--set key=value` overrides;
//! * [`bind`]: per-joint values resolved against the arm's joints.
//!
//! A per-joint key ([`PerJoint`]) takes a number, which every joint gets, or a list of one
//! number per joint. The built-in defaults assume no joint count; what only makes sense for
//! one arm (its PD gains and reference) lives in that arm's preset.

use std::fmt;

use serde::de::{self, Deserializer};
use serde::{Deserialize, Serialize};

use crate::control::fel::network::{Activation, Input, InputScale, NetworkKind, RbfCentres};

pub mod ablations;
pub mod advice;
pub mod bind;
pub mod controllers;
pub mod design;
pub mod keys;
pub mod layers;
pub mod phases;
pub mod registry;
pub mod robust;
pub mod scenario;
pub mod scenarios;
pub mod tables;
pub use crate::param as value;

pub use self::ablations::{FigureFormat, LogConfig, PidConfig, SmcConfig, PDF_NEEDS_FEATURE};
pub use self::advice::{advise, Advice, AdviceError};
pub use crate::control::computed_torque::ComputedTorqueConfig;
pub use crate::control::pd::PdConfig;
pub use crate::trajectory::TrajectoryConfig;

pub use self::bind::Bound;
pub use self::layers::preset_for;
pub use self::phases::{BoundPhase, PhaseConfig};
pub use self::scenario::ScenarioConfig;
pub use self::value::{
    check_each, check_range, clip, clip_message, show, ConfigError, Joints, PerJoint, Range, Table,
    MAX_ECHO, MAX_JOINTS,
};

/// The built-in defaults, for any arm.
pub const DEFAULT_TOML: &str = include_str!("../../configs/default.toml");
/// The preset of the paper's arm (`models/two_link.xml`): its PD gains and reference (24).
pub const TWO_LINK_TOML: &str = include_str!("../../configs/two_link.toml");
/// The `paper` preset: the paper's own values on its arm.
pub const PAPER_TOML: &str = include_str!("../../configs/paper.toml");

/// Which controller a run uses: a name registered in [`crate::config::registry`] (the
/// built-in ones have constants here). `sim.controller` accepts any registered name; an
/// unknown one is refused with the list of the known ones. It reads and writes as the name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ControllerKind(&'static str);

#[allow(non_upper_case_globals)]
impl ControllerKind {
    /// PD + NNFC trained by the sliding-mode law: the paper's scheme.
    pub const Smfel: ControllerKind = ControllerKind("smfel");
    /// The PD law alone (the CFC without the network), for comparison.
    pub const Pd: ControllerKind = ControllerKind("pd");
    /// Computed torque on the analytic model, the classical model-based alternative.
    pub const ComputedTorque: ControllerKind = ControllerKind("computed_torque");
    /// PD + the bias-only sliding-mode integrator τ̇n = −α sgn_δ(τc): the network of `smfel`
    /// with all its hidden neurons saturated (uses `nn.alpha`, `nn.delta`).
    pub const Integrator: ControllerKind = ControllerKind("integrator");
    /// PID, τ = kP e + kI ∫e + kD ė (`[pd]` gains and `[pid]`).
    pub const Pid: ControllerKind = ControllerKind("pid");
    /// Boundary-layer sliding-mode control τ = kD s_p + K sat(s_p/φ) (`[smc]`).
    pub const Smc: ControllerKind = ControllerKind("smc");
    /// PD + NNFC trained by Gomi and Kawato's gradient law (learning rate `nn.eta`).
    pub const FelGradient: ControllerKind = ControllerKind("fel_gradient");

    /// The name `sim.controller` takes for it.
    pub fn name(self) -> &'static str {
        self.0
    }

    /// The registered controller called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        crate::config::registry::get(name).map(|e| ControllerKind(e.name))
    }

    /// A controller kind that is only a name, registered or not: what the summary of
    /// [`crate::experiment::run_controller`] records for a user's controller instance.
    pub fn unregistered(name: &'static str) -> Self {
        ControllerKind(name)
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}

impl Serialize for ControllerKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0)
    }
}

impl<'de> Deserialize<'de> for ControllerKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        ControllerKind::from_name(&name).ok_or_else(|| {
            let known = crate::config::registry::names()
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ");
            de::Error::custom(format!("unknown variant `{name}`, expected one of {known}"))
        })
    }
}

/// A full run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Loop settings.
    pub sim: SimConfig,
    /// PD gains; from the model's preset or the user (no built-in default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pd: Option<PdConfig>,
    /// Network and learning law.
    pub nn: NnConfig,
    /// Reference trajectory, (24) on the paper's arm; from the model's preset or the user.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectoryConfig>,
    /// How the summary's metrics are measured.
    pub metrics: MetricsConfig,
    /// The registered controllers' own tables (`[computed_torque]`, `[pid]`, `[smc]`, …), read
    /// with [`Config::table`]; the loader takes them from the registry ([`tables`]).
    #[serde(flatten, skip_deserializing)]
    pub controllers: tables::Tables,
    /// Optional per-step files.
    #[serde(default)]
    pub log: LogConfig,
    /// Scenarios acting on the plant or the signals (`[scenario.*]`, all off by default).
    #[serde(default, skip_serializing_if = "ScenarioConfig::is_off")]
    pub scenario: ScenarioConfig,
    /// `[[phases]]`: the run as a sequence of phases, each with its length, `learn` and its
    /// own reference ([`phases`]). Absent (the default): one phase, the run as it always was.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<PhaseConfig>,
    /// Where the values came from (the last layer: a file, "… with --set"), for messages.
    #[serde(skip)]
    pub origin: String,
    /// The design keys given as `"auto"` and, once [`Config::resolve_design`] ran, what they
    /// derived ([`design`]); `None` when no key is `"auto"`.
    #[serde(skip)]
    pub design: Option<design::Design>,
}

/// `[sim]`: the loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Controller (default "smfel").
    pub controller: ControllerKind,
    /// Simulated time (s, default 4).
    pub duration_s: f64,
    /// Control period (s, default 0.001); a whole multiple of the model timestep.
    pub dt_s: f64,
    /// Divergence bound on |q̇| (rad/s, default 100).
    pub max_abs_dq_rad_s: f64,
    /// Also run PD alone with the same gains, for the comparison claims (default true;
    /// `--no-baseline` turns it off).
    #[serde(default = "yes")]
    pub baseline: bool,
}

fn yes() -> bool {
    true
}

/// `[nn]`: the NNFC of each joint and learning law (10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NnConfig {
    /// Hidden neurons n (default 5).
    pub hidden: usize,
    /// Hidden activation (default "tanh").
    pub activation: Activation,
    /// Input signals of joint j's network, bias appended (default ["e", "de"]); the whole-arm
    /// inputs `arm_q_des`, `arm_dq_des`, `arm_ddq_des` give every joint's signal.
    pub inputs: Vec<Input>,
    /// The factor of each input: "auto" (the default; the desired-trajectory inputs scaled by
    /// the reference's range, today's unscaled) or one number per entry of `nn.inputs`.
    #[serde(default, skip_serializing_if = "InputScale::is_auto")]
    pub input_scale: InputScale,
    /// Variable-structure gain α per joint (N m/s, default 300; the paper: 25).
    pub alpha: PerJoint,
    /// Boundary layer δ of (23) per joint (N m, default 0.05).
    pub delta: PerJoint,
    /// Initial weights uniform in [−init_range, init_range] (default 0.1).
    pub init_range: f64,
    /// Seed of the initial weights (default 1).
    pub seed: u64,
    /// Learning rate η per joint of the gradient law, `sim.controller = "fel_gradient"` (per
    /// second of the loop; default [`ablations::DEFAULT_ETA`]).
    #[serde(default = "ablations::nn_eta")]
    pub eta: PerJoint,
    /// Freeze the networks' weights (and the integrator's τn) from the first step that starts
    /// at t ≥ this time (s): a test of whether the network learned a map of its inputs.
    /// Default: never.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeze_after_s: Option<f64>,
    /// The kind of each joint's network: "mlp" (the paper's (8), the default) or "rbf" (a
    /// Gaussian RBF network, [`crate::control::fel::network::Network::rbf`]: centres
    /// `nn.rbf_centres` in the scaled inputs' units, width `nn.rbf_width`, `nn.hidden` units,
    /// output weights from `nn.init_range`; every law trains only its output weights).
    #[serde(default, skip_serializing_if = "NetworkKind::is_mlp")]
    pub network: NetworkKind,
    /// RBF centres: "random" (default, uniform in [−1, 1] per input, from `nn.seed`) or
    /// "grid"; only with `nn.network = "rbf"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rbf_centres: Option<RbfCentres>,
    /// RBF width σ in the scaled inputs' units (default [`DEFAULT_RBF_WIDTH`], > 0 and <=
    /// 1e3); only with `nn.network = "rbf"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rbf_width: Option<f64>,
    /// `[nn.robust]`: robust variants of law (10) (dead zone, e-/σ-modification, projection,
    /// adaptive α; [`robust::RobustConfig`]). Absent (the default): the paper's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<robust::RobustConfig>,
    /// One network with N outputs instead of one network per joint (default false, the
    /// paper's decentralised form): the joints' networks share one hidden layer W1 (joint 1's
    /// initial one), each keeps its own output weights, and the hidden layer moves by the sum
    /// of every joint's step ([`crate::control::fel::Fel::with_shared_hidden`]). Only with
    /// whole-arm inputs (every network then sees the same X) and without `[nn.robust]`.
    #[serde(default, skip_serializing_if = "is_false")]
    pub shared_hidden: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// `[metrics]`: definitions used by the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsConfig {
    /// Start of the "after the transient" window (s, default 1).
    pub transient_s: f64,
    /// τc counts as eliminated in a window whose RMS(τc) ≤ elim_fraction · RMS(τ after the
    /// transient) (default 0.1).
    pub elim_fraction: f64,
    /// Length of those windows (s, default 0.1).
    pub window_s: f64,
}

/// The default `nn.rbf_width` σ (scaled-input units).
pub const DEFAULT_RBF_WIDTH: f64 = 1.0;

/// The largest `nn.init_range`: beyond ~9e307 the uniform distribution overflows.
pub const MAX_INIT_RANGE: f64 = 1e3;
/// The most τc elimination windows a run may have (`sim.duration_s / metrics.window_s`): the
/// metrics keep one number per window and joint.
pub const MAX_WINDOWS: f64 = 1e7;

impl Config {
    /// Range checks; the first violation is reported with its key.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| {
            Err(ConfigError::Key {
                origin: origin.to_string(),
                key: key.to_string(),
                message,
            })
        };
        let positive = |key: &str, v: f64| check_range(origin, key, v, Range::Positive, None);
        let non_negative =
            |key: &str, v: f64| check_range(origin, key, v, Range::NonNegative, None);
        let each = |key: &str, values: &PerJoint, range| check_each(origin, key, values, range);
        positive("sim.dt_s", self.sim.dt_s)?;
        if let Some(t) = &self.trajectory {
            t.check(origin)?;
        }
        // Before sim.duration_s: with phases it is their sum, and a bad phase is named.
        self.check_phases(origin)?;
        positive("sim.duration_s", self.sim.duration_s)?;
        positive("sim.max_abs_dq_rad_s", self.sim.max_abs_dq_rad_s)?;
        let steps = self.sim.duration_s / self.sim.dt_s;
        if steps.round() < 1.0 {
            let message = format!(
                "must cover at least one control period sim.dt_s = {}",
                show(self.sim.dt_s)
            );
            return bad("sim.duration_s", message);
        }
        if steps > 1e10 {
            return bad("sim.duration_s", "more than 1e10 control steps".into());
        }
        if let Some(pd) = &self.pd {
            pd.check(origin)?;
        }
        if !(1..=1000).contains(&self.nn.hidden) {
            return bad(
                "nn.hidden",
                format!("must be between 1 and 1000, got {}", self.nn.hidden),
            );
        }
        if self.nn.inputs.is_empty() {
            return bad(
                "nn.inputs",
                "needs at least one signal, e.g. [\"e\", \"de\"]".into(),
            );
        }
        for (i, input) in self.nn.inputs.iter().enumerate() {
            if self.nn.inputs[..i].contains(input) {
                return bad("nn.inputs", format!("{input:?} is listed twice"));
            }
        }
        each("nn.alpha", &self.nn.alpha, Range::NonNegative)?;
        each("nn.delta", &self.nn.delta, Range::Positive)?;
        non_negative("nn.init_range", self.nn.init_range)?;
        if self.nn.init_range > MAX_INIT_RANGE {
            return bad(
                "nn.init_range",
                format!(
                    "must be <= {MAX_INIT_RANGE} (initial weights in [-r, r]), got {}",
                    show(self.nn.init_range)
                ),
            );
        }
        if self.nn.network.is_mlp() {
            for (key, given) in [
                ("nn.rbf_centres", self.nn.rbf_centres.is_some()),
                ("nn.rbf_width", self.nn.rbf_width.is_some()),
            ] {
                if given {
                    return bad(key, "is a key of nn.network = \"rbf\", not \"mlp\"".into());
                }
            }
        }
        if let Some(w) = self.nn.rbf_width {
            check_range(origin, "nn.rbf_width", w, Range::Positive, Some(1e3))?;
        }
        if self.nn.shared_hidden {
            if let Some(own) = self.nn.inputs.iter().find(|i| !i.is_arm()) {
                return bad(
                    "nn.shared_hidden",
                    format!(
                        "needs whole-arm inputs only (every joint's network must see the same X), \
                         but nn.inputs has \"{}\"; use \"arm_q_des\", \"arm_dq_des\", \"arm_ddq_des\"",
                        own.name()
                    ),
                );
            }
            if self.nn.robust.is_some() {
                return bad(
                    "nn.shared_hidden",
                    "does not combine with [nn.robust] (its bounds and leakage are per network); \
                     remove one"
                        .into(),
                );
            }
        }
        if let InputScale::Each(factors) = &self.nn.input_scale {
            if factors.len() != self.nn.inputs.len() {
                return bad(
                    "nn.input_scale",
                    format!(
                        "has {} factors for the {} entries of nn.inputs; give one each, or \"auto\"",
                        factors.len(),
                        self.nn.inputs.len()
                    ),
                );
            }
            for (i, f) in factors.iter().enumerate() {
                positive(&format!("nn.input_scale[{i}]"), *f)?;
            }
        }
        non_negative("metrics.transient_s", self.metrics.transient_s)?;
        positive("metrics.window_s", self.metrics.window_s)?;
        let window_steps = self.metrics.window_s / self.sim.dt_s;
        if window_steps.round() < 1.0 {
            return bad(
                "metrics.window_s",
                format!(
                    "must be at least one control period sim.dt_s = {}, got {}",
                    show(self.sim.dt_s),
                    show(self.metrics.window_s)
                ),
            );
        }
        if steps / window_steps.round() > MAX_WINDOWS {
            return bad(
                "metrics.window_s",
                format!(
                    "gives more than {MAX_WINDOWS:e} windows over sim.duration_s = {}; choose \
                     a longer window",
                    show(self.sim.duration_s)
                ),
            );
        }
        self.scenario.validate(origin)?;
        let f = self.metrics.elim_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return bad(
                "metrics.elim_fraction",
                format!("must be in (0, 1], got {}", show(f)),
            );
        }
        if self.log.trajectory == crate::log::binary::TrajectoryFormat::Arrow
            && self.scenario.sensor_noise.is_some()
        {
            return bad(
                "log.trajectory",
                "the Arrow log does not record the measured state (q_meas, dq_meas) that \
                 [scenario.sensor_noise] adds; use \"csv\" under sensor noise"
                    .into(),
            );
        }
        if let Some(r) = &self.nn.robust {
            if self.sim.controller != ControllerKind::Smfel {
                // What summary.json records must be what ran: only law (10) has the variants.
                return bad(
                    "nn.robust",
                    format!(
                        "the robust variants belong to law (10), sim.controller = \"smfel\"; \
                         remove [nn.robust] for sim.controller = \"{}\"",
                        self.sim.controller.name()
                    ),
                );
            }
            r.check(origin, self.nn.alpha.values())?;
        }
        ablations::check(self, origin)
    }

    /// Number of control steps of the run.
    pub fn steps(&self) -> u64 {
        (self.sim.duration_s / self.sim.dt_s).round() as u64
    }

    /// [`Config::bind`] for a run on `model`, with [`Config::check_runnable`]: a missing `[pd]`
    /// or `[trajectory]` is reported with everything else a run would miss, in one error; a
    /// per-joint list of the wrong length keeps its own.
    pub fn bind_for_run(
        &self,
        model: &crate::mujoco::Model,
        joints: &[String],
    ) -> Result<Bound, ConfigError> {
        let bound = self.bind(model.path(), joints).map_err(|e| match &e {
            ConfigError::Key { key, .. } if key == "pd" || key == "trajectory" => {
                self.check_runnable(model).err().unwrap_or(e)
            }
            _ => e,
        })?;
        self.check_runnable(model)?;
        Ok(bound)
    }

    /// Everything a run on `model` needs that this configuration does not give, in one error
    /// with the fix of each: the PD gains (`[pd]`, unless `"auto"` derives them) and the
    /// reference (`[trajectory]`), which an arm without a preset lacks, and a control period
    /// `sim.dt_s` that is a whole multiple of the model's timestep ([`advice::control_period`],
    /// with both ways to fix it). The key of the error lists every key at fault.
    pub fn check_runnable(&self, model: &crate::mujoco::Model) -> Result<(), ConfigError> {
        let path = model.path().display();
        let derived = |table: &str| {
            self.design
                .as_ref()
                .is_some_and(|d| d.auto.iter().any(|k| k.starts_with(table)))
        };
        let mut keys = Vec::new();
        let mut fixes = Vec::new();
        if self.pd.is_none() && !derived("pd.") {
            keys.push("pd");
            fixes.push(
                "[pd], the PD gains, is not given: e.g. --set pd.kp=100 --set pd.kd=20, or \
                 --config configs/auto.toml, which derives them from the model"
                    .to_string(),
            );
        }
        if self.trajectory.is_none() {
            keys.push("trajectory");
            fixes.push(
                "[trajectory], the reference, is not given: e.g. --set trajectory.offset_rad=0 \
                 --set trajectory.amplitude_rad=0.3 --set trajectory.period_s=2 --set \
                 trajectory.phase_rad=-1.5707963267948966 (one value for every joint, or a list \
                 of one per joint)"
                    .to_string(),
            );
        }
        if let Some(advice) = advice::control_period(self.sim.dt_s, model.timestep_s()) {
            keys.push("sim.dt_s");
            fixes.push(advice.to_string());
        }
        if keys.is_empty() {
            return Ok(());
        }
        let preset = if keys.iter().any(|k| *k != "sim.dt_s") {
            format!(
                "; {path} has no preset (configs/NAME.toml beside models/NAME.xml, or NAME.toml \
                 beside the model) to give them"
            )
        } else {
            String::new()
        };
        let numbered: Vec<String> = fixes
            .iter()
            .enumerate()
            .map(|(i, f)| format!("({}) {f}", i + 1))
            .collect();
        Err(ConfigError::Key {
            origin: self.origin.clone(),
            key: keys.join("`, `"),
            message: format!(
                "{} to fix before a run of {path}{preset}: {}",
                match keys.len() {
                    1 => "one setting".to_string(),
                    n => format!("{n} settings"),
                },
                numbered.join("; ")
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_validate() {
        let d = Config::default_preset();
        assert_eq!(d.nn.hidden, 5);
        assert_eq!(
            d.trajectory, None,
            "no built-in reference: it belongs to an arm"
        );
        assert_eq!(d.pd, None, "no built-in gains: they belong to an arm");
        let paper_arm = Config::paper_arm();
        let t = paper_arm.trajectory.as_ref().unwrap();
        assert_eq!(t.offset_rad, Some(PerJoint::Each(vec![-0.77, -0.8])));
        assert_eq!(t.period_s, Some(PerJoint::All(1.6)));
        let p = Config::from_toml_str(PAPER_TOML, "paper").unwrap();
        assert_eq!(p.trajectory, paper_arm.trajectory);
        assert_eq!(p.nn.alpha, PerJoint::All(25.0));
        assert_eq!(p.nn.delta, PerJoint::All(0.05));
        assert_eq!(p.sim.dt_s, 0.001);
    }

    #[test]
    fn an_echoed_config_reads_back_with_the_controllers_tables() {
        let two_link =
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml"));
        let sets = ["pid.ki=5".into(), "computed_torque.informed=true".into()];
        let (c, _) = Config::load_for_model(two_link, None, &sets).unwrap();
        let json = serde_json::to_string(&c).unwrap();
        let mut d = serde_json::Deserializer::from_str(&json);
        let back = Config::deserialize_echo(&mut d).unwrap();
        assert_eq!(back.controllers, c.controllers);
        assert_eq!(
            back.table::<PidConfig>().unwrap().ki,
            Some(PerJoint::All(5.0))
        );
        assert_eq!(back.nn, c.nn);
        let toml = toml::to_string(&c).unwrap();
        let back = Config::deserialize_echo(toml::Deserializer::parse(&toml).unwrap()).unwrap();
        assert_eq!(back.controllers, c.controllers);
    }

    #[test]
    fn set_overrides_and_scalar_gains() {
        let two_link =
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml"));
        let sets = ["pd.kp=500".into(), "nn.activation=logistic".into()];
        let (c, preset) = Config::load_for_model(two_link, None, &sets).unwrap();
        assert!(preset.unwrap().ends_with("configs/two_link.toml"));
        assert_eq!(c.pd.as_ref().unwrap().kp, PerJoint::All(500.0));
        assert_eq!(
            c.pd.as_ref().unwrap().kd,
            PerJoint::Each(vec![100.0, 100.0])
        );
        assert_eq!(c.nn.activation, Activation::Logistic);
        let (c, _) = Config::load_for_model(two_link, None, &["pd.kd=[10, 20.5]".into()]).unwrap();
        assert_eq!(c.pd.unwrap().kd, PerJoint::Each(vec![10.0, 20.5]));
    }

    fn key_of(err: ConfigError) -> String {
        match err {
            ConfigError::Key { key, .. } => key,
            other => panic!("expected a key error, got {other}"),
        }
    }

    #[test]
    fn errors_name_the_key() {
        let cases = [
            ("nn.delta=0", "nn.delta"),
            ("nn.alpha=-1", "nn.alpha"),
            ("pd.kd=0", "pd.kd"),
            ("pd.kd=[1, 0]", "pd.kd[1]"),
            ("pd.kd=[]", "pd.kd"),
            ("sim.dt_s=0", "sim.dt_s"),
            ("sim.dt_s=nan", "sim.dt_s"),
            ("nn.alpha=inf", "nn.alpha"),
            ("nn.hidden=0", "nn.hidden"),
            ("nn.alpha=\"big\"", "nn.alpha"),
            ("nn.alpah=3", "nn.alpah"),
            ("bogus.key=3", "bogus"),
            ("nn.inputs=[\"e\",\"e\"]", "nn.inputs"),
        ];
        for (set, key) in cases {
            let two_link = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
            let err =
                Config::load_for_model(two_link.as_ref(), None, &[set.to_string()]).unwrap_err();
            let msg = err.to_string();
            assert!(key_of(err).starts_with(key), "{set}: {msg}");
            assert!(!msg.contains('\n'), "one line: {msg}");
        }
    }

    #[test]
    fn echoes_are_clipped_and_numbers_shown_short() {
        assert_eq!(clip("short"), "short");
        let long = "é".repeat(500);
        let cut = clip(&long);
        assert_eq!(cut.chars().count(), MAX_ECHO + 1);
        assert!(cut.ends_with('…'));
        let msg = clip_message(&format!(
            "invalid type: string \"{}\", expected x",
            "y".repeat(1000)
        ));
        assert!(msg.len() < 300 && msg.ends_with("expected x"), "{msg}");
        assert_eq!(show(1e308), "1e308");
        assert_eq!(show(-1e-300), "-1e-300");
        assert_eq!(show(0.05), "0.05");
        assert_eq!(show(f64::NAN), "NaN");
        assert_eq!(show(300.0), "300");
    }
}
