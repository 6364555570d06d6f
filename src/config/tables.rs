//! The registered config tables: the controllers' own (`[computed_torque]`, `[pid]`, `[smc]`,
//! and any table a registered controller brings) and the registered scenarios'
//! (`[scenario.NAME]`): read, checked and echoed by the loader from what the registry knows,
//! so that such a table is written once, in its own file (a [`Table`]), and never in the
//! schema of [`Config`].
//!
//! The loader takes each registered table out of the merged TOML before the schema reads the
//! rest (`take`): deserialised into its type (unknown keys denied, defaults filled), range
//! checked, and kept as TOML in [`Tables`], which the config echoes where the schema's tables
//! are. A factory reads its table back with [`Config::table`] (or from the value it is given).

use std::collections::BTreeMap;

use serde::Serialize;

use super::value::{clip, clip_message, Joints, Table};
use super::{Config, ConfigError};

/// How the loader handles one registered table, without knowing its type.
#[derive(Clone, Copy)]
pub struct TableSpec {
    /// The table's dotted name: `pid`, or `scenario.NAME` for a scenario's.
    pub name: &'static str,
    read: fn(toml::Value, &str) -> Result<toml::Value, ConfigError>,
    default: fn() -> Option<toml::Value>,
    check_joints: fn(&toml::Value, &Joints<'_>) -> Result<(), ConfigError>,
}

impl std::fmt::Debug for TableSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableSpec")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl TableSpec {
    /// The spec of the table type `T`; an absent table is `T`'s default.
    pub fn of<T: Table>() -> Self {
        TableSpec {
            name: T::NAME,
            read: read::<T>,
            default: || toml::Value::try_from(T::default()).ok(),
            check_joints: |value, joints| {
                decode::<T>(value.clone(), joints.origin)?.check_joints(joints)
            },
        }
    }

    /// The spec of the table type `T` that is off when absent (a scenario's).
    pub fn optional<T: Table>() -> Self {
        TableSpec {
            default: || None,
            ..Self::of::<T>()
        }
    }

    /// The parent table and the name within it: (`None`, `pid`), (`Some("scenario")`, `wind`).
    fn split(&self) -> (Option<&'static str>, &'static str) {
        match self.name.split_once('.') {
            Some((parent, name)) => (Some(parent), name),
            None => (None, self.name),
        }
    }
}

fn key_error(origin: &str, key: String, message: &str) -> ConfigError {
    ConfigError::Key {
        origin: origin.to_string(),
        key: clip(&key),
        message: clip_message(&message.trim().replace('\n', "; ")),
    }
}

/// The table `T` from its TOML value, errors naming `T::NAME.key`.
pub fn decode<T: Table>(value: toml::Value, origin: &str) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let key = if path == "." || path.is_empty() {
            T::NAME.to_string()
        } else {
            format!("{}.{path}", T::NAME)
        };
        key_error(origin, key, &e.inner().to_string())
    })
}

/// The table as given, deserialised, checked and written back with its defaults filled in.
fn read<T: Table>(value: toml::Value, origin: &str) -> Result<toml::Value, ConfigError> {
    let table: T = decode(value, origin)?;
    table.check(origin)?;
    toml::Value::try_from(&table)
        .map_err(|e| key_error(origin, T::NAME.to_string(), &e.to_string()))
}

/// Registered tables of a config, by name within their parent (the config, or `[scenario]`),
/// as TOML with every default filled in. Written where the schema's tables are when the
/// config is echoed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tables(BTreeMap<String, toml::Value>);

impl Tables {
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The tables, by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &toml::Value)> {
        self.0.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// The tables' values, to change in place (a study seeds its scenarios).
    pub fn values_mut(&mut self) -> impl Iterator<Item = &mut toml::Value> {
        self.0.values_mut()
    }

    /// Sets the table `name` (within its parent) to `value`, as given: a study's scenario.
    pub fn insert(&mut self, name: &str, value: toml::Value) {
        self.0.insert(name.to_string(), value);
    }

    /// The tables' names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.0.keys().map(String::as_str)
    }

    /// Removes every table: what a PD-alone run reads of none of them.
    pub fn clear(&mut self) {
        self.0.clear();
    }
}

impl Serialize for Tables {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// The registered tables taken out of a merged config: the top-level ones and those of
/// `[scenario]`.
#[derive(Debug, Default)]
pub(crate) struct Taken {
    pub(crate) top: Tables,
    pub(crate) scenario: Tables,
}

/// Takes the registered tables out of a merged config table: each read into its type (unknown
/// keys denied, defaults filled), range checked, and kept; an absent one is its default, or
/// off (a scenario's).
pub(crate) fn take(
    table: &mut toml::Table,
    specs: &[TableSpec],
    origin: &str,
) -> Result<Taken, ConfigError> {
    let mut taken = Taken::default();
    for spec in specs {
        let (parent, name) = spec.split();
        let (from, into) = match parent {
            None => (Some(&mut *table), &mut taken.top),
            Some(p) => {
                let from = match table.get_mut(p) {
                    Some(toml::Value::Table(t)) => Some(t),
                    _ => None,
                };
                (from, &mut taken.scenario)
            }
        };
        let value = match from.and_then(|t| t.remove(name)) {
            Some(v @ toml::Value::Table(_)) => (spec.read)(v, origin)?,
            Some(other) => {
                return Err(key_error(
                    origin,
                    spec.name.to_string(),
                    &super::layers::not_a_table(&other),
                ))
            }
            None => match (spec.default)() {
                Some(v) => v,
                None => continue,
            },
        };
        into.0.insert(name.to_string(), value);
    }
    Ok(taken)
}

/// Checks every table against the arm `joints` (per-joint lists).
pub(crate) fn check_joints(
    tables: &Tables,
    specs: &[TableSpec],
    joints: &Joints<'_>,
) -> Result<(), ConfigError> {
    for spec in specs.iter().filter(|s| s.split().0.is_none()) {
        if let Some(value) = tables.0.get(spec.name) {
            (spec.check_joints)(value, joints)?;
        }
    }
    Ok(())
}

impl Config {
    /// The controller table `T` of this config (its default when the config has none, e.g.
    /// when `T`'s controller is not registered).
    pub fn table<T: Table>(&self) -> Result<T, ConfigError> {
        match self.controllers.0.get(T::NAME) {
            Some(value) => decode(value.clone(), &self.origin),
            None => Ok(T::default()),
        }
    }

    /// Sets the controller table `T` of this config (what `--set NAME.key=value` would do on a
    /// config already loaded); checked as the loader checks it.
    pub fn set_table<T: Table>(&mut self, table: &T) -> Result<(), ConfigError> {
        table.check(&self.origin)?;
        let value = toml::Value::try_from(table)
            .map_err(|e| key_error(&self.origin, T::NAME.to_string(), &e.to_string()))?;
        self.controllers.0.insert(T::NAME.to_string(), value);
        Ok(())
    }
}
