//! The open controller set: a controller a user's crate registers by name runs through
//! `experiment::run` and a sweep over `sim.controller` like a built-in one, with the summary's
//! claims, figures and PD baseline; an instance runs through `experiment::run_controller`; and
//! `[scenario.model_error]` is an alias of computed torque's own belief keys. Registration is
//! process-wide state, so these tests live in their own binary.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Once;

use smfel::config::registry::{self, Entry};
use smfel::control::any::AnyController;
use smfel::control::{ControlInput, ControlOutput, Controller};
use smfel::experiment::{self, PlantKind, RunOptions, RunReport};
use smfel::nalgebra::DVector;
use smfel::study::{self, SweepAxis, SweepOptions};

/// PD alone, written by hand: τ = kP e + kD ė. Its run must track exactly as the library's PD
/// baseline with the same `[pd]` gains.
#[derive(Debug)]
struct HandPd {
    kp: DVector<f64>,
    kd: DVector<f64>,
}

impl Controller for HandPd {
    fn name(&self) -> &'static str {
        "hand_pd"
    }
    fn dof(&self) -> usize {
        self.kp.len()
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        for j in 0..self.kp.len() {
            out.tau[j] = self.kp[j] * input.e[j] + self.kd[j] * input.de[j];
        }
    }
}

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        registry::register(Entry::new(
            "hand_pd",
            "PD alone, written by a user",
            |_, bound, _| {
                Ok(AnyController::custom(HandPd {
                    kp: bound.pd.kp.clone(),
                    kd: bound.pd.kd.clone(),
                }))
            },
        ))
        .unwrap();
    });
}

fn model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml")
}

fn options(out: &Path, sets: &[&str]) -> RunOptions {
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.push("sim.duration_s=2.5".into());
    let mut opts = RunOptions::for_model(model(), None, &sets, out).unwrap();
    opts.plant = PlantKind::Mujoco;
    opts
}

/// The summary has every output a built-in controller's has: claims, figures, the baseline;
/// and the hand-written PD tracks exactly as its PD-alone baseline.
fn assert_full_report(report: &RunReport, name: &str) {
    let s = &report.summary;
    assert_eq!(s.config.sim.controller.name(), name);
    assert!(!s.claims.is_empty(), "claims");
    for fig in [experiment::FIG4_PNG, experiment::FIG5_PNG] {
        let state = s.outputs.iter().find(|o| o.file == fig).unwrap();
        assert_eq!(state.state, "written", "{state:?}");
        assert!(report.out_dir.join(fig).is_file());
    }
    let baseline = s.baseline.as_ref().expect("a PD baseline");
    assert_eq!(baseline.controller, "pd");
    for (own, pd) in s.metrics.iter().zip(&baseline.metrics) {
        assert!(own.rms_e_after_rad.is_some());
        assert_eq!(own.rms_e_after_rad, pd.rms_e_after_rad);
        assert_eq!(own.max_abs_e_after_rad, pd.max_abs_e_after_rad);
        assert_eq!(own.rms_tau_after_nm, pd.rms_tau_after_nm);
    }
}

#[test]
fn a_registered_controller_runs_by_name_with_claims_figures_and_baseline() {
    register();
    assert!(registry::names().contains(&"hand_pd"));
    assert!(!registry::builtin_names().contains(&"hand_pd"));
    let dir = tempfile::tempdir().unwrap();
    let opts = options(&dir.path().join("run"), &["sim.controller=hand_pd"]);
    let report = experiment::run(&opts, &AtomicBool::new(false), &mut ()).unwrap();
    assert_full_report(&report, "hand_pd");
    let text = std::fs::read_to_string(report.out_dir.join(experiment::SUMMARY_JSON)).unwrap();
    assert!(text.contains("\"controller\": \"hand_pd\""), "{text}");
}

#[test]
fn an_unknown_controller_is_refused_naming_the_key_and_the_registered_ones() {
    register();
    let err = RunOptions::for_model(model(), None, &["sim.controller=lqr".into()], "unused")
        .unwrap_err()
        .to_string();
    for needle in [
        "sim.controller",
        "`lqr`",
        "`smfel`",
        "`fel_gradient`",
        "`hand_pd`",
    ] {
        assert!(err.contains(needle), "{needle} in {err}");
    }
}

#[test]
fn a_registered_controller_takes_part_in_a_sweep() {
    register();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let opts = SweepOptions {
        model: model(),
        config: None,
        sets: vec!["sim.duration_s=2.5".into()],
        axes: vec![SweepAxis {
            param: "sim.controller".into(),
            values: vec!["hand_pd".into(), "smfel".into()],
        }],
        out_dir: out.clone(),
        force: false,
        plant: PlantKind::Mujoco,
        plots: false,
        random: None,
        shard: None,
    };
    let report = study::sweep(&opts, &AtomicBool::new(false)).unwrap();
    assert!(report.failures.is_empty(), "{:?}", report.failures);
    assert_eq!(report.rows.len(), 2);
    for row in &report.rows {
        assert_eq!(row.status, "completed", "{row:?}");
        assert!(row.pd_rms_e_rad.iter().all(Option::is_some), "{row:?}");
        assert!(row.rms_e_rad.iter().all(Option::is_some), "{row:?}");
    }
    let hand = &report.rows[0];
    assert_eq!(hand.value, "hand_pd");
    // PD by hand and the PD baseline of the same point agree.
    assert_eq!(hand.rms_e_rad, hand.pd_rms_e_rad);
}

#[test]
fn an_instance_runs_through_run_controller() {
    let dir = tempfile::tempdir().unwrap();
    let opts = options(&dir.path().join("instance"), &[]);
    let pd = pd_of(&opts);
    let report = experiment::run_controller(&opts, HandPd { kp: pd.0, kd: pd.1 }).unwrap();
    assert_full_report(&report, "hand_pd");
    // Another number of joints than the arm is refused.
    let wrong = HandPd {
        kp: DVector::from_element(3, 1.0),
        kd: DVector::from_element(3, 1.0),
    };
    let err = experiment::run_controller(&options(&dir.path().join("w"), &[]), wrong)
        .unwrap_err()
        .to_string();
    assert!(err.contains("hand_pd") && err.contains("3 joints"), "{err}");
}

/// The `[pd]` gains of a run's config, bound to the two-link arm.
fn pd_of(opts: &RunOptions) -> (DVector<f64>, DVector<f64>) {
    let joints = ["shoulder".to_string(), "elbow".to_string()];
    let b = opts.config.bind(&opts.model, &joints).unwrap();
    (b.pd.kp, b.pd.kd)
}

/// `[scenario.model_error]` is an alias of `computed_torque.mass_scale` and
/// `computed_torque.informed`: the same trajectory either way.
#[test]
fn model_error_is_an_alias_of_computed_torques_belief() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, sets: &[&str]| {
        let mut all = vec![
            "sim.controller=computed_torque",
            "scenario.payload.mass_kg=0.5",
        ];
        all.extend_from_slice(sets);
        let mut opts = options(&dir.path().join(name), &all);
        opts.plots = false;
        let r = experiment::run(&opts, &AtomicBool::new(false), &mut ()).unwrap();
        std::fs::read(r.out_dir.join(experiment::TRAJECTORY_CSV)).unwrap()
    };
    let alias = run(
        "alias",
        &["scenario.model_error={mass_scale = 0.8, informed = true}"],
    );
    let own = run(
        "own",
        &[
            "computed_torque.mass_scale=0.8",
            "computed_torque.informed=true",
        ],
    );
    let blind = run("blind", &["computed_torque.mass_scale=0.8"]);
    assert_eq!(alias, own, "the alias gives the same trajectory");
    assert_ne!(own, blind, "informed changes what computed torque believes");
}

#[test]
fn a_registered_controller_is_in_the_default_compare_set_and_runs_in_a_study() {
    use smfel::compare::{self, CompareOptions, Study};
    use smfel::config::{Config, ControllerKind};
    register();
    let controllers = compare::controllers();
    let names: Vec<&str> = controllers.iter().map(|k| k.name()).collect();
    assert_eq!(names.first(), Some(&"pd"));
    assert!(names.contains(&"hand_pd"), "{names:?}");
    assert_eq!(
        names.last(),
        Some(&"hand_pd"),
        "a user's controller comes after the built-ins"
    );

    let dir = tempfile::tempdir().unwrap();
    let (config, _) = Config::load_for_model(&model(), None, &[]).unwrap();
    let scenarios = compare::scenarios_by_name(
        &model(),
        &config,
        &["nominal".to_string(), "payload".to_string()],
    )
    .unwrap();
    let opts = CompareOptions {
        model: model(),
        config: None,
        sets: vec!["sim.duration_s=1.5".into()],
        study: Study {
            controllers: vec![
                ControllerKind::from_name("pd").unwrap(),
                ControllerKind::from_name("hand_pd").unwrap(),
            ],
            scenarios,
            seeds: vec![1],
            sets: Vec::new(),
        },
        out_dir: dir.path().join("study"),
        force: false,
        plant: PlantKind::Mujoco,
        cell_plots: false,
        threshold_rad: compare::DEFAULT_THRESHOLD_RAD,
        settle_band_rad: compare::DEFAULT_SETTLE_BAND_RAD,
    };
    let report = compare::compare(&opts, &AtomicBool::new(false), &|| {}).unwrap();
    assert_eq!(report.cells.len(), 4);
    // The hand-written PD is PD alone: its cells equal PD's, scenario by scenario.
    for scenario in ["nominal", "payload"] {
        let cell = |name: &str| {
            report
                .cells
                .iter()
                .find(|c| c.controller.name() == name && c.scenario == scenario)
                .unwrap()
        };
        let (pd, hand) = (cell("pd"), cell("hand_pd"));
        assert_eq!(hand.status, "completed", "{scenario}: {:?}", hand.reason);
        // (Everything but the τc share, which a controller without a τc channel does not have.)
        for (a, b) in pd.joints.iter().zip(&hand.joints) {
            assert_eq!(a.rms_e_rad, b.rms_e_rad, "{scenario}");
            assert_eq!(a.max_abs_e_rad, b.max_abs_e_rad, "{scenario}");
            assert_eq!(a.max_abs_tau_nm, b.max_abs_tau_nm, "{scenario}");
            assert_eq!(a.energy_j, b.energy_j, "{scenario}");
            assert!(a.rms_e_rad.is_some_and(|e| e > 0.0));
        }
        assert_eq!(hand.joints[0].tau_c_share, None);
    }
}
