//! Physics cross-checks: the analytic arm against the MuJoCo engine, and invariants.

mod common;

use std::sync::Arc;

use nalgebra::Vector2;
use smfel::check::{cross_check, CheckParams};
use smfel::dynamics::ArmParams;
use smfel::mujoco::{MjError, Model, Warning};
use smfel::plant::{AnalyticPlant, MujocoPlant, Plant, PlantError};

#[test]
fn analytic_model_matches_engine_at_random_states_and_along_a_trajectory() {
    let mut plant = MujocoPlant::from_xml(common::model()).unwrap();
    let params = CheckParams::default();
    assert!(params.rel_tol <= 1e-6 && params.traj_tol_rad <= 1e-6);
    let report = cross_check(&mut plant, &params).unwrap();
    for row in &report.rows {
        assert!(
            row.pass(),
            "{} worst {} > {}",
            row.quantity,
            row.judged(),
            row.tolerance
        );
    }
    assert_eq!(report.arm.m1, 10.0);
    assert_eq!(report.arm.m2, 8.0);
    assert_eq!(report.arm.l1, 0.5);
    assert_eq!(report.arm.lc2, 0.5);
    assert_eq!(report.arm.g, 9.81);
}

#[test]
fn parameters_follow_the_mjcf_and_the_check_still_passes() {
    let dir = tempfile::tempdir().unwrap();
    let xml = common::TWO_LINK_XML
        .replace(
            r#"<inertial pos="0.5 0 0" mass="10""#,
            r#"<inertial pos="0.3 0 0" mass="4""#,
        )
        .replace(
            r#"mass="8" diaginertia="1e-6 1e-6 1e-6""#,
            r#"mass="8" diaginertia="0.02 0.05 0.03""#,
        )
        .replace("gravity=\"0 0 -9.81\"", "gravity=\"0 0 -3.7\"");
    assert_eq!(xml.matches("0.02 0.05 0.03").count(), 1);
    assert_eq!(xml.matches("mass=\"4\"").count(), 1);
    let path = dir.path().join("variant.xml");
    std::fs::write(&path, xml).unwrap();
    let mut plant = MujocoPlant::from_xml(&path).unwrap();
    let report = cross_check(&mut plant, &CheckParams::default()).unwrap();
    assert!(report.pass(), "{report:#?}");
    assert_eq!(report.arm.m1, 4.0);
    assert!((report.arm.lc1 - 0.3).abs() < 1e-15);
    assert!(
        (report.arm.i2 - 0.05).abs() < 1e-12,
        "inertia about the hinge (y) axis: {}",
        report.arm.i2
    );
    assert!((report.arm.g - 3.7).abs() < 1e-15);
}

#[test]
fn a_wrong_analytic_model_is_caught() {
    // The check must be able to fail: compare the engine with a plant 1 % too heavy.
    let model = Arc::new(Model::from_xml(common::model()).unwrap());
    let mut engine = MujocoPlant::new(Arc::clone(&model)).unwrap();
    let mut arm = ArmParams::from_model(&model).unwrap();
    arm.m2 *= 1.01;
    let mut wrong = AnalyticPlant::new(arm, model.timestep_s());
    let q0 = Vector2::new(-1.0, 0.5);
    engine.reset(&q0, &Vector2::zeros());
    wrong.reset(&q0, &Vector2::zeros());
    for _ in 0..500 {
        engine.step(&Vector2::new(5.0, -2.0)).unwrap();
        wrong.step(&Vector2::new(5.0, -2.0)).unwrap();
    }
    assert!((engine.q() - wrong.q()).amax() > 1e-4);
}

#[test]
fn engine_conserves_energy_without_torque() {
    let model = Arc::new(Model::from_xml(common::model()).unwrap());
    let arm = ArmParams::from_model(&model).unwrap();
    let mut plant = MujocoPlant::new(model).unwrap();
    let (q0, dq0) = (Vector2::new(0.3, 1.1), Vector2::new(-1.0, 2.0));
    plant.reset(&q0, &dq0);
    let e0 = arm.energy(&q0, &dq0);
    let mut drift = 0.0f64;
    for _ in 0..3000 {
        plant.step(&Vector2::zeros()).unwrap();
        drift = drift.max((arm.energy(&plant.q(), &plant.dq()) - e0).abs());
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
    plant.reset(&Vector2::new(-1.0, 0.0), &Vector2::new(f64::NAN, 0.0));
    match plant.step(&Vector2::zeros()) {
        Err(PlantError::Engine(MjError::Warning { kind, .. })) => {
            assert!(
                matches!(kind, Warning::BadQvel | Warning::BadQacc),
                "{kind}"
            )
        }
        other => panic!("a NaN velocity must not step silently: {other:?}"),
    }
    // A torque MuJoCo refuses is surfaced too.
    plant.reset(&Vector2::new(-1.0, 0.0), &Vector2::zeros());
    match plant.step(&Vector2::new(f64::INFINITY, 0.0)) {
        Err(PlantError::Engine(MjError::Warning { kind, .. })) => {
            assert!(
                matches!(kind, Warning::BadCtrl | Warning::BadQacc),
                "{kind}"
            )
        }
        other => panic!("an infinite torque must not step silently: {other:?}"),
    }
    // After a reset the plant steps normally again.
    plant.reset(&Vector2::new(-1.0, 0.0), &Vector2::zeros());
    plant.step(&Vector2::zeros()).unwrap();
}

#[test]
fn model_and_data_are_freed_in_any_order_of_drops() {
    for _ in 0..50 {
        let model = Arc::new(Model::from_xml(common::model()).unwrap());
        let plant = MujocoPlant::new(Arc::clone(&model)).unwrap();
        drop(model); // the plant's Data keeps the model alive
        assert_eq!(plant.model().nq(), 2);
    }
}
