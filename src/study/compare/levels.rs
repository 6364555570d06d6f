//! `smfel compare --levels N`: every criterion (a scenario kind with a level map) swept from
//! no perturbation to a documented maximum in N levels, both signs where the kind has one,
//! crossed with the controllers and the seeds; success fractions, scores and a leaderboard
//! ([`super::leaderboard`]).
//!
//! * **Level maps**, one per kind, next to it: [`level_map`]. Level i of N is the fraction
//!   x = i / (N − 1) of every key's range ([`crate::scenario::LevelKey::value`]); level 0 is the
//!   nominal plant, and a kind with a sign runs every other level twice, sign − and sign +
//!   (2N − 1 points; N otherwise).
//! * **Cells** are the study engine's, each made from its number: criteria outermost, then
//!   the level points (0, 1−, 1+, 2−, …), then controllers, then seeds; a point is the study's
//!   scenario named `CRITERION@LEVEL` and its sign (e.g. `disturbance@3-`). Every cell runs
//!   with `log.trajectory = "none"` unless [`LevelOptions::keep_cells`] (a cell's folder then
//!   holds its `summary.json` alone).
//! * **Outputs** in the study folder: [`ROBUSTNESS_CSV`] (one row per cell and joint:
//!   controller, criterion, level, magnitude, sign, seed, joint, then `compare.csv`'s columns
//!   from `status` on), [`LEADERBOARD_CSV`], [`LEADERBOARD_MD`] and [`CURVES_PNG`], all made
//!   from the rows of `robustness.csv` as written.
//! * **Shards** ([`LevelOptions::shard`], `--shard K/N`): shard K runs the cells i with
//!   i mod N = K − 1 ([`crate::study::Shard`]), their folders where the whole study puts them,
//!   and writes its rows and [`SHARD_JSON`] into `OUT/shard-K-of-N/`; [`merge_levels`] puts the
//!   rows back in cell order and writes the four files, byte for byte those of the whole study
//!   run at once.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::leaderboard::{leaderboard, LevelCell, Standing, RELATIVE_FACTOR};
use super::tables::long_rows;
use super::{
    run_study, Cell, CompareError, CompareOptions, NamedScenario, Plan, Ran, RunCell, LONG_COLUMNS,
};
use crate::config::scenario::{
    ActuatorConfig, DisturbanceConfig, FrictionConfig, PayloadConfig, SensorNoiseConfig,
};
use crate::config::{Config, PerJoint, ScenarioConfig};
use crate::experiment::{self, RunError};
use crate::mujoco::Model;
use crate::output::OutputDir;
use crate::plot::{self, RobustnessCurves, RobustnessPanel};
use crate::robot::Robot;
use crate::scenario::{self, DisturbanceKind, LevelMap};
use crate::study::engine::{self, CellStatus};
use crate::study::{Shard, ShardInfo};

/// The default number of levels.
pub const DEFAULT_LEVELS: usize = 11;
/// The most levels.
pub const MAX_LEVELS: usize = 1001;

/// The long table: one row per cell and joint.
pub const ROBUSTNESS_CSV: &str = "robustness.csv";
/// The leaderboard.
pub const LEADERBOARD_CSV: &str = "leaderboard.csv";
/// The leaderboard as Markdown.
pub const LEADERBOARD_MD: &str = "leaderboard.md";
/// RMS e against the magnitude, a panel per criterion.
pub const CURVES_PNG: &str = "robustness_curves.png";
/// A shard's description, beside its `robustness.csv`.
pub const SHARD_JSON: &str = "compare_shard.json";
/// Every file of a level study's folder.
pub const LEVEL_OUTPUTS: [&str; 4] = [ROBUSTNESS_CSV, LEADERBOARD_CSV, LEADERBOARD_MD, CURVES_PNG];
const SHARD_OUTPUTS: [&str; 2] = [ROBUSTNESS_CSV, SHARD_JSON];

/// The columns of `robustness.csv`.
pub fn robustness_columns() -> Vec<&'static str> {
    [
        "controller",
        "criterion",
        "level",
        "magnitude",
        "sign",
        "seed",
        "joint",
    ]
    .into_iter()
    .chain(LONG_COLUMNS[4..].iter().copied())
    .collect()
}

/// The level map of a criterion: each kept next to its kind (the built-in ones in
/// [`crate::scenario`], the registered ones in [`crate::config::scenarios`]). `model_error`
/// (what the model-based controllers believe, not the plant) has none.
pub fn level_map(criterion: &str) -> Option<&'static LevelMap> {
    use crate::config::scenarios::{parameter_error, pulses, torque_noise, torque_response};
    Some(match criterion {
        "payload" => &scenario::PAYLOAD_LEVELS,
        "friction" => &scenario::friction::LEVELS,
        "disturbance" => &scenario::disturbance::LEVELS,
        "sensor_noise" => &scenario::noise::LEVELS,
        "actuator" => &scenario::actuator::LEVELS,
        "torque_response" => &torque_response::LEVELS,
        "torque_noise" => &torque_noise::LEVELS,
        "pulses" => &pulses::LEVELS,
        "parameter_error" => &parameter_error::LEVELS,
        _ => return None,
    })
}

/// The criteria of a level study: every scenario kind with a level map, the built-in ones
/// first ([`crate::scenario::NAMES`]), then the registered ones.
pub fn criteria() -> Vec<&'static str> {
    scenario::NAMES
        .iter()
        .copied()
        .chain(crate::config::registry::scenario_names())
        .filter(|n| level_map(n).is_some())
        .collect()
}

/// One level point of a criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelPoint {
    /// The criterion.
    pub criterion: String,
    /// The level, 0..N − 1.
    pub level: usize,
    /// "-" or "+" for a criterion with a sign above level 0, "" otherwise.
    pub sign: &'static str,
    /// The criterion's magnitude (its map's first key) at this point.
    pub magnitude: f64,
}

impl LevelPoint {
    /// Its scenario's name: `CRITERION@LEVEL` and the sign.
    pub fn name(&self) -> String {
        format!("{}@{}{}", self.criterion, self.level, self.sign)
    }
}

/// The scenario of `criterion` with its map's `values` (one per key) on the arm `robot`.
fn scenario_at(
    criterion: &str,
    map: &LevelMap,
    v: &[f64],
    robot: &Robot,
    config: &Config,
) -> Option<ScenarioConfig> {
    let run_s = config.sim.duration_s;
    let mut s = ScenarioConfig::default();
    match criterion {
        "payload" => {
            let distal = robot.joints.last()?.body;
            s.payload = Some(PayloadConfig {
                mass_kg: v[0] * robot.bodies[distal].mass,
                at_s: scenario::PAYLOAD_DEFAULT_MAGNITUDE.at_fraction * run_s,
                inertia_kgm2: None,
            })
        }
        "friction" => {
            s.friction = Some(FrictionConfig {
                damping: PerJoint::All(v[0]),
                frictionloss_nm: PerJoint::All(v[1]),
            })
        }
        "disturbance" => {
            s.disturbance = Some(DisturbanceConfig {
                kind: DisturbanceKind::Step,
                torque_nm: PerJoint::All(v[0]),
                start_s: scenario::disturbance::DEFAULT_MAGNITUDE.start_fraction * run_s,
                duration_s: None,
                frequency_hz: scenario::disturbance::DEFAULT_MAGNITUDE.frequency_hz,
                seed: 1,
            })
        }
        "sensor_noise" => {
            s.sensor_noise = Some(SensorNoiseConfig {
                dq_std_rad_s: PerJoint::All(v[0]),
                q_std_rad: PerJoint::All(v[1]),
                cutoff_hz: None,
                seed: 1,
            })
        }
        "actuator" => {
            s.actuator = Some(ActuatorConfig {
                torque_limit_nm: None,
                lag_s: 0.0,
                delay_steps: (v[0] / config.sim.dt_s).round() as usize,
            })
        }
        other => {
            let entry = crate::config::registry::scenario(other)?;
            let mut table = toml::Table::new();
            for (key, value) in map.keys.iter().zip(v) {
                let name = key.key.rsplit('.').next().unwrap_or(key.key);
                table.insert(name.to_string(), toml::Value::Float(*value));
            }
            if map.seeded {
                table.insert("seed".into(), toml::Value::Integer(1));
            }
            s.registered.insert(entry.name, toml::Value::Table(table));
        }
    }
    Some(s)
}

/// The level points of `criteria` with `levels` levels on `model` under `config`, and their
/// scenarios (named by [`LevelPoint::name`]), criterion by criterion.
pub fn level_study(
    model: &Path,
    config: &Config,
    criteria: &[String],
    levels: usize,
) -> Result<(Vec<NamedScenario>, Vec<LevelPoint>), CompareError> {
    if !(2..=MAX_LEVELS).contains(&levels) {
        return Err(CompareError::Study(format!(
            "--levels {levels}: give between 2 and {MAX_LEVELS} levels (level 0 is the nominal \
             plant, level N − 1 each criterion's maximum)"
        )));
    }
    let m = Model::from_xml(model).map_err(|e| RunError::Model(e.into()))?;
    let robot = Robot::from_model(&m).map_err(RunError::Model)?;
    let (mut scenarios, mut points) = (Vec::new(), Vec::new());
    for criterion in criteria {
        let unknown = || {
            CompareError::Study(format!(
                "--levels: `{}` has no level map; the criteria are {}",
                crate::config::clip(criterion),
                self::criteria().join(", ")
            ))
        };
        let map = level_map(criterion).ok_or_else(unknown)?;
        for level in 0..levels {
            let x = level as f64 / (levels - 1) as f64;
            let signs: &[&'static str] = match (level, map.signed()) {
                (0, _) | (_, false) => &[""],
                _ => &["-", "+"],
            };
            for &sign in signs {
                let values = map.values(x, sign == "-");
                let scenario =
                    scenario_at(criterion, map, &values, &robot, config).ok_or_else(unknown)?;
                let point = LevelPoint {
                    criterion: criterion.clone(),
                    level,
                    sign,
                    magnitude: values[0],
                };
                scenarios.push(NamedScenario {
                    name: point.name(),
                    scenario,
                });
                points.push(point);
            }
        }
    }
    Ok((scenarios, points))
}

/// What a level study adds to [`CompareOptions`] (whose study's scenarios are the points'
/// scenarios of [`level_study`], in the same order).
#[derive(Debug, Clone)]
pub struct LevelOptions {
    /// The level points, one per scenario of the study.
    pub points: Vec<LevelPoint>,
    /// Run only this shard of the cells.
    pub shard: Option<Shard>,
    /// Write every cell's trajectory (`--keep-cells`); off: `log.trajectory = "none"`.
    pub keep_cells: bool,
}

/// What a level study (or a merge of its shards) reports.
#[derive(Debug)]
pub struct LevelReport {
    /// The cells run (a shard's; none for a merge).
    pub cells: Vec<Cell>,
    /// The leaderboard in rank order (empty for a shard).
    pub standings: Vec<Standing>,
    /// `leaderboard.md` (a shard's summary line for a shard).
    pub table: String,
    /// Whether a signal stopped it.
    pub interrupted: bool,
    /// Where the tables are.
    pub tables_dir: PathBuf,
    /// Figures that could not be drawn, with why.
    pub figure_errors: Vec<String>,
}

/// What a shard's [`SHARD_JSON`] holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct LevelShard {
    /// The shard, its cells, the study's fingerprint and folder.
    #[serde(flatten)]
    info: ShardInfo,
    /// The rows of `robustness.csv` of each of its cells.
    rows: Vec<usize>,
    /// The success threshold (rad).
    threshold_rad: f64,
}

/// Runs a level study (its shard, with [`LevelOptions::shard`]), refused when estimated
/// above `max_hours`.
pub fn compare_levels(
    opts: &CompareOptions,
    levels: &LevelOptions,
    max_hours: Option<f64>,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
) -> Result<LevelReport, CompareError> {
    levels_limited(opts, levels, max_hours, stop, tick, &|run, stop, extra| {
        experiment::run(run, stop, extra).map(|r| r.summary)
    })
}

/// [`compare_levels`] with `run_cell` running each cell, no time limit.
pub fn compare_levels_with(
    opts: &CompareOptions,
    levels: &LevelOptions,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
    run_cell: &RunCell<'_>,
) -> Result<LevelReport, CompareError> {
    levels_limited(opts, levels, None, stop, tick, run_cell)
}

/// SHA-256 (hex) of `bytes`.
fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn levels_limited(
    opts: &CompareOptions,
    levels: &LevelOptions,
    max_hours: Option<f64>,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
    run_cell: &RunCell<'_>,
) -> Result<LevelReport, CompareError> {
    let study = &opts.study;
    let names_match = levels.points.len() == study.scenarios.len()
        && levels
            .points
            .iter()
            .zip(&study.scenarios)
            .all(|(p, s)| p.name() == s.name);
    if !names_match {
        return Err(CompareError::Study(
            "a level study's scenarios must be its level points' (level_study)".into(),
        ));
    }
    let last_sets: Vec<String> = if levels.keep_cells {
        Vec::new()
    } else {
        vec!["log.trajectory=\"none\"".into()]
    };
    // What identifies the study: every option and the bytes of the model and config files.
    let mut contents = std::fs::read(&opts.model).unwrap_or_default();
    if let Some(c) = &opts.config {
        contents.extend(std::fs::read(c).unwrap_or_default());
    }
    let fingerprint = sha256_hex(
        format!(
            "{:?}|{:?}|{:?}|{:?}|{:?}|{}|{}|{:?}|{}",
            opts.model,
            opts.config,
            opts.sets,
            opts.study,
            levels.points,
            opts.threshold_rad,
            opts.settle_band_rad,
            opts.plant,
            levels.keep_cells
        )
        .as_bytes(),
    );
    let shard = levels.shard;
    let identity = shard.map(|s| format!("compare levels {fingerprint} in {} shards", s.n));
    let plan = Plan {
        outputs: if shard.is_some() {
            &SHARD_OUTPUTS
        } else {
            &LEVEL_OUTPUTS
        },
        tables_dir: match shard {
            Some(s) => opts.out_dir.join(s.folder_name()),
            None => opts.out_dir.clone(),
        },
        owns: &|i| shard.is_none_or(|s| s.owns(i)),
        last_sets: &last_sets,
        shard_of: identity.as_deref(),
    };
    let Ran {
        cells,
        indices,
        mut out,
        lock: _study,
    } = run_study(opts, &plan, max_hours, stop, tick, run_cell)?;
    let per_point = study.controllers.len() * study.seeds.len();
    let point_of = |i: usize| &levels.points[i / per_point];
    let mut records = Vec::new();
    let mut rows = Vec::new();
    for (cell, &i) in cells.iter().zip(&indices) {
        let p = point_of(i);
        let before = records.len();
        for row in long_rows(cell) {
            let mut r = vec![
                row[0].clone(),
                p.criterion.clone(),
                p.level.to_string(),
                ryu::Buffer::new().format(p.magnitude).to_string(),
                p.sign.to_string(),
                row[2].clone(),
                row[3].clone(),
            ];
            r.extend(row[4..].iter().cloned());
            records.push(r);
        }
        rows.push(records.len() - before);
    }
    let interrupted = cells
        .iter()
        .any(|c| matches!(c.status, CellStatus::Interrupted | CellStatus::Skipped));
    let tables_dir = plan.tables_dir.clone();
    if let Some(s) = shard {
        engine::write_csv(&mut out, ROBUSTNESS_CSV, robustness_columns(), &records)?;
        let info = LevelShard {
            info: ShardInfo {
                shard: s,
                total_points: study.scenarios.len() * per_point,
                points: indices,
                fingerprint,
                axes: Vec::new(),
                random: false,
                key_columns: false,
                out_dir: opts.out_dir.clone(),
                contents_sha256: Some(sha256_hex(&contents)),
            },
            rows,
            threshold_rad: opts.threshold_rad,
        };
        let json = serde_json::to_string_pretty(&info).unwrap_or_default() + "\n";
        engine::write_text(&mut out, SHARD_JSON, json.as_bytes())?;
        out.finish()?;
        return Ok(LevelReport {
            table: format!(
                "shard {}/{}: {} cells; merge the shards with `smfel compare --merge {}/shard-*-of-{} --out {}`\n",
                s.k,
                s.n,
                cells.len(),
                opts.out_dir.display(),
                s.n,
                opts.out_dir.display()
            ),
            cells,
            standings: Vec::new(),
            interrupted,
            tables_dir,
            figure_errors: Vec::new(),
        });
    }
    let (standings, table, figure_errors) =
        write_level_tables(&mut out, &records, opts.threshold_rad)?;
    out.finish()?;
    Ok(LevelReport {
        cells,
        standings,
        table,
        interrupted,
        tables_dir,
        figure_errors,
    })
}

/// The cells of `robustness.csv`'s records (a cell's rows are consecutive).
fn level_cells(records: &[Vec<String>]) -> Result<Vec<LevelCell>, String> {
    let col = |name: &str| {
        robustness_columns()
            .iter()
            .position(|c| *c == name)
            .unwrap_or(usize::MAX)
    };
    let (status, rms) = (col("status"), col("rms_e_rad"));
    let mut cells: Vec<LevelCell> = Vec::new();
    for (n, r) in records.iter().enumerate() {
        let get = |c: usize| r.get(c).map(String::as_str).unwrap_or("");
        let bad = |what: &str| format!("row {}: {what}", n + 2);
        let level = get(2).parse().map_err(|_| bad("level"))?;
        let magnitude = get(3).parse().map_err(|_| bad("magnitude"))?;
        let seed = get(5).parse().map_err(|_| bad("seed"))?;
        let state = CellStatus::parse(get(status)).ok_or_else(|| bad("status"))?;
        // No value: `NaN`, or empty as written before (a merge of older shards).
        let e = engine::parse_number_cell(get(rms)).map_err(|_| bad("rms_e_rad"))?;
        let same = cells.last().is_some_and(|c| {
            c.controller == get(0)
                && c.criterion == get(1)
                && c.level == level
                && c.sign == get(4)
                && c.seed == seed
        });
        if same {
            let c = cells.last_mut().expect("checked above");
            c.rms_e_rad = match (c.rms_e_rad, e) {
                (Some(a), Some(b)) => Some(if b.is_nan() { b } else { a.max(b) }),
                (a, b) => a.or(b),
            };
        } else {
            cells.push(LevelCell {
                controller: get(0).to_string(),
                criterion: get(1).to_string(),
                level,
                sign: get(4).to_string(),
                magnitude,
                seed,
                completed: state == CellStatus::Completed,
                diverged: state == CellStatus::Diverged,
                rms_e_rad: e,
            });
        }
    }
    Ok(cells)
}

fn num(v: f64) -> String {
    ryu::Buffer::new().format(v).to_string()
}

/// Writes `robustness.csv` (the records), the leaderboard (CSV and Markdown) and the curves
/// into `out`; returns the standings, the Markdown and the figure's error, if any.
fn write_level_tables(
    out: &mut OutputDir,
    records: &[Vec<String>],
    threshold_rad: f64,
) -> Result<(Vec<Standing>, String, Vec<String>), CompareError> {
    engine::write_csv(out, ROBUSTNESS_CSV, robustness_columns(), records)?;
    let cells = level_cells(records)
        .map_err(|e| CompareError::Study(format!("{}: {e}", out.path(ROBUSTNESS_CSV).display())))?;
    let standings = leaderboard(&cells, threshold_rad);
    let criteria: Vec<String> = standings
        .first()
        .map(|s| s.criteria.iter().map(|c| c.criterion.clone()).collect())
        .unwrap_or_default();
    let mut header: Vec<String> = [
        "rank",
        "controller",
        "score",
        "relative_score",
        "cvar_0_5_rms_e_rad",
        "failure_rate",
        "worst_rms_e_rad",
        "diverged",
        "cells",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(criteria.iter().map(|c| format!("success_{c}")));
    header.extend(criteria.iter().map(|c| format!("relative_{c}")));
    let rows = standings.iter().map(|s| {
        let mut r = vec![
            s.rank.to_string(),
            s.controller.clone(),
            num(s.score),
            num(s.relative_score),
            num(s.cvar_rms_e_rad),
            num(s.failure_rate),
            num(s.worst_rms_e_rad),
            s.diverged.to_string(),
            s.cells.to_string(),
        ];
        r.extend(s.criteria.iter().map(|c| num(c.success)));
        r.extend(s.criteria.iter().map(|c| num(c.relative)));
        r
    });
    engine::write_csv(out, LEADERBOARD_CSV, &header, rows)?;
    let table = markdown(&standings, &criteria, threshold_rad);
    engine::write_text(out, LEADERBOARD_MD, table.as_bytes())?;
    let mut figure_errors = Vec::new();
    if let Err(reason) = out.draw(CURVES_PNG, |png| {
        draw_curves(png, &cells, &criteria, threshold_rad)
    }) {
        figure_errors.push(format!("{CURVES_PNG}: {reason}"));
    }
    Ok((standings, table, figure_errors))
}

fn mrad(v: f64) -> String {
    if v.is_nan() {
        "n/a".into()
    } else {
        format!("{:.2}", v * 1e3)
    }
}

/// The leaderboard as Markdown, in rank order.
pub fn markdown(standings: &[Standing], criteria: &[String], threshold_rad: f64) -> String {
    let mut s = format!(
        "success: completed with max-joint RMS e after the transient <= {} mrad; the columns \
         per criterion are success fractions over levels, signs and seeds; score = their mean; \
         relative = the same with <= {RELATIVE_FACTOR} x the controller's own level-0 RMS e; \
         failure = share of cells diverged or over the threshold; CVaR0.5 = mean of the worst \
         half of RMS e, and worst = the largest, over the cells that completed\n\n",
        threshold_rad * 1e3
    );
    s += "| rank | controller |";
    for c in criteria {
        s += &format!(" {c} |");
    }
    s += " score | relative | CVaR0.5 (mrad) | failure | worst (mrad) | diverged |\n|---|---|";
    for _ in criteria {
        s += "---|";
    }
    s += "---|---|---|---|---|---|\n";
    for st in standings {
        s += &format!("| {} | {} |", st.rank, st.controller);
        for c in &st.criteria {
            s += &format!(" {:.2} |", c.success);
        }
        s += &format!(
            " {:.3} | {:.3} | {} | {:.3} | {} | {}/{} |\n",
            st.score,
            st.relative_score,
            mrad(st.cvar_rms_e_rad),
            st.failure_rate,
            mrad(st.worst_rms_e_rad),
            st.diverged,
            st.cells
        );
    }
    s
}

/// RMS e (mean over the seeds that completed) against the magnitude, per criterion and
/// controller (controllers in study order).
fn draw_curves(
    png: &Path,
    cells: &[LevelCell],
    criteria: &[String],
    threshold_rad: f64,
) -> Result<(), crate::plot::PlotError> {
    let mut controllers: Vec<&str> = Vec::new();
    for c in cells {
        if !controllers.contains(&c.controller.as_str()) {
            controllers.push(&c.controller);
        }
    }
    let panels = criteria
        .iter()
        .map(|criterion| {
            let x_label = level_map(criterion)
                .and_then(|m| m.keys.first())
                .map(|k| format!("{} ({})", k.key, k.unit))
                .unwrap_or_else(|| criterion.clone());
            let curves = controllers
                .iter()
                .map(|&controller| {
                    let mine: Vec<&LevelCell> = cells
                        .iter()
                        .filter(|c| c.controller == controller && &c.criterion == criterion)
                        .collect();
                    let mut points: Vec<(f64, f64)> = Vec::new();
                    let mut failed = false;
                    let mut keys: Vec<(usize, &str, f64)> = Vec::new();
                    for c in &mine {
                        if !keys.iter().any(|k| k.0 == c.level && k.1 == c.sign) {
                            keys.push((c.level, &c.sign, c.magnitude));
                        }
                    }
                    for (level, sign, magnitude) in keys {
                        let at: Vec<&&LevelCell> = mine
                            .iter()
                            .filter(|c| c.level == level && c.sign == sign)
                            .collect();
                        let done: Vec<f64> = at
                            .iter()
                            .filter(|c| c.completed)
                            .filter_map(|c| c.rms_e_rad)
                            .collect();
                        failed |= done.len() < at.len();
                        if !done.is_empty() {
                            points.push((magnitude, done.iter().sum::<f64>() / done.len() as f64));
                        }
                    }
                    points.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let label = if failed {
                        format!("{controller} (some diverged)")
                    } else {
                        controller.to_string()
                    };
                    (label, points)
                })
                .collect();
            RobustnessPanel {
                title: criterion.clone(),
                x_label,
                curves,
            }
        })
        .collect();
    plot::robustness_curves(
        png,
        &RobustnessCurves {
            title: "max-joint RMS e after the transient against each criterion's magnitude \
                    (mean over the seeds that completed)",
            y_label: "RMS e (rad)",
            threshold: threshold_rad,
            panels,
        },
    )
}

/// Joins the shards `dirs` (`OUT/shard-K-of-N` of one level study) into `out` (their study
/// folder): `robustness.csv` with every cell's rows in cell order, the leaderboard and the
/// curves, byte for byte what the whole study run at once writes.
pub fn merge_levels(
    dirs: &[PathBuf],
    out: &Path,
    force: bool,
) -> Result<LevelReport, CompareError> {
    let usage = CompareError::Study;
    if dirs.is_empty() {
        return Err(usage(
            "--merge needs the shard folders, e.g. out/compare/shard-*-of-4".into(),
        ));
    }
    let _study = crate::output::lock_study(out, None)?;
    let mut parts: Vec<(LevelShard, Vec<Vec<String>>)> = Vec::new();
    let mut header: Option<Vec<String>> = None;
    for dir in dirs {
        let json = dir.join(SHARD_JSON);
        let text = std::fs::read_to_string(&json).map_err(|e| {
            usage(format!(
                "{}: {e} (is {} a shard folder of `smfel compare --levels --shard`?)",
                json.display(),
                dir.display()
            ))
        })?;
        let shard: LevelShard = serde_json::from_str(&text)
            .map_err(|e| usage(format!("{}: not a shard description: {e}", json.display())))?;
        let csv_path = dir.join(ROBUSTNESS_CSV);
        let mut reader = csv::Reader::from_path(&csv_path)
            .map_err(|e| usage(format!("{}: {e}", csv_path.display())))?;
        let head: Vec<String> = reader
            .headers()
            .map_err(|e| usage(format!("{}: {e}", csv_path.display())))?
            .iter()
            .map(String::from)
            .collect();
        let mut records: Vec<Vec<String>> = reader
            .records()
            .map(|r| r.map(|r| r.iter().map(String::from).collect()))
            .collect::<Result<_, _>>()
            .map_err(|e| usage(format!("{}: {e}", csv_path.display())))?;
        // A shard of an older smfel wrote no value as an empty cell: the merge writes `NaN`,
        // as the whole study does now.
        let numeric: Vec<bool> = robustness_columns()
            .iter()
            .map(|c| super::is_number_column(c))
            .collect();
        for record in &mut records {
            for (cell, &numeric) in record.iter_mut().zip(&numeric) {
                if numeric && cell.is_empty() {
                    *cell = engine::NO_VALUE.to_string();
                }
            }
        }
        match &header {
            None => header = Some(head),
            Some(h) if *h == head => {}
            Some(_) => {
                return Err(usage(format!(
                    "{}: its header differs from {}'s",
                    csv_path.display(),
                    dirs[0].display()
                )))
            }
        }
        let status = robustness_columns()
            .iter()
            .position(|c| *c == "status")
            .unwrap_or(usize::MAX);
        if records.iter().any(|r| {
            matches!(
                r.get(status).map(String::as_str),
                Some("interrupted" | "skipped")
            )
        }) {
            return Err(usage(format!(
                "{}: a cell was interrupted: rerun the shard (--shard {}/{} --force) before \
                 merging",
                csv_path.display(),
                shard.info.shard.k,
                shard.info.shard.n
            )));
        }
        if shard.rows.len() != shard.info.points.len()
            || shard.rows.iter().sum::<usize>() != records.len()
        {
            return Err(usage(format!(
                "{}: {} rows, but {} lists other cells (an unfinished shard?)",
                csv_path.display(),
                records.len(),
                json.display()
            )));
        }
        if let Some((first, _)) = parts.first() {
            if first.info.fingerprint != shard.info.fingerprint
                || first.info.shard.n != shard.info.shard.n
                || first.info.contents_sha256 != shard.info.contents_sha256
                || first.threshold_rad != shard.threshold_rad
            {
                return Err(usage(format!(
                    "{} and {} are shards of different studies (options, model or config \
                     contents, or shard count differ)",
                    dirs[0].display(),
                    dir.display()
                )));
            }
        }
        if parts
            .iter()
            .any(|(p, _)| p.info.shard.k == shard.info.shard.k)
        {
            return Err(usage(format!(
                "shard {}/{} is given twice ({})",
                shard.info.shard.k,
                shard.info.shard.n,
                dir.display()
            )));
        }
        crate::study::scale::check_out_dir(&shard.info, out).map_err(|e| usage(e.to_string()))?;
        parts.push((shard, records));
    }
    let n = parts[0].0.info.shard.n;
    if parts.len() != n {
        let missing: Vec<String> = (1..=n)
            .filter(|k| !parts.iter().any(|(p, _)| p.info.shard.k == *k))
            .take(10)
            .map(|k| format!("{k}/{n}"))
            .collect();
        return Err(usage(format!(
            "{} of {n} shards given; missing {}",
            parts.len(),
            missing.join(", ")
        )));
    }
    let total = parts[0].0.info.total_points;
    let listed: usize = parts.iter().map(|(p, _)| p.info.points.len()).sum();
    if listed != total {
        return Err(usage(format!(
            "the shards list {listed} cells in all, but their {SHARD_JSON} says {total}"
        )));
    }
    let mut slots: Vec<Option<&[Vec<String>]>> = vec![None; total];
    for (shard, records) in &parts {
        let mut at = 0;
        for (&i, &k) in shard.info.points.iter().zip(&shard.rows) {
            let slot = slots
                .get_mut(i)
                .ok_or_else(|| usage(format!("cell {i} of {total}")))?;
            if slot.is_some() {
                return Err(usage(format!("cell {i} is in two shards")));
            }
            *slot = Some(&records[at..at + k]);
            at += k;
        }
    }
    let mut merged = Vec::new();
    for (i, slot) in slots.iter().enumerate() {
        merged.extend(
            slot.ok_or_else(|| usage(format!("cell {i} is in no shard")))?
                .iter()
                .cloned(),
        );
    }
    plot::ensure_font()?;
    let mut dir = OutputDir::open(out, &LEVEL_OUTPUTS, force)?;
    let (standings, table, figure_errors) =
        write_level_tables(&mut dir, &merged, parts[0].0.threshold_rad)?;
    dir.finish()?;
    Ok(LevelReport {
        cells: Vec::new(),
        standings,
        table,
        interrupted: false,
        tables_dir: out.to_path_buf(),
        figure_errors,
    })
}
