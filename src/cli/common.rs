//! What the commands share: the config and experiment flags, stderr and stdout, the stop
//! flag and the progress bars.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::exit::{self, Class, Classify};
use super::DEFAULT_MODEL;
use crate::experiment::PlantKind;

#[derive(Debug, Args, Default)]
pub(super) struct ConfigArgs {
    /// TOML config laid over the built-in defaults (e.g. configs/paper.toml).
    #[arg(long, value_name = "FILE")]
    pub(super) config: Option<PathBuf>,
    /// Override one key, e.g. --set nn.alpha=300 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(super) sets: Vec<String>,
}

/// What `run` and `sweep` share.
#[derive(Debug, Args, Default)]
pub(super) struct ExperimentArgs {
    /// The MJCF model.
    #[arg(default_value = DEFAULT_MODEL)]
    pub(super) model: PathBuf,
    #[command(flatten)]
    pub(super) config: ConfigArgs,
    /// Simulated seconds (overrides sim.duration_s). Without it (and without a --set
    /// sim.duration_s), the environment variable SMFEL_DURATION, when set and not empty,
    /// stands for it (a note on stderr says so).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub(super) duration: Option<f64>,
    /// Overwrite results already in the output folder.
    #[arg(long)]
    pub(super) force: bool,
    /// The plant to drive.
    #[arg(long, value_enum, default_value = "mujoco")]
    pub(super) plant: PlantKind,
    /// Skip the PD-alone comparison run (sim.baseline = false); its claims then read n/a.
    #[arg(long)]
    pub(super) no_baseline: bool,
    /// Log one trajectory row every N control steps (log.every); metrics, claims and figures
    /// still use every step.
    #[arg(long, value_name = "N")]
    pub(super) log_every: Option<String>,
    /// The trajectory log's format (log.trajectory): csv, arrow (built with --features
    /// arrow) or none.
    #[arg(long, value_name = "FORMAT")]
    pub(super) log_format: Option<String>,
    /// The figures' format (log.figures): png, svg or pdf (built with --features pdf); also
    /// --figure-format.
    #[arg(long, value_name = "FORMAT", alias = "figure-format")]
    pub(super) figures: Option<String>,
}

impl ExperimentArgs {
    /// The `--set` overrides, `--duration` (or [`DURATION_ENV`] in its place) and
    /// `--no-baseline` included. `Err` is the exit code of a malformed [`DURATION_ENV`],
    /// already reported.
    pub(super) fn sets(&self) -> Result<Vec<String>, u8> {
        let mut sets = self.config.sets.clone();
        // The command line wins over the environment: `--duration`, and a `--set
        // sim.duration_s=…` too.
        let duration = match self.duration {
            Some(d) => Some(d),
            None if self.sets_duration() => None,
            None => duration_from_env()?,
        };
        if let Some(d) = duration {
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
        if let Some(f) = &self.figures {
            sets.push(format!("log.figures={}", toml_string(f)));
        }
        Ok(sets)
    }

    /// Whether a `--set` gives `sim.duration_s`.
    fn sets_duration(&self) -> bool {
        self.config.sets.iter().any(|s| {
            s.split_once('=')
                .is_some_and(|(k, _)| k.trim() == "sim.duration_s")
        })
    }

    /// `msg` with a hint when it is about `sim.duration_s` and [`DURATION_ENV`] gave it.
    pub(super) fn duration_hint(&self, msg: impl std::fmt::Display) -> String {
        if self.sets_duration() {
            return msg.to_string();
        }
        env_duration_hint(self.duration, msg)
    }
}

/// The environment variable that stands for `--duration S` of `run`, `sweep`, `compare` and
/// `bench` when the flag is not given: short runs of every documented command
/// (tests/docs_commands.rs). The command line wins (`--duration`, `--set sim.duration_s`); the applied duration is what
/// `summary.json` records (`config.sim.duration_s`).
pub(super) const DURATION_ENV: &str = "SMFEL_DURATION";

/// [`DURATION_ENV`] as seconds: `None` when unset or empty; a note on stderr when it applies;
/// `Err` (exit 2, reported) when it is not a number. Its range is checked where `--duration`'s
/// is, and [`env_duration_hint`] names the variable in that message.
pub(super) fn duration_from_env() -> Result<Option<f64>, u8> {
    let Some(raw) = std::env::var_os(DURATION_ENV) else {
        return Ok(None);
    };
    let text = raw.to_string_lossy();
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<f64>() {
        Ok(d) => {
            let _ = writeln!(
                std::io::stderr().lock(),
                "note: {DURATION_ENV}={text}: --duration {d:?} (simulated seconds; \
                 an explicit --duration wins)"
            );
            Ok(Some(d))
        }
        Err(_) => Err(bad_input(format!(
            "{DURATION_ENV}={text:?}: not a number of seconds (it stands for --duration; \
             unset it or give e.g. {DURATION_ENV}=1)"
        ))),
    }
}

/// `msg`, with a hint naming [`DURATION_ENV`] when `flag` (the `--duration` given) is `None`,
/// the variable is set, and `msg` is about the duration (`sim.duration_s`, `--duration`).
pub(super) fn env_duration_hint(flag: Option<f64>, msg: impl std::fmt::Display) -> String {
    let msg = msg.to_string();
    let from_env = flag.is_none()
        && std::env::var_os(DURATION_ENV).is_some_and(|v| !v.to_string_lossy().trim().is_empty());
    if from_env && (msg.contains("sim.duration_s") || msg.contains("--duration")) {
        let value = std::env::var_os(DURATION_ENV).unwrap_or_default();
        format!(
            "{msg} (the duration came from {DURATION_ENV}={}: unset it for this command)",
            value.to_string_lossy().trim()
        )
    } else {
        msg
    }
}

/// Set by SIGINT/SIGTERM: the running command stops at the next step and keeps what it has.
pub(super) static STOP: AtomicBool = AtomicBool::new(false);

/// One `error:` line on stderr; a stderr that cannot be written is ignored (the exit code
/// still tells).
pub(super) fn error(msg: impl std::fmt::Display) {
    let _ = writeln!(std::io::stderr().lock(), "error: {msg}");
}

/// How writing a report to stdout went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Printed {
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
pub(super) fn print_out(text: &str) -> Printed {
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
pub(super) fn after_print(printed: Printed, code: u8) -> u8 {
    if printed == Printed::Failed && code == exit::OK {
        exit::OUTPUT
    } else {
        code
    }
}

pub(super) fn install_stop_handler() -> Result<(), u8> {
    // Once per process: `smfel run --video` renders after the run, in the same process.
    static INSTALLED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)).map_err(|e| e.to_string())
        })
        .clone()
        .map_err(|e| {
            error(format!("cannot install the SIGINT/SIGTERM handler: {e}"));
            exit::FAILURE
        })
}

/// Reports `e` on stderr and returns the exit code of its class.
pub(super) fn fail(e: &(impl std::fmt::Display + Classify)) -> u8 {
    error(e);
    e.class().code()
}

/// Reports a bad input (a flag, a model, a config) on stderr and returns [`exit::INPUT`].
pub(super) fn bad_input(msg: impl std::fmt::Display) -> u8 {
    error(msg);
    Class::Input.code()
}

/// A progress bar on stderr with `template`, hidden when stderr is not a terminal.
pub(super) fn progress_bar(len: u64, template: &str) -> ProgressBar {
    if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(len);
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    }
}

/// `text` as a TOML string, quoted, so `--log-format` takes a bare word.
pub(super) fn toml_string(text: &str) -> String {
    toml::Value::String(text.to_string()).to_string()
}
