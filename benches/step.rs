//! Cost of one control step next to `mj_step` itself.
//!
//! `cargo bench --bench step` times, in one run on one machine:
//! * `mj_step`: one MuJoCo RK4 step of the arm (the floor: the physics itself);
//! * `controller`: the paper's PD + 2 networks forward pass + learning law (10);
//! * `loop_step`: a whole control step of `sim::run`, i.e. controller, plant step, CSV row
//!   (to /dev/null) and streaming metrics.
//!
//! Compare the three as ratios; absolute times on a shared machine mean little.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector2;
use smfel::config::Config;
use smfel::control::{ControlInput, Controller};
use smfel::experiment::AnyController;
use smfel::mujoco::Model;
use smfel::plant::{MujocoPlant, Plant};
use smfel::record::{CsvRecorder, Metrics};
use smfel::sim::{self, SimParams};
use smfel::trajectory::Reference;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");

fn bench(c: &mut Criterion) {
    let config = Config::default_preset();
    let reference = config.trajectory;
    let q0 = reference.sample(0.0).q;
    let mut group = c.benchmark_group("per_step");

    let model = Arc::new(Model::from_xml(MODEL).unwrap());
    let mut plant = MujocoPlant::new(Arc::clone(&model)).unwrap();
    plant.reset(&q0, &Vector2::zeros());
    group.bench_function("mj_step", |b| {
        b.iter(|| {
            plant.step(black_box(&Vector2::new(40.0, 10.0))).unwrap();
            if plant.time_s() > 2.0 {
                plant.reset(&q0, &Vector2::zeros());
            }
        })
    });

    let mut controller = AnyController::from_config(&config, &model).unwrap();
    let mut t = 0.0;
    group.bench_function("controller", |b| {
        b.iter(|| {
            t += 1e-3;
            let r = reference.sample(t);
            let input = ControlInput {
                t_s: t,
                q: r.q + Vector2::new(1e-3, -2e-3),
                dq: r.dq,
                q_des: r.q,
                dq_des: r.dq,
                ddq_des: r.ddq,
            };
            black_box(controller.update(black_box(&input)))
        })
    });

    let steps = 2000;
    let params = SimParams {
        dt_s: config.sim.dt_s,
        steps,
        max_abs_dq_rad_s: config.sim.max_abs_dq_rad_s,
        lambda: Vector2::new(10.0, 10.0),
    };
    let stop = AtomicBool::new(false);
    let mut csv = CsvRecorder::create(std::path::Path::new("/dev/null")).unwrap();
    group.bench_function("loop_step_x2000", |b| {
        b.iter(|| {
            let mut controller = AnyController::from_config(&config, &model).unwrap();
            let mut metrics = Metrics::new(&config, steps);
            plant.reset(&q0, &Vector2::zeros());
            sim::run(
                &mut plant,
                &mut controller,
                &reference,
                &params,
                &mut (&mut csv, &mut metrics),
                &stop,
            )
            .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
