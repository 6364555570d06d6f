//! `smfel compare --levels`: a level changes the engine or the signal as its map documents
//! (replayed from a cell's data), the map's values reach `robustness.csv` and the cell's
//! summary, a sharded study merged is byte for byte the whole one, and a divergence induced
//! by a huge level counts as a failure in the leaderboard.

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use smfel::compare::{self, CompareOptions, LevelOptions, Study};
use smfel::config::{Config, ControllerKind, PerJoint};
use smfel::experiment::PlantKind;

fn read(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// The CLI's small study: pd and smc, torque_response and disturbance, 3 levels, seed 1, 2 s.
fn small_study(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "compare",
        "models/two_link.xml",
        "--levels",
        "3",
        "--controllers",
        "pd,smc",
        "--scenarios",
        "torque_response,disturbance",
        "--seeds",
        "1",
        "--duration",
        "2",
        "--force",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    common::run(&args)
}

#[test]
fn a_level_sets_its_documented_magnitude_and_the_engine_applies_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lv");
    let o = small_study(&out, &["--keep-cells", "--keep-trajectories"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (h, rows) = read(&out.join("robustness.csv"));
    let (crit, level, sign, mag, ctrl, joint) = (
        col(&h, "criterion"),
        col(&h, "level"),
        col(&h, "sign"),
        col(&h, "magnitude"),
        col(&h, "controller"),
        col(&h, "joint"),
    );
    // The maps: torque_response 1 → 2.0 (+) and 0.1 (−), disturbance 0 → ±40 N m, level i of
    // 3 at the fraction i / 2 of the range.
    let mut seen: Vec<(String, String, String, String)> = rows
        .iter()
        .filter(|r| r[ctrl] == "pd" && r[joint] == "1")
        .map(|r| {
            (
                r[crit].clone(),
                r[level].clone(),
                r[sign].clone(),
                r[mag].clone(),
            )
        })
        .collect();
    seen.sort();
    let want = [
        ("disturbance", "0", "", "0.0"),
        ("disturbance", "1", "+", "20.0"),
        ("disturbance", "1", "-", "-20.0"),
        ("disturbance", "2", "+", "40.0"),
        ("disturbance", "2", "-", "-40.0"),
        ("torque_response", "0", "", "1.0"),
        ("torque_response", "1", "+", "1.5"),
        ("torque_response", "1", "-", "0.55"),
        ("torque_response", "2", "+", "2.0"),
        ("torque_response", "2", "-", "0.1"),
    ];
    let want: Vec<(String, String, String, String)> = want
        .iter()
        .map(|w| (w.0.into(), w.1.into(), w.2.into(), w.3.into()))
        .collect();
    assert_eq!(seen, want);
    // 2 controllers × (5 + 5) points × 1 seed × 2 joints.
    assert_eq!(rows.len(), 40);
    // The cell of torque_response at level 2, sign −: its summary echoes the factor 0.1, and
    // every logged applied torque is 0.1 × the PD's command (τc + τn).
    let cell = out.join("cells/torque_response_2-__pd__seed1");
    let summary = common::summary(&cell);
    assert_eq!(
        summary["config"]["scenario"]["torque_response"]["factor"],
        serde_json::json!(0.1)
    );
    let (th, traj) = common::read_csv(&cell.join("trajectory.csv"));
    // --keep-trajectories: every step of the 2 s (without it, every 10th).
    assert_eq!(traj.len(), 2000);
    for j in 1..=2 {
        let (c, n, t) = (
            th.iter().position(|x| *x == format!("tau_c{j}")).unwrap(),
            th.iter().position(|x| *x == format!("tau_n{j}")).unwrap(),
            th.iter().position(|x| *x == format!("tau{j}")).unwrap(),
        );
        for r in &traj {
            let want = 0.1 * (r[c] + r[n]);
            assert!(
                (r[t] - want).abs() <= 1e-9 * want.abs().max(1.0),
                "joint {j}: tau {} vs 0.1 x command {want}",
                r[t]
            );
        }
    }
    // The disturbance at level 1, sign −: −20 N m from half the run on, in the summary.
    let d = common::summary(&out.join("cells/disturbance_1-__smc__seed1"));
    let table = &d["config"]["scenario"]["disturbance"];
    assert_eq!(table["torque_nm"], serde_json::json!(-20.0));
    assert_eq!(table["start_s"], serde_json::json!(1.0));
    // Without --keep-cells no cell writes a trajectory.
    let lean = dir.path().join("lean");
    let o = small_study(&lean, &[]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(lean
        .join("cells/torque_response_2-__pd__seed1/summary.json")
        .is_file());
    assert!(!lean
        .join("cells/torque_response_2-__pd__seed1/trajectory.csv")
        .exists());
    for f in [
        "robustness.csv",
        "leaderboard.csv",
        "leaderboard.md",
        "robustness_curves.png",
    ] {
        assert!(lean.join(f).is_file(), "{f}");
    }
}

#[test]
fn shards_merged_are_byte_for_byte_the_whole_study() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lv");
    let o = small_study(&out, &[]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let files = [
        "robustness.csv",
        "leaderboard.csv",
        "leaderboard.md",
        "robustness_curves.png",
    ];
    let whole: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let o = small_study(&out, &["--shard", &shard]);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    // A shard's run retired the whole study's table (its cells were rerun).
    assert!(!out.join("robustness.csv").exists());
    let shards: Vec<String> = (1..=3)
        .map(|k| out.join(format!("shard-{k}-of-3")).display().to_string())
        .collect();
    // Two of three shards are refused, naming the missing one.
    let o = common::run(&[
        "compare",
        "--merge",
        &shards[0],
        &shards[2],
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        common::stderr(&o).contains("missing 2/3"),
        "{}",
        common::stderr(&o)
    );
    let mut args = vec!["compare", "--merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", out.to_str().unwrap(), "--force"]);
    let o = common::run(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    for (f, bytes) in files.iter().zip(&whole) {
        assert!(
            std::fs::read(out.join(f)).unwrap() == *bytes,
            "{f} differs from the whole study's"
        );
    }
    // A shard written by an older smfel, which left a cell without a value empty where this
    // one writes NaN: the merge reads it alike and writes NaN, the whole study's bytes.
    let old = out.join("shard-1-of-3/robustness.csv");
    let mut reader = csv::Reader::from_path(&old).unwrap();
    let header = reader.headers().unwrap().clone();
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let mut writer = csv::Writer::from_path(&old).unwrap();
    writer.write_record(&header).unwrap();
    let mut emptied = 0;
    for r in &records {
        let cells: Vec<&str> = r
            .iter()
            .map(|c| {
                if c == "NaN" {
                    emptied += 1;
                    ""
                } else {
                    c
                }
            })
            .collect();
        writer.write_record(cells).unwrap();
    }
    writer.flush().unwrap();
    assert!(emptied > 0, "the shard has cells without a value");
    let o = common::run(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    for (f, bytes) in files.iter().zip(&whole) {
        assert!(
            std::fs::read(out.join(f)).unwrap() == *bytes,
            "{f} differs from the whole study's after merging an old shard"
        );
    }
}

#[test]
fn a_divergence_from_a_huge_level_is_a_failure_in_the_leaderboard() {
    let dir = tempfile::tempdir().unwrap();
    let model = common::model();
    let (config, _) = Config::load_for_model(&model, None, &["sim.duration_s=1.5".into()]).unwrap();
    let (mut scenarios, points) = compare::level_study(
        &model,
        &config,
        &["disturbance".into(), "torque_response".into()],
        3,
    )
    .unwrap();
    // The top level with sign + made huge: 1e5 N m from 1.2 s on throws the arm beyond
    // sim.max_abs_dq_rad_s.
    let top = points
        .iter()
        .position(|p| p.criterion == "disturbance" && p.level == 2 && p.sign == "+")
        .unwrap();
    let d = scenarios[top].scenario.disturbance.as_mut().unwrap();
    d.torque_nm = PerJoint::All(1e5);
    // After the transient (1 s), so that the diverged cell has an RMS e of its own.
    d.start_s = 1.2;
    let opts = CompareOptions {
        model: model.clone(),
        config: None,
        sets: vec!["sim.duration_s=1.5".into()],
        study: Study {
            controllers: vec![ControllerKind::Pd, ControllerKind::Smc],
            scenarios,
            seeds: vec![1],
            sets: Vec::new(),
        },
        out_dir: dir.path().join("lv"),
        force: false,
        plant: PlantKind::Mujoco,
        cell_plots: false,
        // Every completed cell is within 10 rad: only the diverged ones can fail.
        threshold_rad: 10.0,
        settle_band_rad: compare::DEFAULT_SETTLE_BAND_RAD,
    };
    let levels = LevelOptions {
        points,
        shard: None,
        keep_cells: false,
    };
    let report =
        compare::compare_levels(&opts, &levels, None, &AtomicBool::new(false), &|| {}).unwrap();
    let diverged: Vec<&compare::Cell> = report.cells.iter().filter(|c| c.diverged()).collect();
    assert_eq!(
        diverged.len(),
        2,
        "both controllers diverge at the huge level"
    );
    assert!(diverged.iter().all(|c| c.scenario == "disturbance@2+"));
    // Its RMS over the steps it ran is within the threshold, yet it fails.
    assert!(diverged
        .iter()
        .all(|c| c.max_rms_e().is_some_and(|e| e < 10.0)));
    let (h, rows) = read(&opts.out_dir.join("leaderboard.csv"));
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let f = |name: &str| r[col(&h, name)].parse::<f64>().unwrap();
        // disturbance: 5 points, 1 diverged; torque_response: all 5 succeed.
        assert_eq!(f("success_disturbance"), 0.8, "{r:?}");
        assert_eq!(f("success_torque_response"), 1.0, "{r:?}");
        assert_eq!(f("score"), 0.9);
        assert_eq!(f("failure_rate"), 0.1);
        assert_eq!(f("diverged"), 1.0);
        // The worst case is over the cells that completed: the diverged one is not in it.
        let (rh, robust) = read(&opts.out_dir.join("robustness.csv"));
        let worst = robust
            .iter()
            .filter(|x| x[col(&rh, "controller")] == r[col(&h, "controller")])
            .filter(|x| x[col(&rh, "status")] == "completed")
            .map(|x| x[col(&rh, "rms_e_rad")].parse::<f64>().unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(f("worst_rms_e_rad"), worst);
    }
    let md = std::fs::read_to_string(opts.out_dir.join("leaderboard.md")).unwrap();
    assert!(md.contains("| 1/10 |"), "{md}");
}

#[test]
fn a_preset_is_a_controller_of_its_own_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let o = common::run(&[
        "compare",
        "models/two_link.xml",
        "--controllers",
        "smfel,smfel+robust",
        "--scenarios",
        "nominal",
        "--seeds",
        "1",
        "--duration",
        "1.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (h, rows) = read(&out.join("compare.csv"));
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r[col(&h, "controller")].as_str())
        .collect();
    assert_eq!(names, ["smfel", "smfel", "smfel+robust", "smfel+robust"]);
    // The preset's cell runs smfel with configs/robust.toml layered; the plain one does not.
    let robust = common::summary(&out.join("cells/nominal__smfel+robust__seed1"));
    assert_eq!(robust["config"]["sim"]["controller"], "smfel");
    assert_eq!(robust["config"]["nn"]["hidden"], 200);
    assert_eq!(
        robust["config"]["nn"]["robust"]["sigma"],
        serde_json::json!(10.0)
    );
    assert_eq!(robust["config"]["nn"]["robust"]["leak_bias"], true);
    let plain = common::summary(&out.join("cells/nominal__smfel__seed1"));
    assert_eq!(plain["config"]["nn"]["hidden"], 5);
    let table = std::fs::read_to_string(out.join("compare_table.md")).unwrap();
    assert!(table.contains("| smfel+robust |"), "{table}");
    // An unknown preset or base is refused, naming it.
    for (bad, needle) in [
        ("smfel+nope", "no preset file nope.toml"),
        ("nope+robust", "`nope` is not a registered controller"),
    ] {
        let o = common::run(&[
            "compare",
            "--controllers",
            bad,
            "--out",
            dir.path().join("bad").to_str().unwrap(),
        ]);
        common::assert_clean_error(&o, 2, &[needle]);
    }
}
