//! The sweep's table: its rows (`sweep.csv`), their columns, and the report `smfel sweep`
//! prints ([`SweepReport`]'s `Display`).

use std::fmt;
use std::path::{Path, PathBuf};

use super::{PointFailure, SWEEP_CSV, SWEEP_LONG_CSV};
use crate::output::OutputDir;
use crate::report::text::pad;
use crate::sim::WriteError;
use crate::study::engine::{self, CellStatus};
use crate::study::points::{param_and_value, Point};

/// One row of `sweep.csv` (`NaN` where a metric does not exist, an empty cell where the
/// Theorem 2.2 check does not). Per-joint metrics
/// have one entry per joint; the CSV numbers them `rms_e1_rad, rms_e2_rad, …`.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub struct SweepRow {
    /// The point: each key with its value as given, in axis order.
    pub point: Point,
    /// The `param` cell: the keys joined by `;` (a rendering of `point`).
    pub param: String,
    /// The `value` cell: the values joined by `;` (a rendering of `point`).
    pub value: String,
    pub status: CellStatus,
    pub rows: u64,
    pub rms_e_rad: Vec<Option<f64>>,
    pub tau_c_share: Vec<Option<f64>>,
    pub tau_c_eliminated_from_s: Vec<Option<f64>>,
    pub hitting_time_s: Vec<Option<f64>>,
    pub condition_11_holds: Vec<Option<bool>>,
    pub pd_rms_e_rad: Vec<Option<f64>>,
    pub folder: String,
    /// Why the point failed (status `failed`); empty otherwise.
    pub error: String,
}

/// The per-joint columns of `sweep.csv`: (prefix, suffix) around the joint number.
const JOINT_COLUMNS: [(&str, &str); 6] = [
    ("rms_e", "_rad"),
    ("tau_c_share", ""),
    ("tau_c_eliminated_from", "_s"),
    ("hitting_time", "_s"),
    ("condition_11_holds", ""),
    ("pd_rms_e", "_rad"),
];

/// The header of `sweep.csv` for an arm of `dof` joints; `grid_keys` are the keys of a grid
/// of several keys (each gets a column after `value`), empty for one key.
pub fn sweep_columns(grid_keys: &[String], dof: usize) -> Vec<String> {
    let mut names: Vec<String> = vec!["param".into(), "value".into()];
    names.extend(grid_keys.iter().cloned());
    names.extend(["status".to_string(), "rows".to_string()]);
    for (prefix, suffix) in JOINT_COLUMNS {
        for j in 1..=dof {
            names.push(format!("{prefix}{j}{suffix}"));
        }
    }
    names.push("folder".into());
    names.push("error".into());
    names
}

impl SweepRow {
    /// The row's cells, in the order of [`sweep_columns`] for `dof` joints (a failed point has
    /// no per-joint values: its numeric cells read `NaN`, its booleans are empty); `grid` adds
    /// one cell per key.
    pub fn cells(&self, grid: bool, dof: usize) -> Vec<String> {
        let num = |v: &Option<f64>| engine::number_cell(*v);
        let mut cells = vec![self.param.clone(), self.value.clone()];
        if grid {
            cells.extend(self.point.iter().map(|(_, v)| v.clone()));
        }
        cells.extend([self.status.name().to_string(), self.rows.to_string()]);
        // No number: `NaN`; no boolean: empty.
        let padded = |mut group: Vec<String>, none: &str| {
            group.resize(dof, none.to_string());
            group
        };
        for group in [
            &self.rms_e_rad,
            &self.tau_c_share,
            &self.tau_c_eliminated_from_s,
            &self.hitting_time_s,
        ] {
            cells.extend(padded(group.iter().map(num).collect(), engine::NO_VALUE));
        }
        cells.extend(padded(
            self.condition_11_holds
                .iter()
                .map(|v| v.map(|b| b.to_string()).unwrap_or_default())
                .collect(),
            "",
        ));
        cells.extend(padded(
            self.pd_rms_e_rad.iter().map(num).collect(),
            engine::NO_VALUE,
        ));
        cells.push(self.folder.clone());
        cells.push(self.error.clone());
        cells
    }

    /// The largest RMS e after the transient over the joints, when every joint has one.
    pub fn max_rms_e_rad(&self) -> Option<f64> {
        max_over_joints(&self.rms_e_rad)
    }

    /// The row of a point that failed.
    pub(in crate::study) fn failed(
        point: &[(String, String)],
        folder: &Path,
        error: String,
    ) -> Self {
        let (param, value) = param_and_value(point);
        SweepRow {
            point: point.to_vec(),
            param,
            value,
            status: CellStatus::Failed,
            rows: 0,
            rms_e_rad: Vec::new(),
            tau_c_share: Vec::new(),
            tau_c_eliminated_from_s: Vec::new(),
            hitting_time_s: Vec::new(),
            condition_11_holds: Vec::new(),
            pd_rms_e_rad: Vec::new(),
            folder: folder.display().to_string(),
            error,
        }
    }
}

/// What a sweep reports.
#[derive(Debug)]
pub struct SweepReport {
    /// One row per point, in [`grid_points`](crate::study::grid_points) order; failed points included.
    pub rows: Vec<SweepRow>,
    /// Where `sweep.csv` is.
    pub csv: PathBuf,
    /// Whether a signal stopped any run.
    pub interrupted: bool,
    /// The points that failed, in point order (their rows are `failed`).
    pub failures: Vec<PointFailure>,
    /// `sweep_heatmap.png` when the grid has two heat-map axes: where it is, or why it could
    /// not be drawn (the table is written either way).
    pub heatmap: Option<Result<PathBuf, String>>,
}

impl fmt::Display for SweepReport {
    /// The table `smfel sweep` (and `smfel sweep merge`) prints: per point, its value, status
    /// and per-joint metrics (joints joined by `/`, `n/a` where a metric does not exist), then
    /// where the table and the heat map are.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let cell = |v: Option<f64>, scale: f64| {
            v.map_or("n/a".to_string(), |v| format!("{:.3}", v * scale))
        };
        let joints = |vs: &[Option<f64>], scale: f64| {
            vs.iter()
                .map(|v| cell(*v, scale))
                .collect::<Vec<_>>()
                .join("/")
        };
        let param: &str = self.rows.first().map_or("", |r| r.param.as_str());
        let width = self
            .rows
            .iter()
            .map(|r| r.value.chars().count())
            .chain([param.chars().count(), 16])
            .max()
            .unwrap_or(16);
        writeln!(
            f,
            "{}  {:>11}  {:>16}  {:>16}  {:>16}  {:>13}",
            pad(param, width),
            "status",
            "RMS e mrad",
            "τc share %",
            "PD RMS e mrad",
            "τc elim s"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{}  {:>11}  {:>16}  {:>16}  {:>16}  {:>13}",
                pad(&r.value, width),
                r.status,
                joints(&r.rms_e_rad, 1e3),
                joints(&r.tau_c_share, 100.0),
                joints(&r.pd_rms_e_rad, 1e3),
                joints(&r.tau_c_eliminated_from_s, 1.0),
            )?;
        }
        writeln!(f, "\nsweep table in {}", self.csv.display())?;
        if let Some(Ok(png)) = &self.heatmap {
            writeln!(f, "heat map in {}", png.display())?;
        }
        Ok(())
    }
}

fn max_over_joints(values: &[Option<f64>]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values
        .iter()
        .try_fold(f64::NEG_INFINITY, |m, v| v.map(|v| m.max(v)))
}

pub(super) fn row_of(
    point: &[(String, String)],
    folder: &Path,
    summary: &crate::report::Summary,
) -> SweepRow {
    let m = &summary.metrics;
    let th = summary.theorem.as_ref();
    let base = summary.baseline.as_ref().map(|b| &b.metrics);
    let n = m.len();
    let (param, value) = param_and_value(point);
    SweepRow {
        point: point.to_vec(),
        param,
        value,
        status: CellStatus::from(&summary.status),
        rows: summary.rows,
        rms_e_rad: m.iter().map(|j| j.rms_e_after_rad).collect(),
        tau_c_share: m.iter().map(|j| j.tau_c_share_after).collect(),
        tau_c_eliminated_from_s: m.iter().map(|j| j.tau_c_eliminated_from_s).collect(),
        hitting_time_s: m.iter().map(|j| j.hitting_time_s).collect(),
        condition_11_holds: (0..n)
            .map(|j| th.and_then(|t| t.get(j)).map(|t| t.condition_11_holds))
            .collect(),
        pd_rms_e_rad: (0..n)
            .map(|j| base.and_then(|b| b.get(j)).and_then(|b| b.rms_e_after_rad))
            .collect(),
        folder: folder.display().to_string(),
        error: String::new(),
    }
}

/// Writes `sweep.csv` into `out`: every joint's columns for the model's `dof` (from the rows
/// when the model cannot be read).
pub(super) fn write_rows(
    out: &mut OutputDir,
    grid_keys: &[String],
    rows: &[SweepRow],
    model_dof: Option<usize>,
) -> Result<PathBuf, WriteError> {
    let dof =
        model_dof.unwrap_or_else(|| rows.iter().map(|r| r.rms_e_rad.len()).max().unwrap_or(0));
    let grid = !grid_keys.is_empty();
    engine::write_csv(
        out,
        SWEEP_CSV,
        sweep_columns(grid_keys, dof),
        rows.iter().map(|row| row.cells(grid, dof)),
    )
}

/// Whether a `summary.json` value can be a number's: a number, `null`, or one of the strings
/// NaN and ±∞ are written as (`"NaN"`, `"inf"`, `"-inf"`).
fn numeric_value(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(_) | serde_json::Value::Null => true,
        serde_json::Value::String(s) => matches!(s.as_str(), "NaN" | "inf" | "-inf"),
        _ => false,
    }
}

/// The cells of one `summary.json` value: numbers at full precision, booleans as
/// `true`/`false`, strings as written (`"NaN"`), null and the rest empty.
fn long_cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => ryu::Buffer::new().format(x).to_string(),
            _ => n.to_string(),
        },
        serde_json::Value::Bool(b) => b.to_string(),
        serde_json::Value::String(s) => s.clone(),
        _ => String::new(),
    }
}

/// Writes `sweep_long.csv` into `out`: one row per point and joint, with the point's cells of
/// `sweep.csv` (`param`, `value`, the grid's keys, `status`), `joint` (1-based) and
/// `joint_name`, then every key of the point's `summary.json` `metrics[joint]` (the union over
/// the points, in the order first seen), `pd_` and the key for the PD-alone baseline's, the
/// Theorem 2.2 check's `condition_11_holds`, and `folder`. Read from each point's folder, so a
/// merge of shards writes what one machine writes; a point without a summary (failed,
/// skipped) has `dof` rows without metrics. A numeric cell without a value (a `null` of the
/// summary, a metric a point does not have) reads `NaN`; a boolean or text cell is empty.
pub(in crate::study) fn write_long(
    out: &mut OutputDir,
    grid_keys: &[String],
    rows: &[SweepRow],
    dof: usize,
) -> Result<PathBuf, WriteError> {
    use serde_json::Value;
    let summaries: Vec<Option<Value>> = rows
        .iter()
        .map(|row| {
            std::fs::read_to_string(Path::new(&row.folder).join("summary.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
        })
        .collect();
    let objects = |s: &Value, key: &str| -> Vec<serde_json::Map<String, Value>> {
        s.pointer(key)
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(|m| m.as_object().cloned()).collect())
            .unwrap_or_default()
    };
    let mut metric_keys: Vec<String> = Vec::new();
    let mut pd_keys: Vec<String> = Vec::new();
    for s in summaries.iter().flatten() {
        for (keys, pointer) in [
            (&mut metric_keys, "/metrics"),
            (&mut pd_keys, "/baseline/metrics"),
        ] {
            for m in objects(s, pointer) {
                for k in m.keys() {
                    if !keys.contains(k) {
                        keys.push(k.clone());
                    }
                }
            }
        }
    }
    // A key whose every value is a number's (or null) is a numeric column: where it has no
    // value its cell reads `NaN`, so that pandas and polars type it as a float; a boolean or
    // text key's missing cells stay empty.
    let numeric = |key: &str, pointer: &str| {
        summaries.iter().flatten().all(|s| {
            objects(s, pointer)
                .iter()
                .all(|m| m.get(key).is_none_or(numeric_value))
        })
    };
    let metric_numeric: Vec<bool> = metric_keys.iter().map(|k| numeric(k, "/metrics")).collect();
    let pd_numeric: Vec<bool> = pd_keys
        .iter()
        .map(|k| numeric(k, "/baseline/metrics"))
        .collect();
    let mut header: Vec<String> = vec!["param".into(), "value".into()];
    header.extend(grid_keys.iter().cloned());
    header.extend(["status", "joint", "joint_name"].map(String::from));
    header.extend(metric_keys.iter().cloned());
    header.extend(pd_keys.iter().map(|k| format!("pd_{k}")));
    header.extend(["condition_11_holds", "folder"].map(String::from));
    let mut records = Vec::new();
    for (row, summary) in rows.iter().zip(&summaries) {
        let metrics = summary
            .as_ref()
            .map(|s| objects(s, "/metrics"))
            .unwrap_or_default();
        let pd = summary
            .as_ref()
            .map(|s| objects(s, "/baseline/metrics"))
            .unwrap_or_default();
        let theorem = summary
            .as_ref()
            .map(|s| objects(s, "/theorem"))
            .unwrap_or_default();
        let names: Vec<String> = summary
            .as_ref()
            .and_then(|s| s.get("joints"))
            .and_then(Value::as_array)
            .map(|a| a.iter().map(long_cell).collect())
            .unwrap_or_default();
        for j in 0..dof.max(metrics.len()) {
            let mut cells = vec![row.param.clone(), row.value.clone()];
            if !grid_keys.is_empty() {
                cells.extend(row.point.iter().map(|(_, v)| v.clone()));
            }
            cells.push(row.status.name().to_string());
            cells.push((j + 1).to_string());
            cells.push(names.get(j).cloned().unwrap_or_default());
            let of = |list: &[serde_json::Map<String, Value>], k: &str, number: bool| match list
                .get(j)
                .and_then(|m| m.get(k))
            {
                Some(Value::Null) | None if number => engine::NO_VALUE.to_string(),
                Some(v) => long_cell(v),
                None => String::new(),
            };
            cells.extend(
                metric_keys
                    .iter()
                    .zip(&metric_numeric)
                    .map(|(k, &n)| of(&metrics, k, n)),
            );
            cells.extend(pd_keys.iter().zip(&pd_numeric).map(|(k, &n)| of(&pd, k, n)));
            cells.push(of(&theorem, "condition_11_holds", false));
            cells.push(row.folder.clone());
            records.push(cells);
        }
    }
    engine::write_csv(out, SWEEP_LONG_CSV, header, records)
}
