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
    /// Print every configuration key (unit, default, per joint or not, meaning) and exit; no
    /// model is read.
    #[arg(long)]
    keys: bool,
    /// With --keys: the table as Markdown, as docs/configuration.md holds it.
    #[arg(long, requires = "keys")]
    markdown: bool,
    /// Print each resolved value with the layer it came from (defaults, the preset file, the
    /// --config file, --set, or derived: "auto" and kI), instead of the TOML.
    #[arg(long, conflicts_with = "keys")]
    origin: bool,
}

/// Prints the configuration a run of the model would use, after checking it against the model
/// as a run does (the model loads, its arm is supported, every per-joint value fits).
pub(super) fn print_config(args: &PrintConfigArgs) -> u8 {
    if args.keys {
        let text = if args.markdown {
            crate::config::keys::keys_markdown()
        } else {
            crate::config::keys::keys_text()
        };
        return after_print(print_out(&text), exit::OK);
    }
    let loaded = Config::load_for_model(
        &args.model,
        args.config.config.as_deref(),
        &args.config.sets,
    )
    .map_err(|e| e.to_string())
    .and_then(|(config, _preset)| {
        let model = crate::mujoco::Model::from_xml(&args.model).map_err(|e| e.to_string())?;
        let robot = crate::robot::Robot::from_model(&model).map_err(|e| e.to_string())?;
        let bound = config
            .bind(&args.model, &robot.joint_names())
            .map_err(|e| e.to_string())?;
        Ok((config, bound, model))
    });
    match loaded {
        Ok((config, bound, model)) if args.origin => {
            warn_advice(&model, &config);
            match origins(args, &config, &bound) {
                Ok(text) => after_print(print_out(&text), exit::OK),
                Err(e) => bad_input(e),
            }
        }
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
    use crate::config::ControllerKind;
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
        .filter(|a| match a.kind() {
            "control_period" => false,
            "joint_range" | "contact" => !analytic,
            _ => true,
        })
        .for_each(warning);
}

/// `smfel config --origin`: one line per resolved leaf value, `key = value  # layer`, the
/// layer being the one that gave it last ([`Config::layer_origins`]), "auto (derived from
/// the model)" for the design's `"auto"` keys, and "default" for serde's own defaults; then
/// the values derived at bind time that the TOML leaves out (`pid.ki` = kP²/(4kD) when not
/// given), resolved per joint.
fn origins(
    args: &PrintConfigArgs,
    config: &Config,
    bound: &crate::config::Bound,
) -> Result<String, crate::config::ConfigError> {
    let layers = Config::layer_origins(
        &args.model,
        args.config.config.as_deref(),
        &args.config.sets,
    )?;
    let value = toml::Value::try_from(config).map_err(|e| crate::config::ConfigError::Key {
        origin: config.origin.clone(),
        key: String::new(),
        message: format!("cannot print the configuration: {e}"),
    })?;
    let table = value.as_table().cloned().unwrap_or_default();
    let auto: Vec<String> = config
        .design
        .as_ref()
        .map(|d| d.auto.clone())
        .unwrap_or_default();
    let joints = crate::config::Joints {
        origin: &config.origin,
        model: &args.model,
        names: &bound.joints,
    };
    let ct_gains = config
        .table::<crate::config::ComputedTorqueConfig>()
        .and_then(|t| t.gains(&bound.pd, &joints))
        .ok();
    let mut rows = Vec::new();
    for key in crate::config::layers::leaf_keys(&table) {
        let mut at = Some(&value);
        for part in key.split('.') {
            at = at.and_then(|v| v.get(part));
        }
        let mut shown = at.map(inline).unwrap_or_default();
        let mut origin = None;
        if shown == "\"auto\"" {
            if let Some(gain) = ct_gains.as_ref().and_then(|g| match key.as_str() {
                "computed_torque.kp" => Some(&g.kp),
                "computed_torque.kd" => Some(&g.kd),
                _ => None,
            }) {
                let list: Vec<String> = gain.iter().map(|v| crate::config::show(*v)).collect();
                shown = format!("[{}]", list.join(", "));
                origin = Some(format!(
                    "auto (omega_n = 30 rad/s, zeta = 1), {}",
                    layers.get(&key).map(String::as_str).unwrap_or("default")
                ));
            }
        }
        // The output layer's radius and bound are per joint in the design (7 and 2 N m times
        // the joint's output scale), while the TOML keeps the base number: show what the run
        // uses.
        let per_joint: Option<fn(&crate::config::design::JointDesign) -> f64> = match key.as_str() {
            "nn.robust.sigma_w2_radius" => Some(|j| j.sigma_w2_radius),
            "nn.robust.projection_b_w2" => Some(|j| j.projection_b_w2),
            _ => None,
        };
        if let (Some(f), Some(design), true) = (per_joint, &config.design, auto.contains(&key)) {
            if crate::config::design::scales_output(&design.auto) {
                let list: Vec<String> = design
                    .joints
                    .iter()
                    .map(|j| crate::config::show(f(j)))
                    .collect();
                shown = format!("[{}]", list.join(", "));
                origin = Some(format!(
                    "auto (derived from the model: {shown_base} N m x each joint's output scale)",
                    shown_base = at.map(inline).unwrap_or_default()
                ));
            }
        }
        let origin = if let Some(o) = origin {
            o
        } else if auto.contains(&key) {
            "auto (derived from the model)".to_string()
        } else {
            layers
                .get(&key)
                .cloned()
                .unwrap_or_else(|| "default".into())
        };
        rows.push((key, shown, origin));
    }
    if config.sim.controller == crate::config::ControllerKind::Pid
        || config.controllers.names().any(|n| n == "pid")
    {
        let given = table.get("pid").and_then(|t| t.get("ki")).is_some();
        if !given {
            let ki = crate::control::pid::Pid::ki_rule(&bound.pd);
            let list: Vec<String> = ki.iter().map(|v| crate::config::show(*v)).collect();
            rows.push((
                "pid.ki".into(),
                format!("[{}]", list.join(", ")),
                "derived: kP^2 / (4 kD) per joint".into(),
            ));
        }
    }
    let width = rows
        .iter()
        .map(|(k, v, _)| k.len() + v.len() + 3)
        .max()
        .unwrap_or(0);
    let mut out = format!(
        "# {}: each value and the layer it came from (later wins: defaults, preset, --config, --set)\n",
        args.model.display()
    );
    for (k, v, o) in rows {
        let line = format!("{k} = {v}");
        out.push_str(&format!("{line:<width$}  # {o}\n"));
    }
    Ok(out)
}

/// A TOML value on one line.
fn inline(v: &toml::Value) -> String {
    match v {
        toml::Value::Array(items) => {
            let parts: Vec<String> = items.iter().map(inline).collect();
            format!("[{}]", parts.join(", "))
        }
        toml::Value::Table(t) => {
            let parts: Vec<String> = t
                .iter()
                .map(|(k, v)| format!("{k} = {}", inline(v)))
                .collect();
            format!("{{ {} }}", parts.join(", "))
        }
        other => other.to_string(),
    }
}
