//! Issue 22's Done-when, checked on two arms that no shipped model, preset or design constant
//! was made from (tests/models/pedestal_arm.xml and wrist6.xml, each with its preset beside
//! it, written as a user copying MuJoCo Menagerie's idioms writes them): `smfel check` passes,
//! `smfel config --origin` resolves every value, and `smfel run` with configs/auto.toml tracks
//! every joint within 5 mrad and writes its figures as SVG, with no warning.
//!
//! Before the output scale was capped by the PD's gains, wrist6's shoulder and elbow tracked
//! 102 and 85 mrad RMS after 1 s over these 20 s; before friction loss was read as a
//! constraint, pedestal_arm (frictionloss="0.1" on every joint) was refused by `check` and
//! `"auto"`.

mod common;

use std::path::Path;

const AUTO: &str = "configs/auto.toml";
const PEDESTAL: &str = "tests/models/pedestal_arm.xml";
const WRIST6: &str = "tests/models/wrist6.xml";
/// Simulated time of each run (s): long enough that the last 5 s are well past the transient.
const RUN_S: f64 = 20.0;
/// The Done-when's bound on the tracking error (rad).
const BOUND_RAD: f64 = 5e-3;

/// Whether `text` is well-formed XML as far as an SVG needs: every start tag closed in
/// order, attributes quoted, one root element. Returns the root's name.
fn well_formed_svg(text: &str) -> Result<String, String> {
    let mut stack: Vec<String> = Vec::new();
    let mut root = None;
    let mut rest = text.trim_start();
    if let Some(after) = rest.strip_prefix("<?xml") {
        rest = &after[after.find("?>").ok_or("unclosed <?xml")? + 2..];
    }
    while let Some(open) = rest.find('<') {
        if stack.is_empty() && root.is_some() && !rest[..open].trim().is_empty() {
            return Err("text after the root element".into());
        }
        rest = &rest[open..];
        if let Some(after) = rest.strip_prefix("<!--") {
            rest = &after[after.find("-->").ok_or("unclosed comment")? + 3..];
            continue;
        }
        // The tag's end: the first '>' outside quotes.
        let (mut quote, mut end) = (None, None);
        for (i, c) in rest.char_indices().skip(1) {
            match (quote, c) {
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), c) if c == q => quote = None,
                (None, '>') => {
                    end = Some(i);
                    break;
                }
                (None, '<') => return Err(format!("'<' inside a tag near {:?}", &rest[..i])),
                _ => {}
            }
        }
        let end = end.ok_or("unclosed tag")?;
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            match stack.pop() {
                Some(open) if open == name.trim() => {}
                other => return Err(format!("</{name}> closes {other:?}")),
            }
            continue;
        }
        let name: String = tag
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != '/')
            .collect();
        if name.is_empty() {
            return Err(format!("a tag without a name: <{tag}>"));
        }
        if stack.is_empty() {
            if root.is_some() {
                return Err(format!("a second root element <{name}>"));
            }
            root = Some(name.clone());
        }
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    match (stack.is_empty(), root) {
        (true, Some(root)) => Ok(root),
        (false, _) => Err(format!("unclosed elements {stack:?}")),
        (_, None) => Err("no element".into()),
    }
}

/// Runs `model` with configs/auto.toml for [`RUN_S`] with SVG figures, and checks the
/// Done-when on it. Returns the RMS error per joint over the last 5 s (rad), for the report.
fn runs_and_tracks(model: &str, joints: &[&str]) -> Vec<f64> {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let result = common::run(&[
        "run",
        model,
        "--config",
        AUTO,
        "--duration",
        &RUN_S.to_string(),
        "--figures",
        "svg",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    // No advice before the loop and no warning after it: the reference stays inside every
    // range, no motor sits at its ctrlrange, no joint at its limit.
    let stderr = common::stderr(&result);
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(!stderr.contains("warning:"), "{model}: {stderr}");
    assert!(!stdout.contains("warning:"), "{model}: {stdout}");
    let summary = common::summary(&out);
    assert!(summary.get("warnings").is_none(), "{model}: {summary}");
    assert_eq!(summary["status"]["state"], "completed", "{model}");
    let names: Vec<&str> = summary["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap())
        .collect();
    assert_eq!(names, joints, "{model}");
    // The preset beside the model gave the control period and the reference.
    let preset = Path::new(model).with_extension("toml");
    assert!(
        summary["preset"]
            .as_str()
            .is_some_and(|p| p.ends_with(preset.to_str().unwrap())),
        "{model}: {}",
        summary["preset"]
    );
    assert_eq!(summary["config"]["sim"]["dt_s"].as_f64(), Some(0.002));
    // The summary's RMS error after the 1 s transient, on every joint.
    for (j, m) in summary["metrics"].as_array().unwrap().iter().enumerate() {
        let e = m["rms_e_after_rad"].as_f64().unwrap();
        assert!(
            e < BOUND_RAD,
            "{model} joint {}: RMS e after 1 s {e} rad",
            joints[j]
        );
    }
    // The same bound from trajectory.csv itself, over the last 5 s.
    let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
    let t = header.iter().position(|h| h == "t").unwrap();
    let mut last = Vec::new();
    for j in 1..=joints.len() {
        let col = header.iter().position(|h| *h == format!("e{j}")).unwrap();
        let e = common::rms(rows.iter().filter(|r| r[t] >= RUN_S - 5.0).map(|r| r[col]));
        assert!(
            e < BOUND_RAD,
            "{model} joint {j}: RMS e over the last 5 s {e} rad"
        );
        last.push(e);
    }
    // The figures, as SVG, well formed; no PNG beside them.
    for fig in ["fig4_tracking", "fig5_phase"] {
        let path = out.join(format!("{fig}.svg"));
        let svg = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        assert_eq!(well_formed_svg(&svg), Ok("svg".to_string()), "{path:?}");
        // One panel row per joint, with its tracking-error panel (Fig. 4 numbers the joints;
        // it does not name them).
        if fig == "fig4_tracking" {
            for j in 1..=joints.len() {
                let panel = format!("Joint {j}: tracking error");
                assert!(svg.contains(&panel), "{fig}.svg lacks {panel}");
            }
        }
        assert!(!out.join(format!("{fig}.png")).exists(), "{fig}.png");
    }
    last
}

#[test]
fn the_svg_check_refuses_what_is_not_well_formed() {
    assert_eq!(
        well_formed_svg(r#"<?xml version="1.0"?><svg a="x>y"><g><path d="M0 0"/></g></svg>"#),
        Ok("svg".into())
    );
    for bad in [
        "<svg><g></svg>",
        "<svg><g></g>",
        "<svg></svg><svg></svg>",
        "<svg a=\"1></svg>",
        "",
    ] {
        assert!(well_formed_svg(bad).is_err(), "{bad}");
    }
}

#[test]
fn check_passes_on_both_arms_and_names_what_it_turns_off() {
    for (model, needles) in [
        (
            PEDESTAL,
            &[
                "joint 'base_yaw' frictionloss 0.1 N m",
                "joint 'elbow_pitch' limits",
                "geom 'floor' / geom 'lower_link'",
            ][..],
        ),
        (
            WRIST6,
            &["joint 'wrist_yaw' limits", "geom 'floor' / geom 'flange'"][..],
        ),
    ] {
        let result = common::run(&["check", model, "--states", "100"]);
        assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
        let out = String::from_utf8_lossy(&result.stdout);
        assert!(out.contains("off in the engine for this check"), "{out}");
        for needle in needles {
            assert!(out.contains(needle), "{model}: {needle}: {out}");
        }
        // The base's excluded pairs are not named.
        assert!(!out.contains("geom 'pedestal' / geom 'column'"), "{out}");
        assert!(!out.contains("geom 'base' / geom 'turret'"), "{out}");
    }
}

#[test]
fn config_origin_resolves_every_auto_value_on_both_arms() {
    for (model, n) in [(PEDESTAL, 3), (WRIST6, 6)] {
        let result = common::run(&["config", model, "--config", AUTO, "--origin"]);
        assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
        let out = String::from_utf8_lossy(&result.stdout);
        let line = |key: &str| {
            out.lines()
                .find(|l| l.starts_with(&format!("{key} = ")))
                .unwrap_or_else(|| panic!("{model}: no {key}: {out}"))
                .to_string()
        };
        for key in ["pd.kp", "pd.kd", "nn.alpha", "nn.delta"] {
            let l = line(key);
            assert!(l.contains("auto (derived from the model)"), "{l}");
            assert_eq!(
                l.split('#').next().unwrap().matches(',').count(),
                n - 1,
                "{l}"
            );
        }
        assert!(line("sim.dt_s").contains(&model.replace(".xml", ".toml")));
        // The output layer's radius and bound as the run uses them: per joint, 7 and 2 N m
        // times the joint's output scale (summary.json's design), not the base number.
        let (config, _) =
            smfel::config::Config::load_for_model(Path::new(model), Some(Path::new(AUTO)), &[])
                .unwrap();
        let design = config.design.expect("auto keys give a design");
        for (key, base, f) in [
            (
                "nn.robust.sigma_w2_radius",
                7.0,
                (|j: &smfel::config::design::JointDesign| j.sigma_w2_radius) as fn(&_) -> f64,
            ),
            ("nn.robust.projection_b_w2", 2.0, |j| j.projection_b_w2),
        ] {
            let l = line(key);
            let values: Vec<f64> = l
                .split('#')
                .next()
                .unwrap()
                .split_once('=')
                .unwrap()
                .1
                .trim()
                .trim_matches(|c| c == '[' || c == ']' || c == ' ')
                .split(',')
                .map(|v| v.trim().parse().unwrap())
                .collect();
            let want: Vec<f64> = design.joints.iter().map(f).collect();
            assert_eq!(values, want, "{l}");
            assert!(values.iter().all(|v| *v < base), "{l}");
            assert!(l.contains("output scale"), "{l}");
        }
        assert!(!out.contains("\"auto\""), "{out}");
    }
}

#[test]
fn the_pedestal_arm_with_friction_loss_tracks_below_5_mrad_with_svg_figures() {
    let e = runs_and_tracks(PEDESTAL, &["base_yaw", "shoulder_pitch", "elbow_pitch"]);
    eprintln!("pedestal_arm, RMS e over the last 5 s (rad): {e:?}");
}

#[test]
fn the_light_six_joint_arm_tracks_below_5_mrad_with_svg_figures() {
    let e = runs_and_tracks(
        WRIST6,
        &[
            "waist",
            "shoulder",
            "elbow",
            "wrist_roll",
            "wrist_pitch",
            "wrist_yaw",
        ],
    );
    eprintln!("wrist6, RMS e over the last 5 s (rad): {e:?}");
}

#[test]
fn a_motor_too_weak_for_the_reference_is_warned_about_on_an_own_arm() {
    // The same light arm with its shoulder motor cut to a fifth (gear x ctrlrange = +-2.4 N m
    // against a tau* of up to 2.7 N m): the advice names the share of the reference it cannot
    // follow, and the run's summary warns that the motor sat at its ctrlrange.
    let dir = tempfile::tempdir().unwrap();
    let xml = std::fs::read_to_string(WRIST6).unwrap();
    let weak = xml.replace(
        r#"class="wrist6" ctrlrange="-0.12 0.12""#,
        r#"class="wrist6" ctrlrange="-0.024 0.024""#,
    );
    assert_ne!(weak, xml);
    std::fs::write(dir.path().join("weak.xml"), weak).unwrap();
    std::fs::copy("tests/models/wrist6.toml", dir.path().join("weak.toml")).unwrap();
    let out = dir.path().join("run");
    let result = common::run(&[
        "run",
        dir.path().join("weak.xml").to_str().unwrap(),
        "--config",
        AUTO,
        "--duration",
        "4",
        "--no-plots",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(0), "{}", common::stderr(&result));
    let stderr = common::stderr(&result);
    assert!(
        stderr.contains("warning: joint 'shoulder': motor 'shoulder' gives gear x ctrlrange"),
        "{stderr}"
    );
    let summary = common::summary(&out);
    let warnings = summary["warnings"].as_array().expect("a warnings list");
    assert!(
        warnings.iter().any(|w| w
            .as_str()
            .unwrap()
            .starts_with("motor 'shoulder' (joint 'shoulder') sat at its ctrlrange")),
        "{warnings:?}"
    );
}
