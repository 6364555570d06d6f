//! Cost of one control step next to `mj_step` itself, on each shipped arm.
//!
//! `cargo bench --bench step` times, in one run on one machine, per model:
//! * `mj_step`: one MuJoCo RK4 step of the arm (the floor: the physics itself);
//! * `controller`: the paper's PD + one network per joint, forward pass + learning law (10);
//! * `loop_step_x2000`: 2000 whole control steps of `sim::run`, i.e. controller, plant step,
//!   CSV row (to /dev/null) and streaming metrics;
//! * `loop_step_x2000_log_every_10`: the same with every 10th CSV row (`log.every = 10`).
//!
//! `smfel bench` measures the same parts (and more) in one process with interleaved
//! repetitions, and writes a table and `bench.json`.
//!
//! Compare them as ratios; absolute times on a shared machine mean little.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use smfel::config::Config;
use smfel::control::{ControlInput, ControlOutput, Controller};
use smfel::experiment::{AnyController, PlantKind, Setup};
use smfel::log::{CsvLog, LogFile, Metrics};
use smfel::plant::Plant;
use smfel::sim;
use smfel::trajectory::Reference;

const MODELS: [&str; 3] = ["two_link", "three_link", "puma560"];

fn bench(c: &mut Criterion) {
    for name in MODELS {
        let model = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("models/{name}.xml"));
        let (config, _) = Config::load_for_model(&model, None, &[]).unwrap();
        let mut setup = Setup::new(&model, &config, PlantKind::Mujoco).unwrap();
        let dof = setup.robot.dof();
        let reference = setup.bound.reference.clone();
        let q0 = reference.start();
        let zeros = vec![0.0; dof];
        let mut group = c.benchmark_group(name);

        let plant = &mut setup.plant;
        plant.reset(q0.as_slice(), &zeros);
        let hold: Vec<f64> = (0..dof).map(|j| if j == 0 { 5.0 } else { 1.0 }).collect();
        plant.set_torque(&hold);
        group.bench_function("mj_step", |b| {
            b.iter(|| {
                plant.step().unwrap();
                if plant.time_s() > 2.0 {
                    plant.reset(q0.as_slice(), &zeros);
                    plant.set_torque(&hold);
                }
            })
        });

        let controller = &mut setup.controller;
        let mut input = ControlInput::new(dof, config.sim.dt_s);
        let mut out = ControlOutput::for_controller(controller);
        let mut t = 0.0;
        group.bench_function("controller", |b| {
            b.iter(|| {
                t += 1e-3;
                reference.sample(
                    t,
                    input.q_des.as_mut_slice(),
                    input.dq_des.as_mut_slice(),
                    input.ddq_des.as_mut_slice(),
                );
                input.t_s = t;
                input.q.copy_from(&input.q_des);
                input.q[0] += 1e-3;
                input.dq.copy_from(&input.dq_des);
                input.update_errors();
                controller.update(black_box(&input), &mut out);
                black_box(&out);
            })
        });

        let mut params = setup.params.clone();
        params.steps = 2000;
        let stop = AtomicBool::new(false);
        let channels = setup.controller.channels();
        let metrics_params = setup.metrics(&config).params().clone();
        let tau_c = ControlOutput::for_controller(&setup.controller).channel_index("tau_c");
        let mut csv = CsvLog::create(Path::new("/dev/null"), dof, channels).unwrap();
        let plant = &mut setup.plant;
        group.bench_function("loop_step_x2000", |b| {
            b.iter(|| {
                // As a run does: a fresh controller (initial weights) and metrics, the plant
                // reset to the start of the reference; the model is loaded once, outside.
                let mut controller =
                    AnyController::from_config(&config, &setup.bound, &setup.model).unwrap();
                let mut metrics = Metrics::new(metrics_params.clone(), dof, &params, tau_c);
                plant.reset(q0.as_slice(), &zeros);
                sim::run(
                    plant,
                    &mut controller,
                    &reference,
                    &mut (),
                    &params,
                    &mut (&mut csv, &mut metrics),
                    &stop,
                )
                .unwrap()
            })
        });
        let mut decimated = smfel::log::Every::new(
            CsvLog::create(Path::new("/dev/null"), dof, channels).unwrap(),
            10,
        );
        group.bench_function("loop_step_x2000_log_every_10", |b| {
            b.iter(|| {
                let mut controller =
                    AnyController::from_config(&config, &setup.bound, &setup.model).unwrap();
                let mut metrics = Metrics::new(metrics_params.clone(), dof, &params, tau_c);
                plant.reset(q0.as_slice(), &zeros);
                sim::run(
                    plant,
                    &mut controller,
                    &reference,
                    &mut (),
                    &params,
                    &mut (&mut decimated, &mut metrics),
                    &stop,
                )
                .unwrap()
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
