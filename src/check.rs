//! Cross-check of the analytic dynamics against the engine (`smfel check`).
//!
//! At seeded random states: M(q) against `mj_fullM`, C(q, q̇) q̇ + G(q) against `qfrc_bias`,
//! inverse dynamics against `mj_inverse`, forward acceleration against `mj_forward`'s `qacc`;
//! then the same open-loop torque profile on both plants for a few seconds, compared by the
//! largest joint-angle difference.

use nalgebra::{Matrix2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dynamics::ArmParams;
use crate::mujoco::MjError;
use crate::plant::{AnalyticPlant, MujocoPlant, Plant, PlantError};

/// Settings of a cross-check.
#[derive(Debug, Clone, Copy)]
pub struct CheckParams {
    /// Number of random states.
    pub states: usize,
    /// Seed of the random states.
    pub seed: u64,
    /// Length of the open-loop trajectory comparison (s).
    pub trajectory_s: f64,
    /// Relative tolerance for M, bias, inverse and forward dynamics.
    pub rel_tol: f64,
    /// Absolute tolerance on the joint angles of the trajectory comparison (rad).
    pub traj_tol_rad: f64,
}

impl Default for CheckParams {
    fn default() -> Self {
        CheckParams {
            states: 500,
            seed: 2022,
            trajectory_s: 2.0,
            rel_tol: 1e-9,
            traj_tol_rad: 1e-9,
        }
    }
}

/// One row of the check's table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckRow {
    /// What was compared.
    pub quantity: &'static str,
    /// Unit of the absolute error.
    pub unit: &'static str,
    /// Worst absolute error max |analytic − engine| over all samples.
    pub worst_abs: f64,
    /// Worst relative error max |Δ| / max |engine| per sample, where the tolerance is relative.
    pub worst_rel: Option<f64>,
    /// Tolerance, on `worst_rel` when it exists, else on `worst_abs`.
    pub tolerance: f64,
}

impl CheckRow {
    /// The error the tolerance applies to.
    pub fn judged(&self) -> f64 {
        self.worst_rel.unwrap_or(self.worst_abs)
    }

    /// Whether the judged error is within tolerance (NaN fails).
    pub fn pass(&self) -> bool {
        self.judged() <= self.tolerance
    }
}

/// Outcome of a cross-check.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckReport {
    /// The parameters the analytic side read from the model.
    pub arm: ArmParams,
    /// One row per compared quantity.
    pub rows: Vec<CheckRow>,
}

impl CheckReport {
    /// Whether every row passed.
    pub fn pass(&self) -> bool {
        self.rows.iter().all(CheckRow::pass)
    }
}

/// The larger of two errors, where NaN counts as the largest (`f64::max` would drop it).
fn worse(acc: f64, x: f64) -> f64 {
    if acc.is_nan() || x.is_nan() {
        f64::NAN
    } else {
        acc.max(x)
    }
}

/// Running worst absolute and relative error of one compared quantity.
#[derive(Debug, Clone, Copy, Default)]
struct Worst {
    abs: f64,
    rel: f64,
}

impl Worst {
    fn add(&mut self, analytic: &[f64], engine: &[f64]) {
        let diff = analytic
            .iter()
            .zip(engine)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, worse);
        let scale = engine.iter().map(|y| y.abs()).fold(0.0, worse).max(1e-300);
        self.abs = worse(self.abs, diff);
        self.rel = worse(self.rel, diff / scale);
    }
}

/// The open-loop torque profile used for the trajectory comparison: gravity compensation at
/// the start pose plus two incommensurate sinusoids, so the arm swings through a large part of
/// its workspace and the Coriolis terms matter.
pub fn open_loop_torque(t_s: f64) -> Vector2<f64> {
    use std::f64::consts::PI;
    Vector2::new(
        40.0 * (2.0 * PI * t_s / 1.6).sin(),
        15.0 * (2.0 * PI * t_s / 0.7).cos() - 15.0,
    )
}

/// Runs every comparison against `engine`, whose model the analytic side is built from.
pub fn cross_check(
    engine: &mut MujocoPlant,
    params: &CheckParams,
) -> Result<CheckReport, CheckError> {
    let mut analytic = AnalyticPlant::from_model(engine.model())?;
    let arm = *analytic.arm();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let (mut e_m, mut e_bias, mut e_inv, mut e_fwd) = (
        Worst::default(),
        Worst::default(),
        Worst::default(),
        Worst::default(),
    );
    let mut full_m = [0.0; 4];
    let pi = std::f64::consts::PI;
    for _ in 0..params.states {
        let q = Vector2::new(rng.gen_range(-pi..pi), rng.gen_range(-pi..pi));
        let dq = Vector2::new(rng.gen_range(-10.0..10.0), rng.gen_range(-10.0..10.0));
        let ddq = Vector2::new(rng.gen_range(-50.0..50.0), rng.gen_range(-50.0..50.0));
        let tau = Vector2::new(rng.gen_range(-200.0..200.0), rng.gen_range(-200.0..200.0));

        let data = engine.data_mut();
        data.reset();
        data.qpos_mut().copy_from_slice(q.as_slice());
        data.qvel_mut().copy_from_slice(dq.as_slice());
        data.ctrl_mut().copy_from_slice(tau.as_slice());
        data.forward()?;
        data.full_mass_matrix(&mut full_m);
        let m = arm.mass_matrix(&q);
        // Row-major from MuJoCo; M is symmetric, so transposition does not matter, but be exact.
        let m_engine = Matrix2::new(full_m[0], full_m[1], full_m[2], full_m[3]);
        e_m.add(m.as_slice(), m_engine.as_slice());
        e_bias.add(arm.bias(&q, &dq).as_slice(), data.qfrc_bias());
        e_fwd.add(arm.forward(&q, &dq, &tau).as_slice(), data.qacc());

        data.qacc_mut().copy_from_slice(ddq.as_slice());
        data.inverse()?;
        e_inv.add(arm.inverse(&q, &dq, &ddq).as_slice(), data.qfrc_inverse());
    }

    let q0 = Vector2::new(-pi / 2.0, 0.0);
    engine.reset(&q0, &Vector2::zeros());
    analytic.reset(&q0, &Vector2::zeros());
    let steps = (params.trajectory_s / engine.timestep_s()).round() as usize;
    let mut e_traj = 0.0f64;
    for _ in 0..steps {
        let tau = open_loop_torque(engine.time_s());
        engine.step(&tau)?;
        analytic.step(&tau)?;
        e_traj = worse(e_traj, (engine.q() - analytic.q()).amax());
        if e_traj.is_nan() {
            break;
        }
    }
    let row = |quantity, unit, worst: Worst| CheckRow {
        quantity,
        unit,
        worst_abs: worst.abs,
        worst_rel: Some(worst.rel),
        tolerance: params.rel_tol,
    };
    Ok(CheckReport {
        arm,
        rows: vec![
            row("M(q) vs mj_fullM", "kg m²", e_m),
            row("C(q,q̇)q̇ + G(q) vs qfrc_bias", "N m", e_bias),
            row("inverse dynamics vs mj_inverse", "N m", e_inv),
            row("forward dynamics vs qacc", "rad/s²", e_fwd),
            CheckRow {
                quantity: "open-loop trajectory q(t)",
                unit: "rad",
                worst_abs: e_traj,
                worst_rel: None,
                tolerance: params.traj_tol_rad,
            },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_error_is_never_hidden() {
        assert!(worse(0.0, f64::NAN).is_nan());
        assert!(worse(f64::NAN, 1.0).is_nan());
        assert_eq!(worse(1.0, 2.0), 2.0);
        let mut w = Worst::default();
        w.add(&[1.0, f64::NAN], &[1.0, 2.0]);
        w.add(&[1.0, 2.0], &[1.0, 2.0]);
        assert!(w.abs.is_nan() && w.rel.is_nan());
        let row = CheckRow {
            quantity: "x",
            unit: "",
            worst_abs: w.abs,
            worst_rel: Some(w.rel),
            tolerance: 1.0,
        };
        assert!(!row.pass());
    }

    #[test]
    fn relative_error_is_scaled_by_the_engine_value() {
        let mut w = Worst::default();
        w.add(&[101.0, 0.0], &[100.0, 0.0]);
        assert_eq!(w.abs, 1.0);
        assert!((w.rel - 0.01).abs() < 1e-15);
    }
}

/// An error that kept the check from running to the end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckError {
    /// The model is not an arm the analytic side can mirror.
    #[error(transparent)]
    Model(#[from] crate::plant::ModelError),
    /// The engine raised a warning.
    #[error(transparent)]
    Engine(#[from] MjError),
    /// A plant failed to step.
    #[error(transparent)]
    Plant(#[from] PlantError),
}
