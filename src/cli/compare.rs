//! `smfel compare`: controllers × scenarios × seeds, in parallel, and the table of the cells.

use std::path::PathBuf;

use clap::Args;

use super::common::{after_print, bad_input, error, fail, install_stop_handler, print_out};
use super::common::{progress_bar, ExperimentArgs, STOP};
use super::exit;
use crate::compare::{self, CompareOptions};
use crate::config::Config;
use crate::report::study_html::StudyKind;
use crate::study;

#[derive(Debug, Args)]
pub(super) struct CompareArgs {
    #[command(flatten)]
    common: ExperimentArgs,
    /// Controllers, comma-separated (default: all), e.g. pd,smfel,computed_torque; a preset
    /// BASE+PRESET (e.g. smfel+robust) is BASE with configs/PRESET.toml layered over its cells'
    /// config, shown under that name.
    #[arg(long, value_name = "C1,C2,...")]
    controllers: Option<String>,
    /// Scenario kinds with their default magnitudes, comma-separated (default: all): nominal
    /// and every scenario kind, registered ones included (an unknown one is refused with the
    /// list), e.g. nominal,payload,sensor_noise.
    #[arg(long, value_name = "S1,S2,...")]
    scenarios: Option<String>,
    /// Seeds: a range (1..3, inclusive) or a list (1,2,3) (default 1..3).
    #[arg(long, value_name = "A..B|S1,S2,...")]
    seeds: Option<String>,
    /// A study TOML: controllers, seeds, set, [[scenario]] tables (flags override it).
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// Success threshold on the max-joint RMS e after the transient (rad).
    #[arg(long, value_name = "RAD", default_value_t = crate::compare::DEFAULT_THRESHOLD_RAD)]
    threshold: f64,
    /// Half-width of the settling band of the error envelope (rad).
    #[arg(long, value_name = "RAD", default_value_t = crate::compare::DEFAULT_SETTLE_BAND_RAD)]
    settle_band: f64,
    /// Output folder: the tables, the figures, and cells/ with one run folder per cell.
    #[arg(long, value_name = "DIR", default_value = "out/compare")]
    out: PathBuf,
    /// Also draw every cell's Fig. 4 and Fig. 5.
    #[arg(long)]
    cell_plots: bool,
    /// The most cells the study may have (refused before anything runs when it has more;
    /// raise it to run a bigger study).
    #[arg(long, value_name = "N", default_value_t = crate::study::MAX_POINTS)]
    max_cells: u64,
    /// Sweep every criterion (the --scenarios kinds that have a level map, default all) from no
    /// perturbation to its documented maximum in N levels, both signs where it has one, and
    /// write robustness.csv, leaderboard.csv, leaderboard.md and robustness_curves.png
    /// (RealAIGym-style success fractions, score, CVaR, failure rate, rank).
    #[arg(long, value_name = "N")]
    levels: Option<usize>,
    /// With --levels: write every cell's trajectory too (off: log.trajectory = "none").
    #[arg(long)]
    keep_cells: bool,
    /// Write every cell's trajectory with every control step (--log-every 1); by default a
    /// study logs one row per 10 ms of simulated time unless log.every or log.trajectory is
    /// given (metrics, claims and figures use every step either way).
    #[arg(long, conflicts_with = "log_every")]
    keep_trajectories: bool,
    /// With --levels: run only shard K of N of the cells (i mod N = K-1); join the shards with
    /// --merge.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Join the shards of a --levels study (OUT/shard-K-of-N folders) into --out: the tables
    /// and the figure one run of the whole study writes.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    merge: Vec<PathBuf>,
    /// The longest estimated run time (hours) run without asking: a study estimated longer is
    /// refused before anything runs, naming the estimate (see `smfel::study::budget`); raise
    /// it (e.g. --max-hours 72, or inf) to run it anyway.
    #[arg(long, value_name = "H", default_value_t = crate::study::budget::DEFAULT_MAX_HOURS)]
    max_hours: f64,
    /// Write no report.html (neither the study's page nor the cells' pages; a --levels study
    /// has no page of its own, its tables are leaderboard.md and robustness.csv).
    #[arg(long)]
    no_report: bool,
    /// After the study, draw every completed cell's video.mp4 (640×360, the controller named in
    /// the corner) and, per scenario and seed, one grid video of all its controllers side by
    /// side: DIR/videos/SCENARIO__seedN.mp4 (not with --levels).
    #[cfg(feature = "render")]
    #[arg(long, conflicts_with = "levels")]
    video: bool,
    /// The off-screen OpenGL context of --video: osmesa or egl (surfaceless EGL).
    #[cfg(feature = "render")]
    #[arg(
        long,
        value_name = "osmesa|egl",
        default_value = "osmesa",
        requires = "video"
    )]
    gl: crate::mujoco::render::GlBackend,
}

/// The largest study file read: a study is a page of keys, as a config is.
const STUDY_MAX_BYTES: u64 = crate::config::layers::MAX_CONFIG_BYTES;

/// `smfel compare`: the study from the defaults, the study file and the flags, then the table.
pub(super) fn compare(args: CompareArgs) -> u8 {
    if let Err(code) = install_stop_handler() {
        return code;
    }
    if !args.merge.is_empty() {
        return match compare::merge_levels(&args.merge, &args.out, args.common.force) {
            Ok(report) => print_levels(&report),
            Err(e) => fail(&e),
        };
    }
    if args.levels.is_none() && (args.shard.is_some() || args.keep_cells) {
        return bad_input("--shard and --keep-cells go with --levels N");
    }
    let shard = match args.shard.as_deref().map(study::Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => return bad_input(e),
    };
    if args.keep_trajectories && args.levels.is_some() && !args.keep_cells {
        return bad_input("--keep-trajectories with --levels goes with --keep-cells (without it no cell writes a trajectory)");
    }
    let mut sets = match args.common.sets() {
        Ok(s) => s,
        Err(code) => return code,
    };
    if args.keep_trajectories {
        sets.push("log.every=1".into());
    }
    for (flag, v) in [
        ("--threshold", args.threshold),
        ("--settle-band", args.settle_band),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad_input(format!("{flag} must be a finite number > 0, got {v}"));
        }
    }
    if args.max_hours.is_nan() || args.max_hours <= 0.0 {
        return bad_input(format!(
            "--max-hours must be a number of hours > 0 (inf: no limit), got {}",
            args.max_hours
        ));
    }
    let model = args.common.model.clone();
    let config = match Config::load_for_model(&model, args.common.config.config.as_deref(), &sets) {
        Ok((c, _)) => c,
        Err(e) => {
            return bad_input(args.common.duration_hint(e));
        }
    };
    let mut study = match compare::default_study(&model, &config) {
        Ok(s) => s,
        Err(e) => return fail(&e),
    };
    if let Some(path) = &args.study {
        // Checked before it is opened: a FIFO would block, a device never end.
        if let Err(e) = crate::output::check_regular_file(path, STUDY_MAX_BYTES) {
            return bad_input(format!("{}: cannot read the study: {e}", path.display()));
        }
        study = match compare::read_study(path, &model, &config, study) {
            Ok(s) => s,
            Err(e) => return fail(&e),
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
            match compare::parse_controller(&name, &model) {
                Ok(k) => kinds.push(k),
                Err(e) => return bad_input(e),
            }
        }
        if kinds.is_empty() {
            return bad_input("--controllers: give at least one");
        }
        study.controllers = kinds;
    }
    let mut points = Vec::new();
    if let Some(n) = args.levels {
        let criteria: Vec<String> = match &args.scenarios {
            Some(s) => list(s),
            None => compare::criteria().into_iter().map(String::from).collect(),
        };
        if criteria.is_empty() {
            return bad_input("--scenarios: give at least one");
        }
        match compare::level_study(&model, &config, &criteria, n) {
            Ok((scenarios, p)) => {
                study.scenarios = scenarios;
                points = p;
            }
            Err(e) => return fail(&e),
        }
    } else if let Some(s) = &args.scenarios {
        study.scenarios = match compare::scenarios_by_name(&model, &config, &list(s)) {
            Ok(v) if !v.is_empty() => v,
            Ok(_) => {
                return bad_input("--scenarios: give at least one");
            }
            Err(e) => return fail(&e),
        };
    }
    if let Some(spec) = &args.seeds {
        match study::seed_values(spec) {
            Ok(v) => study.seeds = v.iter().filter_map(|s| s.parse().ok()).collect(),
            Err(e) => {
                return bad_input(e);
            }
        }
    }
    let total = study.controllers.len() * study.scenarios.len() * study.seeds.len();
    if total as u64 > args.max_cells {
        return bad_input(format!(
            "compare: the study has {total} cells, more than --max-cells {} (at a second a \
             cell, about a day on two cores); pass --max-cells N to run it anyway",
            args.max_cells
        ));
    }
    let bar = progress_bar(total as u64, "cells {bar:40} {pos}/{len} eta {eta}");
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
    if args.levels.is_some() {
        let levels = compare::LevelOptions {
            points,
            shard,
            keep_cells: args.keep_cells,
        };
        let started = std::time::Instant::now();
        let report = compare::compare_levels(&opts, &levels, Some(args.max_hours), &STOP, &tick);
        bar.finish_and_clear();
        return match report {
            Ok(r) => {
                if args.no_report {
                    super::run::remove_pages(r.cells.iter().map(|c| c.folder.as_path()));
                }
                let code = print_levels(&r);
                // The wall time, on stderr beside the progress bar (not part of the report).
                eprintln!(
                    "{} cells in {:.1} s",
                    r.cells.len(),
                    started.elapsed().as_secs_f64()
                );
                code
            }
            Err(e) => fail(&e),
        };
    }
    let report = compare::compare_within(&opts, args.max_hours, &STOP, &tick);
    bar.finish_and_clear();
    let report = match report {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    let page = super::sweep::study_page(
        &report.out_dir,
        args.no_report,
        report.cells.iter().map(|c| c.folder.as_path()),
        StudyKind::Compare,
    );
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
    let failed: Vec<&compare::Cell> = report
        .cells
        .iter()
        .filter(|c| c.status == "failed")
        .collect();
    // The reason of a failing exit is on stderr too, not only in the report on stdout.
    let first_failure = |cells: &[&compare::Cell]| {
        if let Some(c) = cells.first() {
            error(format!(
                "cell {} / {} / seed {}: {}; {} of {} cells failed, every row is in {}",
                c.scenario,
                compare::controller_name(c.controller),
                c.seed,
                c.reason.as_deref().unwrap_or("failed"),
                failed.len(),
                report.cells.len(),
                report.out_dir.join(compare::COMPARE_CSV).display()
            ));
        }
    };
    let code = if report.interrupted {
        error(format!(
            "study interrupted; finished cells are in {}",
            report.out_dir.join(compare::COMPARE_CSV).display()
        ));
        exit::INTERRUPTED
    } else if report.cells.iter().any(|c| c.input_error) {
        let input: Vec<&compare::Cell> = failed.iter().copied().filter(|c| c.input_error).collect();
        first_failure(&input);
        exit::INPUT
    } else if !failed.is_empty() || !report.figure_errors.is_empty() {
        first_failure(&failed);
        exit::OUTPUT
    } else {
        exit::OK
    };
    #[cfg(feature = "render")]
    let code = if args.video && code == exit::OK {
        cell_videos(&report, args.gl)
    } else {
        code
    };
    after_print(printed, super::sweep::page_code(page, code))
}

/// `compare --video`: every completed cell's `video.mp4`, then per scenario and seed a grid of
/// its controllers' videos in `DIR/videos/`, in the table's order. Stops at the first failure
/// (said on stderr, exit 1; a signal: 130) and keeps what was drawn.
#[cfg(feature = "render")]
fn cell_videos(report: &compare::CompareReport, gl: crate::mujoco::render::GlBackend) -> u8 {
    use std::collections::BTreeMap;
    use std::io::Write;
    const CELL_SIZE: (usize, usize) = (640, 360);
    let fail = |e: &dyn std::fmt::Display| {
        error(e);
        if STOP.load(std::sync::atomic::Ordering::SeqCst) {
            exit::INTERRUPTED
        } else {
            exit::FAILURE
        }
    };
    let mut grids: BTreeMap<(usize, u64), (String, Vec<PathBuf>)> = BTreeMap::new();
    let order: Vec<&str> = {
        let mut seen = Vec::new();
        for c in &report.cells {
            if !seen.contains(&c.scenario.as_str()) {
                seen.push(c.scenario.as_str());
            }
        }
        seen
    };
    for c in report.cells.iter().filter(|c| c.status == "completed") {
        let name = compare::controller_name(c.controller).to_string();
        match super::render::cell_video(&c.folder, ("controller".into(), name), CELL_SIZE, gl) {
            Ok(path) => {
                let i = order.iter().position(|s| *s == c.scenario).unwrap_or(0);
                grids
                    .entry((i, c.seed))
                    .or_insert_with(|| (c.scenario.clone(), Vec::new()))
                    .1
                    .push(path);
            }
            Err(e) => return fail(&format!("{}: {e}", c.folder.display())),
        }
    }
    let dir = report.out_dir.join("videos");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        return fail(&format!("{}: {e}", dir.display()));
    }
    let mut written = 0;
    for ((_, seed), (scenario, videos)) in &grids {
        let path = dir.join(format!("{scenario}__seed{seed}.mp4"));
        let staged = dir.join(format!(
            ".{scenario}__seed{seed}.partial-{}.mp4",
            std::process::id()
        ));
        let made = crate::video::grid(videos, &staged).and_then(|()| {
            std::fs::rename(&staged, &path)
                .map_err(|e| crate::video::VideoError::Encode(format!("{}: {e}", path.display())))
        });
        if let Err(e) = made {
            let _ = std::fs::remove_file(&staged);
            return fail(&e);
        }
        written += 1;
    }
    let _ = writeln!(
        std::io::stderr(),
        "{} cell videos and {written} grid videos in {}",
        grids.values().map(|g| g.1.len()).sum::<usize>(),
        dir.display()
    );
    exit::OK
}

/// Prints a level study's leaderboard (a shard's line) and maps its outcome to an exit code.
fn print_levels(report: &compare::LevelReport) -> u8 {
    let mut text = report.table.clone();
    let unfinished: Vec<&compare::Cell> = report
        .cells
        .iter()
        .filter(|c| c.status != "completed")
        .collect();
    if !unfinished.is_empty() {
        let diverged = unfinished.iter().filter(|c| c.diverged()).count();
        text += &format!(
            "\n{} of {} cells did not complete ({diverged} diverged); every row is in {}\n",
            unfinished.len(),
            report.cells.len(),
            report
                .tables_dir
                .join(compare::levels::ROBUSTNESS_CSV)
                .display()
        );
    }
    text += &format!("\nstudy in {}\n", report.tables_dir.display());
    let printed = print_out(&text);
    for e in &report.figure_errors {
        error(format!("figure not drawn: {e}"));
    }
    let failed = report.cells.iter().find(|c| c.status == "failed");
    let code = if report.interrupted {
        error(format!(
            "study interrupted; finished cells are in {}",
            report
                .tables_dir
                .join(compare::levels::ROBUSTNESS_CSV)
                .display()
        ));
        exit::INTERRUPTED
    } else if let Some(c) = failed {
        error(format!(
            "cell {} / {} / seed {}: {}",
            c.scenario,
            compare::controller_name(c.controller),
            c.seed,
            c.reason.as_deref().unwrap_or("failed")
        ));
        if c.input_error {
            exit::INPUT
        } else {
            exit::OUTPUT
        }
    } else if !report.figure_errors.is_empty() {
        exit::OUTPUT
    } else {
        exit::OK
    };
    after_print(printed, code)
}
