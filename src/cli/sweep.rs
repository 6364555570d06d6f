//! `smfel sweep` and `smfel sweep merge`: one run per value (or grid point), in parallel, and
//! the table of the runs.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::common::{after_print, bad_input, error, fail, install_stop_handler, print_out};
use super::common::{progress_bar, ExperimentArgs, STOP};
use super::exit::{self, Classify};
use crate::report::study_html::{self as report, StudyKind, StudyPageError};
use crate::study::{self, SweepAxis, SweepOptions};

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub(super) struct SweepArgs {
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
    pub(super) values: Vec<String>,
    /// `values` per occurrence of --values (clap's derive flattens them): filled in `main`.
    #[arg(skip)]
    pub(super) value_groups: Vec<Vec<String>>,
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
    /// The most points the sweep may have (refused before anything runs when it has more;
    /// raise it to run a bigger grid).
    #[arg(long, value_name = "N", default_value_t = study::MAX_POINTS)]
    max_points: u64,
    /// The longest estimated run time (hours) run without asking: a sweep estimated longer is
    /// refused before anything runs, naming the estimate (see `smfel::study::budget`); raise
    /// it (e.g. --max-hours 72, or inf) to run it anyway.
    #[arg(long, value_name = "H", default_value_t = crate::study::budget::DEFAULT_MAX_HOURS)]
    max_hours: f64,
    /// Run only shard K of N of the points (i mod N = K-1); merge the shards' tables with
    /// `smfel sweep merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Write no report.html (neither the study's page nor the points' pages).
    #[arg(long)]
    no_report: bool,
    /// Write every point's trajectory with every control step (--log-every 1); by default a
    /// study logs one row per 10 ms of simulated time unless log.every or log.trajectory is
    /// given (metrics, claims and figures use every step either way).
    #[arg(long, conflicts_with = "log_every")]
    keep_trajectories: bool,
}

#[derive(Debug, Subcommand)]
pub(super) enum SweepAction {
    /// Join the tables of a sharded sweep (OUT/shard-K-of-N folders) into OUT/sweep.csv, the
    /// table one machine would have written.
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
pub(super) struct MergeArgs {
    /// The shard folders, e.g. out/sweep/shard-*-of-4.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The sweep folder the shards ran into (their --out).
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    out: PathBuf,
    /// Overwrite an existing sweep.csv.
    #[arg(long)]
    force: bool,
    /// Write no report.html for the merged sweep.
    #[arg(long)]
    no_report: bool,
}

pub(super) fn sweep(args: SweepArgs) -> u8 {
    if let Some(SweepAction::Merge(m)) = &args.action {
        return match study::merge(&m.dirs, &m.out, m.force) {
            Ok(report) => sweep_report(report, !m.no_report),
            Err(e) => fail(&e),
        };
    }
    if let Err(code) = install_stop_handler() {
        return code;
    }
    let mut sets = match args.common.sets() {
        Ok(s) => s,
        Err(code) => return code,
    };
    if args.keep_trajectories {
        sets.push("log.every=1".into());
    }
    let random = match (args.random, args.ranges.is_empty()) {
        (None, true) => None,
        (None, false) => {
            return bad_input("sweep: --range needs --random N (how many points to draw)");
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
                    return bad_input(e);
                }
            }
        }
    };
    let shard = match args.shard.as_deref().map(study::Shard::parse).transpose() {
        Ok(s) => s,
        Err(e) => {
            return bad_input(e);
        }
    };
    if args.param.len() != args.value_groups.len() {
        return bad_input(format!(
            "sweep: {} --param and {} --values; give one --values after each --param",
            args.param.len(),
            args.value_groups.len()
        ));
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
                return bad_input(e);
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
    // Counted from the keys' values, before any point is enumerated or checked.
    match study::point_count(&opts) {
        Some(n) if n <= args.max_points => {}
        n => {
            return bad_input(format!(
                "sweep: the grid has {} points, more than --max-points {} (at a second a \
                 point, about a day on two cores); pass --max-points N to run it anyway, or \
                 split it with --shard",
                n.map_or("more than 2^64".to_string(), |n| n.to_string()),
                args.max_points
            ));
        }
    }
    if args.max_hours.is_nan() || args.max_hours <= 0.0 {
        return bad_input(format!(
            "--max-hours must be a number of hours > 0 (inf: no limit), got {}",
            args.max_hours
        ));
    }
    let bar = progress_bar(0, "sweep {bar:40} {pos}/{len} points, eta {eta}");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = study::sweep_within(&opts, args.max_hours, &STOP, &progress);
    bar.finish_and_clear();
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            error(args.common.duration_hint(&e));
            return e.class().code();
        }
    };
    sweep_report(report, !args.no_report)
}

/// The command line as typed, the program named `smfel`: shown on a study's page.
pub(super) fn command_line() -> Vec<String> {
    std::iter::once("smfel".to_string())
        .chain(
            std::env::args_os()
                .skip(1)
                .map(|a| a.to_string_lossy().into_owned()),
        )
        .collect()
}

/// The study's `report.html` in `dir`, or with `no_report` none at all: a previous study's
/// page in `dir` (the study owns the folder once it has run there) and the pages of its runs
/// (in `folders`) are removed.
pub(super) fn study_page<'a>(
    dir: &'a Path,
    no_report: bool,
    folders: impl Iterator<Item = &'a Path>,
    kind: StudyKind,
) -> Result<(), StudyPageError> {
    if no_report {
        super::run::remove_pages(std::iter::once(dir).chain(folders));
        return Ok(());
    }
    report::write_study_page(dir, kind, &command_line()).map(|_| ())
}

/// The exit code once the study's page is written: `code`, or when the page failed (said on
/// stderr) an output error if all else went well.
pub(super) fn page_code(page: Result<(), StudyPageError>, code: u8) -> u8 {
    match page {
        Err(e) => {
            error(&e);
            if code == exit::OK {
                exit::OUTPUT
            } else {
                code
            }
        }
        Ok(()) => code,
    }
}

/// Prints a sweep's (or a merge's) table, writes its page when `page`, and maps its outcome
/// to an exit code.
fn sweep_report(report: study::SweepReport, page: bool) -> u8 {
    let text = report.to_string();
    let printed = print_out(&text);
    let dir = report.csv.parent().unwrap_or(Path::new("."));
    let folders = report.rows.iter().map(|r| Path::new(&r.folder));
    let page = study_page(dir, !page, folders, StudyKind::Sweep);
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
            crate::config::clip(&first.value),
            first.error,
            report.failures.len(),
            report.rows.len(),
            report.csv.display()
        ));
        first.error.class().code()
    } else if report.interrupted {
        error(format!(
            "sweep interrupted; finished runs are in {}",
            report.csv.display()
        ));
        exit::INTERRUPTED
    } else {
        exit::OK
    };
    after_print(printed, page_code(page, code))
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
