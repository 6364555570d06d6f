//! `smfel run` (also what `smfel` alone does): one experiment, its table on stdout.

use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::ProgressBar;

use super::common::{after_print, error, install_stop_handler, print_out, progress_bar};
use super::common::{ExperimentArgs, STOP};
use super::exit::{self, Classify};
use crate::config::Config;
use crate::experiment::{self, RunError, RunOptions};
use crate::sim::{Observer, Status, Step, WriteError};

#[derive(Debug, Args, Default)]
pub(super) struct RunArgs {
    #[command(flatten)]
    pub(super) common: ExperimentArgs,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub(super) out: PathBuf,
    /// Skip the PNG figures (and report.html).
    #[arg(long)]
    pub(super) no_plots: bool,
    /// Write no report.html (the figures are still drawn).
    #[arg(long)]
    pub(super) no_report: bool,
    /// After the run, draw its video.mp4 as `smfel render DIR` does (defaults).
    #[cfg(feature = "render")]
    #[arg(long)]
    pub(super) video: bool,
    /// The off-screen OpenGL context of --video: osmesa or egl (surfaceless EGL).
    #[cfg(feature = "render")]
    #[arg(long, value_name = "osmesa|egl", default_value = "osmesa")]
    pub(super) gl: crate::mujoco::render::GlBackend,
}

/// `--no-report`: removes the `report.html` that each finished run in `folders` wrote with
/// its figures (the library writes the page with them; nothing else of the run changes).
pub(super) fn remove_pages<'a>(folders: impl Iterator<Item = &'a Path>) {
    for folder in folders.filter(|f| !f.as_os_str().is_empty()) {
        let page = folder.join(crate::experiment::REPORT_HTML);
        match std::fs::remove_file(&page) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => error(format!(
                "{}: cannot remove (--no-report): {e}",
                page.display()
            )),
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

pub(super) fn run(args: RunArgs) -> u8 {
    let sets = match args.common.sets() {
        Ok(s) => s,
        Err(code) => return code,
    };
    let loaded = Config::load_for_model(
        &args.common.model,
        args.common.config.config.as_deref(),
        &sets,
    );
    let (config, preset) = match loaded {
        Ok(c) => c,
        Err(e) => return super::common::bad_input(args.common.duration_hint(e)),
    };
    super::config::warn_before_run(&args.common.model, &config, args.common.plant);
    if let Err(code) = install_stop_handler() {
        return code;
    }
    let bar = progress_bar(
        config.steps(),
        "simulating {bar:40} {percent:>3}% eta {eta}",
    );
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
    if args.no_report {
        if let Ok(report) = &result {
            remove_pages(std::iter::once(report.out_dir.as_path()));
        }
    }
    match result {
        Ok(report) => {
            let printed = print_out(&format!(
                "{}\nresults in {}/\n",
                report.summary,
                report.out_dir.display()
            ));
            match &report.summary.status {
                Status::Completed => {}
                Status::Diverged { step, t_s, reason } => error(format!(
                    "run diverged during control step {step} (t = {t_s:.3} s): {reason}; \
                     rows up to it are in {}",
                    report.out_dir.display()
                )),
                Status::Interrupted { step, t_s, .. } => error(format!(
                    "interrupted at control step {step} (t = {t_s:.3} s); results so far are in {}",
                    report.out_dir.display()
                )),
                Status::OutputFailed { error: e, .. } => error(e),
            }
            let code = exit::of_status(&report.summary.status).map_or(exit::OK, |c| c.code());
            #[cfg(feature = "render")]
            if args.video && code == exit::OK {
                let drawn = super::render::after_run(&report.out_dir, args.gl);
                if drawn != exit::OK {
                    return drawn;
                }
            }
            after_print(printed, code)
        }
        Err(e) => {
            match &e {
                RunError::Output {
                    summary_written: true,
                    ..
                } => error(format!("{e} (summary.json records the failure)")),
                _ => error(&e),
            }
            e.class().code()
        }
    }
}
