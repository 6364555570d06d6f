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

use std::path::Path;
use std::sync::{Arc, LazyLock, RwLock};

use super::tables::TableSpec;
use super::value::{Joints, Table};
use crate::config::{Bound, Config, ConfigError};
use crate::control::any::AnyController;
use crate::mujoco::Model;
use crate::plant::ModelError;
use crate::robot::Robot;
use crate::scenario::Scenario;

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

static REGISTRY: LazyLock<RwLock<Vec<Entry>>> =
    LazyLock::new(|| RwLock::new(super::controllers::builtins()));

fn read() -> std::sync::RwLockReadGuard<'static, Vec<Entry>> {
    // A panic while the lock is held cannot leave the list half-written (pushes only).
    REGISTRY.read().unwrap_or_else(|e| e.into_inner())
}

/// Registers a controller under its name; refuses a name that is taken or malformed.
pub fn register(entry: Entry) -> Result<(), RegistryError> {
    let ok = !entry.name.is_empty()
        && entry
            .name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        return Err(RegistryError::BadName(entry.name));
    }
    let mut list = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if list.iter().any(|e| e.name == entry.name) {
        return Err(RegistryError::Taken(entry.name));
    }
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
    list.push(entry);
    Ok(())
}

/// The entry called `name`, if registered.
pub fn get(name: &str) -> Option<Entry> {
    read().iter().find(|e| e.name == name).cloned()
}

/// Every registered name, the built-in ones first, then in the order of registration.
pub fn names() -> Vec<&'static str> {
    read().iter().map(|e| e.name).collect()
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
    out.extend(read_scenarios().iter().map(|e| e.table));
    out
}

/// What a registered scenario is built for: the arm, its model file, the control period.
#[derive(Debug)]
pub struct ScenarioContext<'a> {
    /// Where the configuration came from, for messages.
    pub origin: &'a str,
    /// The model file, for messages.
    pub model: &'a Path,
    /// The arm.
    pub robot: &'a Robot,
    /// Its joints' names, joint 1 first.
    pub joint_names: &'a [String],
    /// The control period (s).
    pub dt_s: f64,
}

impl ScenarioContext<'_> {
    /// The arm's joints, to resolve per-joint keys against.
    pub fn joints(&self) -> Joints<'_> {
        Joints {
            origin: self.origin,
            model: self.model,
            names: self.joint_names,
        }
    }
}

/// Builds a registered scenario's hook from its table's TOML value for an arm.
pub type ScenarioFactory = Arc<
    dyn Fn(&toml::Value, &ScenarioContext<'_>) -> Result<Box<dyn Scenario + Send>, ConfigError>
        + Send
        + Sync,
>;

/// The table of a registered scenario in the default study of `smfel compare`, for an arm and
/// a run of the given duration (s).
pub type StudyMagnitude = Arc<dyn Fn(&Robot, f64) -> Option<toml::Value> + Send + Sync>;

/// A registered scenario: a kind beside the built-in ones of [`crate::scenario::NAMES`], with
/// its table `[scenario.NAME]` (off when absent), its hook, and its magnitude in the default
/// study (if it takes part in it).
#[derive(Clone)]
pub struct ScenarioEntry {
    /// Its name: `[scenario.NAME]`, and the kind's name in a compare study.
    pub name: &'static str,
    /// What it does, in one line.
    pub description: &'static str,
    table: TableSpec,
    factory: ScenarioFactory,
    magnitude: Option<StudyMagnitude>,
}

impl std::fmt::Debug for ScenarioEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScenarioEntry")
            .field("name", &self.name)
            .field("description", &self.description)
            .finish_non_exhaustive()
    }
}

impl ScenarioEntry {
    /// The scenario of the table `T` (whose `NAME` is `scenario.NAME`), built by `build` from
    /// the table, checked as `T` says, for an arm. Its hooks run after the built-in
    /// scenarios' in every control step.
    pub fn new<T: Table, S: Scenario + Send + 'static>(
        description: &'static str,
        build: impl Fn(&T, &ScenarioContext<'_>) -> Result<S, ConfigError> + Send + Sync + 'static,
    ) -> Self {
        ScenarioEntry {
            name: T::NAME.strip_prefix("scenario.").unwrap_or(T::NAME),
            description,
            table: TableSpec::optional::<T>(),
            factory: Arc::new(move |value, ctx| {
                let table: T = super::tables::decode(value.clone(), ctx.origin)?;
                table.check_joints(&ctx.joints())?;
                Ok(Box::new(build(&table, ctx)?))
            }),
            magnitude: None,
        }
    }

    /// The same entry, in the default study of `smfel compare` with the table `magnitude`
    /// gives for an arm and a run duration (s).
    pub fn in_default_study<T: Table>(
        mut self,
        magnitude: impl Fn(&Robot, f64) -> T + Send + Sync + 'static,
    ) -> Self {
        self.magnitude = Some(Arc::new(move |robot, run_s| {
            toml::Value::try_from(magnitude(robot, run_s)).ok()
        }));
        self
    }

    /// Its hook for an arm, from its table's value.
    pub fn build(
        &self,
        value: &toml::Value,
        ctx: &ScenarioContext<'_>,
    ) -> Result<Box<dyn Scenario + Send>, ConfigError> {
        (self.factory)(value, ctx)
    }

    /// Whether it takes part in the default study.
    pub fn in_study(&self) -> bool {
        self.magnitude.is_some()
    }

    /// Its table in the default study, for an arm and a run duration (s); `None` when it takes
    /// no part in it.
    pub fn magnitude(&self, robot: &Robot, run_s: f64) -> Option<toml::Value> {
        self.magnitude.as_ref().and_then(|m| m(robot, run_s))
    }
}

static SCENARIOS: LazyLock<RwLock<Vec<ScenarioEntry>>> =
    LazyLock::new(|| RwLock::new(super::scenarios::builtins()));

fn read_scenarios() -> std::sync::RwLockReadGuard<'static, Vec<ScenarioEntry>> {
    SCENARIOS.read().unwrap_or_else(|e| e.into_inner())
}

/// Registers a scenario under its name; refuses a name that is malformed, a built-in kind's
/// (or `nominal`), or registered already.
pub fn register_scenario(entry: ScenarioEntry) -> Result<(), RegistryError> {
    let ok = !entry.name.is_empty()
        && entry.table.name.starts_with("scenario.")
        && entry
            .name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        return Err(RegistryError::BadName(entry.name));
    }
    let mut list = SCENARIOS.write().unwrap_or_else(|e| e.into_inner());
    let builtin = crate::scenario::NAMES.contains(&entry.name) || entry.name == "nominal";
    if builtin || list.iter().any(|e| e.name == entry.name) {
        return Err(RegistryError::Taken(entry.name));
    }
    list.push(entry);
    Ok(())
}

/// The registered scenario called `name`, if any.
pub fn scenario(name: &str) -> Option<ScenarioEntry> {
    read_scenarios().iter().find(|e| e.name == name).cloned()
}

/// The registered scenarios' names, in the order of registration.
pub fn scenario_names() -> Vec<&'static str> {
    read_scenarios().iter().map(|e| e.name).collect()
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
