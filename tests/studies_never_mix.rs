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
