//! An external joint torque through the plant's `qfrc_applied`: a step, an impulse, a sinusoid
//! or seeded white noise, held over each control step.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{gaussian, Scenario};
use crate::plant::{Plant, PlantError};

/// The disturbance of the default study (`smfel compare`, scenario `disturbance`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceMagnitude {
    /// Its shape.
    pub kind: DisturbanceKind,
    /// Its amplitude A on every joint (N m).
    pub torque_nm: f64,
    /// When it starts, as a fraction of the run's duration.
    pub start_fraction: f64,
    /// Its frequency (Hz; used by a sinusoid).
    pub frequency_hz: f64,
}

/// The default study's disturbance: a step of 20 N m on every joint from half the run on.
pub const DEFAULT_MAGNITUDE: DisturbanceMagnitude = DisturbanceMagnitude {
    kind: DisturbanceKind::Step,
    torque_nm: 20.0,
    start_fraction: 0.5,
    frequency_hz: 1.0,
};

/// The levels of the disturbance (`smfel compare --levels`): a step on every joint from half
/// the run on, from 0 to ±40 N m (both signs: + pushes the way gravity does on the paper arm).
pub const LEVELS: super::LevelMap = super::LevelMap {
    keys: &[super::LevelKey {
        key: "scenario.disturbance.torque_nm",
        unit: "N m",
        at_zero: 0.0,
        at_max: 40.0,
        at_max_below: Some(-40.0),
    }],
    seeded: false,
};

/// The shape of a disturbance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// d(t) = A from the start time on (for the duration, if given).
    #[default]
    Step,
    /// d(t) = A over the duration (default one control period): an impulse A · duration (N m s).
    Impulse,
    /// d(t) = A sin(2π f (t − start)).
    Sinusoid,
    /// d(t) = A · n_k, n_k standard normal, a new sample each control step (seeded).
    Noise,
}

/// `[scenario.disturbance]` bound to an arm.
#[derive(Debug, Clone)]
pub struct Disturbance {
    kind: DisturbanceKind,
    torque_nm: Vec<f64>,
    start_s: f64,
    end_s: f64,
    frequency_hz: f64,
    rng: ChaCha8Rng,
    now: Vec<f64>,
    active: bool,
}

impl Disturbance {
    /// A disturbance of `kind` with amplitude `torque_nm` per joint, acting from `start_s`
    /// for `duration_s` (or to the end).
    pub fn new(
        kind: DisturbanceKind,
        torque_nm: Vec<f64>,
        start_s: f64,
        duration_s: Option<f64>,
        frequency_hz: f64,
        seed: u64,
    ) -> Self {
        let n = torque_nm.len();
        Disturbance {
            kind,
            torque_nm,
            start_s,
            end_s: duration_s.map_or(f64::INFINITY, |d| start_s + d),
            frequency_hz,
            rng: disturbance_rng(seed),
            now: vec![0.0; n],
            active: false,
        }
    }

    /// The external torque in force (N m).
    pub fn torque(&self) -> &[f64] {
        &self.now
    }
}

impl Scenario for Disturbance {
    /// Sets the plant's external torque for the control step starting at `t_s`.
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        // Half a nanosecond of slack: t_k = k dt is not exact in binary.
        let on = t_s + 1e-9 >= self.start_s && t_s + 1e-9 < self.end_s;
        if !on && !self.active {
            return Ok(());
        }
        for (j, d) in self.now.iter_mut().enumerate() {
            let a = self.torque_nm[j];
            *d = match (on, self.kind) {
                (false, _) => 0.0,
                (true, DisturbanceKind::Step | DisturbanceKind::Impulse) => a,
                (true, DisturbanceKind::Sinusoid) => {
                    a * (std::f64::consts::TAU * self.frequency_hz * (t_s - self.start_s)).sin()
                }
                (true, DisturbanceKind::Noise) => a * gaussian(&mut self.rng),
            };
        }
        self.active = on;
        plant.set_external_torque(&self.now);
        Ok(())
    }
}

/// The disturbance's generator: ChaCha8 seeded with `seed` on its own stream (1), so that a
/// sensor-noise scenario with the same seed (stream 0) draws independent numbers.
fn disturbance_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn the_disturbance_draws_apart_from_sensor_noise_of_the_same_seed() {
        // The sensor noise's generator is ChaCha8 seeded the same way on stream 0.
        let mut noise = ChaCha8Rng::seed_from_u64(7);
        let mut dist = disturbance_rng(7);
        let a: Vec<u64> = (0..64).map(|_| noise.next_u64()).collect();
        let b: Vec<u64> = (0..64).map(|_| dist.next_u64()).collect();
        assert!(
            a.iter().all(|x| !b.contains(x)),
            "no shared draws, shifted or not"
        );
        let mut again = disturbance_rng(7);
        assert!(b.iter().all(|x| *x == again.next_u64()), "reproducible");
    }
}
