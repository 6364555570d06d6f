//! References to learn an inverse-dynamics model from, inputs that can represent it, and the
//! network's feedforward scored against the true τ* (issue 17, items 2–4), through the public
//! API: the `[trajectory]` kinds as configured, bound and sampled; `nn.input_scale = "auto"`;
//! the SMSE of −τn against τ* on a known model.

use std::path::{Path, PathBuf};

use smfel::config::{Config, ConfigError, Joints};
use smfel::control::fel::network::{Input, InputScale};
use smfel::control::{ControlInput, ControlOutput, FEL_CHANNELS};
use smfel::experiment::analytic_model;
use smfel::log::ideal::{IdealTorque, ModelFit};
use smfel::log::{Metrics, MetricsParams};
use smfel::nalgebra::DVector;
use smfel::sim::{Observer, SimParams, Status, Step};
use smfel::trajectory::{AnyReference, Reference, TrajectoryKind};

mod common;

fn two_link() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml")
}

fn joints() -> Vec<String> {
    vec!["shoulder".into(), "elbow".into()]
}

fn load(sets: &[&str]) -> Result<Config, ConfigError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Config::load_for_model(&two_link(), None, &sets).map(|(c, _)| c)
}

fn reference(sets: &[&str]) -> AnyReference {
    let c = load(sets).unwrap();
    c.bind(&two_link(), &joints()).unwrap().reference
}

fn key_of(err: ConfigError) -> String {
    match err {
        ConfigError::Key { key, .. } => key,
        other => panic!("expected a key error, got {other}"),
    }
}

const MULTISINE: &str = "trajectory={kind=\"multisine\", offset_rad=[-0.77, -0.8], \
                         amplitudes_rad=[[0.5, 0.2], [0.4]], periods_s=[[2.0, 0.8], [1.3]], \
                         phases_rad=[[0.0, 1.0], [0.5]]}";

#[test]
fn a_multisine_binds_to_its_formula() {
    let r = reference(&[MULTISINE]);
    assert_eq!(r.kind(), TrajectoryKind::Multisine);
    let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let t = 0.61;
    r.sample(t, &mut q, &mut dq, &mut ddq);
    let w = |p: f64| 2.0 * std::f64::consts::PI / p;
    let q1 = -0.77 + 0.5 * (w(2.0) * t).sin() + 0.2 * (w(0.8) * t + 1.0).sin();
    let q2 = -0.8 + 0.4 * (w(1.3) * t + 0.5).sin();
    let ddq2 = -0.4 * w(1.3).powi(2) * (w(1.3) * t + 0.5).sin();
    assert!((q[0] - q1).abs() < 1e-15 && (q[1] - q2).abs() < 1e-15);
    assert!((ddq[1] - ddq2).abs() < 1e-13);
    // The run starts at rest at q_des(0).
    assert!((r.start()[1] - (-0.8 + 0.4 * 0.5f64.sin())).abs() < 1e-15);
    // Its config reloads from its own TOML as itself (summary.json's config reruns the run).
    let c = load(&[MULTISINE]).unwrap();
    let again = Config::from_toml_str(&toml::to_string(&c).unwrap(), "again").unwrap();
    assert_eq!(again.trajectory, c.trajectory);
}

#[test]
fn random_phases_are_seeded() {
    let with = |seed: u64| {
        reference(&[&format!(
            "trajectory={{kind=\"multisine\", amplitudes_rad=[0.3, 0.1, 0.05], \
             periods_s=[3.0, 1.1, 0.7], random_phases_seed={seed}}}"
        )])
    };
    let phases = |r: AnyReference| match r {
        AnyReference::Multisine(m) => m.phases_rad,
        other => panic!("{other:?}"),
    };
    let (a, b, c) = (phases(with(3)), phases(with(3)), phases(with(4)));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.len(), 2);
    assert_ne!(a[0], a[1], "each joint draws its own");
    let tau = 2.0 * std::f64::consts::PI;
    assert!(a.iter().flatten().all(|p| (0.0..tau).contains(p)));
}

#[test]
fn a_file_that_names_a_kind_replaces_the_presets_reference() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("reach.toml");
    std::fs::write(
        &file,
        "[trajectory]\nkind = \"min_jerk\"\nwaypoints_rad = [[-1.57, -0.8], [0.0, 0.6]]\n\
         move_s = 1.0\nhold_s = 0.5\n",
    )
    .unwrap();
    let (c, _) = Config::load_for_model(&two_link(), Some(&file), &[]).unwrap();
    let r = c.bind(&two_link(), &joints()).unwrap().reference;
    assert_eq!(r.kind(), TrajectoryKind::MinJerk);
    assert_eq!(r.start().as_slice(), &[-1.57, 0.0]);
    // One without a kind overrides the preset's keys (the paper's offsets stay).
    std::fs::write(&file, "[trajectory]\nperiod_s = 2.0\n").unwrap();
    let (c, _) = Config::load_for_model(&two_link(), Some(&file), &[]).unwrap();
    match c.bind(&two_link(), &joints()).unwrap().reference {
        AnyReference::Sinusoid(s) => {
            assert_eq!(s.period_s.as_slice(), &[2.0, 2.0]);
            assert_eq!(s.offset_rad.as_slice(), &[-0.77, -0.8]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn errors_name_the_key() {
    let cases: &[(&str, &str)] = &[
        (
            "trajectory={kind=\"multisine\", amplitudes_rad=[0.1, 0.2], periods_s=[1.0, -2.0]}",
            "trajectory.periods_s[1]",
        ),
        (
            "trajectory={kind=\"multisine\", amplitudes_rad=[0.1], periods_s=[[1.0], [0.0]]}",
            "trajectory.periods_s[1][0]",
        ),
        // The preset's sinusoid keys do not belong to a multisine.
        ("trajectory.kind=multisine", "trajectory.amplitude_rad"),
        (
            "trajectory={kind=\"min_jerk\", waypoints_rad=[0.0, 1.0]}",
            "trajectory.move_s",
        ),
        (
            "trajectory={kind=\"min_jerk\", waypoints_rad=[[0.0, 1.0], [0.5]], move_s=1}",
            "trajectory.waypoints_rad",
        ),
        (
            "trajectory={kind=\"min_jerk\", waypoints_rad=[0.0], move_s=1, hold_s=-1}",
            "trajectory.hold_s",
        ),
        (
            "trajectory={kind=\"multisine\", amplitudes_rad=[0.1], periods_s=[1.0], \
             phases_rad=[0.0], random_phases_seed=1}",
            "trajectory.random_phases_seed",
        ),
        (
            "trajectory={kind=\"sinusoid\", period_s=1.0}",
            "trajectory.offset_rad",
        ),
        ("nn.input_scale=[1.0]", "nn.input_scale"),
        ("nn.input_scale=[1.0, 0.0]", "nn.input_scale[1]"),
        ("nn.input_scale=\"big\"", "nn.input_scale"),
        ("nn.inputs=[\"arm_q_dse\"]", "nn.inputs[0]"),
    ];
    for (set, key) in cases {
        let err = load(&[set]).unwrap_err();
        let msg = err.to_string();
        assert!(!msg.contains('\n'), "one line: {msg}");
        assert_eq!(&key_of(err), key, "{set}: {msg}");
    }
    // What only the arm can tell: the number of lists, components that do not pair up.
    let bind_cases: &[(&str, &str)] = &[
        (
            "trajectory={kind=\"multisine\", amplitudes_rad=[[0.1], [0.2], [0.3]], \
             periods_s=[1.0]}",
            "trajectory.amplitudes_rad",
        ),
        (
            "trajectory={kind=\"multisine\", amplitudes_rad=[0.1, 0.2], periods_s=[1.0]}",
            "trajectory.periods_s",
        ),
    ];
    for (set, key) in bind_cases {
        let err = load(&[set])
            .unwrap()
            .bind(&two_link(), &joints())
            .unwrap_err();
        let msg = err.to_string();
        assert_eq!(&key_of(err), key, "{set}: {msg}");
    }
}

#[test]
fn auto_scale_puts_the_desired_trajectory_inputs_in_unit_range() {
    let r = reference(&[]); // the paper's (24)
    let inputs = [
        Input::ArmQDes,
        Input::ArmDqDes,
        Input::ArmDdqDes,
        Input::DdqDes,
        Input::E,
    ];
    let map = r.input_map(&inputs, &InputScale::Auto);
    assert_eq!(map.len(), 2 + 2 + 2 + 1 + 1);
    // (24): max |q_des| = |offset| + 0.8, max |q̇_des| = 0.8 ω, max |q̈_des| = 0.8 ω².
    let w = 2.0 * std::f64::consts::PI / 1.6;
    let expected = [
        1.0 / 1.57,
        1.0 / 1.6,
        1.0 / (0.8 * w),
        1.0 / (0.8 * w),
        1.0 / (0.8 * w * w),
        1.0 / (0.8 * w * w),
    ];
    for j in 0..2 {
        for (k, e) in expected.iter().enumerate() {
            assert!((map.scale()[(j, k)] - e).abs() < 1e-15, "({j}, {k})");
        }
        assert!((map.scale()[(j, 6)] - 1.0 / (0.8 * w * w)).abs() < 1e-15);
        assert_eq!(map.scale()[(j, 7)], 1.0, "today's inputs stay unscaled");
    }
    // Over a period every scaled signal stays within [−1, 1] and reaches it.
    let mut input = ControlInput::new(2, 1e-3);
    let mut x = vec![0.0; map.len()];
    let mut max = vec![0.0f64; map.len()];
    for k in 0..1600 {
        input.t_s = k as f64 * 1e-3;
        r.sample(
            input.t_s,
            input.q_des.as_mut_slice(),
            input.dq_des.as_mut_slice(),
            input.ddq_des.as_mut_slice(),
        );
        map.write(&input, 0, &mut x);
        for (m, v) in max.iter_mut().zip(&x) {
            *m = m.max(v.abs());
        }
    }
    for m in &max[..7] {
        assert!(*m <= 1.0 + 1e-12 && *m > 0.999, "{max:?}");
    }
    // A list: one factor per input, for every signal it expands to.
    let list = r.input_map(&inputs, &InputScale::Each(vec![2.0, 3.0, 4.0, 5.0, 6.0]));
    assert_eq!(
        list.scale().row(1).iter().copied().collect::<Vec<_>>(),
        [2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 5.0, 6.0]
    );
}

/// A steps-only metrics run on the paper arm's τ*: joint 1's τn is `tau_n(τ*)`.
fn scored(tau_n: impl Fn(f64) -> f64) -> (Vec<smfel::log::JointMetrics>, Vec<ModelFit>) {
    let model = smfel::mujoco::Model::from_xml(two_link()).unwrap();
    let chain = analytic_model(&model).unwrap();
    let r = reference(&[MULTISINE]);
    let params = MetricsParams {
        transient_s: 0.5,
        elim_fraction: 0.1,
        window_s: 0.1,
        delta: DVector::from_element(2, 0.05),
        kd: DVector::from_element(2, 100.0),
    };
    let steps = 3000;
    let run = SimParams {
        dt_s: 1e-3,
        steps,
        max_abs_dq_rad_s: 100.0,
        lambda: DVector::from_element(2, 10.0),
    };
    let mut metrics = Metrics::new(params, 2, &run, Some(0)).with_ideal_torque(chain.clone());
    let mut ideal = IdealTorque::new(chain);
    let mut fits = vec![ModelFit::default(); 2];
    let mut input = ControlInput::new(2, 1e-3);
    let mut out = ControlOutput::new(2, FEL_CHANNELS);
    let s_p = DVector::zeros(2);
    for k in 0..steps {
        input.t_s = k as f64 * 1e-3;
        r.sample(
            input.t_s,
            input.q_des.as_mut_slice(),
            input.dq_des.as_mut_slice(),
            input.ddq_des.as_mut_slice(),
        );
        let star = ideal.at(&r, input.t_s).to_vec();
        out.channel_mut(1)[0] = tau_n(star[0]);
        out.channel_mut(1)[1] = 0.0;
        if input.t_s >= 0.5 {
            fits[0].push(star[0], -tau_n(star[0]));
            fits[1].push(star[1], 0.0);
        }
        let step = Step::unperturbed(k, &input, &out, &s_p);
        metrics.observe(&step).unwrap();
    }
    (metrics.finish(), fits)
}

#[test]
fn a_feedforward_equal_to_tau_star_scores_zero_and_none_scores_its_closed_form() {
    // τn = −τ* exactly (τ = τc − τn: the feedforward is τ*): SMSE 0, all the variance.
    let (m, _) = scored(|star| -star);
    assert_eq!(m[0].model_smse_after, Some(0.0));
    assert_eq!(m[0].model_variance_explained_after, Some(1.0));
    // Joint 2 has τn = 0 (PD alone): mean(τ*²)/var(τ*) = 1 + mean(τ*)²/var(τ*), computed here
    // in two passes over the same τ*.
    let model = smfel::mujoco::Model::from_xml(two_link()).unwrap();
    let mut ideal = IdealTorque::new(analytic_model(&model).unwrap());
    let r = reference(&[MULTISINE]);
    let taus: Vec<f64> = (500..3000)
        .map(|k| ideal.at(&r, k as f64 * 1e-3)[1])
        .collect();
    let n = taus.len() as f64;
    let mean = taus.iter().sum::<f64>() / n;
    let var = taus.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / n;
    let closed = 1.0 + mean * mean / var;
    let got = m[1].model_smse_after.unwrap();
    assert!((got - closed).abs() < 1e-9 * closed, "{got} vs {closed}");
    assert!(got > 1.0, "gravity gives τ* a mean: {got}");
    // Half the feedforward: SMSE = mean((τ*/2)²)/var, the metrics' own accumulator agrees.
    let (m, fits) = scored(|star| -0.5 * star);
    let want = fits[0].smse().unwrap();
    assert!((m[0].model_smse_after.unwrap() - want).abs() < 1e-12);
    assert!(want > 0.25, "{want}");
}

/// `steps` steps of `controller` on the analytic paper arm, scored by the metrics.
fn run(controller: &str, steps: u64) -> Vec<smfel::log::JointMetrics> {
    let config = load(&[&format!("sim.controller={controller}"), MULTISINE]).unwrap();
    let (status, metrics) = common::run_analytic(&two_link(), &config, steps);
    assert_eq!(status, Status::Completed);
    metrics
}

#[test]
fn computed_torque_on_the_exact_model_predicts_tau_star_and_pd_does_not() {
    // Computed torque's −τn is M(q) q̈_des + C(q, q̇) q̇ + G(q) − τ_passive on the true model,
    // at the measured state: τ* up to the tracking error.
    let ct = run("computed_torque", 3000);
    for m in &ct {
        let smse = m.model_smse_after.unwrap();
        assert!(smse < 1e-4, "{smse}");
    }
    let pd = run("pd", 3000);
    for m in &pd {
        assert!(m.model_smse_after.unwrap() >= 1.0, "{m:?}");
    }
}

#[test]
fn a_phase_table_overlays_and_a_switch_reports_its_jump() {
    let base = load(&[]).unwrap().trajectory.unwrap();
    // Without a kind: its keys override (a new period), the rest stays (24).
    let faster: smfel::config::TrajectoryConfig = toml::from_str("period_s = 1.1").unwrap();
    let t = base.overlaid(&faster);
    assert_eq!(t.period_s, Some(smfel::config::PerJoint::All(1.1)));
    assert_eq!(t.offset_rad, base.offset_rad);
    // With a kind: replaced whole.
    let reach: smfel::config::TrajectoryConfig =
        toml::from_str("kind = \"min_jerk\"\nwaypoints_rad = [-1.0, 0.0]\nmove_s = 1.0").unwrap();
    assert_eq!(base.overlaid(&reach), reach);
    // The switch from (24) to the faster sinusoid at t = 0 is continuous in q (both start at
    // q_des(0) at rest, phase −π/2) but not in q̈ (ω² differs); at t = 0.4 q itself jumps.
    let model = two_link();
    let bind = |t: &smfel::config::TrajectoryConfig| {
        let joints = Joints {
            origin: "test",
            model: &model,
            names: &joints(),
        };
        t.bind(&joints).unwrap()
    };
    let (slow, fast) = (bind(&base), bind(&t));
    let at0 = slow.jump_at(&fast, 0.0);
    let w = |p: f64| 2.0 * std::f64::consts::PI / p;
    assert!(at0[0].q_rad < 1e-15 && at0[0].dq_rad_s < 1e-15);
    assert!((at0[0].ddq_rad_s2 - 0.8 * (w(1.1).powi(2) - w(1.6).powi(2))).abs() < 1e-9);
    assert!(slow.jump_at(&fast, 0.4)[0].q_rad > 0.1);
    assert!(slow.jump_at(&slow, 0.4).iter().all(|j| j.q_rad == 0.0));
}

/// The arm's joint names, read from its model.
fn joint_names(model: &Path) -> Vec<String> {
    smfel::robot::Robot::from_model(&smfel::mujoco::Model::from_xml(model).unwrap())
        .unwrap()
        .joint_names()
}

#[test]
fn a_relative_multisine_is_read_against_each_arms_preset() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let preset = root.join("configs/model_learning.toml");
    for arm in ["two_link", "three_link", "puma560"] {
        let model = root.join(format!("models/{arm}.xml"));
        let (c, _) = Config::load_for_model(&model, Some(&preset), &[]).unwrap();
        let (own, _) = Config::load_for_model(&model, None, &[]).unwrap();
        let names = joint_names(&model);
        let AnyReference::Sinusoid(s) = own.bind(&model, &names).unwrap().reference else {
            panic!("{arm}: the preset's reference is a sinusoid");
        };
        let phases = c.bind_phases(&model, &names).unwrap();
        let AnyReference::Multisine(m) = &phases[0].reference else {
            panic!("{arm}: the training reference is a multisine");
        };
        for j in 0..names.len() {
            let (a, t) = (s.amplitude_rad[j].abs(), s.period_s[j]);
            assert_eq!(m.offset_rad[j], s.offset_rad[j], "{arm} joint {j}");
            assert_eq!(
                m.amplitudes_rad[j],
                vec![0.5 * a, 0.3 * a, 0.2 * a],
                "{arm} joint {j}"
            );
            assert_eq!(
                m.periods_s[j],
                vec![1.4 * t, 0.6 * t, 0.3 * t],
                "{arm} joint {j}"
            );
        }
        // The held-out phases: periods × 0.7, a shifted offset, min-jerk waypoints about the
        // preset's offset in units of its amplitude.
        let AnyReference::Multisine(fast) = &phases[2].reference else {
            panic!("{arm}: phase 2 is a multisine");
        };
        assert!((fast.periods_s[0][0] - 0.98 * s.period_s[0]).abs() < 1e-12);
        let AnyReference::Multisine(shifted) = &phases[4].reference else {
            panic!("{arm}: phase 4 is a multisine");
        };
        let a0 = s.amplitude_rad[0].abs();
        assert!((shifted.offset_rad[0] - (s.offset_rad[0] + 0.3 * a0)).abs() < 1e-12);
        let AnyReference::MinJerk(reach) = &phases[6].reference else {
            panic!("{arm}: phase 6 is min-jerk");
        };
        assert!((reach.waypoints_rad[0][0] - (s.offset_rad[0] - 0.8 * a0)).abs() < 1e-12);
    }
}

#[test]
fn relative_keys_are_checked_by_name() {
    let multisine = "trajectory={kind=\"multisine\", relative=true, amplitudes_rad=[0.5], \
                     periods_s=[1.0]}";
    // Over the paper arm's preset through --set, the whole table is replaced: no anchor.
    assert_eq!(
        key_of(load(&[multisine]).unwrap_err()),
        "trajectory.offset_rad"
    );
    let bad = [
        ("trajectory.offset_shift=0.2", "trajectory.offset_shift"),
        (
            "trajectory={kind=\"multisine\", relative=true, offset_rad=0.0, amplitude_rad=1.0, \
             period_s=1.0, amplitudes_rad=[0.5, 1e3], periods_s=[1.0, 1.0]}",
            "trajectory.amplitudes_rad[1]",
        ),
        ("trajectory.relative=true", "trajectory.relative"),
    ];
    for (set, key) in bad {
        assert_eq!(key_of(load(&[set]).unwrap_err()), key, "{set}");
    }
    // Without relative, a multisine's amplitude keys stay absolute: the same table binds to
    // other numbers.
    let abs = "trajectory={kind=\"multisine\", offset_rad=0.0, amplitudes_rad=[0.5], \
               periods_s=[1.0]}";
    let AnyReference::Multisine(m) = reference(&[abs]) else {
        panic!("a multisine");
    };
    assert_eq!(m.amplitudes_rad[0], vec![0.5]);
}

/// `nn.shared_hidden` on MuJoCo: the joints start from joint 1's hidden layer and end with one
/// (both networks' final W1 equal) that learned (it moved), while each joint keeps its own output
/// weights; without the key the two hidden layers differ. Refused with a joint's own inputs and
/// with `[nn.robust]`, naming the key.
#[test]
fn a_shared_hidden_layer_stays_one_and_is_refused_where_it_cannot_be() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "sim.controller=\"fel_gradient\"",
        "nn.inputs=[\"arm_q_des\", \"arm_dq_des\", \"arm_ddq_des\"]",
        "nn.hidden=8",
        "nn.init_range=1.0",
        "sim.duration_s=1.0",
        "sim.baseline=false",
    ];
    let weights = |name: &str, shared: bool| {
        let d = dir.path().join(name);
        let mut sets = base.to_vec();
        if shared {
            sets.push("nn.shared_hidden=true");
        }
        let out = common::run_into(&d, &["--no-plots", "--log-format", "none"], &sets);
        assert!(out.status.success(), "{}", common::stderr(&out));
        let s = common::summary(&d.join("out"));
        let w = |key: &str, j: usize, part: &str| s[key][j][part].clone();
        (
            [w("initial_weights", 0, "w1"), w("initial_weights", 1, "w1")],
            [w("final_weights", 0, "w1"), w("final_weights", 1, "w1")],
            [w("final_weights", 0, "w2"), w("final_weights", 1, "w2")],
        )
    };
    let (start, end, w2) = weights("shared", true);
    assert_eq!(start[0], start[1], "joint 1's initial W1 for both");
    assert_eq!(end[0], end[1], "one hidden layer at the end");
    assert_ne!(end[0], start[0], "the shared layer learned");
    assert_ne!(w2[0], w2[1], "each joint its own output weights");
    let (apart_start, apart_end, _) = weights("apart", false);
    assert_eq!(apart_start[0], start[0], "the same draw for joint 1");
    assert_ne!(apart_end[0], apart_end[1]);

    let refused = |extra: &[&str]| {
        let mut sets = base.to_vec();
        sets.push("nn.shared_hidden=true");
        sets.extend_from_slice(extra);
        key_of(load(&sets).unwrap_err())
    };
    assert_eq!(
        refused(&["nn.inputs=[\"arm_q_des\", \"e\"]"]),
        "nn.shared_hidden"
    );
    assert_eq!(
        refused(&["sim.controller=\"smfel\"", "nn.robust.sigma=10"]),
        "nn.shared_hidden"
    );
    assert!(load(&base).is_ok() && load(&[&base[..], &["nn.shared_hidden=true"]].concat()).is_ok());
}
