//! Scenarios of the crate registered like a user's ([`super::registry::ScenarioEntry`]): one
//! file here each (its hook, its `[scenario.NAME]` table and `pub fn entry() -> ScenarioEntry`)
//! and its name in the list below. The six scenarios of [`crate::scenario::NAMES`] predate the
//! registry and keep their typed tables in [`super::scenario`], which computed torque's
//! `informed` and the summary read. None of these four takes part in the default study of
//! `smfel compare`; a study file's `[[scenario]]` may give their tables.

use super::registry::ScenarioEntry;

/// Declares the files and the list of the crate's registered scenarios.
macro_rules! builtins {
    ($($name:ident),* $(,)?) => {
        $(pub mod $name;)*

        /// The crate's registered scenarios, in their order.
        pub(crate) fn builtins() -> Vec<ScenarioEntry> {
            vec![$($name::entry()),*]
        }
    };
}

builtins![torque_response, torque_noise, pulses, parameter_error];
