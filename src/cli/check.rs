//! `smfel check`: the analytic chain model against the engine, at random states.

use std::path::PathBuf;

use clap::Args;

use super::common::{after_print, bad_input, error, print_out};
use super::exit;
use super::DEFAULT_MODEL;
use crate::check::{self, CheckParams};
use crate::report::text::{lpad, pad};

#[derive(Debug, Args)]
pub(super) struct CheckArgs {
    /// The MJCF model.
    #[arg(default_value = DEFAULT_MODEL)]
    model: PathBuf,
    /// Number of random states.
    #[arg(long, default_value_t = CheckParams::default().states)]
    states: usize,
    /// Seed of the random states.
    #[arg(long, default_value_t = CheckParams::default().seed)]
    seed: u64,
}

pub(super) fn check(args: &CheckArgs) -> u8 {
    let model = match crate::mujoco::Model::from_xml(&args.model) {
        Ok(m) => std::sync::Arc::new(m),
        Err(e) => return bad_input(e),
    };
    let params = CheckParams {
        states: args.states,
        seed: args.seed,
        ..CheckParams::default()
    };
    let report = match check::cross_check(&model, &params) {
        Ok(r) => r,
        Err(e) => return bad_input(e),
    };
    let mut text = format!(
        "analytic chain model (Newton–Euler, CRBA) vs MuJoCo {} on {} ({} joints; {} random \
         states, seed {}; {} s trajectory, {} integrator)\n",
        crate::mujoco::version(),
        args.model.display(),
        report.dof,
        report.states,
        report.seed,
        params.trajectory_s,
        report.integrator
    );
    let masses: Vec<String> = report
        .body_names
        .iter()
        .zip(&report.body_masses)
        .map(|(b, m)| format!("{b} {m} kg"))
        .collect();
    text += &format!(
        "read from the model: joints {}; bodies {}; gears {:?}; gravity {:?} m/s²\n\n",
        report.joint_names.join(", "),
        masses.join(", "),
        report.gears,
        report.gravity
    );
    text += &format!(
        "{}  {:>20}  {:>10}  {:>9}  verdict\n",
        pad("quantity", 36),
        "worst |Δ|",
        "worst rel",
        "tolerance"
    );
    for row in &report.rows {
        let abs = format!("{:.3e} {}", row.worst_abs, row.unit);
        let rel = row
            .worst_rel
            .map_or("-".to_string(), |r| format!("{r:.3e}"));
        let tol = match row.worst_rel {
            Some(_) => format!("{:.0e} rel", row.tolerance),
            None => format!("{:.0e} {}", row.tolerance, row.unit),
        };
        let verdict = match row.verdict() {
            check::Verdict::Pass => "pass",
            check::Verdict::Fail => "FAIL",
            check::Verdict::Skipped => "skipped",
        };
        text += &format!(
            "{}  {}  {:>10}  {:>9}  {verdict}\n",
            pad(row.quantity, 36),
            lpad(&abs, 20),
            rel,
            tol,
        );
    }
    for note in &report.notes {
        text += &format!("note: {note}\n");
    }
    let printed = print_out(&text);
    let code = if report.pass() {
        exit::OK
    } else {
        error("the analytic model and the engine disagree beyond tolerance");
        exit::FAILURE
    };
    after_print(printed, code)
}
