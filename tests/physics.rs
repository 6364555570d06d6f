//! Physics invariants of the plants: energy, a wrong model is caught, engine resets surface,
//! snapshots restore bit for bit, the logged torque is the engine's.

mod common;

use std::sync::Arc;

use smfel::dynamics::two_link::TwoLink;
use smfel::dynamics::Dynamics;
use smfel::mujoco::{MjError, Model, Warning};
use smfel::plant::{AnalyticPlant, MujocoPlant, Plant, PlantError, Snapshot};
use smfel::robot::Robot;

fn load(path: &std::path::Path) -> (Arc<Model>, Arc<Robot>) {
    let model = Arc::new(Model::from_xml(path).unwrap());
    let robot = Arc::new(Robot::from_model(&model).unwrap());
    (model, robot)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    common::nan_max(a.iter().zip(b).map(|(x, y)| (x - y).abs()))
}

#[test]
fn a_wrong_analytic_model_is_caught() {
    // The cross-check must be able to fail: compare the engine with a plant 1 % too heavy.
    let (model, robot) = load(&common::model());
    let mut engine = MujocoPlant::new(Arc::clone(&model), Arc::clone(&robot)).unwrap();
    let mut arm = TwoLink::from_model(&model).unwrap();
    arm.arm.m2 *= 1.01;
    let mut wrong = AnalyticPlant::new(arm, robot);
    let q0 = [-1.0, 0.5];
    engine.reset(&q0, &[0.0; 2]);
    wrong.reset(&q0, &[0.0; 2]);
    engine.set_torque(&[5.0, -2.0]);
    wrong.set_torque(&[5.0, -2.0]);
    for _ in 0..500 {
        engine.step().unwrap();
        wrong.step().unwrap();
    }
    assert!(max_diff(engine.q(), wrong.q()) > 1e-4);
}

#[test]
fn engine_conserves_energy_without_torque() {
    let (model, robot) = load(&common::model());
    let mut arm = TwoLink::from_model(&model).unwrap();
    let mut plant = MujocoPlant::new(model, robot).unwrap();
    let (q0, dq0) = ([0.3, 1.1], [-1.0, 2.0]);
    plant.reset(&q0, &dq0);
    let e0 = arm.energy(&q0, &dq0);
    let mut drift = 0.0f64;
    for _ in 0..3000 {
        plant.step().unwrap();
        drift = drift.max((arm.energy(plant.q(), plant.dq()) - e0).abs());
    }
    // RK4 at 1 ms on a chaotic double pendulum: drift far below a joule.
    assert!(
        drift < 1e-6 * e0.abs().max(1.0),
        "energy drift {drift} J of {e0} J"
    );
}

#[test]
fn engine_reset_of_a_diverged_state_is_surfaced() {
    let mut plant = MujocoPlant::from_xml(common::model()).unwrap();
    plant.reset(&[-1.0, 0.0], &[f64::NAN, 0.0]);
    match plant.step() {
        Err(PlantError::Engine(MjError::Warning { kind, .. })) => {
            assert!(
                matches!(kind, Warning::BadQvel | Warning::BadQacc),
                "{kind}"
            )
        }
        other => panic!("a NaN velocity must not step silently: {other:?}"),
    }
    // A torque MuJoCo refuses is surfaced too.
    plant.reset(&[-1.0, 0.0], &[0.0; 2]);
    plant.set_torque(&[f64::INFINITY, 0.0]);
    match plant.step() {
        Err(PlantError::Engine(MjError::Warning { kind, .. })) => {
            assert!(
                matches!(kind, Warning::BadCtrl | Warning::BadQacc),
                "{kind}"
            )
        }
        other => panic!("an infinite torque must not step silently: {other:?}"),
    }
    // After a reset the plant steps normally again.
    plant.reset(&[-1.0, 0.0], &[0.0; 2]);
    plant.step().unwrap();
}

#[test]
fn the_plant_keeps_its_model_alive_and_frees_it_when_the_last_owner_goes() {
    // Either order of drops: while the plant lives it owns a share of the model (its Data
    // points into it), it steps after the caller dropped its own; once both are gone the
    // model is freed, not leaked.
    for plant_first in [false, true] {
        let (model, robot) = load(&common::model());
        let weak = Arc::downgrade(&model);
        let mut plant = MujocoPlant::new(Arc::clone(&model), robot).unwrap();
        assert!(Arc::strong_count(&model) >= 2, "the plant holds the model");
        if plant_first {
            drop(plant);
            assert_eq!(
                weak.strong_count(),
                1,
                "the dropped plant let go of the model"
            );
            assert_eq!(model.nq(), 2);
            drop(model);
        } else {
            drop(model);
            assert!(weak.strong_count() >= 1, "the plant keeps the model alive");
            plant.set_torque(&[1.0, -1.0]);
            plant.step().unwrap();
            assert!(plant.q().iter().all(|q| q.is_finite()));
            assert_eq!(plant.model().nq(), 2);
            drop(plant);
        }
        assert_eq!(
            weak.strong_count(),
            0,
            "the model was freed (plant first: {plant_first})"
        );
    }
}

/// Runs `plant` for `steps` steps of a torque that changes every step.
fn drive(plant: &mut dyn Plant, from: usize, steps: usize) {
    let n = plant.dof();
    for k in from..from + steps {
        let t = k as f64 * 1e-3;
        let tau: Vec<f64> = (0..n)
            .map(|j| 20.0 * (7.0 * t + j as f64).sin() / (j + 1) as f64)
            .collect();
        plant.set_torque(&tau);
        plant.step().unwrap();
    }
}

#[test]
fn a_snapshot_restores_the_state_bit_for_bit() {
    let (model, robot) = load(&common::model());
    let engine = MujocoPlant::new(Arc::clone(&model), Arc::clone(&robot)).unwrap();
    let analytic = AnalyticPlant::new(TwoLink::from_model(&model).unwrap(), robot);
    let mut plants: Vec<Box<dyn Plant>> = vec![Box::new(engine), Box::new(analytic)];
    for plant in &mut plants {
        let plant = plant.as_mut();
        plant.reset(&[-1.2, 0.4], &[0.5, -0.3]);
        plant.set_external_torque(&[1.5, -0.5]);
        drive(plant, 0, 200);
        let mut snap = Snapshot::default();
        plant.snapshot(&mut snap);
        drive(plant, 200, 300);
        let (q, dq, t) = (plant.q().to_vec(), plant.dq().to_vec(), plant.time_s());
        // Wander off, then come back and replay the same 300 steps.
        plant.set_external_torque(&[0.0, 0.0]);
        drive(plant, 900, 50);
        plant.restore(&snap);
        assert_eq!(plant.time_s(), snap.time_s);
        drive(plant, 200, 300);
        assert_eq!(plant.q(), &q[..]);
        assert_eq!(plant.dq(), &dq[..]);
        assert_eq!(plant.time_s(), t);
    }
}

#[test]
fn the_applied_torque_is_what_the_engine_applies() {
    // A motor with gear 2.5 and a control range: the plant clamps and scales the command the
    // way MuJoCo does, and reports the torque that reaches the joint.
    let dir = tempfile::tempdir().unwrap();
    let xml = common::TWO_LINK_XML.replace(
        r#"<motor name="tau2" joint="elbow" gear="1"/>"#,
        r#"<motor name="tau2" joint="elbow" gear="2.5" ctrllimited="true" ctrlrange="-4 4"/>"#,
    );
    assert_ne!(xml, common::TWO_LINK_XML);
    let path = dir.path().join("geared.xml");
    std::fs::write(&path, xml).unwrap();
    let (model, robot) = load(&path);
    let mut plant = MujocoPlant::new(model, robot).unwrap();
    plant.reset(&[-1.0, 0.3], &[0.0; 2]);
    for command in [[3.0, 7.0], [-2.0, 30.0], [0.5, -11.0], [1.0, -3.0]] {
        plant.set_torque(&command);
        plant.step().unwrap();
        let engine = plant.data().qfrc_actuator().to_vec();
        assert_eq!(plant.applied_torque(), &engine[..], "command {command:?}");
    }
    // The last two commands exceeded the range 2.5 · 4 = 10 N m on joint 2 or not.
    plant.set_torque(&[0.0, -11.0]);
    assert_eq!(plant.applied_torque()[1], -10.0);
}
