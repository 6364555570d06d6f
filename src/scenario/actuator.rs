//! The actuators between controller and motors: a delay of k control steps, a first-order lag
//! y_k = y_{k−1} + a (u_k − y_{k−1}) with a = 1 − exp(−dt/T) (the exact discretisation of
//! T ẏ = u − y with u held over the step, started at y = 0), and a torque limit |τ| ≤ τ_max, in
//! that order. It counts the control steps in which each joint is saturated: the limit cut
//! the command, or the motor's `ctrlrange` did (the plant applied less than commanded).

use super::Scenario;
use crate::plant::{Plant, PlantError};

/// The actuators of the default study (`smfel compare`, scenario `actuator`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorMagnitude {
    /// The torque limit per joint as a multiple of the largest |τ*_j| the reference needs
    /// (τ* = M(q_d) q̈_d + C q̇_d + G on the analytic model; no limit when that model refuses
    /// the arm).
    pub limit_factor: f64,
    /// The lag's time constant T (s).
    pub lag_s: f64,
    /// The delay (control steps).
    pub delay_steps: usize,
}

/// The default study's actuators: a limit of 1.2 × the largest |τ*_j|, a lag of 5 ms and a
/// delay of 2 control steps.
pub const DEFAULT_MAGNITUDE: ActuatorMagnitude = ActuatorMagnitude {
    limit_factor: 1.2,
    lag_s: 0.005,
    delay_steps: 2,
};

/// The levels of the actuators (`smfel compare --levels`): a delay from 0 to 40 ms (rounded to
/// whole control steps), no lag, no limit.
pub const LEVELS: super::LevelMap = super::LevelMap {
    keys: &[super::LevelKey {
        key: "scenario.actuator.delay_steps",
        unit: "s",
        at_zero: 0.0,
        at_max: 0.040,
        at_max_below: None,
    }],
    seeded: false,
};

/// `[scenario.actuator]` bound to an arm.
#[derive(Debug, Clone)]
pub struct ActuatorModel {
    limit_nm: Option<Vec<f64>>,
    lag_a: Option<f64>,
    delay: usize,
    /// The delayed commands, `delay` rows of one value per joint, a ring.
    ring: Vec<f64>,
    head: usize,
    lagged: Vec<f64>,
    /// The command after the scenario, as handed to the plant.
    last: Vec<f64>,
    limited: Vec<bool>,
    saturated_steps: Vec<u64>,
    steps: u64,
}

impl ActuatorModel {
    /// Actuators of `dof` joints with these limits (N m), lag time constant (s; 0: none) and
    /// delay (control steps), for a loop of period `dt_s`.
    pub fn new(
        dof: usize,
        limit_nm: Option<Vec<f64>>,
        lag_s: f64,
        delay_steps: usize,
        dt_s: f64,
    ) -> Self {
        ActuatorModel {
            limit_nm,
            lag_a: (lag_s > 0.0).then(|| 1.0 - (-dt_s / lag_s).exp()),
            delay: delay_steps,
            ring: vec![0.0; delay_steps * dof],
            head: 0,
            lagged: vec![0.0; dof],
            last: vec![0.0; dof],
            limited: vec![false; dof],
            saturated_steps: vec![0; dof],
            steps: 0,
        }
    }

    /// The share of the control steps so far in which each joint was saturated (NaN before
    /// the first).
    pub fn saturation_share(&self) -> Vec<f64> {
        self.saturated_steps
            .iter()
            .map(|&s| s as f64 / self.steps as f64)
            .collect()
    }
}

impl Scenario for ActuatorModel {
    fn command(&mut self, _t_s: f64, tau_nm: &mut [f64]) {
        let n = tau_nm.len();
        if self.delay > 0 {
            let row = &mut self.ring[self.head * n..(self.head + 1) * n];
            for (r, t) in row.iter_mut().zip(tau_nm.iter_mut()) {
                std::mem::swap(r, t);
            }
            self.head = (self.head + 1) % self.delay;
        }
        if let Some(a) = self.lag_a {
            for (y, t) in self.lagged.iter_mut().zip(tau_nm.iter_mut()) {
                *y += a * (*t - *y);
                *t = *y;
            }
        }
        for j in 0..n {
            self.limited[j] = false;
            if let Some(limit) = &self.limit_nm {
                let clamped = tau_nm[j].clamp(-limit[j], limit[j]);
                // NaN stays NaN: the loop reports a non-finite torque.
                self.limited[j] = clamped != tau_nm[j] && !tau_nm[j].is_nan();
                if !tau_nm[j].is_nan() {
                    tau_nm[j] = clamped;
                }
            }
            self.last[j] = tau_nm[j];
        }
    }

    fn before_step(&mut self, _t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        let applied = plant.applied_torque();
        for (j, (&a, &c)) in applied.iter().zip(&self.last).enumerate() {
            let cut = (a - c).abs() > 1e-12 * (1.0 + c.abs());
            if self.limited[j] || cut {
                self.saturated_steps[j] += 1;
            }
        }
        self.steps += 1;
        Ok(())
    }
}
