//! Stress: concurrent runs into one folder and signals at random moments of a run. After each,
//! the folder holds the previous results untouched, or one run's complete and self-consistent
//! results, or that run's results marked interrupted; never a mixture, never a temporary file.
//! Studies (sweeps, shards, merges, compares) racing in one folder with signals leave tables
//! whose completed rows describe the folders beside them.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Output};
use std::time::Duration;

use rand::{Rng, SeedableRng};

/// Every file in `dir` (name → bytes); empty if there is no folder.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect()
}

/// A run's settings, which its summary must echo.
#[derive(Debug, Clone)]
struct Given {
    duration_s: f64,
    seed: u64,
    force: bool,
    plots: bool,
}

impl Given {
    fn args(&self, out: &Path) -> Vec<String> {
        let mut args: Vec<String> = vec![
            "run".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
            "--duration".into(),
            self.duration_s.to_string(),
            "--set".into(),
            format!("nn.seed={}", self.seed),
        ];
        if self.force {
            args.push("--force".into());
        }
        if !self.plots {
            args.push("--no-plots".into());
        }
        args
    }

    fn spawn(&self, out: &Path) -> Child {
        let args = self.args(out);
        common::spawn(&args.iter().map(String::as_str).collect::<Vec<_>>())
    }
}

/// The complete trajectory of a run given `given`, computed once beforehand.
struct Reference {
    given: Given,
    csv: Vec<u8>,
}

fn reference(dir: &Path, given: &Given) -> Reference {
    let out = dir.join(format!("reference-{}-{}", given.duration_s, given.seed));
    let result = given.spawn(&out).wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    Reference {
        given: given.clone(),
        csv: std::fs::read(out.join("trajectory.csv")).unwrap(),
    }
}

fn lines(bytes: &[u8], n: usize) -> Vec<&[u8]> {
    bytes.split(|&b| b == b'\n').take(n).collect()
}

/// What the folder holds after the runs ended: the previous results, or the results of one of
/// `runs` (complete, or interrupted if `may_be_interrupted`).
fn check_folder(
    dir: &Path,
    previous: &BTreeMap<String, Vec<u8>>,
    runs: &[&Reference],
    may_be_interrupted: bool,
) -> &'static str {
    let now = snapshot(dir);
    for name in now.keys() {
        assert!(
            !(name.starts_with('.') && name.contains(".partial-")),
            "stray temporary file {name} in {}",
            dir.display()
        );
    }
    if &now == previous {
        return "untouched";
    }
    let summary: serde_json::Value =
        serde_json::from_slice(now.get("summary.json").expect("a summary")).unwrap();
    let seed = summary["config"]["nn"]["seed"].as_u64().unwrap();
    let duration = summary["config"]["sim"]["duration_s"].as_f64().unwrap();
    let run = runs
        .iter()
        .find(|r| r.given.seed == seed && r.given.duration_s == duration)
        .unwrap_or_else(|| panic!("a summary of none of the runs: {summary}"));
    let state: &'static str = match summary["status"]["state"].as_str().unwrap() {
        "completed" => "completed",
        "interrupted" => "interrupted",
        other => panic!("unexpected state {other}: {summary}"),
    };
    let rows = summary["rows"].as_u64().unwrap() as usize;
    let steps = (duration / 1e-3).round() as usize;
    let csv = now.get("trajectory.csv").expect("a trajectory");
    let (_, parsed) = common::read_csv(&dir.join("trajectory.csv"));
    assert_eq!(parsed.len(), rows, "summary rows = CSV rows");
    for (k, row) in parsed.iter().enumerate() {
        assert!((row[0] - k as f64 * 1e-3).abs() < 1e-9, "t of row {k}");
    }
    // The CSV is this run's, row for row: the first `rows` rows of its complete trajectory.
    assert_eq!(
        lines(csv, rows + 1),
        lines(&run.csv, rows + 1),
        "the trajectory is not the summary's run"
    );
    match state {
        "completed" => assert_eq!(rows, steps),
        "interrupted" => {
            assert!(may_be_interrupted, "{summary}");
            assert!(rows <= steps);
            assert!(summary["status"]["phase"].is_string(), "{summary}");
        }
        _ => unreachable!(),
    }
    // The figures present are exactly those the summary says were written.
    for output in summary["outputs"].as_array().unwrap() {
        let file = output["file"].as_str().unwrap();
        let written = output["state"] == "written";
        assert_eq!(now.contains_key(file), written, "{file}: {output}");
    }
    // The run's page comes with its summary, in the same commit, when it draws figures; a
    // run without them leaves none (the previous run's goes).
    assert_eq!(
        now.contains_key("report.html"),
        run.given.plots,
        "report.html of a run with plots = {}",
        run.given.plots
    );
    let known = [
        "trajectory.csv",
        "summary.json",
        "fig4_tracking.png",
        "fig5_phase.png",
        "report.html",
    ];
    assert!(now.keys().all(|k| known.contains(&k.as_str())), "{now:?}");
    state
}

fn code_and_message(out: &Output) -> (Option<i32>, String) {
    (out.status.code(), common::stderr(out))
}

#[test]
fn concurrent_runs_into_one_folder_never_mix() {
    let tmp = tempfile::tempdir().unwrap();
    let a = Given {
        duration_s: 0.3,
        seed: 1,
        force: false,
        plots: true,
    };
    // Without figures: over a previous result with figures, those must go.
    let b = Given {
        duration_s: 0.4,
        seed: 2,
        force: false,
        plots: false,
    };
    let previous_run = Given {
        duration_s: 0.2,
        seed: 3,
        force: false,
        plots: true,
    };
    let refs = [reference(tmp.path(), &a), reference(tmp.path(), &b)];
    let prev = tmp.path().join("reference-0.2-3");
    previous_run.spawn(&prev).wait_with_output().unwrap();
    let prev_files = snapshot(&prev);
    let mut outcomes = BTreeMap::new();
    let mut locked_out = 0;
    for i in 0..20 {
        let dir: PathBuf = tmp.path().join(format!("pair{i}"));
        // Half the pairs find a previous result there.
        if i % 2 == 0 {
            std::fs::create_dir(&dir).unwrap();
            for (name, bytes) in &prev_files {
                std::fs::write(dir.join(name), bytes).unwrap();
            }
        }
        let previous = snapshot(&dir);
        let (mut ga, mut gb) = (a.clone(), b.clone());
        ga.force = i % 4 < 2 || i % 3 == 0;
        gb.force = i % 4 >= 1;
        let (ca, cb) = (ga.spawn(&dir), gb.spawn(&dir));
        let (oa, ob) = (
            ca.wait_with_output().unwrap(),
            cb.wait_with_output().unwrap(),
        );
        for out in [&oa, &ob] {
            let (code, err) = code_and_message(out);
            match code {
                Some(0) => {}
                Some(2) if err.contains("another smfel run") => locked_out += 1,
                Some(2) => assert!(err.contains("already exists"), "{err}"),
                other => panic!("exit {other:?}: {err}"),
            }
            assert!(!err.contains("panicked"), "{err}");
        }
        let ok: Vec<&Reference> = [(&oa, &refs[0]), (&ob, &refs[1])]
            .into_iter()
            .filter(|(o, _)| o.status.success())
            .map(|(_, r)| r)
            .collect();
        let state = check_folder(&dir, &previous, &ok, false);
        if ok.is_empty() {
            assert_eq!(state, "untouched", "pair {i}");
        } else {
            assert_eq!(state, "completed", "pair {i}");
        }
        *outcomes.entry((ok.len(), state)).or_insert(0) += 1;
    }
    eprintln!("outcomes (successful runs, folder): {outcomes:?}; {locked_out} locked out");
    assert!(
        locked_out > 0,
        "no run ever found the folder locked: the runs did not overlap, or the lock is gone"
    );
}

#[test]
fn signals_at_random_moments_leave_consistent_results() {
    let tmp = tempfile::tempdir().unwrap();
    // Long enough to signal it in the loop, the baseline, the figures or the summary.
    let given = Given {
        duration_s: 3.0,
        seed: 7,
        force: true,
        plots: true,
    };
    let started = std::time::Instant::now();
    let full = reference(tmp.path(), &given);
    // Delays from a few ms to a little past the run's length on this machine.
    let run_us = started.elapsed().as_micros() as u64;
    let previous_run = Given {
        duration_s: 0.2,
        seed: 3,
        force: false,
        plots: true,
    };
    let prev = tmp.path().join("previous");
    previous_run.spawn(&prev).wait_with_output().unwrap();
    let prev_files = snapshot(&prev);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let mut phases = BTreeMap::new();
    for i in 0..20 {
        let dir = tmp.path().join(format!("run{i}"));
        std::fs::create_dir(&dir).unwrap();
        for (name, bytes) in &prev_files {
            std::fs::write(dir.join(name), bytes).unwrap();
        }
        let previous = snapshot(&dir);
        let delay = Duration::from_micros(rng.gen_range(2_000..2_000 + run_us * 11 / 10));
        let signal = if i % 2 == 0 { "INT" } else { "TERM" };
        let child = given.spawn(&dir);
        std::thread::sleep(delay);
        // The run may already have ended; a signal to a zombie is harmless.
        common::send_signal(&child, signal);
        let out = child.wait_with_output().unwrap();
        let (code, err) = code_and_message(&out);
        assert!(!err.contains("panicked"), "{err}");
        let state = check_folder(&dir, &previous, &[&full], true);
        match (code, state) {
            (Some(0), "completed") | (Some(130), "interrupted") => {}
            // Before the handler is installed the default action ends the process, before
            // anything was written.
            (None, "untouched") => {}
            other => panic!("run {i} after {delay:?}: {other:?}: {err}"),
        }
        let phase = std::fs::read(dir.join("summary.json"))
            .ok()
            .and_then(|s| serde_json::from_slice::<serde_json::Value>(&s).ok())
            .map(|s| s["status"]["phase"].as_str().unwrap_or(state).to_string())
            .unwrap_or_else(|| state.to_string());
        *phases.entry(phase).or_insert(0) += 1;
    }
    eprintln!("where the signals landed: {phases:?}");
}

/// Checks that every `completed` row of the table `csv` (`sweep.csv` or `compare.csv`)
/// describes the folder it names: that folder's `summary.json` says completed and holds the
/// row's values (RMS e per joint, and a sweep row's step count) bit for bit. Rows that say
/// otherwise (failed, skipped, interrupted) claim nothing. Returns the completed rows.
fn table_describes_its_folders(csv: &Path) -> usize {
    let Ok(mut reader) = csv::Reader::from_path(csv) else {
        return 0;
    };
    let header = reader.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name);
    let (status, folder) = (col("status").unwrap(), col("folder").unwrap());
    let mut completed = 0;
    for row in reader.records() {
        let row = row.unwrap();
        if &row[status] != "completed" {
            continue;
        }
        completed += 1;
        let dir = Path::new(&row[folder]);
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_else(|_| {
            panic!(
                "{}: a completed row of a folder without summary.json: {row:?}",
                csv.display()
            )
        });
        let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
        // serde_json parses floats to within an ulp: the exact values are read from the text
        // (the run's own metrics come first, before the baseline's).
        let exact: Vec<Option<f64>> = text
            .split_once("\n  \"metrics\": [")
            .map_or("", |(_, rest)| rest)
            .split("\"rms_e_after_rad\": ")
            .skip(1)
            .map(|rest| {
                rest.split([',', '\n', '}'])
                    .next()
                    .and_then(|n| n.trim().parse().ok())
            })
            .collect();
        assert_eq!(
            summary["status"]["state"],
            "completed",
            "{}: {row:?}",
            csv.display()
        );
        let cell = |i: usize| -> Option<f64> { row[i].parse().ok() };
        let metric = |j: usize| {
            let number = summary["metrics"][j]["rms_e_after_rad"].as_f64();
            number.and(exact.get(j).copied().flatten())
        };
        if let Some(joint) = col("joint") {
            // compare.csv: one row per cell and joint.
            let j: usize = row[joint].parse().unwrap();
            assert_eq!(
                cell(col("rms_e_rad").unwrap()),
                metric(j - 1),
                "{}: {row:?}",
                csv.display()
            );
        } else {
            for j in 0..2 {
                assert_eq!(
                    cell(col(&format!("rms_e{}_rad", j + 1)).unwrap()),
                    metric(j),
                    "{}: {row:?}",
                    csv.display()
                );
            }
            assert_eq!(
                row[col("rows").unwrap()].parse::<u64>().ok(),
                summary["rows"].as_u64(),
                "{}: {row:?}",
                csv.display()
            );
        }
    }
    completed
}

/// Issue 19: sweeps, shards of two sweeps, merges and compare studies race each other in
/// one folder with `--force`, and random SIGINT, SIGTERM and SIGKILL land among them (a
/// fixed seed). After every round, every table there (`sweep.csv`, each shard's, the
/// study's `compare.csv`) describes the folders it lists, byte for byte, or says it does not.
#[test]
fn studies_racing_with_force_and_signals_leave_tables_that_describe_their_folders() {
    use nix::sys::signal::{kill, Signal};
    use nix::unistd::Pid;
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let o = out.to_str().unwrap().to_string();
    let model = common::model().to_str().unwrap().to_string();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let command = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<String> {
        let hidden = if rng.gen_bool(0.5) { "5" } else { "7" };
        let values = if rng.gen_bool(0.5) {
            "100,200"
        } else {
            "100,200,300"
        };
        let sweep = |extra: &[&str]| {
            let mut args: Vec<String> = [
                "sweep",
                &model,
                "--duration",
                "2",
                "--no-baseline",
                "--set",
                &format!("nn.hidden={hidden}"),
                "--param",
                "nn.alpha",
                "--values",
                values,
                "--out",
                &o,
                "--force",
            ]
            .map(String::from)
            .to_vec();
            args.extend(extra.iter().map(|s| s.to_string()));
            args
        };
        match rng.gen_range(0..5) {
            0 => sweep(&[]),
            1 => sweep(&["--shard", "1/2"]),
            2 => sweep(&["--shard", "2/2"]),
            3 => [
                "sweep",
                "merge",
                &format!("{o}/shard-1-of-2"),
                &format!("{o}/shard-2-of-2"),
                "--out",
                &o,
                "--force",
            ]
            .map(String::from)
            .to_vec(),
            _ => [
                "compare",
                &model,
                "--duration",
                "2",
                "--no-baseline",
                "--controllers",
                "pd,smfel",
                "--scenarios",
                "nominal",
                "--seeds",
                if rng.gen_bool(0.5) { "1" } else { "1..2" },
                "--out",
                &o,
                "--force",
            ]
            .map(String::from)
            .to_vec(),
        }
    };
    let mut codes = BTreeMap::new();
    let mut completed_rows = 0;
    for round in 0..12 {
        let mut children = Vec::new();
        for _ in 0..3 {
            let args = command(&mut rng);
            std::thread::sleep(Duration::from_millis(rng.gen_range(0..60)));
            let child = common::spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
            let signal = match rng.gen_range(0..6) {
                0 => Some(Signal::SIGINT),
                1 => Some(Signal::SIGTERM),
                2 => Some(Signal::SIGKILL),
                _ => None,
            };
            children.push((child, args, signal, rng.gen_range(5..300)));
        }
        let started = std::time::Instant::now();
        for (child, _, signal, at_ms) in &children {
            if let Some(signal) = signal {
                let at = Duration::from_millis(*at_ms);
                std::thread::sleep(at.saturating_sub(started.elapsed()));
                // It may have ended already: a signal to a zombie is harmless.
                let _ = kill(Pid::from_raw(child.id() as i32), *signal);
            }
        }
        for (child, args, signal, _) in children {
            let got = child.wait_with_output().unwrap();
            let err = common::stderr(&got);
            assert!(
                !err.contains("panicked") && !err.contains("internal error"),
                "round {round}: {args:?}: {err}"
            );
            match got.status.code() {
                // Success, a refusal (a holder, a missing or mixed shard), a point that could
                // not write (it found its folder in use), interrupted; or killed.
                Some(0 | 2 | 4 | 130) | None => {}
                other => panic!("round {round}: {args:?} after {signal:?}: exit {other:?}: {err}"),
            }
            *codes.entry(format!("{:?}", got.status.code())).or_insert(0) += 1;
        }
        let mut tables = vec![out.join("sweep.csv"), out.join("compare.csv")];
        for k in 1..=2 {
            tables.push(out.join(format!("shard-{k}-of-2/sweep.csv")));
        }
        for table in tables {
            completed_rows += table_describes_its_folders(&table);
        }
    }
    eprintln!("exit codes: {codes:?}; {completed_rows} completed rows checked");
    assert!(completed_rows > 0, "no table ever had a completed row");
}
