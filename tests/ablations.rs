//! The ablation controllers (integrator, PID, classical SMC, gradient-trained network) and the
//! network diagnostics, run through the binary on MuJoCo on the paper's arm and judged from
//! their own files.

mod common;

use std::path::{Path, PathBuf};

/// `smfel run models/two_link.xml --no-plots --no-baseline --set ...` into `dir/name`.
fn run(dir: &Path, name: &str, sets: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut cmd = common::smfel();
    cmd.args([
        "run",
        "models/two_link.xml",
        "--no-plots",
        "--no-baseline",
        "--out",
    ])
    .arg(&out);
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let result = cmd.output().expect("smfel runs");
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    out
}

/// Column `name` of a CSV read by [`common::read_csv`].
fn col(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no {name}"));
    rows.iter().map(|r| r[k]).collect()
}

fn rms_e_after(summary: &serde_json::Value, joint: usize) -> f64 {
    summary["metrics"][joint]["rms_e_after_rad"]
        .as_f64()
        .unwrap()
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (n, s) = values.fold((0usize, 0.0), |(n, s), v| (n + 1, s + v * v));
    (s / n as f64).sqrt()
}

#[test]
fn each_ablation_controller_runs_on_mujoco_in_a_sweep_and_logs_what_it_is() {
    // One sweep over the controllers (its points run in parallel): one point per value, in
    // order, each completed with its controller in its config, then each judged from its files.
    const CONTROLLERS: [&str; 6] = ["pd", "integrator", "pid", "smc", "fel_gradient", "smfel"];
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("sweep");
    let result = common::run(&[
        "sweep",
        "models/two_link.xml",
        "--param",
        "sim.controller",
        "--values",
        &CONTROLLERS.join(","),
        "--no-baseline",
        // Every step: the checks below sum ∫e over the logged rows.
        "--keep-trajectories",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let (header, table) = common::sweep_table(&sweep);
    let at = |k: &str| header.iter().position(|h| h == k).unwrap();
    let values: Vec<&str> = table.iter().map(|r| &r[at("value")]).collect();
    assert_eq!(values, CONTROLLERS);
    let mut summaries = std::collections::BTreeMap::new();
    for (c, r) in CONTROLLERS.into_iter().zip(&table) {
        assert_eq!(&r[at("status")], "completed", "{c}");
        let out = PathBuf::from(&r[at("folder")]);
        let s = common::summary(&out);
        assert_eq!(s["config"]["sim"]["controller"].as_str(), Some(c));
        assert_eq!(s["status"]["state"], "completed", "{c}");
        let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
        // The feedback-error-learning columns for all of them, and τ = τc − τn.
        for j in 1..=2 {
            let (tc, tn, tau) = (
                col(&header, &rows, &format!("tau_c{j}")),
                col(&header, &rows, &format!("tau_n{j}")),
                col(&header, &rows, &format!("tau{j}")),
            );
            for k in 0..rows.len() {
                assert!(
                    (tau[k] - (tc[k] - tn[k])).abs() <= 1e-9 * tau[k].abs().max(1.0),
                    "{c}"
                );
            }
            if c == "pd" {
                assert!(tn.iter().all(|v| *v == 0.0), "pd's τn is zero");
            }
        }
        summaries.insert(c, (s, header, rows));
    }
    let e = |c: &str, j: usize| rms_e_after(&summaries[c].0, j);
    for j in 0..2 {
        // The bias-only integrator does most of what the paper's scheme does: better than PD
        // alone by more than ten times on this arm (measured: ~50x and ~120x).
        assert!(e("integrator", j) < e("pd", j) / 10.0, "joint {}", j + 1);
        // So does the gradient-trained network at its default η.
        assert!(e("fel_gradient", j) < e("pd", j) / 10.0, "joint {}", j + 1);
    }

    // PID: τn = −kI ∫e, with kI from the rule kP²/(4 kD) = 2500 and ∫e summed from the log.
    let (_, header, rows) = &summaries["pid"];
    for j in 1..=2 {
        let (e, tn) = (
            col(header, rows, &format!("e{j}")),
            col(header, rows, &format!("tau_n{j}")),
        );
        let mut integral = 0.0;
        for k in 0..rows.len() {
            integral += e[k] * 1e-3;
            assert!(
                (tn[k] + 2500.0 * integral).abs() < 1e-8,
                "pid joint {j} step {k}"
            );
        }
    }

    // SMC: τn = −K sat(s_p/φ) on the loop's own s_p column (λ = kP/kD), so |τn| ≤ K = 200,
    // reached while the arm is outside the layer, and the PD part is kD s_p.
    let (_, header, rows) = &summaries["smc"];
    for j in 1..=2 {
        let (sp, tc, tn) = (
            col(header, rows, &format!("s_p{j}")),
            col(header, rows, &format!("tau_c{j}")),
            col(header, rows, &format!("tau_n{j}")),
        );
        let mut max_tn: f64 = 0.0;
        for k in 0..rows.len() {
            let expected = -200.0 * (sp[k] / 0.2).clamp(-1.0, 1.0);
            assert!((tn[k] - expected).abs() < 1e-9, "smc joint {j} step {k}");
            assert!((tc[k] - 100.0 * sp[k]).abs() < 1e-9);
            max_tn = max_tn.max(tn[k].abs());
        }
        assert!(max_tn <= 200.0);
    }

    // The gradient-trained network learned (its weights moved); its diagnostics, which cost a
    // forward pass per step, are computed only when asked for (log.network, tested below).
    let s = &summaries["fel_gradient"].0;
    assert_ne!(s["initial_weights"], s["final_weights"]);
    assert!(s.get("network").is_none(), "{}", s["network"]);
    assert!(summaries["pid"].0.get("network").is_none());

    // The numbers, for the record.
    for (c, (s, _, _)) in &summaries {
        let m = &s["metrics"];
        eprintln!(
            "{c:>13}: RMS e after = {:.3e}, {:.3e} rad; tau_c share = {:.4}, {:.4}",
            rms_e_after(s, 0),
            rms_e_after(s, 1),
            m[0]["tau_c_share_after"].as_f64().unwrap(),
            m[1]["tau_c_share_after"].as_f64().unwrap()
        );
    }
}

#[test]
fn network_csv_splits_the_change_of_tau_n_and_leaves_trajectory_csv_alone() {
    let dir = tempfile::tempdir().unwrap();
    let plain = run(dir.path(), "plain", &["sim.duration_s=1.5"]);
    assert!(!plain.join("network.csv").exists(), "off by default");
    let with = run(
        dir.path(),
        "with",
        &["sim.duration_s=1.5", "log.network=true"],
    );
    let (h_plain, r_plain) = common::read_csv(&plain.join("trajectory.csv"));
    let (h_with, r_with) = common::read_csv(&with.join("trajectory.csv"));
    assert_eq!(h_plain, h_with, "trajectory.csv keeps its columns");
    assert_eq!(
        r_plain, r_with,
        "and the diagnostics change nothing in the run"
    );

    let mut reader = csv::Reader::from_path(with.join("network.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<Vec<f64>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), r_with.len(), "one row per step");
    let tau_n1 = col(&h_with, &r_with, "tau_n1");
    for j in 1..=2 {
        let c = |name: &str| col(&header, &rows, &format!("{name}{j}"));
        let (whole, a, b, sat) = (
            c("dtau_n"),
            c("dtau_n_weights"),
            c("dtau_n_inputs"),
            c("saturated_fraction"),
        );
        assert!(
            whole[0].is_nan() && a[0].is_nan() && b[0].is_nan(),
            "no step before the first"
        );
        for k in 1..rows.len() {
            assert!((a[k] + b[k] - whole[k]).abs() < 1e-12, "joint {j} step {k}");
            assert!((0.0..=1.0).contains(&sat[k]));
        }
        if j == 1 {
            // The whole change is the change of the logged τn.
            for k in 1..rows.len() {
                assert!((whole[k] - (tau_n1[k] - tau_n1[k - 1])).abs() < 1e-12);
            }
        }
    }
    let s = common::summary(&with);
    let net = &s["network"]["joints"][0];
    assert!(net["max_abs_split_residual_nm"].as_f64().unwrap() < 1e-12);
    let w1 = col(&header, &rows, "w1_norm1");
    assert_eq!(net["final_w1_norm"].as_f64().unwrap(), *w1.last().unwrap());
    assert!(s["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .any(|o| o["file"] == "network.csv"));

    // A later run without it removes the stale file.
    let mut cmd = common::smfel();
    cmd.args([
        "run",
        "models/two_link.xml",
        "--no-plots",
        "--no-baseline",
        "--force",
    ])
    .args(["--set", "sim.duration_s=0.5", "--out"])
    .arg(&with);
    assert!(cmd.output().unwrap().status.success());
    assert!(!with.join("network.csv").exists(), "no stale network.csv");
}

/// The learning test the network must pass: learn for 3 s, freeze the weights, run 2 s more.
/// If the network had learned a map from its inputs to the torque the arm needs, the frozen
/// part would track about as well as the learning part. This asserts only that what is
/// reported is consistent with the run's own files, and prints the numbers.
#[test]
fn frozen_weights_after_learning_are_reported_next_to_the_learning_part() {
    let dir = tempfile::tempdir().unwrap();
    let mut lines = Vec::new();
    for (controller, inputs) in [
        ("smfel", r#"["e","de"]"#),
        ("smfel", r#"["e","de","q_des","dq_des"]"#),
        ("fel_gradient", r#"["e","de"]"#),
        ("fel_gradient", r#"["e","de","q_des","dq_des"]"#),
    ] {
        let name = format!("{controller}{}", inputs.len());
        let out = run(
            dir.path(),
            &name,
            &[
                &format!("sim.controller={controller}"),
                "sim.duration_s=5",
                "nn.freeze_after_s=3",
                &format!("nn.inputs={inputs}"),
                "log.network=true",
            ],
        );
        let s = common::summary(&out);
        assert_eq!(s["status"]["state"], "completed");
        assert_eq!(s["network"]["freeze_after_s"].as_f64(), Some(3.0));
        let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
        let t = col(&header, &rows, "t");
        let mut reader = csv::Reader::from_path(out.join("network.csv")).unwrap();
        let nh: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        let nrows: Vec<Vec<f64>> = reader
            .records()
            .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        let mut line = format!("{controller:>12} {inputs:<28}");
        for j in 0..2 {
            let e = col(&header, &rows, &format!("e{}", j + 1));
            let learning = rms((0..rows.len())
                .filter(|&k| t[k] >= 1.0 && t[k] < 3.0)
                .map(|k| e[k]));
            let frozen = rms((0..rows.len()).filter(|&k| t[k] >= 3.0).map(|k| e[k]));
            let net = &s["network"]["joints"][j];
            let reported = |k: &str| net[k].as_f64().unwrap();
            assert!((reported("learning_rms_e_rad") - learning).abs() <= 1e-12 * learning);
            assert!((reported("frozen_rms_e_rad") - frozen).abs() <= 1e-12 * frozen);
            // Frozen means frozen: after the first frozen step, τn moves only with its inputs.
            let a = col(&nh, &nrows, &format!("dtau_n_weights{}", j + 1));
            for k in 0..nrows.len() {
                if t[k] > 3.0 + 1.5e-3 {
                    assert!(a[k].abs() < 1e-12, "{name} joint {} at t = {}", j + 1, t[k]);
                }
            }
            line += &format!(
                " | joint {}: RMS e learning {:.3e}, frozen {:.3e} rad; tau_c share {:.3} -> {:.3}; saturated {:.2}",
                j + 1,
                learning,
                frozen,
                reported("learning_tau_c_share"),
                reported("frozen_tau_c_share"),
                reported("mean_saturated_fraction_after"),
            );
        }
        lines.push(line);
    }
    for line in lines {
        eprintln!("{line}");
    }
}

#[test]
fn bad_ablation_keys_are_refused_naming_the_key() {
    for (set, key) in [
        ("nn.eta=-1", "nn.eta"),
        ("smc.phi=0", "smc.phi"),
        ("smc.gain=[1, -1]", "smc.gain[1]"),
        ("pid.ki=nan", "pid.ki"),
        ("nn.freeze_after_s=-2", "nn.freeze_after_s"),
        ("pid.kii=3", "pid.kii"),
    ] {
        let out = common::run(&["run", "models/two_link.xml", "--no-plots", "--set", set]);
        assert_ne!(out.status.code(), Some(0), "{set}");
        let err = common::stderr(&out);
        assert!(err.contains(key), "{set}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn the_network_figure_is_drawn_from_network_csv_only_when_it_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let run_plots = |name: &str, sets: &[&str]| {
        let out = dir.path().join(name);
        let mut cmd = common::smfel();
        cmd.args(["run", "models/two_link.xml", "--no-baseline", "--out"])
            .arg(&out);
        for s in sets {
            cmd.arg("--set").arg(s);
        }
        let result = cmd.output().expect("smfel runs");
        assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
        out
    };
    let with = run_plots("with", &["sim.duration_s=0.5", "log.network=true"]);
    let png = std::fs::read(with.join("network.png")).expect("network.png");
    assert_eq!(&png[1..4], b"PNG");
    // One row of panels per joint: 60 + 380 · 2 pixels high (IHDR height, big-endian).
    let height = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
    assert_eq!(height, 60 + 380 * 2);
    let s = common::summary(&with);
    assert!(s["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .any(|o| o["file"] == "network.png" && o["state"] == "written"));
    let plain = run_plots("plain", &["sim.duration_s=0.5"]);
    assert!(!plain.join("network.png").exists());
}
