//! `smfel bench`: what each part of a run costs next to `mj_step`, per model.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::common::print_out;
use super::common::{after_print, bad_input, duration_from_env, env_duration_hint, error, fail};
use super::exit;
use crate::output::OutputDir;

#[derive(Debug, Args)]
pub(super) struct BenchArgs {
    /// The MJCF models (default: the paper arm and the three- and six-joint arms).
    models: Vec<PathBuf>,
    /// Simulated seconds per repetition [default: 10; SMFEL_DURATION, when set and not empty,
    /// stands for it].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Interleaved repetitions per case (the median is reported).
    #[arg(long, default_value_t = 7)]
    reps: usize,
    /// N of the decimated-logging cases.
    #[arg(long, value_name = "N", default_value_t = 10)]
    log_every: u64,
    /// Do not time mujoco-testspeed (libmujoco-samples) beside the cases.
    #[arg(long)]
    no_testspeed: bool,
    /// Folder for bench.json.
    #[arg(long, value_name = "DIR", default_value = "out/bench")]
    out: PathBuf,
    /// Overwrite an existing bench.json.
    #[arg(long)]
    force: bool,
}

/// The file `smfel bench` writes into `--out`.
const BENCH_JSON: &str = "bench.json";

pub(super) fn bench(args: BenchArgs) -> u8 {
    let duration = match args
        .duration
        .map_or_else(duration_from_env, |d| Ok(Some(d)))
    {
        Ok(d) => d.unwrap_or(10.0),
        Err(code) => return code,
    };
    if !(duration.is_finite() && duration > 0.0 && duration <= 3600.0) {
        return bad_input(env_duration_hint(
            args.duration,
            format!("bench: --duration must be a number of seconds in (0, 3600], got {duration}"),
        ));
    }
    if args.reps == 0 || args.log_every == 0 {
        return bad_input("bench: --reps and --log-every must be at least 1");
    }
    let models = if args.models.is_empty() {
        ["two_link", "three_link", "puma560"]
            .iter()
            .map(|m| PathBuf::from(format!("models/{m}.xml")))
            .collect()
    } else {
        args.models
    };
    let opts = crate::bench::BenchOptions {
        models,
        duration_s: duration,
        reps: args.reps,
        log_every: args.log_every,
        testspeed: !args.no_testspeed,
    };
    // The folder is checked (and locked) before any case runs: a file as --out, or a
    // bench.json already there without --force, is refused up front, not after minutes.
    let mut out = match OutputDir::open(&args.out, &[BENCH_JSON], args.force) {
        Ok(o) => o,
        Err(e) => return fail(&e),
    };
    let report = match crate::bench::bench(&opts) {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    let json = out.path(BENCH_JSON);
    let saved = serde_json::to_string_pretty(&report)
        .map_err(std::io::Error::other)
        .and_then(|text| {
            let (mut file, _) = out.create(BENCH_JSON).map_err(|e| e.source)?;
            file.write_all((text + "\n").as_bytes())?;
            file.sync_all()
        })
        .and_then(|()| out.finish().map_err(|e| e.source))
        .map_err(|e| format!("{}: {e}", json.display()));
    let printed = print_out(&format!(
        "{}\nbench.json in {}\n",
        report.table(),
        json.display()
    ));
    match saved {
        Ok(()) => after_print(printed, exit::OK),
        Err(e) => {
            error(e);
            exit::OUTPUT
        }
    }
}
