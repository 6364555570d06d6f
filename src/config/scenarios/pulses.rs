//! `[scenario.pulses]`: random pulses of external joint torque (MuJoCo's `qfrc_applied`), as
//! RealAIGym's perturbations: seeded times, widths, amplitudes, joints and signs.
//!
//! The pulses arrive as a Poisson process of `rate_hz` pulses per second over the whole arm:
//! pulse i starts at t_i = t_{i−1} + g_i (t_0 = 0), g_i exponential of mean 1 / `rate_hz`; it
//! acts on one joint drawn uniformly, with a sign + or − of equal chance, an amplitude drawn
//! uniformly in `amplitude_nm` and a width drawn uniformly in `width_s` (a number: that value;
//! `[min, max]`: a range). Per pulse the draws are, in this order: g, joint, sign, amplitude,
//! width, from ChaCha8 seeded with `seed` on stream [`STREAM`] ([`PulseTrain`] replays them).
//! A pulse is rectangular and held over whole control steps: it is on at the control steps
//! whose start t_k falls in [t_i, t_i + w_i) (a pulse narrower than a control period may fall
//! between two and never act); pulses that overlap add up.
//!
//! The torque is added to what the other scenarios put into the external torque (the built-in
//! `[scenario.disturbance]` runs before): the hook reads the external torque in force through
//! [`Plant::snapshot`] and writes the sum, and when no pulse is on it gives back what the
//! others left. With `rate_hz = 0` it never touches the plant.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::registry::ScenarioEntry;
use crate::config::{check_range, ConfigError, Range, Table};
use crate::plant::{Plant, PlantError, Snapshot};
use crate::scenario::Scenario;

/// A value drawn uniformly in a range, or a fixed one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Span {
    /// Always this value.
    One(f64),
    /// Uniform in [min, max].
    Range([f64; 2]),
}

impl Span {
    /// The smallest and the largest value.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Span::One(v) => (v, v),
            Span::Range([lo, hi]) => (lo, hi),
        }
    }

    fn check(&self, origin: &str, key: &str, range: Range) -> Result<(), ConfigError> {
        match *self {
            Span::One(v) => check_range(origin, key, v, range, None),
            Span::Range([lo, hi]) => {
                check_range(origin, &format!("{key}[0]"), lo, range, None)?;
                check_range(origin, &format!("{key}[1]"), hi, range, None)?;
                if lo > hi {
                    return Err(ConfigError::Key {
                        origin: origin.to_string(),
                        key: key.to_string(),
                        message: format!("must be [min, max] with min <= max, got [{lo}, {hi}]"),
                    });
                }
                Ok(())
            }
        }
    }
}

/// `[scenario.pulses]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulsesConfig {
    /// Mean number of pulses per second over the whole arm (Hz, ≥ 0, at most
    /// [`MAX_RATE_HZ`]; default 1; 0: none).
    #[serde(default = "one")]
    pub rate_hz: f64,
    /// Each pulse's width (s, > 0): a number, or `[min, max]` drawn uniformly (default 0.05).
    #[serde(default = "width")]
    pub width_s: Span,
    /// Each pulse's amplitude (N m, ≥ 0; its sign is drawn): a number, or `[min, max]` drawn
    /// uniformly (default 10).
    #[serde(default = "amplitude")]
    pub amplitude_nm: Span,
    /// The generator's seed (set to each cell's seed in a compare study; default 1).
    #[serde(default = "seed_one")]
    pub seed: u64,
}

fn one() -> f64 {
    1.0
}
fn width() -> Span {
    Span::One(0.05)
}
fn amplitude() -> Span {
    Span::One(10.0)
}
fn seed_one() -> u64 {
    1
}

impl Default for PulsesConfig {
    fn default() -> Self {
        PulsesConfig {
            rate_hz: one(),
            width_s: width(),
            amplitude_nm: amplitude(),
            seed: seed_one(),
        }
    }
}

/// The largest `rate_hz` a table may give.
pub const MAX_RATE_HZ: f64 = 1e4;

impl Table for PulsesConfig {
    const NAME: &'static str = "scenario.pulses";
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_range(
            origin,
            "scenario.pulses.rate_hz",
            self.rate_hz,
            Range::NonNegative,
            Some(MAX_RATE_HZ),
        )?;
        self.width_s
            .check(origin, "scenario.pulses.width_s", Range::Positive)?;
        self.amplitude_nm
            .check(origin, "scenario.pulses.amplitude_nm", Range::NonNegative)
    }
}

/// The generator's stream: the sensor noise draws on stream 0, the disturbance on 1 and the
/// torque noise on 2 of the same seed; the pulses on 3.
pub const STREAM: u64 = 3;

/// One pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// When it starts (s).
    pub start_s: f64,
    /// How long it lasts (s).
    pub width_s: f64,
    /// The joint it acts on (0: joint 1).
    pub joint: usize,
    /// Its torque, with its sign (N m).
    pub torque_nm: f64,
}

impl Pulse {
    /// Whether it is on at the control step that starts at `t_s` (half a nanosecond of slack:
    /// t_k = k dt is not exact in binary).
    pub fn on_at(&self, t_s: f64) -> bool {
        t_s + 1e-9 >= self.start_s && t_s + 1e-9 < self.start_s + self.width_s
    }
}

/// The seeded sequence of pulses, in the order of their start times (endless when the rate
/// is > 0, empty when it is 0).
#[derive(Debug, Clone)]
pub struct PulseTrain {
    rate_hz: f64,
    width_s: (f64, f64),
    amplitude_nm: (f64, f64),
    joints: usize,
    rng: ChaCha8Rng,
    t_s: f64,
}

impl PulseTrain {
    /// The pulses of a table on an arm of `joints` joints.
    pub fn new(config: &PulsesConfig, joints: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        rng.set_stream(STREAM);
        PulseTrain {
            rate_hz: config.rate_hz,
            width_s: config.width_s.bounds(),
            amplitude_nm: config.amplitude_nm.bounds(),
            joints,
            rng,
            t_s: 0.0,
        }
    }
}

impl Iterator for PulseTrain {
    type Item = Pulse;
    fn next(&mut self) -> Option<Pulse> {
        if self.rate_hz <= 0.0 || self.joints == 0 {
            return None;
        }
        let uniform = |rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)| lo + (hi - lo) * rng.gen::<f64>();
        // 1 − u in (0, 1]: ln never sees 0.
        let gap = -(1.0 - self.rng.gen::<f64>()).ln() / self.rate_hz;
        self.t_s += gap;
        let joint = self.rng.gen_range(0..self.joints);
        let sign = if self.rng.gen::<bool>() { 1.0 } else { -1.0 };
        let amplitude = uniform(&mut self.rng, self.amplitude_nm);
        let width_s = uniform(&mut self.rng, self.width_s);
        Some(Pulse {
            start_s: self.t_s,
            width_s,
            joint,
            torque_nm: sign * amplitude,
        })
    }
}

/// The hook: the pulses on at each control step, added to the external torque in force.
#[derive(Debug, Clone)]
pub struct Pulses {
    train: PulseTrain,
    next: Option<Pulse>,
    active: Vec<Pulse>,
    mine: Vec<f64>,
    others: Vec<f64>,
    written: Vec<f64>,
    pushing: bool,
    snapshot: Snapshot,
}

impl Pulses {
    /// The pulses of a table on an arm of `joints` joints.
    pub fn new(config: &PulsesConfig, joints: usize) -> Self {
        let mut train = PulseTrain::new(config, joints);
        let next = train.next();
        Pulses {
            train,
            next,
            // Room for many overlapping pulses, so that the loop does not allocate.
            active: Vec::with_capacity(64),
            mine: vec![0.0; joints],
            others: vec![0.0; joints],
            written: vec![0.0; joints],
            pushing: false,
            // Sized beyond any plant's state and parameters, so that reading it never
            // allocates.
            snapshot: Snapshot {
                q: Vec::with_capacity(joints),
                dq: Vec::with_capacity(joints),
                torque: Vec::with_capacity(joints),
                external: Vec::with_capacity(joints),
                engine: Vec::with_capacity(8 * joints + 8),
                params: Vec::with_capacity(16 * joints + 16),
                ..Snapshot::default()
            },
        }
    }

    /// The pulses' torque in force (N m per joint), without the others' external torque.
    pub fn torque(&self) -> &[f64] {
        &self.mine
    }
}

impl Scenario for Pulses {
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        while let Some(p) = self.next.filter(|p| t_s + 1e-9 >= p.start_s) {
            self.active.push(p);
            self.next = self.train.next();
        }
        self.active.retain(|p| p.on_at(t_s));
        let on = !self.active.is_empty();
        if !on && !self.pushing {
            return Ok(());
        }
        self.mine.fill(0.0);
        for p in &self.active {
            self.mine[p.joint] += p.torque_nm;
        }
        // What the others put in force: as last seen if nobody wrote since this hook did.
        plant.snapshot(&mut self.snapshot);
        if !(self.pushing && self.snapshot.external == self.written) {
            self.others.copy_from_slice(&self.snapshot.external);
        }
        for j in 0..self.written.len() {
            self.written[j] = self.others[j] + self.mine[j];
        }
        plant.set_external_torque(&self.written);
        self.pushing = on;
        Ok(())
    }
}

/// The levels of the pulses (`smfel compare --levels`): the amplitude from 0 to 50 N m, the
/// table's defaults otherwise (1 pulse a second on the whole arm, 50 ms wide, the sign drawn).
pub const LEVELS: crate::scenario::LevelMap = crate::scenario::LevelMap {
    keys: &[
        crate::scenario::LevelKey {
            key: "scenario.pulses.amplitude_nm",
            unit: "N m",
            at_zero: 0.0,
            at_max: 50.0,
            at_max_below: None,
        },
    ],
    seeded: true,
};

/// The registry's entry (not in the default study).
pub fn entry() -> ScenarioEntry {
    ScenarioEntry::new(
        "random pulses of external torque at seeded Poisson times",
        |t: &PulsesConfig, ctx| Ok(Pulses::new(t, ctx.robot.dof())),
    )
}
