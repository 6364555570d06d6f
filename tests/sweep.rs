//! `smfel sweep`: one run per value, a table row each, bad values refused up front, and an
//! interrupted study still leaves its table.

mod common;

use common::sweep_table;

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
    // One key: the columns of the sweeps before grids, exactly (no per-key columns).
    assert_eq!(
        header.iter().collect::<Vec<_>>().join(","),
        "param,value,status,rows,rms_e1_rad,rms_e2_rad,tau_c_share1,tau_c_share2,\
         tau_c_eliminated_from1_s,tau_c_eliminated_from2_s,hitting_time1_s,hitting_time2_s,\
         condition_11_holds1,condition_11_holds2,pd_rms_e1_rad,pd_rms_e2_rad,folder,error"
    );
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

fn sweep_into(out: &std::path::Path, param: &str, values: &str) -> std::process::Output {
    common::run(&[
        "sweep",
        "--param",
        param,
        "--values",
        values,
        "--duration",
        "0.3",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ])
}

fn cell(header: &csv::StringRecord, row: &csv::StringRecord, key: &str) -> String {
    let i = header.iter().position(|h| h == key).unwrap_or_else(|| {
        panic!("no column {key} in {header:?}");
    });
    row[i].to_string()
}

#[test]
fn values_whose_folders_would_collide_get_a_folder_each() {
    // TOML reads `3_00` as 300 and `3#00` as 3 (a comment follows the 3): two different
    // values whose sanitized names are both `nn.alpha=3_00`.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let result = sweep_into(&out, "nn.alpha", "3_00,3#00");
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let (header, rows) = sweep_table(&out);
    assert_eq!(rows.len(), 2);
    let folders: Vec<String> = rows.iter().map(|r| cell(&header, r, "folder")).collect();
    assert_ne!(folders[0], folders[1], "two points share a folder");
    assert!(
        folders[0].ends_with("nn.alpha=3_00"),
        "the first keeps its name"
    );
    for (row, alpha) in rows.iter().zip([300.0, 3.0]) {
        assert_eq!(cell(&header, row, "status"), "completed");
        let summary = common::summary(std::path::Path::new(&cell(&header, row, "folder")));
        assert_eq!(summary["config"]["nn"]["alpha"].as_f64(), Some(alpha));
    }
}

#[test]
fn duplicate_values_are_refused_before_anything_runs() {
    let cases = [
        ("nn.alpha", "300,300", ["300", "300"]),
        ("nn.alpha", "25,300,3_00", ["300", "3_00"]),
        ("sim.controller", "'pd',\"pd\"", ["'pd'", "\"pd\""]),
    ];
    for (param, values, named) in cases {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("sweep");
        let result = sweep_into(&out, param, values);
        common::assert_clean_error(&result, 2, &["--values", "same value", named[0], named[1]]);
        assert!(!out.exists(), "nothing written for {values}");
    }
}

#[test]
fn a_point_that_fails_keeps_the_other_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    std::fs::create_dir(&out).unwrap();
    // The folder of the second point is taken by a file: that run cannot start.
    std::fs::write(out.join("nn.alpha=25"), "in the way").unwrap();
    let result = sweep_into(&out, "nn.alpha", "300,25,100");
    let err = common::stderr(&result);
    assert_ne!(result.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("nn.alpha=25"), "{err}");
    let (header, rows) = sweep_table(&out);
    assert_eq!(rows.len(), 3, "every point has its row");
    let status: Vec<String> = rows.iter().map(|r| cell(&header, r, "status")).collect();
    assert_eq!(status, ["completed", "failed", "completed"]);
    assert!(cell(&header, &rows[1], "error").contains("not a directory"));
    assert_eq!(cell(&header, &rows[0], "error"), "");
    assert_eq!(
        std::fs::read_to_string(out.join("nn.alpha=25")).unwrap(),
        "in the way"
    );
}

#[test]
fn a_second_sweep_into_the_same_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let first = common::spawn(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "200",
        "--duration",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::wait_until_written(&out.join("nn.alpha=200/trajectory.csv"), 10_000);
    let second = common::run(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "100",
        "--duration",
        "0.3",
        "--force",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::send_signal(&first, "TERM");
    let first = first.wait_with_output().unwrap();
    common::assert_clean_error(&second, 2, &["another smfel run"]);
    assert!(
        !out.join("nn.alpha=100").exists(),
        "the second sweep ran nothing"
    );
    assert_eq!(first.status.code(), Some(130), "{}", common::stderr(&first));
    let (header, rows) = sweep_table(&out);
    assert_eq!(rows.len(), 1);
    assert_eq!(cell(&header, &rows[0], "value"), "200");
}

#[test]
fn a_point_with_results_refuses_the_sweep_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    std::fs::create_dir_all(out.join("nn.alpha=25")).unwrap();
    std::fs::write(out.join("nn.alpha=25/summary.json"), "{}").unwrap();
    let result = sweep_into(&out, "nn.alpha", "300,25");
    common::assert_clean_error(&result, 2, &["nn.alpha=25/summary.json", "--force"]);
    assert!(!out.join("nn.alpha=300").exists(), "nothing ran");
    assert!(!out.join("sweep.csv").exists());
}

#[test]
fn per_joint_lists_are_single_sweep_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("kp");
    let result = common::run(&[
        "sweep",
        "--param",
        "pd.kp",
        "--values",
        "[1000, 1000],[500, 800]",
        "--duration",
        "0.2",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let values: Vec<String> = reader
        .records()
        .map(|r| r.unwrap()[1].to_string())
        .collect();
    assert_eq!(values, ["[1000, 1000]", "[500, 800]"]);
    let folders: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_dir())
        .collect();
    assert_eq!(folders.len(), 2);
}

#[test]
fn a_grid_runs_every_point_with_its_values_and_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "100,300",
        "--param",
        "nn.hidden",
        "--values",
        "5",
        "7",
        "--seeds",
        "1..2",
        "--duration",
        "1.5",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let (header, rows) = common::sweep_table(&out);
    assert_eq!(rows.len(), 8);
    let get =
        |r: &csv::StringRecord, k: &str| r[header.iter().position(|h| h == k).unwrap()].to_string();
    let mut folders = std::collections::HashSet::new();
    let mut i = 0;
    for alpha in ["100", "300"] {
        for hidden in ["5", "7"] {
            for seed in ["1", "2"] {
                let r = &rows[i];
                i += 1;
                assert_eq!(get(r, "param"), "nn.alpha;nn.hidden;nn.seed");
                assert_eq!(get(r, "value"), format!("{alpha};{hidden};{seed}"));
                assert_eq!(get(r, "nn.alpha"), alpha);
                assert_eq!(get(r, "nn.hidden"), hidden);
                assert_eq!(get(r, "nn.seed"), seed);
                assert_eq!(get(r, "status"), "completed");
                let folder = std::path::PathBuf::from(get(r, "folder"));
                assert_eq!(
                    folder.file_name().unwrap().to_str().unwrap(),
                    format!("nn.alpha={alpha},nn.hidden={hidden},nn.seed={seed}")
                );
                // The run in that folder ran with that point's config.
                let summary = common::summary(&folder);
                let nn = &summary["config"]["nn"];
                assert_eq!(nn["alpha"].as_f64().unwrap(), alpha.parse::<f64>().unwrap());
                assert_eq!(
                    nn["hidden"].as_u64().unwrap(),
                    hidden.parse::<u64>().unwrap()
                );
                assert_eq!(nn["seed"].as_u64().unwrap(), seed.parse::<u64>().unwrap());
                folders.insert(folder);
            }
        }
    }
    assert_eq!(folders.len(), 8);
    let dirs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().is_dir())
        .count();
    assert_eq!(dirs, 8);
    // Two keys besides the seed: the heat map, a PNG of the size its 2 × 2 cells need.
    let png = std::fs::read(out.join("sweep_heatmap.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h) = (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    );
    assert!(
        (600..=2000).contains(&w) && (300..=1500).contains(&h),
        "{w} × {h}"
    );
    assert!(png.len() > 5_000, "{} bytes", png.len());
}

#[test]
fn a_grid_that_would_run_a_point_twice_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let out_s = out.to_str().unwrap();
    // 300 and 3_00 are one value: every point with it would run twice.
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.hidden",
        "--values",
        "5,7",
        "--param",
        "nn.alpha",
        "--values",
        "300,3_00",
        "--out",
        out_s,
    ]);
    common::assert_clean_error(&result, 2, &["300", "3_00", "same value"]);
    assert!(!out.exists());
    // The seed swept twice, by --param and by --seeds.
    let result = common::run(&[
        "sweep", "--param", "nn.seed", "--values", "1,2", "--seeds", "1..2", "--out", out_s,
    ]);
    common::assert_clean_error(&result, 2, &["nn.seed", "same key"]);
    assert!(!out.exists());
    // A bad value at the last point of the grid is found before the first runs.
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.hidden",
        "--values",
        "5,7",
        "--param",
        "nn.delta",
        "--values",
        "0.05,-1",
        "--out",
        out_s,
    ]);
    common::assert_clean_error(&result, 2, &["nn.hidden=5,nn.delta=-1", "nn.delta"]);
    assert!(!out.exists());
    // --values without its --param.
    let result = common::run(&[
        "sweep",
        "--param",
        "nn.hidden",
        "--values",
        "5,7",
        "--values",
        "1",
        "--out",
        out_s,
    ]);
    common::assert_clean_error(&result, 2, &["--param", "--values"]);
    assert!(!out.exists());
}

/// Issue 22 item 6: `sweep_long.csv` has one row per point and joint with every metric of the
/// point's `summary.json` (the same numbers as `sweep.csv` and the summary, to the bit) and
/// the PD-alone baseline's as `pd_*`.
#[test]
fn the_long_table_has_every_metric_per_point_and_joint() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let got = common::run(&[
        "sweep",
        "--param",
        "nn.alpha",
        "--values",
        "100,300",
        "--duration",
        "1.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(got.status.success(), "{}", common::stderr(&got));
    let mut wide = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let wide_header = wide.headers().unwrap().clone();
    let wide: Vec<csv::StringRecord> = wide.records().map(Result::unwrap).collect();
    let mut long = csv::Reader::from_path(out.join("sweep_long.csv")).unwrap();
    let header = long.headers().unwrap().clone();
    let long: Vec<csv::StringRecord> = long.records().map(Result::unwrap).collect();
    assert_eq!(long.len(), 2 * 2, "two points, two joints");
    for (i, row) in long.iter().enumerate() {
        let (point, joint) = (i / 2, i % 2 + 1);
        assert_eq!(cell(&header, row, "joint"), joint.to_string());
        assert_eq!(
            cell(&header, row, "value"),
            cell(&wide_header, &wide[point], "value")
        );
        // The same doubles (each file writes a shortest round-trip text of its own).
        let num = |text: String| text.parse::<f64>().unwrap();
        assert_eq!(
            num(cell(&header, row, "rms_e_after_rad")),
            num(cell(
                &wide_header,
                &wide[point],
                &format!("rms_e{joint}_rad")
            ))
        );
        assert_eq!(
            num(cell(&header, row, "pd_rms_e_after_rad")),
            num(cell(
                &wide_header,
                &wide[point],
                &format!("pd_rms_e{joint}_rad")
            ))
        );
        let folder = cell(&header, row, "folder");
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(std::path::Path::new(&folder).join("summary.json")).unwrap(),
        )
        .unwrap();
        let metrics = summary["metrics"][joint - 1].as_object().unwrap();
        for (key, value) in metrics {
            let text = cell(&header, row, key);
            match value.as_f64() {
                Some(x) => assert_eq!(text.parse::<f64>().unwrap(), x, "{key}"),
                // No value (null) reads NaN, as pandas and polars read it; NaN and ±inf
                // (strings in summary.json) as written.
                None if value.is_null() => assert_eq!(text, "NaN", "{key}"),
                None => assert_eq!(Some(text.as_str()), value.as_str(), "{key}"),
            }
        }
        assert_eq!(
            cell(&header, row, "joint_name"),
            summary["joints"][joint - 1].as_str().unwrap()
        );
    }
}
