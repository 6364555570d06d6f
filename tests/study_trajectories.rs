//! A study's cells log their trajectories every 10 ms by default (issue 22): `sweep` points
//! and `compare` cells write one `trajectory.csv` row per 10 control steps of 1 ms, their
//! `summary.json` records `log.every = 10`, `--keep-trajectories` keeps every step, a
//! `log.every` or `log.trajectory` the user gave wins, and the tables and metrics, computed
//! from every step, are the same bit for bit whatever the log keeps.

mod common;

use std::path::Path;

/// 0.5 s at the paper arm's 1 ms control period.
const STEPS: usize = 500;

fn compare(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "compare",
        "--controllers",
        "pd,smfel",
        "--scenarios",
        "nominal,payload",
        "--seeds",
        "1",
        "--duration",
        "0.5",
        "--no-report",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let got = common::run(&args);
    assert!(got.status.success(), "{}", common::stderr(&got));
}

fn sweep(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "25,300",
        "--duration",
        "0.5",
        "--no-report",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let got = common::run(&args);
    assert!(got.status.success(), "{}", common::stderr(&got));
}

/// The rows of a cell's trajectory.csv and the `log.every` its summary records (1 when absent:
/// the summary leaves out the default).
fn logged(cell: &Path) -> (usize, u64) {
    let (_, rows) = common::read_csv(&cell.join("trajectory.csv"));
    let every = common::summary(cell)["config"]["log"]
        .get("every")
        .map_or(1, |v| v.as_u64().expect("log.every is a number"));
    (rows.len(), every)
}

/// A table's text with its `folder` column (which names where each cell ran) removed.
fn without_folder(path: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let folder = header.iter().position(|h| h == "folder").unwrap();
    let mut rows = vec![header];
    rows.extend(
        r.records()
            .map(|rec| rec.unwrap().iter().map(String::from).collect()),
    );
    for row in &mut rows {
        row.remove(folder);
    }
    rows
}

const CELLS: [&str; 4] = [
    "nominal__pd__seed1",
    "nominal__smfel__seed1",
    "payload__pd__seed1",
    "payload__smfel__seed1",
];

#[test]
fn compare_cells_are_decimated_by_default_and_their_metrics_are_those_of_every_step() {
    let dir = tempfile::tempdir().unwrap();
    let (lean, full) = (dir.path().join("lean"), dir.path().join("full"));
    compare(&lean, &[]);
    compare(&full, &["--keep-trajectories"]);
    for cell in CELLS {
        let (l, f) = (lean.join("cells").join(cell), full.join("cells").join(cell));
        assert_eq!(logged(&l), (STEPS / 10, 10), "{cell}");
        assert_eq!(logged(&f), (STEPS, 1), "{cell}");
        // The decimated rows are the full log's steps 0, 10, 20, …, byte for byte.
        let lines = |p: &Path| {
            std::fs::read_to_string(p.join("trajectory.csv"))
                .unwrap()
                .lines()
                .map(String::from)
                .collect::<Vec<_>>()
        };
        let (ll, fl) = (lines(&l), lines(&f));
        assert_eq!(ll[0], fl[0], "{cell}: the header");
        let every_tenth: Vec<&String> = fl[1..].iter().step_by(10).collect();
        assert_eq!(ll[1..].iter().collect::<Vec<_>>(), every_tenth, "{cell}");
        // The summary's metrics, claims and status: the same bit for bit (JSON numbers are
        // read back correctly rounded).
        let (sl, sf) = (common::summary(&l), common::summary(&f));
        for key in ["metrics", "claims", "status", "rows", "theorem"] {
            assert_eq!(sl.get(key), sf.get(key), "{cell}: summary.json `{key}`");
        }
    }
    for table in ["compare.csv", "compare_summary.csv"] {
        let read = |d: &Path| {
            if table == "compare.csv" {
                without_folder(&d.join(table))
            } else {
                vec![vec![std::fs::read_to_string(d.join(table)).unwrap()]]
            }
        };
        assert_eq!(read(&lean), read(&full), "{table}");
    }
    assert_eq!(
        std::fs::read(lean.join("compare_table.md")).unwrap(),
        std::fs::read(full.join("compare_table.md")).unwrap()
    );
}

#[test]
fn a_log_choice_of_the_user_wins_over_the_study_default() {
    let dir = tempfile::tempdir().unwrap();
    let cell = |out: &Path| out.join("cells").join(CELLS[1]);
    // --log-every, --set log.every (even 1) and a --config file's [log] every.
    let every4 = dir.path().join("every4");
    compare(&every4, &["--log-every", "4"]);
    assert_eq!(logged(&cell(&every4)), (STEPS / 4, 4));
    let every1 = dir.path().join("every1");
    compare(&every1, &["--set", "log.every=1"]);
    assert_eq!(logged(&cell(&every1)), (STEPS, 1));
    let file = dir.path().join("log.toml");
    std::fs::write(&file, "[log]\nevery = 2\n").unwrap();
    let every2 = dir.path().join("every2");
    compare(&every2, &["--config", file.to_str().unwrap()]);
    assert_eq!(logged(&cell(&every2)), (STEPS / 2, 2));
    // log.trajectory given: the study leaves log.every alone (here no file is written).
    let none = dir.path().join("none");
    compare(&none, &["--log-format", "none"]);
    assert!(!cell(&none).join("trajectory.csv").exists());
    assert!(common::summary(&cell(&none))["config"]["log"]
        .get("every")
        .is_none());
    // --keep-trajectories is --log-every 1: both at once are refused.
    let both = common::run(&[
        "compare",
        "--keep-trajectories",
        "--log-every",
        "2",
        "--out",
        dir.path().join("both").to_str().unwrap(),
    ]);
    assert_eq!(both.status.code(), Some(2), "{}", common::stderr(&both));
    assert!(common::stderr(&both).contains("--keep-trajectories"));
    // A level study writes no trajectory without --keep-cells: the flag alone is refused.
    let levels = common::run(&[
        "compare",
        "--levels",
        "2",
        "--keep-trajectories",
        "--out",
        dir.path().join("levels").to_str().unwrap(),
    ]);
    common::assert_clean_error(&levels, 2, &["--keep-trajectories", "--keep-cells"]);
}

#[test]
fn sweep_points_are_decimated_by_default_and_their_tables_are_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let (lean, full) = (dir.path().join("lean"), dir.path().join("full"));
    sweep(&lean, &[]);
    sweep(&full, &["--keep-trajectories"]);
    for point in ["nn.alpha=25", "nn.alpha=300"] {
        assert_eq!(logged(&lean.join(point)), (STEPS / 10, 10), "{point}");
        assert_eq!(logged(&full.join(point)), (STEPS, 1), "{point}");
        let (sl, sf) = (
            common::summary(&lean.join(point)),
            common::summary(&full.join(point)),
        );
        for key in ["metrics", "claims", "baseline", "status"] {
            assert_eq!(sl.get(key), sf.get(key), "{point}: summary.json `{key}`");
        }
    }
    for table in ["sweep.csv", "sweep_long.csv"] {
        assert_eq!(
            without_folder(&lean.join(table)),
            without_folder(&full.join(table)),
            "{table}"
        );
    }
    // Sweeping log.every itself is the user's choice.
    let swept = dir.path().join("swept");
    let got = common::run(&[
        "sweep",
        "--param",
        "log.every",
        "--values",
        "1,5",
        "--duration",
        "0.5",
        "--no-baseline",
        "--no-report",
        "--out",
        swept.to_str().unwrap(),
    ]);
    assert!(got.status.success(), "{}", common::stderr(&got));
    assert_eq!(logged(&swept.join("log.every=1")), (STEPS, 1));
    assert_eq!(logged(&swept.join("log.every=5")), (STEPS / 5, 5));
}
