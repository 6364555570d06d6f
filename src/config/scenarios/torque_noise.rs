//! `[scenario.torque_noise]`: seeded Gaussian noise on the torque the motors are commanded,
//! a new sample n_k ~ N(0, σ_j²) for every joint at every control step, held over the step.
//!
//! It acts in [`Scenario::command`], after the controller and the built-in
//! `[scenario.actuator]`, and before the motors' clamp to the MJCF `ctrlrange`. The registered
//! scenarios run in the order of their names, so a `[scenario.torque_response]` acts after it
//! and scales command and noise alike. The log's `tau_j` is what the motors apply (command +
//! n_k where nothing else acts and no `ctrlrange` cuts it).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::registry::ScenarioEntry;
use crate::config::{check_each, ConfigError, Joints, PerJoint, Range, Table};
use crate::scenario::{gaussian, Scenario};

/// `[scenario.torque_noise]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueNoiseConfig {
    /// σ of the noise, one for every joint or one per joint (N m, ≥ 0, default 1).
    #[serde(default = "one")]
    pub sigma_nm: PerJoint,
    /// The generator's seed (set to each cell's seed in a compare study; default 1).
    #[serde(default = "seed_one")]
    pub seed: u64,
}

fn one() -> PerJoint {
    PerJoint::All(1.0)
}

fn seed_one() -> u64 {
    1
}

impl Default for TorqueNoiseConfig {
    fn default() -> Self {
        TorqueNoiseConfig {
            sigma_nm: one(),
            seed: seed_one(),
        }
    }
}

impl Table for TorqueNoiseConfig {
    const NAME: &'static str = "scenario.torque_noise";
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_each(
            origin,
            "scenario.torque_noise.sigma_nm",
            &self.sigma_nm,
            Range::NonNegative,
        )
    }
    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        joints
            .resolve("scenario.torque_noise.sigma_nm", &self.sigma_nm)
            .map(drop)
    }
}

/// The generator's stream: the sensor noise draws on stream 0 and the disturbance on 1 of
/// the same seed; this noise on 2, so that no two of them share draws.
pub const STREAM: u64 = 2;

/// The hook: command_j += σ_j n, n standard normal ([`gaussian`] on ChaCha8 seeded with the
/// seed, stream [`STREAM`]), one draw per joint per control step, joint 1 first.
#[derive(Debug, Clone)]
pub struct TorqueNoise {
    sigma_nm: Vec<f64>,
    rng: ChaCha8Rng,
}

impl TorqueNoise {
    /// Noise of σ_j (N m) per joint from `seed`.
    pub fn new(sigma_nm: Vec<f64>, seed: u64) -> Self {
        TorqueNoise {
            sigma_nm,
            rng: rng(seed),
        }
    }
}

/// The generator [`TorqueNoise`] draws from for `seed`.
pub fn rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(STREAM);
    rng
}

impl Scenario for TorqueNoise {
    fn command(&mut self, _t_s: f64, tau_nm: &mut [f64]) {
        for (t, s) in tau_nm.iter_mut().zip(&self.sigma_nm) {
            // σ = 0 draws all the same (the sequence does not depend on σ) and adds exactly 0.
            let n = gaussian(&mut self.rng);
            if *s != 0.0 {
                *t += s * n;
            }
        }
    }
}

/// The levels of the torque noise (`smfel compare --levels`): σ on every joint from 0 to
/// 10 N m (an eighth of the paper arm's largest ideal torque, 80 N m on joint 1).
pub const LEVELS: crate::scenario::LevelMap = crate::scenario::LevelMap {
    keys: &[
        crate::scenario::LevelKey {
            key: "scenario.torque_noise.sigma_nm",
            unit: "N m",
            at_zero: 0.0,
            at_max: 10.0,
            at_max_below: None,
        },
    ],
    seeded: true,
};

/// The registry's entry (not in the default study).
pub fn entry() -> ScenarioEntry {
    ScenarioEntry::new(
        "seeded Gaussian noise on the commanded torque",
        |t: &TorqueNoiseConfig, ctx| {
            let sigma = ctx
                .joints()
                .resolve("scenario.torque_noise.sigma_nm", &t.sigma_nm)?;
            Ok(TorqueNoise::new(sigma.as_slice().to_vec(), t.seed))
        },
    )
}
