//! `smfel bench`: what each part of a run costs next to the engine itself, measured in one
//! process on the same model and horizon.
//!
//! Per model, every case steps the same number of control steps (`duration_s / dt`) from the
//! reference's start:
//!
//! * `a_mj_step`: the raw engine loop, `mj_step` with zero control (the floor);
//! * `a1_mj_step_no_constraint`: the same with the constraint solver disabled
//!   (`mjDSBL_CONSTRAINT`), on the models that cannot produce a constraint
//!   ([`crate::mujoco::Model::may_have_constraints`]);
//! * `b_loop`: the closed loop as a run without a log does it: controller, plant, streaming
//!   metrics (with the ideal torque τ* of the reference, one inverse-dynamics pass per step);
//! * `b0_loop_bare`: the closed loop with no observer at all (controller and plant only);
//! * `c_csv`: `b_loop` plus `trajectory.csv`, every step, to a file in the temp folder;
//! * `c_arrow`: `b_loop` plus `trajectory.arrow`, every step (cargo feature `arrow`);
//! * `d_csv_every_N`: `b_loop` plus the CSV every N-th step (`log.every = N`);
//! * `e_controller`: the controller alone (reference, errors, `update`), per step;
//! * `f_analytic_csv_every_N`: the analytic plant through the whole pipeline of `d`;
//! * `f0_analytic_step`: the analytic plant's step alone.
//!
//! Repetitions are interleaved (case 1, case 2, …, then again) so that a change in the
//! machine's load hits every case alike; each case reports the median. The table gives steps/s
//! and the ratio to `a_mj_step` of the same model; `bench.json` holds every repetition.
//! Timings on a shared machine are noisy: compare ratios, not absolute rates.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use crate::config::Config;
use crate::control::{ControlInput, ControlOutput, Controller};
use crate::experiment::{AnyController, AnyPlant, PlantKind, RunError, Setup};
use crate::log::{CsvLog, Every, LogFile, TrajectoryFormat, TrajectoryLog};
use crate::plant::Plant;
use crate::sim::{self, Observer, SimParams};
use crate::trajectory::Reference;

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// The MJCF models, each with its preset.
    pub models: Vec<PathBuf>,
    /// Simulated seconds per repetition.
    pub duration_s: f64,
    /// Repetitions per case (interleaved); the median is reported.
    pub reps: usize,
    /// N of the decimated cases.
    pub log_every: u64,
    /// Also time `mujoco-testspeed` (Debian's libmujoco-samples) on each model, interleaved
    /// with the cases, when it is on the PATH.
    pub testspeed: bool,
}

/// One case of one model.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    /// The model file.
    pub model: String,
    /// Its joints.
    pub dof: usize,
    /// The case's name (see the module docs).
    pub case: String,
    /// Control steps per repetition.
    pub steps: u64,
    /// Median control steps per second.
    pub steps_per_s: f64,
    /// Median nanoseconds per control step.
    pub ns_per_step: f64,
    /// `steps_per_s` over that of `a_mj_step` on the same model (1 for it; 0.8 = the case
    /// makes 80 % of the raw engine loop's steps per second, i.e. takes 1.25 × its time).
    pub rate_vs_mj_step: f64,
    /// Every repetition's steps per second, in order.
    pub reps_steps_per_s: Vec<f64>,
}

/// What `smfel bench` reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// smfel's version.
    pub smfel_version: String,
    /// MuJoCo's.
    pub mujoco_version: i32,
    /// Logical CPUs seen.
    pub cpus: usize,
    /// Repetitions per case.
    pub reps: usize,
    /// Simulated seconds per repetition.
    pub duration_s: f64,
    /// Every case of every model.
    pub rows: Vec<BenchRow>,
    /// Why `mujoco-testspeed` was not timed, when asked.
    pub testspeed_note: Option<String>,
}

fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// One model's set-up, shared by its cases.
struct Bench {
    model: PathBuf,
    config: Config,
    setup: Setup,
    analytic: AnyPlant,
    /// The MuJoCo plant of a copy of the model with the constraint solver disabled.
    trimmed: Option<AnyPlant>,
    tmp: PathBuf,
}

type Case = fn(&mut Bench, u64) -> Result<f64, RunError>;

/// Times `f` and returns the steps per second it reached.
fn timed(steps: u64, f: impl FnOnce() -> Result<(), RunError>) -> Result<f64, RunError> {
    let start = Instant::now();
    f()?;
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

impl Bench {
    fn params(&self, steps: u64) -> SimParams {
        let mut p = self.setup.params.clone();
        p.steps = steps;
        p
    }

    fn reset(&mut self) -> Result<AnyController, RunError> {
        let s = &mut self.setup;
        let q0 = s.bound.reference.start();
        s.plant.reset(q0.as_slice(), &vec![0.0; s.robot.dof()]);
        self.analytic
            .reset(q0.as_slice(), &vec![0.0; s.robot.dof()]);
        if let Some(p) = self.trimmed.as_mut() {
            p.reset(q0.as_slice(), &vec![0.0; s.robot.dof()]);
        }
        Ok(AnyController::from_config(
            &self.config,
            &s.bound,
            &s.model,
        )?)
    }

    /// The closed loop on the MuJoCo plant (or the analytic one) with `observer`.
    fn closed_loop(
        &mut self,
        steps: u64,
        analytic: bool,
        observer: &mut impl Observer,
    ) -> Result<f64, RunError> {
        let mut controller = self.reset()?;
        let params = self.params(steps);
        let stop = AtomicBool::new(false);
        let plant = if analytic {
            &mut self.analytic
        } else {
            &mut self.setup.plant
        };
        let reference = &self.setup.bound.reference;
        timed(steps, || {
            sim::run(
                plant,
                &mut controller,
                reference,
                &mut (),
                &params,
                observer,
                &stop,
            )
            .map(|_| ())
            .map_err(|source| RunError::Incompatible {
                model: PathBuf::new(),
                source,
            })
        })
    }

    fn csv(&self, name: &str) -> Result<CsvLog, RunError> {
        let channels = self.setup.controller.channels();
        CsvLog::create(&self.tmp.join(name), self.setup.robot.dof(), channels).map_err(|source| {
            RunError::Output {
                source,
                summary_written: false,
            }
        })
    }
}

fn raw_mj_step(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    b.reset()?;
    let plant = &mut b.setup.plant;
    let n_sub = sim::substeps(b.setup.params.dt_s, plant.timestep_s()).unwrap_or(1) as u64;
    plant.set_torque(&vec![0.0; plant.dof()]);
    timed(steps, || {
        for _ in 0..steps * n_sub {
            plant.step().map_err(|e| {
                RunError::Model(crate::plant::ModelError::Unsupported {
                    path: PathBuf::new(),
                    reason: e.to_string(),
                })
            })?;
        }
        Ok(())
    })
}

fn raw_mj_step_trimmed(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    b.reset()?;
    let Some(plant) = b.trimmed.as_mut() else {
        return Ok(f64::NAN);
    };
    let n_sub = sim::substeps(b.setup.params.dt_s, plant.timestep_s()).unwrap_or(1) as u64;
    plant.set_torque(&vec![0.0; plant.dof()]);
    timed(steps, || {
        for _ in 0..steps * n_sub {
            let _ = plant.step();
        }
        Ok(())
    })
}

fn loop_metrics(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    let mut metrics = b.setup.metrics(&b.config);
    b.closed_loop(steps, false, &mut metrics)
}

fn loop_bare(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    b.closed_loop(steps, false, &mut ())
}

fn loop_csv(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    let mut metrics = b.setup.metrics(&b.config);
    let mut csv = b.csv("c.csv")?;
    b.closed_loop(steps, false, &mut (&mut metrics, &mut csv))
}

fn loop_arrow(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    let mut metrics = b.setup.metrics(&b.config);
    let path = b.tmp.join("c.arrow");
    let file = std::fs::File::create(&path).map_err(|source| RunError::Output {
        source: sim::WriteError {
            path: path.clone(),
            source,
        },
        summary_written: false,
    })?;
    let channels = b.setup.controller.channels();
    let dof = b.setup.robot.dof();
    let mut log =
        TrajectoryLog::from_file(TrajectoryFormat::Arrow, file, &path, dof, channels, false)
            .map_err(|source| RunError::Output {
                source,
                summary_written: false,
            })?;
    let rate = b.closed_loop(steps, false, &mut (&mut metrics, &mut log));
    let _ = log.finish();
    rate
}

fn loop_csv_every(b: &mut Bench, steps: u64, every: u64, analytic: bool) -> Result<f64, RunError> {
    let mut metrics = b.setup.metrics(&b.config);
    let mut csv = Every::new(b.csv("d.csv")?, every);
    b.closed_loop(steps, analytic, &mut (&mut metrics, &mut csv))
}

fn controller_alone(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    let mut controller = b.reset()?;
    let dof = b.setup.robot.dof();
    let dt = b.setup.params.dt_s;
    let reference = &b.setup.bound.reference;
    let mut input = ControlInput::new(dof, dt);
    let mut out = ControlOutput::for_controller(&controller);
    timed(steps, || {
        for k in 0..steps {
            let t = k as f64 * dt;
            input.t_s = t;
            reference.sample(
                t,
                input.q_des.as_mut_slice(),
                input.dq_des.as_mut_slice(),
                input.ddq_des.as_mut_slice(),
            );
            // A small, varying error, as on a tracking run.
            input.q.copy_from(&input.q_des);
            input.q[0] += 1e-3 * (t * 7.0).sin();
            input.dq.copy_from(&input.dq_des);
            input.update_errors();
            controller.update(std::hint::black_box(&input), &mut out);
            std::hint::black_box(&out);
        }
        Ok(())
    })
}

fn analytic_step(b: &mut Bench, steps: u64) -> Result<f64, RunError> {
    b.reset()?;
    let plant = &mut b.analytic;
    plant.set_torque(&vec![0.0; plant.dof()]);
    let n_sub = sim::substeps(b.setup.params.dt_s, plant.timestep_s()).unwrap_or(1) as u64;
    timed(steps, || {
        for _ in 0..steps * n_sub {
            let _ = plant.step();
        }
        Ok(())
    })
}

/// `mujoco-testspeed MODEL STEPS 1 0`: its "Steps per second", or why not.
pub fn testspeed(model: &Path, steps: u64) -> Result<f64, String> {
    let out = std::process::Command::new("mujoco-testspeed")
        .arg(model)
        .arg(steps.to_string())
        .args(["1", "0"])
        .output()
        .map_err(|e| format!("mujoco-testspeed: {e} (Debian package libmujoco-samples)"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("Steps per second")
                .and_then(|r| r.trim().strip_prefix(':'))
                .and_then(|v| v.trim().parse::<f64>().ok())
        })
        .ok_or_else(|| format!("mujoco-testspeed printed no \"Steps per second\": {text}"))
}

/// Runs the benchmark.
pub fn bench(opts: &BenchOptions) -> Result<BenchReport, RunError> {
    let tmp = std::env::temp_dir().join(format!("smfel-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|source| RunError::Output {
        source: sim::WriteError {
            path: tmp.clone(),
            source,
        },
        summary_written: false,
    })?;
    let result = bench_in(opts, &tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    result
}

fn bench_in(opts: &BenchOptions, tmp: &Path) -> Result<BenchReport, RunError> {
    let every = opts.log_every.max(1);
    let mut cases: Vec<(String, Case)> = vec![
        ("a_mj_step".into(), raw_mj_step),
        ("a1_mj_step_no_constraint".into(), raw_mj_step_trimmed),
        ("b_loop".into(), loop_metrics),
        ("b0_loop_bare".into(), loop_bare),
        ("c_csv".into(), loop_csv),
    ];
    if cfg!(feature = "arrow") {
        cases.push(("c_arrow".into(), loop_arrow));
    }
    cases.push(("e_controller".into(), controller_alone));
    cases.push(("f0_analytic_step".into(), analytic_step));
    let mut rows = Vec::new();
    let mut note = None;
    for model in &opts.models {
        let (config, _) = Config::load_for_model(model, None, &[])?;
        let setup = Setup::new(model, &config, PlantKind::Mujoco)?;
        let analytic = AnyPlant::new(PlantKind::Analytic, &setup.model, &setup.robot)?;
        let mut copy =
            crate::mujoco::Model::from_xml(model).map_err(crate::plant::ModelError::from)?;
        let trimmed = if copy.may_have_constraints() {
            None
        } else {
            copy.set_disabled(crate::mujoco::DisableFlag::Constraint, true);
            let plant = crate::plant::MujocoPlant::new(Arc::new(copy), Arc::clone(&setup.robot))?;
            Some(AnyPlant::Mujoco(plant))
        };
        let dof = setup.robot.dof();
        let steps = (opts.duration_s / config.sim.dt_s).round().max(1.0) as u64;
        let mut b = Bench {
            model: model.clone(),
            config,
            setup,
            analytic,
            trimmed,
            tmp: tmp.to_path_buf(),
        };
        let decimated = format!("d_csv_every_{every}");
        let analytic_name = format!("f_analytic_csv_every_{every}");
        let mut names: Vec<String> = cases.iter().map(|c| c.0.clone()).collect();
        names.push(decimated.clone());
        names.push(analytic_name.clone());
        let use_testspeed = opts.testspeed && note.is_none();
        if use_testspeed {
            names.push("testspeed".into());
        }
        let mut samples: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        // One untimed warm-up of each case, then the interleaved repetitions.
        for rep in 0..=opts.reps {
            let mut i = 0;
            let mut record = |i: &mut usize, v: f64| {
                if rep > 0 {
                    samples[*i].push(v);
                }
                *i += 1;
            };
            for (_, case) in &cases {
                let v = case(&mut b, steps)?;
                record(&mut i, v);
            }
            let v = loop_csv_every(&mut b, steps, every, false)?;
            record(&mut i, v);
            let v = loop_csv_every(&mut b, steps, every, true)?;
            record(&mut i, v);
            if use_testspeed {
                match testspeed(&b.model, steps) {
                    Ok(v) => record(&mut i, v),
                    Err(e) => {
                        note = Some(e);
                        names.pop();
                        samples.pop();
                        break;
                    }
                }
            }
        }
        let floor = median(&samples[0]);
        for (name, reps) in names.into_iter().zip(samples) {
            if reps.is_empty() || reps.iter().any(|v| v.is_nan()) {
                continue;
            }
            let rate = median(&reps);
            rows.push(BenchRow {
                model: model.display().to_string(),
                dof,
                case: if name == "testspeed" {
                    "mujoco-testspeed".into()
                } else {
                    name
                },
                steps,
                steps_per_s: rate,
                ns_per_step: 1e9 / rate,
                rate_vs_mj_step: rate / floor,
                reps_steps_per_s: reps,
            });
        }
    }
    Ok(BenchReport {
        smfel_version: env!("CARGO_PKG_VERSION").to_string(),
        mujoco_version: crate::mujoco::version(),
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        reps: opts.reps,
        duration_s: opts.duration_s,
        rows,
        testspeed_note: if opts.testspeed { note } else { None },
    })
}

impl BenchReport {
    /// The table: per model and case, steps/s, ns/step and the rate relative to `a_mj_step`.
    pub fn table(&self) -> String {
        let mut text = format!(
            "smfel {} | MuJoCo {} | {} CPUs | {} s per repetition, median of {} interleaved \
             repetitions\n\n{:<26} {:>4} {:<26} {:>14} {:>10} {:>14}\n",
            self.smfel_version,
            crate::mujoco::version_text(self.mujoco_version),
            self.cpus,
            self.duration_s,
            self.reps,
            "model",
            "dof",
            "case",
            "steps/s",
            "ns/step",
            "rate vs (a)"
        );
        for r in &self.rows {
            text += &format!(
                "{:<26} {:>4} {:<26} {:>14.0} {:>10.1} {:>14.3}\n",
                r.model, r.dof, r.case, r.steps_per_s, r.ns_per_step, r.rate_vs_mj_step
            );
        }
        if let Some(note) = &self.testspeed_note {
            text += &format!("\nmujoco-testspeed not timed: {note}\n");
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
