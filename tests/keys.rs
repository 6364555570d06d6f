//! Issue 22 item 3: the program documents its keys. The table of src/config/keys.rs against
//! the schema (both ways), against docs/configuration.md (generated between markers;
//! `SMFEL_BLESS_DOCS=1 cargo test --release --test keys` rewrites it), `smfel config --keys`,
//! the "did you mean" of unknown keys and model paths, and `smfel config --origin`.

mod common;

use smfel::config::keys::{self, KEYS};
use smfel::config::Config;

#[test]
fn every_serialized_key_is_in_the_table() {
    // The paper arm's configuration (its preset gives [pd] and [trajectory]) with every
    // controller's table: what `smfel config` prints.
    let mut configs = vec![Config::paper_arm()];
    // Every shipped preset over the defaults (the robust one has [nn.robust]), and scenarios on.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    for entry in std::fs::read_dir(dir).unwrap() {
        if let Ok(c) = Config::load(Some(&entry.unwrap().path()), &[]) {
            configs.push(c);
        }
    }
    let sets: Vec<String> = [
        "scenario.payload.mass_kg=1",
        "scenario.friction.damping=0.1",
        "scenario.disturbance.torque_nm=1",
        "scenario.sensor_noise.q_std_rad=0.001",
        "scenario.actuator.lag_s=0.01",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    configs.push(Config::load(None, &sets).unwrap());
    let mut all = std::collections::BTreeSet::new();
    for config in &configs {
        let value = toml::Value::try_from(config).unwrap();
        all.extend(smfel::config::layers::leaf_keys(value.as_table().unwrap()));
    }
    assert!(all.len() > 45, "{all:?}");
    for key in &all {
        assert!(
            keys::find(key).is_some(),
            "`{key}` is not in src/config/keys.rs"
        );
    }
}

#[test]
fn every_key_in_the_table_is_one_the_loader_knows() {
    // A misspelt key is refused as unknown: the probe can tell.
    let err = Config::load(None, &["nn.alphaa=\"__probe__\"".to_string()]).unwrap_err();
    assert!(err.to_string().contains("unknown field"), "{err}");
    let err = Config::load(None, &["pid.kii=\"__probe__\"".to_string()]).unwrap_err();
    assert!(err.to_string().contains("unknown field"), "{err}");
    for k in KEYS {
        let set = format!("{}=\"__probe__\"", k.key);
        if let Err(e) = Config::load(None, &[set]) {
            let msg = e.to_string();
            assert!(
                !msg.contains("unknown field") && !msg.contains("is not a table"),
                "`{}` is in the table but not in the schema: {msg}",
                k.key
            );
        }
    }
}

#[test]
fn the_docs_hold_the_generated_table() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/configuration.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let begin = text.find(keys::DOCS_BEGIN).expect("the begin marker");
    let end = text.find(keys::DOCS_END).expect("the end marker") + keys::DOCS_END.len() + 1;
    let generated = keys::keys_markdown();
    if std::env::var_os("SMFEL_BLESS_DOCS").is_some() {
        let new = format!("{}{}{}", &text[..begin], generated, &text[end..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        &text[begin..end],
        generated,
        "docs/configuration.md's key table differs from src/config/keys.rs: \
         SMFEL_BLESS_DOCS=1 cargo test --release --test keys rewrites it"
    );
}

#[test]
fn config_keys_prints_every_key() {
    let out = common::run(&["config", "--keys"]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for k in KEYS {
        assert!(
            text.lines()
                .any(|l| l.starts_with(&format!("{}  (", k.key))),
            "{}: {text}",
            k.key
        );
    }
    let md = common::run(&["config", "--keys", "--markdown"]);
    assert_eq!(String::from_utf8_lossy(&md.stdout), keys::keys_markdown());
}

#[test]
fn unknown_keys_and_model_paths_get_a_did_you_mean() {
    let out = common::run(&["run", "--set", "nn.alpah=3", "--out", "/nonexistent/x"]);
    common::assert_clean_error(&out, 2, &["nn.alpah", "did you mean `nn.alpha`?"]);
    let out = common::run(&["run", "--set", "scenario.payload.mas_kg=3"]);
    common::assert_clean_error(&out, 2, &["did you mean `scenario.payload.mass_kg`?"]);
    let out = common::run(&["run", "models/two_lnk.xml", "--out", "/nonexistent/x"]);
    common::assert_clean_error(
        &out,
        2,
        &["two_lnk.xml", "did you mean models/two_link.xml?"],
    );
    // Far from every key: no guess.
    let out = common::run(&["run", "--set", "sim.zzzzzzzz=3"]);
    common::assert_clean_error(&out, 2, &["unknown field"]);
    assert!(!common::stderr(&out).contains("did you mean"));
}

#[test]
fn config_origin_names_the_layer_of_each_value_and_resolves_derived_ones() {
    let out = common::run(&[
        "config",
        "models/two_link.xml",
        "--origin",
        "--set",
        "nn.alpha=250",
        "--set",
        "sim.controller=pid",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let line = |key: &str| {
        text.lines()
            .find(|l| l.starts_with(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("{key}: {text}"))
            .to_string()
    };
    assert!(line("nn.alpha").ends_with("# --set"), "{text}");
    assert!(line("pd.kp").ends_with("# configs/two_link.toml"), "{text}");
    assert!(line("nn.hidden").ends_with("# defaults"), "{text}");
    // kI = kP² / (4 kD) = 1000² / 400 = 2500 on both joints, resolved.
    assert!(
        line("pid.ki").starts_with("pid.ki = [2500, 2500]"),
        "{text}"
    );
    assert!(line("pid.ki").contains("derived"), "{text}");
    // "auto" printed as its numbers.
    let out = common::run(&[
        "config",
        "models/user_arm.xml",
        "--config",
        "configs/auto.toml",
        "--origin",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let kp = text.lines().find(|l| l.starts_with("pd.kp = [")).unwrap();
    assert!(kp.ends_with("# auto (derived from the model)"), "{kp}");
    let ct = text
        .lines()
        .find(|l| l.starts_with("computed_torque.kp = "))
        .unwrap();
    assert!(
        ct.starts_with("computed_torque.kp = [900, 900, 900, 900]"),
        "{ct}"
    );
    assert!(!text.contains("\"auto\""), "{text}");
}
