//! Sensor noise: seeded Gaussian noise on the q and q̇ the controller sees, then an optional
//! first-order low-pass filter y_k = y_{k−1} + a (x_k − y_{k−1}), a = 1 − exp(−2π f_c dt)
//! (started at the first sample). The plant's true state is untouched.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{gaussian, Scenario};

/// The sensor noise of the default study (`smfel compare`, scenario `sensor_noise`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseMagnitude {
    /// σ of the noise on every measured angle (rad).
    pub q_std_rad: f64,
    /// σ of the noise on every measured velocity (rad/s).
    pub dq_std_rad_s: f64,
}

/// The default study's sensor noise: σ = 1 mrad on q and 10 mrad/s on q̇, no filter.
pub const DEFAULT_MAGNITUDE: NoiseMagnitude = NoiseMagnitude {
    q_std_rad: 0.001,
    dq_std_rad_s: 0.01,
};

/// The levels of the sensor noise (`smfel compare --levels`): σ on q̇ from 0 to 0.5 rad/s
/// (RealAIGym's velocity noise) and σ on q from 0 to 2 mrad, together, no filter.
pub const LEVELS: super::LevelMap = super::LevelMap {
    keys: &[
        super::LevelKey {
            key: "scenario.sensor_noise.dq_std_rad_s",
            unit: "rad/s",
            at_zero: 0.0,
            at_max: 0.5,
            at_max_below: None,
        },
        super::LevelKey {
            key: "scenario.sensor_noise.q_std_rad",
            unit: "rad",
            at_zero: 0.0,
            at_max: 0.002,
            at_max_below: None,
        },
    ],
    seeded: false,
};

/// `[scenario.sensor_noise]` bound to an arm.
#[derive(Debug, Clone)]
pub struct SensorNoise {
    q_std_rad: Vec<f64>,
    dq_std_rad_s: Vec<f64>,
    /// The filter coefficient a, if filtered.
    alpha: Option<f64>,
    rng: ChaCha8Rng,
    yq: Vec<f64>,
    ydq: Vec<f64>,
    started: bool,
}

impl SensorNoise {
    /// Noise of these standard deviations per joint, filtered at `cutoff_hz` if given, for a
    /// loop of period `dt_s`.
    pub fn new(
        q_std_rad: Vec<f64>,
        dq_std_rad_s: Vec<f64>,
        cutoff_hz: Option<f64>,
        dt_s: f64,
        seed: u64,
    ) -> Self {
        let n = q_std_rad.len();
        SensorNoise {
            q_std_rad,
            dq_std_rad_s,
            alpha: cutoff_hz.map(|fc| 1.0 - (-std::f64::consts::TAU * fc * dt_s).exp()),
            rng: ChaCha8Rng::seed_from_u64(seed),
            yq: vec![0.0; n],
            ydq: vec![0.0; n],
            started: false,
        }
    }
}

impl Scenario for SensorNoise {
    fn measure(&mut self, _t_s: f64, q: &mut [f64], dq: &mut [f64]) {
        for j in 0..q.len() {
            q[j] += self.q_std_rad[j] * gaussian(&mut self.rng);
            dq[j] += self.dq_std_rad_s[j] * gaussian(&mut self.rng);
        }
        if let Some(a) = self.alpha {
            if !self.started {
                self.yq.copy_from_slice(q);
                self.ydq.copy_from_slice(dq);
            }
            for (y, x) in self.yq.iter_mut().zip(q.iter_mut()) {
                *y += a * (*x - *y);
                *x = *y;
            }
            for (y, x) in self.ydq.iter_mut().zip(dq.iter_mut()) {
                *y += a * (*x - *y);
                *x = *y;
            }
        }
        self.started = true;
    }
}
