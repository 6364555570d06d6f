//! The command-line front end: parse, call the library, map errors to messages and exit codes.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use smfel::check::{self, CheckParams};
use smfel::config::Config;
use smfel::experiment::{self, PlantKind, RunError, RunOptions};
use smfel::output::OutputError;
use smfel::sim::{Observer, Status, Step, WriteError};
use smfel::study::{self, PointError, SweepAxis, SweepError, SweepOptions};

/// Exit codes (also in the README).
pub mod exit {
    /// Success.
    pub const OK: u8 = 0;
    /// A check failed (`smfel check` out of tolerance), or an internal error such as a
    /// signal handler that cannot be installed.
    pub const FAILURE: u8 = 1;
    /// Bad usage or input: arguments, model, config.
    pub const INPUT: u8 = 2;
    /// The run diverged; its data up to the divergence is on disk.
    pub const DIVERGED: u8 = 3;
    /// An output could not be written.
    pub const OUTPUT: u8 = 4;
    /// Interrupted by SIGINT/SIGTERM; the data so far is on disk.
    pub const INTERRUPTED: u8 = 130;
}

const DEFAULT_MODEL: &str = "models/two_link.xml";

/// Sliding-mode feedback-error-learning neurocontrol of robot arms, MuJoCo in the loop.
#[derive(Debug, Parser)]
#[command(name = "smfel", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the paper's experiment (the default when no command is given).
    Run(RunArgs),
    /// Cross-check the analytic dynamics against the MuJoCo engine.
    Check(CheckArgs),
    /// Run the experiment once per value of a config key (or per point of a grid of keys), in
    /// parallel.
    Sweep(Box<SweepArgs>),
    /// Print the resolved configuration of a model as TOML.
    Config(PrintConfigArgs),
    /// Run controllers × scenarios × seeds (default: every controller under every scenario
    /// kind, seeds 1..3) in parallel and write compare.csv, its summary and figures.
    Compare(CompareArgs),
    /// Time the engine, the loop, the logs and the controller side by side, per model.
    Bench(BenchArgs),
}

#[derive(Debug, Args)]
struct CompareArgs {
    #[command(flatten)]
    common: ExperimentArgs,
    /// Controllers, comma-separated (default: all), e.g. pd,smfel,computed_torque.
    #[arg(long, value_name = "C1,C2,...")]
    controllers: Option<String>,
    /// Scenario kinds with their default magnitudes, comma-separated (default: all), from
    /// nominal, payload, friction, disturbance, sensor_noise, actuator, model_error.
    #[arg(long, value_name = "S1,S2,...")]
    scenarios: Option<String>,
    /// Seeds: a range (1..3, inclusive) or a list (1,2,3) (default 1..3).
    #[arg(long, value_name = "A..B|S1,S2,...")]
    seeds: Option<String>,
    /// A study TOML: controllers, seeds, set, [[scenario]] tables (flags override it).
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// Success threshold on the max-joint RMS e after the transient (rad).
    #[arg(long, value_name = "RAD", default_value_t = smfel::compare::DEFAULT_THRESHOLD_RAD)]
    threshold: f64,
    /// Half-width of the settling band of the error envelope (rad).
    #[arg(long, value_name = "RAD", default_value_t = smfel::compare::DEFAULT_SETTLE_BAND_RAD)]
    settle_band: f64,
    /// Output folder: the tables, the figures, and cells/ with one run folder per cell.
    #[arg(long, value_name = "DIR", default_value = "out/compare")]
    out: PathBuf,
    /// Also draw every cell's Fig. 4 and Fig. 5.
    #[arg(long)]
    cell_plots: bool,
}

#[derive(Debug, Args)]
struct BenchArgs {
    /// The MJCF models (default: the paper arm and the three- and six-joint arms).
    models: Vec<PathBuf>,
    /// Simulated seconds per repetition.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    duration: f64,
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
}

#[derive(Debug, Args)]
struct PrintConfigArgs {
    /// The MJCF model, whose preset is laid over the defaults.
    #[arg(default_value = DEFAULT_MODEL)]
    model: PathBuf,
    #[command(flatten)]
    config: ConfigArgs,
}

#[derive(Debug, Args, Default)]
struct ConfigArgs {
    /// TOML config laid over the built-in defaults (e.g. configs/paper.toml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override one key, e.g. --set nn.alpha=300 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

/// What `run` and `sweep` share.
#[derive(Debug, Args, Default)]
struct ExperimentArgs {
    /// The MJCF model.
    #[arg(default_value = DEFAULT_MODEL)]
    model: PathBuf,
    #[command(flatten)]
    config: ConfigArgs,
    /// Simulated seconds (overrides sim.duration_s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Overwrite results already in the output folder.
    #[arg(long)]
    force: bool,
    /// The plant to drive.
    #[arg(long, value_enum, default_value = "mujoco")]
    plant: PlantKind,
    /// Skip the PD-alone comparison run (sim.baseline = false); its claims then read n/a.
    #[arg(long)]
    no_baseline: bool,
    /// Log one trajectory row every N control steps (log.every); metrics, claims and figures
    /// still use every step.
    #[arg(long, value_name = "N")]
    log_every: Option<String>,
    /// The trajectory log's format (log.trajectory): csv, arrow (built with --features
    /// arrow) or none.
    #[arg(long, value_name = "FORMAT")]
    log_format: Option<String>,
}

impl ExperimentArgs {
    /// The `--set` overrides, `--duration` and `--no-baseline` included.
    fn sets(&self) -> Vec<String> {
        let mut sets = self.config.sets.clone();
        if let Some(d) = self.duration {
            sets.push(format!("sim.duration_s={d:?}"));
        }
        if self.no_baseline {
            sets.push("sim.baseline=false".into());
        }
        if let Some(n) = &self.log_every {
            sets.push(format!("log.every={n}"));
        }
        if let Some(f) = &self.log_format {
            sets.push(format!("log.trajectory={}", toml_string(f)));
        }
        sets
    }
}

#[derive(Debug, Args, Default)]
struct RunArgs {
    #[command(flatten)]
    common: ExperimentArgs,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Skip the PNG figures.
    #[arg(long)]
    no_plots: bool,
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
struct SweepArgs {
    /// `smfel sweep merge`.
    #[command(subcommand)]
    action: Option<SweepAction>,
    #[command(flatten)]
    common: ExperimentArgs,
    /// The dotted config key to sweep, e.g. nn.alpha; repeat --param KEY --values ... pairs
    /// for a grid (every combination runs).
    #[arg(long, value_name = "KEY")]
    param: Vec<String>,
    /// Comma-separated values, e.g. 25,100,300; lists and strings keep their commas, e.g.
    /// "[1000, 1000],[500, 500]". The n-th --values belongs to the n-th --param.
    #[arg(long, value_name = "V1,V2,...", num_args = 1.., allow_negative_numbers = true)]
    values: Vec<String>,
    /// `values` per occurrence of --values (clap's derive flattens them): filled in `main`.
    #[arg(skip)]
    value_groups: Vec<Vec<String>>,
    /// Also sweep nn.seed over a range (1..5, inclusive) or a list (1,2,3), as the last key.
    #[arg(long, value_name = "A..B|S1,S2,...")]
    seeds: Option<String>,
    /// Output folder: sweep.csv and one folder per value.
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    out: PathBuf,
    /// Also draw every run's figures.
    #[arg(long)]
    plots: bool,
    /// Seeded random search: N points, each key of --range drawn within its range.
    #[arg(long, value_name = "N")]
    random: Option<usize>,
    /// A key of the random search and its range, KEY=LO:HI or KEY=LO:HI:log (repeatable);
    /// whole numbers when LO and HI are written as integers.
    #[arg(long = "range", value_name = "KEY=LO:HI")]
    ranges: Vec<String>,
    /// Draw every --range log-uniformly.
    #[arg(long)]
    log_scale: bool,
    /// Seed of the random search.
    #[arg(long, value_name = "S", default_value_t = 1)]
    random_seed: u64,
    /// Run only shard K of N of the points (i mod N = K-1); merge the shards' tables with
    /// `smfel sweep merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

#[derive(Debug, Subcommand)]
enum SweepAction {
    /// Join the tables of a sharded sweep (OUT/shard-K-of-N folders) into OUT/sweep.csv, the
    /// table one machine would have written.
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
struct MergeArgs {
    /// The shard folders, e.g. out/sweep/shard-*-of-4.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The sweep folder the shards ran into (their --out).
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    out: PathBuf,
    /// Overwrite an existing sweep.csv.
    #[arg(long)]
    force: bool,
}

#[derive(Debug, Args)]
struct CheckArgs {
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

static STOP: AtomicBool = AtomicBool::new(false);

/// Entry point of the binary.
pub fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        error(format!(
            "internal error (a bug in smfel, please report it): {}{at}",
            msg.replace('\n', "; ")
        ));
    }));
    let parsed = Cli::command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m).map(|cli| (cli, m)));
    let cli = match parsed {
        Ok((mut cli, matches)) => {
            if let (Some(Command::Sweep(args)), Some(sub)) =
                (&mut cli.command, matches.subcommand_matches("sweep"))
            {
                args.value_groups = sub
                    .get_occurrences::<String>("values")
                    .map(|groups| groups.map(|g| g.cloned().collect()).collect())
                    .unwrap_or_default();
            }
            cli
        }
        Err(e) => {
            // Help and version go to stdout, usage errors to stderr; either may be closed.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(exit::INPUT));
        }
    };
    let code = match cli.command {
        None => run(RunArgs {
            common: ExperimentArgs {
                model: DEFAULT_MODEL.into(),
                ..ExperimentArgs::default()
            },
            out: "out".into(),
            ..RunArgs::default()
        }),
        Some(Command::Run(args)) => run(args),
        Some(Command::Check(args)) => check(&args),
        Some(Command::Sweep(args)) => sweep(*args),
        Some(Command::Config(args)) => print_config(&args),
        Some(Command::Compare(args)) => compare(args),
        Some(Command::Bench(args)) => bench(args),
    };
    ExitCode::from(code)
}

/// One `error:` line on stderr; a stderr that cannot be written is ignored (the exit code
/// still tells).
fn error(msg: impl std::fmt::Display) {
    let _ = writeln!(std::io::stderr().lock(), "error: {msg}");
}

/// How writing a report to stdout went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Printed {
    /// Written.
    Ok,
    /// The reader went away (`smfel run | head -1`): nothing more to say, and the results on
    /// disk are complete.
    Closed,
    /// Another error (a full disk): reported on stderr.
    Failed,
}

/// Writes `text` to stdout: the one way the binary prints its reports (`println!` would panic
/// on a closed pipe or a full device).
fn print_out(text: &str) -> Printed {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Printed::Ok,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Printed::Closed,
        Err(e) => {
            error(format!("stdout: cannot write the report: {e}"));
            Printed::Failed
        }
    }
}

/// The exit code after printing: a failed stdout turns success into [`exit::OUTPUT`]; a
/// command's own failure code is kept (it says more).
fn after_print(printed: Printed, code: u8) -> u8 {
    if printed == Printed::Failed && code == exit::OK {
        exit::OUTPUT
    } else {
        code
    }
}

/// Prints the configuration a run of the model would use, after checking it against the model
/// as a run does (the model loads, its arm is supported, every per-joint value fits).
fn print_config(args: &PrintConfigArgs) -> u8 {
    let loaded = Config::load_for_model(
        &args.model,
        args.config.config.as_deref(),
        &args.config.sets,
    )
    .map_err(|e| e.to_string())
    .and_then(|(config, preset)| {
        let model = smfel::mujoco::Model::from_xml(&args.model).map_err(|e| e.to_string())?;
        let robot = smfel::robot::Robot::from_model(&model).map_err(|e| e.to_string())?;
        config
            .bind(&args.model, &robot.joint_names())
            .map_err(|e| e.to_string())?;
        Ok((config, preset))
    });
    match loaded {
        Ok((config, _)) => match toml::to_string_pretty(&config) {
            Ok(text) => after_print(print_out(&text), exit::OK),
            Err(e) => {
                error(e);
                exit::OUTPUT
            }
        },
        Err(e) => {
            error(e);
            exit::INPUT
        }
    }
}

/// Feeds the progress bar, touching it only every 1000 steps.
struct Progress(ProgressBar, u64);

impl Observer for Progress {
    fn observe(&mut self, _step: &Step<'_>) -> Result<(), WriteError> {
        self.1 += 1;
        if self.1.is_multiple_of(1000) {
            self.0.set_position(self.1);
        }
        Ok(())
    }
}

fn run(args: RunArgs) -> u8 {
    let loaded = Config::load_for_model(
        &args.common.model,
        args.common.config.config.as_deref(),
        &args.common.sets(),
    );
    let (config, preset) = match loaded {
        Ok(c) => c,
        Err(e) => {
            error(e);
            return exit::INPUT;
        }
    };
    if let Err(code) = install_stop_handler() {
        return code;
    }
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(config.steps());
        if let Ok(style) =
            ProgressStyle::with_template("simulating {bar:40} {percent:>3}% eta {eta}")
        {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let opts = RunOptions {
        model: args.common.model,
        config,
        preset,
        out_dir: args.out,
        force: args.common.force,
        plant: args.common.plant,
        plots: !args.no_plots,
    };
    let mut progress = Progress(bar.clone(), 0);
    let result = experiment::run(&opts, &STOP, &mut progress);
    bar.finish_and_clear();
    match result {
        Ok(report) => {
            let printed = print_out(&report_text(&report));
            let code = match &report.summary.status {
                Status::Completed => exit::OK,
                Status::Diverged { step, t_s, reason } => {
                    error(format!(
                        "run diverged during control step {step} (t = {t_s:.3} s): {reason}; \
                         rows up to it are in {}",
                        report.out_dir.display()
                    ));
                    exit::DIVERGED
                }
                Status::Interrupted { step, t_s, .. } => {
                    error(format!(
                        "interrupted at control step {step} (t = {t_s:.3} s); results so far are in {}",
                        report.out_dir.display()
                    ));
                    exit::INTERRUPTED
                }
                Status::OutputFailed { error: e, .. } => {
                    error(e);
                    exit::OUTPUT
                }
            };
            after_print(printed, code)
        }
        Err(e) => {
            let code = run_error_code(&e);
            match &e {
                RunError::Output {
                    summary_written: true,
                    ..
                } => error(format!("{e} (summary.json records the failure)")),
                _ => error(&e),
            }
            code
        }
    }
}

fn install_stop_handler() -> Result<(), u8> {
    ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)).map_err(|e| {
        error(format!("cannot install the SIGINT/SIGTERM handler: {e}"));
        exit::FAILURE
    })
}

/// Input errors are the user's to fix (2); everything else failed to write or draw (4).
fn run_error_code(e: &RunError) -> u8 {
    match e {
        RunError::Model(_)
        | RunError::Config(_)
        | RunError::Incompatible { .. }
        | RunError::OutputDir(
            OutputError::Exists { .. } | OutputError::Locked { .. } | OutputError::NotAFile { .. },
        ) => exit::INPUT,
        _ => exit::OUTPUT,
    }
}

fn sweep(args: SweepArgs) -> u8 {
    if let Some(SweepAction::Merge(m)) = &args.action {
        return match study::merge(&m.dirs, &m.out, m.force) {
            Ok(report) => sweep_report(report),
            Err(e) => {
                let code = match &e {
                    SweepError::Output(_) | SweepError::OutputDir(OutputError::Io(_)) => {
                        exit::OUTPUT
                    }
                    _ => exit::INPUT,
                };
                error(e);
                code
            }
        };
    }
    if let Err(code) = install_stop_handler() {
        return code;
    }
    let sets = args.common.sets();
    let random = match (args.random, args.ranges.is_empty()) {
        (None, true) => None,
        (None, false) => {
            error("sweep: --range needs --random N (how many points to draw)");
            return exit::INPUT;
        }
        (Some(points), _) => {
            let ranges: Result<Vec<_>, _> = args
                .ranges
                .iter()
                .map(|r| study::scale::parse_range(r, args.log_scale))
                .collect();
            match ranges {
                Ok(ranges) => Some(study::RandomSearch {
                    points,
                    seed: args.random_seed,
                    ranges,
                }),
                Err(e) => {
                    error(e);
                    return exit::INPUT;
                }
            }
        }
    };
    let shard = match args.shard.as_deref().map(study::Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => {
            error(e);
            return exit::INPUT;
        }
    };
    if args.param.len() != args.value_groups.len() {
        error(format!(
            "sweep: {} --param and {} --values; give one --values after each --param",
            args.param.len(),
            args.value_groups.len()
        ));
        return exit::INPUT;
    }
    let mut axes: Vec<SweepAxis> = args
        .param
        .into_iter()
        .zip(&args.value_groups)
        .map(|(param, values)| SweepAxis {
            param,
            values: split_values(values),
        })
        .collect();
    if let Some(spec) = &args.seeds {
        match study::seed_values(spec) {
            Ok(values) => axes.push(SweepAxis {
                param: study::SEED_KEY.into(),
                values,
            }),
            Err(e) => {
                error(e);
                return exit::INPUT;
            }
        }
    }
    let opts = SweepOptions {
        model: args.common.model.clone(),
        config: args.common.config.config.clone(),
        sets,
        axes,
        out_dir: args.out.clone(),
        force: args.common.force,
        plant: args.common.plant,
        plots: args.plots,
        random,
        shard,
    };
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(0);
        if let Ok(style) =
            ProgressStyle::with_template("sweep {bar:40} {pos}/{len} points, eta {eta}")
        {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = study::sweep_observed(&opts, &STOP, &progress);
    bar.finish_and_clear();
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            let code = match &e {
                SweepError::Output(_) | SweepError::OutputDir(OutputError::Io(_)) => exit::OUTPUT,
                _ => exit::INPUT,
            };
            error(e);
            return code;
        }
    };
    sweep_report(report)
}

/// Prints a sweep's (or a merge's) table and maps its outcome to an exit code.
fn sweep_report(report: study::SweepReport) -> u8 {
    let cell =
        |v: Option<f64>, scale: f64| v.map_or("n/a".to_string(), |v| format!("{:.3}", v * scale));
    let joints = |vs: &[Option<f64>], scale: f64| {
        vs.iter()
            .map(|v| cell(*v, scale))
            .collect::<Vec<_>>()
            .join("/")
    };
    let param: String = report
        .rows
        .first()
        .map(|r| r.param.clone())
        .unwrap_or_default();
    let width = report
        .rows
        .iter()
        .map(|r| r.value.chars().count())
        .chain([param.chars().count(), 16])
        .max()
        .unwrap_or(16);
    let mut text = format!(
        "{}  {:>11}  {:>16}  {:>16}  {:>16}  {:>13}\n",
        pad(&param, width),
        "status",
        "RMS e mrad",
        "τc share %",
        "PD RMS e mrad",
        "τc elim s"
    );
    for r in &report.rows {
        text += &format!(
            "{}  {:>11}  {:>16}  {:>16}  {:>16}  {:>13}\n",
            pad(&r.value, width),
            r.status,
            joints(&r.rms_e_rad, 1e3),
            joints(&r.tau_c_share, 100.0),
            joints(&r.pd_rms_e_rad, 1e3),
            joints(&r.tau_c_eliminated_from_s, 1.0),
        );
    }
    text += &format!("\nsweep table in {}\n", report.csv.display());
    if let Some(Ok(png)) = &report.heatmap {
        text += &format!("heat map in {}\n", png.display());
    }
    let printed = print_out(&text);
    let code = if let Some(Err(reason)) = &report.heatmap {
        error(format!(
            "{}: {reason}; the table is in {}",
            study::SWEEP_HEATMAP_PNG,
            report.csv.display()
        ));
        exit::OUTPUT
    } else if let Some(first) = report.failures.first() {
        error(format!(
            "sweep value {}: {}; {} of {} points failed, every row is in {}",
            smfel::config::clip(&first.value),
            first.error,
            report.failures.len(),
            report.rows.len(),
            report.csv.display()
        ));
        match &first.error {
            PointError::Run(e) => run_error_code(e),
            _ => exit::FAILURE,
        }
    } else if report.interrupted {
        error(format!(
            "sweep interrupted; finished runs are in {}",
            report.csv.display()
        ));
        exit::INTERRUPTED
    } else {
        exit::OK
    };
    after_print(printed, code)
}

fn bench(args: BenchArgs) -> u8 {
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 3600.0) {
        error(format!(
            "bench: --duration must be a number of seconds in (0, 3600], got {}",
            args.duration
        ));
        return exit::INPUT;
    }
    if args.reps == 0 || args.log_every == 0 {
        error("bench: --reps and --log-every must be at least 1");
        return exit::INPUT;
    }
    let models = if args.models.is_empty() {
        ["two_link", "three_link", "puma560"]
            .iter()
            .map(|m| PathBuf::from(format!("models/{m}.xml")))
            .collect()
    } else {
        args.models
    };
    let opts = smfel::bench::BenchOptions {
        models,
        duration_s: args.duration,
        reps: args.reps,
        log_every: args.log_every,
        testspeed: !args.no_testspeed,
    };
    let report = match smfel::bench::bench(&opts) {
        Ok(r) => r,
        Err(e) => {
            let code = run_error_code(&e);
            error(e);
            return code;
        }
    };
    let json = args.out.join("bench.json");
    let saved = std::fs::create_dir_all(&args.out)
        .and_then(|()| {
            let text = serde_json::to_string_pretty(&report).map_err(std::io::Error::other)?;
            std::fs::write(&json, text + "\n")
        })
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

fn report_text(report: &experiment::RunReport) -> String {
    let s = &report.summary;
    let mut text = format!(
        "smfel {} | MuJoCo {} | {} plant | controller {:?} | {} steps, {:.3} s simulated\n\n",
        s.smfel_version, s.mujoco_version, s.plant, s.config.sim.controller, s.rows, s.simulated_s
    );
    let line = |claim: &str, joint: &str, paper: &str, this_run: &str, verdict: &str| {
        format!(
            "{}  {:>5}  {}  {}  {verdict}\n",
            pad(claim, 62),
            joint,
            pad(paper, 40),
            pad(this_run, 28)
        )
    };
    text += &line("metric", "joint", "paper", "this run", "verdict");
    for c in &s.claims {
        let verdict = match c.pass {
            Some(true) => "pass",
            Some(false) => "FAIL",
            None => "n/a",
        };
        text += &line(
            &c.claim,
            &c.joint.to_string(),
            &c.paper,
            &c.this_run,
            verdict,
        );
    }
    if let Some(theorem) = &s.theorem {
        for (j, t) in theorem.iter().enumerate() {
            let fmt = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.4} s"));
            text += &format!(
                "joint {}: hitting time of s_c measured {}, bound (12) {}\n",
                j + 1,
                fmt(t.hitting_time_measured_s),
                fmt(t.hitting_time_bound_12_s)
            );
        }
    }
    text += &format!("\nresults in {}/\n", report.out_dir.display());
    text
}

fn check(args: &CheckArgs) -> u8 {
    let model = match smfel::mujoco::Model::from_xml(&args.model) {
        Ok(m) => std::sync::Arc::new(m),
        Err(e) => {
            error(e);
            return exit::INPUT;
        }
    };
    let params = CheckParams {
        states: args.states,
        seed: args.seed,
        ..CheckParams::default()
    };
    let report = match check::cross_check(&model, &params) {
        Ok(r) => r,
        Err(e) => {
            error(e);
            return exit::INPUT;
        }
    };
    let mut text = format!(
        "analytic chain model (Newton–Euler, CRBA) vs MuJoCo {} on {} ({} joints; {} random \
         states, seed {}; {} s trajectory, {} integrator)\n",
        smfel::mujoco::version(),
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

/// `text` as a TOML string, quoted, so `--log-format` takes a bare word.
fn toml_string(text: &str) -> String {
    toml::Value::String(text.to_string()).to_string()
}

/// Splits `--values` at the commas that are not inside brackets, braces or quotes, so a
/// per-joint list `[1, 2]` or a string `"a,b"` stays one value.
fn split_values(args: &[String]) -> Vec<String> {
    let mut values = Vec::new();
    for arg in args {
        let (mut depth, mut quote, mut start) = (0i32, None, 0);
        for (i, c) in arg.char_indices() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), _) => {}
                (None, '"' | '\'') => quote = Some(c),
                (None, '[' | '{') => depth += 1,
                (None, ']' | '}') => depth -= 1,
                (None, ',') if depth <= 0 => {
                    values.push(arg[start..i].trim().to_string());
                    start = i + 1;
                }
                _ => {}
            }
        }
        values.push(arg[start..].trim().to_string());
    }
    values
}

/// Left-aligns `text` in `width` columns, not counting combining marks (the dot of q̇).
fn pad(text: &str, width: usize) -> String {
    let shown = text
        .chars()
        .filter(|c| !('\u{0300}'..='\u{036f}').contains(c))
        .count();
    format!("{text}{}", " ".repeat(width.saturating_sub(shown)))
}

/// Right-aligns `text` in `width` columns, not counting combining marks.
fn lpad(text: &str, width: usize) -> String {
    let padded = pad(text, width);
    let fill = padded.len() - text.len();
    format!("{}{text}", " ".repeat(fill))
}

/// `smfel compare`: the study from the defaults, the study file and the flags, then the table.
fn compare(args: CompareArgs) -> u8 {
    use smfel::compare::{self, CompareError, CompareOptions};
    if let Err(code) = install_stop_handler() {
        return code;
    }
    let sets = args.common.sets();
    let fail = |e: CompareError| {
        let code = match &e {
            CompareError::Output(_) | CompareError::OutputDir(OutputError::Io(_)) => exit::OUTPUT,
            _ => exit::INPUT,
        };
        error(e);
        code
    };
    for (flag, v) in [
        ("--threshold", args.threshold),
        ("--settle-band", args.settle_band),
    ] {
        if !(v.is_finite() && v > 0.0) {
            error(format!("{flag} must be a finite number > 0, got {v}"));
            return exit::INPUT;
        }
    }
    let model = args.common.model.clone();
    let config = match Config::load_for_model(&model, args.common.config.config.as_deref(), &sets) {
        Ok((c, _)) => c,
        Err(e) => {
            error(e);
            return exit::INPUT;
        }
    };
    let mut study = match compare::default_study(&model, &config) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    if let Some(path) = &args.study {
        study = match compare::read_study(path, &model, &config, study) {
            Ok(s) => s,
            Err(e) => return fail(e),
        };
    }
    let list = |s: &str| -> Vec<String> {
        s.split(',')
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .collect()
    };
    if let Some(c) = &args.controllers {
        let mut kinds = Vec::new();
        for name in list(c) {
            let parsed = toml::Value::String(name.clone())
                .try_into::<smfel::config::ControllerKind>()
                .ok();
            match parsed {
                Some(k) => kinds.push(k),
                None => {
                    error(format!(
                        "--controllers: unknown controller `{}`; the controllers are {}",
                        smfel::config::clip(&name),
                        compare::CONTROLLERS
                            .map(compare::controller_name)
                            .join(", ")
                    ));
                    return exit::INPUT;
                }
            }
        }
        if kinds.is_empty() {
            error("--controllers: give at least one");
            return exit::INPUT;
        }
        study.controllers = kinds;
    }
    if let Some(s) = &args.scenarios {
        study.scenarios = match compare::scenarios_by_name(&model, &config, &list(s)) {
            Ok(v) if !v.is_empty() => v,
            Ok(_) => {
                error("--scenarios: give at least one");
                return exit::INPUT;
            }
            Err(e) => return fail(e),
        };
    }
    if let Some(spec) = &args.seeds {
        match study::seed_values(spec) {
            Ok(v) => study.seeds = v.iter().filter_map(|s| s.parse().ok()).collect(),
            Err(e) => {
                error(e);
                return exit::INPUT;
            }
        }
    }
    let total = study.controllers.len() * study.scenarios.len() * study.seeds.len();
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(total as u64);
        if let Ok(style) = ProgressStyle::with_template("cells {bar:40} {pos}/{len} eta {eta}") {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let opts = CompareOptions {
        model,
        config: args.common.config.config.clone(),
        sets,
        study,
        out_dir: args.out,
        force: args.common.force,
        plant: args.common.plant,
        cell_plots: args.cell_plots,
        threshold_rad: args.threshold,
        settle_band_rad: args.settle_band,
    };
    let tick = || bar.inc(1);
    let report = compare::compare(&opts, &STOP, &tick);
    bar.finish_and_clear();
    let report = match report {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    let mut text = report.table.clone();
    for c in report.cells.iter().filter(|c| c.status != "completed") {
        text += &format!(
            "\n{} / {} / seed {}: {}{}",
            c.scenario,
            compare::controller_name(c.controller),
            c.seed,
            c.status,
            c.reason
                .as_ref()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        );
    }
    text += &format!("\n\nstudy in {}\n", report.out_dir.display());
    let printed = print_out(&text);
    for e in &report.figure_errors {
        error(format!("figure not drawn: {e}"));
    }
    let code = if report.interrupted {
        exit::INTERRUPTED
    } else if report.cells.iter().any(|c| c.input_error) {
        exit::INPUT
    } else if report.cells.iter().any(|c| c.status == "failed") || !report.figure_errors.is_empty()
    {
        exit::OUTPUT
    } else {
        exit::OK
    };
    after_print(printed, code)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_at_top_level_commas_only() {
        let args = [
            "25,100".to_string(),
            "[1000, 1000],[500,500]".into(),
            "'a,b',x".into(),
        ];
        assert_eq!(
            split_values(&args),
            ["25", "100", "[1000, 1000]", "[500,500]", "'a,b'", "x"]
        );
    }
}
