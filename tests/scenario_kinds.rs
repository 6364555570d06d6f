//! The four registered scenario kinds of `src/config/scenarios/` (issue 20): torque response,
//! torque noise, random pulses and plant parameter error. Each one's effect is replayed against
//! a formula of its own (the log's applied torque, the generator's draws, the engine's
//! external torque and masses, one RK4 step of the scaled analytic model), and each one at
//! its neutral value (k = 1, σ = 0, rate 0) leaves the run byte for byte as without it.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use smfel::compare;
use smfel::config::scenarios::parameter_error::ParameterError;
use smfel::config::scenarios::pulses::{Pulse, PulseTrain, Pulses, PulsesConfig, Span};
use smfel::config::scenarios::torque_noise::TorqueNoise;
use smfel::dynamics::chain::Chain;
use smfel::dynamics::{Dynamics, Rk4};
use smfel::experiment::{self, PlantKind, RunOptions};
use smfel::mujoco::Model;
use smfel::plant::mujoco::MujocoPlant;
use smfel::robot::Robot;
use smfel::scenario::{gaussian, Disturbance, DisturbanceKind, Scenario, ScenarioSet};

mod common;
use common::{key_of, load, model};

/// PD alone on the MuJoCo plant for `duration_s`, no baseline run.
fn run(dir: &Path, name: &str, duration_s: f64, sets: &[&str]) -> experiment::RunReport {
    let mut all: Vec<String> = vec![
        "sim.controller=pd".into(),
        "sim.baseline=false".into(),
        format!("sim.duration_s={duration_s}"),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let mut opts = RunOptions::for_model(model(), None, &all, dir.join(name)).unwrap();
    opts.plant = PlantKind::Mujoco;
    experiment::run(&opts, &AtomicBool::new(false), &mut ()).unwrap()
}

fn trajectory_bytes(r: &experiment::RunReport) -> Vec<u8> {
    std::fs::read(r.out_dir.join(experiment::TRAJECTORY_CSV)).unwrap()
}

/// trajectory.csv as columns by name.
struct Log {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Log {
    fn read(r: &experiment::RunReport) -> Log {
        let mut reader =
            csv::Reader::from_path(r.out_dir.join(experiment::TRAJECTORY_CSV)).unwrap();
        let header = reader.headers().unwrap().iter().map(String::from).collect();
        let rows = reader
            .records()
            .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        Log { header, rows }
    }
    fn col(&self, name: &str) -> Vec<f64> {
        let c = self.header.iter().position(|h| h == name).unwrap();
        self.rows.iter().map(|r| r[c]).collect()
    }
}

#[test]
fn the_tables_are_checked_by_key_and_named_in_the_summary() {
    for (set, key) in [
        (
            "scenario.torque_response.factor=-1",
            "scenario.torque_response.factor",
        ),
        (
            "scenario.torque_response.factor=[1, nan]",
            "scenario.torque_response.factor[1]",
        ),
        (
            "scenario.torque_noise.sigma_nm=-0.5",
            "scenario.torque_noise.sigma_nm",
        ),
        (
            "scenario.torque_noise.seed=-1",
            "scenario.torque_noise.seed",
        ),
        ("scenario.pulses.rate_hz=-1", "scenario.pulses.rate_hz"),
        ("scenario.pulses.rate_hz=1e9", "scenario.pulses.rate_hz"),
        ("scenario.pulses.width_s=0", "scenario.pulses.width_s"),
        (
            "scenario.pulses.width_s=[0.1, 0.05]",
            "scenario.pulses.width_s",
        ),
        (
            "scenario.pulses.amplitude_nm=[-1, 2]",
            "scenario.pulses.amplitude_nm[0]",
        ),
        ("scenario.pulses.wdth_s=1", "scenario.pulses.wdth_s"),
        (
            "scenario.parameter_error.mass_scale=0",
            "scenario.parameter_error.mass_scale",
        ),
        (
            "scenario.parameter_error.mass_scale=[1, 1000]",
            "scenario.parameter_error.mass_scale[1]",
        ),
    ] {
        assert_eq!(key_of(load(&[set]).unwrap_err()), key, "{set}");
    }
    // Integers where numbers are expected, a range where a span is.
    let c = load(&[
        "scenario.pulses.amplitude_nm=10",
        "scenario.pulses.width_s=[0.01, 0.05]",
        "scenario.torque_response.factor=[1, 2]",
    ])
    .unwrap();
    assert_eq!(c.scenario.active(), ["pulses", "torque_response"]);
    let echoed = toml::to_string(&c).unwrap();
    assert!(
        echoed.contains("width_s = [0.01, 0.05]") && echoed.contains("amplitude_nm = 10.0"),
        "{echoed}"
    );
    // The arm's joint count, at bind.
    let mut opts = RunOptions::for_model(model(), None, &[], "unused").unwrap();
    opts.config = load(&["scenario.parameter_error.mass_scale=[1, 2, 3]"]).unwrap();
    let err = experiment::Setup::new(&model(), &opts.config, PlantKind::Mujoco).unwrap_err();
    assert!(
        err.to_string()
            .contains("scenario.parameter_error.mass_scale"),
        "{err}"
    );
}

#[test]
fn none_of_them_is_in_the_default_study_but_a_study_file_may_give_them() {
    let kinds = compare::kinds();
    for name in [
        "torque_response",
        "torque_noise",
        "pulses",
        "parameter_error",
    ] {
        assert!(!kinds.contains(&name), "{name} in the default study");
        // `--scenarios NAME` takes kinds with a default magnitude only.
        let c = load(&[]).unwrap();
        let err = compare::scenarios_by_name(&model(), &c, &[name.to_string()]).unwrap_err();
        assert!(err.to_string().contains("unknown scenario kind"), "{err}");
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("study.toml");
    std::fs::write(
        &path,
        "[[scenario]]\nname = \"rough\"\ntorque_noise = { sigma_nm = 2 }\n\
         pulses = { rate_hz = 3 }\nparameter_error = { mass_scale = 1.2 }\n\
         torque_response = { factor = 0.9 }\n",
    )
    .unwrap();
    let c = load(&[]).unwrap();
    let fallback = compare::Study {
        controllers: compare::controllers(),
        scenarios: Vec::new(),
        seeds: vec![1],
        sets: Vec::new(),
    };
    let study = compare::read_study(&path, &model(), &c, fallback).unwrap();
    let s = &study.scenarios[0].scenario;
    assert_eq!(
        s.active(),
        [
            "parameter_error",
            "pulses",
            "torque_noise",
            "torque_response"
        ]
    );
    // The stored tables carry their `seed` key, which the study sets to each cell's seed.
    let echoed = toml::to_string(s).unwrap();
    assert_eq!(echoed.matches("seed = 1").count(), 2, "{echoed}");
}

#[test]
fn torque_response_multiplies_the_applied_torque_and_is_nothing_at_one() {
    let dir = tempfile::tempdir().unwrap();
    let k = [0.75, 1.25];
    let scaled = run(
        dir.path(),
        "scaled",
        0.4,
        &["scenario.torque_response.factor=[0.75, 1.25]"],
    );
    let log = Log::read(&scaled);
    for (j, k) in k.iter().enumerate() {
        // PD alone: tau_c is the command; tau, what the motors apply (no ctrlrange here).
        let command = log.col(&format!("tau_c{}", j + 1));
        let applied = log.col(&format!("tau{}", j + 1));
        let mut worst = 0.0_f64;
        for (c, a) in command.iter().zip(&applied) {
            worst = worst.max((a - k * c).abs() / (1.0 + c.abs()));
        }
        assert!(worst < 1e-12, "joint {}: {worst:e}", j + 1);
        assert!(command.iter().any(|c| c.abs() > 1.0), "a torque to scale");
    }
    assert_eq!(
        scaled.summary.scenarios.as_ref().unwrap().active,
        ["torque_response"]
    );
    let none = run(dir.path(), "none", 0.4, &[]);
    let unit = run(
        dir.path(),
        "unit",
        0.4,
        &["scenario.torque_response.factor=1"],
    );
    assert!(trajectory_bytes(&unit) == trajectory_bytes(&none));
    assert!(trajectory_bytes(&scaled) != trajectory_bytes(&none));
}

#[test]
fn torque_noise_has_its_mean_and_deviation_and_is_replayable_per_seed() {
    let n = 100_000;
    let sigma = [2.0, 0.5];
    let draw = |seed: u64| {
        let mut noise = TorqueNoise::new(sigma.to_vec(), seed);
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let mut tau = [0.0, 0.0];
            noise.command(k as f64 * 1e-3, &mut tau);
            out.push(tau);
        }
        out
    };
    let a = draw(7);
    for (j, s) in sigma.iter().enumerate() {
        let mean = a.iter().map(|t| t[j]).sum::<f64>() / n as f64;
        let var = a.iter().map(|t| (t[j] - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // 5 standard errors: the mean's σ/√n, the deviation's about σ/√(2n).
        assert!(
            mean.abs() < 5.0 * s / (n as f64).sqrt(),
            "joint {j}: {mean}"
        );
        let sd = var.sqrt();
        assert!(
            (sd - s).abs() < 5.0 * s / (2.0 * n as f64).sqrt(),
            "joint {j}: {sd}"
        );
    }
    let corr = a.iter().map(|t| t[0] * t[1]).sum::<f64>() / n as f64 / (sigma[0] * sigma[1]);
    assert!(
        corr.abs() < 5.0 / (n as f64).sqrt(),
        "joints correlated: {corr}"
    );
    assert!(draw(7) == a, "the same seed, the same noise");
    assert!(draw(8)[..100] != a[..100], "another seed, another noise");

    // In a run: applied = command + σ_j n, the draws replayed from the generator.
    let dir = tempfile::tempdir().unwrap();
    let noisy = run(
        dir.path(),
        "noisy",
        0.3,
        &[
            "scenario.torque_noise.sigma_nm=[2, 0.5]",
            "scenario.torque_noise.seed=5",
        ],
    );
    let log = Log::read(&noisy);
    // ChaCha8 of the seed on stream 2, apart from the sensor noise's (0) and the
    // disturbance's (1).
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    rng.set_stream(2);
    let (c1, c2) = (log.col("tau_c1"), log.col("tau_c2"));
    let (a1, a2) = (log.col("tau1"), log.col("tau2"));
    for k in 0..c1.len() {
        let n1 = gaussian(&mut rng);
        let n2 = gaussian(&mut rng);
        assert!((a1[k] - c1[k] - 2.0 * n1).abs() < 1e-9, "row {k}");
        assert!((a2[k] - c2[k] - 0.5 * n2).abs() < 1e-9, "row {k}");
    }
    let again = run(
        dir.path(),
        "again",
        0.3,
        &[
            "scenario.torque_noise.sigma_nm=[2, 0.5]",
            "scenario.torque_noise.seed=5",
        ],
    );
    assert!(trajectory_bytes(&again) == trajectory_bytes(&noisy));
    let none = run(dir.path(), "none", 0.3, &[]);
    let silent = run(
        dir.path(),
        "silent",
        0.3,
        &["scenario.torque_noise.sigma_nm=0"],
    );
    assert!(trajectory_bytes(&silent) == trajectory_bytes(&none));
}

fn pulses_config(rate_hz: f64, seed: u64) -> PulsesConfig {
    PulsesConfig {
        rate_hz,
        width_s: Span::Range([0.02, 0.08]),
        amplitude_nm: Span::Range([5.0, 15.0]),
        seed,
    }
}

#[test]
fn the_pulse_train_is_a_seeded_poisson_process() {
    let horizon_s = 2000.0;
    let rate = 5.0;
    let train: Vec<Pulse> = PulseTrain::new(&pulses_config(rate, 3), 2)
        .take_while(|p| p.start_s < horizon_s)
        .collect();
    let n = train.len() as f64;
    let expected = rate * horizon_s;
    // Poisson: σ = √(λT).
    assert!((n - expected).abs() < 5.0 * expected.sqrt(), "{n} pulses");
    let share = |f: &dyn Fn(&Pulse) -> bool| train.iter().filter(|p| f(p)).count() as f64 / n;
    let bound = 5.0 * (0.25 / n).sqrt();
    assert!((share(&|p| p.joint == 0) - 0.5).abs() < bound, "joints");
    assert!((share(&|p| p.torque_nm > 0.0) - 0.5).abs() < bound, "signs");
    // Exponential gaps: their coefficient of variation is 1.
    let gaps: Vec<f64> = train
        .windows(2)
        .map(|w| w[1].start_s - w[0].start_s)
        .collect();
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let sd = (gaps.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / gaps.len() as f64).sqrt();
    assert!(
        (mean * rate - 1.0).abs() < 5.0 / n.sqrt(),
        "mean gap {mean}"
    );
    assert!((sd / mean - 1.0).abs() < 0.05, "gaps' cv {}", sd / mean);
    assert!(train
        .iter()
        .all(|p| (0.02..=0.08).contains(&p.width_s) && (5.0..=15.0).contains(&p.torque_nm.abs())));
    let width_mean = train.iter().map(|p| p.width_s).sum::<f64>() / n;
    assert!((width_mean - 0.05).abs() < 5.0 * 0.06 / 12f64.sqrt() / n.sqrt());
    let again: Vec<Pulse> = PulseTrain::new(&pulses_config(rate, 3), 2)
        .take(train.len())
        .collect();
    assert!(again == train, "replayable");
    let other: Vec<Pulse> = PulseTrain::new(&pulses_config(rate, 4), 2)
        .take(10)
        .collect();
    assert!(other[..] != train[..10], "another seed");
    assert_eq!(PulseTrain::new(&pulses_config(0.0, 3), 2).next(), None);
}

#[test]
fn pulses_add_to_the_disturbances_external_torque_at_their_seeded_times() {
    let dt = 1e-3;
    let steps = 3000;
    let config = pulses_config(4.0, 11);
    let train: Vec<Pulse> = PulseTrain::new(&config, 2)
        .take_while(|p| p.start_s < steps as f64 * dt)
        .collect();
    assert!(train.len() > 4, "{} pulses", train.len());
    let mut set = ScenarioSet {
        disturbance: Some(Disturbance::new(
            DisturbanceKind::Step,
            vec![3.0, -2.0],
            1.0,
            Some(0.7),
            1.0,
            1,
        )),
        ..ScenarioSet::default()
    };
    set.registered.push(Box::new(Pulses::new(&config, 2)));
    let mut plant = MujocoPlant::from_xml(model()).unwrap();
    let mut seen_on = 0;
    for k in 0..steps {
        let t = k as f64 * dt;
        set.before_step(t, &mut plant).unwrap();
        let step = if (1.0 - 1e-9..1.7 - 1e-9).contains(&t) {
            [3.0, -2.0]
        } else {
            [0.0, 0.0]
        };
        let mut expected = step;
        for p in train.iter().filter(|p| p.on_at(t)) {
            expected[p.joint] += p.torque_nm;
            seen_on += 1;
        }
        let got = plant.data().qfrc_applied();
        for j in 0..2 {
            assert!(
                (got[j] - expected[j]).abs() < 1e-12,
                "t = {t}: joint {}: {} vs {}",
                j + 1,
                got[j],
                expected[j]
            );
        }
    }
    assert!(seen_on > 100, "pulses on in {seen_on} steps");
}

#[test]
fn pulses_change_the_run_from_their_first_start_and_nothing_at_rate_zero() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "scenario.pulses.rate_hz=4",
        "scenario.pulses.amplitude_nm=20",
        "scenario.pulses.seed=2",
    ];
    let pulsed = run(dir.path(), "pulsed", 0.8, &sets);
    let none = run(dir.path(), "none", 0.8, &[]);
    let config = PulsesConfig {
        rate_hz: 4.0,
        amplitude_nm: Span::One(20.0),
        seed: 2,
        ..PulsesConfig::default()
    };
    let first = PulseTrain::new(&config, 2).next().unwrap();
    assert!(first.start_s < 0.7, "first pulse at {}", first.start_s);
    let (p, n) = (Log::read(&pulsed), Log::read(&none));
    let t = n.col("t");
    // The first control step it is on: the state of that row is still the same, the next
    // differs.
    let on = t.iter().position(|&t| first.on_at(t)).unwrap();
    let dq = format!("dq{}", first.joint + 1);
    let (dp, dn) = (p.col(&dq), n.col(&dq));
    assert!(
        p.rows[..=on] == n.rows[..=on],
        "before the pulse, row {on} at t = {}",
        t[on]
    );
    assert!((dp[on + 1] - dn[on + 1]).abs() > 1e-6, "after the pulse");
    let zero = run(dir.path(), "zero", 0.8, &["scenario.pulses.rate_hz=0"]);
    assert!(trajectory_bytes(&zero) == trajectory_bytes(&none));
}

#[test]
fn parameter_error_scales_the_engines_masses_and_inertias() {
    let k = [0.75, 1.25];
    let mut plant = MujocoPlant::from_xml(model()).unwrap();
    let robot = Robot::from_model(&Model::from_xml(model()).unwrap()).unwrap();
    let before_mass = plant.model().body_mass().to_vec();
    let before_inertia = plant.model().body_inertia().to_vec();
    let mut hook = ParameterError::new(&robot, &k).unwrap();
    hook.before_step(0.0, &mut plant).unwrap();
    hook.before_step(0.001, &mut plant).unwrap();
    assert!(hook.applied());
    let (mass, inertia) = (plant.model().body_mass(), plant.model().body_inertia());
    for (j, joint) in robot.joints.iter().enumerate() {
        let id = robot.bodies[joint.body].id;
        let rel = (mass[id] - k[j] * before_mass[id]).abs() / before_mass[id];
        assert!(
            rel < 1e-14,
            "body {id} mass: {} vs {}",
            mass[id],
            before_mass[id]
        );
        for a in 0..3 {
            assert_eq!(inertia[id][a], k[j] * before_inertia[id][a], "body {id}");
        }
    }
    // Once only: the second step changed nothing more (checked above); the world body
    // untouched.
    assert_eq!(mass[0], before_mass[0]);

    // `check`-style: MuJoCo's inverse dynamics of the scaled model = the analytic model
    // with every link scaled, and not the unscaled one.
    let mut scaled = Chain::new(&robot);
    for (j, k) in k.iter().enumerate() {
        scaled.scale_link(j, *k);
    }
    let mut nominal = Chain::new(&robot);
    let states = [
        ([0.3, -0.8], [1.0, -2.0], [3.0, 5.0]),
        ([-1.2, 0.4], [-0.5, 0.7], [-4.0, 2.0]),
    ];
    for (q, dq, ddq) in states {
        let data = plant.data_mut();
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(&dq);
        data.qacc_mut().copy_from_slice(&ddq);
        data.inverse().unwrap();
        let engine = data.qfrc_inverse().to_vec();
        let (mut want, mut old) = ([0.0; 2], [0.0; 2]);
        scaled.inverse(&q, &dq, &ddq, &mut want);
        nominal.inverse(&q, &dq, &ddq, &mut old);
        for j in 0..2 {
            assert!(
                (engine[j] - want[j]).abs() < 1e-9 * (1.0 + want[j].abs()),
                "joint {}: {} vs {}",
                j + 1,
                engine[j],
                want[j]
            );
            assert!((engine[j] - old[j]).abs() > 1e-3, "joint {}", j + 1);
        }
    }
}

/// The largest error of one RK4 step of `dynamics` from each row of the log to the next.
fn one_step_error(log: &Log, dynamics: &mut Chain, dt: f64) -> f64 {
    let cols = |p: &str| [log.col(&format!("{p}1")), log.col(&format!("{p}2"))];
    let (q, dq, tau) = (cols("q"), cols("dq"), cols("tau"));
    let mut rk4 = Rk4::new(2);
    let mut worst = 0.0_f64;
    for k in 0..q[0].len() - 1 {
        let mut qk = [q[0][k], q[1][k]];
        let mut dqk = [dq[0][k], dq[1][k]];
        rk4.step(dynamics, &mut qk, &mut dqk, &[tau[0][k], tau[1][k]], dt);
        for j in 0..2 {
            worst = worst.max((dqk[j] - dq[j][k + 1]).abs());
        }
    }
    worst
}

#[test]
fn a_run_with_parameter_error_follows_the_scaled_model_and_is_nothing_at_one() {
    let dir = tempfile::tempdir().unwrap();
    let heavy = run(
        dir.path(),
        "heavy",
        0.4,
        &["scenario.parameter_error.mass_scale=[1.25, 0.8]"],
    );
    let robot = Robot::from_model(&Model::from_xml(model()).unwrap()).unwrap();
    assert_eq!(robot.timestep_s, 1e-3, "one physics step per control step");
    let mut scaled = Chain::new(&robot);
    scaled.scale_link(0, 1.25);
    scaled.scale_link(1, 0.8);
    let mut nominal = Chain::new(&robot);
    let log = Log::read(&heavy);
    let (on_scaled, on_nominal) = (
        one_step_error(&log, &mut scaled, 1e-3),
        one_step_error(&log, &mut nominal, 1e-3),
    );
    assert!(on_scaled < 1e-12, "scaled model: {on_scaled:e} rad/s");
    assert!(
        on_nominal > 1e3 * on_scaled.max(1e-12),
        "nominal model: {on_nominal:e} rad/s"
    );
    let none = run(dir.path(), "none", 0.4, &[]);
    let unit = run(
        dir.path(),
        "unit",
        0.4,
        &["scenario.parameter_error.mass_scale=1"],
    );
    assert!(trajectory_bytes(&unit) == trajectory_bytes(&none));
    assert!(trajectory_bytes(&heavy) != trajectory_bytes(&none));
}
