//! The tables and keys of the ablation controllers and the network diagnostics: `[pid]`,
//! `[smc]`, `[log]`, and `nn.eta`, `nn.freeze_after_s`. Every one has a default in code, so a
//! complete config file written before they existed (such as `configs/paper.toml`) still
//! reads. Their range checks run when the config is bound to an arm ([`check`]).

use serde::{Deserialize, Serialize};

use super::{Config, ConfigError, PerJoint};

/// `[pid]`: `sim.controller = "pid"`, τ = kP e + kI ∫e + kD ė with the `[pd]` gains.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Integral gains kI per joint (N m/(rad s)). Absent (the default): kI = kP²/(4 kD) per
    /// joint, the Ziegler–Nichols ratio Ti = 4 Td of integral to derivative time (see
    /// [`crate::control::pid::Pid`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ki: Option<PerJoint>,
}

/// `[smc]`: `sim.controller = "smc"`, τ = kD s_p + K sat(s_p/φ) on s_p = ė + (kP/kD) e.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmcConfig {
    /// Switching gain K per joint (N m, default 200): on the paper's arm about 1.5 times the
    /// largest torque its reference needs beyond the PD (gravity and inertia, ≈ 130 N m at
    /// joint 1, see the computed-torque runs' τn).
    #[serde(default = "smc_gain")]
    pub gain: PerJoint,
    /// Boundary-layer width φ per joint (rad/s, default 0.2): inside the layer the switching
    /// term is the extra gain K/φ = 1000 N m s/rad on s_p, ten times kD, which the 1 ms loop
    /// still samples stably on the paper's arm.
    #[serde(default = "smc_phi")]
    pub phi: PerJoint,
}

fn smc_gain() -> PerJoint {
    PerJoint::All(200.0)
}
fn smc_phi() -> PerJoint {
    PerJoint::All(0.2)
}

impl Default for SmcConfig {
    fn default() -> Self {
        SmcConfig {
            gain: smc_gain(),
            phi: smc_phi(),
        }
    }
}

/// `[log]`: optional per-step files beside `trajectory.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// Compute the networks' diagnostics: write `network.csv` per step and the summary's
    /// `network` key (default false; only the `smfel` and `fel_gradient` controllers have
    /// them; they cost one more forward pass per joint and step).
    #[serde(default)]
    pub network: bool,
    /// Write `seconds.csv`: per second and joint, max |τ|, RMS and max |e|, the τc share and
    /// the weight norms at the end of the second, over every step (default false; see
    /// [`crate::log::seconds`]). Turns on the networks' diagnostics, as `network` does.
    #[serde(default)]
    pub seconds: bool,
    /// Write one trajectory row every `every` control steps: steps 0, N, 2N, … (default 1,
    /// every step; `--log-every N`). Metrics, claims and figures still see every step.
    #[serde(default = "every_step", skip_serializing_if = "is_every_step")]
    pub every: u64,
    /// The trajectory log's format (default "csv"; `--log-format`).
    #[serde(default, skip_serializing_if = "is_csv")]
    pub trajectory: crate::log::binary::TrajectoryFormat,
}

fn every_step() -> u64 {
    1
}
fn is_every_step(n: &u64) -> bool {
    *n == 1
}
fn is_csv(f: &crate::log::binary::TrajectoryFormat) -> bool {
    *f == crate::log::binary::TrajectoryFormat::Csv
}

impl Default for LogConfig {
    fn default() -> Self {
        LogConfig {
            network: false,
            seconds: false,
            every: every_step(),
            trajectory: crate::log::binary::TrajectoryFormat::Csv,
        }
    }
}

/// Default of `nn.eta`.
pub(crate) fn nn_eta() -> PerJoint {
    PerJoint::All(DEFAULT_ETA)
}

/// The default learning rate η of `fel_gradient` (see `nn.eta`), from a sweep on the paper's
/// arm (MuJoCo, default config, η in 0.1, 1, 2, 3, 5, 10, 15, 20, 30, 100): η ≥ 10 diverges
/// within 12 s (η ≥ 30 within 4 s); η = 2, 3, 5 run 30 s with the weight norms not growing
/// over the last quarter. The default is a third of the smallest diverging value; RMS e after
/// the transient at 4 s is then 3.6e-5 and 2.6e-4 rad (η = 5: 1.4e-5, 5.2e-5; η = 1: 3.9e-3,
/// 6.6e-3).
pub const DEFAULT_ETA: f64 = 3.0;

/// Range checks of these keys; the first violation is reported with its key.
pub fn check(config: &Config) -> Result<(), ConfigError> {
    let bad = |key: String, message: String| ConfigError::Key {
        origin: config.origin.clone(),
        key,
        message,
    };
    let each = |key: &str, values: &PerJoint, positive: bool| -> Result<(), ConfigError> {
        for (j, v) in values.values().iter().enumerate() {
            let ok = v.is_finite() && (*v > 0.0 || (!positive && *v == 0.0));
            if !ok {
                let key = match values {
                    PerJoint::All(_) => key.to_string(),
                    PerJoint::Each(_) => format!("{key}[{j}]"),
                };
                let bound = if positive { "> 0" } else { ">= 0" };
                return Err(bad(
                    key,
                    format!("must be a finite number {bound}, got {v}"),
                ));
            }
        }
        Ok(())
    };
    each("nn.eta", &config.nn.eta, false)?;
    if let Some(t) = config.nn.freeze_after_s {
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad(
                "nn.freeze_after_s".into(),
                format!("must be a finite number >= 0, got {t}"),
            ));
        }
    }
    if let Some(ki) = &config.pid.ki {
        each("pid.ki", ki, false)?;
    }
    each("smc.gain", &config.smc.gain, false)?;
    each("smc.phi", &config.smc.phi, true)?;
    if config.log.every == 0 {
        return Err(bad(
            "log.every".into(),
            "must be a whole number >= 1 (1 logs every step), got 0".into(),
        ));
    }
    if let Err(reason) = config.log.trajectory.available() {
        return Err(bad("log.trajectory".into(), reason));
    }
    Ok(())
}
