//! Property tests over every key of the schema: random configurations never panic the loader,
//! and whatever it accepts holds the values it was given, reloads from its own TOML as itself,
//! is in range and binds or is refused naming a key.
//! Bounded by proptest's case count (PROPTEST_CASES, default 256 per property).

use proptest::prelude::*;
use smfel::config::{Config, ConfigError};

/// Every leaf key of the schema (checked against it below), and a few that are not.
const KEYS: &[&str] = &[
    "sim.controller",
    "sim.duration_s",
    "sim.dt_s",
    "sim.max_abs_dq_rad_s",
    "sim.baseline",
    "pd.kp",
    "pd.kd",
    "nn.hidden",
    "nn.activation",
    "nn.inputs",
    "nn.alpha",
    "nn.delta",
    "nn.init_range",
    "nn.seed",
    "nn.eta",
    "nn.freeze_after_s",
    "nn.robust.dead_zone_nm",
    "nn.robust.e_mod_kappa",
    "nn.robust.sigma",
    "nn.robust.sigma_w1_radius",
    "nn.robust.sigma_w2_radius",
    "nn.robust.projection_b_w1",
    "nn.robust.projection_b_w2",
    "nn.robust.leak_bias",
    "nn.robust.alpha_gamma",
    "nn.robust.alpha_nu",
    "nn.robust.alpha_min",
    "nn.robust.alpha_max",
    "trajectory.offset_rad",
    "trajectory.amplitude_rad",
    "trajectory.period_s",
    "trajectory.phase_rad",
    "trajectory.kind",
    "trajectory.amplitudes_rad",
    "trajectory.periods_s",
    "trajectory.phases_rad",
    "trajectory.random_phases_seed",
    "trajectory.waypoints_rad",
    "trajectory.move_s",
    "trajectory.hold_s",
    "nn.input_scale",
    "phases",
    "metrics.transient_s",
    "metrics.elim_fraction",
    "metrics.window_s",
    "computed_torque.mass_scale",
    "pid.ki",
    "smc.gain",
    "smc.phi",
    "log.network",
    "log.seconds",
    "log.every",
    "log.trajectory",
    "scenario.payload.mass_kg",
    "scenario.payload.at_s",
    "scenario.payload.inertia_kgm2",
    "scenario.friction.damping",
    "scenario.friction.frictionloss_nm",
    "scenario.disturbance.kind",
    "scenario.disturbance.torque_nm",
    "scenario.disturbance.start_s",
    "scenario.disturbance.duration_s",
    "scenario.disturbance.frequency_hz",
    "scenario.disturbance.seed",
    "scenario.sensor_noise.q_std_rad",
    "scenario.sensor_noise.dq_std_rad_s",
    "scenario.sensor_noise.cutoff_hz",
    "scenario.sensor_noise.seed",
    "scenario.actuator.torque_limit_nm",
    "scenario.actuator.lag_s",
    "scenario.actuator.delay_steps",
    "scenario.model_error.mass_scale",
    "scenario.model_error.informed",
    "nn.bogus",
    "scenario.bogus.x",
    "bogus",
    "sim",
    "scenario",
];

/// The keys above that name no leaf of the schema.
const NOT_LEAVES: &[&str] = &["nn.bogus", "scenario.bogus.x", "bogus", "sim", "scenario"];

fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        (-5i64..2000).prop_map(|v| v.to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
        (0.0f64..2000.0).prop_map(|v| format!("{v:?}")),
        (0.0f64..1.0).prop_map(|v| format!("{v:?}")),
        prop::sample::select(vec![
            "\"tanh\"",
            "\"logistic\"",
            "\"pd\"",
            "\"smfel\"",
            "\"e\"",
            "\"x\"",
            "\"pid\"",
            "\"smc\"",
            "\"computed_torque\"",
            "\"fel_gradient\"",
            "\"integrator\"",
            "\"step\"",
            "\"sinusoid\"",
            "\"noise\"",
            "\"csv\"",
            "\"arrow\"",
            "true",
            "false",
            "{}"
        ])
        .prop_map(String::from),
        "[a-z\"]{0,6}".prop_map(|s| format!("\"{}\"", s.replace('"', ""))),
    ];
    prop_oneof![
        3 => leaf.clone(),
        1 => prop::collection::vec(leaf, 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => prop::collection::vec(prop::sample::select(vec!["\"e\"", "\"de\"", "\"q\"", "\"dq\"", "\"q_des\"", "\"dq_des\"", "\"z\""]), 0..5)
            .prop_map(|v| format!("[{}]", v.join(", "))),
    ]
}

/// A TOML document of up to ten `key = value` pairs, each under its table, and the pairs.
fn document() -> impl Strategy<Value = (String, Vec<(&'static str, String)>)> {
    prop::collection::vec((prop::sample::select(KEYS), value()), 0..10).prop_map(|pairs| {
        let text = pairs
            .iter()
            .map(|(key, value)| match key.split_once('.') {
                Some((table, leaf)) => format!("[{table}]\n{leaf} = {value}\n"),
                None => format!("{key} = {value}\n"),
            })
            .collect();
        (text, pairs)
    })
}

/// `config` as the TOML value tree it serializes to (what summary.json records).
fn tree(config: &Config) -> toml::Value {
    toml::Value::try_from(config).expect("an accepted config serializes")
}

/// The value at dotted `key` in `tree`, if any.
fn at<'a>(tree: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(tree, |node, part| node.get(part))
}

/// `a` and `b` are the same TOML value, an integer equal to the float it became.
fn same(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value::{Array, Float, Integer};
    match (a, b) {
        (Integer(x), Float(y)) | (Float(y), Integer(x)) => *x as f64 == *y,
        (Float(x), Float(y)) => x == y || (x.is_nan() && y.is_nan()),
        (Array(x), Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b)),
        (toml::Value::Table(x), toml::Value::Table(y)) => {
            x.len() == y.len() && x.iter().all(|(k, a)| y.get(k).is_some_and(|b| same(a, b)))
        }
        _ => a == b,
    }
}

/// What the loader must get right about a config it accepted: the value given for `key` is
/// the value the config holds there (not dropped, renamed or clamped), the config reloads
/// from what it serializes to as itself (summary.json's `config` reruns the run), it is in
/// the ranges the README documents (checked here, not by the loader's own `validate`), and it
/// binds to the paper's arm or is refused naming a key.
fn accepted_holds_what_was_set(config: &Config, sets: &[(&str, &str)], defaults: &Config) {
    let t = tree(config);
    for &(key, raw) in sets {
        match at(&t, key) {
            Some(held) if !held.is_table() => {
                let given = smfel::config::layers::set_value(raw);
                assert!(same(held, &given), "{key} = {raw}: the config holds {held}");
            }
            Some(_) => {}
            // Not serialized: a default that summary.json leaves out, so (one key set) the
            // run is the default one.
            None if sets.len() > 1 => {}
            None => assert!(
                same(&t, &tree(defaults)),
                "{key} = {raw} was accepted and dropped"
            ),
        }
    }
    let text = toml::to_string(config).expect("serializes as TOML");
    let again = Config::from_toml_str(&text, "reloaded").expect("its own TOML reloads");
    // (Compared as trees: the keys checked only at binding, nn.eta, may hold a NaN.)
    assert!(
        same(&tree(&again), &t),
        "the reloaded config differs:\n{text}"
    );
    let positive = |v: f64| v > 0.0 && v.is_finite();
    assert!(positive(config.sim.dt_s) && positive(config.sim.duration_s));
    assert!(config.steps() >= 1);
    assert!(config.nn.delta.values().iter().all(|d| positive(*d)));
    assert!(config
        .nn
        .alpha
        .values()
        .iter()
        .all(|a| *a >= 0.0 && a.is_finite()));
    assert!((1..=1000).contains(&config.nn.hidden));
    assert!(config.metrics.elim_fraction > 0.0 && config.metrics.elim_fraction <= 1.0);
    if let Some(pd) = &config.pd {
        assert!(pd.kd.values().iter().all(|k| positive(*k)));
    }
    if config.nn.robust.is_some() {
        assert_eq!(
            config.sim.controller.name(),
            "smfel",
            "only law (10) is robust"
        );
    }
    // Whatever was accepted binds to the paper's arm or is refused with a key, never a panic.
    let joints = ["shoulder".to_string(), "elbow".to_string()];
    if let Err(e) = config.bind(std::path::Path::new("models/two_link.xml"), &joints) {
        assert!(matches!(e, ConfigError::Key { .. }), "{e}");
    }
}

fn defaults() -> Config {
    Config::load_for_model(&two_link(), None, &[]).unwrap().0
}

/// Every leaf of `tree`, dotted.
fn leaves(tree: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match tree.as_table() {
        Some(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(v, &key, out);
            }
        }
        None => out.push(prefix.to_string()),
    }
}

#[test]
fn the_key_list_is_every_key_of_the_schema() {
    // The defaults with every optional table switched on: each of their leaves is in KEYS,
    // and every listed key but the bogus ones is a leaf of one of them (the robust law's,
    // whose options exclude each other, in two configs).
    let on = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        tree(&Config::load_for_model(&two_link(), None, &sets).unwrap().0)
    };
    let scenarios = on(&[
        "scenario.payload.inertia_kgm2=0.1",
        "scenario.friction.damping=1",
        "scenario.disturbance.duration_s=0.5",
        "scenario.sensor_noise.cutoff_hz=50",
        "scenario.actuator.torque_limit_nm=30",
        "scenario.model_error.informed=true",
        "nn.freeze_after_s=2",
        "pid.ki=5",
        "log.every=2",
    ]);
    let sigma = on(&[
        "nn.robust.sigma=0.1",
        "nn.robust.sigma_w1_radius=1",
        "nn.robust.sigma_w2_radius=50",
        "nn.robust.projection_b_w1=1",
        "nn.robust.projection_b_w2=50",
        "log.trajectory=\"arrow\"",
    ]);
    let adaptive = on(&[
        "nn.robust.alpha_gamma=1",
        "nn.robust.alpha_nu=0.1",
        "nn.robust.alpha_min=10",
        "nn.robust.alpha_max=1000",
    ]);
    // The other reference kinds, the inputs' scales and phases (an array: one leaf).
    let multisine = on(&[
        "trajectory={kind=\"multisine\", offset_rad=0, amplitudes_rad=[0.1, 0.2], \
         periods_s=[2, 0.7], phases_rad=[0, 1]}",
        "nn.input_scale=[1, 2]",
        "phases=[{duration_s=2}, {duration_s=2, learn=false}]",
    ]);
    let seeded = on(&[
        "trajectory={kind=\"multisine\", offset_rad=0, amplitudes_rad=[0.1], periods_s=[2], \
         random_phases_seed=3}",
    ]);
    let min_jerk =
        on(&["trajectory={kind=\"min_jerk\", waypoints_rad=[0, 0.5], move_s=1, hold_s=0.5}"]);
    let mut all = Vec::new();
    for t in [
        &scenarios, &sigma, &adaptive, &multisine, &seeded, &min_jerk,
    ] {
        leaves(t, "", &mut all);
    }
    // trajectory and pd are the preset's; both serialized.
    for leaf in &all {
        assert!(KEYS.contains(&leaf.as_str()), "{leaf} is missing from KEYS");
    }
    for key in KEYS.iter().filter(|k| !NOT_LEAVES.contains(k)) {
        assert!(
            all.iter().any(|l| l == key),
            "{key} is no key of the schema"
        );
    }
}

fn two_link() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml")
}

proptest! {
    #[test]
    fn random_documents_never_panic((doc, pairs) in document()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("random.toml");
        std::fs::write(&path, &doc).unwrap();
        match Config::load_for_model(&two_link(), Some(&path), &[]) {
            Ok((config, _)) => {
                let sets: Vec<(&str, &str)> = pairs.iter().map(|(k, v)| (*k, v.as_str())).collect();
                accepted_holds_what_was_set(&config, &sets, &defaults())
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(!msg.contains('\n'), "one line: {}", msg);
                prop_assert!(msg.contains("random.toml"), "names the file: {}", msg);
            }
        }
    }

    #[test]
    fn random_overrides_never_panic(key in prop::sample::select(KEYS), value in value()) {
        match Config::load_for_model(&two_link(), None, &[format!("{key}={value}")]) {
            Ok((config, _)) => {
                accepted_holds_what_was_set(&config, &[(key, value.as_str())], &defaults())
            }
            Err(ConfigError::Key { key: named, .. }) => prop_assert!(!named.is_empty()),
            Err(ConfigError::Set { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected error kind: {}", other),
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = Config::from_toml_str(&text, "fuzz");
    }
}
