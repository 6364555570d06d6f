//! The values a configuration is made of and its errors: [`PerJoint`] (one number for every
//! joint, or one per joint) resolved against an arm, [`ConfigError`], and how a message shows
//! a user's value ([`clip`], [`show`]). A leaf: it imports nothing of the crate, so the
//! controllers' own config tables (in `control/`) can use it without an import cycle.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::DVector;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

/// A per-joint value: one number for every joint, or a list of one number per joint. It is
/// written back the way it was given.
#[derive(Debug, Clone, PartialEq)]
pub enum PerJoint {
    /// The same value for every joint.
    All(f64),
    /// One value per joint, joint 1 first.
    Each(Vec<f64>),
}

impl PerJoint {
    /// The values given (one for [`PerJoint::All`]).
    pub fn values(&self) -> &[f64] {
        match self {
            PerJoint::All(v) => std::slice::from_ref(v),
            PerJoint::Each(v) => v,
        }
    }
}

impl Serialize for PerJoint {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PerJoint::All(v) => s.serialize_f64(*v),
            PerJoint::Each(v) => v.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for PerJoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PerJoint;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number (every joint) or a list of one number per joint")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<PerJoint, E> {
                Ok(PerJoint::All(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<PerJoint, E> {
                Ok(PerJoint::All(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<PerJoint, E> {
                Ok(PerJoint::All(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerJoint, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    if values.len() >= MAX_JOINTS {
                        return Err(de::Error::custom(format!("more than {MAX_JOINTS} values")));
                    }
                    values.push(v);
                }
                if values.is_empty() {
                    return Err(de::Error::invalid_length(0, &self));
                }
                Ok(PerJoint::Each(values))
            }
        }
        d.deserialize_any(V)
    }
}

/// The most joints a per-joint list may name.
pub const MAX_JOINTS: usize = 1000;

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read config: {source}", path.display())]
    Read {
        /// The config file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The path is not a regular file (a FIFO, a device, a socket).
    #[error("{}: not a regular file; a config is a TOML file", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
    },
    /// The file is larger than [`crate::config::layers::MAX_CONFIG_BYTES`].
    #[error("{}: config file is larger than 1 MiB", path.display())]
    TooLarge {
        /// The config file.
        path: PathBuf,
    },
    /// The file holds nothing but white space or comments.
    #[error("{}: config file is empty (leave out --config for the defaults)", path.display())]
    Empty {
        /// The config file.
        path: PathBuf,
    },
    /// The file is not valid TOML.
    #[error("{origin}: invalid TOML{at}: {message}")]
    Syntax {
        /// The file, or "built-in preset".
        origin: String,
        /// " at line L, column C", when known.
        at: String,
        /// The parser's message.
        message: String,
    },
    /// A key is unknown, has the wrong type, or is out of range.
    #[error("{origin}: key `{key}`: {message}")]
    Key {
        /// Where the configuration came from.
        origin: String,
        /// The dotted key, e.g. `nn.alpha`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A `--set` argument is malformed.
    #[error("--set {arg}: {message}")]
    Set {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

/// The longest echo of a user's value in a message (characters).
pub const MAX_ECHO: usize = 120;

/// `text`, cut to [`MAX_ECHO`] characters with `…` if longer: for echoing what a user gave.
pub fn clip(text: &str) -> String {
    match text.char_indices().nth(MAX_ECHO) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

/// A message that may quote a user's value (serde's, TOML's): every word cut with [`clip`],
/// and the whole to eight times that.
pub fn clip_message(text: &str) -> String {
    let words: Vec<String> = text.split(' ').map(clip).collect();
    let joined = words.join(" ");
    match joined.char_indices().nth(8 * MAX_ECHO) {
        Some((end, _)) => format!("{}…", &joined[..end]),
        None => joined,
    }
}

/// A number as a message shows it: plainly, or in exponent form when very large or small (so
/// `1e308` does not print as 309 digits).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl PerJoint {
    /// One value per joint of an arm with `joints` (names, joint 1 first), or an error naming
    /// `key`, the number of values given and the joints the model has.
    pub fn resolve(
        &self,
        origin: &str,
        key: &str,
        model: &Path,
        joints: &[String],
    ) -> Result<DVector<f64>, ConfigError> {
        match self {
            PerJoint::All(v) => Ok(DVector::from_element(joints.len(), *v)),
            PerJoint::Each(values) if values.len() == joints.len() => {
                Ok(DVector::from_column_slice(values))
            }
            PerJoint::Each(values) => Err(ConfigError::Key {
                origin: origin.into(),
                key: key.into(),
                message: format!(
                    "has {} values, but {} has {} joints ({}); give one value per joint, or a \
                     single number for all",
                    values.len(),
                    model.display(),
                    joints.len(),
                    joints.join(", ")
                ),
            }),
        }
    }
}

/// The arm per-joint keys are resolved against, with the config's origin for messages: what a
/// controller's config table binds to ([`crate::control::pd::PdConfig::bind`], ...).
#[derive(Debug, Clone, Copy)]
pub struct Joints<'a> {
    /// Where the configuration came from.
    pub origin: &'a str,
    /// The model file, for messages.
    pub model: &'a Path,
    /// The arm's joint names, joint 1 first.
    pub names: &'a [String],
}

impl Joints<'_> {
    /// `value` for every joint, or an error naming `key` (see [`PerJoint::resolve`]).
    pub fn resolve(&self, key: &str, value: &PerJoint) -> Result<DVector<f64>, ConfigError> {
        value.resolve(self.origin, key, self.model, self.names)
    }
}

/// A controller's own config table, `[NAME]`: a serde struct in the controller's file, with
/// a default for every key (an absent table is its default), its range checks, and the checks
/// that need the arm (per-joint lists). Registered with its controller
/// (`config::registry::Entry::table`), the loader reads, checks and echoes it like a built-in
/// table; the controller's factory reads it back with `Config::table`.
pub trait Table: Serialize + serde::de::DeserializeOwned + Default + 'static {
    /// The table's name, `[NAME]` in a config and `NAME.key` in `--set`.
    const NAME: &'static str;
    /// Range checks that need no arm; run when a config is loaded. The first violation is
    /// reported with its key (`NAME.key`).
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        let _ = origin;
        Ok(())
    }
    /// Checks against the arm a run drives (per-joint lists of the right length); run when a
    /// config is bound to an arm, whichever controller runs.
    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        let _ = joints;
        Ok(())
    }
}

/// What a number must be, for [`check_range`]: always finite, and maybe more.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// Any finite number; the text, if not empty, follows "a finite number" in the message
    /// (a unit: "(kg)").
    Finite(&'static str),
    /// A finite number >= 0.
    NonNegative,
    /// A finite number > 0.
    Positive,
}

/// The one range check of a configuration's numbers: `value` of `key` must be finite, within
/// `range`, and at most `max` if given; else a [`ConfigError::Key`] "must be a finite number
/// > 0 [and <= max], got …" naming `key` and showing the value with [`show`].
pub fn check_range(
    origin: &str,
    key: &str,
    value: f64,
    range: Range,
    max: Option<f64>,
) -> Result<(), ConfigError> {
    let (within, bound) = match range {
        Range::Finite(unit) => (true, unit),
        Range::NonNegative => (value >= 0.0, ">= 0"),
        Range::Positive => (value > 0.0, "> 0"),
    };
    let below = max.is_none_or(|m| value <= m);
    if value.is_finite() && within && below {
        return Ok(());
    }
    let sep = if bound.is_empty() { "" } else { " " };
    let max = max.map(|m| format!(" and <= {m:e}")).unwrap_or_default();
    Err(ConfigError::Key {
        origin: origin.to_string(),
        key: key.to_string(),
        message: format!(
            "must be a finite number{sep}{bound}{max}, got {}",
            show(value)
        ),
    })
}

/// [`check_range`] on every value of a per-joint key: `key` for a single number, `key[j]` for
/// entry j of a list.
pub fn check_each(
    origin: &str,
    key: &str,
    values: &PerJoint,
    range: Range,
) -> Result<(), ConfigError> {
    match values {
        PerJoint::All(v) => check_range(origin, key, *v, range, None),
        PerJoint::Each(vs) => vs
            .iter()
            .enumerate()
            .try_for_each(|(j, v)| check_range(origin, &format!("{key}[{j}]"), *v, range, None)),
    }
}
