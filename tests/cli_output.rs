//! What the binary prints goes to a pipe that may close early (`smfel run | head -1`) or to a
//! full device: never a panic, never a backtrace; the results on disk are complete.

mod common;

use std::fs::File;
use std::process::{Output, Stdio};

/// A pipe whose read end is already closed: every write to it fails with `EPIPE`.
fn closed_pipe() -> Stdio {
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    Stdio::from(writer)
}

fn dev_full() -> Stdio {
    Stdio::from(
        File::options()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full"),
    )
}

fn smfel_with(args: &[&str], stdout: Stdio, stderr: Stdio) -> Output {
    common::smfel()
        .args(args)
        .stdout(stdout)
        .stderr(stderr)
        .output()
        .expect("smfel runs")
}

fn assert_no_panic(out: &Output) {
    let err = common::stderr(out);
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

fn short_run(out: &std::path::Path) -> Vec<String> {
    ["run", "--duration", "0.3", "--no-plots", "--out"]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_str().unwrap().to_string()])
        .collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn a_closed_stdout_ends_quietly_with_the_commands_own_code() {
    let dir = tempfile::tempdir().unwrap();
    let run_out = dir.path().join("run");
    let run_args = short_run(&run_out);
    let sweep_out = dir.path().join("sweep");
    let sweep_args = [
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "100,300",
        "--duration",
        "0.3",
        "--no-baseline",
        "--out",
        sweep_out.to_str().unwrap(),
    ];
    let cases: Vec<(Vec<&str>, i32)> = vec![
        (vec!["config"], 0),
        (strs(&run_args), 0),
        (sweep_args.to_vec(), 0),
        (vec!["check", "--states", "2"], 0),
    ];
    for (args, code) in cases {
        let out = smfel_with(&args, closed_pipe(), Stdio::piped());
        assert_no_panic(&out);
        assert_eq!(
            out.status.code(),
            Some(code),
            "{args:?}: {}",
            common::stderr(&out)
        );
        assert_eq!(common::stderr(&out), "", "{args:?}: quiet");
    }
    // The results on disk are complete.
    let summary = common::summary(&run_out);
    assert_eq!(summary["status"]["state"], "completed");
    let (_, rows) = common::read_csv(&run_out.join("trajectory.csv"));
    assert_eq!(rows.len(), 300);
    let table = std::fs::read_to_string(sweep_out.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 3);
}

#[test]
fn a_diverged_run_keeps_its_code_when_stdout_is_closed() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = short_run(&dir.path().join("out"));
    args.extend(["--set".into(), "nn.alpha=1e7".into()]);
    let out = smfel_with(&strs(&args), closed_pipe(), Stdio::piped());
    assert_no_panic(&out);
    common::assert_clean_error(&out, 3, &["diverged"]);
}

#[test]
fn a_full_stdout_is_one_error_line_and_exit_4() {
    let dir = tempfile::tempdir().unwrap();
    let run_out = dir.path().join("run");
    let run_args = short_run(&run_out);
    for args in [vec!["config"], strs(&run_args)] {
        let out = smfel_with(&args, dev_full(), Stdio::piped());
        common::assert_clean_error(&out, 4, &["stdout"]);
    }
    assert_eq!(common::summary(&run_out)["status"]["state"], "completed");
}

#[test]
fn a_full_stderr_is_ignored() {
    let dir = tempfile::tempdir().unwrap();
    // An error message that cannot be printed still ends with its exit code.
    let out = smfel_with(
        &["config", "--set", "nn.delta=0"],
        Stdio::piped(),
        dev_full(),
    );
    assert_eq!(out.status.code(), Some(2));
    let mut args = short_run(&dir.path().join("out"));
    args.extend(["--set".into(), "nn.alpha=1e7".into()]);
    let out = smfel_with(&strs(&args), dev_full(), dev_full());
    assert_eq!(out.status.code(), Some(3));
    // And a bad command line too (clap's own message).
    let out = smfel_with(&["run", "--bogus"], closed_pipe(), dev_full());
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_run_header_names_the_controller_as_the_config_spells_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let result = common::run(&[
        "run",
        "--set",
        "sim.controller=fel_gradient",
        "--duration",
        "0.05",
        "--no-plots",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let stdout = String::from_utf8_lossy(&result.stdout);
    let header = stdout.lines().next().unwrap();
    assert!(header.contains("| controller fel_gradient |"), "{header}");
}
