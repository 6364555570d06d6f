//! `smfel config`: the resolved configuration of a model as TOML.

use std::path::PathBuf;

use clap::Args;

use super::common::{after_print, bad_input, error, print_out, ConfigArgs};
use super::exit;
use super::DEFAULT_MODEL;
use crate::config::Config;

#[derive(Debug, Args)]
pub(super) struct PrintConfigArgs {
    /// The MJCF model, whose preset is laid over the defaults.
    #[arg(default_value = DEFAULT_MODEL)]
    model: PathBuf,
    #[command(flatten)]
    config: ConfigArgs,
}

/// Prints the configuration a run of the model would use, after checking it against the model
/// as a run does (the model loads, its arm is supported, every per-joint value fits).
pub(super) fn print_config(args: &PrintConfigArgs) -> u8 {
    let loaded = Config::load_for_model(
        &args.model,
        args.config.config.as_deref(),
        &args.config.sets,
    )
    .map_err(|e| e.to_string())
    .and_then(|(config, preset)| {
        let model = crate::mujoco::Model::from_xml(&args.model).map_err(|e| e.to_string())?;
        let robot = crate::robot::Robot::from_model(&model).map_err(|e| e.to_string())?;
        config
            .bind(&args.model, &robot.joint_names())
            .map_err(|e| e.to_string())?;
        Ok((config, preset, model))
    });
    match loaded {
        Ok((config, _, model)) => match toml::to_string_pretty(&config) {
            Ok(text) => {
                // What will spoil a run, on stderr: stdout stays the TOML below.
                warn_advice(&model, &config);
                // The derived numbers of "auto" first, as comments: the output stays TOML.
                let design = config.design.as_ref().map(|d| d.to_string());
                after_print(print_out(&(design.unwrap_or_default() + &text)), exit::OK)
            }
            Err(e) => {
                error(e);
                exit::OUTPUT
            }
        },
        Err(e) => bad_input(e),
    }
}

/// Prints [`crate::config::advise`]'s items as `warning: ...` lines on stderr (one line saying
/// the advice could not be computed if it failed); never changes the exit code.
pub(super) fn warn_advice(model: &crate::mujoco::Model, config: &Config) {
    match crate::config::advise(model, config) {
        Ok(items) => items.iter().for_each(warning),
        Err(e) => warning(format!("no advice for {}: {e}", model.path().display())),
    }
}

/// Prints `warning: {msg}` on stderr (a failed write is ignored: a warning never fails a
/// command).
fn warning(msg: impl std::fmt::Display) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "warning: {msg}");
}

/// The advice at the start of `smfel run`, on stderr before the loop (no output file and no
/// stdout changes). Left out: the control period, which the run refuses in its own one-line
/// error (`smfel config` names the fix), and, on the analytic plant or under computed torque,
/// joint ranges and contacts, which those refuse themselves. Silent when the advice cannot be
/// computed: the run then reports the model's problem itself.
pub(super) fn warn_before_run(
    model: &std::path::Path,
    config: &Config,
    plant: crate::plant::PlantKind,
) {
    use crate::config::{Advice, ControllerKind};
    let Ok(model) = crate::mujoco::Model::from_xml(model) else {
        return;
    };
    let Ok(items) = crate::config::advise(&model, config) else {
        return;
    };
    let analytic = plant == crate::plant::PlantKind::Analytic
        || config.sim.controller == ControllerKind::ComputedTorque;
    items
        .iter()
        .filter(|a| match a {
            Advice::ControlPeriod { .. } => false,
            Advice::JointRange { .. } | Advice::Contact { .. } => !analytic,
            _ => true,
        })
        .for_each(warning);
}
