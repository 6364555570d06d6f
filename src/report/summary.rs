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
    /// Control steps simulated (the rows of trajectory.csv with `log.every = 1`; with
    /// `log.every = N` the file holds every N-th of them).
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
    /// What spoils the run without stopping it ([`LimitWatch`]): a motor at its `ctrlrange`
    /// in more than [`SATURATED_SHARE`] of the steps after the transient, a joint that reached
    /// its range. One line each, as the terminal prints them; absent when there is none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// A motor held at its control range in more than this share of the steps after the transient
/// is reported ([`LimitWatch`]): 5 %.
pub const SATURATED_SHARE: f64 = 0.05;

/// Watches a run for the engine limits that act on it: per motor with a `ctrlrange` (clamping
/// on), the steps after `metrics.transient_s` whose applied torque sits at gear × ctrlrange;
/// per joint whose range MuJoCo enforces, the steps whose true angle is at or beyond it, the
/// first such time and the deepest excursion. Allocates nothing per step.
#[derive(Debug, Clone)]
pub struct LimitWatch {
    dt_s: f64,
    transient_s: f64,
    joints: Vec<String>,
    motors: Vec<String>,
    torque: Vec<Option<(f64, f64)>>,
    range: Vec<Option<(f64, f64)>>,
    steps: u64,
    after: u64,
    saturated: Vec<u64>,
    hits: Vec<u64>,
    first_hit_s: Vec<f64>,
    beyond_rad: Vec<f64>,
}

impl LimitWatch {
    /// For the arm `robot` read from `model`, control period `dt_s`, transient `transient_s`.
    pub fn new(
        robot: &crate::robot::Robot,
        model: &crate::mujoco::Model,
        dt_s: f64,
        transient_s: f64,
    ) -> Self {
        use crate::mujoco::DisableFlag;
        let n = robot.dof();
        let limits_on =
            !model.disabled(DisableFlag::Limit) && !model.disabled(DisableFlag::Constraint);
        let ranges = model.jnt_range();
        LimitWatch {
            dt_s,
            transient_s,
            joints: robot.joint_names(),
            motors: robot.actuators.iter().map(|a| a.name.clone()).collect(),
            torque: robot
                .actuators
                .iter()
                .map(|a| a.ctrl_range.map(|(lo, hi)| (a.gear * lo, a.gear * hi)))
                .collect(),
            range: robot
                .joints
                .iter()
                .map(|j| {
                    (limits_on && j.limited)
                        .then(|| ranges.get(j.id).map(|r| (r[0], r[1])))
                        .flatten()
                })
                .collect(),
            steps: 0,
            after: 0,
            saturated: vec![0; n],
            hits: vec![0; n],
            first_hit_s: vec![f64::NAN; n],
            beyond_rad: vec![0.0; n],
        }
    }

    /// The warnings, one line each: motors at their range in more than [`SATURATED_SHARE`] of
    /// the steps after the transient, then joints that reached their range.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (j, limit) in self.torque.iter().enumerate() {
            let Some((lo, hi)) = limit else { continue };
            let share = self.saturated[j] as f64 / self.after.max(1) as f64;
            if self.after > 0 && share > SATURATED_SHARE {
                out.push(format!(
                    "motor '{}' (joint '{}') sat at its ctrlrange (gear x ctrlrange = [{}, {}] N m) \
                     in {:.1} % of the steps after the transient (t >= {} s), more than {} %: \
                     the controller asks for more than the motor gives; lower the gains (pd.kp, \
                     pd.kd, nn.alpha), slow the reference, or widen ctrlrange",
                    self.motors[j],
                    self.joints[j],
                    show(lo.min(*hi)),
                    show(lo.max(*hi)),
                    100.0 * share,
                    show(self.transient_s),
                    100.0 * SATURATED_SHARE
                ));
            }
        }
        for (j, range) in self.range.iter().enumerate() {
            let Some((lo, hi)) = range else { continue };
            if self.hits[j] > 0 {
                out.push(format!(
                    "joint '{}' reached its range [{}, {}] rad: first at t = {} s, in {:.1} % \
                     of the steps, by up to {:.4} rad; the engine's limit acted, which the \
                     chain model's numbers (tau*, condition (11)) leave out: keep the \
                     reference inside the range, or raise the gains",
                    self.joints[j],
                    show(*lo),
                    show(*hi),
                    show(self.first_hit_s[j]),
                    100.0 * self.hits[j] as f64 / self.steps.max(1) as f64,
                    self.beyond_rad[j]
                ));
            }
        }
        out
    }
}

fn show(v: f64) -> String {
    crate::config::show((v * 1e6).round() / 1e6)
}

impl crate::sim::Observer for LimitWatch {
    fn observe(&mut self, step: &crate::sim::Step<'_>) -> Result<(), WriteError> {
        let t = step.k as f64 * self.dt_s;
        self.steps += 1;
        let after = t >= self.transient_s;
        self.after += u64::from(after);
        for j in 0..self.joints.len() {
            if let (true, Some((lo, hi)), Some(&a)) = (after, self.torque[j], step.applied.get(j)) {
                // The plant clamps ctrl to the range and applies gear x ctrl: at a bound exactly.
                self.saturated[j] += u64::from(a == lo || a == hi);
            }
            if let (Some((lo, hi)), Some(&q)) = (self.range[j], step.q_true.get(j)) {
                let beyond = (lo - q).max(q - hi);
                if beyond >= 0.0 {
                    self.hits[j] += 1;
                    self.beyond_rad[j] = self.beyond_rad[j].max(beyond);
                    if self.first_hit_s[j].is_nan() {
                        self.first_hit_s[j] = t;
                    }
                }
            }
        }
        Ok(())
    }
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
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}
