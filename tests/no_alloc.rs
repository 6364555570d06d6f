//! The per-step path allocates nothing: controller, plant step, CSV row and metrics, on every
//! plant and every shipped arm.
//!
//! `allocation-counter` replaces this test binary's global allocator and counts the allocations
//! made while the loop runs. One-time set-up (buffers, reserved metric windows) happens before.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use smfel::config::Config;
use smfel::experiment::{PlantKind, Setup};
use smfel::log::CsvLog;
use smfel::sim::{self, Status};

fn count_allocations(f: impl FnOnce()) -> u64 {
    allocation_counter::measure(f).count_total
}

/// Allocations during `steps` control steps of the default run of `model` on `kind`.
fn measure(model: &str, kind: PlantKind, controller: &str, steps: u64) -> u64 {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join(model);
    let sets = [format!("sim.controller={controller}")];
    let (config, _) = Config::load_for_model(&model, None, &sets).unwrap();
    let mut setup = Setup::new(&model, &config, kind).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let channels = smfel::control::Controller::channels(&setup.controller);
    let mut csv = CsvLog::create(&dir.path().join("t.csv"), setup.robot.dof(), channels).unwrap();
    let warmup = 50;
    let mut metrics = setup.metrics(&config);
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    // Warm-up: first rows size the CSV writer's buffers.
    params.steps = warmup;
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut (),
        &params,
        &mut (&mut csv, &mut metrics),
        &stop,
    )
    .unwrap();
    params.steps = steps;
    let mut status = None;
    let n = count_allocations(|| {
        let outcome = sim::run(
            &mut setup.plant,
            &mut setup.controller,
            &setup.bound.reference,
            &mut (),
            &params,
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
    // The loop sizes its buffers once per call (the set-up allocations counted here, a dozen):
    // a run of 3000 steps must cost exactly as many allocations as a run of 300.
    for kind in [PlantKind::Mujoco, PlantKind::Analytic] {
        for controller in [
            "smfel",
            "pd",
            "computed_torque",
            "integrator",
            "pid",
            "smc",
            "fel_gradient",
        ] {
            let short = measure("models/two_link.xml", kind, controller, 300);
            let long = measure("models/two_link.xml", kind, controller, 3000);
            assert_eq!(
                short, long,
                "{controller} on {kind:?}: {short} allocations in 300 steps, {long} in 3000"
            );
            // Set-up, once per loop: the input, the output (its channels, and for the network
            // controllers the eight diagnostics of NETWORK_DIAGNOSTICS), the command, s_p.
            assert!(
                short <= 32,
                "{controller} on {kind:?}: {short} set-up allocations"
            );
        }
    }
    // The counter works: an allocation on this thread is seen.
    let seen = count_allocations(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(seen, 1);
}

/// Allocations during `steps` control steps with every scenario on (a payload arriving during
/// the run, friction, a noise disturbance, sensor noise with a filter, actuator delay, lag and
/// limit), logged with the measured-state columns.
fn measure_scenarios(kind: PlantKind, controller: &str, steps: u64) -> u64 {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let friction = match kind {
        PlantKind::Mujoco => "scenario.friction={damping = 2.0, frictionloss_nm = 1.0}",
        PlantKind::Analytic => "scenario.friction={damping = 2.0}",
    };
    let sets = [
        format!("sim.controller={controller}"),
        "scenario.payload={mass_kg = 2.0, at_s = 0.2}".into(),
        friction.into(),
        "scenario.disturbance={kind = \"noise\", torque_nm = 5.0}".into(),
        "scenario.sensor_noise={cutoff_hz = 100.0}".into(),
        "scenario.actuator={torque_limit_nm = 150.0, lag_s = 0.002, delay_steps = 2}".into(),
        "scenario.model_error={mass_scale = 0.8, informed = true}".into(),
    ];
    let (config, _) = Config::load_for_model(&model, None, &sets).unwrap();
    let mut setup = Setup::new(&model, &config, kind).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let channels = smfel::control::Controller::channels(&setup.controller);
    let file = std::fs::File::create(dir.path().join("t.csv")).unwrap();
    let mut csv = CsvLog::from_file_measured(
        file,
        &dir.path().join("t.csv"),
        setup.robot.dof(),
        channels,
        true,
    )
    .unwrap();
    let mut metrics = setup.metrics(&config);
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    params.steps = 50;
    let mut scenarios = setup.scenarios.clone();
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut scenarios,
        &params,
        &mut (&mut csv, &mut metrics),
        &stop,
    )
    .unwrap();
    params.steps = steps;
    let mut status = None;
    let n = count_allocations(|| {
        let outcome = sim::run(
            &mut setup.plant,
            &mut setup.controller,
            &setup.bound.reference,
            &mut scenarios,
            &params,
            &mut (&mut csv, &mut metrics),
            &stop,
        );
        status = Some(outcome.map(|o| o.status));
    });
    assert_eq!(status.unwrap().unwrap(), Status::Completed);
    assert_eq!(scenarios.report().payload_applied, Some(true));
    csv.finish().unwrap();
    n
}

#[test]
fn the_scenarios_allocate_nothing_per_step() {
    for kind in [PlantKind::Mujoco, PlantKind::Analytic] {
        for controller in ["smfel", "computed_torque", "pd"] {
            let short = measure_scenarios(kind, controller, 300);
            let long = measure_scenarios(kind, controller, 3000);
            assert_eq!(
                short, long,
                "{controller} on {kind:?} with every scenario: {short} allocations in 300 \
                 steps, {long} in 3000"
            );
            assert!(
                short <= 32,
                "{controller} on {kind:?}: {short} set-up allocations"
            );
        }
    }
}
