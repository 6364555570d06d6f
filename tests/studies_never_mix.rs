//! Studies never start what they cannot finish, never hang, never mix (issue 19): every
//! point and cell checked before any runs, only regular files read, folders the table no
//! longer lists removed, shards fingerprinted.

mod common;

use std::path::Path;

const INPUT: i32 = 2;

fn model() -> String {
    common::model().to_str().unwrap().to_string()
}

/// `smfel sweep MODEL --duration 0.05 --no-baseline --out OUT ARGS...`.
fn sweep(model: &str, out: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec![
        "sweep",
        model,
        "--duration",
        "0.05",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    common::run(&all)
}

/// Issue 19 item 4: a point whose run could not start (a per-joint list of the wrong length,
/// a control period that is no multiple of the timestep, a payload that leaves the link no
/// mass, a model path the summary cannot record) is refused before the first point runs,
/// naming the value and the key, and nothing is written.
#[test]
fn every_point_is_checked_before_any_runs_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let cases: [(&str, &str, &[&str]); 3] = [
        ("pd.kp", "1000,[1,2,3]", &["[1,2,3]", "pd.kp", "3 values"]),
        (
            "sim.dt_s",
            "0.001,0.0003",
            &["0.0003", "sim.dt_s", "multiple"],
        ),
        (
            "scenario.payload.mass_kg",
            "0.1,-100",
            &["-100", "scenario.payload.mass_kg", "no mass"],
        ),
    ];
    for (param, values, needles) in cases {
        let got = sweep(&model(), &out, &["--param", param, "--values", values]);
        common::assert_clean_error(&got, INPUT, needles);
        assert!(!out.exists(), "{param}: nothing written before the refusal");
    }
    // A model path that is not UTF-8: every point would fail; none runs.
    use std::os::unix::ffi::OsStrExt;
    let odd = dir.path().join(std::ffi::OsStr::from_bytes(b"arm\xff.xml"));
    std::fs::copy(common::model(), &odd).unwrap();
    let got = common::smfel()
        .arg("sweep")
        .arg(&odd)
        .args(["--duration", "0.05", "--no-baseline", "--out"])
        .arg(&out)
        .args(["--param", "nn.alpha", "--values", "1,2"])
        .output()
        .unwrap();
    common::assert_clean_error(&got, INPUT, &["not valid UTF-8"]);
    assert!(!out.exists(), "non-UTF-8 model: nothing written");
}

/// Issue 19 item 4: `smfel compare` on a model without a preset (no `[pd]`) refuses the study
/// up front on stderr, naming the first cell and the key, instead of writing 49 failed rows.
#[test]
fn compare_refuses_a_cell_that_cannot_start_before_any_runs() {
    let dir = tempfile::tempdir().unwrap();
    let arm = dir.path().join("nopreset.xml");
    std::fs::write(&arm, common::TWO_LINK_XML).unwrap();
    let out = dir.path().join("cmp");
    let got = common::run(&[
        "compare",
        arm.to_str().unwrap(),
        "--duration",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::assert_clean_error(
        &got,
        INPUT,
        &["cell nominal / pd / seed 1", "`pd`", "preset"],
    );
    assert!(!out.exists(), "nothing written");
}

/// Runs `cmd` and waits at most 20 s for it (a hang is killed and fails the test).
fn within_20_s(mut cmd: std::process::Command) -> std::process::Output {
    use std::time::{Duration, Instant};
    let mut child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("smfel starts");
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} still running after 20 s (a read that blocks or never ends)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Issue 19 item 5: `SMFEL_FONT` and `compare --study` are read only when they are regular
/// files of a bounded size: a FIFO (which would block before the signal handlers could stop
/// anything) and a device (`/dev/zero`, which never ends) are refused by name at once.
#[test]
fn a_fifo_or_a_device_as_the_font_or_the_study_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU).expect("mkfifo");
    let fifo = fifo.to_str().unwrap();
    let out = dir.path().join("out");
    for font in [fifo, "/dev/zero"] {
        // Under a 4 GiB address-space limit: a regression must not read /dev/zero into the
        // shared machine's memory for 20 s.
        let mut cmd = std::process::Command::new("sh");
        cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
            .env("SMFEL_FONT", font)
            .args(["-c", "ulimit -v 4194304 && exec \"$0\" \"$@\""])
            .arg(env!("CARGO_BIN_EXE_smfel"))
            .args(["run", "--duration", "0.05", "--no-baseline", "--out"])
            .arg(&out);
        let got = within_20_s(cmd);
        assert_ne!(got.status.code(), Some(0));
        let err = common::stderr(&got);
        assert!(
            err.contains(font) && err.contains("not a regular file"),
            "{err}"
        );
        assert!(!out.exists(), "nothing written");
    }
    for study in ["/dev/zero", fifo] {
        let mut cmd = common::smfel();
        cmd.args(["compare", "--study", study, "--out"]).arg(&out);
        let got = within_20_s(cmd);
        common::assert_clean_error(&got, INPUT, &[study, "study", "not a regular file"]);
        assert!(!out.exists(), "nothing written");
    }
    // A study file larger than a config may be (1 MiB) is refused before it is read.
    let big = dir.path().join("big.toml");
    std::fs::write(&big, vec![b'#'; (1 << 20) + 1]).unwrap();
    let mut cmd = common::smfel();
    cmd.arg("compare")
        .arg("--study")
        .arg(&big)
        .arg("--out")
        .arg(&out);
    let got = within_20_s(cmd);
    common::assert_clean_error(&got, INPUT, &["big.toml", "more than"]);
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Issue 19 item 9: `--force` with a smaller sweep removes the previous run's point folders
/// that its table no longer lists, and only those smfel wrote: a listed folder holding a file
/// of the user's refuses the sweep before anything is removed or runs.
#[test]
fn a_smaller_sweep_with_force_leaves_no_folder_its_table_does_not_list() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let ok = |values: &str, force: bool| {
        let mut args = vec!["--param", "nn.alpha", "--values", values];
        if force {
            args.push("--force");
        }
        let got = sweep(&model(), &out, &args);
        assert_eq!(got.status.code(), Some(0), "{}", common::stderr(&got));
    };
    ok("1,2,3", false);
    // A folder no table lists is not smfel's to remove.
    std::fs::create_dir(out.join("mine")).unwrap();
    std::fs::write(out.join("mine/summary.json"), "{}").unwrap();
    ok("1,2", true);
    assert_eq!(
        names_in(&out),
        [
            ".smfel-study.lock",
            "mine",
            "nn.alpha=1",
            "nn.alpha=2",
            "report.html",
            "sweep.csv",
            "sweep_long.csv"
        ]
    );
    ok("1,2,3", true);
    std::fs::write(out.join("nn.alpha=3/notes.txt"), "mine").unwrap();
    let got = sweep(
        &model(),
        &out,
        &["--param", "nn.alpha", "--values", "1", "--force"],
    );
    common::assert_clean_error(&got, INPUT, &["nn.alpha=3", "notes.txt", "did not write"]);
    assert_eq!(
        names_in(&out),
        [
            ".smfel-study.lock",
            "mine",
            "nn.alpha=1",
            "nn.alpha=2",
            "nn.alpha=3",
            "report.html",
            "sweep.csv",
            "sweep_long.csv"
        ],
        "a refusal removes nothing"
    );
}

/// Issue 19 item 9: the same for a compare study's cells; and a study that fails exits with
/// its reason on stderr, not only in the report on stdout.
#[test]
fn a_smaller_study_with_force_removes_its_stale_cells_and_failures_are_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let study = |seeds: &str, extra: &[&str]| {
        let mut args = vec![
            "compare",
            "--controllers",
            "pd",
            "--scenarios",
            "nominal",
            "--seeds",
            seeds,
            "--duration",
            "0.05",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        common::run(&args)
    };
    let got = study("1..2", &[]);
    assert_eq!(got.status.code(), Some(0), "{}", common::stderr(&got));
    let got = study("2", &["--force"]);
    assert_eq!(got.status.code(), Some(0), "{}", common::stderr(&got));
    assert_eq!(names_in(&out.join("cells")), ["nominal__pd__seed2"]);
    // A cell that cannot write its folder (a file is in the way) fails after the checks: the
    // exit code says so, and stderr says why.
    std::fs::write(out.join("cells/nominal__pd__seed3"), "in the way").unwrap();
    let got = study("3", &["--force"]);
    let err = common::stderr(&got);
    assert_eq!(got.status.code(), Some(4), "{err}");
    assert!(
        err.starts_with("error: cell nominal / pd / seed 3: ") && err.contains("1 of 1 cells"),
        "{err}"
    );
}

/// Issue 19 item 9: `smfel bench` checks its `--out` before it runs any case: a file as the
/// folder, or a bench.json already there without `--force`, is refused at once.
#[test]
fn bench_checks_its_folder_before_any_case_and_keeps_bench_json_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("bench.json"), "previous").unwrap();
    let start = std::time::Instant::now();
    // 3600 s per repetition: were a case run first, the test would not end.
    let mut cmd = common::smfel();
    cmd.args(["bench", "--duration", "3600", "--no-testspeed", "--out"])
        .arg(&out);
    let got = within_20_s(cmd);
    common::assert_clean_error(&got, INPUT, &["bench.json", "--force"]);
    assert_eq!(
        std::fs::read_to_string(out.join("bench.json")).unwrap(),
        "previous"
    );
    let file = dir.path().join("file");
    std::fs::write(&file, "").unwrap();
    let mut cmd = common::smfel();
    cmd.args(["bench", "--duration", "3600", "--no-testspeed", "--out"])
        .arg(&file);
    let got = within_20_s(cmd);
    assert_ne!(got.status.code(), Some(0));
    assert!(common::stderr(&got).contains("not a directory"));
    assert!(start.elapsed() < std::time::Duration::from_secs(20));
    // With --force it runs and replaces the file.
    let got = common::run(&[
        "bench",
        "models/two_link.xml",
        "--duration",
        "0.01",
        "--reps",
        "1",
        "--no-testspeed",
        "--force",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(got.status.code(), Some(0), "{}", common::stderr(&got));
    assert!(std::fs::read_to_string(out.join("bench.json"))
        .unwrap()
        .starts_with('{'));
}

/// Issue 19 item 9: a seed above 2^63 - 1 (what nn.seed holds) is refused when `--seeds` is
/// parsed, by sweep and compare alike, before anything runs.
#[test]
fn seeds_above_i64_max_are_refused_at_parse_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    for cmd in ["sweep", "compare"] {
        let got = common::run(&[
            cmd,
            "--seeds",
            "9223372036854775807,9223372036854775808",
            "--duration",
            "0.05",
            "--out",
            out.to_str().unwrap(),
        ]);
        common::assert_clean_error(&got, INPUT, &["9223372036854775808", "2^63 - 1"]);
        assert!(!out.exists());
    }
}

/// `smfel ARGS` run in `dir`.
fn in_dir(dir: &Path, args: &[&str]) -> std::process::Output {
    common::smfel()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("smfel runs")
}

/// Issue 19 item 2: `sweep merge` refuses shards that ran with other contents of the same
/// `--config` or model file (the paths alike), naming the two shard files; shards of the same
/// contents merge.
#[test]
fn merge_refuses_shards_whose_model_or_config_held_other_contents() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    common::variant(d, "arm.xml", "<mujoco", "<mujoco");
    let shard = |k: &str| {
        let got = in_dir(
            d,
            &[
                "sweep",
                "arm.xml",
                "--config",
                "cfg.toml",
                "--duration",
                "0.05",
                "--no-baseline",
                "--param",
                "nn.delta",
                "--values",
                "0.05,0.1",
                "--shard",
                k,
                "--out",
                "s",
                "--force",
            ],
        );
        assert_eq!(got.status.code(), Some(0), "{}", common::stderr(&got));
    };
    let merge = || {
        in_dir(
            d,
            &[
                "sweep",
                "merge",
                "s/shard-1-of-2",
                "s/shard-2-of-2",
                "--out",
                "s",
                "--force",
            ],
        )
    };
    std::fs::write(d.join("cfg.toml"), "[nn]\nalpha = 100\n").unwrap();
    shard("1/2");
    shard("2/2");
    let got = merge();
    assert_eq!(got.status.code(), Some(0), "{}", common::stderr(&got));
    // The config file now holds another alpha: shard 2 ran another sweep.
    std::fs::write(d.join("cfg.toml"), "[nn]\nalpha = 200\n").unwrap();
    shard("2/2");
    common::assert_clean_error(
        &merge(),
        INPUT,
        &[
            "s/shard-1-of-2/sweep_shard.json",
            "s/shard-2-of-2/sweep_shard.json",
            "contents",
        ],
    );
    // Same config again, but the model file's bytes changed (a damping edited).
    std::fs::write(d.join("cfg.toml"), "[nn]\nalpha = 100\n").unwrap();
    shard("2/2");
    assert_eq!(merge().status.code(), Some(0));
    let model = std::fs::read_to_string(d.join("arm.xml")).unwrap();
    std::fs::write(
        d.join("arm.xml"),
        model.replacen("<mujoco", "<!-- edited -->\n<mujoco", 1),
    )
    .unwrap();
    shard("2/2");
    common::assert_clean_error(&merge(), INPUT, &["sweep_shard.json", "model file"]);
}

/// Issue 19 item 6: a grid beyond the stated limit (100 000 points) is refused at once,
/// before it is enumerated, naming the flag that lifts it; a 1000 × 1000 grid used to start
/// no point within a minute and then ignore SIGINT.
#[test]
fn a_huge_grid_is_refused_at_once_with_the_flag_that_lifts_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let values: Vec<String> = (1..=1000).map(|v| v.to_string()).collect();
    let values = values.join(",");
    let mut cmd = common::smfel();
    cmd.args(["sweep", "--duration", "0.05", "--no-baseline", "--out"])
        .arg(&out)
        .args(["--param", "nn.alpha", "--values", &values])
        .args(["--param", "nn.hidden", "--values", &values]);
    let got = within_20_s(cmd);
    common::assert_clean_error(&got, INPUT, &["1000000 points", "--max-points"]);
    assert!(!out.exists());
    let got = common::run(&[
        "compare",
        "--seeds",
        "0..9999",
        "--controllers",
        "pd,pid,smc,computed_torque,integrator,fel_gradient,smfel",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::assert_clean_error(&got, INPUT, &["490000 cells", "--max-cells"]);
    assert!(!out.exists());
}

/// Issue 19 item 6: SIGINT while a big grid's points are being checked ends the sweep
/// within a second (exit 130), nothing written.
#[test]
fn a_signal_while_a_big_grid_is_checked_is_answered_at_once() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let values: Vec<String> = (1..=100).map(|v| v.to_string()).collect();
    let values = values.join(",");
    let child = common::spawn(&[
        "sweep",
        "--duration",
        "0.05",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
        "--param",
        "nn.alpha",
        "--values",
        &values,
        "--param",
        "nn.hidden",
        "--values",
        &values,
    ]);
    // 10 000 points take seconds to check: the signal comes while they are.
    std::thread::sleep(Duration::from_millis(500));
    common::send_signal(&child, "INT");
    let sent = Instant::now();
    let got = child.wait_with_output().unwrap();
    assert!(
        sent.elapsed() < Duration::from_secs(2),
        "answered in {:?}",
        sent.elapsed()
    );
    assert_eq!(got.status.code(), Some(130), "{}", common::stderr(&got));
    assert!(common::stderr(&got).contains("interrupted"));
    assert!(!out.exists(), "nothing written");
}

/// Issue 19 item 6: a signal during a sweep stops the running points (their folders kept,
/// marked interrupted); the points that had not started are `skipped` rows with no folder
/// (a 100 × 100 sweep used to leave 9 766 folders of points that never ran).
#[test]
fn points_a_signal_skips_get_a_row_and_no_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let values: Vec<String> = (1..=40).map(|v| (100 + v).to_string()).collect();
    let child = common::spawn(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        &values.join(","),
        "--duration",
        "100000",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::wait_until_written(&out.join("nn.alpha=101/trajectory.csv"), 100_000);
    common::send_signal(&child, "TERM");
    let got = child.wait_with_output().unwrap();
    assert_eq!(got.status.code(), Some(130), "{}", common::stderr(&got));
    let (header, rows) = common::sweep_table(&out);
    assert_eq!(rows.len(), 40);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (status, folder) = (col("status"), col("folder"));
    let mut skipped = 0;
    for row in &rows {
        let dir = out.join(Path::new(&row[folder]).file_name().unwrap());
        match &row[status] {
            "interrupted" => assert!(dir.join("summary.json").is_file(), "{row:?}"),
            "skipped" => {
                skipped += 1;
                assert!(!dir.exists(), "a skipped point has no folder: {row:?}");
            }
            other => panic!("status {other}: {row:?}"),
        }
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    if threads < 40 {
        assert!(
            skipped >= 40 - threads,
            "{skipped} skipped on {threads} threads"
        );
    }
}

/// Issue 19 item 1: while a sweep runs, a shard (of another sweep) with `--force` into its
/// folder, and a `smfel run --force` into one of its point folders, are refused, naming the
/// sweep's pid; while shards run, a whole sweep with `--force` over them is refused too, and
/// so is their merge. Each is refused before it writes anything.
#[test]
fn a_running_sweep_or_shard_holds_its_folder_against_a_concurrent_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = out.to_str().unwrap();
    let long = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--duration",
            "100000",
            "--no-baseline",
            "--param",
            "nn.alpha",
            "--values",
            "100,200",
            "--out",
            o,
            "--force",
        ];
        args.extend_from_slice(extra);
        common::spawn(&args)
    };
    let refused = |args: &[&str], pid: u32| {
        let got = common::run(args);
        common::assert_clean_error(
            &got,
            INPUT,
            &[
                "another smfel run",
                "study folder",
                &format!("held by pid {pid}"),
            ],
        );
    };
    let sweep = long(&[]);
    common::wait_until_written(&out.join("nn.alpha=100/trajectory.csv"), 10_000);
    refused(
        &[
            "sweep",
            "--duration",
            "0.05",
            "--no-baseline",
            "--set",
            "nn.hidden=5",
            "--param",
            "nn.alpha",
            "--values",
            "100,200",
            "--shard",
            "1/2",
            "--out",
            o,
            "--force",
        ],
        sweep.id(),
    );
    assert!(!out.join("shard-1-of-2").exists());
    let point = out.join("nn.alpha=200");
    refused(
        &[
            "run",
            "--duration",
            "0.05",
            "--force",
            "--out",
            point.to_str().unwrap(),
        ],
        sweep.id(),
    );
    common::send_signal(&sweep, "TERM");
    assert_eq!(sweep.wait_with_output().unwrap().status.code(), Some(130));
    // Now a shard runs (into a fresh folder, so that the file waited for is its own): a whole
    // sweep over it, and a merge, must wait.
    std::fs::remove_dir_all(&out).unwrap();
    let shard = long(&["--shard", "1/2"]);
    common::wait_until_written(&out.join("nn.alpha=100/trajectory.csv"), 10_000);
    refused(
        &[
            "sweep",
            "--duration",
            "0.05",
            "--no-baseline",
            "--param",
            "nn.alpha",
            "--values",
            "1",
            "--out",
            o,
            "--force",
        ],
        shard.id(),
    );
    let shard_dir = out.join("shard-1-of-2");
    refused(
        &[
            "sweep",
            "merge",
            shard_dir.to_str().unwrap(),
            "--out",
            o,
            "--force",
        ],
        shard.id(),
    );
    common::send_signal(&shard, "TERM");
    assert_eq!(shard.wait_with_output().unwrap().status.code(), Some(130));
}

/// Every `completed` row of the table `csv` (a `sweep.csv`) describes the folder it names:
/// its `summary.json` says completed and holds the row's RMS values, bit for bit.
fn rows_describe_their_folders(csv: &Path) -> usize {
    let mut reader = csv::Reader::from_path(csv).unwrap();
    let header = reader.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut completed = 0;
    for row in reader.records() {
        let row = row.unwrap();
        if &row[col("status")] != "completed" {
            continue;
        }
        completed += 1;
        let summary = common::summary(Path::new(&row[col("folder")]));
        assert_eq!(summary["status"]["state"], "completed");
        for j in 0..2 {
            let cell: f64 = row[col(&format!("rms_e{}_rad", j + 1))].parse().unwrap();
            assert_eq!(
                summary["metrics"][j]["rms_e_after_rad"].as_f64(),
                Some(cell),
                "{row:?}"
            );
        }
    }
    completed
}

/// Issue 19 item 1: two shards of DIFFERENT sweeps (another `--set`) started together into
/// one sweep folder: one of them holds the folder, the other is refused (exit 2, naming the
/// holder's pid), and the holder's table and point folder are its own, whole.
#[test]
fn shards_of_two_different_sweeps_into_one_folder_never_mix() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = out.to_str().unwrap();
    let shard = |k: &str, hidden: &str| {
        common::spawn(&[
            "sweep",
            "--duration",
            "60",
            "--no-baseline",
            "--set",
            &format!("nn.hidden={hidden}"),
            "--param",
            "nn.alpha",
            "--values",
            "100,200",
            "--shard",
            k,
            "--out",
            o,
            "--force",
        ])
    };
    // Different shard folders and points: only the sweep's identity tells them apart.
    let (a, b) = (shard("1/2", "7"), shard("2/2", "5"));
    let (pid_a, pid_b) = (a.id(), b.id());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let (lost, winner, k, point, hidden) = match (a.status.code(), b.status.code()) {
        (Some(0), Some(INPUT)) => (b, pid_a, 1, "100", 7),
        (Some(INPUT), Some(0)) => (a, pid_b, 2, "200", 5),
        codes => panic!(
            "one shard runs, the other is refused: {codes:?}\n{}\n{}",
            common::stderr(&a),
            common::stderr(&b)
        ),
    };
    common::assert_clean_error(
        &lost,
        INPUT,
        &["shards of another sweep", &format!("held by pid {winner}")],
    );
    assert_eq!(
        rows_describe_their_folders(&out.join(format!("shard-{k}-of-2/sweep.csv"))),
        1
    );
    let summary = common::summary(&out.join(format!("nn.alpha={point}")));
    assert_eq!(summary["config"]["nn"]["hidden"], hidden);
    assert!(!out.join(format!("shard-{}-of-2", 3 - k)).exists());
    std::fs::remove_dir_all(&out).unwrap();
    // The same sweep's other shard joins the running one: no refusal between them.
    let (a, b) = (shard("1/2", "7"), shard("2/2", "7"));
    assert_eq!(a.wait_with_output().unwrap().status.code(), Some(0));
    assert_eq!(b.wait_with_output().unwrap().status.code(), Some(0));
}

/// Issue 19 item 1: a `smfel run` into a point's folder that started before the sweep
/// folder had any lock file still holds its own folder: a sweep (or a shard) with `--force`
/// over it is refused (exit 2, naming the run's pid), writes nothing, and the run finishes
/// whole.
#[test]
fn a_study_over_a_run_that_began_before_any_lock_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let point = out.join("nn.alpha=100");
    let run = common::spawn(&[
        "run",
        "--duration",
        "100000",
        "--no-plots",
        "--out",
        point.to_str().unwrap(),
    ]);
    common::wait_until_written(&point.join("trajectory.csv"), 10_000);
    assert!(!out.join(".smfel-study.lock").exists());
    for shard in [&[][..], &["--shard", "1/2"][..]] {
        let mut args = vec![
            "sweep",
            "--duration",
            "0.05",
            "--no-baseline",
            "--param",
            "nn.alpha",
            "--values",
            "100,200",
            "--out",
            out.to_str().unwrap(),
            "--force",
        ];
        args.extend_from_slice(shard);
        let got = common::run(&args);
        common::assert_clean_error(
            &got,
            INPUT,
            &[
                "another smfel run",
                "nn.alpha=100",
                &format!("held by pid {}", run.id()),
            ],
        );
        assert!(!out.join("sweep.csv").exists());
        assert!(!out.join("shard-1-of-2").exists());
        assert!(!out.join("nn.alpha=200").exists());
    }
    common::send_signal(&run, "TERM");
    assert_eq!(run.wait_with_output().unwrap().status.code(), Some(130));
    assert_eq!(common::summary(&point)["status"]["state"], "interrupted");
}
