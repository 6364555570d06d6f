//! Performance and scale without timing: decimated and binary logs hold exactly the full log's
//! numbers, figures kept in memory equal figures read back from the CSV, the idle constraint
//! solver's removal changes no byte, a shared PD baseline equals each run's own, shards merge
//! into the single-machine table byte for byte, random search repeats per seed, and bad flags
//! get one clear error.

mod common;

use std::path::Path;
use std::process::Output;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use smfel::config::Config;
use smfel::experiment::{AnyPlant, PlantKind, Setup};
use smfel::log::{CsvLog, Every, LogFile};
use smfel::plant::{MujocoPlant, Plant};
use smfel::plot::{PlotData, PlotRecorder};
use smfel::sim;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(out));
}

fn in_dir(dir: &Path, args: &[&str]) -> Output {
    common::smfel()
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn log_every_keeps_every_nth_row_and_the_metrics_of_every_step() {
    let dir = tempfile::tempdir().unwrap();
    let (full, every) = (dir.path().join("full"), dir.path().join("every"));
    ok(&common::run(&[
        "run",
        "--duration",
        "2",
        "--no-plots",
        "--out",
        full.to_str().unwrap(),
    ]));
    ok(&common::run(&[
        "run",
        "--duration",
        "2",
        "--no-plots",
        "--log-every",
        "7",
        "--out",
        every.to_str().unwrap(),
    ]));
    let a = std::fs::read_to_string(full.join("trajectory.csv")).unwrap();
    let b = std::fs::read_to_string(every.join("trajectory.csv")).unwrap();
    let lines: Vec<&str> = a.lines().collect();
    let expected: Vec<&str> = std::iter::once(lines[0])
        .chain(lines[1..].iter().step_by(7).copied())
        .collect();
    assert_eq!(b.lines().collect::<Vec<_>>(), expected);
    assert_eq!(expected.len(), 1 + 2000usize.div_ceil(7));
    let (sa, sb) = (
        json(&full.join("summary.json")),
        json(&every.join("summary.json")),
    );
    for key in [
        "metrics",
        "claims",
        "baseline",
        "theorem",
        "rows",
        "final_weights",
    ] {
        assert_eq!(sa[key], sb[key], "{key}");
    }
    assert_eq!(sb["config"]["log"]["every"], 7);
}

#[cfg(feature = "arrow")]
#[test]
fn the_arrow_log_reads_back_the_csv_numbers_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let (csv_dir, arrow_dir) = (dir.path().join("csv"), dir.path().join("arrow"));
    // Long enough for several record batches and a partial last one; three joints.
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/three_link.xml");
    for (out, format) in [(&csv_dir, "csv"), (&arrow_dir, "arrow")] {
        ok(&common::run(&[
            "run",
            model.to_str().unwrap(),
            "--duration",
            "20",
            "--no-plots",
            "--no-baseline",
            "--log-format",
            format,
            "--out",
            out.to_str().unwrap(),
        ]));
    }
    assert!(!arrow_dir.join("trajectory.csv").exists());
    let (header, rows) = common::read_csv(&csv_dir.join("trajectory.csv"));
    let (names, columns) =
        smfel::log::binary::read_arrow(&arrow_dir.join("trajectory.arrow")).unwrap();
    assert_eq!(names, header);
    assert_eq!(rows.len(), 20_000);
    assert!(rows.len() > 2 * smfel::log::binary::ARROW_BATCH_ROWS);
    for (c, column) in columns.iter().enumerate() {
        assert_eq!(column.len(), rows.len());
        for (r, row) in rows.iter().enumerate() {
            assert_eq!(
                column[r].to_bits(),
                row[c].to_bits(),
                "{} row {r}",
                names[c]
            );
        }
    }
    let (a, b) = (
        json(&csv_dir.join("summary.json")),
        json(&arrow_dir.join("summary.json")),
    );
    assert_eq!(a["metrics"], b["metrics"]);
    let outputs = b["outputs"].as_array().unwrap();
    assert!(outputs
        .iter()
        .any(|o| o["file"] == "trajectory.arrow" && o["state"] == "written"));
}

#[test]
fn figures_kept_in_memory_are_the_curves_read_back_from_the_csv() {
    for (model, steps) in [("two_link", 4321u64), ("three_link", 1500)] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("models/{model}.xml"));
        let (config, _) = Config::load_for_model(&path, None, &[]).unwrap();
        let mut setup = Setup::new(&path, &config, PlantKind::Mujoco).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let csv_path = dir.path().join("t.csv");
        let dof = setup.robot.dof();
        let channels = smfel::control::Controller::channels(&setup.controller);
        let mut csv = CsvLog::create(&csv_path, dof, channels).unwrap();
        let mut recorder = PlotRecorder::new(dof, steps, channels);
        let mut params = setup.params.clone();
        params.steps = steps;
        sim::run(
            &mut setup.plant,
            &mut setup.controller,
            &setup.bound.reference,
            &mut (),
            &params,
            &mut (&mut csv, &mut recorder),
            &AtomicBool::new(false),
        )
        .unwrap();
        csv.finish().unwrap();
        let from_csv = PlotData::from_csv(&csv_path, dof).unwrap();
        assert_eq!(recorder.finish(), from_csv, "{model}");
    }
}

/// The CSV of `steps` steps of `model`'s default run on `plant`.
fn log_bytes(model: &Path, plant: Option<AnyPlant>, steps: u64) -> Vec<u8> {
    let (config, _) = Config::load_for_model(model, None, &[]).unwrap();
    let mut setup = Setup::new(model, &config, PlantKind::Mujoco).unwrap();
    if let Some(mut p) = plant {
        let dof = setup.robot.dof();
        p.reset(setup.bound.reference.start().as_slice(), &vec![0.0; dof]);
        setup.plant = p;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let channels = smfel::control::Controller::channels(&setup.controller);
    let mut csv = CsvLog::create(&path, setup.robot.dof(), channels).unwrap();
    let mut params = setup.params.clone();
    params.steps = steps;
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut (),
        &params,
        &mut csv,
        &AtomicBool::new(false),
    )
    .unwrap();
    csv.finish().unwrap();
    std::fs::read(&path).unwrap()
}

#[test]
fn skipping_the_idle_constraint_solver_changes_no_byte_of_the_log() {
    for name in ["two_link", "three_link", "puma560"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("models/{name}.xml"));
        let mut model = smfel::mujoco::Model::from_xml(&path).unwrap();
        // The shipped arms have no constraint, so a run skips the solver.
        assert!(!model.may_have_constraints(), "{name}");
        assert!(smfel::experiment::skip_idle_solver(&mut model));
        assert!(model.disabled(smfel::mujoco::DisableFlag::Constraint));
        // The same run on the model as loaded, solver on.
        let full = Arc::new(smfel::mujoco::Model::from_xml(&path).unwrap());
        assert!(!full.disabled(smfel::mujoco::DisableFlag::Constraint));
        let robot = Arc::new(smfel::robot::Robot::from_model(&full).unwrap());
        let plant = AnyPlant::Mujoco(MujocoPlant::new(full, robot).unwrap());
        let with_solver = log_bytes(&path, Some(plant), 3000);
        let skipped = log_bytes(&path, None, 3000);
        assert!(with_solver.len() > 100_000);
        assert!(with_solver == skipped, "{name}: the logs differ");
    }
    // A model with a joint limit keeps its solver.
    let dir = tempfile::tempdir().unwrap();
    let limited = common::variant(
        dir.path(),
        "limited.xml",
        r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#,
        r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0" limited="true" range="-3 3"/>"#,
    );
    let mut model = smfel::mujoco::Model::from_xml(&limited).unwrap();
    assert!(model.may_have_constraints());
    assert!(!smfel::experiment::skip_idle_solver(&mut model));
    assert!(!model.disabled(smfel::mujoco::DisableFlag::Constraint));
}

#[test]
fn a_decimated_log_wraps_any_observer() {
    let path = common::model();
    let (config, _) = Config::load_for_model(&path, None, &[]).unwrap();
    let mut setup = Setup::new(&path, &config, PlantKind::Mujoco).unwrap();
    struct Count(Vec<u64>);
    impl sim::Observer for Count {
        fn observe(&mut self, step: &sim::Step<'_>) -> Result<(), sim::WriteError> {
            self.0.push(step.k);
            Ok(())
        }
    }
    let mut seen = Every::new(Count(Vec::new()), 4);
    let mut params = setup.params.clone();
    params.steps = 10;
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut (),
        &params,
        &mut seen,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(seen.inner.0, [0, 4, 8]);
}

#[test]
fn a_baseline_shared_by_a_sweep_equals_each_runs_own() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    ok(&common::run(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "100,300",
        "--param",
        "sim.controller",
        "--values",
        "smfel,integrator",
        "--duration",
        "1.5",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (_, rows) = common::sweep_table(&out);
    assert_eq!(rows.len(), 4);
    for (alpha, controller) in [("100", "smfel"), ("300", "integrator")] {
        let own = dir.path().join(format!("own-{alpha}-{controller}"));
        ok(&common::run(&[
            "run",
            "--set",
            &format!("nn.alpha={alpha}"),
            "--set",
            &format!("sim.controller=\"{controller}\""),
            "--duration",
            "1.5",
            "--no-plots",
            "--out",
            own.to_str().unwrap(),
        ]));
        let point = out.join(format!("nn.alpha={alpha},sim.controller=_{controller}_"));
        let point = if point.exists() {
            point
        } else {
            out.join(format!("nn.alpha={alpha},sim.controller={controller}"))
        };
        let (shared, run) = (
            json(&point.join("summary.json")),
            json(&own.join("summary.json")),
        );
        assert!(shared["baseline"]["metrics"].is_array(), "{shared}");
        assert_eq!(shared["baseline"], run["baseline"]);
        assert_eq!(shared["claims"], run["claims"]);
        assert_eq!(shared["metrics"], run["metrics"]);
    }
}

fn sweep_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "100,300,1000",
        "--seeds",
        "1..2",
        "--duration",
        "0.6",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    args
}

#[test]
fn four_shards_merge_into_the_single_machine_table_byte_for_byte() {
    let model = common::model();
    let model = model.to_str().unwrap();
    let (one, many) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut whole = sweep_args("study", &[]);
    whole.insert(1, model);
    ok(&in_dir(one.path(), &whole));
    for k in 1..=4 {
        let shard = format!("{k}/4");
        let mut args = sweep_args("study", &["--shard", &shard]);
        args.insert(1, model);
        ok(&in_dir(many.path(), &args));
        let table = many.path().join(format!("study/shard-{k}-of-4/sweep.csv"));
        // 6 points: shards 1 and 2 have two, 3 and 4 one.
        let rows = std::fs::read_to_string(&table).unwrap().lines().count() - 1;
        assert_eq!(rows, if k <= 2 { 2 } else { 1 }, "shard {k}");
    }
    assert!(!many.path().join("study/sweep.csv").exists());
    let shards: Vec<String> = [3, 1, 4, 2]
        .iter()
        .map(|k| format!("study/shard-{k}-of-4"))
        .collect();
    let mut merge = vec!["sweep", "merge"];
    merge.extend(shards.iter().map(String::as_str));
    merge.extend(["--out", "study"]);
    let merged = in_dir(many.path(), &merge);
    ok(&merged);
    for table in ["study/sweep.csv", "study/sweep_long.csv"] {
        let a = std::fs::read(one.path().join(table)).unwrap();
        let b = std::fs::read(many.path().join(table)).unwrap();
        assert_eq!(
            String::from_utf8_lossy(&a),
            String::from_utf8_lossy(&b),
            "{table}"
        );
    }
    // A shard written by an older smfel, with empty cells where this one writes NaN (0.6 s is
    // shorter than the transient: no RMS e after it): merged, read alike (the printed table is
    // the same), its rows kept as written, the long table rewritten from the points' summaries.
    let old = many.path().join("study/shard-2-of-4/sweep.csv");
    let text = std::fs::read_to_string(&old).unwrap();
    let emptied = text.replace(",NaN", ",");
    assert_ne!(text, emptied, "the shard has cells without a value");
    std::fs::write(&old, &emptied).unwrap();
    let mut again = merge.clone();
    again.push("--force");
    let remerged = in_dir(many.path(), &again);
    ok(&remerged);
    assert_eq!(
        String::from_utf8_lossy(&remerged.stdout),
        String::from_utf8_lossy(&merged.stdout)
    );
    let whole_long = std::fs::read(one.path().join("study/sweep_long.csv")).unwrap();
    assert!(std::fs::read(many.path().join("study/sweep_long.csv")).unwrap() == whole_long);
    let table = std::fs::read_to_string(many.path().join("study/sweep.csv")).unwrap();
    for line in emptied.lines().skip(1) {
        assert!(table.lines().any(|l| l == line), "{line}");
    }
    // A missing shard, or a shard of another sweep, is refused.
    let out = in_dir(
        many.path(),
        &[
            "sweep", "merge", &shards[0], &shards[1], "--out", "study", "--force",
        ],
    );
    common::assert_clean_error(&out, 2, &["2 of 4 shards", "missing"]);
    let mut other = vec![
        "sweep",
        model,
        "--param",
        "nn.alpha",
        "--values",
        "5",
        "--out",
        "study",
        "--shard",
        "1/4",
        "--duration",
        "0.2",
        "--force",
    ];
    ok(&in_dir(many.path(), &other));
    other.clear();
    let out = in_dir(many.path(), &merge);
    common::assert_clean_error(&out, 2, &["different sweeps"]);
}

#[test]
fn random_search_repeats_per_seed_and_stays_in_its_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let table = |seed: &str, name: &str| -> Vec<Vec<String>> {
        let out = dir.path().join(name);
        ok(&common::run(&[
            "sweep",
            "--random",
            "3",
            "--range",
            "nn.alpha=50.0:500.0",
            "--range",
            "nn.hidden=3:8",
            "--log-scale",
            "--random-seed",
            seed,
            "--seeds",
            "1,2",
            "--duration",
            "0.3",
            "--no-baseline",
            "--out",
            out.to_str().unwrap(),
        ]));
        let mut reader = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
        let header = reader.headers().unwrap().clone();
        let cols: Vec<usize> = ["nn.alpha", "nn.hidden", "nn.seed", "status"]
            .iter()
            .map(|k| header.iter().position(|h| h == *k).expect(k))
            .collect();
        reader
            .records()
            .map(|r| {
                let r = r.unwrap();
                cols.iter().map(|&c| r[c].to_string()).collect()
            })
            .collect()
    };
    let a = table("11", "a");
    assert_eq!(a, table("11", "b"));
    assert_ne!(a, table("12", "c"));
    assert_eq!(a.len(), 6, "3 random points × 2 seeds");
    for (i, row) in a.iter().enumerate() {
        let alpha: f64 = row[0].parse().unwrap();
        assert!((50.0..=500.0).contains(&alpha), "{alpha}");
        let hidden: u64 = row[1].parse().unwrap();
        assert!((3..=8).contains(&hidden), "{hidden}");
        assert_eq!(row[2], if i % 2 == 0 { "1" } else { "2" });
        assert_eq!(row[3], "completed");
    }
    // The two seeds of one random point share its values.
    assert_eq!(a[0][..2], a[1][..2]);
}

#[test]
fn bad_scale_flags_get_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let out = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["run", "--log-every", "0"], vec!["log.every", ">= 1"]),
        (vec!["run", "--log-every", "ten"], vec!["log.every"]),
        (
            vec!["run", "--log-format", "parquet"],
            vec!["log.trajectory", "parquet"],
        ),
        (
            vec!["sweep", "--range", "nn.alpha=1:2"],
            vec!["--range needs --random"],
        ),
        (
            vec!["sweep", "--random", "2", "--range", "nn.alpha=9:3"],
            vec!["--range", "LO must be below HI"],
        ),
        (
            vec!["sweep", "--random", "2", "--range", "nn.alpha=0:3:log"],
            vec!["--range", "LO > 0"],
        ),
        (
            vec!["sweep", "--random", "0", "--range", "nn.alpha=1:3"],
            vec!["--random 0"],
        ),
        (
            vec!["sweep", "--random", "2", "--range", "nn.alpha"],
            vec!["--range", "KEY=LO:HI"],
        ),
        (
            vec![
                "sweep",
                "--random",
                "2",
                "--range",
                "nn.alpha=1:3",
                "--param",
                "nn.alpha",
                "--values",
                "4",
            ],
            vec!["nn.alpha", "same key"],
        ),
        (
            vec![
                "sweep", "--param", "nn.alpha", "--values", "1", "--shard", "5/4",
            ],
            vec!["--shard", "K/N"],
        ),
        (
            vec![
                "sweep", "--param", "nn.alpha", "--values", "1", "--shard", "two",
            ],
            vec!["--shard"],
        ),
        (
            vec!["sweep", "merge", "/nonexistent/shard-1-of-2"],
            vec!["sweep_shard.json"],
        ),
        (vec!["bench", "--duration", "0"], vec!["--duration"]),
        (vec!["bench", "--reps", "0"], vec!["--reps"]),
    ];
    for (mut args, needles) in cases {
        if args[0] != "bench" && args[1] != "merge" {
            args.extend(["--out", out]);
        }
        let result = common::run(&args);
        common::assert_clean_error(&result, 2, &needles);
    }
    #[cfg(not(feature = "arrow"))]
    {
        let result = common::run(&["run", "--log-format", "arrow", "--out", out]);
        common::assert_clean_error(&result, 2, &["log.trajectory", "--features arrow"]);
    }
}

#[test]
fn under_sensor_noise_the_figures_kept_in_memory_show_the_true_state_like_the_csv() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let sets = [
        "scenario.sensor_noise.q_std_rad=0.02".to_string(),
        "scenario.sensor_noise.dq_std_rad_s=0.5".to_string(),
    ];
    let (config, _) = Config::load_for_model(&path, None, &sets).unwrap();
    let mut setup = Setup::new(&path, &config, PlantKind::Mujoco).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("t.csv");
    let dof = setup.robot.dof();
    let channels = smfel::control::Controller::channels(&setup.controller);
    let file = std::fs::File::create(&csv_path).unwrap();
    let mut csv = CsvLog::from_file_measured(file, &csv_path, dof, channels, true).unwrap();
    let steps = 2500;
    let mut recorder = PlotRecorder::new(dof, steps, channels);
    let mut params = setup.params.clone();
    params.steps = steps;
    let mut scenarios = std::mem::take(&mut setup.scenarios);
    sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut scenarios,
        &params,
        &mut (&mut csv, &mut recorder),
        &AtomicBool::new(false),
    )
    .unwrap();
    csv.finish().unwrap();
    // The CSV's q, e, de are the true ones; the recorder must draw the same.
    let from_csv = PlotData::from_csv(&csv_path, dof).unwrap();
    assert_eq!(recorder.finish(), from_csv);
}

#[test]
fn empty_shards_and_shards_of_failed_points_merge_into_the_single_machine_table() {
    let model = common::model();
    let model = model.to_str().unwrap();
    // Two points, one of which fails (its folder is taken by a file: its run cannot start
    // its outputs; a bad value would be refused before any point runs), over three shards:
    // shard 3 has no point, shard 2 only the failed one.
    let base = [
        "sweep",
        model,
        "--param",
        "nn.alpha",
        "--values",
        "100,200",
        "--duration",
        "0.2",
        "--out",
        "study",
    ];
    let (one, many) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for dir in [one.path(), many.path()] {
        std::fs::create_dir(dir.join("study")).unwrap();
        std::fs::write(dir.join("study/nn.alpha=200"), "in the way").unwrap();
    }
    let whole = in_dir(one.path(), &base);
    let err = common::stderr(&whole);
    assert_ne!(whole.status.code(), Some(0), "{err}");
    assert!(err.contains("1 of 2 points failed"), "{err}");
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard]);
        let out = in_dir(many.path(), &args);
        assert!(!common::stderr(&out).contains("panicked"));
    }
    let out = in_dir(
        many.path(),
        &[
            "sweep",
            "merge",
            "study/shard-1-of-3",
            "study/shard-2-of-3",
            "study/shard-3-of-3",
            "--out",
            "study",
        ],
    );
    ok(&out);
    let a = std::fs::read_to_string(one.path().join("study/sweep.csv")).unwrap();
    let b = std::fs::read_to_string(many.path().join("study/sweep.csv")).unwrap();
    assert_eq!(a, b);
}

#[test]
fn a_shard_with_a_key_without_values_or_an_interrupted_point_is_refused_not_merged() {
    // Issue 19, item 7: a sweep_shard.json whose axis lost its values made `sweep merge`
    // divide by zero (a panic, exit 101), and a shard table holding an interrupted row was
    // merged (exit 130, although the merge itself was not interrupted).
    let model = common::model();
    let model = model.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    for k in 1..=2 {
        let shard = format!("{k}/2");
        let mut args = sweep_args("study", &["--shard", &shard, "--no-baseline"]);
        args.insert(1, model);
        ok(&in_dir(dir.path(), &args));
    }
    let merge = [
        "sweep",
        "merge",
        "study/shard-1-of-2",
        "study/shard-2-of-2",
        "--out",
        "study",
        "--force",
    ];
    ok(&in_dir(dir.path(), &merge));

    let json = dir.path().join("study/shard-2-of-2/sweep_shard.json");
    let original = std::fs::read_to_string(&json).unwrap();
    let mut info: serde_json::Value = serde_json::from_str(&original).unwrap();
    info["axes"][0][1] = serde_json::json!([]);
    std::fs::write(&json, info.to_string()).unwrap();
    let out = in_dir(dir.path(), &merge);
    common::assert_clean_error(&out, 2, &["sweep_shard.json", "nn.alpha", "no values"]);
    std::fs::write(&json, &original).unwrap();

    let table = dir.path().join("study/shard-2-of-2/sweep.csv");
    let text = std::fs::read_to_string(&table).unwrap();
    assert!(text.contains(",completed,"), "{text}");
    std::fs::write(&table, text.replacen(",completed,", ",interrupted,", 1)).unwrap();
    let out = in_dir(dir.path(), &merge);
    common::assert_clean_error(&out, 2, &["interrupted", "rerun the shard"]);
}

#[test]
fn a_sweep_or_study_estimated_above_a_day_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    // 320 points of 1e5 s at 1 ms: about 58 h on two threads.
    let out = dir.path().join("sweep");
    let big = [
        "sweep",
        "--no-baseline",
        "--duration",
        "100000",
        "--param",
        "nn.alpha",
        "--values",
        "100,200,300,400,500,600,700,800",
        "--param",
        "nn.delta",
        "--values",
        "0.05,0.1,0.2,0.3",
        "--seeds",
        "1..10",
        "--out",
        out.to_str().unwrap(),
    ];
    let refused = common::run(&big);
    let err = common::stderr(&refused);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(
        err.contains("320 runs") && err.contains(" h ") && err.contains("--max-hours 24"),
        "the estimate and the flag are named: {err}"
    );
    assert!(!out.exists(), "nothing written");
    // The flag sets the limit both ways: a 2-point sweep of 2 s is refused under a nanohour.
    let small = dir.path().join("small");
    let refused = common::run(&[
        "sweep",
        "--duration",
        "2",
        "--param",
        "nn.alpha",
        "--values",
        "100,200",
        "--max-hours",
        "1e-9",
        "--out",
        small.to_str().unwrap(),
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(common::stderr(&refused).contains("--max-hours 0.000000001"));
    assert!(!small.exists());
    let study = dir.path().join("study");
    let refused = common::run(&[
        "compare",
        "--duration",
        "1000",
        "--seeds",
        "1..10",
        "--controllers",
        "pd",
        "--scenarios",
        "nominal",
        "--max-hours",
        "0.01",
        "--out",
        study.to_str().unwrap(),
    ]);
    let err = common::stderr(&refused);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(
        err.contains("study would take about")
            && err.contains("(10 runs, 1.000e7 control steps")
            && err.contains("--max-hours 0.01;"),
        "{err}"
    );
    assert!(!study.exists(), "nothing written");
    for bad in ["0", "-1", "NaN"] {
        let flag = format!("--max-hours={bad}");
        let refused = common::run(&["sweep", "--param", "nn.alpha", "--values", "1", &flag]);
        assert_eq!(refused.status.code(), Some(2), "{bad}");
        assert!(common::stderr(&refused).contains("--max-hours"), "{bad}");
    }
}
