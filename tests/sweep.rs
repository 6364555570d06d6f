//! `smfel sweep`: one run per value, a table row each, bad values refused up front, and an
//! interrupted study still leaves its table.

mod common;

#[test]
fn sweep_writes_one_row_and_one_folder_per_value_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "300,25",
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let mut reader = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 2);
    let get =
        |r: &csv::StringRecord, k: &str| r[header.iter().position(|h| h == k).unwrap()].to_string();
    assert_eq!(get(&rows[0], "value"), "300");
    assert_eq!(get(&rows[1], "value"), "25");
    for r in &rows {
        assert_eq!(get(r, "status"), "completed");
        let folder = get(r, "folder");
        let summary = common::summary(std::path::Path::new(&folder));
        let alpha: f64 = get(r, "value").parse().unwrap();
        assert_eq!(summary["config"]["nn"]["alpha"].as_f64().unwrap(), alpha);
        let rms: f64 = get(r, "rms_e1_rad").parse().unwrap();
        assert_eq!(
            summary["metrics"][0]["rms_e_after_rad"].as_f64().unwrap(),
            rms
        );
    }
    // The larger gain tracks better on this plant (the README's finding).
    let e = |i: usize| get(&rows[i], "rms_e1_rad").parse::<f64>().unwrap();
    assert!(e(0) < e(1));
    // Not overwritten without --force.
    let again = common::run(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::assert_clean_error(&again, 2, &["sweep.csv", "--force"]);
}

#[test]
fn a_bad_value_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.delta",
        "--values",
        "0.05,-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::assert_clean_error(&result, 2, &["sweep value -1", "nn.delta"]);
    assert!(!out.exists());
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.nope",
        "--values",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::assert_clean_error(&result, 2, &["nn.nope", "unknown field"]);
}

#[test]
fn an_interrupted_sweep_keeps_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let child = common::spawn(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "200,300",
        "--duration",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::wait_until_written(&out.join("nn.alpha=200/trajectory.csv"), 200_000);
    common::send_signal(&child, "TERM");
    let result = child.wait_with_output().unwrap();
    assert_eq!(
        result.status.code(),
        Some(130),
        "{}",
        common::stderr(&result)
    );
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(text.lines().count(), 3, "{text}");
    assert_eq!(text.matches(",interrupted,").count(), 2, "{text}");
    for value in ["200", "300"] {
        let summary = common::summary(&out.join(format!("nn.alpha={value}")));
        assert_eq!(summary["status"]["state"], "interrupted");
    }
}
