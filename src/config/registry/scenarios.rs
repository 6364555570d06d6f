//! The registered scenarios: kinds beside the built-in ones of [`crate::scenario::NAMES`],
//! each with its table `[scenario.NAME]`, its hook and its magnitude in the default study.

use std::path::Path;
use std::sync::{Arc, RwLock};

use super::{List, Named, RegistryError};
use crate::config::tables::TableSpec;
use crate::config::value::{Joints, Table};
use crate::config::ConfigError;
use crate::robot::Robot;
use crate::scenario::Scenario;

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
                let table: T = crate::config::tables::decode(value.clone(), ctx.origin)?;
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

static SCENARIOS: List<ScenarioEntry> =
    List::new(|| RwLock::new(crate::config::scenarios::builtins()));

impl Named for ScenarioEntry {
    fn name(&self) -> &'static str {
        self.name
    }
}

/// The registered scenarios' tables.
pub(super) fn tables() -> Vec<TableSpec> {
    SCENARIOS.read().iter().map(|e| e.table).collect()
}

/// Registers a scenario under its name; refuses a name that is malformed, a built-in kind's
/// (or `nominal`), or registered already.
pub fn register_scenario(entry: ScenarioEntry) -> Result<(), RegistryError> {
    if !entry.table.name.starts_with("scenario.") {
        return Err(RegistryError::BadName(entry.table.name));
    }
    SCENARIOS.register(entry, |_, entry| {
        let builtin = crate::scenario::NAMES.contains(&entry.name) || entry.name == "nominal";
        if builtin {
            return Err(RegistryError::Taken(entry.name));
        }
        Ok(())
    })
}

/// The registered scenario called `name`, if any.
pub fn scenario(name: &str) -> Option<ScenarioEntry> {
    SCENARIOS.get(name)
}

/// The registered scenarios' names, in the order of registration.
pub fn scenario_names() -> Vec<&'static str> {
    SCENARIOS.names()
}
