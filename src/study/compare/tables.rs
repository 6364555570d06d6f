//! The tables and figures of a study: the per-scenario summary over the seeds, `compare.csv`,
//! `compare_summary.csv`, the Markdown table, `compare_errors.png` and `compare_heatmap.png`.

use std::path::{Path, PathBuf};

use super::{controller_name, Cell, Study, SummaryRow, COMPARE_CSV, SUMMARY_CSV};
use crate::log::robustness::RobustJoint;
use crate::output::OutputDir;
use crate::plot::{self, CompareCurve, CompareErrors, HeatCell, HeatMap, PlotError};
use crate::sim::WriteError;
use crate::study::engine::{self, CellStatus};

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn worst(v: &[f64]) -> Option<f64> {
    v.iter().copied().reduce(f64::max)
}

/// The summary rows, scenario-major, then controllers in study order.
pub fn summarise(study: &Study, cells: &[Cell], threshold_rad: f64) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for named in &study.scenarios {
        let start = rows.len();
        for &controller in &study.controllers {
            let mine: Vec<&Cell> = cells
                .iter()
                .filter(|c| c.scenario == named.name && c.controller == controller)
                .collect();
            let done: Vec<&Cell> = mine
                .iter()
                .copied()
                .filter(|c| c.status == CellStatus::Completed)
                .collect();
            let rms: Vec<f64> = done.iter().filter_map(|c| c.max_rms_e()).collect();
            let maxe: Vec<f64> = done.iter().filter_map(|c| c.max_abs_e()).collect();
            let ok = done
                .iter()
                .filter(|c| c.max_rms_e().is_some_and(|e| e <= threshold_rad))
                .count();
            rows.push(SummaryRow {
                scenario: named.name.clone(),
                controller,
                seeds: mine.len(),
                completed: done.len(),
                diverged: mine.iter().filter(|c| c.diverged()).count(),
                success_rate: if mine.is_empty() {
                    0.0
                } else {
                    ok as f64 / mine.len() as f64
                },
                mean_rms_e_rad: mean(&rms),
                worst_rms_e_rad: worst(&rms),
                mean_max_abs_e_rad: mean(&maxe),
                worst_max_abs_e_rad: worst(&maxe),
                relative_rms: None,
            });
        }
        let best = rows[start..]
            .iter()
            .filter(|r| r.completed == r.seeds && r.seeds > 0)
            .filter_map(|r| r.mean_rms_e_rad)
            .filter(|v| *v > 0.0)
            .reduce(f64::min);
        for r in &mut rows[start..] {
            r.relative_rms = match (r.mean_rms_e_rad, best) {
                (Some(v), Some(b)) => Some(v / b),
                _ => None,
            };
        }
    }
    rows
}

/// A numeric cell: the number, or `NaN` ([`engine::NO_VALUE`]) where there is none.
fn num(v: Option<f64>) -> String {
    engine::number_cell(v)
}

/// The numeric columns of `compare.csv` (and of `robustness.csv`) that can have no value: a
/// cell that did not run has no joint and no metrics, a controller without τc has no τc
/// share, a run without saturation has none. They read `NaN` then: `joint` and the metrics of
/// [`LONG_COLUMNS`], from `rms_e_rad` to `saturation_share`.
pub fn is_number_column(name: &str) -> bool {
    name == "joint" || LONG_COLUMNS[6..18].contains(&name)
}

/// The columns of `compare.csv`.
pub const LONG_COLUMNS: [&str; 20] = [
    "controller",
    "scenario",
    "seed",
    "joint",
    "status",
    "diverged",
    "rms_e_rad",
    "max_abs_e_rad",
    "iae_rad_s",
    "ise_rad2_s",
    "itae_rad_s2",
    "max_abs_tau_nm",
    "effort_nm2_s",
    "energy_j",
    "smoothness_nm",
    "tau_c_share",
    "settling_time_s",
    "saturation_share",
    "folder",
    "reason",
];

/// A cell's rows of `compare.csv`: one per joint (one row without a joint or metrics, `NaN`,
/// for a cell that did not run).
pub(super) fn long_rows(c: &Cell) -> Vec<[String; 20]> {
    {
        let joints: Vec<Option<&RobustJoint>> = if c.joints.is_empty() {
            vec![None]
        } else {
            c.joints.iter().map(Some).collect()
        };
        joints
            .into_iter()
            .enumerate()
            .map(move |(j, m)| {
                let f = |g: fn(&RobustJoint) -> Option<f64>| num(m.and_then(g));
                let sat = c.saturation_share.as_ref().and_then(|s| s.get(j).copied());
                [
                    controller_name(c.controller).to_string(),
                    c.scenario.clone(),
                    c.seed.to_string(),
                    if m.is_some() {
                        (j + 1).to_string()
                    } else {
                        engine::NO_VALUE.to_string()
                    },
                    c.status.name().to_string(),
                    c.diverged().to_string(),
                    f(|m| m.rms_e_rad),
                    f(|m| m.max_abs_e_rad),
                    f(|m| m.iae_rad_s),
                    f(|m| m.ise_rad2_s),
                    f(|m| m.itae_rad_s2),
                    f(|m| m.max_abs_tau_nm),
                    f(|m| m.effort_nm2_s),
                    f(|m| m.energy_j),
                    f(|m| m.smoothness_nm),
                    f(|m| m.tau_c_share),
                    f(|m| m.settling_time_s),
                    num(sat),
                    c.folder.display().to_string(),
                    c.reason.clone().unwrap_or_default(),
                ]
            })
            .collect()
    }
}

/// Writes `compare.csv` into `out`: one row per cell and joint (one empty row for a cell that
/// did not run).
pub(super) fn write_long(out: &mut OutputDir, cells: &[Cell]) -> Result<PathBuf, WriteError> {
    let rows = cells.iter().flat_map(long_rows);
    engine::write_csv(out, COMPARE_CSV, LONG_COLUMNS, rows)
}

/// The columns of `compare_summary.csv`.
pub const SUMMARY_COLUMNS: [&str; 11] = [
    "scenario",
    "controller",
    "seeds",
    "completed",
    "diverged",
    "success_rate",
    "mean_rms_e_rad",
    "worst_rms_e_rad",
    "mean_max_abs_e_rad",
    "worst_max_abs_e_rad",
    "relative_rms",
];

/// Writes `compare_summary.csv` into `out`.
pub(super) fn write_summary(
    out: &mut OutputDir,
    rows: &[SummaryRow],
) -> Result<PathBuf, WriteError> {
    let records = rows.iter().map(|r| {
        [
            r.scenario.clone(),
            controller_name(r.controller).into(),
            r.seeds.to_string(),
            r.completed.to_string(),
            r.diverged.to_string(),
            num(Some(r.success_rate)),
            num(r.mean_rms_e_rad),
            num(r.worst_rms_e_rad),
            num(r.mean_max_abs_e_rad),
            num(r.worst_max_abs_e_rad),
            num(r.relative_rms),
        ]
    });
    engine::write_csv(out, SUMMARY_CSV, SUMMARY_COLUMNS, records)
}

/// The summary as a Markdown table: one row per controller, one column per scenario; a cell
/// reads "mean RMS e (mrad) · worst · success", `DIVERGED k/n` when cells diverged.
pub fn markdown(study: &Study, rows: &[SummaryRow], threshold_rad: f64) -> String {
    let mut s = format!(
        "max-joint RMS e after the transient, mrad: mean over {} seed{} / worst; success = \
         completed with RMS e <= {} mrad\n\n",
        study.seeds.len(),
        if study.seeds.len() == 1 { "" } else { "s" },
        threshold_rad * 1e3
    );
    s += "| controller |";
    for n in &study.scenarios {
        s += &format!(" {} |", n.name);
    }
    s += "\n|---|";
    for _ in &study.scenarios {
        s += "---|";
    }
    s += "\n";
    for &c in &study.controllers {
        s += &format!("| {} |", controller_name(c));
        for n in &study.scenarios {
            let r = rows
                .iter()
                .find(|r| r.scenario == n.name && r.controller == c);
            let text = match r {
                None => "".into(),
                Some(r) => {
                    let mut t = match (r.mean_rms_e_rad, r.worst_rms_e_rad) {
                        (Some(m), Some(w)) => format!("{:.3} / {:.3}", m * 1e3, w * 1e3),
                        _ => "n/a".into(),
                    };
                    if r.diverged > 0 {
                        t += &format!(" DIVERGED {}/{}", r.diverged, r.seeds);
                    } else if r.completed < r.seeds {
                        t += &format!(" ({}/{} ran)", r.completed, r.seeds);
                    }
                    t += &format!(" · {:.0} %", r.success_rate * 100.0);
                    t
                }
            };
            s += &format!(" {text} |");
        }
        s += "\n";
    }
    s
}

pub(super) fn draw_errors(png: &Path, study: &Study, cells: &[Cell]) -> Result<(), PlotError> {
    let seed = study.seeds[0];
    let panels = study
        .scenarios
        .iter()
        .map(|n| {
            let curves = study
                .controllers
                .iter()
                .filter_map(|&c| {
                    cells
                        .iter()
                        .find(|x| x.scenario == n.name && x.controller == c && x.seed == seed)
                        .map(|x| CompareCurve {
                            label: if x.diverged() {
                                format!("{} (diverged)", controller_name(c))
                            } else {
                                controller_name(c).to_string()
                            },
                            points: &x.trace,
                        })
                })
                .collect();
            (n.name.clone(), curves)
        })
        .collect();
    plot::compare_errors(
        png,
        &CompareErrors {
            title: &format!("tracking error ‖e(t)‖ per scenario, seed {seed}"),
            y_label: "‖e‖ (rad)",
            panels,
        },
    )
}

pub(super) fn draw_heatmap(
    png: &Path,
    study: &Study,
    rows: &[SummaryRow],
) -> Result<(), PlotError> {
    let cells: Vec<Vec<HeatCell>> = study
        .controllers
        .iter()
        .map(|&c| {
            study
                .scenarios
                .iter()
                .map(|n| {
                    let r = rows
                        .iter()
                        .find(|r| r.scenario == n.name && r.controller == c);
                    HeatCell {
                        value: r.and_then(|r| r.relative_rms),
                        note: r.and_then(|r| {
                            (r.diverged > 0)
                                .then(|| format!("{}/{} diverged", r.diverged, r.seeds))
                                .or_else(|| {
                                    r.mean_rms_e_rad.map(|v| format!("{:.2} mrad", v * 1e3))
                                })
                        }),
                    }
                })
                .collect()
        })
        .collect();
    let y: Vec<String> = study
        .controllers
        .iter()
        .map(|&c| controller_name(c).to_string())
        .collect();
    let x: Vec<String> = study.scenarios.iter().map(|n| n.name.clone()).collect();
    plot::heatmap(
        png,
        &HeatMap {
            title: "mean RMS e relative to the scenario's best controller (1 = best)",
            x_label: "scenario",
            x_ticks: &x,
            y_label: "controller",
            y_ticks: &y,
            cells: &cells,
        },
    )
}

#[cfg(test)]
mod number_column_tests {
    use super::*;

    #[test]
    fn the_number_columns_are_the_joint_and_the_metrics() {
        let numbers: Vec<&str> = LONG_COLUMNS
            .iter()
            .copied()
            .filter(|c| is_number_column(c))
            .collect();
        assert_eq!(numbers.len(), 13);
        assert_eq!(numbers[..2], ["joint", "rms_e_rad"]);
        assert_eq!(numbers.last(), Some(&"saturation_share"));
        for text in [
            "controller",
            "scenario",
            "seed",
            "status",
            "diverged",
            "folder",
            "reason",
        ] {
            assert!(!is_number_column(text), "{text}");
        }
    }
}
