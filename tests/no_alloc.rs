//! The per-step path allocates nothing: controller, plant step, CSV row and metrics, on every
//! plant and every shipped arm.
//!
//! `allocation-counter` replaces this test binary's global allocator and counts the allocations
//! made while the loop runs. One-time set-up (buffers, reserved metric windows) happens before.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use smfel::config::Config;
use smfel::experiment::{PlantKind, Setup};
use smfel::log::{CsvLog, LogFile};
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
        "scenario.torque_response={factor = 0.9}".into(),
        "scenario.torque_noise={sigma_nm = 0.5}".into(),
        "scenario.pulses={rate_hz = 20.0, width_s = [0.005, 0.02], amplitude_nm = 5.0}".into(),
        "scenario.parameter_error={mass_scale = 1.1}".into(),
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
    // What `smfel compare` adds to every step, sized for the whole run like there.
    let mut robust = smfel::log::robustness::RobustMetrics::new(
        smfel::log::robustness::RobustParams {
            transient_s: 0.1,
            settle_band_rad: 1e-3,
            trace_every: 10,
        },
        setup.robot.dof(),
        setup.params.dt_s,
        50 + steps,
    );
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    params.steps = 50;
    let mut scenarios = std::mem::take(&mut setup.scenarios);
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut scenarios,
        &params,
        &mut ((&mut csv, &mut metrics), &mut robust),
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
            &mut ((&mut csv, &mut metrics), &mut robust),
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

/// Allocations during `steps` steps of the paper arm with every robust term of `[nn.robust]`
/// on and `seconds.csv` written (its rows every 1000 steps included).
fn measure_robust(kind: PlantKind, steps: u64) -> (u64, usize) {
    use smfel::log::SecondsLog;
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let sets: Vec<String> = [
        "log.seconds=true",
        "nn.robust.dead_zone_nm=0.1",
        "nn.robust.e_mod_kappa=3",
        "nn.robust.sigma=10",
        "nn.robust.sigma_w1_radius=3",
        "nn.robust.sigma_w2_radius=5",
        "nn.robust.projection_b_w1=100",
        "nn.robust.projection_b_w2=10",
        "nn.robust.alpha_gamma=10",
        "nn.robust.alpha_nu=0.02",
        "nn.robust.alpha_min=50",
        "nn.robust.alpha_max=600",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let (config, _) = Config::load_for_model(&model, None, &sets).unwrap();
    let mut setup = Setup::new(&model, &config, kind).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = smfel::control::ControlOutput::for_controller(&setup.controller);
    let diagnostics = smfel::control::Controller::diagnostics(&setup.controller);
    assert!(
        !diagnostics.is_empty(),
        "log.seconds turns the diagnostics on"
    );
    let path = dir.path().join("seconds.csv");
    let file = std::fs::File::create(&path).unwrap();
    let mut seconds = SecondsLog::from_file(
        file,
        &path,
        setup.robot.dof(),
        config.sim.dt_s,
        diagnostics,
        out.channel_index("tau_c"),
    )
    .unwrap();
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    params.steps = 50;
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut (),
        &params,
        &mut seconds,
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
            &mut seconds,
            &stop,
        );
        status = Some(outcome.map(|o| o.status));
    });
    assert_eq!(status.unwrap().unwrap(), Status::Completed);
    seconds.finish().unwrap();
    let rows = smfel::log::seconds::read_seconds(&path).unwrap();
    (n, rows.len())
}

#[test]
fn the_robust_law_and_the_seconds_log_allocate_nothing_per_step() {
    for kind in [PlantKind::Mujoco, PlantKind::Analytic] {
        let (short, _) = measure_robust(kind, 300);
        let (long, rows) = measure_robust(kind, 3300);
        assert_eq!(
            short, long,
            "{kind:?}: {short} allocations in 300 steps, {long} in 3300"
        );
        // 3350 steps: three whole seconds written while counting, and the last part at the end.
        assert_eq!(rows, 2 * 4, "{kind:?}");
    }
}

/// Allocations during `steps` steps of the paper arm with the decimated CSV, the figures'
/// recorder and (with the `arrow` feature) the Arrow log as observers.
fn measure_scale_observers(steps: u64) -> u64 {
    use smfel::log::Every;
    use smfel::plot::PlotRecorder;
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let (config, _) = Config::load_for_model(&model, None, &[]).unwrap();
    let mut setup = Setup::new(&model, &config, PlantKind::Mujoco).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let channels = smfel::control::Controller::channels(&setup.controller);
    let dof = setup.robot.dof();
    let mut csv = Every::new(
        CsvLog::create(&dir.path().join("t.csv"), dof, channels).unwrap(),
        10,
    );
    let mut recorder = PlotRecorder::new(dof, 3050, channels);
    #[cfg(feature = "arrow")]
    let mut arrow =
        smfel::log::binary::ArrowLog::create(&dir.path().join("t.arrow"), dof, channels).unwrap();
    #[cfg(not(feature = "arrow"))]
    let mut arrow = ();
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    params.steps = 50;
    let mut observers = (&mut csv, (&mut recorder, &mut arrow));
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut (),
        &params,
        &mut observers,
        &stop,
    )
    .unwrap();
    params.steps = steps;
    count_allocations(|| {
        sim::run(
            &mut setup.plant,
            &mut setup.controller,
            &setup.bound.reference,
            &mut (),
            &params,
            &mut observers,
            &stop,
        )
        .unwrap();
    })
}

#[test]
fn the_decimated_log_the_figures_and_the_arrow_log_allocate_nothing_per_step() {
    // Within one Arrow record batch (ARROW_BATCH_ROWS = 8192 rows): the Arrow log allocates
    // once per batch when it writes it, never per step.
    assert_eq!(measure_scale_observers(300), measure_scale_observers(3000));
}

/// Allocations during `steps` steps on the paper arm under `sets`, observed by the metrics and
/// the seconds log, both scoring −τn against τ*.
fn measure_learning(sets: &[&str], steps: u64) -> u64 {
    use smfel::log::SecondsLog;
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (config, _) = Config::load_for_model(&model, None, &sets).unwrap();
    let mut setup = Setup::new(&model, &config, PlantKind::Mujoco).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = smfel::control::ControlOutput::for_controller(&setup.controller);
    let diagnostics = smfel::control::Controller::diagnostics(&setup.controller);
    let path = dir.path().join("seconds.csv");
    let file = std::fs::File::create(&path).unwrap();
    let chain = smfel::experiment::analytic_model(&setup.model).unwrap();
    let mut seconds = SecondsLog::from_file(
        file,
        &path,
        setup.robot.dof(),
        config.sim.dt_s,
        diagnostics,
        out.channel_index("tau_c"),
    )
    .unwrap()
    .with_ideal_torque(chain);
    let mut metrics = setup.metrics(&config);
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    params.steps = 50;
    let run = |setup: &mut Setup,
               params: &smfel::sim::SimParams,
               seconds: &mut SecondsLog,
               metrics: &mut smfel::log::Metrics| {
        sim::run(
            &mut setup.plant,
            &mut setup.controller,
            &setup.bound.reference,
            &mut (),
            params,
            &mut (seconds, metrics),
            &stop,
        )
        .unwrap()
        .status
    };
    run(&mut setup, &params, &mut seconds, &mut metrics);
    params.steps = steps;
    let mut status = None;
    let n = count_allocations(|| {
        status = Some(run(&mut setup, &params, &mut seconds, &mut metrics));
    });
    assert_eq!(status.unwrap(), Status::Completed);
    seconds.finish().unwrap();
    n
}

#[test]
fn the_new_references_inputs_and_model_scores_allocate_nothing_per_step() {
    let multisine = "trajectory={kind=\"multisine\", offset_rad=[-0.77, -0.8], \
                     amplitudes_rad=[[0.5, 0.2], [0.4, 0.25]], periods_s=[2.1, 0.9], \
                     random_phases_seed=3}";
    let min_jerk = "trajectory={kind=\"min_jerk\", waypoints_rad=[[-1.5, -0.7], [0.0, 0.8]], \
                    move_s=0.6, hold_s=0.2}";
    for reference in [multisine, min_jerk] {
        for controller in ["fel_gradient", "smfel"] {
            let sets = [
                reference,
                &format!("sim.controller={controller}")[..],
                "nn.inputs=[\"arm_q_des\", \"arm_dq_des\", \"arm_ddq_des\", \"ddq_des\", \"e\"]",
                "log.seconds=true",
            ];
            let short = measure_learning(&sets, 300);
            let long = measure_learning(&sets, 3300);
            assert_eq!(short, long, "{controller}, {reference}: {short} vs {long}");
        }
    }
}

/// Allocations during `steps` control steps of a run with `[[phases]]` (`sets`): the phased
/// reference, the learning schedule, the CSV's `phase` column and the per-phase metrics.
fn measure_phases(sets: &[&str], steps: u64) -> u64 {
    use smfel::experiment::PhasedReference;
    use smfel::log::phases::PhaseMetrics;
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (config, _) = Config::load_for_model(&model, None, &sets).unwrap();
    let mut setup = Setup::new(&model, &config, PlantKind::Mujoco).unwrap();
    let phases = config
        .bind_phases(&model, &setup.robot.joint_names())
        .unwrap();
    let reference = PhasedReference::new(&setup.bound.reference, &phases);
    let starts: Vec<u64> = phases.iter().map(|p| p.start_step).collect();
    let dir = tempfile::tempdir().unwrap();
    let out = smfel::control::ControlOutput::for_controller(&setup.controller);
    let channels = smfel::control::Controller::channels(&setup.controller);
    let path = dir.path().join("t.csv");
    let file = std::fs::File::create(&path).unwrap();
    let mut csv =
        CsvLog::from_file_phased(file, &path, 2, channels, false, starts.clone()).unwrap();
    let chain = smfel::experiment::analytic_model(&setup.model).unwrap();
    let mut per_phase = PhaseMetrics::new(
        starts,
        config.sim.dt_s,
        config.metrics.transient_s,
        2,
        out.channel_index("tau_c"),
        out.channel_index("tau_n"),
    )
    .with_ideal_torque(chain);
    let stop = AtomicBool::new(false);
    let mut params = setup.params.clone();
    params.steps = 50;
    let mut run = |setup: &mut Setup, params: &smfel::sim::SimParams| {
        sim::run(
            &mut setup.plant,
            &mut setup.controller,
            &reference,
            &mut (),
            params,
            &mut (&mut csv, &mut per_phase),
            &stop,
        )
        .unwrap()
        .status
    };
    run(&mut setup, &params);
    params.steps = steps;
    let mut status = None;
    let n = count_allocations(|| status = Some(run(&mut setup, &params)));
    assert_eq!(status.unwrap(), Status::Completed);
    n
}

#[test]
fn phases_allocate_nothing_per_step() {
    let phases = "phases=[{duration_s=0.1}, {duration_s=0.1, learn=false, \
                  trajectory={period_s=1.1}}, {duration_s=0.1}, {duration_s=3.7, learn=false}]";
    for controller in ["smfel", "fel_gradient", "integrator"] {
        let sets = [
            phases,
            &format!("sim.controller={controller}")[..],
            "metrics.transient_s=0.05",
        ];
        // Both cross every phase switch (the loop restarts from t = 0 each call).
        let short = measure_phases(&sets, 400);
        let long = measure_phases(&sets, 3400);
        assert_eq!(short, long, "{controller}: {short} vs {long}");
    }
}

#[test]
fn rbf_networks_allocate_nothing_per_step() {
    for controller in ["fel_gradient", "smfel"] {
        let sets = [
            &format!("sim.controller={controller}")[..],
            "nn.network=\"rbf\"",
            "nn.rbf_centres=\"grid\"",
            "nn.hidden=20",
            "nn.inputs=[\"arm_q_des\", \"arm_dq_des\"]",
        ];
        let short = measure_learning(&sets, 300);
        let long = measure_learning(&sets, 3300);
        assert_eq!(short, long, "{controller}: {short} vs {long}");
    }
}
