//! `"auto"` design keys (src/config/design.rs): the rule is deterministic, reproduces the
//! presets' PD rule, and scales as it says when an arm's masses are scaled by 10.

use std::path::{Path, PathBuf};
use std::process::Command;

use smfel::config::design::{input_gain, Design, HIDDEN, PD_SHARE};
use smfel::config::{Config, PerJoint};
use smfel::control::fel::network::Activation;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn auto_toml() -> PathBuf {
    root().join("configs/auto.toml")
}

/// The three-link preset's reference, for an arm without a preset.
const REFERENCE: [&str; 4] = [
    "trajectory.offset_rad=[-0.9, 0.7, 0.5]",
    "trajectory.amplitude_rad=[0.6, 0.5, 0.4]",
    "trajectory.period_s=[2.4, 2.0, 1.6]",
    "trajectory.phase_rad=-1.5707963267948966",
];

fn design_of(model: &Path, sets: &[&str]) -> (Config, Design) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (config, _) = Config::load_for_model(model, Some(&auto_toml()), &sets).unwrap();
    let design = config.design.clone().expect("auto keys give a design");
    (config, design)
}

/// The three-link arm with every link's mass and inertia scaled by `factor`.
fn scaled_three_link(dir: &Path, factor: f64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("models/three_link.xml")).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let mut line = line.to_string();
        for attr in ["mass=\"", "diaginertia=\""] {
            if let Some(at) = line.find(attr) {
                let start = at + attr.len();
                let end = start + line[start..].find('"').unwrap();
                let values: Vec<String> = line[start..end]
                    .split_whitespace()
                    .map(|v| format!("{:e}", v.parse::<f64>().unwrap() * factor))
                    .collect();
                line.replace_range(start..end, &values.join(" "));
            }
        }
        out.push_str(&line);
        out.push('\n');
    }
    let path = dir.join("heavy_three_link.xml");
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn the_design_is_deterministic_and_is_what_the_run_uses() {
    let model = root().join("models/three_link.xml");
    let (c1, d1) = design_of(&model, &[]);
    let (c2, d2) = design_of(&model, &[]);
    assert_eq!(d1, d2);
    assert_eq!(c1.pd, c2.pd);
    assert_eq!(c1.nn, c2.nn);
    assert_eq!(d1.auto.len(), 9, "{:?}", d1.auto);
    assert_eq!(c1.nn.hidden, HIDDEN);
    let kp: Vec<f64> = d1.joints.iter().map(|j| j.kp).collect();
    assert_eq!(c1.pd.as_ref().unwrap().kp, PerJoint::Each(kp.clone()));
    let alpha: Vec<f64> = d1.joints.iter().map(|j| j.alpha).collect();
    assert_eq!(c1.nn.alpha, PerJoint::Each(alpha));
    // The presets' PD rule (configs/three_link.toml: 380 / 125 / 19, gravity setting all
    // three) within their rounding.
    for (k, preset) in kp.iter().zip([380.0, 125.0, 19.0]) {
        assert!(
            (k / preset - 1.0).abs() < 0.02,
            "kp {k} against the preset's {preset}"
        );
    }
    // A design key given as a number is kept.
    let (c, d) = design_of(&model, &["pd.kp=[1, 2, 3]"]);
    assert_eq!(c.pd.unwrap().kp, PerJoint::Each(vec![1.0, 2.0, 3.0]));
    assert!(!d.auto.iter().any(|k| k == "pd.kp"));
}

#[test]
fn ten_times_the_masses_scale_the_gains_alpha_and_delta_by_ten() {
    let dir = tempfile::tempdir().unwrap();
    let light = scaled_three_link(dir.path(), 1.0);
    let (_, d1) = design_of(&light, &REFERENCE);
    let heavy = scaled_three_link(dir.path(), 10.0);
    let heavy_path = dir.path().join("heavy10.xml");
    std::fs::rename(&heavy, &heavy_path).unwrap();
    let (c10, d10) = design_of(&heavy_path, &REFERENCE);
    // No armature or damping on this arm: M, G and τ* are linear in the masses, so kP
    // (M ωn² or G / 0.13), kD = 2ζ√(kP M), α β_j = κρ and δ = ½ κ ρ dt all scale by 10;
    // the network (n, β at scale 1) does not depend on the arm.
    assert_eq!(d10.hidden, d1.hidden);
    assert_eq!(d10.network_factor, d1.network_factor);
    for (a, b) in d1.joints.iter().zip(&d10.joints) {
        for (what, x, y) in [
            ("M_jj", a.m_jj_max, b.m_jj_max),
            ("tau*", a.tau_star_max_nm, b.tau_star_max_nm),
            ("kp", a.kp, b.kp),
            ("kd", a.kd, b.kd),
            // α_j β_j = κ ρ_j: β_j moves with the output scale (the next test).
            (
                "alpha beta_j",
                a.alpha * a.network_factor,
                b.alpha * b.network_factor,
            ),
            ("delta", a.delta, b.delta),
        ] {
            assert!(
                (y / x - 10.0).abs() < 1e-6,
                "{} {what}: {x} -> {y}, not 10 x",
                a.joint
            );
        }
    }
    assert_eq!(
        c10.nn.delta,
        PerJoint::Each(d10.joints.iter().map(|j| j.delta).collect())
    );
}

#[test]
fn delta_is_half_a_full_step_of_the_law_and_follows_the_control_period() {
    // δ_j = ½ α_j β_j dt = ½ κ ρ_j dt: twice the control period, twice the boundary layer, and
    // α, which is a rate, unchanged. The RMS rate beside the peak is recorded, never above it.
    let model = root().join("models/three_link.xml");
    let (_, d1) = design_of(&model, &[]);
    let (_, d2) = design_of(&model, &["sim.dt_s=0.002"]);
    assert_eq!(d1.rule.delta_steps, Some(0.5));
    assert!((d2.rule.delta_s / d1.rule.delta_s - 2.0).abs() < 1e-12);
    for (a, b) in d1.joints.iter().zip(&d2.joints) {
        let full_step = a.alpha * a.network_factor * 1e-3;
        assert!((a.delta / (0.5 * full_step) - 1.0).abs() < 1e-12, "{a:?}");
        assert!((b.delta / a.delta - 2.0).abs() < 1e-12, "{a:?} {b:?}");
        assert_eq!(a.alpha, b.alpha);
        assert!(a.tau_star_rate_rms_nm_s > 0.0);
        assert!(a.tau_star_rate_rms_nm_s <= a.tau_star_rate_nm_s, "{a:?}");
    }
}

#[test]
fn ten_times_the_masses_scale_the_output_layer_outside_the_band() {
    // The output layer's scale s_j: 1 for a peak ideal torque between 1 and 80 N m, else the
    // peak over the nearer end, capped by the PD's gains (the next tests); the σ radius and the projection bound of w2 are 7 and 2 N m
    // times s_j, β_j = 1 + s_j² (β − 1) and α_j = κ ρ_j / β_j.
    let dir = tempfile::tempdir().unwrap();
    let mut designs = Vec::new();
    for factor in [0.1, 1.0, 10.0] {
        let model = scaled_three_link(dir.path(), factor);
        let path = dir.path().join(format!("three_link_{factor}.xml"));
        std::fs::rename(&model, &path).unwrap();
        designs.push(design_of(&path, &REFERENCE).1);
    }
    let band = |t: f64| {
        if t < 1.0 {
            t
        } else if t > 80.0 {
            t / 80.0
        } else {
            1.0
        }
    };
    let mut outside = 0;
    let g = input_gain(HIDDEN, 1.0, Activation::Tanh);
    for d in &designs {
        for j in &d.joints {
            let cap = PD_SHARE * j.kp.min(j.kd) / g;
            assert!((j.output_scale_cap / cap - 1.0).abs() < 1e-12, "{j:?}");
            let s = band(j.tau_star_max_nm).min(cap);
            outside += usize::from(band(j.tau_star_max_nm) != 1.0);
            assert!((j.output_scale / s - 1.0).abs() < 1e-12, "{j:?}");
            assert!((j.sigma_w2_radius - 7.0 * s).abs() < 1e-9, "{j:?}");
            assert!((j.projection_b_w2 - 2.0 * s).abs() < 1e-9, "{j:?}");
            let beta = 1.0 + s * s * (d.network_factor - 1.0);
            assert!((j.network_factor / beta - 1.0).abs() < 1e-12, "{j:?}");
            let alpha = 5.0 * j.rate_used_nm_s / beta;
            assert!((j.alpha / alpha - 1.0).abs() < 1e-12, "{j:?}");
        }
    }
    // The three-link arm's 45 / 18 / 3.5 N m: ×10 puts the shoulder and elbow above 80 N m
    // (s = 5.7, 2.3), ×0.1 the wrist below 1 N m (s = 0.35): the rule is exercised both ways,
    // and inside the band a 10× heavier joint keeps s = 1 (α, δ ×10 as before).
    assert!(outside >= 3, "{outside}");
    let (light, heavy) = (&designs[1].joints[0], &designs[2].joints[0]);
    assert!((heavy.output_scale / (light.tau_star_max_nm * 10.0 / 80.0) - 1.0).abs() < 1e-6);
    assert_eq!(designs[1].joints[1].output_scale, 1.0);
    // The wrist's kD (0.89 N m s/rad at ×1, 0.089 at ×0.1) caps it below the band's scale.
    for d in &designs[..2] {
        let wrist = &d.joints[2];
        assert!(
            wrist.output_scale < band(wrist.tau_star_max_nm),
            "{wrist:?}"
        );
        assert_eq!(wrist.output_scale, wrist.output_scale_cap);
    }
}

#[test]
fn auto_without_a_model_is_refused_at_bind() {
    let sets: Vec<String> = REFERENCE.iter().map(|s| s.to_string()).collect();
    let c = Config::load(Some(&auto_toml()), &sets).unwrap();
    let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
    let err = c
        .bind(Path::new("arm.xml"), &names)
        .unwrap_err()
        .to_string();
    assert!(err.contains("pd.kp") && err.contains("\"auto\""), "{err}");
}

#[test]
fn smfel_config_prints_the_derived_numbers() {
    let out = Command::new(env!("CARGO_BIN_EXE_smfel"))
        .args([
            "config",
            "models/puma560.xml",
            "--config",
            "configs/auto.toml",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("# design (\"auto\""), "{text}");
    assert!(text.contains("#   wrist_bend:"), "{text}");
    // Still TOML, and the echo carries the numbers.
    let table: toml::Table = text.parse().unwrap();
    assert_eq!(table["nn"]["hidden"].as_integer(), Some(HIDDEN as i64));
    assert_eq!(table["pd"]["kp"].as_array().map(|a| a.len()), Some(6));
}

#[test]
fn an_arm_without_preset_or_gains_is_pointed_to_auto_toml() {
    let dir = tempfile::tempdir().unwrap();
    let model = scaled_three_link(dir.path(), 1.0);
    let sets: Vec<String> = REFERENCE.iter().map(|s| s.to_string()).collect();
    let (c, _) = Config::load_for_model(&model, None, &sets).unwrap();
    let names: Vec<String> = ["shoulder", "elbow", "wrist"].map(String::from).to_vec();
    let err = c.bind(&model, &names).unwrap_err().to_string();
    assert!(err.contains("configs/auto.toml"), "{err}");
}

#[test]
fn the_output_band_is_a_key_and_a_point_band_scales_every_joint() {
    // nn.robust.auto_output_band_nm = [20, 20]: every joint's output layer by max |τ*_j| / 20,
    // the rest of the design unchanged; the band is recorded in the design's rule.
    let model = root().join("models/three_link.xml");
    let (_, base) = design_of(&model, &REFERENCE);
    let mut sets = REFERENCE.to_vec();
    sets.push("nn.robust.auto_output_band_nm=[20, 20]");
    let (_, point) = design_of(&model, &sets);
    assert_eq!(base.rule.output_band_nm, Some([1.0, 80.0]));
    assert_eq!(point.rule.output_band_nm, Some([20.0, 20.0]));
    let g = input_gain(HIDDEN, 1.0, Activation::Tanh);
    for (b, p) in base.joints.iter().zip(&point.joints) {
        let s = (p.tau_star_max_nm / 20.0).min(PD_SHARE * p.kp.min(p.kd) / g);
        assert!((p.output_scale / s - 1.0).abs() < 1e-12, "{p:?}");
        assert!((p.sigma_w2_radius - 7.0 * s).abs() < 1e-9, "{p:?}");
        assert_eq!(
            (p.kp, p.kd, p.rate_used_nm_s),
            (b.kp, b.kd, b.rate_used_nm_s)
        );
        let beta = 1.0 + s * s * (point.network_factor - 1.0);
        assert!((p.alpha / (5.0 * p.rate_used_nm_s / beta) - 1.0).abs() < 1e-12);
    }
    // A band upside down, or not positive, is refused naming the key.
    for bad in ["[80, 1]", "[0, 80]", "[1, inf]"] {
        let mut sets: Vec<String> = REFERENCE.iter().map(|s| s.to_string()).collect();
        sets.push(format!("nn.robust.auto_output_band_nm={bad}"));
        let err = Config::load_for_model(&model, Some(&auto_toml()), &sets).unwrap_err();
        assert!(
            err.to_string().contains("nn.robust.auto_output_band_nm"),
            "{bad}: {err}"
        );
    }
}

/// Condition (11)'s design check reads each joint's own projection bound B_W2 when
/// `projection_b_w2 = "auto"` scales it (the user arm's light wrist gets less than the base 2 N m),
/// not the config's scalar base.
#[test]
fn condition_11_reads_each_joints_own_auto_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_smfel"))
        .args([
            "run",
            "models/user_arm.xml",
            "--config",
            "configs/auto.toml",
        ])
        .args([
            "--duration",
            "0.5",
            "--no-plots",
            "--no-baseline",
            "--log-format",
            "none",
        ])
        .arg("--out")
        .arg(dir.path())
        .env_remove("SMFEL_DURATION")
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let joints = s["design"]["joints"].as_array().unwrap();
    let theorem = s["theorem"].as_array().unwrap();
    assert_eq!(joints.len(), theorem.len());
    for (j, t) in joints.iter().zip(theorem) {
        assert_eq!(t["design"]["b_w2"], j["projection_b_w2"], "{t}");
    }
    assert!(
        joints
            .iter()
            .any(|j| j["projection_b_w2"].as_f64() != Some(2.0)),
        "a joint with its own bound"
    );
}

#[test]
fn the_output_scale_keeps_the_initial_networks_slopes_under_half_the_pd_gains() {
    // The light four-link arm (models/generated): the PD rule's kD is 2.5, 0.84, 0.19 and
    // 0.021 N m s/rad, below 2 g = 7.4 on every joint, so every output scale is capped at
    // PD_SHARE kD / g, and the initial network's RMS slope g s_j from ė is half of kD.
    let model = root().join("models/generated/light_four_link.xml");
    let (config, d) = design_of(&model, &[]);
    let g = input_gain(HIDDEN, 1.0, Activation::Tanh);
    assert!((d.input_gain / g - 1.0).abs() < 1e-12);
    assert!((g - 3.70).abs() < 0.01, "{g}");
    assert_eq!(d.rule.pd_share, Some(PD_SHARE));
    for j in &d.joints {
        assert!(j.kd < 2.0 * g, "{j:?}");
        assert!(
            (g * j.output_scale / (PD_SHARE * j.kd) - 1.0).abs() < 1e-12,
            "{j:?}"
        );
        // The whole output layer follows: its σ radius, bound and bracket.
        assert!(
            (j.sigma_w2_radius - 7.0 * j.output_scale).abs() < 1e-12,
            "{j:?}"
        );
        let beta = 1.0 + j.output_scale.powi(2) * (d.network_factor - 1.0);
        assert!((j.network_factor / beta - 1.0).abs() < 1e-12, "{j:?}");
    }
    // Given gains are the ones capped by: kD = 100 on every joint lifts the cap above the band.
    let (_, stiff) = design_of(&model, &["pd.kp=1000", "pd.kd=100"]);
    for (j, base) in stiff.joints.iter().zip(&d.joints) {
        assert!((j.output_scale_cap / (PD_SHARE * 100.0 / g) - 1.0).abs() < 1e-12);
        assert!(j.output_scale > base.output_scale, "{j:?}");
    }
    // The paper arm's joints (kD 105 and 20) are not capped.
    let (_, paper) = design_of(&root().join("models/two_link.xml"), &[]);
    assert!(
        paper.joints.iter().all(|j| j.output_scale >= 1.0),
        "{paper:?}"
    );
    drop(config);
}

#[test]
fn the_hidden_layers_radius_and_bound_follow_the_network() {
    // configs/robust.toml's 12 and 4 for 200 neurons, inputs (e, ė), weights in ±1, exactly;
    // ‖W1‖_F's expected initial value √(n (m + 1) r²/3) scales the radius, a row's √((m + 1)
    // r²/3) the bound.
    let model = root().join("models/three_link.xml");
    let (c, d) = design_of(&model, &REFERENCE);
    assert_eq!(
        (d.sigma_w1_radius, d.projection_b_w1),
        (Some(12.0), Some(4.0))
    );
    let robust = c.nn.robust.as_ref().unwrap();
    assert_eq!(
        (robust.sigma_w1_radius, robust.projection_b_w1),
        (Some(12.0), Some(4.0))
    );
    // 50 neurons: ‖W1‖_F halves, a row's norm stays. Weights in ±0.5: both halve.
    let mut sets = REFERENCE.to_vec();
    sets.push("nn.hidden=50");
    let (c, d) = design_of(&model, &sets);
    assert!((d.sigma_w1_radius.unwrap() - 6.0).abs() < 1e-12, "{d:?}");
    assert_eq!(d.projection_b_w1, Some(4.0));
    assert_eq!(c.nn.robust.unwrap().sigma_w1_radius, d.sigma_w1_radius);
    sets.push("nn.init_range=0.5");
    let (_, d) = design_of(&model, &sets);
    assert!((d.sigma_w1_radius.unwrap() - 3.0).abs() < 1e-12, "{d:?}");
    assert!((d.projection_b_w1.unwrap() - 2.0).abs() < 1e-12, "{d:?}");
    // Four input signals (e, ė and the arm's three q_des, minus ...): m = 5, so √(6/3).
    let mut sets = REFERENCE.to_vec();
    sets.push(r#"nn.inputs=["e", "de", "arm_q_des"]"#);
    let (_, d) = design_of(&model, &sets);
    let b = 4.0 * 2f64.sqrt();
    assert!((d.projection_b_w1.unwrap() - b).abs() < 1e-12, "{d:?}");
    // A number given is kept, and the design says it derived nothing for it.
    let mut sets = REFERENCE.to_vec();
    sets.push("nn.robust.sigma_w1_radius=9");
    let (c, d) = design_of(&model, &sets);
    assert_eq!(c.nn.robust.unwrap().sigma_w1_radius, Some(9.0));
    assert_eq!(d.sigma_w1_radius, None);
}

#[test]
fn a_sinusoidal_ideal_torque_has_peak_rate_sqrt_2_times_its_rms_rate() {
    // One hinge about the vertical, a point mass: gravity does nothing, M is constant, and
    // τ* = M q̈_des is a sinusoid of the reference's period. Its rate over 10 ms windows has
    // peak / RMS = √2, as any sinusoid (the windows scale both alike).
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("turntable.xml");
    std::fs::write(
        &model,
        r#"<mujoco model="turntable">
  <option timestep="0.001"/>
  <worldbody>
    <body name="arm">
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom type="sphere" size="0.05" pos="0.5 0 0" mass="2" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor name="m" joint="yaw"/></actuator>
</mujoco>"#,
    )
    .unwrap();
    let sets = [
        "trajectory.offset_rad=[0.0]",
        "trajectory.amplitude_rad=[0.5]",
        "trajectory.period_s=[2.0]",
        "trajectory.phase_rad=0.0",
    ];
    let (_, d) = design_of(&model, &sets);
    let j = &d.joints[0];
    let ratio = j.tau_star_rate_nm_s / j.tau_star_rate_rms_nm_s;
    assert!((ratio - 2f64.sqrt()).abs() < 1e-3, "{ratio} {j:?}");
    // And the peak rate is the sinusoid's: M a ω³ (sinc of the 10 ms window aside).
    let (m, w) = (j.m_jj_max, std::f64::consts::PI);
    assert!(
        (j.tau_star_rate_nm_s / (m * 0.5 * w.powi(3)) - 1.0).abs() < 1e-3,
        "{j:?}"
    );
}
