//! The scenarios act in the engine (or on the signals), as they say: a payload changes
//! `qfrc_bias` at its step, friction changes `qfrc_passive` and the constraint force, a
//! disturbance moves the arm as the same torque from its motors would, sensor noise changes
//! only what the controller sees, a torque limit is never exceeded, and computed torque told
//! the truth still tracks at its discretisation floor under payload and viscous friction.

mod common;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use smfel::config::Config;
use smfel::control::pd::Pd;
use smfel::control::{ControlInput, ControlOutput, Controller};
use smfel::dynamics::Dynamics;
use smfel::experiment::{self, PlantKind, RunOptions, Setup};
use smfel::mujoco::Model;
use smfel::nalgebra::DVector;
use smfel::plant::{MujocoPlant, Plant, Snapshot};
use smfel::robot::Robot;
use smfel::scenario::{
    ActuatorModel, Disturbance, DisturbanceKind, Friction, Payload, Scenario, SensorNoise,
};
use smfel::sim::{self, Observer, SimParams, Status, Step, WriteError};

fn load() -> (Arc<Model>, Arc<Robot>) {
    let model = Arc::new(Model::from_xml(common::model()).unwrap());
    let robot = Arc::new(Robot::from_model(&model).unwrap());
    (model, robot)
}

fn bias_at(plant: &mut MujocoPlant, q: &[f64], dq: &[f64]) -> Vec<f64> {
    plant.data_mut().qpos_mut().copy_from_slice(q);
    plant.data_mut().qvel_mut().copy_from_slice(dq);
    plant.data_mut().forward().unwrap();
    plant.data().qfrc_bias().to_vec()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_payload_step_changes_qfrc_bias_at_its_step_as_the_analytic_model_predicts() {
    let (model, robot) = load();
    let mut plant = MujocoPlant::new(Arc::clone(&model), Arc::clone(&robot)).unwrap();
    let (q, dq) = ([-0.7, 0.9], [1.3, -2.1]);
    let before = bias_at(&mut plant, &q, &dq);
    // +4 kg on the distal link (8 kg), inertia scaled with the mass, at t = 0.5 s.
    let mut payload = Payload::new(1, 4.0, 12.0 / 8.0, 0.0, 0.5);
    payload.before_step(0.499, &mut plant).unwrap();
    assert_eq!(bias_at(&mut plant, &q, &dq), before, "not before its time");
    let mut snap = Snapshot::default();
    plant.snapshot(&mut snap);
    payload.before_step(0.5, &mut plant).unwrap();
    assert!(payload.applied());
    let after = bias_at(&mut plant, &q, &dq);
    let mut chain = experiment::analytic_model(&model).unwrap();
    chain.add_payload(&smfel::dynamics::payload::PayloadSpec {
        joint: 1,
        mass_kg: 4.0,
        inertia_factor: 1.5,
        inertia_iso_kgm2: 0.0,
    });
    let mut expected = [0.0; 2];
    chain.bias(&q, &dq, &mut expected);
    assert!(max_diff(&before, &after) > 10.0, "{before:?} -> {after:?}");
    assert!(
        max_diff(&after, &expected) < 1e-9,
        "engine {after:?}, analytic {expected:?}"
    );
    // Once only, and a restore undoes it; the shared model is untouched.
    payload.before_step(0.6, &mut plant).unwrap();
    assert_eq!(bias_at(&mut plant, &q, &dq), after);
    plant.restore(&snap);
    assert_eq!(bias_at(&mut plant, &q, &dq), before);
    let mut other = MujocoPlant::new(Arc::clone(&model), robot).unwrap();
    assert_eq!(bias_at(&mut other, &q, &dq), before);
}

#[test]
fn friction_changes_qfrc_passive_and_the_constraint_force() {
    let (model, robot) = load();
    let mut plant = MujocoPlant::new(Arc::clone(&model), Arc::clone(&robot)).unwrap();
    let (q, dq) = ([-0.7, 0.9], [1.5, -0.5]);
    bias_at(&mut plant, &q, &dq);
    let passive0 = plant.data().qfrc_passive().to_vec();
    let constraint0 = plant.data().qfrc_constraint().to_vec();
    assert_eq!(constraint0, vec![0.0, 0.0], "no friction loss in the model");
    let mut friction = Friction::new(vec![3.0, 2.0], vec![4.0, 1.5]);
    friction.before_step(0.0, &mut plant).unwrap();
    bias_at(&mut plant, &q, &dq);
    let passive = plant.data().qfrc_passive();
    for j in 0..2 {
        let d = [3.0, 2.0][j];
        assert!(
            (passive[j] - (passive0[j] - d * dq[j])).abs() < 1e-12,
            "qfrc_passive {passive:?}"
        );
    }
    // Dry friction opposes the motion and is bounded by the friction loss.
    let constraint = plant.data().qfrc_constraint();
    for j in 0..2 {
        let limit = [4.0, 1.5][j];
        assert!(constraint[j] != 0.0, "{constraint:?}");
        assert!(constraint[j] * dq[j] < 0.0, "opposes q̇: {constraint:?}");
        assert!(
            constraint[j].abs() <= limit * (1.0 + 1e-6),
            "{constraint:?}"
        );
    }
}

/// Records the true state, the controller's command and the applied torque of every step.
#[derive(Default)]
struct Record {
    q_true: Vec<Vec<f64>>,
    q_seen: Vec<Vec<f64>>,
    commanded: Vec<Vec<f64>>,
    applied: Vec<Vec<f64>>,
}

impl Observer for Record {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        self.q_true.push(step.q_true.to_vec());
        self.q_seen.push(step.input.q.as_slice().to_vec());
        self.commanded.push(step.output.tau.as_slice().to_vec());
        self.applied.push(step.applied.to_vec());
        Ok(())
    }
}

fn run_with(scenario: &mut dyn Scenario, controller: &mut dyn Controller, steps: u64) -> Record {
    let (model, robot) = load();
    let mut plant = MujocoPlant::new(model, Arc::clone(&robot)).unwrap();
    let (config, _) = Config::load_for_model(&common::model(), None, &[]).unwrap();
    let bound = config.bind(&common::model(), &robot.joint_names()).unwrap();
    plant.reset(bound.reference.start().as_slice(), &[0.0, 0.0]);
    let params = SimParams {
        dt_s: 0.001,
        steps,
        max_abs_dq_rad_s: 100.0,
        lambda: DVector::from_element(2, 10.0),
    };
    let mut record = Record::default();
    let outcome = sim::run(
        &mut plant,
        controller,
        &bound.reference,
        scenario,
        &params,
        &mut record,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(outcome.status, Status::Completed);
    record
}

fn pd() -> Pd {
    Pd {
        kp: DVector::from_element(2, 1000.0),
        kd: DVector::from_element(2, 100.0),
    }
}

/// Adds a fixed torque to every command: the disturbance's twin through the motors.
struct AddToCommand([f64; 2]);
impl Scenario for AddToCommand {
    fn command(&mut self, _t_s: f64, tau: &mut [f64]) {
        tau[0] += self.0[0];
        tau[1] += self.0[1];
    }
}

#[test]
fn a_disturbance_moves_a_pd_arm_as_the_same_torque_from_its_motors_would() {
    let d = [15.0, -8.0];
    let steps = 600;
    let mut dist = Disturbance::new(DisturbanceKind::Step, d.to_vec(), 0.2, None, 1.0, 1);
    let disturbed = run_with(&mut dist, &mut pd(), steps);
    let nominal = run_with(&mut (), &mut pd(), steps);
    struct Late(AddToCommand);
    impl Scenario for Late {
        fn command(&mut self, t_s: f64, tau: &mut [f64]) {
            if t_s + 1e-9 >= 0.2 {
                self.0.command(t_s, tau)
            }
        }
    }
    let twin = run_with(&mut Late(AddToCommand(d)), &mut pd(), steps);
    let k0 = 200;
    assert_eq!(
        disturbed.q_true[k0], nominal.q_true[k0],
        "nothing before 0.2 s"
    );
    let moved = max_diff(
        &disturbed.q_true[steps as usize - 1],
        &nominal.q_true[steps as usize - 1],
    );
    assert!(moved > 1e-3, "the disturbance moved the arm by {moved} rad");
    for k in 0..steps as usize {
        let gap = max_diff(&disturbed.q_true[k], &twin.q_true[k]);
        assert!(gap < 1e-9, "step {k}: {gap} rad from the motor-torque twin");
    }
    // Over the first step after it starts, the change of q̈ is M⁻¹ d (the controllers saw the
    // same state): Δq after one step ≈ ½ M⁻¹ d dt².
    let (model, _) = load();
    let mut chain = experiment::analytic_model(&model).unwrap();
    let mut m = smfel::nalgebra::DMatrix::zeros(2, 2);
    chain.mass_matrix(&disturbed.q_true[k0], &mut m);
    let acc = m.try_inverse().unwrap() * DVector::from_row_slice(&d);
    let dt = 0.001;
    for j in 0..2 {
        let got = disturbed.q_true[k0 + 1][j] - nominal.q_true[k0 + 1][j];
        let want = 0.5 * acc[j] * dt * dt;
        assert!(
            (got - want).abs() < 1e-2 * want.abs(),
            "joint {j}: Δq {got} vs ½ M⁻¹ d dt² = {want}"
        );
    }
}

/// A controller that ignores what it sees.
struct Constant;
impl Controller for Constant {
    fn name(&self) -> &'static str {
        "constant"
    }
    fn dof(&self) -> usize {
        2
    }
    fn update(&mut self, _input: &ControlInput, out: &mut ControlOutput) {
        out.tau[0] = 40.0;
        out.tau[1] = -10.0;
    }
}

#[test]
fn sensor_noise_changes_only_what_the_controller_sees() {
    let steps = 2000;
    let sigma = 0.002;
    let mut noise = SensorNoise::new(vec![sigma; 2], vec![0.02; 2], None, 0.001, 7);
    let noisy = run_with(&mut noise, &mut Constant, steps);
    let clean = run_with(&mut (), &mut Constant, steps);
    // The plant moves exactly as without noise: the controller ignored it.
    assert_eq!(noisy.q_true, clean.q_true);
    assert_eq!(clean.q_seen, clean.q_true);
    // What the controller saw is the truth plus noise of the given size.
    let diffs: Vec<f64> = noisy
        .q_seen
        .iter()
        .zip(&noisy.q_true)
        .flat_map(|(s, t)| s.iter().zip(t).map(|(a, b)| a - b))
        .collect();
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    assert!((rms - sigma).abs() < 0.1 * sigma, "RMS of the noise {rms}");
    assert!(mean.abs() < 0.1 * sigma, "mean of the noise {mean}");
    // With a PD controller the noise does reach the plant (through the controller).
    let mut noise = SensorNoise::new(vec![sigma; 2], vec![0.02; 2], Some(50.0), 0.001, 7);
    let pd_noisy = run_with(&mut noise, &mut pd(), 300);
    let pd_clean = run_with(&mut (), &mut pd(), 300);
    assert_eq!(pd_noisy.q_true[0], pd_clean.q_true[0]);
    assert!(max_diff(&pd_noisy.q_true[299], &pd_clean.q_true[299]) > 0.0);
}

#[test]
fn a_torque_limit_is_never_exceeded_and_cuts_the_delayed_lagged_command() {
    let (limit, lag_s, dt) = ([60.0, 10.0], 0.003, 0.001);
    let mut act = ActuatorModel::new(2, Some(limit.to_vec()), lag_s, 1, dt);
    let rec = run_with(&mut act, &mut pd(), 1500);
    let mut hit = [false; 2];
    for tau in &rec.applied {
        for j in 0..2 {
            assert!(tau[j].abs() <= limit[j], "{tau:?} beyond {limit:?}");
            hit[j] |= tau[j].abs() == limit[j];
        }
    }
    assert_eq!(hit, [true, true], "the limits were reached");
    let share = act.saturation_share();
    assert!(share.iter().all(|s| *s > 0.0 && *s < 1.0), "{share:?}");
    // Delay, then lag, then limit: the applied torque is the controller's command of the step
    // before, through T ẏ = u − y held over each step (y_k = p y_(k−1) + (1 − p) u_k with
    // p = e^(−dt/T)), clamped; the lag's state is the unclamped y.
    let p = (-dt / lag_s).exp();
    let mut y = [0.0; 2];
    for k in 0..rec.applied.len() {
        for j in 0..2 {
            let u = if k == 0 { 0.0 } else { rec.commanded[k - 1][j] };
            y[j] = p * y[j] + (1.0 - p) * u;
            let want = y[j].clamp(-limit[j], limit[j]);
            let got = rec.applied[k][j];
            assert!(
                (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "step {k} joint {j}: applied {got}, delayed-lagged-clamped command {want}"
            );
        }
    }
    assert_eq!(
        rec.applied[0],
        vec![0.0, 0.0],
        "the delay: the first is zero"
    );
}

#[test]
fn the_actuator_lag_is_the_exact_first_order_step_response() {
    // A constant command c through a delay of d steps and a lag T: the motors apply
    // c (1 − e^(−t/T)) at t = (k − d + 1) dt, the exact response of T ẏ = u − y to a step
    // held from step d on (forward Euler would give c (1 − (1 − dt/T)^(k−d+1))).
    let (lag_s, delay, dt) = (0.02, 3usize, 0.001);
    let mut act = ActuatorModel::new(2, None, lag_s, delay, dt);
    let rec = run_with(&mut act, &mut Constant, 200);
    let c = [40.0, -10.0];
    for (k, tau) in rec.applied.iter().enumerate() {
        for j in 0..2 {
            let want = if k < delay {
                0.0
            } else {
                let t = (k - delay + 1) as f64 * dt;
                c[j] * (1.0 - (-t / lag_s).exp())
            };
            assert!(
                (tau[j] - want).abs() <= 1e-12 * c[j].abs(),
                "step {k} joint {j}: {} vs {want}",
                tau[j]
            );
        }
    }
    // After one time constant the step response has reached 1 − 1/e of the command.
    let at_t = rec.applied[delay - 1 + 20][0];
    assert!(
        (at_t - 40.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "{at_t}"
    );
}

#[test]
fn the_sensor_filter_passes_its_cut_off_at_one_over_root_two_and_45_degrees_late() {
    // A noiseless sensor (σ = 0) filtered at f_c sees a sinusoid of frequency f_c at the gain
    // 1/√2 and the phase lag 45° of a first-order low-pass (closed form of the continuous
    // filter; the discretisation at 2π f_c dt ≈ 0.013 is within 0.1 % of it), a slower sinusoid
    // almost unchanged.
    let (fc, dt) = (2.0, 0.001);
    let measured = |f: f64| {
        let mut noise = SensorNoise::new(vec![0.0; 2], vec![0.0; 2], Some(fc), dt, 3);
        let mut out = Vec::new();
        for k in 0..8000 {
            let t = k as f64 * dt;
            let x = (std::f64::consts::TAU * f * t).sin();
            let (mut q, mut dq) = ([x, 2.0 * x], [-x, 0.0]);
            noise.measure(t, &mut q, &mut dq);
            out.push((t, q[0], q[1], dq[0]));
        }
        out
    };
    // Steady state: the last two seconds (the filter's time constant is 80 ms).
    let rec = measured(fc);
    let tail = &rec[6000..];
    let amp = |i: usize| {
        tail.iter()
            .map(|r| [r.1, r.2, r.3][i].abs())
            .fold(0.0, f64::max)
    };
    let gain = std::f64::consts::FRAC_1_SQRT_2;
    for (i, scale) in [1.0, 2.0, 1.0].into_iter().enumerate() {
        let g = amp(i) / scale;
        assert!(
            (g - gain).abs() < 1e-3 * gain,
            "channel {i}: gain {g} at f_c"
        );
    }
    // Phase: the filtered sine crosses zero upwards 1/8 period (62.5 ms) after the input.
    let up = tail
        .windows(2)
        .find(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[1].0)
        .unwrap();
    let lag = up.rem_euclid(1.0 / fc);
    assert!((lag - 0.125 / fc).abs() < 2e-3, "phase lag {lag} s");
    // A tenth of the cut-off passes at 1/√(1 + 0.01).
    let slow = measured(fc / 10.0);
    let g = slow[6000..].iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let want = 1.0 / 1.01f64.sqrt();
    assert!((g - want).abs() < 1e-3 * want, "gain {g} at f_c / 10");
}

#[test]
fn a_sinusoidal_disturbance_has_its_amplitude_and_period() {
    // d(t) = A sin(2π f (t − t0)) from t0 = 0.25 s, in the plant's qfrc_applied: zero before
    // t0, A a quarter period after it, zero every half period, periodic in 1/f.
    let (model, robot) = load();
    let mut plant = MujocoPlant::new(model, robot).unwrap();
    let (a, f, t0, dt) = ([3.0, -1.5], 5.0, 0.25, 0.001);
    let mut dist = Disturbance::new(DisturbanceKind::Sinusoid, a.to_vec(), t0, None, f, 1);
    let mut d = Vec::new();
    for k in 0..1500 {
        let t = k as f64 * dt;
        dist.before_step(t, &mut plant).unwrap();
        assert_eq!(plant.data().qfrc_applied(), dist.torque(), "in the engine");
        d.push(dist.torque().to_vec());
    }
    let at = |t: f64| &d[(t / dt).round() as usize];
    assert_eq!(at(t0 - dt), &vec![0.0, 0.0], "nothing before its start");
    let period = 1.0 / f;
    for (j, &a) in a.iter().enumerate() {
        let peak = at(t0 + period / 4.0)[j];
        assert!((peak - a).abs() < 1e-12, "peak {peak} vs {a}");
        assert!((at(t0 + 3.0 * period / 4.0)[j] + a).abs() < 1e-12);
        for n in 0..4 {
            let t = t0 + n as f64 * period / 2.0;
            assert!(at(t)[j].abs() < 1e-9, "zero at {t} s: {}", at(t)[j]);
        }
    }
    let steps = (period / dt).round() as usize;
    let from = (t0 / dt).round() as usize;
    for k in from..d.len() - steps {
        for (x, y) in d[k].iter().zip(&d[k + steps]) {
            assert!((x - y).abs() < 1e-9, "period 1/f at step {k}");
        }
    }
}

fn rms_after(model: &std::path::Path, sets: &[&str], plant: PlantKind) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let mut all = vec![
        "sim.controller=\"computed_torque\"",
        "sim.duration_s=2",
        "sim.baseline=false",
    ];
    all.extend_from_slice(sets);
    let sets: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    let mut opts = RunOptions::for_model(model, None, &sets, dir.path()).unwrap();
    opts.plots = false;
    opts.plant = plant;
    let report = experiment::run(&opts, &AtomicBool::new(false), &mut ()).unwrap();
    assert_eq!(report.summary.status, Status::Completed);
    report
        .summary
        .metrics
        .iter()
        .map(|m| m.rms_e_after_rad.unwrap())
        .fold(0.0, f64::max)
}

#[test]
fn computed_torque_told_the_truth_tracks_as_on_a_model_built_with_payload_and_damping() {
    // The same arm with the payload and the damping written into its MJCF: 8 + 4 kg, inertia
    // × 1.5, damping 5 N m s/rad on both joints. Computed torque on it has an exact model.
    let dir = tempfile::tempdir().unwrap();
    let xml = std::fs::read_to_string(common::model()).unwrap();
    let heavy = xml
        .replace(
            r#"mass="8" diaginertia="1e-6 1e-6 1e-6""#,
            r#"mass="12" diaginertia="1.5e-6 1.5e-6 1.5e-6""#,
        )
        .replace(r#"pos="0 0 0"/>"#, r#"pos="0 0 0" damping="5"/>"#);
    assert_eq!(heavy.matches(r#"damping="5""#).count(), 2);
    let built = dir.path().join("heavy.xml");
    std::fs::write(&built, heavy).unwrap();
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/two_link.toml"),
        built.with_extension("toml"),
    )
    .unwrap();
    let payload = "scenario.payload={mass_kg = 4.0}";
    let damping = "scenario.friction={damping = 5.0}";
    let told = "scenario.model_error={informed = true}";
    let model = common::model();
    for plant in [PlantKind::Mujoco, PlantKind::Analytic] {
        let reference = rms_after(&built, &[], plant);
        let informed = rms_after(&model, &[payload, damping, told], plant);
        let unknown = rms_after(&model, &[payload, damping], plant);
        // Told the truth, the scenarios run is the built-in model's run to numerical precision
        // (its error is the floor of the zero-order hold of τ over the 1 ms step).
        assert!(
            (informed - reference).abs() <= 1e-6 * reference,
            "{plant:?}: told the truth {informed} rad vs the built-in model {reference} rad"
        );
        assert!(
            unknown > 10.0 * reference,
            "{plant:?}: not told, {unknown} rad vs {reference} rad"
        );
    }
    // Coulomb friction, which the analytic model cannot know: even told the rest, the error
    // stays well above the floor, bounded by the outer loop.
    let nominal = rms_after(&model, &[], PlantKind::Mujoco);
    let coulomb = rms_after(
        &model,
        &["scenario.friction={frictionloss_nm = 5.0}", told],
        PlantKind::Mujoco,
    );
    assert!(coulomb > 10.0 * nominal, "{coulomb} vs {nominal}");
    assert!(coulomb < 0.05, "{coulomb}");
}

#[test]
fn the_analytic_plant_refuses_coulomb_friction_by_name() {
    let (config, _) = Config::load_for_model(
        &common::model(),
        None,
        &["scenario.friction.frictionloss_nm=1".into()],
    )
    .unwrap();
    let err = Setup::new(&common::model(), &config, PlantKind::Analytic).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("scenario.friction") && msg.contains("Coulomb"),
        "{msg}"
    );
    assert!(Setup::new(&common::model(), &config, PlantKind::Mujoco).is_ok());
}

#[test]
fn the_log_keeps_true_and_measured_state_and_the_metrics_read_the_true_error() {
    // 1.5 s: half a second after the 1 s transient, so that every "after" metric exists.
    let dir = tempfile::tempdir().unwrap();
    let out = common::run_into(
        dir.path(),
        &["--no-plots", "--duration", "1.5", "--no-baseline"],
        &[
            "scenario.sensor_noise.q_std_rad=0.01",
            "scenario.actuator.torque_limit_nm=30",
            "log.seconds=true",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let (header, rows) = common::read_csv(&dir.path().join("out/trajectory.csv"));
    let base = smfel::log::columns(2, &["tau_c", "tau_n"]);
    assert_eq!(
        header[..base.len()],
        base[..],
        "the existing columns, in place"
    );
    assert_eq!(
        header[base.len()..],
        ["q_meas1", "q_meas2", "dq_meas1", "dq_meas2"]
    );
    assert_eq!(rows.len(), 1500, "every step logged");
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut seen_noise = 0.0f64;
    for row in &rows {
        // e is the true error; what the controller saw differs by the noise.
        assert_eq!(row[at("e1")], row[at("q_des1")] - row[at("q1")]);
        seen_noise = seen_noise.max((row[at("q_meas1")] - row[at("q1")]).abs());
        assert!(row[at("tau1")].abs() <= 30.0 && row[at("tau2")].abs() <= 30.0);
    }
    assert!(seen_noise > 0.01, "{seen_noise}");
    // The metrics after the transient and of the end window, and seconds.csv's second 1,
    // are those of the true error q_des − q (the e columns), not of the measured one.
    let summary = common::summary(&dir.path().join("out"));
    let seconds = smfel::log::seconds::read_seconds(&dir.path().join("out/seconds.csv")).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    for j in 1..=2 {
        let m = &summary["metrics"][j - 1];
        let metric = |key: &str| m[key].as_f64().unwrap();
        let (e, q_des, q_meas) = (
            at(&format!("e{j}")),
            at(&format!("q_des{j}")),
            at(&format!("q_meas{j}")),
        );
        let after = || rows.iter().filter(|r| r[0] >= 1.0 - 1e-12);
        let rms_true = common::rms(after().map(|r| r[e]));
        let max_true = after().map(|r| r[e].abs()).fold(0.0, f64::max);
        let rms_seen = common::rms(after().map(|r| r[q_des] - r[q_meas]));
        // (The arm at its 30 N m limit lags far behind; the noise still moves the RMS by
        // far more than the tolerance below.)
        assert!(
            (rms_seen - rms_true).abs() > 1e-4 * rms_true,
            "joint {j}: {rms_seen} vs {rms_true}"
        );
        let rms = metric("rms_e_after_rad");
        assert!(close(rms, rms_true), "joint {j}: {rms} vs {rms_true}");
        let max = metric("max_abs_e_after_rad");
        assert!(close(max, max_true), "joint {j}: {max} vs {max_true}");
        // The end window: the last 10 % of the run, 150 steps from 1.35 s.
        let end = common::rms(rows[1350..].iter().map(|r| r[e]));
        let got = metric("rms_e_end_rad");
        assert!(close(got, end), "joint {j}: end window {got} vs {end}");
        let second = seconds
            .iter()
            .find(|r| r.joint == j && (r.t_s - 1.0).abs() < 1e-9)
            .unwrap();
        let want = common::rms(rows[1000..].iter().map(|r| r[e]));
        assert!(
            close(second.rms_e_rad, want),
            "joint {j}: seconds.csv {} vs {want}",
            second.rms_e_rad
        );
        assert!(close(second.max_abs_e_rad, max_true));
    }
    let s = &summary["scenarios"];
    assert_eq!(s["active"], serde_json::json!(["sensor_noise", "actuator"]));
    let share = s["saturation_share"].as_array().unwrap();
    assert_eq!(share.len(), 2);
    assert!(share
        .iter()
        .all(|v| (0.0..=1.0).contains(&v.as_f64().unwrap())));
    assert!(share[0].as_f64().unwrap() > 0.0);
    assert_eq!(
        summary["config"]["scenario"]["actuator"]["torque_limit_nm"],
        30.0
    );
    // Without a scenario, no key.
    let plain = tempfile::tempdir().unwrap();
    let out = common::run_into(plain.path(), &["--no-plots", "--duration", "0.1"], &[]);
    assert_eq!(out.status.code(), Some(0));
    let summary = common::summary(&plain.path().join("out"));
    assert!(summary.get("scenarios").is_none());
    assert!(summary["config"].get("scenario").is_none());
}

#[test]
fn a_sweep_over_a_scenario_key_runs_one_point_per_value() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("sweep");
    let out = common::run(&[
        "sweep",
        "--param",
        "scenario.payload.mass_kg",
        "--values",
        "0,4",
        "--set",
        "sim.controller=\"computed_torque\"",
        "--duration",
        "1.5",
        "--no-baseline",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let rms = |v: &str| {
        let s = common::summary(&out_dir.join(format!("scenario.payload.mass_kg={v}")));
        s["metrics"][1]["rms_e_after_rad"].as_f64().unwrap()
    };
    // The unknown 4 kg payload costs computed torque accuracy; 0 kg is the nominal run.
    assert!(rms("4") > 10.0 * rms("0"), "{} vs {}", rms("4"), rms("0"));
}

#[test]
fn sensor_noise_is_the_same_for_the_same_seed_and_differs_for_another() {
    let measured = |seed: u64| {
        let dir = tempfile::tempdir().unwrap();
        let out = common::run_into(
            dir.path(),
            &["--no-plots", "--duration", "0.2", "--no-baseline"],
            &[&format!("scenario.sensor_noise.seed={seed}")],
        );
        assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
        let (header, rows) = common::read_csv(&dir.path().join("out/trajectory.csv"));
        let k = header.iter().position(|h| h == "q_meas1").unwrap();
        rows.iter().map(|r| r[k]).collect::<Vec<f64>>()
    };
    let (a, b, c) = (measured(1), measured(1), measured(2));
    assert_eq!(a, b, "one seed, one noise");
    assert!(a.iter().zip(&c).filter(|(x, y)| x != y).count() > a.len() / 2);
}

#[test]
fn friction_loss_alone_acts_in_a_run_although_the_model_itself_needs_no_solver() {
    // The paper arm has no constraint, so a run turns MuJoCo's constraint solver off; friction
    // loss from the scenario is a constraint and must keep it on.
    let rms = |sets: &[&str]| {
        let dir = tempfile::tempdir().unwrap();
        let mut all = vec!["sim.controller=\"pd\""];
        all.extend_from_slice(sets);
        let out = common::run_into(
            dir.path(),
            &["--no-plots", "--duration", "1.5", "--no-baseline"],
            &all,
        );
        assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
        common::summary(&dir.path().join("out"))["metrics"][0]["rms_e_after_rad"]
            .as_f64()
            .unwrap()
    };
    let plain = rms(&[]);
    let with = rms(&["scenario.friction={damping = 0.0, frictionloss_nm = 20.0}"]);
    assert!(
        (with - plain).abs() > 1e-3 * plain,
        "friction loss changed nothing: {plain} vs {with}"
    );
}

#[test]
fn computed_torque_told_of_a_payload_arriving_mid_run_takes_it_on_at_its_time() {
    let rms = |sets: &[&str]| {
        let dir = tempfile::tempdir().unwrap();
        let mut all = vec![
            "sim.controller=\"computed_torque\"",
            "metrics.transient_s=2.0",
        ];
        all.extend_from_slice(sets);
        let out = common::run_into(dir.path(), &["--no-plots", "--no-baseline"], &all);
        assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
        let s = common::summary(&dir.path().join("out"));
        (0..2)
            .map(|j| s["metrics"][j]["rms_e_after_rad"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    let payload = "scenario.payload={mass_kg = 4.0, at_s = 2.0}";
    let nominal = rms(&[]);
    let blind = rms(&[payload]);
    let told = rms(&[payload, "scenario.model_error={informed = true}"]);
    // From 2 s on: told, it tracks as without the payload (the heavier arm changes only the
    // zero-order-hold error); not told, about a hundred times worse.
    assert!(told < 2.0 * nominal, "told {told} vs nominal {nominal}");
    assert!(blind > 50.0 * told, "blind {blind} vs told {told}");
}
