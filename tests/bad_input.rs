//! Bad models, configs and output paths: one clear error line naming the file or key, the
//! documented exit code, no panic, and nothing overwritten.

mod common;

use common::{assert_clean_error, run, variant};

const INPUT: i32 = 2;
const OUTPUT: i32 = 4;

fn run_model(model: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    run(&[
        "run",
        model.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ])
}

#[test]
fn missing_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("nope.xml");
    let out = run_model(&model, &dir.path().join("out"));
    assert_clean_error(&out, INPUT, &["nope.xml", "No such file"]);
    let out = run(&["check", model.to_str().unwrap()]);
    assert_clean_error(&out, INPUT, &["nope.xml", "No such file"]);
}

#[test]
fn model_path_is_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_model(dir.path(), &dir.path().join("out"));
    assert_clean_error(&out, INPUT, &[dir.path().to_str().unwrap(), "directory"]);
}

#[test]
fn unreadable_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("locked.xml");
    std::fs::write(&model, common::TWO_LINK_XML).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&model, std::fs::Permissions::from_mode(0o000)).unwrap();
    if std::fs::File::open(&model).is_ok() {
        // Running as root: permissions do not stop reading. A file that is not text stands in.
        std::fs::write(&model, [0xffu8, 0xfe, 0x00, 0x01, 0x80]).unwrap();
        let out = run_model(&model, &dir.path().join("out"));
        assert_clean_error(&out, INPUT, &["locked.xml"]);
        return;
    }
    let out = run_model(&model, &dir.path().join("out"));
    assert_clean_error(&out, INPUT, &["locked.xml", "Permission denied"]);
}

#[test]
fn malformed_xml() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("broken.xml");
    std::fs::write(&model, "<mujoco><worldbody><body name=\"a\"").unwrap();
    let out = run_model(&model, &dir.path().join("out"));
    assert_clean_error(&out, INPUT, &["broken.xml", "XML"]);
}

#[test]
fn mjcf_outside_the_supported_arms_is_refused_naming_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            variant(
                dir.path(),
                "one_motor.xml",
                r#"<motor name="tau2" joint="elbow" gear="1"/>"#,
                "",
            ),
            vec!["one_motor.xml", "elbow", "no motor"],
        ),
        (
            variant(
                dir.path(),
                "slide.xml",
                r#"<joint name="elbow" type="hinge""#,
                r#"<joint name="elbow" type="slide""#,
            ),
            vec!["slide.xml", "elbow", "slide"],
        ),
        (
            variant(
                dir.path(),
                "ball.xml",
                r#"<joint name="shoulder" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#,
                r#"<joint name="shoulder" type="ball" pos="0 0 0"/>"#,
            ),
            vec!["ball.xml", "shoulder", "ball"],
        ),
        (
            variant(
                dir.path(),
                "forcelimited.xml",
                r#"joint="elbow" gear="1""#,
                r#"joint="elbow" gear="1" forcelimited="true" forcerange="-5 5""#,
            ),
            vec!["forcelimited.xml", "tau2", "forcelimited"],
        ),
        (
            variant(
                dir.path(),
                "no_actuation.xml",
                r#"<flag contact="disable"/>"#,
                r#"<flag contact="disable" actuation="disable"/>"#,
            ),
            vec!["no_actuation.xml", "actuation"],
        ),
    ];
    for (model, needles) in cases {
        let out = run_model(&model, &dir.path().join("out"));
        assert_clean_error(&out, INPUT, &needles);
        assert!(!dir.path().join("out").exists(), "exit 2 creates no folder");
    }
}

#[test]
fn what_the_analytic_model_does_not_mirror_is_refused_for_the_analytic_plant() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            variant(
                dir.path(),
                "limited.xml",
                r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#,
                r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0" limited="true" range="-1 1"/>"#,
            ),
            vec!["limited.xml", "elbow", "limit"],
        ),
        (
            variant(
                dir.path(),
                "friction.xml",
                r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#,
                r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0" frictionloss="2"/>"#,
            ),
            vec!["friction.xml", "elbow", "frictionloss"],
        ),
    ];
    // Contacts on, a floor under the arm, and link 2 able to touch it.
    let contact = dir.path().join("contact.xml");
    let xml = common::TWO_LINK_XML
        .replace(r#"<flag contact="disable"/>"#, "")
        .replace(
            "<worldbody>",
            r#"<worldbody><geom name="floor" type="plane" size="2 2 0.1" pos="0 0 -1.2"/>"#,
        )
        .replace(
            r#"size="0.015" mass="0"
              contype="0" conaffinity="0" rgba="0.8 0.5 0.3 1""#,
            r#"size="0.015" mass="0" rgba="0.8 0.5 0.3 1""#,
        );
    assert!(
        xml.contains("floor") && xml.matches("contype").count() == 1,
        "{xml}"
    );
    std::fs::write(&contact, xml).unwrap();
    std::fs::write(contact.with_extension("toml"), common::TWO_LINK_TOML).unwrap();
    let mut cases = cases.to_vec();
    cases.push((contact, vec!["contact.xml", "link2", "floor"]));
    for (model, needles) in cases {
        // The engine runs these arms …
        let m = model.to_str().unwrap();
        let engine = run(&[
            "run",
            m,
            "--out",
            dir.path().join("e").to_str().unwrap(),
            "--no-plots",
            "--duration",
            "0.05",
            "--force",
        ]);
        assert_eq!(engine.status.code(), Some(0), "{}", common::stderr(&engine));
        // … the analytic side refuses them, naming what it does not model.
        let analytic = run(&[
            "run",
            m,
            "--plant",
            "analytic",
            "--out",
            dir.path().join("a").to_str().unwrap(),
        ]);
        assert_clean_error(&analytic, INPUT, &needles);
        let ct = run(&[
            "run",
            m,
            "--set",
            "sim.controller=computed_torque",
            "--out",
            dir.path().join("c").to_str().unwrap(),
            "--no-plots",
            "--duration",
            "0.05",
            "--force",
        ]);
        let check = run(&["check", m, "--states", "20"]);
        // Friction loss, a limit or a contact is a constraint of the engine's solver (issue
        // 22): computed torque believes in the smooth dynamics (friction stays unknown to it,
        // as a scenario's), and the check compares them with the engine's constraints off,
        // naming them.
        assert_eq!(ct.status.code(), Some(0), "{}", common::stderr(&ct));
        assert_eq!(check.status.code(), Some(0), "{}", common::stderr(&check));
        let out = String::from_utf8_lossy(&check.stdout);
        assert!(out.contains("off in the engine for this check"), "{out}");
        for needle in &needles[1..] {
            assert!(out.contains(needle), "{needle}: {out}");
        }
    }
}

#[test]
fn any_serial_arm_runs_once_its_gains_and_reference_are_given() {
    let dir = tempfile::tempdir().unwrap();
    let one_joint = dir.path().join("one_joint.xml");
    std::fs::write(
        &one_joint,
        r#"<mujoco><option integrator="RK4" timestep="0.001"/><worldbody><body name="b"><joint name="j" type="hinge" axis="0 1 0"/>
           <inertial pos="0.5 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/></body></worldbody>
           <actuator><motor joint="j"/></actuator></mujoco>"#,
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let m = one_joint.to_str().unwrap();
    let o = out_dir.to_str().unwrap();
    // No preset: the PD gains are asked for, by key, and nothing is written.
    let out = run(&["run", m, "--out", o]);
    assert_clean_error(&out, INPUT, &["pd", "one_joint.xml has no preset"]);
    assert!(!out_dir.exists());
    // A list of the wrong length names the key and the joints.
    let out = run(&[
        "run",
        m,
        "--out",
        o,
        "--set",
        "pd.kp=[10, 20]",
        "--set",
        "pd.kd=2",
    ]);
    assert_clean_error(&out, INPUT, &["pd.kp", "has 2 values", "1 joints (j)"]);
    let given = [
        "run",
        m,
        "--out",
        o,
        "--no-plots",
        "--duration",
        "1.5",
        "--set",
        "pd.kp=50",
        "--set",
        "pd.kd=5",
        "--set",
        "trajectory.offset_rad=0.3",
        "--set",
        "trajectory.amplitude_rad=0.2",
        "--set",
        "trajectory.period_s=1",
        "--set",
        "trajectory.phase_rad=-1.5707963267948966",
    ];
    let out = run(&given);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let (header, rows) = common::read_csv(&out_dir.join("trajectory.csv"));
    assert_eq!(
        header.join(","),
        "t,q1,dq1,q_des1,dq_des1,e1,de1,tau_c1,tau_n1,tau1,s_p1"
    );
    assert_eq!(rows.len(), 1500);
    let summary = common::summary(&out_dir);
    assert_eq!(summary["joints"][0], "j");
    assert_eq!(summary["metrics"].as_array().unwrap().len(), 1);
}

#[test]
fn absurd_masses() {
    let dir = tempfile::tempdir().unwrap();
    for (name, mass) in [
        ("zero.xml", "0"),
        ("negative.xml", "-3"),
        ("nan.xml", "nan"),
        ("inf.xml", "inf"),
    ] {
        let model = variant(
            dir.path(),
            name,
            r#"mass="10""#,
            &format!(r#"mass="{mass}""#),
        );
        let out = run_model(&model, &dir.path().join("out"));
        assert_clean_error(&out, INPUT, &[name, "mass"]);
        assert!(
            !dir.path().join("out/trajectory.csv").exists(),
            "no run on a bad model"
        );
    }
}

#[test]
fn timestep_must_divide_the_control_period() {
    let dir = tempfile::tempdir().unwrap();
    let model = variant(
        dir.path(),
        "step3.xml",
        r#"timestep="0.001""#,
        r#"timestep="0.0003""#,
    );
    let out = run_model(&model, &dir.path().join("out"));
    assert_clean_error(&out, INPUT, &["step3.xml", "sim.dt_s", "0.0003"]);
    // A whole ratio runs the controller over several physics substeps.
    let model = variant(
        dir.path(),
        "step2.xml",
        r#"timestep="0.001""#,
        r#"timestep="0.0005""#,
    );
    let out = run(&[
        "run",
        model.to_str().unwrap(),
        "--out",
        dir.path().join("ok").to_str().unwrap(),
        "--no-plots",
        "--duration",
        "0.1",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let (_, rows) = common::read_csv(&dir.path().join("ok/trajectory.csv"));
    assert_eq!(
        rows.len(),
        100,
        "one row per 1 ms control step, not per 0.5 ms physics step"
    );
}

fn run_config(text: Option<&str>, sets: &[&str]) -> (std::process::Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cfg.toml");
    let mut extra = vec!["--no-plots"];
    if let Some(text) = text {
        std::fs::write(&path, text).unwrap();
        extra.extend(["--config", path.to_str().unwrap()]);
    }
    (common::run_into(dir.path(), &extra, sets), dir)
}

#[test]
fn bad_configs_name_the_key() {
    let cases: &[(&str, &[&str])] = &[
        (
            "[nn]\nalpah = 3\n",
            &["cfg.toml", "nn.alpah", "unknown field"],
        ),
        ("[nnn]\nalpha = 3\n", &["cfg.toml", "nnn", "unknown field"]),
        (
            "[nn]\nalpha = \"lots\"\n",
            &["cfg.toml", "nn.alpha", "invalid type"],
        ),
        ("[nn]\nhidden = 2.5\n", &["cfg.toml", "nn.hidden"]),
        ("[nn]\ndelta = 0.0\n", &["cfg.toml", "nn.delta", "> 0"]),
        ("[nn]\nalpha = -1.0\n", &["cfg.toml", "nn.alpha", ">= 0"]),
        ("[nn]\nhidden = 0\n", &["cfg.toml", "nn.hidden"]),
        (
            "[pd]\nkd = [100.0, 0.0]\n",
            &["cfg.toml", "pd.kd[1]", "> 0"],
        ),
        ("[pd]\nkp = [1.0, 2.0, 3.0]\n", &["cfg.toml", "pd.kp"]),
        ("[sim]\ndt_s = 0.0\n", &["cfg.toml", "sim.dt_s"]),
        ("[sim]\ndt_s = nan\n", &["cfg.toml", "sim.dt_s", "NaN"]),
        ("[nn]\nalpha = inf\n", &["cfg.toml", "nn.alpha", "inf"]),
        (
            "[nn]\nactivation = \"relu\"\n",
            &["cfg.toml", "nn.activation", "relu"],
        ),
        (
            "[nn]\ninputs = [\"e\", \"torque\"]\n",
            &["cfg.toml", "nn.inputs", "torque"],
        ),
        (
            "[trajectory]\nperiod_s = -1.6\n",
            &["cfg.toml", "trajectory.period_s"],
        ),
        ("[nn\nalpha = 3\n", &["cfg.toml", "invalid TOML", "line 1"]),
        ("", &["cfg.toml", "empty"]),
        ("# only a comment\n\n", &["cfg.toml", "empty"]),
    ];
    for (text, needles) in cases {
        let (out, dir) = run_config(Some(text), &[]);
        assert_clean_error(&out, INPUT, needles);
        assert!(
            !dir.path().join("out").exists(),
            "nothing written for {text:?}"
        );
    }
}

#[test]
fn bad_set_overrides_name_the_key() {
    let cases: &[(&str, &[&str])] = &[
        ("nn.alpha=-5", &["nn.alpha"]),
        ("nn.delta=0", &["nn.delta"]),
        ("pd.kd=0", &["pd.kd", "> 0"]),
        ("sim.dt_s=-0.001", &["sim.dt_s"]),
        (
            "sim.duration_s=0.0001",
            &["sim.duration_s", "at least one control period"],
        ),
        ("nn.nope=1", &["nn.nope", "unknown field"]),
        ("alpha", &["--set alpha", "key=value"]),
        ("pd.kp.x=1", &["pd.kp", "not a table"]),
        (
            "scenario.payload=[1]",
            &["scenario.payload", "expected a table", "array"],
        ),
        ("nn.robust=0.5", &["nn.robust", "expected a table"]),
        ("sim=1", &["`sim`", "expected a table"]),
    ];
    for (set, needles) in cases {
        let (out, _dir) = run_config(None, &[set]);
        assert_clean_error(&out, INPUT, needles);
    }
    let out = run(&[
        "run",
        "--duration",
        "-1",
        "--no-plots",
        "--out",
        "/nonexistent/never",
    ]);
    assert_clean_error(&out, INPUT, &["sim.duration_s"]);
    // The robust variants belong to law (10): recorded for another controller, they would say
    // something ran that did not.
    let (out, _dir) = run_config(None, &["sim.controller=\"pd\"", "nn.robust.e_mod_kappa=1"]);
    assert_clean_error(&out, INPUT, &["nn.robust", "smfel", "\"pd\""]);
}

#[test]
fn config_that_is_a_directory_or_missing() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&[
        "run",
        "--config",
        dir.path().to_str().unwrap(),
        "--no-plots",
    ]);
    assert_clean_error(
        &out,
        INPUT,
        &[dir.path().to_str().unwrap(), "cannot read config"],
    );
    let missing = dir.path().join("missing.toml");
    let out = run(&["run", "--config", missing.to_str().unwrap(), "--no-plots"]);
    assert_clean_error(&out, INPUT, &["missing.toml", "No such file"]);
}

#[test]
fn existing_results_are_not_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let args = [
        "run",
        "--out",
        out_dir.to_str().unwrap(),
        "--no-plots",
        "--duration",
        "0.05",
    ];
    assert_eq!(run(&args).status.code(), Some(0));
    let before = std::fs::read(out_dir.join("trajectory.csv")).unwrap();
    std::fs::write(out_dir.join("trajectory.csv"), b"precious").unwrap();
    let out = run(&args);
    assert_clean_error(&out, INPUT, &["trajectory.csv", "--force"]);
    assert_eq!(
        std::fs::read(out_dir.join("trajectory.csv")).unwrap(),
        b"precious"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    assert_eq!(run(&forced).status.code(), Some(0));
    assert_eq!(
        std::fs::read(out_dir.join("trajectory.csv")).unwrap(),
        before
    );
}

#[test]
fn output_directory_that_cannot_be_created() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, b"x").unwrap();
    let out = run(&[
        "run",
        "--out",
        file.join("sub").to_str().unwrap(),
        "--no-plots",
    ]);
    assert_clean_error(&out, OUTPUT, &["a_file/sub"]);
    let out = run(&["run", "--out", file.to_str().unwrap(), "--no-plots"]);
    assert_clean_error(&out, OUTPUT, &["a_file", "not a directory"]);
    let out = run(&["run", "--out", "/proc/smfel-out", "--no-plots"]);
    assert_clean_error(&out, OUTPUT, &["/proc/smfel-out"]);
}

#[test]
fn a_write_that_fails_midway_is_an_error_not_a_success() {
    // A full disk, stood in for by a file-size limit of 200 kB (SIGXFSZ ignored, so the write
    // fails with EFBIG instead of killing the process): the CSV breaks off midway.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 200; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_smfel"))
        .args(["run", "--out", out_dir.to_str().unwrap(), "--no-plots"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_clean_error(&out, OUTPUT, &["trajectory.csv", "File too large"]);
    // The summary says so; it never claims a completed run.
    let summary = common::summary(&out_dir);
    assert_eq!(summary["status"]["state"], "output_failed", "{summary}");
}

#[test]
fn force_leaves_no_stale_figure_next_to_new_data() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = out_dir.to_str().unwrap();
    assert_eq!(
        run(&["run", "--out", out, "--duration", "0.05"])
            .status
            .code(),
        Some(0)
    );
    assert!(out_dir.join("fig4_tracking.png").exists());
    assert_eq!(
        run(&[
            "run",
            "--out",
            out,
            "--duration",
            "0.05",
            "--no-plots",
            "--force"
        ])
        .status
        .code(),
        Some(0)
    );
    assert!(!out_dir.join("fig4_tracking.png").exists());
    assert!(!out_dir.join("fig5_phase.png").exists());
    assert!(out_dir.join("summary.json").exists());
}

/// Runs `smfel ARGS`, killed (and failed) if it has not ended within 20 s.
fn run_within_20s(args: &[&str]) -> std::process::Output {
    use std::time::{Duration, Instant};
    let mut child = common::smfel()
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("smfel {args:?} did not end within 20 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn models_and_configs_that_are_not_regular_files_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("arm.xml");
    nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU).unwrap();
    let out_dir = dir.path().join("out");
    let (fifo_s, out_s) = (fifo.to_str().unwrap(), out_dir.to_str().unwrap());
    let out = run_within_20s(&["run", fifo_s, "--out", out_s, "--no-plots"]);
    assert_clean_error(&out, INPUT, &["arm.xml", "not a regular file"]);
    let out = run_within_20s(&["check", fifo_s]);
    assert_clean_error(&out, INPUT, &["arm.xml", "not a regular file"]);
    let cfg = dir.path().join("cfg.toml");
    nix::unistd::mkfifo(&cfg, nix::sys::stat::Mode::S_IRWXU).unwrap();
    for config in [cfg.to_str().unwrap(), "/dev/zero"] {
        let out = run_within_20s(&["run", "--config", config, "--out", out_s, "--no-plots"]);
        assert_clean_error(&out, INPUT, &[config, "not a regular file"]);
        let out = run_within_20s(&["config", "--config", config]);
        assert_clean_error(&out, INPUT, &[config, "not a regular file"]);
    }
    assert!(!out_dir.exists());
}

#[test]
fn a_config_file_over_one_mib_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("big.toml");
    // Valid TOML: a megabyte of comments, then a key.
    let text = "# padding\n".repeat(110_000) + "[nn]\nalpha = 30\n";
    std::fs::write(&cfg, text).unwrap();
    let out = run(&["config", "--config", cfg.to_str().unwrap()]);
    assert_clean_error(&out, INPUT, &["big.toml", "1 MiB"]);
}

#[test]
fn set_keys_and_values_are_bounded() {
    let deep = format!("{}=1", vec!["a"; 17].join("."));
    let out = run(&["config", "--set", &deep]);
    assert_clean_error(&out, INPUT, &["--set", "16 levels"]);
    // Deep enough to overflow the stack of a recursive merge or drop; refused at once.
    let deeper = format!("{}=1", vec!["a"; 60_000].join("."));
    let out = run(&["config", "--set", &deeper]);
    assert_clean_error(&out, INPUT, &["--set", "16 levels"]);
    assert!(out.stderr.len() < 400, "the key is not echoed in full");
    let long = format!("nn.{}=1", "x".repeat(300));
    let out = run(&["config", "--set", &long]);
    assert_clean_error(&out, INPUT, &["--set", "256"]);
    let value = format!("nn.alpha=\"{}\"", "x".repeat(70_000));
    let out = run(&["config", "--set", &value]);
    assert_clean_error(&out, INPUT, &["--set nn.alpha", "64 KiB"]);
    assert!(out.stderr.len() < 400, "the value is not echoed in full");
}

#[test]
fn echoed_values_are_cut_to_a_sane_length() {
    // A 309-digit number, a long string, a long unknown key in a file.
    let long = format!("nn.alpha=\"{}\"", "y".repeat(5_000));
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("cfg.toml");
    std::fs::write(&cfg, format!("[nn]\n{} = 1\n", "k".repeat(5_000))).unwrap();
    let cfg = cfg.to_str().unwrap();
    let cases: [(&[&str], &str); 3] = [
        (&["--set", "nn.delta=-1e308"], "nn.delta"),
        (&["--set", &long], "nn.alpha"),
        (&["--config", cfg], "unknown field"),
    ];
    for (args, key) in cases {
        let mut all = vec!["config"];
        all.extend_from_slice(args);
        let out = run(&all);
        assert_clean_error(&out, INPUT, &[key]);
        let err = common::stderr(&out);
        assert!(err.len() < 600, "{} chars: {err}", err.len());
        assert!(
            !err.contains(&"0".repeat(100)) && !err.contains(&"y".repeat(200)),
            "{err}"
        );
    }
    let out = run(&["config", "--set", "nn.delta=-1e308"]);
    assert_clean_error(&out, INPUT, &["got -1e308"]);
}

#[test]
fn numbers_that_would_panic_or_exhaust_memory_are_refused() {
    let cases: &[(&str, &[&str])] = &[
        // rand's uniform range overflows above ~9e307.
        ("nn.init_range=1e308", &["nn.init_range", "<= 1000"]),
        // One window per step for a year: gigabytes of window sums.
        ("metrics.window_s=1e-300", &["metrics.window_s", "sim.dt_s"]),
    ];
    for (set, needles) in cases {
        let out = run(&["config", "--set", set]);
        assert_clean_error(&out, INPUT, needles);
    }
    let out = run(&[
        "config",
        "--set",
        "sim.duration_s=1e6",
        "--set",
        "metrics.window_s=0.001",
    ]);
    assert_clean_error(&out, INPUT, &["metrics.window_s", "windows"]);
    let dir = tempfile::tempdir().unwrap();
    let out = common::run_into(dir.path(), &["--no-plots"], &["nn.init_range=1e308"]);
    assert_clean_error(&out, INPUT, &["nn.init_range"]);
}

#[test]
fn check_refuses_more_states_than_it_can_compare_in_a_day() {
    let out = run_within_20s(&["check", "--states", "18446744073709551615"]);
    assert_clean_error(&out, INPUT, &["states", "1000000"]);
}

#[test]
fn config_checks_the_model_as_a_run_does() {
    // `smfel config MODEL` prints what a run would use, so it refuses what a run refuses.
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.xml");
    let out = run(&["config", missing.to_str().unwrap()]);
    assert_clean_error(&out, INPUT, &["nope.xml"]);
    let out = run(&["config", "models/puma560.xml", "--set", "pd.kp=[1, 2]"]);
    assert_clean_error(&out, INPUT, &["pd.kp", "has 2 values", "6 joints"]);
    let free = variant(
        dir.path(),
        "free.xml",
        r#"<joint name="shoulder" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#,
        r#"<joint name="shoulder" type="free"/>"#,
    );
    let out = run(&["config", free.to_str().unwrap()]);
    assert_clean_error(&out, INPUT, &["free.xml", "shoulder"]);
    let out = run(&["config", "models/puma560.xml"]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let printed: toml::Table = text.parse().expect("the printed config is TOML");
    let kp = printed["pd"]["kp"].as_array().unwrap();
    assert_eq!(kp.len(), 6, "{text}");
    assert_eq!(kp[0].as_float(), Some(430.0));
}

#[test]
fn bad_scenario_keys_name_the_key() {
    let cases: &[(&str, &[&str])] = &[
        (
            "scenario.payload.mass_kg=nan",
            &["scenario.payload.mass_kg", "NaN"],
        ),
        (
            "scenario.payload.mass_kg=-8",
            &["scenario.payload.mass_kg", "no mass"],
        ),
        (
            "scenario.payload.at_s=-1",
            &["scenario.payload.at_s", ">= 0"],
        ),
        (
            "scenario.payload.weight=1",
            &["scenario.payload.weight", "unknown field"],
        ),
        ("scenario.wind.speed=1", &["scenario.wind", "unknown field"]),
        (
            "scenario.friction.damping=[1, 2, 3]",
            &["scenario.friction.damping", "3 values"],
        ),
        (
            "scenario.friction.frictionloss_nm=-1",
            &["scenario.friction.frictionloss_nm", ">= 0"],
        ),
        (
            "scenario.disturbance.kind=\"earthquake\"",
            &["scenario.disturbance.kind", "earthquake"],
        ),
        (
            "scenario.disturbance.duration_s=0",
            &["scenario.disturbance.duration_s", "> 0"],
        ),
        (
            "scenario.sensor_noise.q_std_rad=[0.1, -1]",
            &["scenario.sensor_noise.q_std_rad[1]", ">= 0"],
        ),
        (
            "scenario.sensor_noise.cutoff_hz=0",
            &["scenario.sensor_noise.cutoff_hz", "> 0"],
        ),
        (
            "scenario.actuator.torque_limit_nm=0",
            &["scenario.actuator.torque_limit_nm", "> 0"],
        ),
        (
            "scenario.actuator.lag_s=inf",
            &["scenario.actuator.lag_s", "inf"],
        ),
        (
            "scenario.actuator.delay_steps=-1",
            &["scenario.actuator.delay_steps"],
        ),
        (
            "scenario.actuator.delay_steps=1000000",
            &["scenario.actuator.delay_steps", "at most"],
        ),
        (
            "scenario.model_error.mass_scale=0",
            &["scenario.model_error.mass_scale", "> 0"],
        ),
    ];
    for (set, needles) in cases {
        let (out, dir) = run_config(None, &[set]);
        assert_clean_error(&out, INPUT, needles);
        assert!(
            !dir.path().join("out").exists(),
            "nothing written for {set}"
        );
    }
    // What the analytic plant cannot model is refused by name.
    let (out, _dir) = run_config(None, &["scenario.friction.frictionloss_nm=1"]);
    assert_eq!(out.status.code(), Some(0), "{}", common::stderr(&out));
    let dir = tempfile::tempdir().unwrap();
    let out = common::run_into(
        dir.path(),
        &["--no-plots", "--plant", "analytic"],
        &["scenario.friction.frictionloss_nm=1"],
    );
    assert_clean_error(&out, INPUT, &["scenario.friction", "Coulomb"]);
}

#[test]
fn bad_compare_arguments_and_studies_name_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("cmp");
    let o = out_dir.to_str().unwrap();
    let out = run(&["compare", "--out", o, "--controllers", "pd,lqr"]);
    assert_clean_error(&out, INPUT, &["--controllers", "lqr"]);
    let out = run(&["compare", "--out", o, "--scenarios", "nominal,wind"]);
    assert_clean_error(&out, INPUT, &["unknown scenario kind", "wind"]);
    assert!(
        !common::stderr(&out).contains("did you mean"),
        "no near kind"
    );
    // A typo gets the nearest name.
    let out = run(&["compare", "--out", o, "--controllers", "pd,smfle"]);
    assert_clean_error(&out, INPUT, &["`smfle`", "did you mean `smfel`?"]);
    let out = run(&["compare", "--out", o, "--scenarios", "paylaod"]);
    assert_clean_error(&out, INPUT, &["`paylaod`", "did you mean `payload`?"]);
    let out = run(&["compare", "--out", o, "--seeds", "3..1"]);
    assert_clean_error(&out, INPUT, &["--seeds"]);
    let out = run(&["compare", "--out", o, "--threshold", "0"]);
    assert_clean_error(&out, INPUT, &["--threshold"]);
    let cases: &[(&str, &[&str])] = &[
        ("controllers = [\"lqr\"]\n", &["study.toml", "lqr"]),
        ("seeds = []\n", &["study.toml", "seeds"]),
        ("sedes = [1]\n", &["study.toml", "sedes"]),
        (
            "[[scenario]]\npayload = {}\n",
            &["study.toml", "scenario[0].name"],
        ),
        (
            "[[scenario]]\nname = \"x\"\npayload = {mass_kg = \"heavy\"}\n",
            &["study.toml", "scenario[0].payload.mass_kg"],
        ),
        (
            "[[scenario]]\nname = \"x\"\nactuator = {lag_s = -1}\n",
            &["study.toml", "scenario.actuator.lag_s", ">= 0"],
        ),
        (
            "[[scenario]]\nname = \"a\"\n[[scenario]]\nname = \"a\"\n",
            &["study.toml", "given twice"],
        ),
    ];
    for (text, needles) in cases {
        let study = dir.path().join("study.toml");
        std::fs::write(&study, text).unwrap();
        let out = run(&["compare", "--out", o, "--study", study.to_str().unwrap()]);
        assert_clean_error(&out, INPUT, needles);
    }
    assert!(!out_dir.exists(), "nothing written");
}
