//! The claims a control engineer checks before trusting the table (bounded torque, no
//! chattering, weights that settle, tracking at the end no worse than PD alone), judged
//! through the binary from the runs' own files: they pass on the short default run and on the
//! bounded runs. (That they read FAIL on the 30 s default run, whose torque chatters at kN·m
//! while the paper's claims still pass, is tested on the same run in `tests/robust.rs`.)

mod common;

use std::path::{Path, PathBuf};

use serde_json::Value;
use smfel::report::ClaimId;

/// `smfel run models/two_link.xml --no-plots ARGS` into `dir/name`; its summary.
fn run(dir: &Path, name: &str, args: &[&str]) -> (PathBuf, Value) {
    let out = dir.join(name);
    let mut all = vec![
        "run",
        "models/two_link.xml",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let result = common::run(&all);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let summary = common::summary(&out);
    (out, summary)
}

const TORQUE: [ClaimId; 2] = [ClaimId::BoundedTorque, ClaimId::NoChattering];
const WEIGHTS: ClaimId = ClaimId::WeightsSettle;
const END: ClaimId = ClaimId::EndOfRun;
const NEW: [ClaimId; 4] = [TORQUE[0], TORQUE[1], WEIGHTS, END];

fn metric(summary: &Value, j: usize, key: &str) -> f64 {
    summary["metrics"][j][key]
        .as_f64()
        .unwrap_or_else(|| panic!("metrics[{j}].{key} = {}", summary["metrics"][j][key]))
}

#[test]
fn the_short_default_run_has_a_bounded_smooth_torque_as_its_csv_shows() {
    let dir = tempfile::tempdir().unwrap();
    let (out, summary) = run(dir.path(), "run", &[]);
    let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for joint in [1u64, 2] {
        let j = joint as usize - 1;
        for id in NEW {
            assert_eq!(common::claim(&summary, id, joint)["pass"], true, "{id}");
        }
        // max |τ| and std(Δτ) after the transient, from the CSV's τ column.
        let tau: Vec<f64> = rows
            .iter()
            .filter(|r| r[col("t")] >= 1.0)
            .map(|r| r[col(&format!("tau{joint}"))])
            .collect();
        let max = tau.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        let d: Vec<f64> = tau.windows(2).map(|w| w[1] - w[0]).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let std = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        // (The CSV logs the command, the metrics the torque the motor applies: equal to the
        // rounding of the actuator's gear.)
        let got = metric(&summary, j, "max_abs_tau_after_nm");
        assert!((got - max).abs() < 1e-12 * max, "{got} vs {max}");
        let got = metric(&summary, j, "std_dtau_after_nm");
        assert!((got - std).abs() < 1e-9 * std, "{got} vs {std}");
        // τ* is the arm's torque along the reference, not zero and not PD-sized.
        let ideal = metric(&summary, j, "max_abs_tau_ideal_nm");
        assert!(max <= 2.0 * ideal && ideal > 10.0, "{max} vs {ideal}");
        // The RMS of e over the last 10 % (0.4 s), from the CSV too.
        let e: Vec<f64> = rows
            .iter()
            .filter(|r| r[col("t")] >= 3.6 - 1e-9)
            .map(|r| r[col(&format!("e{joint}"))])
            .collect();
        assert_eq!(e.len(), 400);
        let got = metric(&summary, j, "rms_e_end_rad");
        assert!((got - common::rms(e.into_iter())).abs() < 1e-15);
        // The weight norm at the end is that of the final weights the summary records.
        let w = &summary["final_weights"][j];
        let frob = |v: &Value| -> f64 {
            v.as_array()
                .unwrap()
                .iter()
                .flat_map(|x| match x.as_array() {
                    Some(row) => row.iter().map(|y| y.as_f64().unwrap()).collect(),
                    None => vec![x.as_f64().unwrap()],
                })
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
        };
        let (w1, w2) = (frob(&w["w1"]), frob(&w["w2"]));
        assert!((metric(&summary, j, "w1_norm_at_end") - w1).abs() < 1e-9 * w1);
        assert!((metric(&summary, j, "w2_norm_at_end") - w2).abs() < 1e-9 * w2);
    }
}

#[test]
fn bounded_runs_pass_every_new_claim_that_applies() {
    let dir = tempfile::tempdir().unwrap();
    // The gradient-trained network over 30 s: all four pass, the weights move by a few %.
    let (_, gradient) = run(
        dir.path(),
        "gradient",
        &["--duration", "30", "--set", "sim.controller=fel_gradient"],
    );
    // The bias integrator over 30 s: it has no weights, so that claim reads n/a, with why.
    let (_, integrator) = run(
        dir.path(),
        "integrator",
        &["--duration", "30", "--set", "sim.controller=integrator"],
    );
    for joint in [1u64, 2] {
        for id in NEW {
            assert_eq!(common::claim(&gradient, id, joint)["pass"], true, "{id}");
        }
        for id in [TORQUE[0], TORQUE[1], END] {
            assert_eq!(common::claim(&integrator, id, joint)["pass"], true, "{id}");
        }
        let w = common::claim(&integrator, WEIGHTS, joint);
        assert!(w["pass"].is_null());
        assert_eq!(w["this_run"], "n/a (integrator has no weights)");
        // The smooth runs sit close to the ideal torque: well inside both factors.
        for s in [&gradient, &integrator] {
            let j = joint as usize - 1;
            let r = metric(s, j, "std_dtau_after_nm") / metric(s, j, "std_dtau_ideal_nm");
            assert!(r < 5.0, "std ratio {r}");
        }
    }
}

#[test]
fn missing_evidence_reads_na_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    // An elbow spring: MuJoCo runs it, the analytic model refuses it, so there is no τ*.
    let model = common::variant(
        dir.path(),
        "spring.xml",
        r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#,
        r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0" stiffness="1"/>"#,
    );
    let out = dir.path().join("spring");
    let result = common::run(&[
        "run",
        model.to_str().unwrap(),
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let summary = common::summary(&out);
    for joint in [1u64, 2] {
        for id in TORQUE {
            let c = common::claim(&summary, id, joint);
            assert!(c["pass"].is_null(), "{c}");
            assert!(c["this_run"].as_str().unwrap().contains("stiffness"), "{c}");
        }
        assert!(summary["metrics"][joint as usize - 1]["max_abs_tau_ideal_nm"].is_null());
        // The rest is judged as usual.
        assert_eq!(common::claim(&summary, WEIGHTS, joint)["pass"], true);
    }
    // 1.5 s is shorter than 2 × the 1 s transient: no weight verdict; without the baseline no
    // end-of-run verdict.
    let (_, short) = run(dir.path(), "short", &["--duration", "1.5", "--no-baseline"]);
    for joint in [1u64, 2] {
        let w = common::claim(&short, WEIGHTS, joint);
        assert!(w["pass"].is_null());
        assert!(
            w["this_run"].as_str().unwrap().contains("2 × transient"),
            "{w}"
        );
        let end = common::claim(&short, END, joint);
        assert!(end["pass"].is_null());
        assert!(
            end["this_run"].as_str().unwrap().contains("baseline"),
            "{end}"
        );
        assert_eq!(common::claim(&short, TORQUE[0], joint)["pass"], true);
    }
}

#[test]
fn a_run_too_short_for_its_transient_judges_no_claim() {
    // One control step, and a run that stops half-way through the transient: condition (11)
    // measured B_τ̇ = 0 over one step ("α = 300 vs 0"), and the end window held the transient
    // itself ("0.000 vs 0.000 mrad"); both read pass before. Now every claim reads n/a, with
    // the reason.
    let dir = tempfile::tempdir().unwrap();
    for (name, duration) in [("one_step", "0.001"), ("half", "0.5")] {
        let (_, summary) = run(dir.path(), name, &["--duration", duration]);
        let claims = summary["claims"].as_array().unwrap();
        assert_eq!(
            claims.len(),
            18,
            "{name}: nine claims per joint: {claims:?}"
        );
        for c in claims {
            assert!(c["pass"].is_null(), "{name}: {c}");
        }
        for c in claims {
            let this_run = c["this_run"].as_str().unwrap();
            assert!(this_run.starts_with("n/a ("), "{name}: {c}");
        }
        for joint in [1, 2] {
            for id in [
                ClaimId::Condition11,
                ClaimId::EndOfRun,
                ClaimId::TauCEliminated,
            ] {
                let c = common::claim(&summary, id, joint);
                let this_run = c["this_run"].as_str().unwrap();
                assert!(this_run.contains("before the transient"), "{name}: {c}");
            }
        }
    }
}
