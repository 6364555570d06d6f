//! The controllers by name: what `sim.controller` accepts. Each entry has a name (as the
//! config spells it), a one-line description, and a factory that builds the controller of a
//! config for an arm from (&[`Config`], &[`Bound`], &[`Model`]).
//!
//! The built-in controllers are registered here, in the order of [`builtin_names`]. A user's
//! crate adds its own with [`register`] before it loads a config; from then on the name works
//! wherever a built-in one does: `sim.controller` in a config or `--set`, `experiment::run`,
//! `study::sweep_with` over `sim.controller`, and a compare study.
//!
//! ```
//! use smfel::control::any::AnyController;
//! use smfel::config::registry::{self, Entry};
//!
//! // PD alone under another name: the factory gets the config, its per-joint values for the
//! // arm and the model.
//! registry::register(Entry::new("my_pd", "PD alone, registered by a user", |_, bound, _| {
//!     Ok(AnyController::custom(bound.pd.clone()))
//! }))
//! .unwrap();
//! assert!(registry::names().contains(&"my_pd"));
//! assert!(registry::register(Entry::new("pd", "again", |_, b, _| {
//!     Ok(AnyController::custom(b.pd.clone()))
//! }))
//! .is_err());
//! ```

use std::sync::{Arc, LazyLock, RwLock};

mod scenarios;

pub use self::scenarios::{
    register_scenario, scenario, scenario_names, ScenarioContext, ScenarioEntry, ScenarioFactory,
    StudyMagnitude,
};
use super::tables::TableSpec;
use super::value::Table;
use crate::config::{Bound, Config, ConfigError};
use crate::control::any::AnyController;
use crate::mujoco::Model;
use crate::plant::ModelError;

/// Builds a registered controller of a config for an arm: the config, its per-joint values for
/// the arm's joints, and the loaded model.
pub type Factory =
    Arc<dyn Fn(&Config, &Bound, &Model) -> Result<AnyController, BuildError> + Send + Sync>;

/// Why a registered controller could not be built for an arm.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The arm's model does not allow it (e.g. an analytic model the chain does not cover).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Its config does not fit the arm (a per-joint list of the wrong length).
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// A registered controller.
#[derive(Clone)]
pub struct Entry {
    /// The name `sim.controller` takes for it (and the summary records).
    pub name: &'static str,
    /// What it is, in one line.
    pub description: &'static str,
    /// Whether the figures' titles show `nn.alpha` (the controllers whose gain it is).
    pub alpha_in_titles: bool,
    /// The config tables it reads (its own `[NAME]`, if it has one).
    pub tables: Vec<TableSpec>,
    factory: Factory,
}

impl std::fmt::Debug for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Entry")
            .field("name", &self.name)
            .field("description", &self.description)
            .field("alpha_in_titles", &self.alpha_in_titles)
            .field("tables", &self.tables)
            .finish_non_exhaustive()
    }
}

impl Entry {
    /// An entry for the controller `name`, built by `factory`.
    pub fn new(
        name: &'static str,
        description: &'static str,
        factory: impl Fn(&Config, &Bound, &Model) -> Result<AnyController, BuildError>
            + Send
            + Sync
            + 'static,
    ) -> Self {
        Entry {
            name,
            description,
            alpha_in_titles: false,
            tables: Vec::new(),
            factory: Arc::new(factory),
        }
    }

    /// The same entry, reading the config table `T` (`[T::NAME]`): the loader then reads,
    /// checks and echoes it, and the factory gets it with [`Config::table`].
    pub fn table<T: Table>(mut self) -> Self {
        self.tables.push(TableSpec::of::<T>());
        self
    }

    /// The same entry, with `nn.alpha` in the figures' titles.
    pub fn alpha_in_titles(mut self) -> Self {
        self.alpha_in_titles = true;
        self
    }

    /// The controller of `config` for the arm of `bound` in `model`, named after this entry.
    pub fn build(
        &self,
        config: &Config,
        bound: &Bound,
        model: &Model,
    ) -> Result<AnyController, BuildError> {
        Ok((self.factory)(config, bound, model)?.named(self.name))
    }
}

/// A controller that cannot be registered.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RegistryError {
    /// The name is registered already (or a built-in scenario kind's).
    #[error("`{0}` is registered already")]
    Taken(&'static str),
    /// The name is not one a config can spell (empty, or not lowercase letters, digits and
    /// `_`; a scenario's table must be `scenario.NAME`).
    #[error("`{0}` cannot be a name: use lowercase letters, digits and `_` (a scenario's table: scenario.NAME)")]
    BadName(&'static str),
    /// Its table's name is a table of the schema, or another controller's table.
    #[error("controller `{0}`: the config table `[{1}]` is taken (a schema table or another controller's)")]
    TableTaken(&'static str, &'static str),
}

/// A list of named entries behind a lock: the controllers, the scenarios.
pub(crate) struct List<E: 'static>(LazyLock<RwLock<Vec<E>>>);

/// What a [`List`] holds.
pub(crate) trait Named: Clone {
    /// The name it is registered under.
    fn name(&self) -> &'static str;
}

impl<E: Named> List<E> {
    /// A list that starts with what `init` gives.
    pub(crate) const fn new(init: fn() -> RwLock<Vec<E>>) -> Self {
        List(LazyLock::new(init))
    }

    pub(crate) fn read(&self) -> std::sync::RwLockReadGuard<'_, Vec<E>> {
        // A panic while the lock is held cannot leave the list half-written (pushes only).
        self.0.read().unwrap_or_else(|e| e.into_inner())
    }

    /// Adds `entry`; refuses a name that a config cannot spell or that is taken, and whatever
    /// `refuse` refuses (given the entries there are).
    pub(crate) fn register(
        &self,
        entry: E,
        refuse: impl FnOnce(&[E], &E) -> Result<(), RegistryError>,
    ) -> Result<(), RegistryError> {
        let name = entry.name();
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !ok {
            return Err(RegistryError::BadName(name));
        }
        let mut list = self.0.write().unwrap_or_else(|e| e.into_inner());
        if list.iter().any(|e| e.name() == name) {
            return Err(RegistryError::Taken(name));
        }
        refuse(&list, &entry)?;
        list.push(entry);
        Ok(())
    }

    /// The entry called `name`, if registered.
    pub(crate) fn get(&self, name: &str) -> Option<E> {
        self.read().iter().find(|e| e.name() == name).cloned()
    }

    /// Every name, in the order of registration.
    pub(crate) fn names(&self) -> Vec<&'static str> {
        self.read().iter().map(Named::name).collect()
    }
}

impl Named for Entry {
    fn name(&self) -> &'static str {
        self.name
    }
}

static REGISTRY: List<Entry> = List::new(|| RwLock::new(super::controllers::builtins()));

fn read() -> std::sync::RwLockReadGuard<'static, Vec<Entry>> {
    REGISTRY.read()
}

/// Registers a controller under its name; refuses a name that is taken or malformed, and a
/// table that is a schema table or another controller's.
pub fn register(entry: Entry) -> Result<(), RegistryError> {
    REGISTRY.register(entry, |list, entry| {
        for spec in &entry.tables {
            let taken = super::layers::is_schema_table(spec.name)
                || list
                    .iter()
                    .flat_map(|e| e.tables.iter())
                    .any(|t| t.name == spec.name);
            if taken {
                return Err(RegistryError::TableTaken(entry.name, spec.name));
            }
        }
        Ok(())
    })
}

/// The entry called `name`, if registered.
pub fn get(name: &str) -> Option<Entry> {
    REGISTRY.get(name)
}

/// Every registered name, the built-in ones first, then in the order of registration.
pub fn names() -> Vec<&'static str> {
    REGISTRY.names()
}

/// The built-in controllers' names, in their table order.
pub fn builtin_names() -> Vec<&'static str> {
    super::controllers::builtins()
        .iter()
        .map(|e| e.name)
        .collect()
}

/// The config tables of every registered controller, each once, in registration order.
pub fn tables() -> Vec<TableSpec> {
    let mut out: Vec<TableSpec> = Vec::new();
    for spec in read().iter().flat_map(|e| e.tables.iter()) {
        if !out.iter().any(|t| t.name == spec.name) {
            out.push(*spec);
        }
    }
    out.extend(scenarios::tables());
    out
}

impl AnyController {
    /// Builds the controller `config.sim.controller` names, from its registry entry (see
    /// [this registry](self)), for the arm in `model`.
    pub fn from_config(config: &Config, bound: &Bound, model: &Model) -> Result<Self, BuildError> {
        let name = config.sim.controller.name();
        let entry = get(name).ok_or_else(|| {
            BuildError::Model(ModelError::Unsupported {
                path: model.path().to_path_buf(),
                reason: format!(
                    "sim.controller = \"{name}\" is not registered; the controllers are {}",
                    names().join(", ")
                ),
            })
        })?;
        entry.build(config, bound, model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtins_are_the_config_spellings_in_table_order() {
        assert_eq!(
            builtin_names(),
            [
                "smfel",
                "pd",
                "computed_torque",
                "integrator",
                "pid",
                "smc",
                "fel_gradient"
            ]
        );
        assert!(matches!(
            register(Entry::new("Bad Name", "", |_, b, _| Ok(AnyController::pd(
                b.pd.clone()
            )))),
            Err(RegistryError::BadName(_))
        ));
    }
}
