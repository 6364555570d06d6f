//! `smfel compare`: it writes its tables and figures, one folder per cell, marks a diverged
//! cell and goes on, and an interrupted study keeps its finished cells and their table.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use smfel::compare::{self, CompareOptions, NamedScenario, Study};
use smfel::config::{Config, ControllerKind, ScenarioConfig};
use smfel::experiment::{self, PlantKind};

fn read(path: &std::path::Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut rows = vec![header];
    for rec in r.records() {
        rows.push(rec.unwrap().iter().map(String::from).collect());
    }
    rows
}

fn col(rows: &[Vec<String>], name: &str) -> usize {
    rows[0].iter().position(|h| h == name).unwrap()
}

#[test]
fn compare_writes_its_files_and_survives_a_diverged_cell() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("study.toml");
    // A disturbance of 1e5 N m throws the arm beyond sim.max_abs_dq_rad_s: every cell of that
    // scenario diverges.
    std::fs::write(
        &study,
        "controllers = [\"pd\", \"smfel\"]\nseeds = [1, 2]\nset = [\"sim.duration_s=1.5\"]\n\
         [[scenario]]\nname = \"nominal\"\n\
         [[scenario]]\nname = \"payload\"\n\
         [[scenario]]\nname = \"kick\"\ndisturbance = {torque_nm = 1e5, start_s = 1.2}\n",
    )
    .unwrap();
    let out_dir = dir.path().join("cmp");
    let out = common::run(&[
        "compare",
        "--study",
        study.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    assert!(
        stdout.contains("| controller | nominal | payload | kick |"),
        "{stdout}"
    );
    assert!(stdout.contains("DIVERGED 2/2"), "{stdout}");
    for f in compare::OUTPUTS {
        assert!(out_dir.join(f).is_file(), "{f}");
    }
    let long = read(&out_dir.join(compare::COMPARE_CSV));
    assert_eq!(long[0], compare::LONG_COLUMNS);
    // 2 controllers × 3 scenarios × 2 seeds × 2 joints.
    assert_eq!(long.len() - 1, 24);
    let (status, diverged, scenario) = (
        col(&long, "status"),
        col(&long, "diverged"),
        col(&long, "scenario"),
    );
    for row in &long[1..] {
        let kick = row[scenario] == "kick";
        assert_eq!(row[diverged], kick.to_string(), "{row:?}");
        assert_eq!(row[status], if kick { "diverged" } else { "completed" });
        let folder = std::path::Path::new(&row[col(&long, "folder")]);
        assert!(folder.join(experiment::SUMMARY_JSON).is_file(), "{row:?}");
        assert!(folder.join(experiment::TRAJECTORY_CSV).is_file(), "{row:?}");
        let rms: f64 = row[col(&long, "rms_e_rad")].parse().unwrap();
        let ise: f64 = row[col(&long, "ise_rad2_s")].parse().unwrap();
        if !kick {
            // ISE = Σ e² dt over the 0.5 s window and RMS² = Σ e² / n: ISE = RMS² · 0.5 s.
            assert!(
                (ise - rms * rms * 0.5).abs() < 1e-9 * ise.max(1e-12),
                "{row:?}"
            );
        }
    }
    let summary = read(&out_dir.join(compare::SUMMARY_CSV));
    assert_eq!(summary[0], compare::SUMMARY_COLUMNS);
    assert_eq!(summary.len() - 1, 6);
    let rel = col(&summary, "relative_rms");
    let best: Vec<&Vec<String>> = summary[1..]
        .iter()
        .filter(|r| r[0] == "nominal" && r[rel] == "1.0")
        .collect();
    assert_eq!(best.len(), 1, "one best controller of nominal: {summary:?}");
    let kick: Vec<&Vec<String>> = summary[1..].iter().filter(|r| r[0] == "kick").collect();
    for r in kick {
        assert_eq!(r[col(&summary, "diverged")], "2");
        assert_eq!(r[col(&summary, "success_rate")], "0.0");
    }
}

#[test]
fn an_interrupted_study_keeps_its_finished_cells_and_their_table() {
    let dir = tempfile::tempdir().unwrap();
    let model = common::model();
    let (config, _) = Config::load_for_model(&model, None, &[]).unwrap();
    let scenarios = vec![
        NamedScenario {
            name: "nominal".into(),
            scenario: ScenarioConfig::default(),
        },
        compare::scenarios_by_name(&model, &config, &["friction".into()])
            .unwrap()
            .remove(0),
    ];
    let opts = CompareOptions {
        model: model.clone(),
        config: None,
        sets: vec!["sim.duration_s=1.2".into()],
        study: Study {
            controllers: vec![ControllerKind::Pd, ControllerKind::Smc],
            scenarios,
            seeds: vec![1, 2, 3],
            sets: Vec::new(),
        },
        out_dir: dir.path().join("cmp"),
        force: false,
        plant: PlantKind::Mujoco,
        cell_plots: false,
        threshold_rad: compare::DEFAULT_THRESHOLD_RAD,
        settle_band_rad: compare::DEFAULT_SETTLE_BAND_RAD,
    };
    let stop = AtomicBool::new(false);
    // The signal comes as the first cell finishes.
    let report = compare::compare_with(&opts, &stop, &|| {}, &|run, stop, extra| {
        let summary = experiment::run(run, stop, extra).map(|r| r.summary);
        stop.store(true, Ordering::Relaxed);
        summary
    })
    .unwrap();
    assert!(report.interrupted);
    let done = report
        .cells
        .iter()
        .filter(|c| c.status == "completed")
        .count();
    let skipped = report
        .cells
        .iter()
        .filter(|c| c.status == "skipped")
        .count();
    assert!(done >= 1, "the first cell finished");
    assert!(skipped >= 1, "the later cells did not start");
    let long = read(&opts.out_dir.join(compare::COMPARE_CSV));
    // Every cell has its rows: two joints when it ran, one empty row when skipped.
    assert_eq!(long.len() - 1, 12 * 2 - skipped);
    let status = col(&long, "status");
    assert_eq!(
        long[1..]
            .iter()
            .filter(|r| r[status] == "completed")
            .count(),
        2 * done
    );
    assert!(opts.out_dir.join(compare::TABLE_MD).is_file());
    // A second study into the same folder is refused without --force.
    let again = compare::compare(&opts, &AtomicBool::new(false), &|| {});
    assert!(again.is_err());
}

/// A cell the plant cannot run (Coulomb friction on the analytic plant) refuses the whole
/// study before any cell runs (issue 19 item 4): on stderr, naming the cell, nothing written.
#[test]
fn a_cell_the_plant_cannot_run_refuses_the_study_before_any_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("cmp");
    let out = common::run(&[
        "compare",
        "--plant",
        "analytic",
        "--scenarios",
        "nominal,friction",
        "--controllers",
        "pd",
        "--seeds",
        "1",
        "--duration",
        "1.2",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    common::assert_clean_error(&out, 2, &["cell friction / pd / seed 1", "Coulomb"]);
    assert!(!out_dir.exists(), "nothing written");
}

#[test]
fn a_study_that_would_run_a_cell_twice_or_drop_a_scenario_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("cmp");
    let refused = |args: &[&str], needles: &[&str]| {
        let mut all = vec!["compare", "--out", out_dir.to_str().unwrap()];
        all.extend_from_slice(args);
        let out = common::run(&all);
        let err = common::stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
        }
        assert!(!out_dir.exists(), "nothing written for {args:?}");
    };
    refused(
        &["--controllers", "pd,pd"],
        &["controllers", "`pd` is given twice"],
    );
    refused(&["--seeds", "1,1"], &["seeds", "1 is given twice"]);
    refused(
        &["--set", "scenario.friction.damping=50"],
        &["[scenario.friction]", "--study"],
    );
    let study = dir.path().join("study.toml");
    std::fs::write(&study, "controllers = [\"pd\", \"nope\"]\n").unwrap();
    refused(
        &["--study", study.to_str().unwrap()],
        &["key `controllers[1]`", "nope"],
    );
    std::fs::write(&study, "seeds = [-1]\n").unwrap();
    refused(&["--study", study.to_str().unwrap()], &["key `seeds[0]`"]);
    std::fs::write(
        &study,
        "[[scenario]]\nname = \"a/b\"\n[[scenario]]\nname = \"a_b\"\n",
    )
    .unwrap();
    refused(
        &["--study", study.to_str().unwrap()],
        &["`a/b` and `a_b`", "same folder name"],
    );
}

#[test]
fn the_robust_variants_apply_to_the_smfel_cells_only_and_are_recorded_so() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("cmp");
    let out = common::run(&[
        "compare",
        "--config",
        "configs/robust.toml",
        "--controllers",
        "smfel,pd",
        "--scenarios",
        "nominal",
        "--seeds",
        "1",
        "--set",
        "sim.duration_s=0.3",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let cell = |c: &str| common::summary(&out_dir.join(format!("cells/nominal__{c}__seed1")));
    assert!(cell("smfel")["config"]["nn"]["robust"].is_object());
    assert!(cell("pd")["config"]["nn"].get("robust").is_none());
}
