//! Helpers shared by the black-box tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The paper's arm.
pub const TWO_LINK_XML: &str = include_str!("../../models/two_link.xml");

/// Path of the shipped model.
pub fn model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml")
}

/// The `smfel` binary, run from the crate root.
pub fn smfel() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_smfel"));
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd.env_remove("RUST_BACKTRACE");
    // A user's short-run switch would change every run's duration (docs/commands.md).
    cmd.env_remove("SMFEL_DURATION");
    cmd
}

/// Runs `smfel` with `args` and returns its output.
pub fn run(args: &[&str]) -> Output {
    smfel().args(args).output().expect("smfel binary runs")
}

/// Stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts the failure shape every bad input must have: the given exit code, exactly one
/// `error:` line that contains every `needle`, and no panic or backtrace.
pub fn assert_clean_error(out: &Output, code: i32, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(code), "exit code; stderr: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "exactly one error line, got: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for needle in needles {
        assert!(lines[0].contains(needle), "`{needle}` missing from: {err}");
    }
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

/// The paper arm's preset (its PD gains and reference).
pub const TWO_LINK_TOML: &str = include_str!("../../configs/two_link.toml");

/// The shipped model with `from` replaced by `to`, written into `dir/name`, with the paper arm's
/// preset beside it (`NAME.toml`), so it runs the paper's experiment as the shipped model does.
pub fn variant(dir: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    assert!(TWO_LINK_XML.contains(from), "model has no `{from}`");
    let path = dir.join(name);
    std::fs::write(&path, TWO_LINK_XML.replace(from, to)).expect("write model variant");
    std::fs::write(path.with_extension("toml"), TWO_LINK_TOML).expect("write its preset");
    path
}

/// Reads a run's trajectory.csv into rows of numbers, after checking the header.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut reader = csv::Reader::from_path(path).expect("trajectory.csv opens");
    let header: Vec<String> = reader
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let rows = reader
        .records()
        .map(|r| {
            r.expect("record")
                .iter()
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// The run's summary.json.
pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json exists");
    serde_json::from_str(&text).expect("summary.json parses")
}

/// Sends `signal` ("INT" or "TERM") to a child process.
pub fn send_signal(child: &std::process::Child, signal: &str) {
    use nix::sys::signal::{kill, Signal};
    use nix::unistd::Pid;
    let signal = match signal {
        "INT" => Signal::SIGINT,
        "TERM" => Signal::SIGTERM,
        other => panic!("unknown signal {other}"),
    };
    let pid = Pid::from_raw(i32::try_from(child.id()).expect("pid fits in i32"));
    kill(pid, signal).expect("signal delivered");
}

/// Runs `smfel run --out DIR/out EXTRA... --set SET...` and returns its output.
pub fn run_into(dir: &Path, extra: &[&str], sets: &[&str]) -> Output {
    let out_dir = dir.join("out");
    let mut cmd = smfel();
    cmd.arg("run").arg("--out").arg(&out_dir).args(extra);
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    cmd.output().expect("smfel binary runs")
}

/// Starts `smfel` with `args` in the background, output captured.
pub fn spawn(args: &[&str]) -> Child {
    smfel()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("smfel binary starts")
}

/// The size of the file a running run stages for `path` (`dir/.STEM.partial-PID.EXT`, renamed
/// to `path` when the run ends), or of `path` itself once it is there.
pub fn staged_len(path: &Path) -> u64 {
    let dir = path.parent().expect("a file in a folder");
    let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
    let staged = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .find(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&format!(".{stem}.partial-"))
        });
    staged
        .and_then(|e| e.metadata().ok())
        .or_else(|| std::fs::metadata(path).ok())
        .map_or(0, |m| m.len())
}

/// Waits (at most a minute) until the run writing `path` has written at least `bytes` bytes
/// of it (staged or in place).
pub fn wait_until_written(path: &Path, bytes: u64) {
    let start = Instant::now();
    while staged_len(path) < bytes {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} was not written",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Root mean square of `values`.
pub fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in values {
        sum += v * v;
        n += 1;
    }
    (sum / n as f64).sqrt()
}

/// The largest of `values`, NaN when any is NaN (`f64::max` would drop it and hide a broken run).
pub fn nan_max(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |m: f64, v| {
        if m.is_nan() || v.is_nan() {
            f64::NAN
        } else {
            m.max(v)
        }
    })
}

/// A sweep's `sweep.csv` in folder `out`: its header and rows.
pub fn sweep_table(out: &Path) -> (csv::StringRecord, Vec<csv::StringRecord>) {
    let mut reader = csv::Reader::from_path(out.join("sweep.csv")).expect("sweep.csv opens");
    let header = reader.headers().expect("header").clone();
    (
        header,
        reader.records().map(|r| r.expect("record")).collect(),
    )
}

/// Claim `id` of `joint` (1-based) in a summary, by its [`smfel::report::ClaimId`].
pub fn claim(
    summary: &serde_json::Value,
    id: smfel::report::ClaimId,
    joint: u64,
) -> &serde_json::Value {
    summary["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| {
            smfel::report::ClaimId::of_text(c["claim"].as_str().unwrap()) == Some(id)
                && c["joint"] == joint
        })
        .unwrap_or_else(|| panic!("no claim {id} for joint {joint}"))
}

/// The shipped model's config with `sets` (`key=value`) laid over its preset.
pub fn load(sets: &[&str]) -> Result<smfel::config::Config, smfel::config::ConfigError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    smfel::config::Config::load_for_model(&model(), None, &sets).map(|(c, _)| c)
}

/// The key a config error names (panics on any other error).
pub fn key_of(err: smfel::config::ConfigError) -> String {
    match err {
        smfel::config::ConfigError::Key { key, .. } => key,
        other => panic!("expected a key error, got {other}"),
    }
}

/// `steps` control steps of `config` on `model`'s analytic plant with only the metrics
/// observing: how the run ended and its per-joint metrics.
pub fn run_analytic(
    model: &Path,
    config: &smfel::config::Config,
    steps: u64,
) -> (smfel::sim::Status, Vec<smfel::log::JointMetrics>) {
    use smfel::experiment::{PlantKind, Setup};
    let mut setup = Setup::new(model, config, PlantKind::Analytic).expect("the run sets up");
    let mut metrics = setup.metrics(config);
    let mut params = setup.params.clone();
    params.steps = steps;
    let outcome = smfel::sim::run(
        &mut setup.plant,
        &mut setup.controller,
        &setup.bound.reference,
        &mut (),
        &params,
        &mut metrics,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .expect("the loop runs");
    (outcome.status, metrics.finish())
}
