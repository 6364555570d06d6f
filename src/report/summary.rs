//! `summary.json`: the resolved config, the weights, the metrics, the Theorem 2.2 check, the
//! PD-alone baseline, the claims, and how the run ended.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use super::baseline::Baseline;
use super::claims::Claim;
use super::theorem::TheoremCheck;
use crate::config::Config;
use crate::control::fel::network::NetworkWeights;
use crate::log::JointMetrics;
use crate::sim::{Status, WriteError};

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// smfel's version.
    pub smfel_version: String,
    /// `mj_version()`.
    pub mujoco_version: i32,
    /// The model file.
    pub model: PathBuf,
    /// "mujoco" or "analytic".
    pub plant: String,
    /// The arm's joints, joint 1 first (the MJCF's names): the order of every per-joint list
    /// and of the CSV's numbered columns.
    #[serde(default)]
    pub joints: Vec<String>,
    /// The model's preset laid over the built-in defaults, if it has one.
    #[serde(default)]
    pub preset: Option<PathBuf>,
    /// How the run ended.
    pub status: Status,
    /// Rows in trajectory.csv.
    pub rows: u64,
    /// Simulated time covered by the rows (s).
    pub simulated_s: f64,
    /// The full resolved configuration.
    #[serde(deserialize_with = "Config::deserialize_echo")]
    pub config: Config,
    /// Initial weights per joint (smfel controller only).
    pub initial_weights: Option<Vec<NetworkWeights>>,
    /// Final weights per joint (smfel controller only).
    pub final_weights: Option<Vec<NetworkWeights>>,
    /// Per-joint metrics.
    pub metrics: Vec<JointMetrics>,
    /// Theorem 2.2 per joint (smfel controller only).
    pub theorem: Option<Vec<TheoremCheck>>,
    /// The classical alternative on the same plant and reference: PD alone with the same
    /// gains (runs of any other controller that completed, unless `sim.baseline = false`).
    pub baseline: Option<Baseline>,
    /// The paper's claims and this run's verdicts.
    pub claims: Vec<Claim>,
    /// Every file the run meant to write, and whether it was written.
    #[serde(default)]
    pub outputs: Vec<OutputState>,
    /// What the scenarios (`[scenario.*]`) did, when any was on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenarios: Option<crate::scenario::ScenarioReport>,
    /// The run's phases, when `[[phases]]` gave any ([`super::phases::PhaseReport`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<Vec<super::phases::PhaseReport>>,
    /// What the design keys given as `"auto"` derived, per joint, with the quantities they
    /// came from ([`crate::config::design`]); absent when no key is `"auto"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<crate::config::design::Design>,
}

/// One output file of a run and what became of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputState {
    /// The file name in the output folder.
    pub file: String,
    /// "written", "failed" or "skipped".
    pub state: String,
    /// Why it failed or was skipped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl Summary {
    /// Writes the summary as pretty JSON into `file` (named `path` in messages), synced.
    pub fn write_to(&self, mut file: File, path: &Path) -> Result<(), WriteError> {
        let err = |source| WriteError {
            path: path.to_path_buf(),
            source,
        };
        let mut text =
            serde_json::to_vec_pretty(self).map_err(|e| err(std::io::Error::other(e)))?;
        text.push(b'\n');
        file.write_all(&text).map_err(err)?;
        file.sync_all().map_err(err)
    }
}

/// What `smfel run` prints: the versions, the plant, the controller and the length of the run,
/// then the [`ClaimsTable`](super::ClaimsTable) and the [`HittingTimes`](super::HittingTimes).
impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "smfel {} | MuJoCo {} | {} plant | controller {} | {} steps, {:.3} s simulated\n",
            self.smfel_version,
            crate::mujoco::version_text(self.mujoco_version),
            self.plant,
            self.config.sim.controller,
            self.rows,
            self.simulated_s
        )?;
        write!(f, "{}", super::ClaimsTable(&self.claims))?;
        if let Some(theorem) = &self.theorem {
            write!(f, "{}", super::HittingTimes(theorem))?;
        }
        Ok(())
    }
}
