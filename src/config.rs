//! Run configuration: TOML through serde, validated with errors that name the key.
//!
//! Layers, later wins: the built-in defaults (`configs/default.toml`, embedded in the binary),
//! a user file (`--config`), then `--set key=value` overrides. The merged table is
//! deserialized with unknown keys denied, then every value is range-checked.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

use crate::control::smfel::{Activation, Input};
use crate::trajectory::Sinusoid;

/// The built-in default preset.
pub const DEFAULT_TOML: &str = include_str!("../configs/default.toml");
/// The `paper` preset: the paper's own values.
pub const PAPER_TOML: &str = include_str!("../configs/paper.toml");

/// Which controller a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// PD + NNFC trained by the sliding-mode law: the paper's scheme.
    Smfel,
    /// The PD law alone (the CFC without the network), for comparison.
    Pd,
    /// Computed torque on the analytic model, the classical model-based alternative.
    ComputedTorque,
}

/// A full run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Loop settings.
    pub sim: SimConfig,
    /// PD gains.
    pub pd: PdConfig,
    /// Network and learning law.
    pub nn: NnConfig,
    /// Reference trajectory (24).
    pub trajectory: Sinusoid,
    /// How the summary's metrics are measured.
    pub metrics: MetricsConfig,
    /// The computed-torque comparison controller.
    pub computed_torque: ComputedTorqueConfig,
}

/// `[computed_torque]`: the model-based alternative, τ = M̂(q)(q̈_des + kD ė + kP e) + Ĉq̇ + Ĝ
/// with the `[pd]` gains as outer-loop gains (1/s², 1/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComputedTorqueConfig {
    /// The controller's belief about the link masses, as multiples of the model's m1, m2
    /// (default 1: a perfect model); a number sets both.
    #[serde(deserialize_with = "per_joint")]
    pub mass_scale: [f64; 2],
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
}

/// `[pd]`: the conventional feedback controller τc = kD ė + kP e (2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdConfig {
    /// kP per joint (N m/rad, default 1000); a single number sets both joints.
    #[serde(deserialize_with = "per_joint")]
    pub kp: [f64; 2],
    /// kD per joint (N m s/rad, default 100); a single number sets both joints.
    #[serde(deserialize_with = "per_joint")]
    pub kd: [f64; 2],
}

/// `[nn]`: the NNFC of each joint and learning law (10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NnConfig {
    /// Hidden neurons n (default 5).
    pub hidden: usize,
    /// Hidden activation (default "tanh").
    pub activation: Activation,
    /// Input signals of joint j's network, bias appended (default ["e", "de"]).
    pub inputs: Vec<Input>,
    /// Variable-structure gain α (N m/s, default 300; the paper: 25).
    pub alpha: f64,
    /// Boundary layer δ of (23) (N m, default 0.05).
    pub delta: f64,
    /// Initial weights uniform in [−init_range, init_range] (default 0.1).
    pub init_range: f64,
    /// Seed of the initial weights (default 1).
    pub seed: u64,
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

fn per_joint<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    struct PerJoint;
    impl<'de> Visitor<'de> for PerJoint {
        type Value = [f64; 2];
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a number or an array of two numbers [joint1, joint2]")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<[f64; 2], E> {
            Ok([v, v])
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<[f64; 2], E> {
            Ok([v as f64; 2])
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<[f64; 2], E> {
            Ok([v as f64; 2])
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; 2], A::Error> {
            let a = seq
                .next_element::<f64>()?
                .ok_or_else(|| de::Error::invalid_length(0, &self))?;
            let b = seq
                .next_element::<f64>()?
                .ok_or_else(|| de::Error::invalid_length(1, &self))?;
            if seq.next_element::<f64>()?.is_some() {
                return Err(de::Error::invalid_length(3, &self));
            }
            Ok([a, b])
        }
    }
    d.deserialize_any(PerJoint)
}

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read config: {source}", path.display())]
    Read {
        /// The config file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file holds nothing but white space or comments.
    #[error("{}: config file is empty (leave out --config for the defaults)", path.display())]
    Empty {
        /// The config file.
        path: PathBuf,
    },
    /// The file is not valid TOML.
    #[error("{origin}: invalid TOML{at}: {message}")]
    Syntax {
        /// The file, or "built-in preset".
        origin: String,
        /// " at line L, column C", when known.
        at: String,
        /// The parser's message.
        message: String,
    },
    /// A key is unknown, has the wrong type, or is out of range.
    #[error("{origin}: key `{key}`: {message}")]
    Key {
        /// Where the configuration came from.
        origin: String,
        /// The dotted key, e.g. `nn.alpha`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A `--set` argument is malformed.
    #[error("--set {arg}: {message}")]
    Set {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

fn syntax_error(origin: &str, text: &str, e: &toml::de::Error) -> ConfigError {
    let at = e
        .span()
        .map(|span| {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!(" at line {line}, column {col}")
        })
        .unwrap_or_default();
    ConfigError::Syntax {
        origin: origin.to_string(),
        at,
        message: e.message().trim().replace('\n', "; "),
    }
}

fn parse_table(origin: &str, text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>()
        .map_err(|e| syntax_error(origin, text, &e))
}

fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

fn apply_set(table: &mut toml::Table, arg: &str) -> Result<(), ConfigError> {
    let set_err = |message: String| ConfigError::Set {
        arg: arg.to_string(),
        message,
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| set_err("expected key=value, e.g. nn.alpha=300".into()))?;
    let key = key.trim();
    let raw = raw.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if key.is_empty() || parts.iter().any(|p| p.is_empty()) {
        return Err(set_err(
            "the key must be dotted words, e.g. nn.alpha".into(),
        ));
    }
    // A TOML value if it parses as one (numbers, arrays, booleans, quoted strings), else the
    // raw text as a string (so `nn.activation=logistic` works without quotes).
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let (last, path) = parts.split_last().expect("split yields at least one part");
    let mut node = table;
    for (depth, part) in path.iter().enumerate() {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(set_err(format!(
                    "`{}` is not a table",
                    parts[..=depth].join(".")
                )))
            }
        };
    }
    node.insert(last.to_string(), value);
    Ok(())
}

impl Config {
    /// The built-in defaults (`configs/default.toml`).
    pub fn default_preset() -> Self {
        Self::from_toml_str(DEFAULT_TOML, "built-in default preset")
            .expect("configs/default.toml is valid (checked by tests)")
    }

    /// Parses a complete configuration from TOML text.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        Self::from_table(parse_table(origin, text)?, origin)
    }

    /// Defaults, overlaid with the file at `path` (if any) and the `--set key=value` overrides.
    pub fn load(path: Option<&Path>, sets: &[String]) -> Result<Self, ConfigError> {
        let mut table = parse_table("built-in default preset", DEFAULT_TOML)?;
        let mut origin = String::from("config");
        if let Some(path) = path {
            let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
                path: path.to_path_buf(),
                source,
            })?;
            let origin_file = path.display().to_string();
            let user = parse_table(&origin_file, &text)?;
            if user.is_empty() {
                return Err(ConfigError::Empty {
                    path: path.to_path_buf(),
                });
            }
            merge(&mut table, user);
            origin = origin_file;
        }
        for arg in sets {
            apply_set(&mut table, arg)?;
        }
        if !sets.is_empty() {
            origin = format!("{origin} with --set");
        }
        Self::from_table(table, &origin)
    }

    fn from_table(table: toml::Table, origin: &str) -> Result<Self, ConfigError> {
        let config: Config =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let key = e.path().to_string();
                let message = e.inner().message().trim().replace('\n', "; ");
                ConfigError::Key {
                    origin: origin.to_string(),
                    key,
                    message,
                }
            })?;
        config.validate(origin)?;
        Ok(config)
    }

    /// Range checks; the first violation is reported with its key.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| {
            Err(ConfigError::Key {
                origin: origin.to_string(),
                key: key.to_string(),
                message,
            })
        };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(key, format!("must be a finite number > 0, got {v}"))
            }
        };
        let non_negative = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(key, format!("must be a finite number >= 0, got {v}"))
            }
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                bad(key, format!("must be a finite number, got {v}"))
            }
        };
        positive("sim.duration_s", self.sim.duration_s)?;
        positive("sim.dt_s", self.sim.dt_s)?;
        positive("sim.max_abs_dq_rad_s", self.sim.max_abs_dq_rad_s)?;
        let steps = self.sim.duration_s / self.sim.dt_s;
        if steps.round() < 1.0 {
            let message = format!(
                "must cover at least one control period sim.dt_s = {}",
                self.sim.dt_s
            );
            return bad("sim.duration_s", message);
        }
        if steps > 1e10 {
            return bad("sim.duration_s", "more than 1e10 control steps".into());
        }
        for j in 0..2 {
            non_negative(&format!("pd.kp[{j}]"), self.pd.kp[j])?;
            positive(&format!("pd.kd[{j}]"), self.pd.kd[j])?;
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
        non_negative("nn.alpha", self.nn.alpha)?;
        positive("nn.delta", self.nn.delta)?;
        non_negative("nn.init_range", self.nn.init_range)?;
        for j in 0..2 {
            finite(
                &format!("trajectory.offset_rad[{j}]"),
                self.trajectory.offset_rad[j],
            )?;
            finite(
                &format!("trajectory.amplitude_rad[{j}]"),
                self.trajectory.amplitude_rad[j],
            )?;
        }
        positive("trajectory.period_s", self.trajectory.period_s)?;
        finite("trajectory.phase_rad", self.trajectory.phase_rad)?;
        non_negative("metrics.transient_s", self.metrics.transient_s)?;
        positive("metrics.window_s", self.metrics.window_s)?;
        for j in 0..2 {
            positive(
                &format!("computed_torque.mass_scale[{j}]"),
                self.computed_torque.mass_scale[j],
            )?;
        }
        let f = self.metrics.elim_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return bad(
                "metrics.elim_fraction",
                format!("must be in (0, 1], got {f}"),
            );
        }
        Ok(())
    }

    /// Number of control steps of the run.
    pub fn steps(&self) -> u64 {
        (self.sim.duration_s / self.sim.dt_s).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_validate() {
        let d = Config::default_preset();
        assert_eq!(d.nn.hidden, 5);
        assert_eq!(d.trajectory, Sinusoid::paper());
        let p = Config::from_toml_str(PAPER_TOML, "paper").unwrap();
        assert_eq!(p.nn.alpha, 25.0);
        assert_eq!(p.nn.delta, 0.05);
        assert_eq!(p.sim.dt_s, 0.001);
    }

    #[test]
    fn set_overrides_and_scalar_gains() {
        let c = Config::load(None, &["pd.kp=500".into(), "nn.activation=logistic".into()]).unwrap();
        assert_eq!(c.pd.kp, [500.0, 500.0]);
        assert_eq!(c.nn.activation, Activation::Logistic);
        let c = Config::load(None, &["pd.kd=[10, 20.5]".into()]).unwrap();
        assert_eq!(c.pd.kd, [10.0, 20.5]);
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
            ("pd.kd=0", "pd.kd[0]"),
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
            let err = Config::load(None, &[set.to_string()]).unwrap_err();
            let msg = err.to_string();
            assert!(key_of(err).starts_with(key), "{set}: {msg}");
            assert!(!msg.contains('\n'), "one line: {msg}");
        }
    }
}
