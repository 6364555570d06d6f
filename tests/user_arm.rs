//! Issue 22 item 4: a user's own arm, as MuJoCo 2.2.2 accepts it. models/user_arm.xml (a
//! floor, joint ranges, ctrlrange, MuJoCo's default 0.002 s Euler timestep, default contype)
//! checks and runs with configs/auto.toml and tracks; every message a new user meets on the
//! way there names its fix; the summary warns when a motor or a joint sits at its limit.

mod common;

use std::path::Path;

const USER_ARM: &str = "models/user_arm.xml";
const AUTO: &str = "configs/auto.toml";
/// The exit code of bad input.
const INPUT: i32 = 2;

/// Runs the user arm with configs/auto.toml (and `sets`) into `out` for `duration` s.
fn run_arm(out: &Path, duration: &str, sets: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        USER_ARM,
        "--config",
        AUTO,
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
        "--duration",
        duration,
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    common::run(&args)
}

#[test]
fn the_user_arm_runs_with_auto_and_tracks_below_5_mrad() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let result = run_arm(&out, "4", &[]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let summary = common::summary(&out);
    let metrics = summary["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), 4);
    for (j, m) in metrics.iter().enumerate() {
        let e = m["rms_e_after_rad"].as_f64().unwrap();
        assert!(e < 5e-3, "joint {j}: RMS e {e} rad");
        // τ* comes from the chain model, which leaves the (inactive) limits and contacts out.
        assert!(m["max_abs_tau_ideal_nm"].as_f64().is_some(), "{m}");
    }
    // A good run: no motor at its range, no joint at its limit, so no warnings key at all.
    assert!(summary.get("warnings").is_none(), "{summary}");
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(!stdout.contains("warning:"), "{stdout}");
    // The preset sets the control period to the model's timestep.
    assert_eq!(summary["config"]["sim"]["dt_s"].as_f64(), Some(0.002));
}

#[test]
fn check_compares_the_user_arm_with_its_limits_and_contacts_off_and_names_them() {
    let result = common::run(&["check", USER_ARM, "--states", "50"]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let out = String::from_utf8_lossy(&result.stdout);
    assert!(out.contains("off in the engine for this check"), "{out}");
    assert!(out.contains("joint 'wrist' limits"), "{out}");
    // The floor may meet the forearm: named. Parent and child (filterparent) and the excluded
    // base pairs are not.
    assert!(out.contains("geom 'floor' / geom 'forearm'"), "{out}");
    for filtered in [
        "geom 'upper_arm' / geom 'forearm'",
        "geom 'forearm' / geom 'hand'",
        "geom 'base' / geom 'turntable'",
        "geom 'base' / geom 'upper_arm'",
    ] {
        assert!(!out.contains(filtered), "{filtered}: {out}");
    }
}

#[test]
fn filterparent_disabled_and_exclude_removed_bring_the_pairs_back() {
    let dir = tempfile::tempdir().unwrap();
    let xml = std::fs::read_to_string(USER_ARM).unwrap();
    let open = xml
        .replace(
            r#"<option gravity="0 0 -9.81"/>"#,
            r#"<option gravity="0 0 -9.81"><flag filterparent="disable"/></option>"#,
        )
        .replace(r#"<exclude body1="base" body2="turntable"/>"#, "");
    assert_ne!(open, xml);
    let path = dir.path().join("open.xml");
    std::fs::write(&path, open).unwrap();
    let result = common::run(&["check", path.to_str().unwrap(), "--states", "20"]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let out = String::from_utf8_lossy(&result.stdout);
    assert!(out.contains("geom 'upper_arm' / geom 'forearm'"), "{out}");
    assert!(out.contains("geom 'base' / geom 'turntable'"), "{out}");
    // Still excluded explicitly.
    assert!(!out.contains("geom 'base' / geom 'upper_arm'"), "{out}");
    // The analytic plant cannot mirror a contact or a limit: refused, naming one.
    let analytic = common::run(&[
        "run",
        USER_ARM,
        "--config",
        AUTO,
        "--plant",
        "analytic",
        "--out",
        dir.path().join("a").to_str().unwrap(),
    ]);
    common::assert_clean_error(&analytic, INPUT, &["user_arm.xml", "joint 'yaw'", "limit"]);
}

/// A bare arm: no preset, MuJoCo's default timestep, nothing else.
const BARE: &str = r#"<mujoco model="bare">
  <worldbody>
    <body name="b"><joint name="j" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 .3 0 0" size=".02" contype="0" conaffinity="0"/></body>
  </worldbody>
  <actuator><motor joint="j"/></actuator>
</mujoco>"#;

#[test]
fn every_missing_setting_is_reported_in_one_message_with_its_fix() {
    let dir = tempfile::tempdir().unwrap();
    let bare = dir.path().join("bare.xml");
    std::fs::write(&bare, BARE).unwrap();
    let m = bare.to_str().unwrap();
    let o = dir.path().join("out");
    let o = o.to_str().unwrap();
    let out = common::run(&["run", m, "--out", o]);
    common::assert_clean_error(
        &out,
        INPUT,
        &[
            "key `pd`, `trajectory`, `sim.dt_s`",
            "3 settings",
            "bare.xml has no preset",
            "--set pd.kp=100 --set pd.kd=20",
            "--set trajectory.offset_rad=0",
            "sim.dt_s = 0.001 s is not a whole multiple of the model timestep 0.002 s",
            "set sim.dt_s = 0.002 (1 x timestep) or <option timestep=\"0.001\"/>",
        ],
    );
    // With "auto", the gains are derived: the reference and the period are still missing,
    // both named at once.
    let out = common::run(&["run", m, "--config", AUTO, "--out", o]);
    common::assert_clean_error(
        &out,
        INPUT,
        &[
            "key `trajectory`, `sim.dt_s`",
            "2 settings",
            "set sim.dt_s = 0.002",
        ],
    );
    // Only the period left: named with its fix.
    let out = common::run(&[
        "run",
        m,
        "--out",
        o,
        "--set",
        "pd.kp=1",
        "--set",
        "pd.kd=1",
        "--set",
        "trajectory.offset_rad=0",
        "--set",
        "trajectory.amplitude_rad=0.1",
        "--set",
        "trajectory.period_s=2",
        "--set",
        "trajectory.phase_rad=0",
    ]);
    common::assert_clean_error(
        &out,
        INPUT,
        &[
            "key `sim.dt_s`",
            "one setting",
            "<option timestep=\"0.001\"/>",
        ],
    );
    assert!(!dir.path().join("out").exists());
}

#[test]
fn mjcf_of_later_mujoco_releases_is_explained_with_the_version_and_the_22_spelling() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "range.xml",
            r#"<joint name="j" type="hinge" axis="0 1 0"/>|<joint name="j" type="hinge" axis="0 1 0" range="-1 1"/>"#,
            &["MuJoCo 2.2.2", "autolimits=\"false\"", "limited=\"true\""],
        ),
        (
            "ctrlrange.xml",
            r#"<motor joint="j"/>|<motor joint="j" ctrlrange="-1 1"/>"#,
            &["MuJoCo 2.2.2", "ctrllimited=\"true\" beside ctrlrange"],
        ),
        (
            "flag.xml",
            r#"<mujoco model="bare">|<mujoco model="bare"><option><flag eulerdamp="disable"/></option>"#,
            &[
                "MuJoCo 2.2.2",
                "`eulerdamp`",
                "MuJoCo 2.3 or later",
                "remove it",
            ],
        ),
        (
            "unknown.xml",
            r#"<mujoco model="bare">|<mujoco model="bare"><option><flag sparkle="enable"/></option>"#,
            &["MuJoCo 2.2.2", "`sparkle`", "en/2.2.2/XMLreference.html"],
        ),
    ];
    for (name, edit, needles) in cases {
        let (from, to) = edit.split_once('|').unwrap();
        assert!(BARE.contains(from), "{from}");
        let path = dir.path().join(name);
        std::fs::write(&path, BARE.replace(from, to)).unwrap();
        let out = common::run(&["check", path.to_str().unwrap()]);
        let mut all = vec![name];
        all.extend_from_slice(needles);
        common::assert_clean_error(&out, INPUT, &all);
    }
}

#[test]
fn a_saturating_reference_and_a_limit_hit_warn_in_the_summary_and_on_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    // The shoulder at a 0.3 s period needs up to 78 N m from a 40 N m motor.
    let out = dir.path().join("fast");
    let result = run_arm(&out, "2", &["trajectory.period_s=[3.0, 0.3, 2.0, 1.6]"]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let warnings = common::summary(&out)["warnings"].clone();
    let warnings: Vec<&str> = warnings
        .as_array()
        .expect("a warnings key")
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    let shoulder = warnings
        .iter()
        .find(|w| w.starts_with("motor 'shoulder'"))
        .unwrap_or_else(|| panic!("{warnings:?}"));
    assert!(shoulder.contains("[-40, 40] N m"), "{shoulder}");
    assert!(shoulder.contains("more than 5 %"), "{shoulder}");
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(stdout.contains(&format!("warning: {shoulder}")), "{stdout}");
    // The wrist asked past its range: the limit acts and is reported.
    let out = dir.path().join("limit");
    let result = run_arm(&out, "2", &["trajectory.offset_rad=[0.0, -0.8, 0.85, 1.8]"]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let warnings = common::summary(&out)["warnings"].clone();
    let wrist = warnings
        .as_array()
        .expect("a warnings key")
        .iter()
        .filter_map(|w| w.as_str())
        .find(|w| w.starts_with("joint 'wrist' reached its range [-2, 2] rad"));
    assert!(wrist.is_some(), "{warnings}");
    assert!(!warnings.to_string().contains("motor '"), "{warnings}");
}

/// std(Δτ)/std(Δτ*) of every joint, read from the long-run (Δτ) claim of a run's summary.
fn chatter(summary: &serde_json::Value, joints: u64) -> Vec<(f64, bool)> {
    (1..=joints)
        .map(|j| {
            let c = common::claim(summary, smfel::report::ClaimId::LongChatter, j);
            let ratio = c["this_run"].as_str().unwrap().trim_end_matches(" ×");
            (ratio.parse().unwrap(), c["pass"].as_bool().unwrap())
        })
        .collect()
}

/// Issue 18: the user arm's elbow chattered at 13.8 × std(Δτ*) with δ = ρ_j / 3000 s, a
/// fifteenth of one full step of the law, so that s/(|s| + δ) was the sign. `"auto"` now sets δ
/// to half a full step (δ_j = ½ κ ρ_j dt): the elbow is under the chatter limit over 60 s, and
/// the old δ, all else as derived, still breaks it (the ablation: the boundary layer does it).
#[test]
fn the_boundary_layer_of_half_a_law_step_keeps_the_elbow_under_the_chatter_limit() {
    let dir = tempfile::tempdir().unwrap();
    let (auto, thin) = (dir.path().join("auto"), dir.path().join("thin"));
    let result = run_arm(&auto, "60", &["log.seconds=true", "log.trajectory=none"]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let summary = common::summary(&auto);
    let design = &summary["design"];
    let joints = design["joints"].as_array().unwrap();
    let (kappa, dt) = (
        design["rule"]["kappa"].as_f64().unwrap(),
        summary["config"]["sim"]["dt_s"].as_f64().unwrap(),
    );
    let mut old = Vec::new();
    for j in joints {
        let rate = j["rate_used_nm_s"].as_f64().unwrap();
        let delta = j["delta"].as_f64().unwrap();
        assert!(
            (delta / (0.5 * kappa * rate * dt) - 1.0).abs() < 1e-12,
            "{j}"
        );
        old.push(format!("{}", rate / 3000.0));
    }
    let with_auto = chatter(&summary, 4);
    assert!(with_auto.iter().all(|&(_, pass)| pass), "{with_auto:?}");
    let old = format!("nn.delta=[{}]", old.join(", "));
    let result = run_arm(
        &thin,
        "60",
        &["log.seconds=true", "log.trajectory=none", &old],
    );
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let with_thin = chatter(&common::summary(&thin), 4);
    assert!(!with_thin[2].1 && with_thin[2].0 > 10.0, "{with_thin:?}");
    for (a, t) in with_auto.iter().zip(&with_thin) {
        assert!(a.0 < 0.6 * t.0, "{with_auto:?} against {with_thin:?}");
    }
}
