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
