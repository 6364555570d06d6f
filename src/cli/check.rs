//! `smfel check`: the analytic chain model against the engine, at random states.

use std::path::PathBuf;

use clap::Args;

use super::common::{after_print, bad_input, error, print_out};
use super::exit;
use super::DEFAULT_MODEL;
use crate::check::{self, CheckParams};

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
    let printed = print_out(&report.to_string());
    let code = if report.pass() {
        exit::OK
    } else {
        error("the analytic model and the engine disagree beyond tolerance");
        exit::FAILURE
    };
    after_print(printed, code)
}
