//! The Gaussian RBF network kind (`nn.network = "rbf"`, issue 17): LMS on fixed features fits a
//! smooth function; law (10) trains it as a normalised sign-error LMS (its centres fixed), in a
//! closed-loop run too.

use std::path::Path;

use rand::{Rng, SeedableRng};
use smfel::config::Config;
use smfel::control::fel::law::{smooth_sign, Gradient, LearningLaw, SlidingMode};
use smfel::control::fel::network::{rbf_centres, Network, RbfCentres};
use smfel::nalgebra::DVector;
use smfel::sim::Status;

mod common;

fn target(x: &[f64]) -> f64 {
    0.5 * (std::f64::consts::PI * x[0]).sin() + x[1] * x[1] - 0.3 * x[0] * x[1]
}

/// An RBF network on a 10 × 10 grid over [−1, 1]², σ = 0.25, trained by the gradient law on
/// s_c = τn − f(x) at random inputs, reaches an RMS error below 3 % of f's RMS on a test grid
/// (an untrained one, w2 = 0, has 100 %).
#[test]
fn lms_on_fixed_features_fits_a_smooth_function() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let centres = rbf_centres(RbfCentres::Grid, 100, 2, &mut rng);
    assert_eq!((centres[(0, 0)], centres[(99, 1)]), (-1.0, 1.0));
    let mut net = Network::rbf(centres.clone(), 0.25, DVector::zeros(101));
    let mut law = Gradient { eta: 1.0 };
    for _ in 0..100_000 {
        let x = [rng.gen_range(-1.0..=1.0), rng.gen_range(-1.0..=1.0)];
        net.inputs_mut().copy_from_slice(&x);
        let out = net.forward();
        law.learn(&mut net, out - target(&x), 0.2);
    }
    assert_eq!(net.w1().columns(0, 2), centres, "the centres stay fixed");
    let (mut se, mut ss) = (0.0, 0.0);
    for a in 0..21 {
        for b in 0..21 {
            let x = [-1.0 + a as f64 * 0.1, -1.0 + b as f64 * 0.1];
            net.inputs_mut().copy_from_slice(&x);
            se += (net.forward() - target(&x)).powi(2);
            ss += target(&x).powi(2);
        }
    }
    let relative = (se / ss).sqrt();
    assert!(relative < 0.03, "relative RMS error {relative}");
}

/// Law (10) on an RBF network: only w2 moves, by −(T_H / T_HᵀT_H) α sgn(s_c) dt, so the output
/// at the same input moves by exactly −α sgn(s_c) dt (identity (15) with A = 0).
#[test]
fn law_10_is_a_normalised_sign_error_lms_on_the_features() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut net = Network::random_rbf(RbfCentres::Random, 30, 3, 0.8, 0.5, &mut rng);
    let before_w1 = net.w1().clone();
    let mut law = SlidingMode {
        alpha: 40.0,
        delta: 0.05,
    };
    for (k, s_c) in [2.0, -0.3, 0.01, 7.0].into_iter().enumerate() {
        net.inputs_mut()
            .copy_from_slice(&[0.3 - 0.2 * k as f64, -0.5, 0.1 * k as f64]);
        let before = net.forward();
        law.learn(&mut net, s_c, 1e-3);
        let moved = net.forward() - before;
        let predicted = -40.0 * smooth_sign(s_c, 0.05) * 1e-3;
        assert!((moved - predicted).abs() < 1e-12, "{moved} vs {predicted}");
    }
    assert_eq!(net.w1(), &before_w1);
}

/// `nn.network = "rbf"` with law (10) and with the gradient law runs closed loop on the paper
/// arm (analytic plant, 1.5 s) to the end, its errors finite.
#[test]
fn rbf_runs_closed_loop_with_every_law() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    for controller in ["smfel", "fel_gradient"] {
        let sets: Vec<String> = [
            format!("sim.controller={controller}"),
            "nn.network=\"rbf\"".into(),
            "nn.hidden=40".into(),
            "nn.inputs=[\"arm_q_des\", \"arm_dq_des\", \"arm_ddq_des\"]".into(),
        ]
        .to_vec();
        let (config, _) = Config::load_for_model(&model, None, &sets).unwrap();
        let (status, m) = common::run_analytic(&model, &config, 1500);
        assert_eq!(status, Status::Completed, "{controller}");
        assert!(
            m.iter()
                .all(|j| j.rms_e_after_rad.is_some_and(f64::is_finite)),
            "{controller}"
        );
    }
}

#[test]
fn rbf_keys_are_checked_by_name() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml");
    let key = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match Config::load_for_model(&model, None, &sets) {
            Err(smfel::config::ConfigError::Key { key, .. }) => key,
            other => panic!("expected a key error, got {other:?}"),
        }
    };
    assert_eq!(key(&["nn.rbf_width=0.5"]), "nn.rbf_width");
    assert_eq!(
        key(&["nn.network=\"rbf\"", "nn.rbf_width=0"]),
        "nn.rbf_width"
    );
    assert_eq!(key(&["nn.rbf_centres=\"grid\""]), "nn.rbf_centres");
}
