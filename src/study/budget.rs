//! How long a study would take, estimated before any of its runs starts, and the limit
//! (`--max-hours`, a day by default) above which a sweep or compare is refused.
//!
//! The estimate is cheap and conservative, computed from the runs' resolved configs only:
//!
//! * **steps**: every run's control steps (`sim.duration_s / sim.dt_s`), plus one PD-alone
//!   baseline of the same length for each distinct baseline ([`experiment::baseline_key`]:
//!   a sweep's points share one per key; compare runs none);
//! * **cost of a step**: [`NS_PER_STEP_BASE`] + [`NS_PER_STEP_PER_DOF`] × dof. Measured with
//!   `smfel bench` on the 2-core reference machine (`docs/figures/scale/bench.txt`, case
//!   `c_csv`: a full step with the CSV log written every step): 9.7 µs a step at 2 dof,
//!   13.2 µs at 3, 24.4 µs at 6, i.e. about 2.4 µs + 3.7 µs × dof; the constants round that up
//!   (12 µs at 2 dof, 28 µs at 6). The network's size is not counted (the default `nn.hidden`
//!   costs under 1.2 µs a step at 6 dof, case `e_controller`), nor figures (2.4 % of a run);
//! * **parallelism**: the study's threads (rayon's pool) × [`PARALLEL_EFFICIENCY`] (a 16-point
//!   sweep ran 1.66× to 1.78× faster on 2 cores than on 1, `docs/figures/scale/cores.txt`).
//!
//! hours = steps × (cost of a step) / (threads × efficiency) / 3600. A slower machine takes
//! longer than estimated; the estimate is printed in the refusal, so it can be checked.

use std::collections::HashSet;

use crate::experiment::{self, RunOptions};

/// Fixed cost of one control step (ns), whatever the arm.
pub const NS_PER_STEP_BASE: f64 = 4_000.0;
/// Cost of one control step per degree of freedom of the arm (ns).
pub const NS_PER_STEP_PER_DOF: f64 = 4_000.0;
/// The share of each extra thread's time that a study's runs use (measured 0.83 to 0.89).
pub const PARALLEL_EFFICIENCY: f64 = 0.85;
/// The longest study run without `--max-hours` (hours): a day.
pub const DEFAULT_MAX_HOURS: f64 = 24.0;

/// A study's estimated run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Runs counted.
    pub runs: usize,
    /// Control steps of every run and baseline.
    pub steps: u64,
    /// Degrees of freedom of the arm.
    pub dof: usize,
    /// Threads the runs share.
    pub threads: usize,
    /// Estimated wall-clock hours.
    pub hours: f64,
}

impl Estimate {
    /// The estimate of `runs` on an arm of `dof` joints with `threads` threads (at least 1).
    pub fn of<'a>(
        runs: impl IntoIterator<Item = &'a RunOptions>,
        dof: usize,
        threads: usize,
    ) -> Self {
        let mut baselines = HashSet::new();
        let (mut count, mut steps) = (0usize, 0u64);
        for run in runs {
            count += 1;
            let n = run.config.steps();
            steps = steps.saturating_add(n);
            if let Some(key) = experiment::baseline_key(run) {
                if baselines.insert(key) {
                    steps = steps.saturating_add(n);
                }
            }
        }
        Self::from_steps(count, steps, dof, threads)
    }

    /// The estimate of `steps` control steps in all (over `runs` runs).
    pub fn from_steps(runs: usize, steps: u64, dof: usize, threads: usize) -> Self {
        let threads = threads.max(1);
        let ns = NS_PER_STEP_BASE + NS_PER_STEP_PER_DOF * dof as f64;
        let parallel = 1.0 + (threads - 1) as f64 * PARALLEL_EFFICIENCY;
        Estimate {
            runs,
            steps,
            dof,
            threads,
            hours: steps as f64 * ns * 1e-9 / parallel / 3600.0,
        }
    }

    /// Refuses an estimate above `max_hours`: the message names the estimate and `flag`.
    pub fn check(&self, max_hours: f64, what: &str, flag: &str) -> Result<(), String> {
        if self.hours <= max_hours {
            return Ok(());
        }
        Err(format!(
            "the {what} would take about {:.1} h ({} runs, {:.3e} control steps at about \
             {:.0} µs a step for {} dof, on {} thread{}), more than {flag} {max_hours}; pass \
             {flag} H to run it anyway{}",
            self.hours,
            self.runs,
            self.steps as f64,
            (NS_PER_STEP_BASE + NS_PER_STEP_PER_DOF * self.dof as f64) * 1e-3,
            self.dof,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            if what == "sweep" {
                ", or split it with --shard"
            } else {
                ""
            }
        ))
    }
}

/// The threads a study's runs share: rayon's pool.
pub fn study_threads() -> usize {
    rayon::current_num_threads()
}

/// The dof of the model's arm (0 when it cannot be read: every run was already built once).
pub fn model_dof(model: &std::path::Path) -> usize {
    crate::mujoco::Model::from_xml(model)
        .ok()
        .and_then(|m| crate::robot::Robot::from_model(&m).ok())
        .map_or(0, |r| r.dof())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_is_steps_times_cost_over_parallel_threads() {
        // 1e9 steps at 2 dof (12 µs) on 1 thread: 12 000 s.
        let e = Estimate::from_steps(10, 1_000_000_000, 2, 1);
        assert!((e.hours - 12_000.0 / 3600.0).abs() < 1e-9, "{}", e.hours);
        // Two threads: 1.85 times faster.
        let two = Estimate::from_steps(10, 1_000_000_000, 2, 2);
        assert!((e.hours / two.hours - 1.85).abs() < 1e-9);
        // More joints cost more.
        assert!(Estimate::from_steps(10, 1_000_000_000, 6, 1).hours > e.hours);
        e.check(3.4, "sweep", "--max-hours").unwrap();
        let err = e.check(3.0, "sweep", "--max-hours").unwrap_err();
        assert!(
            err.contains("about 3.3 h") && err.contains("--max-hours 3") && err.contains("--shard"),
            "{err}"
        );
    }
}
