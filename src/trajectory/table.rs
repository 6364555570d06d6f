//! The `[trajectory]` table: its keys, how layers lay over it, and its range checks.

use serde::{Deserialize, Serialize};

use super::TrajectoryKind;
use crate::param::{check_range, ConfigError, Joints, PerJoint, Range};

/// A list of numbers for every joint, or one list per joint (`[[...], [...]]`, joint 1 first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Lists {
    /// The same list for every joint.
    Shared(Vec<f64>),
    /// One list per joint.
    Each(Vec<Vec<f64>>),
}

impl Lists {
    /// Every list given with the key of each entry (`key[i]`, or `key[j][i]` per joint).
    fn entries<'a>(&'a self, key: &'a str) -> Vec<(String, f64)> {
        match self {
            Lists::Shared(v) => v
                .iter()
                .enumerate()
                .map(|(i, x)| (format!("{key}[{i}]"), *x))
                .collect(),
            Lists::Each(rows) => rows
                .iter()
                .enumerate()
                .flat_map(|(j, r)| {
                    r.iter()
                        .enumerate()
                        .map(move |(i, x)| (format!("{key}[{j}][{i}]"), *x))
                })
                .collect(),
        }
    }

    fn rows(&self) -> Vec<&[f64]> {
        match self {
            Lists::Shared(v) => vec![v],
            Lists::Each(rows) => rows.iter().map(Vec::as_slice).collect(),
        }
    }

    /// One list per joint of `joints`, or an error naming `key`.
    pub(super) fn resolve(&self, key: &str, joints: &Joints) -> Result<Vec<Vec<f64>>, ConfigError> {
        let n = joints.names.len();
        match self {
            Lists::Shared(v) => Ok(vec![v.clone(); n]),
            Lists::Each(rows) if rows.len() == n => Ok(rows.clone()),
            Lists::Each(rows) => Err(key_error(
                joints.origin,
                key,
                format!(
                    "has {} lists, but {} has {} joints ({}); give one list per joint, or a \
                     single list for all",
                    rows.len(),
                    joints.model.display(),
                    n,
                    joints.names.join(", ")
                ),
            )),
        }
    }
}

/// The most components or waypoints a joint's list may have.
pub const MAX_COMPONENTS: usize = 1000;

/// `[trajectory]`: the reference a run follows; `kind` chooses it, each kind has its own keys.
/// Without `kind`, the paper's sinusoid (24), q_des_j(t) = offset_j + amplitude_j sin(2π t /
/// period_j + phase_j). The run starts at rest at q_des(0).
///
/// A layer (a preset, a `--config` file) whose `[trajectory]` names a `kind` replaces the
/// table of the layers below it whole; one without `kind` overrides their keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryConfig {
    /// "sinusoid" (the default when absent), "multisine" or "min_jerk".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<TrajectoryKind>,
    /// Offsets per joint (rad): sinusoid, multisine (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_rad: Option<PerJoint>,
    /// Amplitudes per joint (rad): sinusoid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_rad: Option<PerJoint>,
    /// Periods per joint (s): sinusoid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_s: Option<PerJoint>,
    /// Phases per joint (rad): sinusoid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_rad: Option<PerJoint>,
    /// Amplitudes of the components (rad), a list for all joints or one per joint: multisine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitudes_rad: Option<Lists>,
    /// Periods of the components (s): multisine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periods_s: Option<Lists>,
    /// Phases of the components (rad): multisine (default 0, or `random_phases_seed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases_rad: Option<Lists>,
    /// Draw every component's phase uniformly in [0, 2π) from this seed, joint 1 first:
    /// multisine, instead of `phases_rad`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_phases_seed: Option<u64>,
    /// Waypoints (rad), a list for all joints or one per joint, the same number each: min_jerk.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints_rad: Option<Lists>,
    /// Duration of each move (s): min_jerk.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub move_s: Option<f64>,
    /// Rest at each waypoint (s, default 0): min_jerk.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_s: Option<f64>,
    /// A multisine or min_jerk reference defined relative to the arm's own preset reference
    /// (default false), so that one preset serves every arm. The table then keeps, from the
    /// layer below it (the arm's preset, or `[trajectory]` under a phase's table), the
    /// preset's sinusoid (24) keys [`ANCHOR_KEYS`] (`offset_rad`, `amplitude_rad`,
    /// `period_s`), even when it names its `kind`, and reads, per joint j with the preset's
    /// offset o_j, amplitude A_j and period T_j:
    /// * multisine: each entry of `amplitudes_rad` as a fraction of |A_j|, each of
    ///   `periods_s` as a multiple of T_j, the offset as o_j + `offset_shift`_j |A_j|;
    /// * min_jerk: each waypoint w as o_j + (`offset_shift`_j + w) |A_j| (`move_s` and
    ///   `hold_s` stay in seconds).
    ///
    /// Checked: the fractions finite, at most [`MAX_RELATIVE`] in size (and the multiples > 0).
    /// The joint ranges are not checked against: a fraction ≤ 1 of the preset's amplitude
    /// stays within the preset's reach.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative: Option<bool>,
    /// Shift of the offset in units of the preset's |A_j|, per joint (default 0): only with
    /// `relative = true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_shift: Option<PerJoint>,
}

/// The keys a `relative = true` table keeps from the layer below it: the arm preset's
/// sinusoid (24), against which its amplitudes, periods and offset are read.
pub const ANCHOR_KEYS: [&str; 3] = ["offset_rad", "amplitude_rad", "period_s"];

/// The largest |fraction| (of the preset's amplitude) or multiple (of its period) a
/// `relative = true` table may give.
pub const MAX_RELATIVE: f64 = 100.0;

pub(super) fn key_error(origin: &str, key: &str, message: String) -> ConfigError {
    ConfigError::Key {
        origin: origin.to_string(),
        key: key.to_string(),
        message,
    }
}

impl TrajectoryConfig {
    /// The kind, "sinusoid" when not given.
    pub fn kind(&self) -> TrajectoryKind {
        self.kind.unwrap_or(TrajectoryKind::Sinusoid)
    }

    /// `over` laid over this table, as a later layer (or a phase's `trajectory`) would be: with
    /// a `kind`, `over` replaces it whole; without one, each key `over` gives replaces this
    /// table's (and the kind stays this table's).
    /// A `relative = true` table with a kind keeps this table's [`ANCHOR_KEYS`].
    pub fn overlaid(&self, over: &TrajectoryConfig) -> TrajectoryConfig {
        fn pick<T: Clone>(over: &Option<T>, base: &Option<T>) -> Option<T> {
            over.clone().or_else(|| base.clone())
        }
        if over.kind.is_some() {
            let mut out = over.clone();
            if over.is_relative() {
                out.offset_rad = pick(&over.offset_rad, &self.offset_rad);
                out.amplitude_rad = pick(&over.amplitude_rad, &self.amplitude_rad);
                out.period_s = pick(&over.period_s, &self.period_s);
            }
            return out;
        }
        TrajectoryConfig {
            kind: self.kind,
            offset_rad: pick(&over.offset_rad, &self.offset_rad),
            amplitude_rad: pick(&over.amplitude_rad, &self.amplitude_rad),
            period_s: pick(&over.period_s, &self.period_s),
            phase_rad: pick(&over.phase_rad, &self.phase_rad),
            amplitudes_rad: pick(&over.amplitudes_rad, &self.amplitudes_rad),
            periods_s: pick(&over.periods_s, &self.periods_s),
            phases_rad: pick(&over.phases_rad, &self.phases_rad),
            random_phases_seed: pick(&over.random_phases_seed, &self.random_phases_seed),
            waypoints_rad: pick(&over.waypoints_rad, &self.waypoints_rad),
            move_s: pick(&over.move_s, &self.move_s),
            hold_s: pick(&over.hold_s, &self.hold_s),
            relative: pick(&over.relative, &self.relative),
            offset_shift: pick(&over.offset_shift, &self.offset_shift),
        }
    }

    /// Whether `relative = true`.
    pub fn is_relative(&self) -> bool {
        self.relative == Some(true)
    }

    /// Which keys are given, each with the kinds it belongs to and whether that kind needs it.
    /// With `relative = true`, the [`ANCHOR_KEYS`] belong to every kind.
    fn keys(&self) -> [(&'static str, bool, &'static [TrajectoryKind], bool); 13] {
        use TrajectoryKind::{MinJerk as J, Multisine as M, Sinusoid as S};
        let rel = self.is_relative();
        let anchor: &'static [TrajectoryKind] = if rel { &[S, M, J] } else { &[S] };
        let kind = self.kind();
        [
            (
                "offset_rad",
                self.offset_rad.is_some(),
                if rel { &[S, M, J] } else { &[S, M] },
                kind == S || rel,
            ),
            ("amplitude_rad", self.amplitude_rad.is_some(), anchor, true),
            ("period_s", self.period_s.is_some(), anchor, kind != J),
            ("phase_rad", self.phase_rad.is_some(), &[S], true),
            ("amplitudes_rad", self.amplitudes_rad.is_some(), &[M], true),
            ("periods_s", self.periods_s.is_some(), &[M], true),
            ("phases_rad", self.phases_rad.is_some(), &[M], false),
            (
                "random_phases_seed",
                self.random_phases_seed.is_some(),
                &[M],
                false,
            ),
            ("waypoints_rad", self.waypoints_rad.is_some(), &[J], true),
            ("move_s", self.move_s.is_some(), &[J], true),
            ("hold_s", self.hold_s.is_some(), &[J], false),
            ("relative", self.relative.is_some(), &[M, J], false),
            (
                "offset_shift",
                self.offset_shift.is_some(),
                if rel { &[M, J] } else { &[] },
                false,
            ),
        ]
    }

    /// Range checks, naming the key (`trajectory.periods_s[1]`): every key belongs to the kind,
    /// the kind's keys are given, every number is in range.
    pub fn check(&self, origin: &str) -> Result<(), ConfigError> {
        let kind = self.kind();
        if self.offset_shift.is_some() && !self.is_relative() {
            return Err(key_error(
                origin,
                "trajectory.offset_shift",
                "is read in units of the preset's amplitude: only with trajectory.relative = \
                 true"
                    .into(),
            ));
        }
        for (name, given, kinds, required) in self.keys() {
            let key = format!("trajectory.{name}");
            let belongs = kinds.contains(&kind);
            if given && !belongs {
                let of: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
                return Err(key_error(
                    origin,
                    &key,
                    format!(
                        "is a key of trajectory.kind = \"{}\", not \"{}\"; a [trajectory] table \
                         with a kind replaces the preset's whole (in a file, or --set \
                         'trajectory={{kind=\"{}\", ...}}')",
                        of.join("\" or \""),
                        kind.name(),
                        kind.name()
                    ),
                ));
            }
            if !given && belongs && required {
                let message = if self.is_relative() && ANCHOR_KEYS.contains(&name) {
                    format!(
                        "not given: trajectory.relative = true reads the \"{}\" reference \
                         against the arm preset's sinusoid (24), but the layer below gives no \
                         {name}",
                        kind.name()
                    )
                } else {
                    format!("not given: trajectory.kind = \"{}\" needs it", kind.name())
                };
                return Err(key_error(origin, &key, message));
            }
        }
        let each = |key: &str, v: &Option<PerJoint>, range| match v {
            Some(v) => crate::param::check_each(origin, key, v, range),
            None => Ok(()),
        };
        let finite = Range::Finite("");
        each("trajectory.offset_rad", &self.offset_rad, finite)?;
        each("trajectory.amplitude_rad", &self.amplitude_rad, finite)?;
        each("trajectory.period_s", &self.period_s, Range::Positive)?;
        each("trajectory.phase_rad", &self.phase_rad, finite)?;
        let lists = |key: &str, v: &Option<Lists>, range| -> Result<(), ConfigError> {
            let Some(v) = v else { return Ok(()) };
            for row in v.rows() {
                if row.is_empty() || row.len() > MAX_COMPONENTS {
                    return Err(key_error(
                        origin,
                        key,
                        format!("each list needs 1 to {MAX_COMPONENTS} numbers"),
                    ));
                }
            }
            for (k, x) in v.entries(key) {
                check_range(origin, &k, x, range, None)?;
            }
            Ok(())
        };
        lists("trajectory.amplitudes_rad", &self.amplitudes_rad, finite)?;
        lists("trajectory.periods_s", &self.periods_s, Range::Positive)?;
        lists("trajectory.phases_rad", &self.phases_rad, finite)?;
        lists("trajectory.waypoints_rad", &self.waypoints_rad, finite)?;
        if self.is_relative() {
            let fraction = Range::Finite("(in size, a fraction of the preset's amplitude)");
            for key in ["amplitudes_rad", "periods_s", "waypoints_rad"] {
                let v = match key {
                    "amplitudes_rad" => &self.amplitudes_rad,
                    "periods_s" => &self.periods_s,
                    _ => &self.waypoints_rad,
                };
                let Some(v) = v else { continue };
                for (k, x) in v.entries(&format!("trajectory.{key}")) {
                    check_range(origin, &k, x.abs(), fraction, Some(MAX_RELATIVE))?;
                }
            }
            if let Some(v) = &self.offset_shift {
                for (i, x) in v.values().iter().enumerate() {
                    let k = match v {
                        PerJoint::All(_) => "trajectory.offset_shift".to_string(),
                        PerJoint::Each(_) => format!("trajectory.offset_shift[{i}]"),
                    };
                    check_range(origin, &k, x.abs(), fraction, Some(MAX_RELATIVE))?;
                }
            }
        }
        if self.phases_rad.is_some() && self.random_phases_seed.is_some() {
            return Err(key_error(
                origin,
                "trajectory.random_phases_seed",
                "draws the phases that trajectory.phases_rad gives; give one of them".into(),
            ));
        }
        if let Some(Lists::Each(rows)) = &self.waypoints_rad {
            if rows.iter().any(|r| r.len() != rows[0].len()) {
                return Err(key_error(
                    origin,
                    "trajectory.waypoints_rad",
                    "every joint needs the same number of waypoints".into(),
                ));
            }
        }
        if let Some(t) = self.move_s {
            check_range(origin, "trajectory.move_s", t, Range::Positive, None)?;
        }
        if let Some(t) = self.hold_s {
            check_range(origin, "trajectory.hold_s", t, Range::NonNegative, None)?;
        }
        Ok(())
    }
}
