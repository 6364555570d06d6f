//! The general chain model against the two-link closed form and the engine; its invariants,
//! its refusals, and its allocation-free hot path.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use smfel::check::{cross_check, cross_check_chain, CheckParams, CheckReport, OpenLoop, Verdict};
use smfel::dynamics::{Chain, Dynamics, Rk4, TwoLink};
use smfel::mujoco::{Data, Model};
use smfel::robot::{ModelError, Robot};

const SPATIAL6_XML: &str = include_str!("models/spatial6.xml");
const TWO_LINK_XML: &str = include_str!("../models/two_link.xml");

fn two_link() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml")
}

fn spatial6() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/models/spatial6.xml")
}

fn load(path: &Path) -> Arc<Model> {
    Arc::new(Model::from_xml(path).unwrap())
}

/// Writes `xml` with each `(from, to)` replaced (each `from` must occur) into `dir/name`.
fn variant(dir: &Path, name: &str, xml: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut xml = xml.to_string();
    for (from, to) in edits {
        assert!(xml.contains(from), "{from:?} not in the model");
        xml = xml.replace(from, to);
    }
    let path = dir.join(name);
    std::fs::write(&path, xml).unwrap();
    path
}

fn print(report: &CheckReport) {
    for row in &report.rows {
        eprintln!(
            "{:36} worst |Δ| {:.3e} {:7} rel {:?} {:?}",
            row.quantity,
            row.worst_abs,
            row.unit,
            row.worst_rel,
            row.verdict()
        );
    }
    for note in &report.notes {
        eprintln!("note: {note}");
    }
}

fn all_pass(report: &CheckReport) -> bool {
    report.rows.iter().all(|r| r.verdict() == Verdict::Pass)
}

fn nan_worst(m: f64, v: f64) -> f64 {
    if m.is_nan() || v.is_nan() {
        f64::NAN
    } else {
        m.max(v)
    }
}

/// max |a − b| / max |b|, NaN when any value is NaN (f64::max would drop it).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let nan_max = |m: f64, v: f64| {
        if m.is_nan() || v.is_nan() {
            f64::NAN
        } else {
            m.max(v)
        }
    };
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, nan_max);
    let scale = b.iter().map(|y| y.abs()).fold(0.0, nan_max).max(1e-300);
    diff / scale
}

#[test]
fn chain_agrees_with_the_two_link_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    // The paper's arm, and a variant with an inner centre of mass, a real inertia and another g.
    let other = variant(
        dir.path(),
        "other.xml",
        TWO_LINK_XML,
        &[
            (
                r#"<inertial pos="0.5 0 0" mass="10""#,
                r#"<inertial pos="0.3 0 0" mass="4""#,
            ),
            (
                r#"mass="8" diaginertia="1e-6 1e-6 1e-6""#,
                r#"mass="8" diaginertia="0.02 0.05 0.03""#,
            ),
            ("gravity=\"0 0 -9.81\"", "gravity=\"0 0 -3.7\""),
        ],
    );
    for path in [two_link(), other] {
        let model = load(&path);
        let mut oracle = TwoLink::from_model(&model).unwrap();
        let mut chain = Chain::from_model(&model).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut m1, mut m2) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let mut r = |s: f64| [rng.gen_range(-s..s), rng.gen_range(-s..s)];
            let (q, dq, ddq, tau) = (r(std::f64::consts::PI), r(10.0), r(50.0), r(200.0));
            chain.mass_matrix(&q, &mut m1);
            oracle.mass_matrix(&q, &mut m2);
            worst = nan_worst(worst, rel(m1.as_slice(), m2.as_slice()));
            chain.bias(&q, &dq, &mut a);
            oracle.bias(&q, &dq, &mut b);
            worst = nan_worst(worst, rel(&a, &b));
            chain.inverse(&q, &dq, &ddq, &mut a);
            oracle.inverse(&q, &dq, &ddq, &mut b);
            worst = nan_worst(worst, rel(&a, &b));
            chain.forward(&q, &dq, &tau, &mut a);
            oracle.forward(&q, &dq, &tau, &mut b);
            worst = nan_worst(worst, rel(&a, &b));
            // Energies agree up to a constant (the potentials' references differ): compare
            // the kinetic parts, the energy at q̇ minus the energy at rest.
            let zero = [0.0; 2];
            let ka = chain.energy(&q, &dq) - chain.energy(&q, &zero);
            let kb = oracle.energy(&q, &dq) - oracle.energy(&q, &zero);
            worst = nan_worst(worst, (ka - kb).abs() / kb.abs().max(1e-300));
        }
        assert!(
            worst < 1e-12,
            "{}: worst relative error {worst:e}",
            path.display()
        );
    }
}

#[test]
fn cross_check_passes_on_both_models() {
    for path in [two_link(), spatial6()] {
        let report = cross_check(load(&path), &CheckParams::default()).unwrap();
        eprintln!("{}", path.display());
        print(&report);
        assert!(all_pass(&report), "{report:#?}");
        assert!(report.notes.is_empty(), "{:?}", report.notes);
    }
    let report = cross_check(load(&spatial6()), &CheckParams::default()).unwrap();
    assert_eq!(report.dof, 6);
    assert_eq!(report.gears, [1.0, 1.0, 1.0, 2.5, 1.0, 1.0]);
    assert_eq!(report.integrator, "RK4");
    assert_eq!(
        report.body_masses.len(),
        8,
        "six links, the mount and the tool"
    );
}

#[test]
fn the_open_loop_profile_swings_the_spatial_arm() {
    // A trajectory row is only a test if the arm moves: every joint by more than 0.2 rad (the
    // undamped roll joints j4 and j6, with little restoring gravity, spin further).
    let model = load(&spatial6());
    let mut chain = Chain::from_model(&model).unwrap();
    let robot = chain.robot().clone();
    let profile = OpenLoop::new(&robot, &mut chain);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.qpos_mut().copy_from_slice(&profile.q0);
    let mut tau = [0.0; 6];
    let mut excursion = [0.0f64; 6];
    for k in 0..2000 {
        profile.torque(k as f64 * 1e-3, &mut tau);
        for (a, t) in robot.actuators.iter().zip(&tau) {
            data.ctrl_mut()[a.id] = t / a.gear;
        }
        data.step().unwrap();
        for ((e, q), q0) in excursion.iter_mut().zip(data.qpos()).zip(&profile.q0) {
            *e = e.max((q - q0).abs());
        }
    }
    eprintln!("excursions {excursion:?}");
    assert!(
        excursion.iter().all(|e| *e > 0.2 && e.is_finite()),
        "{excursion:?}"
    );
}

#[test]
fn cross_check_fails_on_a_wrong_model() {
    let params = CheckParams {
        states: 50,
        ..CheckParams::default()
    };
    for path in [two_link(), spatial6()] {
        let model = load(&path);
        let robot = Robot::from_model(&model).unwrap();
        for j in 0..robot.dof() {
            let mut chain = Chain::new(&robot);
            chain.scale_link(j, 1.01);
            let report = cross_check_chain(&model, chain, &params).unwrap();
            let failed: Vec<_> = report.rows.iter().filter(|r| !r.pass()).collect();
            assert!(
                failed.iter().any(|r| r.quantity.starts_with("M(q)"))
                    && failed.iter().any(|r| r.quantity.starts_with("open-loop")),
                "{}: link {j} 1 % heavier must fail M and the trajectory: {report:#?}",
                path.display()
            );
        }
        // A joint anchor off by a millimetre.
        let mut wrong = robot.clone();
        wrong.joints[1].anchor.x += 1e-3;
        let report = cross_check_chain(&model, Chain::new(&wrong), &params).unwrap();
        assert!(!report.pass(), "{report:#?}");
    }
}

#[test]
fn zero_states_is_refused_not_passed() {
    let params = CheckParams {
        states: 0,
        ..CheckParams::default()
    };
    let err = cross_check(load(&two_link()), &params).unwrap_err();
    assert!(err.to_string().contains("states = 0"), "{err}");
}

#[test]
fn a_non_rk4_model_has_its_trajectory_row_skipped_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let path = variant(
        dir.path(),
        "euler.xml",
        SPATIAL6_XML,
        &[(r#"integrator="RK4""#, r#"integrator="Euler""#)],
    );
    let report = cross_check(load(&path), &CheckParams::default()).unwrap();
    print(&report);
    let traj = report.rows.last().unwrap();
    assert_eq!(traj.verdict(), Verdict::Skipped);
    assert!(traj.worst_abs > 0.0, "the row is still measured");
    assert!(report
        .notes
        .iter()
        .any(|n| n.contains("Euler") && n.contains("skipped")));
    assert!(report.rows[..report.rows.len() - 1]
        .iter()
        .all(|r| r.verdict() == Verdict::Pass));
}

#[test]
fn disabled_passive_forces_and_gravity_are_mirrored() {
    let dir = tempfile::tempdir().unwrap();
    for (name, flag) in [
        (
            "nopassive.xml",
            r#"<flag contact="disable" passive="disable"/>"#,
        ),
        (
            "nogravity.xml",
            r#"<flag contact="disable" gravity="disable"/>"#,
        ),
    ] {
        let path = variant(
            dir.path(),
            name,
            SPATIAL6_XML,
            &[(r#"<flag contact="disable"/>"#, flag)],
        );
        let report = cross_check(load(&path), &CheckParams::default()).unwrap();
        print(&report);
        let (states, traj) = report.rows.split_at(report.rows.len() - 1);
        assert!(
            states.iter().all(|r| r.verdict() == Verdict::Pass),
            "{name}: {report:#?}"
        );
        // Without any damping the spatial arm amplifies the two sides' rounding differences
        // (1e-15) to ~1e-8 rad in 2 s; the check's trajectory tolerance follows that
        // sensitivity (an analytic twin started 1e-12 rad away), and the row passes on it.
        assert_eq!(traj[0].verdict(), Verdict::Pass, "{name}: {report:#?}");
        assert!(traj[0].worst_abs <= traj[0].tolerance);
    }
}

#[test]
fn chain_conserves_energy_without_damping_and_loses_it_with() {
    let dir = tempfile::tempdir().unwrap();
    let undamped = variant(
        dir.path(),
        "undamped.xml",
        SPATIAL6_XML,
        &[
            (r#" damping="0.5""#, ""),
            (r#" damping="0.3""#, ""),
            (r#" damping="0.1""#, ""),
        ],
    );
    let run = |path: &Path, h: f64| {
        let model = load(path);
        let mut chain = Chain::from_model(&model).unwrap();
        let mut rk4 = Rk4::new(6);
        let mut q = [0.4, -0.8, 1.0, 0.5, -0.3, 0.9];
        let mut dq = [1.0, -2.0, 1.5, 3.0, -1.0, 2.0];
        let mut energies = vec![chain.energy(&q, &dq)];
        for _ in 0..(2.0 / h).round() as usize {
            rk4.step(&mut chain, &mut q, &mut dq, &[0.0; 6], h);
            energies.push(chain.energy(&q, &dq));
        }
        energies
    };
    let drift = |e: &[f64]| e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    let e = run(&undamped, 1e-3);
    let scale = e.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let coarse = drift(&e);
    let fine = drift(&run(&undamped, 5e-4));
    eprintln!(
        "undamped: E0 = {} J, drift {coarse:e} J at 1 ms, {fine:e} J at 0.5 ms",
        e[0]
    );
    assert!(coarse < 1e-6 * scale, "drift {coarse} J of {scale} J");
    // The drift is RK4's truncation error (order 4), not a modelling inconsistency.
    assert!(fine < coarse / 8.0, "{fine} vs {coarse}");

    let e = run(&spatial6(), 1e-3);
    assert!(
        e.windows(2).all(|w| w[1] <= w[0] + 1e-9 * scale),
        "damping never adds energy"
    );
    assert!(
        e[e.len() - 1] < e[0] - 1e-3 * scale,
        "{} -> {}",
        e[0],
        e[e.len() - 1]
    );
}

/// Text replacements that make a variant of a model.
type Edits<'a> = Vec<(&'a str, &'a str)>;

/// Loads a variant and returns `Robot::from_model`'s error message, or the `check_analytic`
/// one when `analytic`.
fn refusal(dir: &Path, name: &str, xml: &str, edits: &[(&str, &str)], analytic: bool) -> String {
    let path = variant(dir, name, xml, edits);
    let model = Model::from_xml(&path).unwrap_or_else(|e| panic!("{name} must load: {e}"));
    let robot = Robot::from_model(&model);
    let err: ModelError = match (robot, analytic) {
        (Err(e), false) => e,
        (Ok(r), true) => {
            let analytic = r.check_analytic(&model).expect_err(name);
            match Chain::from_model(&model) {
                Err(e) => e,
                // A limit or a contact acts only where it is hit: the chain model leaves it
                // out (issue 22), the analytic plant and the check do not.
                Ok(_) if !r.constraints(&model).is_empty() => analytic,
                Ok(_) => panic!("{name}: Chain::from_model must refuse too"),
            }
        }
        (Ok(_), false) => panic!("{name} must be refused by Robot::from_model"),
        (Err(e), true) => panic!("{name} must pass Robot::from_model: {e}"),
    };
    let msg = err.to_string();
    assert!(msg.contains(name), "message names the file: {msg}");
    assert_eq!(msg.lines().count(), 1, "one line: {msg}");
    msg
}

#[test]
fn unsupported_models_are_refused_naming_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = TWO_LINK_XML;
    let s = SPATIAL6_XML;
    let elbow = r#"<joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>"#;
    let actuators = r#"<motor name="tau2" joint="elbow" gear="1"/>"#;
    let world_end = "  </worldbody>";
    let two_joints = format!(r#"{elbow}<joint name="wrist" axis="1 0 0"/>"#);
    let two_motors = format!(r#"{actuators}<motor name="extra" joint="elbow"/>"#);
    let cases: Vec<(&str, &str, Edits, Vec<&str>)> = vec![
        (
            "ball.xml",
            t,
            vec![(elbow, r#"<joint name="elbow" type="ball"/>"#)],
            vec!["joint 'elbow'", "ball"],
        ),
        (
            "slide.xml",
            t,
            vec![(elbow, r#"<joint name="elbow" type="slide" axis="1 0 0"/>"#)],
            vec!["joint 'elbow'", "slide"],
        ),
        (
            "free.xml",
            t,
            vec![(
                world_end,
                r#"<body name="ball" pos="2 0 0"><freejoint name="loose"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>
  </worldbody>"#,
            )],
            vec!["joint 'loose'", "free"],
        ),
        (
            "branch.xml",
            t,
            vec![(
                r#"<body name="link2" pos="0.5 0 0">"#,
                r#"<body name="twig" pos="0.2 0 0"><joint name="twig" axis="0 -1 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/></body>
      <body name="link2" pos="0.5 0 0">"#,
            )],
            vec!["body 'link1'", "branches", "'twig'", "'link2'"],
        ),
        (
            "twotrees.xml",
            t,
            vec![(
                world_end,
                r#"<body name="other" pos="2 0 0"><joint name="other" axis="0 1 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/></body>
  </worldbody>"#,
            )],
            vec!["world", "'link1'", "'other'"],
        ),
        (
            "twojoints.xml",
            t,
            vec![(elbow, &two_joints)],
            vec!["body 'link2'", "2 joints"],
        ),
        (
            "tendon.xml",
            t,
            vec![(
                "  <actuator>",
                r#"  <tendon><fixed name="coupler"><joint joint="shoulder" coef="1"/><joint joint="elbow" coef="-1"/></fixed></tendon>
  <actuator>"#,
            )],
            vec!["tendon 'coupler'"],
        ),
        (
            "equality.xml",
            t,
            vec![(
                "  <actuator>",
                r#"  <equality><joint name="lock" joint1="elbow"/></equality>
  <actuator>"#,
            )],
            vec!["equality constraint 'lock'"],
        ),
        (
            "twomotors.xml",
            t,
            vec![(actuators, &two_motors)],
            vec!["joint 'elbow'", "two motors", "'tau2'", "'extra'"],
        ),
        (
            "nomotor.xml",
            t,
            vec![(actuators, "")],
            vec!["joint 'elbow'", "no motor"],
        ),
        (
            "position.xml",
            t,
            vec![(
                actuators,
                r#"<position name="servo" joint="elbow" kp="10"/>"#,
            )],
            vec!["actuator 'servo'", "not a plain torque motor"],
        ),
        (
            "gear0.xml",
            t,
            vec![(actuators, r#"<motor name="tau2" joint="elbow" gear="0"/>"#)],
            vec!["actuator 'tau2'", "gear 0"],
        ),
        (
            "forcelimited.xml",
            t,
            vec![(
                actuators,
                r#"<motor name="tau2" joint="elbow" forcelimited="true" forcerange="-5 5"/>"#,
            )],
            vec!["actuator 'tau2'", "forcelimited", "not yet supported"],
        ),
        (
            "noactuation.xml",
            t,
            vec![(
                r#"<flag contact="disable"/>"#,
                r#"<flag contact="disable" actuation="disable"/>"#,
            )],
            vec!["actuation"],
        ),
    ];
    for (name, xml, edits, needles) in &cases {
        let msg = refusal(d, name, xml, edits, false);
        for needle in needles {
            assert!(msg.contains(needle), "{name}: {needle:?} not in {msg}");
        }
    }

    let analytic: Vec<(&str, Edits, Vec<&str>)> = vec![
        (
            "stiff.xml",
            vec![(
                r#"<joint name="j2" axis="0 1 0""#,
                r#"<joint name="j2" axis="0 1 0" stiffness="3""#,
            )],
            vec!["joint 'j2'", "stiffness"],
        ),
        (
            "friction.xml",
            vec![(
                r#"<joint name="j4" axis="1 0 0""#,
                r#"<joint name="j4" axis="1 0 0" frictionloss="0.2""#,
            )],
            vec![
                "joint 'j4'",
                "frictionloss 0.2 N m; friction loss is a constraint of the engine's solver",
            ],
        ),
        (
            "limited.xml",
            vec![(
                r#"<joint name="j3" axis="0 1 0""#,
                r#"<joint name="j3" axis="0 1 0" limited="true" range="-1 1""#,
            )],
            vec!["joint 'j3'", "limited"],
        ),
        (
            "contact.xml",
            vec![
                (r#"<flag contact="disable"/>"#, ""),
                (
                    r#"<geom name="link3" type="capsule""#,
                    r#"<geom name="link3" contype="1" conaffinity="1" type="capsule""#,
                ),
                (
                    r#"<geom name="table" type="box""#,
                    r#"<geom name="table" contype="1" conaffinity="1" type="box""#,
                ),
            ],
            vec!["geom 'table'", "geom 'link3'", "collide"],
        ),
        (
            "fluid.xml",
            vec![(
                r#"integrator="RK4""#,
                r#"integrator="RK4" viscosity="0.001""#,
            )],
            vec!["fluid", "viscosity"],
        ),
    ];
    for (name, edits, needles) in &analytic {
        let msg = refusal(d, name, s, edits, true);
        for needle in needles {
            assert!(msg.contains(needle), "{name}: {needle:?} not in {msg}");
        }
    }

    // What a disable flag switches off is accepted: a limit with the limit flag off, a
    // collidable geom that has nothing to collide with.
    for (name, edits) in [
        (
            "limit_off.xml",
            vec![
                (
                    r#"<flag contact="disable"/>"#,
                    r#"<flag contact="disable" limit="disable"/>"#,
                ),
                (
                    r#"<joint name="j3" axis="0 1 0""#,
                    r#"<joint name="j3" axis="0 1 0" limited="true" range="-1 1""#,
                ),
            ],
        ),
        (
            "lonely.xml",
            vec![
                (r#"<flag contact="disable"/>"#, ""),
                (
                    r#"<geom name="table" type="box""#,
                    r#"<geom name="table" contype="1" conaffinity="1" type="box""#,
                ),
            ],
        ),
    ] {
        let path = variant(d, name, s, &edits);
        let model = load(&path);
        Chain::from_model(&model).unwrap_or_else(|e| panic!("{name}: {e}"));
        let report = cross_check(
            &model,
            &CheckParams {
                states: 50,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(all_pass(&report), "{name}: {report:#?}");
    }
}

#[test]
fn the_spatial_arm_is_read_as_written() {
    let model = load(&spatial6());
    let robot = Robot::from_model(&model).unwrap();
    assert_eq!(robot.dof(), 6);
    assert_eq!(robot.joint_names(), ["j1", "j2", "j3", "j4", "j5", "j6"]);
    assert_eq!(robot.find_joint("j4"), Some(3));
    assert_eq!(robot.find_joint("pedestal"), None);
    let names: Vec<&str> = robot.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(
        names,
        ["link1", "link2", "link3", "mount", "link4", "link5", "link6", "tool"]
    );
    assert_eq!(robot.bodies[0].parent, None);
    assert_eq!(robot.bodies[3].joint, None, "the mount is welded to link3");
    assert_eq!(robot.bodies[4].parent, Some(3));
    // The static pedestal is folded into link1's frame: (0, 0, 0.1) + (0, 0, 0.2).
    assert!((robot.bodies[0].pos - nalgebra::Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-12);
    assert!((robot.bodies[0].quat.angle() - 0.7).abs() < 1e-12);
    assert!((robot.joints[4].axis.norm() - 1.0).abs() < 1e-15);
    assert_eq!(robot.joints[0].qpos0, 0.2);
    assert_eq!(robot.joints[0].damping, 0.5);
    assert_eq!(robot.joints[1].armature, 0.02);
    assert_eq!(robot.actuators[3].gear, 2.5);
    assert_eq!(robot.actuators[3].name, "m4");
    assert_eq!(robot.actuators[3].ctrl_range, None);
    let i = robot.bodies[1].inertia;
    // MuJoCo's compiler diagonalises fullinertia iteratively: agreement to ~1e-9 kg m².
    assert!(
        (i[(0, 1)] - 0.001).abs() < 1e-7 && (i[(1, 2)] + 0.0008).abs() < 1e-7,
        "{i}"
    );
}

#[test]
fn chain_and_rk4_allocate_nothing() {
    let model = load(&spatial6());
    let mut chain = Chain::from_model(&model).unwrap();
    let mut rk4 = Rk4::new(6);
    let mut m = DMatrix::zeros(6, 6);
    let (mut q, mut dq) = ([0.1, 0.2, -0.3, 0.4, 0.5, -0.6], [1.0; 6]);
    let (ddq, tau) = ([2.0; 6], [0.5; 6]);
    let mut out = [0.0; 6];
    let mut energy = 0.0;
    let count = allocation_counter::measure(|| {
        for _ in 0..100 {
            chain.mass_matrix(&q, &mut m);
            chain.bias(&q, &dq, &mut out);
            chain.passive(&q, &dq, &mut out);
            chain.inverse(&q, &dq, &ddq, &mut out);
            chain.forward(&q, &dq, &tau, &mut out);
            energy += chain.energy(&q, &dq);
            rk4.step(&mut chain, &mut q, &mut dq, &tau, 1e-3);
        }
    })
    .count_total;
    assert!(energy.is_finite());
    assert_eq!(count, 0, "{count} allocations");
    let seen = allocation_counter::measure(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(seen.count_total, 1, "the counter works");
}

#[test]
fn on_a_sensitive_arm_the_trajectory_tolerance_widens_but_a_wrong_model_still_fails_it() {
    // Without passive forces the spatial arm amplifies a 1e-15 rad difference to ~1e-8 rad in
    // 2 s; the tolerance follows (1e-5 rad here), yet a link 1 % too heavy is far outside it.
    let dir = tempfile::tempdir().unwrap();
    let path = variant(
        dir.path(),
        "nopassive.xml",
        SPATIAL6_XML,
        &[(
            r#"<flag contact="disable"/>"#,
            r#"<flag contact="disable" passive="disable"/>"#,
        )],
    );
    let model = load(&path);
    let params = CheckParams::default();
    let good = cross_check(&model, &params).unwrap();
    let traj = good.rows.last().unwrap();
    assert!(traj.tolerance > params.traj_tol_rad, "{good:#?}");
    assert_eq!(traj.verdict(), Verdict::Pass, "{good:#?}");
    let mut wrong = Chain::from_model(&model).unwrap();
    wrong.scale_link(2, 1.01);
    let bad = cross_check_chain(&model, wrong, &params).unwrap();
    let traj = bad.rows.last().unwrap();
    assert_eq!(traj.verdict(), Verdict::Fail, "{bad:#?}");
    assert!(traj.worst_abs > 100.0 * traj.tolerance, "{bad:#?}");
}
