//! The per-step path allocates nothing: controller, plant step, CSV row and metrics.
//!
//! `allocation-counter` replaces this test binary's global allocator and counts the allocations
//! made while the loop runs. One-time set-up (buffers, reserved metric windows) happens before.

use std::sync::atomic::AtomicBool;

use nalgebra::Vector2;
use smfel::config::Config;
use smfel::experiment::AnyController;
use smfel::mujoco::Model;
use smfel::plant::{AnalyticPlant, MujocoPlant, Plant};
use smfel::record::{CsvRecorder, Metrics};
use smfel::sim::{self, SimParams, Status};
use smfel::trajectory::Reference;

fn count_allocations(f: impl FnOnce()) -> u64 {
    allocation_counter::measure(f).count_total
}

fn measure(plant: &mut impl Plant, model: &Model, steps: u64) -> u64 {
    let config = Config::default_preset();
    let mut controller = AnyController::from_config(&config, model).unwrap();
    let reference = config.trajectory;
    plant.reset(&reference.sample(0.0).q, &Vector2::zeros());
    let dir = tempfile::tempdir().unwrap();
    let mut csv = CsvRecorder::create(&dir.path().join("t.csv")).unwrap();
    let warmup = 50;
    let mut metrics = Metrics::new(&config, warmup + steps);
    let stop = AtomicBool::new(false);
    let params = |steps| SimParams {
        dt_s: config.sim.dt_s,
        steps,
        max_abs_dq_rad_s: config.sim.max_abs_dq_rad_s,
        lambda: Vector2::new(10.0, 10.0),
    };
    // Warm-up: first rows size the CSV writer's buffers.
    sim::run(
        plant,
        &mut controller,
        &reference,
        &params(warmup),
        &mut (&mut csv, &mut metrics),
        &stop,
    )
    .unwrap();
    let mut status = None;
    let n = count_allocations(|| {
        let outcome = sim::run(
            plant,
            &mut controller,
            &reference,
            &params(steps),
            &mut (&mut csv, &mut metrics),
            &stop,
        );
        status = Some(outcome.map(|o| o.status));
    });
    assert_eq!(status.unwrap().unwrap(), Status::Completed);
    csv.finish().unwrap();
    n
}

#[test]
fn the_control_loop_allocates_nothing_per_step() {
    let mut mujoco =
        MujocoPlant::from_xml(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml")).unwrap();
    let model = std::sync::Arc::clone(mujoco.model());
    let n = measure(&mut mujoco, &model, 3000);
    assert_eq!(n, 0, "{n} allocations in 3000 steps on MuJoCo");
    let mut analytic = AnalyticPlant::from_model(mujoco.model()).unwrap();
    let n = measure(&mut analytic, &model, 3000);
    assert_eq!(n, 0, "{n} allocations in 3000 steps on the analytic plant");
    // The counter works: an allocation on this thread is seen.
    let seen = count_allocations(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(seen, 1);
}
