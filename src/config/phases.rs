//! `[[phases]]`: a run as a sequence of phases, each with its length, whether the controllers
//! learn, and its own reference (a `trajectory` table laid over `[trajectory]` by
//! [`TrajectoryConfig::overlaid`]). Absent: one phase, the run as it always was.
//!
//! With phases the run lasts their sum: the loader sets `sim.duration_s` to it when no layer
//! of the user's (the model's preset, `--config`, `--set`, `--duration`) gives
//! `sim.duration_s`; one that does must give the sum (else a key error on `sim.duration_s`).
//! Phase i covers the control steps k with round(start_i / dt) ≤ k < round(end_i / dt), its
//! reference sampled at the absolute time t_k = k dt (a periodic reference keeps its phase).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{check_range, show, Config, ConfigError, Joints, Range, TrajectoryConfig};
use crate::control::fel::LearnSchedule;
use crate::trajectory::AnyReference;

/// The most phases a run may have.
pub const MAX_PHASES: usize = 1000;

/// One entry of `[[phases]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseConfig {
    /// Length of the phase (s, > 0, at least one control period).
    pub duration_s: f64,
    /// Whether the learning controllers learn during it (default true): `false` freezes every
    /// network's weights (and the integrator's τn) over the phase.
    #[serde(default = "yes")]
    pub learn: bool,
    /// The phase's reference, laid over `[trajectory]` ([`TrajectoryConfig::overlaid`]: with
    /// a `kind` it replaces it, without one its keys override). Absent: `[trajectory]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectoryConfig>,
}

fn yes() -> bool {
    true
}

/// A phase bound to a run: its steps and its reference.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundPhase {
    /// Its first control step.
    pub start_step: u64,
    /// The step after its last.
    pub end_step: u64,
    /// Its start time, `start_step` · dt (s).
    pub start_s: f64,
    /// Its end time, `end_step` · dt (s).
    pub end_s: f64,
    /// Whether the controllers learn.
    pub learn: bool,
    /// The reference table in force (`[trajectory]` with the phase's laid over it).
    pub table: TrajectoryConfig,
    /// That reference, bound to the arm.
    pub reference: AnyReference,
}

fn key_error(origin: &str, key: String, message: String) -> ConfigError {
    ConfigError::Key {
        origin: origin.to_string(),
        key,
        message,
    }
}

/// The sum of the durations of a `phases` value as the loader reads it, when every entry is a
/// table with a numeric `duration_s`.
fn sum_of(phases: &toml::Value) -> Option<f64> {
    let mut sum = 0.0;
    for p in phases.as_array()? {
        let d = p.get("duration_s")?;
        sum += d.as_float().or_else(|| d.as_integer().map(|i| i as f64))?;
    }
    Some(sum)
}

/// The loader's rule for `sim.duration_s` (see the module docs): `table` is the merge of every
/// layer but the built-in defaults' `sim.duration_s`, which is `default`. Sets it to the sum of
/// the phases when no layer gave it, to `default` when there are no phases.
pub(crate) fn fill_duration(table: &mut toml::Table, default: Option<toml::Value>) {
    let given = table.get("sim").and_then(|s| s.get("duration_s")).is_some();
    if given {
        return;
    }
    let value = match table.get("phases").and_then(sum_of) {
        Some(sum) => Some(toml::Value::Float(sum)),
        None => default,
    };
    if let (Some(value), Some(toml::Value::Table(sim))) = (value, table.get_mut("sim")) {
        sim.insert("duration_s".into(), value);
    }
}

impl Config {
    /// Range checks of `phases`, naming the key (`phases[1].duration_s`,
    /// `phases[2].trajectory.period_s`): each length positive and a whole number of control
    /// steps ≥ 1, each phase's reference table valid once laid over `[trajectory]`, and
    /// `sim.duration_s` equal to their sum.
    pub(crate) fn check_phases(&self, origin: &str) -> Result<(), ConfigError> {
        if self.phases.is_empty() {
            return Ok(());
        }
        if self.phases.len() > MAX_PHASES {
            return Err(key_error(
                origin,
                "phases".into(),
                format!("has {} entries, more than {MAX_PHASES}", self.phases.len()),
            ));
        }
        let dt = self.sim.dt_s;
        let mut sum = 0.0;
        let mut last_step = 0;
        for (i, p) in self.phases.iter().enumerate() {
            let key = format!("phases[{i}].duration_s");
            check_range(origin, &key, p.duration_s, Range::Positive, None)?;
            sum += p.duration_s;
            let step = (sum / dt).round() as u64;
            if step <= last_step {
                return Err(key_error(
                    origin,
                    key,
                    format!(
                        "{} s is shorter than one control period sim.dt_s = {}",
                        show(p.duration_s),
                        show(dt)
                    ),
                ));
            }
            last_step = step;
            if let Some(t) = self.phase_table(i) {
                t.check(origin).map_err(|e| match e {
                    ConfigError::Key {
                        origin,
                        key,
                        message,
                    } if p.trajectory.is_some() => ConfigError::Key {
                        origin,
                        key: format!("phases[{i}].{key}"),
                        message,
                    },
                    other => other,
                })?;
            }
        }
        let d = self.sim.duration_s;
        if (d - sum).abs() > 1e-9 * sum {
            return Err(key_error(
                origin,
                "sim.duration_s".into(),
                format!(
                    "is {} s, but the phases last {} s: with [[phases]] the run lasts their sum; \
                     leave sim.duration_s (and --duration) out, or give the sum",
                    show(d),
                    show(sum)
                ),
            ));
        }
        Ok(())
    }

    /// The reference table of phase `i`: `[trajectory]` with the phase's own laid over it.
    fn phase_table(&self, i: usize) -> Option<TrajectoryConfig> {
        match (&self.trajectory, &self.phases[i].trajectory) {
            (Some(base), Some(over)) => Some(base.overlaid(over)),
            (Some(base), None) => Some(base.clone()),
            (None, over) => over.clone(),
        }
    }

    /// The phases bound to the arm of `model` with joints `names`: their steps (on
    /// `sim.dt_s`) and references. Empty without `[[phases]]`. Errors name the key
    /// (`phases[1].trajectory…`).
    pub fn bind_phases(
        &self,
        model: &Path,
        names: &[String],
    ) -> Result<Vec<BoundPhase>, ConfigError> {
        let joints = Joints {
            origin: &self.origin,
            model,
            names,
        };
        let dt = self.sim.dt_s;
        let mut out = Vec::with_capacity(self.phases.len());
        let (mut start_step, mut sum) = (0u64, 0.0);
        for (i, p) in self.phases.iter().enumerate() {
            sum += p.duration_s;
            let end_step = if i + 1 == self.phases.len() {
                self.steps()
            } else {
                (sum / dt).round() as u64
            };
            let table = self.phase_table(i).ok_or_else(|| {
                key_error(
                    &self.origin,
                    format!("phases[{i}].trajectory"),
                    "not given, and there is no [trajectory] to follow".into(),
                )
            })?;
            let reference = table.bind(&joints).map_err(|e| match e {
                ConfigError::Key {
                    origin,
                    key,
                    message,
                } => ConfigError::Key {
                    origin,
                    key: format!("phases[{i}].{key}"),
                    message,
                },
                other => other,
            })?;
            out.push(BoundPhase {
                start_step,
                end_step,
                start_s: start_step as f64 * dt,
                end_s: end_step as f64 * dt,
                learn: p.learn,
                table,
                reference,
            });
            start_step = end_step;
        }
        Ok(out)
    }

    /// When the learning controllers learn: frozen from `nn.freeze_after_s` on (if given) and
    /// over every phase with `learn = false` (its steps' start times, k dt, as the loop
    /// computes them).
    pub fn learning_schedule(&self) -> LearnSchedule {
        let mut s = LearnSchedule::always();
        if let Some(t) = self.nn.freeze_after_s {
            s = s.frozen(t, f64::INFINITY);
        }
        let dt = self.sim.dt_s;
        let (mut start, mut sum) = (0u64, 0.0);
        for (i, p) in self.phases.iter().enumerate() {
            sum += p.duration_s;
            let end = if i + 1 == self.phases.len() {
                self.steps()
            } else {
                (sum / dt).round() as u64
            };
            if !p.learn {
                // The last phase's interval is open: nothing runs after it.
                let until = if i + 1 == self.phases.len() {
                    f64::INFINITY
                } else {
                    end as f64 * dt
                };
                s = s.frozen(start as f64 * dt, until);
            }
            start = end;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_link() -> &'static Path {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml"))
    }

    fn load(sets: &[&str]) -> Result<Config, ConfigError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Config::load_for_model(two_link(), None, &sets).map(|(c, _)| c)
    }

    #[test]
    fn phases_set_the_duration_and_a_disagreeing_one_is_refused() {
        let c = load(&["phases=[{duration_s=3},{duration_s=2,learn=false}]"]).unwrap();
        assert_eq!(c.sim.duration_s, 5.0);
        assert_eq!(c.steps(), 5000);
        assert!(c.phases[0].learn && !c.phases[1].learn);
        // Given and equal: fine; given and different: a key error on sim.duration_s.
        let c = load(&["phases=[{duration_s=3},{duration_s=2}]", "sim.duration_s=5"]).unwrap();
        assert_eq!(c.sim.duration_s, 5.0);
        let e = load(&["phases=[{duration_s=3},{duration_s=2}]", "sim.duration_s=4"]).unwrap_err();
        assert!(
            matches!(&e, ConfigError::Key { key, .. } if key == "sim.duration_s"),
            "{e}"
        );
        // Without phases the default stays.
        assert_eq!(load(&[]).unwrap().sim.duration_s, 4.0);
        assert_eq!(load(&["sim.duration_s=2"]).unwrap().sim.duration_s, 2.0);
    }

    #[test]
    fn bad_phases_name_their_key() {
        let cases = [
            ("phases=[{duration_s=0}]", "phases[0].duration_s"),
            (
                "phases=[{duration_s=1},{duration_s=1e-5}]",
                "phases[1].duration_s",
            ),
            ("phases=[{duration_s=1,lern=false}]", "phases[0]"),
            (
                "phases=[{duration_s=1,trajectory={period_s=-1}}]",
                "phases[0].trajectory.period_s",
            ),
            (
                "phases=[{duration_s=1,trajectory={periods_s=[1]}}]",
                "phases[0].trajectory.periods_s",
            ),
        ];
        for (set, key) in cases {
            let e = load(&[set]).unwrap_err();
            match &e {
                ConfigError::Key { key: k, .. } => assert!(k.starts_with(key), "{set}: {e}"),
                other => panic!("{set}: {other}"),
            }
        }
    }

    #[test]
    fn phases_bind_to_steps_references_and_a_schedule() {
        let c = load(&[
            "phases=[{duration_s=1.5},{duration_s=1,learn=false,trajectory={period_s=1.1}},{duration_s=0.5}]",
            "nn.freeze_after_s=2.8",
        ])
        .unwrap();
        let names = ["shoulder".to_string(), "elbow".to_string()];
        let p = c.bind_phases(two_link(), &names).unwrap();
        let steps: Vec<(u64, u64)> = p.iter().map(|p| (p.start_step, p.end_step)).collect();
        assert_eq!(steps, [(0, 1500), (1500, 2500), (2500, 3000)]);
        let base = c.trajectory.as_ref().unwrap();
        assert_eq!(p[0].table, *base);
        assert_eq!(p[1].table.period_s, Some(super::super::PerJoint::All(1.1)));
        assert_eq!(p[1].table.offset_rad, base.offset_rad);
        assert_ne!(p[1].reference, p[0].reference);
        let s = c.learning_schedule();
        let dt = c.sim.dt_s;
        let at = |k: u64| s.learns_at(k as f64 * dt);
        assert!(at(1499) && !at(1500) && !at(2499) && at(2500) && at(2799) && !at(2800));
    }
}
