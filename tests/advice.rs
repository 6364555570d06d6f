//! Advice for a new arm (`smfel config`, [`smfel::config::advise`]): each kind warns on a model
//! built to have it, with numbers recomputed here independently (MuJoCo's inverse dynamics,
//! the sinusoid's formula), and the shipped arms with their presets give no warning.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::Arc;

use common::variant;
use smfel::config::{advise, Advice, Config};
use smfel::mujoco::{Data, Model};

const ELBOW: &str = r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#;
const TAU1: &str = r#"<motor name="tau1" joint="shoulder" gear="1"/>"#;

/// The paper arm's reference (configs/two_link.toml): q_j = offset_j + a_j sin(2π t / T + φ),
/// with its first and second derivatives.
fn paper_reference(t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let (offset, amplitude) = ([-0.77, -0.8], [0.8, -0.8]);
    let w = 2.0 * std::f64::consts::PI / 1.6;
    let (s, c) = (w * t - std::f64::consts::FRAC_PI_2).sin_cos();
    let mut out = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for j in 0..2 {
        out.0[j] = offset[j] + amplitude[j] * s;
        out.1[j] = amplitude[j] * w * c;
        out.2[j] = -amplitude[j] * w * w * s;
    }
    out
}

/// `smfel config MODEL` and the advice of the library for the same model and config.
fn config_of(model: &Path) -> (Output, Vec<Advice>, Config) {
    let out = common::run(&["config", model.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    text.parse::<toml::Table>()
        .expect("stdout stays valid TOML with warnings on stderr");
    let (config, _) = Config::load_for_model(model, None, &[]).unwrap();
    let mj = Model::from_xml(model).unwrap();
    let advice = advise(&mj, &config).unwrap();
    (out, advice, config)
}

fn warnings(out: &Output) -> Vec<String> {
    common::stderr(out).lines().map(str::to_string).collect()
}

/// The number of 1 ms samples the advice reads: over min(sim.duration_s, 30 s), ends included.
fn samples(config: &Config) -> usize {
    (config.sim.duration_s.min(30.0) / 1e-3).round() as usize + 1
}

#[test]
fn a_timestep_that_does_not_divide_the_control_period_warns_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let model = variant(
        dir.path(),
        "step7.xml",
        r#"timestep="0.001""#,
        r#"timestep="0.0007""#,
    );
    let (out, advice, _) = config_of(&model);
    let lines = warnings(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    let line = &lines[0];
    assert!(line.starts_with("warning: sim.dt_s = 0.001 s"), "{line}");
    assert!(line.contains("timestep 0.0007 s"), "{line}");
    // Both fixes: dt = 1 x 0.0007 s, or a timestep of dt / 2 = 0.0005 s.
    assert!(
        line.contains("set sim.dt_s = 0.0007 (1 x timestep)"),
        "{line}"
    );
    assert!(line.contains(r#"<option timestep="0.0005"/>"#), "{line}");
    match &advice[..] {
        [Advice::ControlPeriod {
            fix_dt_s,
            fix_timestep_s,
            ..
        }] => {
            assert!(smfel::sim::substeps(*fix_dt_s, 0.0007).is_ok());
            assert!(smfel::sim::substeps(0.001, *fix_timestep_s).is_ok());
        }
        other => panic!("{other:?}"),
    }
    // The fix works: the model with the suggested timestep gives no warning.
    let fixed = variant(
        dir.path(),
        "step5.xml",
        r#"timestep="0.001""#,
        r#"timestep="0.0005""#,
    );
    let (out, advice, _) = config_of(&fixed);
    assert!(advice.is_empty() && warnings(&out).is_empty(), "{advice:?}");
}

#[test]
fn a_motor_below_the_ideal_torque_warns_with_the_share_it_cannot_follow() {
    let dir = tempfile::tempdir().unwrap();
    let model = variant(
        dir.path(),
        "weak.xml",
        TAU1,
        r#"<motor name="tau1" joint="shoulder" gear="2" ctrllimited="true" ctrlrange="-25 25"/>"#,
    );
    let (out, advice, config) = config_of(&model);
    let (share, span) = match &advice[..] {
        [Advice::MotorRange {
            joint,
            actuator,
            limit_nm,
            share,
            tau_star_nm,
            ..
        }] => {
            assert_eq!((joint.as_str(), actuator.as_str()), ("shoulder", "tau1"));
            assert_eq!(*limit_nm, (-50.0, 50.0), "gear 2 x ctrlrange 25");
            (*share, *tau_star_nm)
        }
        other => panic!("{other:?}"),
    };
    // Recomputed with MuJoCo's own inverse dynamics (mj_inverse) along the formula of the
    // reference: the share of 1 ms samples whose shoulder torque leaves [-50, 50] N m.
    let mj = Arc::new(Model::from_xml(&model).unwrap());
    let mut data = Data::new(mj).unwrap();
    let n = samples(&config);
    let (mut outside, mut peak) = (0usize, 0.0f64);
    for k in 0..n {
        let (q, dq, ddq) = paper_reference(k as f64 * 1e-3);
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(&dq);
        data.qacc_mut().copy_from_slice(&ddq);
        data.inverse().unwrap();
        let tau = data.qfrc_inverse()[0];
        peak = peak.max(tau.abs());
        if tau.abs() > 50.0 {
            outside += 1;
        }
    }
    let expected = outside as f64 / n as f64;
    assert!(expected > 0.1, "the shoulder needs ~80 N m: {expected}");
    // The chain model and mj_inverse agree to ~1e-12 N m, so no sample sits on the other side.
    assert_eq!(share, expected, "share vs recomputed with {outside} of {n}");
    assert!((span.1 - peak).abs() < 1e-6 * peak, "{span:?} vs {peak}");
    let lines = warnings(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    let line = &lines[0];
    assert!(
        line.starts_with("warning: joint 'shoulder': motor 'tau1'"),
        "{line}"
    );
    assert!(line.contains("[-50, 50] N m"), "{line}");
    assert!(
        line.contains(&format!("{:.1} % of the reference", 100.0 * expected)),
        "{line}"
    );
    // The fix: a ctrlrange of at least τ*/gear on both sides.
    assert!(
        line.contains(&format!("\"-25 {}\"", (span.1 / 2.0 * 1e4).round() / 1e4)),
        "{line}"
    );
}

#[test]
fn a_joint_range_the_reference_crosses_warns() {
    let dir = tempfile::tempdir().unwrap();
    let limited = r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0" limited="true" range="-1 1"/>"#;
    let model = variant(dir.path(), "limited.xml", ELBOW, limited);
    let (out, advice, config) = config_of(&model);
    // The elbow's reference spans -0.8 ± 0.8 = [-1.6, 0] rad: below -1 rad part of the time.
    let n = samples(&config);
    let below: Vec<f64> = (0..n)
        .map(|k| k as f64 * 1e-3)
        .filter(|t| paper_reference(*t).0[1] < -1.0)
        .collect();
    match &advice[..] {
        [Advice::JointRange {
            joint,
            range_rad,
            beyond_rad,
            share,
            first_t_s,
            ..
        }] => {
            assert_eq!(joint, "elbow");
            assert_eq!(*range_rad, (-1.0, 1.0));
            assert!((beyond_rad - 0.6).abs() < 1e-6, "{beyond_rad}");
            assert_eq!(*share, below.len() as f64 / n as f64);
            assert_eq!(*first_t_s, below[0]);
        }
        other => panic!("{other:?}"),
    }
    let lines = warnings(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].starts_with("warning: joint 'elbow': the reference q_des spans [-1.6, 0] rad")
            && lines[0].contains("range [-1, 1] rad by up to 0.6 rad"),
        "{}",
        lines[0]
    );
    // A range the reference stays inside gives no warning.
    let wide = limited.replace("-1 1", "-1.7 0.1");
    let model = variant(dir.path(), "wide.xml", ELBOW, &wide);
    let (out, advice, _) = config_of(&model);
    assert!(advice.is_empty() && warnings(&out).is_empty(), "{advice:?}");
}

/// A three-link arm whose hand folds back onto its upper arm when the wrist turns past about
/// 1.9 rad (the middle link is 0.3 m, the capsules 0.12 m thick); `wrist` is the wrist's
/// offset and amplitude.
fn folding_arm(dir: &Path, name: &str, wrist: (f64, f64)) -> PathBuf {
    let link = |name: &str, geom: &str, len: f64, r: f64| {
        format!(
            r#"<body name="{name}" pos="POS 0 0"><joint name="J{name}" type="hinge" axis="0 -1 0"/>
            <inertial pos="{h} 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
            <geom name="{geom}" type="capsule" fromto="0 0 0 {len} 0 0" size="{r}" mass="0"/>"#,
            h = len / 2.0
        )
    };
    let xml = format!(
        r#"<mujoco><compiler angle="radian" inertiafromgeom="false"/>
        <option timestep="0.001" integrator="RK4"/>
        <worldbody>{}{}{}</body></body></body></worldbody>
        <actuator><motor joint="Jlink1"/><motor joint="Jlink2"/><motor joint="Jlink3"/></actuator>
        </mujoco>"#,
        link("link1", "upper", 0.5, 0.12).replace("POS", "0"),
        link("link2", "middle", 0.3, 0.02).replace("POS", "0.5"),
        link("link3", "hand", 0.5, 0.12).replace("POS", "0.3"),
    );
    let path = dir.join(name);
    std::fs::write(&path, xml).unwrap();
    let toml = format!(
        "[pd]\nkp = 100.0\nkd = 10.0\n[trajectory]\noffset_rad = [0.0, 1.5708, {}]\n\
         amplitude_rad = [0.1, 0.1, {}]\nperiod_s = 2.0\nphase_rad = 0.0\n",
        wrist.0, wrist.1
    );
    std::fs::write(path.with_extension("toml"), toml).unwrap();
    path
}

#[test]
fn links_whose_geoms_touch_along_the_reference_warn_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let model = folding_arm(dir.path(), "fold.xml", (1.6, 0.6));
    let (out, advice, _) = config_of(&model);
    match &advice[..] {
        [Advice::Contact {
            geom1,
            body1,
            geom2,
            body2,
            first_t_s,
            share,
            min_dist_m,
        }] => {
            assert_eq!((geom1.as_str(), body1.as_str()), ("'upper'", "link1"));
            assert_eq!((geom2.as_str(), body2.as_str()), ("'hand'", "link3"));
            // The wrist starts at 1.6 rad (no contact) and folds further as sin rises.
            assert!(*first_t_s > 0.0 && *first_t_s < 0.5, "{first_t_s}");
            assert!(*share > 0.0 && *share < 1.0, "{share}");
            assert!(*min_dist_m < 0.0, "{min_dist_m}");
        }
        other => panic!("{other:?}"),
    }
    let lines = warnings(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].starts_with(
            "warning: geom 'upper' (body 'link1') and geom 'hand' (body 'link3') are in contact"
        ),
        "{}",
        lines[0]
    );
    // The same arm kept unfolded (wrist in [0.2, 1]) touches nothing: the parent filter keeps
    // the neighbours' touching ends out.
    let model = folding_arm(dir.path(), "open.xml", (0.6, 0.4));
    let (out, advice, _) = config_of(&model);
    assert!(advice.is_empty() && warnings(&out).is_empty(), "{advice:?}");
}

#[test]
fn the_shipped_arms_with_their_presets_and_auto_give_no_warning() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for model in ["two_link", "three_link", "puma560"] {
        let path = root.join(format!("models/{model}.xml"));
        for config in [None, Some("configs/auto.toml")] {
            let mut args = vec!["config", path.to_str().unwrap()];
            if let Some(c) = config {
                args.extend(["--config", c]);
            }
            let out = common::run(&args);
            assert_eq!(out.status.code(), Some(0), "{args:?}");
            assert_eq!(common::stderr(&out), "", "{args:?}");
        }
    }
    for model in ["heavy_two_link", "light_four_link", "spatial_wrist"] {
        let path = root.join(format!("models/generated/{model}.xml"));
        let out = common::run(&[
            "config",
            path.to_str().unwrap(),
            "--config",
            "configs/auto.toml",
        ]);
        assert_eq!(out.status.code(), Some(0), "{model}");
        assert_eq!(common::stderr(&out), "", "{model}");
    }
}

#[test]
fn a_run_warns_on_stderr_before_its_loop_and_keeps_its_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let weak = variant(
        dir.path(),
        "weak.xml",
        TAU1,
        r#"<motor name="tau1" joint="shoulder" gear="1" ctrllimited="true" ctrlrange="-50 50"/>"#,
    );
    let run = |model: &Path, out: &str| {
        common::run(&[
            "run",
            model.to_str().unwrap(),
            "--no-plots",
            "--duration",
            "0.05",
            "--out",
            dir.path().join(out).to_str().unwrap(),
        ])
    };
    let out = run(&weak, "weak");
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let lines = warnings(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].starts_with("warning: joint 'shoulder': motor 'tau1'")
            && lines[0].contains("100.0 % of the reference (its first 0.05 s"),
        "{}",
        lines[0]
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(!stdout.contains("warning"), "{stdout}");
    // The shipped arm warns of nothing.
    let out = run(&common::model(), "paper");
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(common::stderr(&out), "");
}

/// With `[[phases]]`, each phase's own reference is checked over its own window and named;
/// a phase that repeats an earlier phase's reference is not checked again.
#[test]
fn each_phase_reference_is_checked_and_named() {
    let dir = tempfile::tempdir().unwrap();
    // The elbow's range holds the main reference ([-1.6, 0] rad) and not phase 1's,
    // -0.8 ∓ 1.0 sin(...): [-1.8, 0.2] rad, 0.1 rad beyond at both ends.
    let limited = r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0" limited="true" range="-1.7 0.1"/>"#;
    let model = variant(dir.path(), "limited.xml", ELBOW, limited);
    // Phase 2 repeats phase 1's reference (checked once); phase 1 lasts 40 s (its first 30 s
    // are checked); phase 3 repeats the main one.
    let phases = "phases=[{duration_s=4}, {duration_s=40, learn=false, \
                  trajectory={amplitude_rad=[0.8, -1.0]}}, {duration_s=2, \
                  trajectory={amplitude_rad=[0.8, -1.0]}}, {duration_s=2, learn=false}]";
    let out = common::run(&["config", model.to_str().unwrap(), "--set", phases]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let (config, _) = Config::load_for_model(&model, None, &[phases.to_string()]).unwrap();
    let mj = Model::from_xml(&model).unwrap();
    let advice = advise(&mj, &config).unwrap();
    match &advice[..] {
        [Advice::InPhase {
            phase: 1,
            start_s,
            end_s,
            item,
        }] => {
            assert_eq!((*start_s, *end_s), (4.0, 44.0));
            match item.as_ref() {
                Advice::JointRange {
                    joint,
                    q_des_rad,
                    beyond_rad,
                    first_t_s,
                    horizon_s,
                    ..
                } => {
                    assert_eq!(joint, "elbow");
                    assert!((q_des_rad.0 + 1.8).abs() < 1e-6 && (q_des_rad.1 - 0.2).abs() < 1e-6);
                    assert!((beyond_rad - 0.1).abs() < 1e-6, "{beyond_rad}");
                    // Sampled at the run's absolute times, from the phase's start.
                    assert!((4.0..6.0).contains(first_t_s), "{first_t_s}");
                    assert_eq!(*horizon_s, 30.0);
                }
                other => panic!("{other:?}"),
            }
            assert_eq!(advice[0].kind(), "joint_range");
            assert_eq!(advice[0].joint(), Some("elbow"));
        }
        other => panic!("{other:?}"),
    }
    let lines = warnings(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].starts_with(
            "warning: phases[1] (4–44 s): joint 'elbow': the reference q_des spans [-1.8, 0.2] rad"
        ) && lines[0].contains("of its first 30 s, first at t = 4 s"),
        "{}",
        lines[0]
    );
    // Without the phases the same model and preset give no warning.
    let (out, advice, _) = config_of(&model);
    assert!(advice.is_empty() && warnings(&out).is_empty(), "{advice:?}");
}
