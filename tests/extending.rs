//! Extending smfel from a user's crate, as the README's "Adding a …" sections describe it: a
//! controller with its own config table, a learning law and a scenario, each written in one
//! place and registered by name. The tables are read, checked and echoed like built-in ones;
//! the law runs in the same `Fel` controller as the built-in laws; the scenario acts in every
//! step and takes part in the default compare study. Registration is process-wide
//! state, so these tests live in their own binary.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Once;

use serde::{Deserialize, Serialize};
use smfel::config::controllers::fel;
use smfel::config::registry::{self, Entry, RegistryError, ScenarioEntry};
use smfel::config::{check_each, check_range, ConfigError, Joints, PerJoint, Range, Table};
use smfel::control::any::AnyController;
use smfel::control::fel::any_law::AnyLaw;
use smfel::control::fel::law::{Gradient, LearningLaw};
use smfel::control::fel::network::Network;
use smfel::control::{ControlInput, ControlOutput, Controller};
use smfel::experiment::{self, PlantKind, RunOptions};
use smfel::nalgebra::DVector;
use smfel::scenario::Scenario;

/// τ = scale · (kP e + kD ė): PD with one more gain, from its own table `[scaled_pd]`.
#[derive(Debug)]
struct ScaledPd {
    kp: DVector<f64>,
    kd: DVector<f64>,
    scale: f64,
}

impl Controller for ScaledPd {
    fn name(&self) -> &'static str {
        "scaled_pd"
    }
    fn dof(&self) -> usize {
        self.kp.len()
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        for j in 0..self.kp.len() {
            out.tau[j] = self.scale * (self.kp[j] * input.e[j] + self.kd[j] * input.de[j]);
        }
    }
}

/// `[scaled_pd]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScaledPdConfig {
    /// The gain on the PD torque (default 1: PD alone).
    #[serde(default = "one")]
    scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for ScaledPdConfig {
    fn default() -> Self {
        ScaledPdConfig { scale: 1.0 }
    }
}

impl Table for ScaledPdConfig {
    const NAME: &'static str = "scaled_pd";
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_range(origin, "scaled_pd.scale", self.scale, Range::Positive, None)
    }
}

/// Gomi and Kawato's gradient law, written outside the crate (it delegates to the built-in
/// one, so that its runs must equal `fel_gradient`'s bit for bit).
#[derive(Debug)]
struct MyGradient(Gradient);

impl LearningLaw for MyGradient {
    fn name(&self) -> &'static str {
        "my_gradient"
    }
    fn learn(&mut self, net: &mut Network, s_c: f64, dt_s: f64) {
        self.0.learn(net, s_c, dt_s)
    }
}

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        registry::register(
            Entry::new("scaled_pd", "PD times [scaled_pd] scale", |c, b, _| {
                let table: ScaledPdConfig = c.table()?;
                Ok(AnyController::custom(ScaledPd {
                    kp: b.pd.kp.clone(),
                    kd: b.pd.kd.clone(),
                    scale: table.scale,
                }))
            })
            .table::<ScaledPdConfig>(),
        )
        .unwrap();
        registry::register(Entry::new(
            "my_gradient",
            "the gradient law, from a user's crate",
            |c, b, _| {
                let laws = b
                    .eta
                    .iter()
                    .map(|&eta| AnyLaw::custom(MyGradient(Gradient { eta })))
                    .collect();
                Ok(AnyController::fel(fel(c, b, laws)))
            },
        ))
        .unwrap();
    });
}

mod common;
use common::{key_of, load, model};

#[test]
fn a_controllers_own_table_is_read_checked_and_echoed_like_a_built_in_one() {
    register();
    let c = load(&["scaled_pd.scale=2"]).unwrap();
    assert_eq!(c.table::<ScaledPdConfig>().unwrap().scale, 2.0);
    let echoed = toml::to_string_pretty(&c).unwrap();
    assert!(echoed.contains("[scaled_pd]\nscale = 2.0"), "{echoed}");
    // Absent: its default, echoed too.
    let c = load(&[]).unwrap();
    assert_eq!(
        c.table::<ScaledPdConfig>().unwrap(),
        ScaledPdConfig::default()
    );
    assert!(toml::to_string_pretty(&c).unwrap().contains("[scaled_pd]"));
    // Its range check and its unknown keys, by key, at load.
    assert_eq!(
        key_of(load(&["scaled_pd.scale=-1"]).unwrap_err()),
        "scaled_pd.scale"
    );
    assert_eq!(
        key_of(load(&["scaled_pd.scael=1"]).unwrap_err()),
        "scaled_pd.scael"
    );
    assert_eq!(key_of(load(&["scaled_pd=3"]).unwrap_err()), "scaled_pd");
    // An unknown table names the controllers' tables among the known ones.
    let msg = load(&["bogus.x=1"]).unwrap_err().to_string();
    assert!(
        msg.contains("`scaled_pd`") && msg.contains("`pid`"),
        "{msg}"
    );
}

#[test]
fn a_table_cannot_take_a_schema_table_or_another_controllers() {
    register();
    for table in ["nn", "pid"] {
        #[derive(Debug, Default, Serialize, Deserialize)]
        struct Nn {}
        #[derive(Debug, Default, Serialize, Deserialize)]
        struct Pid {}
        impl Table for Nn {
            const NAME: &'static str = "nn";
        }
        impl Table for Pid {
            const NAME: &'static str = "pid";
        }
        let entry = Entry::new("thief", "", |_, b, _| Ok(AnyController::pd(b.pd.clone())));
        let entry = if table == "nn" {
            entry.table::<Nn>()
        } else {
            entry.table::<Pid>()
        };
        assert!(
            matches!(registry::register(entry), Err(RegistryError::TableTaken("thief", t)) if t == table),
            "{table}"
        );
    }
    assert!(!registry::names().contains(&"thief"));
}

fn run(dir: &Path, name: &str, sets: &[&str]) -> experiment::RunReport {
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.push("sim.duration_s=1.2".into());
    let mut opts = RunOptions::for_model(model(), None, &sets, dir.join(name)).unwrap();
    opts.plant = PlantKind::Mujoco;
    experiment::run(&opts, &AtomicBool::new(false), &mut ()).unwrap()
}

#[test]
fn the_factory_gets_its_table_and_the_baseline_ignores_it() {
    register();
    let dir = tempfile::tempdir().unwrap();
    let unit = run(dir.path(), "unit", &["sim.controller=scaled_pd"]);
    let doubled = run(
        dir.path(),
        "doubled",
        &["sim.controller=scaled_pd", "scaled_pd.scale=2"],
    );
    // scale = 1 is PD alone: the run equals its own PD baseline; scale = 2 does not.
    let rms = |r: &experiment::RunReport| -> Vec<Option<f64>> {
        r.summary
            .metrics
            .iter()
            .map(|m| m.rms_e_after_rad)
            .collect()
    };
    let base = |r: &experiment::RunReport| -> Vec<Option<f64>> {
        let b = r.summary.baseline.as_ref().expect("a PD baseline");
        b.metrics.iter().map(|m| m.rms_e_after_rad).collect()
    };
    assert_eq!(rms(&unit), base(&unit));
    assert_ne!(rms(&doubled), base(&doubled));
    assert_eq!(base(&unit), base(&doubled), "one baseline for both");
    let key = |sets: &[&str]| {
        let mut opts = RunOptions::for_model(model(), None, &[], dir.path().join("k")).unwrap();
        opts.config = load(sets).unwrap();
        experiment::baseline_key(&opts)
    };
    let a = key(&["sim.controller=scaled_pd"]);
    assert!(a.is_some());
    assert_eq!(a, key(&["sim.controller=scaled_pd", "scaled_pd.scale=3"]));
    assert_ne!(a, key(&["sim.controller=scaled_pd", "pd.kp=900"]));
}

#[test]
fn a_law_from_a_users_crate_runs_in_the_same_fel_controller_as_the_built_in_ones() {
    register();
    let dir = tempfile::tempdir().unwrap();
    let sets = ["log.network=true", "sim.baseline=false"];
    let mine = run(
        dir.path(),
        "mine",
        &[&["sim.controller=my_gradient"][..], &sets].concat(),
    );
    let builtin = run(
        dir.path(),
        "builtin",
        &[&["sim.controller=fel_gradient"][..], &sets].concat(),
    );
    assert_eq!(mine.summary.config.sim.controller.name(), "my_gradient");
    assert!(
        mine.summary.final_weights.is_some(),
        "the networks' weights"
    );
    for file in [experiment::TRAJECTORY_CSV, experiment::NETWORK_CSV] {
        let read = |r: &experiment::RunReport| std::fs::read(r.out_dir.join(file)).unwrap();
        assert!(read(&mine) == read(&builtin), "{file} differs");
    }
}

/// `[scenario.bias]`: a constant torque added to the command of every joint, from the start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BiasConfig {
    /// The torque per joint (N m, default 1).
    #[serde(default = "one_all")]
    torque_nm: PerJoint,
}

fn one_all() -> PerJoint {
    PerJoint::All(1.0)
}

impl Default for BiasConfig {
    fn default() -> Self {
        BiasConfig {
            torque_nm: one_all(),
        }
    }
}

impl Table for BiasConfig {
    const NAME: &'static str = "scenario.bias";
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_each(
            origin,
            "scenario.bias.torque_nm",
            &self.torque_nm,
            Range::Finite(""),
        )
    }
    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        joints
            .resolve("scenario.bias.torque_nm", &self.torque_nm)
            .map(drop)
    }
}

/// The hook of `[scenario.bias]`.
struct Bias(Vec<f64>);

impl Scenario for Bias {
    fn command(&mut self, _t_s: f64, tau_nm: &mut [f64]) {
        for (t, b) in tau_nm.iter_mut().zip(&self.0) {
            *t += b;
        }
    }
}

fn register_bias() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        registry::register_scenario(
            ScenarioEntry::new("a constant torque on the command", |t: &BiasConfig, ctx| {
                let torque = ctx
                    .joints()
                    .resolve("scenario.bias.torque_nm", &t.torque_nm)?;
                Ok(Bias(torque.as_slice().to_vec()))
            })
            .in_default_study(|_, _| BiasConfig {
                torque_nm: PerJoint::All(7.0),
            }),
        )
        .unwrap();
    });
}

#[test]
fn a_registered_scenarios_table_is_read_checked_and_echoed() {
    register_bias();
    let c = load(&["scenario.bias.torque_nm=[3, 4]"]).unwrap();
    assert_eq!(c.scenario.active(), ["bias"]);
    let echoed = toml::to_string(&c).unwrap();
    assert!(
        echoed.contains("[scenario.bias]\ntorque_nm = [3.0, 4.0]"),
        "{echoed}"
    );
    assert!(load(&[]).unwrap().scenario.is_off(), "off when absent");
    assert_eq!(
        key_of(load(&["scenario.bias.torque_nm=nan"]).unwrap_err()),
        "scenario.bias.torque_nm"
    );
    assert_eq!(
        key_of(load(&["scenario.bias.torqe=1"]).unwrap_err()),
        "scenario.bias.torqe"
    );
    let msg = load(&["scenario.wind.x=1"]).unwrap_err().to_string();
    // The list of registered scenarios names it (after the crate's own).
    assert!(
        msg.contains("a registered scenario: `") && msg.contains("`bias`"),
        "{msg}"
    );
    // A built-in kind's name, `nominal` and a second `bias` are taken.
    for taken in ["payload", "nominal", "bias"] {
        #[derive(Debug, Default, Serialize, Deserialize)]
        struct T {}
        let e = match taken {
            "payload" => {
                impl Table for T {
                    const NAME: &'static str = "scenario.payload";
                }
                ScenarioEntry::new("", |_: &T, _| Ok(()))
            }
            "nominal" => {
                #[derive(Debug, Default, Serialize, Deserialize)]
                struct N {}
                impl Table for N {
                    const NAME: &'static str = "scenario.nominal";
                }
                ScenarioEntry::new("", |_: &N, _| Ok(()))
            }
            _ => {
                #[derive(Debug, Default, Serialize, Deserialize)]
                struct B {}
                impl Table for B {
                    const NAME: &'static str = "scenario.bias";
                }
                ScenarioEntry::new("", |_: &B, _| Ok(()))
            }
        };
        assert!(
            matches!(registry::register_scenario(e), Err(RegistryError::Taken(_))),
            "{taken}"
        );
    }
    // The arm's joint count, at bind.
    let c = load(&["scenario.bias.torque_nm=[1, 2, 3]"]).unwrap();
    let mut opts = RunOptions::for_model(model(), None, &[], "unused").unwrap();
    opts.config = c;
    let err = experiment::Setup::new(&model(), &opts.config, PlantKind::Mujoco).unwrap_err();
    assert!(err.to_string().contains("scenario.bias.torque_nm"), "{err}");
}

/// The e columns of a run's trajectory.csv.
fn errors(report: &experiment::RunReport) -> Vec<[f64; 2]> {
    let mut reader =
        csv::Reader::from_path(report.out_dir.join(experiment::TRAJECTORY_CSV)).unwrap();
    let header = reader.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (e1, e2) = (col("e1"), col("e2"));
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            [r[e1].parse().unwrap(), r[e2].parse().unwrap()]
        })
        .collect()
}

#[test]
fn a_registered_scenario_acts_in_every_step_as_the_built_in_step_disturbance() {
    register_bias();
    let dir = tempfile::tempdir().unwrap();
    let common = ["sim.controller=pd", "sim.baseline=false"];
    let bias = run(
        dir.path(),
        "bias",
        &[&common[..], &["scenario.bias.torque_nm=[30, -20]"]].concat(),
    );
    let step = run(
        dir.path(),
        "step",
        &[
            &common[..],
            &[
                "scenario.disturbance.torque_nm=[30, -20]",
                "scenario.disturbance.kind=\"step\"",
            ],
        ]
        .concat(),
    );
    let none = run(dir.path(), "none", &common);
    assert_eq!(
        bias.summary.scenarios.as_ref().unwrap().active,
        ["bias"],
        "the summary names it"
    );
    let (b, s, n) = (errors(&bias), errors(&step), errors(&none));
    assert_eq!(b.len(), s.len());
    // The same torque added to the command or applied as an external torque: the same
    // trajectory to rounding; and not the undisturbed one.
    let far = |x: &[[f64; 2]], y: &[[f64; 2]]| {
        x.iter()
            .zip(y)
            .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
            .fold(0.0, f64::max)
    };
    assert!(far(&b, &s) < 1e-9, "bias vs step: {:e}", far(&b, &s));
    assert!(far(&b, &n) > 1e-4, "bias vs none: {:e}", far(&b, &n));
}

#[test]
fn a_registered_scenario_takes_part_in_the_default_study() {
    use smfel::compare;
    register_bias();
    assert_eq!(compare::kinds().last(), Some(&"bias"));
    let c = load(&[]).unwrap();
    let s = compare::scenarios_by_name(&model(), &c, &["bias".to_string()]).unwrap();
    assert_eq!(s[0].scenario.active(), ["bias"]);
    let echoed = toml::to_string(&s[0].scenario).unwrap();
    assert!(echoed.contains("torque_nm = 7.0"), "{echoed}");
}
