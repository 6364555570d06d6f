//! The paper's experiment on the MuJoCo plant, judged from the run's own output files.

mod common;

use common::rms;

use std::path::Path;

use smfel::report::ClaimId;

const COLUMNS: &str = "t,q1,q2,dq1,dq2,q_des1,q_des2,dq_des1,dq_des2,e1,e2,de1,de2,tau_c1,tau_c2,tau_n1,tau_n2,tau1,tau2,s_p1,s_p2";

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn run_preset(out: &Path, extra: &[&str]) {
    let mut args = vec!["run", "models/two_link.xml", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let result = common::run(&args);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
}

#[test]
fn default_preset_reproduces_the_papers_claims_on_mujoco() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    run_preset(&out, &[]);

    let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
    assert_eq!(header.join(","), COLUMNS);
    assert_eq!(rows.len(), 4000, "4 s at 1 ms");
    let summary = common::summary(&out);
    assert_eq!(summary["plant"], "mujoco");
    assert_eq!(summary["status"]["state"], "completed");
    assert_eq!(summary["config"]["nn"]["hidden"], 5);

    // Start at rest at q_des(0); the log's columns agree with one another.
    let (t, q1, qd1, e1, tc1, tn1, tau1) = (
        col(&header, "t"),
        col(&header, "q1"),
        col(&header, "q_des1"),
        col(&header, "e1"),
        col(&header, "tau_c1"),
        col(&header, "tau_n1"),
        col(&header, "tau1"),
    );
    assert_eq!(rows[0][q1], rows[0][qd1]);
    assert_eq!(rows[0][col(&header, "dq1")], 0.0);
    for r in &rows {
        assert_eq!(r[e1], r[qd1] - r[q1]);
        assert!(
            (r[tau1] - (r[tc1] - r[tn1])).abs() <= 1e-12 * r[tc1].abs().max(r[tn1].abs()).max(1.0)
        );
    }

    // After t = 1 s: RMS tracking error < 5 mrad and RMS(τc) < 10 % of RMS(τ) on each joint.
    let after: Vec<&Vec<f64>> = rows.iter().filter(|r| r[t] >= 1.0).collect();
    for j in 1..=2 {
        let (e, tc, tau) = (
            col(&header, &format!("e{j}")),
            col(&header, &format!("tau_c{j}")),
            col(&header, &format!("tau{j}")),
        );
        let rms_e = rms(after.iter().map(|r| r[e]));
        let share = rms(after.iter().map(|r| r[tc])) / rms(after.iter().map(|r| r[tau]));
        assert!(rms_e < 5e-3, "joint {j}: RMS e = {rms_e} rad");
        assert!(share < 0.10, "joint {j}: RMS τc / RMS τ = {share}");
        // The summary reports the same figures the CSV shows.
        let m = &summary["metrics"][j - 1];
        assert!((m["rms_e_after_rad"].as_f64().unwrap() - rms_e).abs() < 1e-12);
        assert!((m["tau_c_share_after"].as_f64().unwrap() - share).abs() < 1e-12);
        // The network took over: τn carries most of the torque.
        let tn = col(&header, &format!("tau_n{j}"));
        assert!(rms(after.iter().map(|r| r[tn])) > 0.9 * rms(after.iter().map(|r| r[tau])));
    }

    // The qualitative claims, as the summary states them: a transient of a fraction of a
    // second, then s_p = 0 attracting (versus PD alone with the same gains).
    let claims = summary["claims"].as_array().unwrap();
    let verdict = |id: ClaimId, joint: u64| {
        claims
            .iter()
            .find(|c| {
                ClaimId::of_text(c["claim"].as_str().unwrap()) == Some(id) && c["joint"] == joint
            })
            .unwrap_or_else(|| panic!("claim {id} joint {joint}"))["pass"]
            .clone()
    };
    for joint in [1, 2] {
        assert_eq!(verdict(ClaimId::TauCEliminated, joint), true);
        assert_eq!(verdict(ClaimId::SlidingSurface, joint), true);
        let elim = summary["metrics"][joint as usize - 1]["tau_c_eliminated_from_s"]
            .as_f64()
            .unwrap();
        assert!(
            elim < 1.0,
            "joint {joint}: τc eliminated only from {elim} s"
        );
    }
    let baseline = &summary["baseline"]["metrics"];
    for j in 0..2 {
        let pd = baseline[j]["rms_e_after_rad"].as_f64().unwrap();
        let ours = summary["metrics"][j]["rms_e_after_rad"].as_f64().unwrap();
        assert!(
            ours < 0.2 * pd,
            "joint {}: smfel {ours} vs PD alone {pd}",
            j + 1
        );
    }

    // The README's finding on Theorem 2.2: condition (11) fails on the default run, by far,
    // and B_τ̇ alone exceeds α, so no bound (12) is reported; the hitting time is measured.
    for j in 0..2 {
        let th = &summary["theorem"][j];
        let rhs = th["condition_11_rhs"].as_f64().unwrap();
        assert!(rhs > 10.0 * 300.0, "joint {}: rhs of (11) = {rhs}", j + 1);
        assert_eq!(th["condition_11_holds"], false);
        assert!(th["bounds"]["b_taudot"].as_f64().unwrap() > 300.0);
        assert!(th["hitting_time_bound_12_s"].is_null());
        assert!(th["hitting_time_measured_s"].as_f64().is_some());
    }

    // Weights in the documented layout: w1 is hidden × (inputs + bias), w2 is hidden + bias.
    for key in ["initial_weights", "final_weights"] {
        let w = summary[key].as_array().unwrap();
        assert_eq!(w.len(), 2);
        assert_eq!(w[0]["w1"].as_array().unwrap().len(), 5);
        assert_eq!(w[0]["w1"][0].as_array().unwrap().len(), 3);
        assert_eq!(w[0]["w2"].as_array().unwrap().len(), 6);
    }
    assert_ne!(summary["initial_weights"], summary["final_weights"]);

    // The figures are real PNGs of a readable size.
    for png in ["fig4_tracking.png", "fig5_phase.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
        let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        assert!(width >= 1200, "{png} is {width} px wide");
        assert!(bytes.len() > 50_000, "{png} has content");
    }
}

#[test]
fn paper_preset_alpha_25_does_not_let_the_network_take_over() {
    // The finding the README reports: with the paper's α = 25 the PD still carries a large
    // share of the torque on this plant.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    run_preset(&out, &["--config", "configs/paper.toml", "--no-plots"]);
    let summary = common::summary(&out);
    assert_eq!(summary["config"]["nn"]["alpha"], 25.0);
    let shares: Vec<f64> = (0..2)
        .map(|j| summary["metrics"][j]["tau_c_share_after"].as_f64().unwrap())
        .collect();
    assert!(shares.iter().all(|s| *s > 0.2), "τc shares {shares:?}");
}

#[test]
fn analytic_plant_runs_the_same_experiment_to_the_same_result() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("mujoco"), dir.path().join("analytic"));
    run_preset(&a, &["--no-plots", "--duration", "2"]);
    run_preset(
        &b,
        &["--no-plots", "--duration", "2", "--plant", "analytic"],
    );
    let (_, ra) = common::read_csv(&a.join("trajectory.csv"));
    let (_, rb) = common::read_csv(&b.join("trajectory.csv"));
    assert_eq!(ra.len(), rb.len());
    let worst = common::nan_max(
        ra.iter()
            .zip(&rb)
            .flat_map(|(x, y)| [(x[1] - y[1]).abs(), (x[2] - y[2]).abs()]),
    );
    // Closed loop with learning amplifies round-off, but the plants are the same ODE
    // (observed: 1e-13 rad with the chain model).
    assert!(worst < 1e-9, "closed-loop q differs by {worst} rad");
    assert_eq!(common::summary(&b)["plant"], "analytic");
}

#[test]
fn classical_alternatives_rank_as_the_readme_says() {
    // PD alone, computed torque with the exact model and with a 20 % mass error, and the
    // paper's scheme, all on MuJoCo with the same gains and reference.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let result = common::run(&[
        "sweep",
        "--param",
        "sim.controller",
        "--values",
        "smfel,pd,computed_torque",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let wrong = dir.path().join("cmp_wrong");
    let result = common::run(&[
        "sweep",
        "--param",
        "sim.controller",
        "--values",
        "computed_torque",
        "--set",
        "computed_torque.mass_scale=[0.8, 1.2]",
        "--out",
        wrong.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let rms = |folder: &Path, j: usize| {
        common::summary(folder)["metrics"][j]["rms_e_after_rad"]
            .as_f64()
            .unwrap()
    };
    let (smfel, pd, ct, ct_wrong) = (
        out.join("sim.controller=smfel"),
        out.join("sim.controller=pd"),
        out.join("sim.controller=computed_torque"),
        wrong.join("sim.controller=computed_torque"),
    );
    for j in 0..2 {
        assert!(
            rms(&ct, j) < 1e-4,
            "exact computed torque tracks to 0.1 mrad"
        );
        assert!(
            rms(&ct_wrong, j) > 10.0 * rms(&ct, j),
            "a wrong model costs accuracy"
        );
        assert!(
            rms(&smfel, j) < 0.1 * rms(&pd, j),
            "the network beats PD alone"
        );
    }
    // On joint 2 the model-free scheme beats computed torque with a 20 % mass error.
    assert!(rms(&smfel, 1) < rms(&ct_wrong, 1));
    assert_eq!(
        common::summary(&ct)["config"]["sim"]["controller"],
        "computed_torque"
    );
}

#[test]
fn the_default_run_is_byte_identical_to_the_two_link_pipeline_it_replaced() {
    // tests/golden/two_link_default_rows.csv: the header, every 100th row and the last row of
    // `smfel run models/two_link.xml` as written by the two-link-only pipeline (commit adbf582)
    // before the N-joint restructuring, on MuJoCo 2.2.2. The same rows must come out, to the
    // byte: same reference, PD, network, law, seeded weights, engine steps and number format.
    let golden = include_str!("golden/two_link_default_rows.csv");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    run_preset(&out, &["--no-plots", "--no-baseline"]);
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4001);
    let mut expected = golden.lines();
    assert_eq!(lines[0], expected.next().unwrap(), "header");
    let picked: Vec<&str> = (0..4000)
        .step_by(100)
        .map(|k| lines[1 + k])
        .chain([lines[4000]])
        .collect();
    for (k, (got, want)) in picked.iter().zip(expected).enumerate() {
        assert_eq!(*got, want, "sampled row {k}");
    }
}

#[test]
fn the_papers_alpha_25_passes_the_papers_claims_with_a_wider_network_on_five_seeds() {
    // configs/paper_wide.toml: α = 25 as in the paper, 200 hidden neurons in ±1 (the README's
    // α map). Every claim of the paper's section III passes on seeds 1 to 5.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wide");
    let result = common::run(&[
        "sweep",
        "--config",
        "configs/paper_wide.toml",
        "--param",
        "nn.seed",
        "--values",
        "1,2,3,4,5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));

    for seed in 1..=5 {
        let summary = common::summary(&out.join(format!("nn.seed={seed}")));
        assert_eq!(summary["config"]["nn"]["alpha"], 25.0);
        assert_eq!(summary["config"]["nn"]["hidden"], 200);
        for c in summary["claims"].as_array().unwrap() {
            let id = ClaimId::of_text(c["claim"].as_str().unwrap());
            if id.is_some_and(ClaimId::is_papers) {
                assert_eq!(c["pass"], true, "seed {seed}: {c}");
            }
        }
    }
}
