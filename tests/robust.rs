//! Learning that stays bounded: the robust variants of law (10) (`[nn.robust]`) on the paper
//! arm on MuJoCo, judged from the runs' own files (`seconds.csv`, `summary.json`) over 30 s,
//! long enough for the paper's law to drift into its chatter: the paper's law fails all four
//! properties of the issue on both joints (default network), and on the wide network of
//! `configs/paper_wide.toml` its ‖W1‖ already drifts; `configs/robust.toml` meets what it
//! claims (bounded torque, tracking, τc share, ‖w2‖ settled, on both joints) and keeps its
//! weights inside its design bounds; the projection alone meets the weight property. With every term at a no-op value the general
//! path of the robust law is law (10) to the byte. Bad `[nn.robust]` values are refused
//! naming the key.

mod common;

use std::path::{Path, PathBuf};

use serde_json::Value;
use smfel::report::ClaimId;

/// `smfel run models/two_link.xml` for `seconds` s with seconds.csv and `args`, into `dir/name`.
fn run(dir: &Path, name: &str, seconds: &str, args: &[&str]) -> (PathBuf, Value) {
    run_with(dir, name, seconds, args, false)
}

/// [`run`], with the PD-alone baseline if `baseline`.
fn run_with(
    dir: &Path,
    name: &str,
    seconds: &str,
    args: &[&str],
    baseline: bool,
) -> (PathBuf, Value) {
    let out = dir.join(name);
    let mut all = vec!["run", "models/two_link.xml", "--no-plots"];
    if !baseline {
        all.push("--no-baseline");
    }
    all.extend_from_slice(&[
        "--duration",
        seconds,
        "--set",
        "log.seconds=true",
        "--out",
        out.to_str().unwrap(),
    ]);
    all.extend_from_slice(args);
    let result = common::run(&all);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let summary = common::summary(&out);
    (out, summary)
}

/// One joint's four properties read straight from seconds.csv: (‖W1‖ and ‖w2‖ change from
/// half the run to its end, max |τ| from 1 s on over max |τ*|, RMS e over the last 10 s,
/// the largest per-second τc share from 1 s on).
struct Props {
    w1_change: f64,
    w2_change: f64,
    torque_ratio: f64,
    end_rms_e_rad: f64,
    max_share: f64,
    max_tau_after_nm: f64,
}

fn props(out: &Path, summary: &Value, joint: usize, duration: f64) -> Props {
    let (header, rows) = common::read_csv(&out.join("seconds.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| r[col("joint")] == joint as f64)
        .collect();
    assert_eq!(rows.len() as f64, duration, "one row per second");
    assert!(rows.iter().all(|r| r[col("steps")] == 1000.0));
    let at_end = |r: &Vec<f64>| r[col("t_s")] + 1.0;
    let mid = rows.iter().find(|r| at_end(r) == duration / 2.0).unwrap();
    let last = rows.last().unwrap();
    let after: Vec<_> = rows.iter().filter(|r| r[col("t_s")] >= 1.0).collect();
    let max = |k: &str| after.iter().map(|r| r[col(k)]).fold(0.0, f64::max);
    let end: Vec<f64> = rows
        .iter()
        .filter(|r| r[col("t_s")] >= duration - 10.0)
        .map(|r| r[col("rms_e_rad")])
        .collect();
    assert_eq!(end.len(), 10);
    let ideal = summary["metrics"][joint - 1]["max_abs_tau_ideal_nm"]
        .as_f64()
        .unwrap();
    Props {
        w1_change: last[col("w1_norm")] / mid[col("w1_norm")] - 1.0,
        w2_change: last[col("w2_norm")] / mid[col("w2_norm")] - 1.0,
        torque_ratio: max("max_abs_tau_nm") / ideal,
        end_rms_e_rad: (end.iter().map(|e| e * e).sum::<f64>() / 10.0).sqrt(),
        max_share: max("tau_c_share"),
        max_tau_after_nm: max("max_abs_tau_nm"),
    }
}

impl Props {
    fn weights(&self) -> bool {
        self.w1_change.abs() <= 0.05 && self.w2_change.abs() <= 0.05
    }
    fn torque(&self) -> bool {
        self.torque_ratio <= 2.0
    }
    fn tracking(&self) -> bool {
        self.end_rms_e_rad < 2e-3
    }
    fn share(&self) -> bool {
        self.max_share < 0.1
    }
}

fn metric(summary: &Value, j: usize, key: &str) -> f64 {
    summary["metrics"][j][key].as_f64().unwrap()
}

/// The claim starting with `prefix` for `joint` (1-based).
#[test]
fn over_30_s_the_paper_law_drifts_and_the_robust_preset_keeps_what_it_claims() {
    let dir = tempfile::tempdir().unwrap();
    // The paper's run with its PD-alone baseline: the claims' 30 s run too.
    let (paper_out, paper) = run_with(dir.path(), "paper", "30", &[], true);
    let (robust_out, robust) = run(
        dir.path(),
        "robust",
        "30",
        &["--config", "configs/robust.toml"],
    );
    let (wide_out, wide) = run(
        dir.path(),
        "wide",
        "30",
        &["--config", "configs/paper_wide.toml"],
    );
    let (proj_out, proj) = run(
        dir.path(),
        "projection",
        "30",
        &[
            "--set",
            "nn.robust.projection_b_w1=0.5",
            "--set",
            "nn.robust.projection_b_w2=50",
        ],
    );
    for joint in [1, 2] {
        let p = props(&paper_out, &paper, joint, 30.0);
        assert!(
            !p.weights() && !p.torque() && !p.tracking() && !p.share(),
            "joint {joint}: the paper's law fails all four: W {:+.2} / {:+.2}, τ {:.1}x, \
             e {:.2e}, share {:.3}",
            p.w1_change,
            p.w2_change,
            p.torque_ratio,
            p.end_rms_e_rad,
            p.max_share
        );
        // The claims a control engineer checks read FAIL for torque and weights: over 30 s the
        // weights drift and the torque chatters at kN·m, and yet the τc share stays under 10 %
        // (τn chatters as much as τ) and the last 10 % of the run still tracks no worse than
        // PD alone.
        let j = joint - 1;
        for id in [ClaimId::TauCShare, ClaimId::EndOfRun] {
            assert_eq!(
                common::claim(&paper, id, joint as u64)["pass"],
                true,
                "{id}"
            );
        }
        for id in [
            ClaimId::BoundedTorque,
            ClaimId::NoChattering,
            ClaimId::WeightsSettle,
        ] {
            assert_eq!(
                common::claim(&paper, id, joint as u64)["pass"],
                false,
                "{id}"
            );
        }
        let max = metric(&paper, j, "max_abs_tau_after_nm");
        assert!(max > 1000.0, "joint {joint}: max |τ| = {max} N m");
        let ratio = metric(&paper, j, "std_dtau_after_nm") / metric(&paper, j, "std_dtau_ideal_nm");
        assert!(ratio > 1e3, "joint {joint}: std(Δτ) / std(Δτ*) = {ratio}");
        assert!(metric(&paper, j, "w1_norm_growth_last_quarter") > 0.05);

        // The per-second record is not aliased: its max over seconds is the run's max (up
        // to serde_json's parsing, which is not exactly round-trip).
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
        let whole = metric(&paper, joint - 1, "max_abs_tau_after_nm");
        assert!(
            same(p.max_tau_after_nm, whole),
            "{} vs {whole}",
            p.max_tau_after_nm
        );

        // The paper's law on the wide network: ‖W1‖ drifts (into the chatter that a 600 s run
        // shows), while the other three still hold at 30 s.
        let w = props(&wide_out, &wide, joint, 30.0);
        assert!(
            w.w1_change > 0.2,
            "joint {joint}: wide: W1 {:+.3}",
            w.w1_change
        );

        let r = props(&robust_out, &robust, joint, 30.0);
        assert!(
            r.torque() && r.tracking() && r.share() && r.w2_change.abs() <= 0.05,
            "joint {joint}: robust.toml: τ {:.2}x, e {:.2e}, share {:.3}, w2 {:+.3}",
            r.torque_ratio,
            r.end_rms_e_rad,
            r.max_share,
            r.w2_change
        );
        let whole = metric(&robust, joint - 1, "max_abs_tau_after_nm");
        assert!(
            same(r.max_tau_after_nm, whole),
            "{} vs {whole}",
            r.max_tau_after_nm
        );
        // Its weights stay within the projection's design bounds, so condition (11) is
        // evaluated with them; it asks for far more than the preset's α = 25 (B_τ̇ alone exceeds it).
        let design = &robust["theorem"][joint - 1]["design"];
        assert_eq!(design["measured_within_design"], true);
        assert_eq!(
            (design["b_w1"].as_f64(), design["b_w2"].as_f64()),
            (Some(4.0), Some(2.0))
        );
        assert_eq!(design["weight_factor"].as_f64(), Some(200.0 * 4.0 * 2.0));
        assert_eq!(design["holds"], false);
        let b = &robust["theorem"][joint - 1]["bounds"];
        assert!(b["b_w1"].as_f64().unwrap() <= 4.0 * (1.0 + 1e-12));
        assert!(b["b_w2"].as_f64().unwrap() <= 2.0);
        let required = 1600.0 * b["b_xdot"].as_f64().unwrap() + b["b_taudot"].as_f64().unwrap();
        let got = design["alpha_required"].as_f64().unwrap();
        assert!(
            (got - required).abs() <= 1e-12 * required,
            "{got} vs {required}"
        );
        assert!(paper["theorem"][joint - 1].get("design").is_none());

        // The projection alone onto small balls holds the weight norms still.
        let q = props(&proj_out, &proj, joint, 30.0);
        assert!(
            q.weights(),
            "joint {joint}: projection: W {:+.4} / {:+.4}",
            q.w1_change,
            q.w2_change
        );
        assert_eq!(
            proj["theorem"][joint - 1]["design"]["measured_within_design"],
            true
        );
    }
}

#[test]
fn the_general_robust_path_with_no_op_terms_is_law_10_to_the_byte() {
    // Zero leakage and a projection onto balls far beyond any weight take the general path of
    // the robust law (not the shortcut to law (10)); the trajectory must not change by a bit.
    let dir = tempfile::tempdir().unwrap();
    let (a, _) = run(dir.path(), "paper", "2", &[]);
    let (b, summary) = run(
        dir.path(),
        "noop",
        "2",
        &[
            "--set",
            "nn.robust.e_mod_kappa=0",
            "--set",
            "nn.robust.projection_b_w1=1e12",
            "--set",
            "nn.robust.projection_b_w2=1e12",
        ],
    );
    let read = |p: &Path| std::fs::read(p.join("trajectory.csv")).unwrap();
    assert!(read(&a) == read(&b), "trajectory.csv differs");
    assert_eq!(
        summary["config"]["nn"]["robust"]["projection_b_w1"].as_f64(),
        Some(1e12)
    );
}

#[test]
fn bad_robust_keys_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["nn.robust.dead_zone_nm=-1"], "nn.robust.dead_zone_nm"),
        (&["nn.robust.e_mod_kappa=nan"], "nn.robust.e_mod_kappa"),
        (&["nn.robust.sigma=inf"], "nn.robust.sigma"),
        (&["nn.robust.sigma=1"], "nn.robust.sigma_w1_radius"),
        (
            &["nn.robust.sigma=1", "nn.robust.sigma_w1_radius=2"],
            "nn.robust.sigma_w2_radius",
        ),
        (
            &["nn.robust.sigma_w1_radius=0"],
            "nn.robust.sigma_w1_radius",
        ),
        (
            &["nn.robust.projection_b_w1=3"],
            "nn.robust.projection_b_w2",
        ),
        (
            &["nn.robust.projection_b_w1=0", "nn.robust.projection_b_w2=1"],
            "nn.robust.projection_b_w1",
        ),
        (
            &[
                "nn.robust.projection_b_w1=1",
                "nn.robust.projection_b_w2=-2",
            ],
            "nn.robust.projection_b_w2",
        ),
        (&["nn.robust.alpha_gamma=1"], "nn.robust.alpha_nu"),
        (
            &[
                "nn.robust.alpha_gamma=1",
                "nn.robust.alpha_nu=0.1",
                "nn.robust.alpha_min=500",
                "nn.robust.alpha_max=400",
            ],
            "nn.robust.alpha_min",
        ),
        (
            &[
                "nn.robust.alpha_gamma=1",
                "nn.robust.alpha_nu=0.1",
                "nn.robust.alpha_min=400",
                "nn.robust.alpha_max=500",
            ],
            "nn.robust.alpha_min",
        ),
        (&["nn.robust.bogus=1"], "nn.robust.bogus"),
        (
            &["nn.robust.dead_zone_nm=\"wide\""],
            "nn.robust.dead_zone_nm",
        ),
        (&["log.seconds=3"], "log.seconds"),
    ];
    for (sets, key) in cases {
        let out = dir.path().join("out");
        let mut args = vec![
            "run",
            "models/two_link.xml",
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ];
        for s in *sets {
            args.extend(["--set", s]);
        }
        let result = common::run(&args);
        common::assert_clean_error(&result, 2, &[key]);
        assert!(!out.exists(), "{sets:?}: nothing written");
    }
}

/// Actuator limits and wind-up: with each motor limited to 1.2 × the largest torque the
/// reference needs (the `actuator` scenario, applied in the engine), law (10)'s 30 s drift
/// turns into switching between the limits (saturated a large share of the time, weights still
/// growing), while `configs/robust.toml` saturates only in the transient.
#[test]
fn under_a_torque_limit_the_paper_law_winds_up_and_the_robust_preset_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let limit = "scenario.actuator.torque_limit_nm=[96.4, 29.6]";
    let (_, paper) = run(dir.path(), "paper", "30", &["--set", limit]);
    let (_, robust) = run(
        dir.path(),
        "robust",
        "30",
        &["--config", "configs/robust.toml", "--set", limit],
    );
    let share = |s: &Value, j: usize| s["scenarios"]["saturation_share"][j].as_f64().unwrap();
    for j in 0..2 {
        // The applied torque never leaves the limit.
        let max_tau = metric(&paper, j, "max_abs_tau_after_nm");
        assert!(
            max_tau <= [96.4, 29.6][j] * (1.0 + 1e-12),
            "joint {j}: {max_tau}"
        );
        assert!(
            share(&paper, j) > 0.2,
            "paper law, joint {j}: {}",
            share(&paper, j)
        );
        assert!(
            metric(&paper, j, "w1_norm_growth_last_quarter") > 0.05,
            "the paper law's weights keep growing against the limit"
        );
        assert!(
            share(&robust, j) < 0.01,
            "robust preset, joint {j}: {}",
            share(&robust, j)
        );
        assert!(metric(&robust, j, "rms_e_after_rad") < 2e-3);
    }
}

/// The diagnostics log α(k): the configured α for law (10), the adapted one, within its
/// limits and moving, under adaptive α.
#[test]
fn network_csv_logs_alpha_fixed_for_law_10_and_adapted_within_its_limits() {
    let dir = tempfile::tempdir().unwrap();
    let alpha_columns = |out: &Path| {
        let (header, rows) = common::read_csv(&out.join("network.csv"));
        let k = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (a1, a2) = (k("alpha1"), k("alpha2"));
        rows.iter()
            .map(|r| (r[a1], r[a2]))
            .collect::<Vec<(f64, f64)>>()
    };
    let (paper, _) = run(dir.path(), "paper", "1", &["--set", "log.network=true"]);
    assert!(alpha_columns(&paper)
        .iter()
        .all(|&(a, b)| a == 300.0 && b == 300.0));
    let (adaptive, _) = run(
        dir.path(),
        "adaptive",
        "3",
        &[
            "--set",
            "log.network=true",
            "--set",
            "nn.robust.alpha_gamma=100",
            "--set",
            "nn.robust.alpha_nu=0.02",
            "--set",
            "nn.robust.alpha_min=50",
            "--set",
            "nn.robust.alpha_max=600",
        ],
    );
    let alphas = alpha_columns(&adaptive);
    assert!(alphas
        .iter()
        .all(|&(a, b)| (50.0..=600.0).contains(&a) && (50.0..=600.0).contains(&b)));
    let (lo, hi) = alphas
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &(a, _)| {
            (lo.min(a), hi.max(a))
        });
    assert!(hi - lo > 100.0, "alpha adapts: {lo}..{hi}");
}
