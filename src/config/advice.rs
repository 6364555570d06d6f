//! Advice for a new arm: what will spoil a run, found before it runs.
//!
//! [`advise`] reads the model and the configuration (the defaults, the preset, `--config` and
//! `--set`, as a run would use them) and lists, as typed [`Advice`] items:
//!
//! * **the control period** ([`Advice::ControlPeriod`]): `sim.dt_s` must be a whole multiple
//!   k ≥ 1 of the model's `<option timestep>` (within 1e-9 relative, the loop's own test,
//!   [`crate::sim::substeps`]), or the run refuses it. The fix names both ways: `sim.dt_s =
//!   k × timestep` (the nearest k) or `<option timestep = dt_s / m>` (m = ⌈dt_s / timestep⌉, the
//!   nearest timestep below today's that divides `sim.dt_s`).
//! * **motors too weak for the reference** ([`Advice::MotorRange`]): per joint whose motor is
//!   `ctrllimited` (and clamping is on), the share of the reference's samples whose ideal
//!   torque τ*_j (inverse dynamics of the chain model along q_des, q̇_des, q̈_des,
//!   [`crate::log::ideal`]) leaves gear × ctrlrange, with max |τ*_j| and the limit: those
//!   samples the arm cannot follow, whatever the controller.
//! * **joint limits the reference crosses** ([`Advice::JointRange`]): per joint with a range
//!   MuJoCo enforces (`limited`, and neither the limit nor the constraint flag disabled), the
//!   share of samples where q_des leaves [lo, hi], by how much at most, and when first.
//! * **possible contacts** ([`Advice::Contact`]): at the reference's poses (q = q_des every
//!   [`CONTACT_SAMPLE_S`] = 10 ms, q̇ = 0), MuJoCo's own collision detection
//!   ([`crate::mujoco::Data::fwd_position`], which applies contype/conaffinity, the parent
//!   filter, `<exclude>` and the margins as a run does) finds contacts; each pair of geoms is
//!   reported once, with its bodies, the first time, the share of poses and the deepest
//!   distance. A model that disables contacts (or the constraint solver) has none.
//!
//! **The horizon** is the run's: the reference over the first min(`sim.duration_s`,
//! [`HORIZON_S`] = 30 s) (the design's horizon, [`super::design`], caps it, so that a long run's
//! advice stays cheap), τ* and q_des every [`SAMPLE_S`] = 1 ms. With `[[phases]]`, each phase's
//! own reference is checked over the phase's first min(length, 30 s), at the run's absolute
//! times, and each item comes wrapped in [`Advice::InPhase`] (`phases[1] (240–270 s): …`); a
//! phase whose reference table is that of an earlier phase is not checked again. Without a
//! reference only the control period is checked.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use super::{show, Config, ConfigError, Joints};
use crate::dynamics::Chain;
use crate::log::ideal::IdealTorque;
use crate::mujoco::{Data, DisableFlag, MjError, Model};
use crate::robot::{ModelError, Robot};
use crate::trajectory::Reference;

pub use super::design::{HORIZON_S, SAMPLE_S};

/// The reference's poses are checked for contacts every 10 ms (s).
pub const CONTACT_SAMPLE_S: f64 = 1e-2;

/// Why [`advise`] could not read the model or the reference.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AdviceError {
    /// MuJoCo failed (the data could not be made, or a pose raised a warning).
    #[error("{0}")]
    Engine(#[from] MjError),
    /// The model is not a supported arm.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The reference does not bind to the arm.
    #[error("{0}")]
    Config(#[from] ConfigError),
}

/// One thing that will spoil a run, with its numbers and its fix (see the module docs).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Advice {
    /// `sim.dt_s` is not a whole multiple of the model's timestep: the run refuses it.
    ControlPeriod {
        /// `sim.dt_s` (s).
        dt_s: f64,
        /// The model's `opt.timestep` (s).
        timestep_s: f64,
        /// The nearest whole multiple of the timestep, k × timestep, k ≥ 1 (s): a fix.
        fix_dt_s: f64,
        /// The nearest timestep below today's that divides `sim.dt_s`, dt_s / ⌈dt_s /
        /// timestep⌉ (s): the other fix.
        fix_timestep_s: f64,
    },
    /// The motor of `joint` cannot give the torque the reference needs on part of it.
    MotorRange {
        /// The joint's name.
        joint: String,
        /// The motor's name.
        actuator: String,
        /// gear × ctrlrange, ordered (N m).
        limit_nm: (f64, f64),
        /// The smallest and the largest τ*_j along the reference (N m).
        tau_star_nm: (f64, f64),
        /// The motor's gear (torque per unit of control).
        gear: f64,
        /// The share of samples whose τ*_j leaves the limit, in (0, 1].
        share: f64,
        /// The sampled length of the reference (s, [`horizon_s`]).
        horizon_s: f64,
    },
    /// The reference leaves the range of a limited `joint`.
    JointRange {
        /// The joint's name.
        joint: String,
        /// The joint's range `[lo, hi]` (rad).
        range_rad: (f64, f64),
        /// The smallest and the largest q_des_j along the reference (rad).
        q_des_rad: (f64, f64),
        /// How far q_des_j goes beyond the range at most (rad, > 0).
        beyond_rad: f64,
        /// The share of samples outside the range, in (0, 1].
        share: f64,
        /// The first time outside (s).
        first_t_s: f64,
        /// The sampled length of the reference (s, [`horizon_s`]).
        horizon_s: f64,
    },
    /// MuJoCo finds a contact between two geoms at a pose of the reference.
    Contact {
        /// The first geom's name (`#id` when unnamed).
        geom1: String,
        /// Its body's name.
        body1: String,
        /// The second geom's name.
        geom2: String,
        /// Its body's name.
        body2: String,
        /// The first pose in contact (s).
        first_t_s: f64,
        /// The share of the poses in contact, in (0, 1].
        share: f64,
        /// The smallest signed distance MuJoCo reported (m; negative: penetration).
        min_dist_m: f64,
    },
    /// An item found along the reference of one phase of `[[phases]]`.
    InPhase {
        /// The phase, as `phases[i]` counts (from 0).
        phase: usize,
        /// The phase's start (s).
        start_s: f64,
        /// The phase's end (s).
        end_s: f64,
        /// What was found (never itself `InPhase`).
        item: Box<Advice>,
    },
}

impl Advice {
    /// The kind, as a short name: `control_period`, `motor_range`, `joint_range`, `contact`.
    pub fn kind(&self) -> &'static str {
        match self {
            Advice::ControlPeriod { .. } => "control_period",
            Advice::MotorRange { .. } => "motor_range",
            Advice::JointRange { .. } => "joint_range",
            Advice::Contact { .. } => "contact",
            Advice::InPhase { item, .. } => item.kind(),
        }
    }

    /// The joint the item is about, where there is one.
    pub fn joint(&self) -> Option<&str> {
        match self {
            Advice::MotorRange { joint, .. } | Advice::JointRange { joint, .. } => Some(joint),
            Advice::InPhase { item, .. } => item.joint(),
            _ => None,
        }
    }

    /// What to change, in words.
    pub fn fix(&self) -> String {
        match self {
            Advice::ControlPeriod {
                timestep_s,
                fix_dt_s,
                fix_timestep_s,
                ..
            } => format!(
                "set sim.dt_s = {} ({} x timestep) or <option timestep=\"{}\"/> in the model",
                show(*fix_dt_s),
                (fix_dt_s / timestep_s).round(),
                show(*fix_timestep_s)
            ),
            Advice::MotorRange {
                limit_nm,
                tau_star_nm,
                gear,
                ..
            } => {
                // Today's control range joined with the one τ* needs, in control units.
                let ctrl = |(x, y): (f64, f64)| {
                    let (a, b) = (x / gear, y / gear);
                    (a.min(b), a.max(b))
                };
                let (now, need) = (ctrl(*limit_nm), ctrl(*tau_star_nm));
                format!(
                    "widen its ctrlrange to at least \"{} {}\" (gear {}), or ask the reference \
                     for less torque",
                    short(now.0.min(need.0)),
                    short(now.1.max(need.1)),
                    show(*gear)
                )
            }
            Advice::JointRange { q_des_rad, .. } => format!(
                "widen its range to at least \"{} {}\", or keep the reference inside it \
                 (trajectory.offset_rad, trajectory.amplitude_rad)",
                short(q_des_rad.0),
                short(q_des_rad.1)
            ),
            Advice::Contact { geom1, geom2, .. } => format!(
                "set contype=\"0\" conaffinity=\"0\" on geom {geom1} or {geom2}, exclude \
                 their bodies (<contact><exclude>), disable contacts (<flag contact=\"disable\"/>) \
                 or keep the reference away"
            ),
            Advice::InPhase { item, .. } => item.fix(),
        }
    }
}

/// A number for a message, 4 significant decimals.
fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:.3e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.into()
        }
    }
}

fn percent(share: f64) -> String {
    format!("{:.1} %", 100.0 * share)
}

impl fmt::Display for Advice {
    /// One line: what, where, the numbers, then the fix (`smfel config` prefixes `warning: `).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Advice::ControlPeriod {
                dt_s, timestep_s, ..
            } => write!(
                f,
                "sim.dt_s = {} s is not a whole multiple of the model timestep {} s (ratio {}), \
                 so a run refuses it: {}",
                show(*dt_s),
                show(*timestep_s),
                short(dt_s / timestep_s),
                self.fix()
            ),
            Advice::MotorRange {
                joint,
                actuator,
                limit_nm,
                tau_star_nm,
                share,
                horizon_s,
                ..
            } => write!(
                f,
                "joint '{joint}': motor '{actuator}' gives gear x ctrlrange = [{}, {}] N m, and the \
                 reference's ideal torque tau* spans [{}, {}] N m: {} of the reference (its first \
                 {} s, 1 ms samples) needs more than the motor gives: {}",
                short(limit_nm.0),
                short(limit_nm.1),
                short(tau_star_nm.0),
                short(tau_star_nm.1),
                percent(*share),
                short(*horizon_s),
                self.fix()
            ),
            Advice::JointRange {
                joint,
                range_rad,
                q_des_rad,
                beyond_rad,
                share,
                first_t_s,
                horizon_s,
            } => write!(
                f,
                "joint '{joint}': the reference q_des spans [{}, {}] rad and leaves the joint's \
                 range [{}, {}] rad by up to {} rad, {} of its first {} s, first at t = {} s: {}",
                short(q_des_rad.0),
                short(q_des_rad.1),
                short(range_rad.0),
                short(range_rad.1),
                short(*beyond_rad),
                percent(*share),
                short(*horizon_s),
                short(*first_t_s),
                self.fix()
            ),
            Advice::Contact {
                geom1,
                body1,
                geom2,
                body2,
                first_t_s,
                share,
                min_dist_m,
            } => write!(
                f,
                "geom {geom1} (body '{body1}') and geom {geom2} (body '{body2}') are in contact \
                 along the reference: first at t = {} s, in {} of the poses (every 10 ms), \
                 distance down to {} m: {}",
                short(*first_t_s),
                percent(*share),
                short(*min_dist_m),
                self.fix()
            ),
            Advice::InPhase {
                phase,
                start_s,
                end_s,
                item,
            } => write!(
                f,
                "phases[{phase}] ({}–{} s): {item}",
                short(*start_s),
                short(*end_s)
            ),
        }
    }
}

/// The sampled length of the reference for `config`: min(`sim.duration_s`, [`HORIZON_S`]) (s).
pub fn horizon_s(config: &Config) -> f64 {
    config.sim.duration_s.min(HORIZON_S)
}

/// The control-period item, if `sim.dt_s` is not a whole multiple of `timestep_s`.
pub fn control_period(dt_s: f64, timestep_s: f64) -> Option<Advice> {
    if crate::sim::substeps(dt_s, timestep_s).is_ok() {
        return None;
    }
    let ratio = dt_s / timestep_s;
    if !(ratio.is_finite() && timestep_s > 0.0) {
        return None;
    }
    Some(Advice::ControlPeriod {
        dt_s,
        timestep_s,
        fix_dt_s: ratio.round().max(1.0) * timestep_s,
        fix_timestep_s: dt_s / ratio.ceil().max(1.0),
    })
}

/// `geom 'name'`'s name part: `'name'`, or `#id` when unnamed.
fn quoted(name: &str, id: usize) -> String {
    if name.is_empty() {
        format!("#{id}")
    } else {
        format!("'{name}'")
    }
}

/// Everything [`advise`]'s module docs list, for `config` on `model`, in this order: the
/// control period, then per joint its motor and its range, then the contacts by first time.
pub fn advise(model: &Model, config: &Config) -> Result<Vec<Advice>, AdviceError> {
    let mut out = Vec::new();
    out.extend(control_period(config.sim.dt_s, model.timestep_s()));
    if !config.phases.is_empty() {
        let robot = Robot::from_model(model)?;
        let names = robot.joint_names();
        let phases = config.bind_phases(model.path(), &names)?;
        for (i, p) in phases.iter().enumerate() {
            if phases[..i].iter().any(|q| q.table == p.table) {
                continue;
            }
            let horizon = (p.end_s - p.start_s).min(HORIZON_S);
            for item in along(model, &robot, &p.reference, p.start_s, horizon)? {
                out.push(Advice::InPhase {
                    phase: i,
                    start_s: p.start_s,
                    end_s: p.end_s,
                    item: Box::new(item),
                });
            }
        }
        return Ok(out);
    }
    let Some(trajectory) = &config.trajectory else {
        return Ok(out);
    };
    let robot = Robot::from_model(model)?;
    let names = robot.joint_names();
    let joints = Joints {
        origin: &config.origin,
        model: model.path(),
        names: &names,
    };
    let reference = trajectory.bind(&joints)?;
    out.extend(along(model, &robot, &reference, 0.0, horizon_s(config))?);
    Ok(out)
}

/// The motor, joint-range and contact items along `reference` over `[from_s, from_s +
/// horizon_s]` (see the module docs).
fn along(
    model: &Model,
    robot: &Robot,
    reference: &dyn Reference,
    from_s: f64,
    horizon: f64,
) -> Result<Vec<Advice>, AdviceError> {
    let mut out = Vec::new();
    let names = robot.joint_names();
    let n = robot.dof();
    let steps = (horizon / SAMPLE_S).round() as usize;
    let limits_on = !model.disabled(DisableFlag::Limit) && !model.disabled(DisableFlag::Constraint);
    let ranges = model.jnt_range();
    // Per joint: τ* min/max and samples outside the motor; q min/max, samples outside the
    // range, the largest excursion and the first time.
    let torque_limit: Vec<Option<(f64, f64)>> = robot
        .actuators
        .iter()
        .map(|a| {
            a.ctrl_range.map(|(lo, hi)| {
                let (x, y) = (a.gear * lo, a.gear * hi);
                (x.min(y), x.max(y))
            })
        })
        .collect();
    let joint_range: Vec<Option<(f64, f64)>> = robot
        .joints
        .iter()
        .map(|j| (limits_on && j.limited).then(|| (ranges[j.id][0], ranges[j.id][1])))
        .collect();
    let mut tau_span = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
    let mut tau_out = vec![0usize; n];
    let mut q_span = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
    let mut q_out = vec![0usize; n];
    let mut q_beyond = vec![0.0f64; n];
    let mut q_first = vec![f64::NAN; n];
    let mut ideal = IdealTorque::new(Chain::new(robot));
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..=steps {
        let t = from_s + k as f64 * SAMPLE_S;
        reference.sample(t, &mut q, &mut dq, &mut ddq);
        let tau = ideal.at(reference, t);
        for j in 0..n {
            let (lo, hi) = &mut tau_span[j];
            *lo = lo.min(tau[j]);
            *hi = hi.max(tau[j]);
            if let Some((a, b)) = torque_limit[j] {
                if !(a..=b).contains(&tau[j]) {
                    tau_out[j] += 1;
                }
            }
            let (lo, hi) = &mut q_span[j];
            *lo = lo.min(q[j]);
            *hi = hi.max(q[j]);
            if let Some((a, b)) = joint_range[j] {
                let beyond = (a - q[j]).max(q[j] - b);
                if beyond > 0.0 {
                    q_out[j] += 1;
                    q_beyond[j] = q_beyond[j].max(beyond);
                    if q_first[j].is_nan() {
                        q_first[j] = t;
                    }
                }
            }
        }
    }
    let samples = (steps + 1) as f64;
    for j in 0..n {
        if let (Some(limit), true) = (torque_limit[j], tau_out[j] > 0) {
            let a = &robot.actuators[j];
            out.push(Advice::MotorRange {
                joint: names[j].clone(),
                actuator: a.name.clone(),
                limit_nm: limit,
                tau_star_nm: tau_span[j],
                gear: a.gear,
                share: tau_out[j] as f64 / samples,
                horizon_s: horizon,
            });
        }
        if let (Some(range), true) = (joint_range[j], q_out[j] > 0) {
            out.push(Advice::JointRange {
                joint: names[j].clone(),
                range_rad: range,
                q_des_rad: q_span[j],
                beyond_rad: q_beyond[j],
                share: q_out[j] as f64 / samples,
                first_t_s: q_first[j],
                horizon_s: horizon,
            });
        }
    }
    out.extend(contacts(model, robot, reference, from_s, horizon)?);
    Ok(out)
}

/// The contacts MuJoCo finds at the reference's poses, one item per pair of geoms, by first
/// time (see the module docs).
fn contacts(
    model: &Model,
    robot: &Robot,
    reference: &dyn Reference,
    from_s: f64,
    horizon_s: f64,
) -> Result<Vec<Advice>, AdviceError> {
    if model.disabled(DisableFlag::Contact) || model.disabled(DisableFlag::Constraint) {
        return Ok(Vec::new());
    }
    let n = robot.dof();
    let mut data = Data::new(Arc::new(model.duplicate()?))?;
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let poses = (horizon_s / CONTACT_SAMPLE_S).round() as usize;
    // (geom1, geom2) -> (first time, poses in contact, smallest distance).
    let mut found: BTreeMap<(usize, usize), (f64, usize, f64)> = BTreeMap::new();
    let mut seen = Vec::new();
    for k in 0..=poses {
        let t = from_s + k as f64 * CONTACT_SAMPLE_S;
        reference.sample(t, &mut q, &mut dq, &mut ddq);
        for (joint, qj) in robot.joints.iter().zip(&q) {
            data.qpos_mut()[joint.qpos_adr] = *qj;
        }
        data.qvel_mut().fill(0.0);
        data.fwd_position()?;
        seen.clear();
        for i in 0..data.ncon() {
            let Some(c) = data.contact(i) else { break };
            let key = (c.geom1.min(c.geom2), c.geom1.max(c.geom2));
            let entry = found.entry(key).or_insert((t, 0, f64::INFINITY));
            entry.2 = entry.2.min(c.dist_m);
            if !seen.contains(&key) {
                seen.push(key);
                entry.1 += 1;
            }
        }
    }
    let body_of = |g: usize| {
        let b = usize::try_from(model.geom_bodyid()[g]).unwrap_or(0);
        let name = model.body_name(b);
        if name.is_empty() {
            format!("#{b}")
        } else {
            name.to_string()
        }
    };
    let mut items: Vec<_> = found.into_iter().collect();
    items.sort_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(a.0.cmp(&b.0)));
    Ok(items
        .into_iter()
        .map(|((g1, g2), (first, count, dist))| Advice::Contact {
            geom1: quoted(model.geom_name(g1), g1),
            body1: body_of(g1),
            geom2: quoted(model.geom_name(g2), g2),
            body2: body_of(g2),
            first_t_s: first,
            share: count as f64 / (poses + 1) as f64,
            min_dist_m: dist,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_control_period_fix_divides() {
        assert_eq!(control_period(1e-3, 1e-3), None);
        assert_eq!(control_period(1e-3, 5e-4), None);
        let Some(Advice::ControlPeriod {
            fix_dt_s,
            fix_timestep_s,
            ..
        }) = control_period(1e-3, 7e-4)
        else {
            panic!("0.001 / 0.0007 is not whole");
        };
        assert!((fix_dt_s - 7e-4).abs() < 1e-15, "{fix_dt_s}");
        assert!((fix_timestep_s - 5e-4).abs() < 1e-15, "{fix_timestep_s}");
        assert!(crate::sim::substeps(fix_dt_s, 7e-4).is_ok());
        assert!(crate::sim::substeps(1e-3, fix_timestep_s).is_ok());
        // dt below the timestep: one timestep is the nearest multiple.
        let Some(Advice::ControlPeriod { fix_dt_s, .. }) = control_period(1e-3, 3e-3) else {
            panic!("dt below the timestep");
        };
        assert_eq!(fix_dt_s, 3e-3);
    }
}
