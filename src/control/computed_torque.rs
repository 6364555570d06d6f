//! Computed torque, the classical model-based alternative the paper's conclusion contrasts
//! with: τ = M̂(q) (q̈_des + kD ė + kP e) + Ĉ(q, q̇) q̇ + Ĝ(q) − τ̂_passive(q̇), where the hats
//! are the controller's *belief* about the arm (any [`Dynamics`] model). With a perfect model
//! the closed loop is the linear ë + kD ė + kP e = 0 per joint; with a wrong model it is not.
//!
//! Logged with the feedback-error-learning channels: τc is the feedback part
//! M̂(q)(kD ė + kP e) and τn = −(M̂(q) q̈_des + Ĉ q̇ + Ĝ − τ̂_passive) the model part, so
//! τ = τc − τn.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};
use crate::dynamics::payload::PayloadSpec;
use crate::dynamics::Dynamics;
use crate::param::{check_each, ConfigError, Joints, PerJoint, Range, Table};

/// Computed-torque control on a believed model of the arm.
#[derive(Debug)]
pub struct ComputedTorque {
    model: Box<dyn Dynamics>,
    /// Outer-loop gains, applied as accelerations (1/s², 1/s).
    pub pd: Pd,
    m: DMatrix<f64>,
    acc: DVector<f64>,
    bias: DVector<f64>,
    passive: DVector<f64>,
    told: Option<ToldPayload>,
}

/// A payload the controller is told of, with its arrival time: from the first step that
/// starts at t ≥ `at_s` (the step at which the engine's payload scenario adds it) the believed
/// model carries it too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToldPayload {
    /// Arrival time (s).
    pub at_s: f64,
    /// What it adds, and where.
    pub spec: PayloadSpec,
}

impl ComputedTorque {
    /// A controller that believes `model`.
    ///
    /// # Panics
    /// If the gains and the model disagree on the number of joints (a programming error).
    pub fn new(model: Box<dyn Dynamics>, pd: Pd) -> Self {
        let n = model.dof();
        assert_eq!(pd.kp.len(), n, "gains for every joint of the model");
        ComputedTorque {
            model,
            pd,
            m: DMatrix::zeros(n, n),
            acc: DVector::zeros(n),
            bias: DVector::zeros(n),
            passive: DVector::zeros(n),
            told: None,
        }
    }

    /// The same controller, told that `payload` arrives during the run: its believed model
    /// takes it on at the payload's time (`computed_torque.informed`).
    pub fn told_of(mut self, payload: ToldPayload) -> Self {
        self.told = Some(payload);
        self
    }
}

impl Controller for ComputedTorque {
    fn name(&self) -> &'static str {
        "computed_torque"
    }
    fn dof(&self) -> usize {
        self.pd.kp.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }

    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        if let Some(p) = self.told.filter(|p| input.t_s + 1e-9 >= p.at_s) {
            self.model.add_payload(&p.spec);
            self.told = None;
        }
        let q = input.q.as_slice();
        let dq = input.dq.as_slice();
        self.model.mass_matrix(q, &mut self.m);
        self.model.bias(q, dq, self.bias.as_mut_slice());
        self.model.passive(q, dq, self.passive.as_mut_slice());
        self.pd.torque_into(input, &mut self.acc);
        let (tau, tau_c, tau_n) = out.fel_mut();
        let n = self.acc.len();
        for i in 0..n {
            let mut feedback = 0.0;
            let mut model_part = self.bias[i] - self.passive[i];
            for k in 0..n {
                feedback += self.m[(i, k)] * self.acc[k];
                model_part += self.m[(i, k)] * input.ddq_des[k];
            }
            tau_c[i] = feedback;
            tau_n[i] = -model_part;
            tau[i] = feedback + model_part;
        }
    }
}

/// The natural frequency of `computed_torque.kp = "auto"` (rad/s): the closed loop
/// ë + kD ė + kP e = 0 with the exact model has kP = ωn² = 900 1/s², near the paper arm's
/// √1000 that its PD gains give as accelerations.
pub const CT_OMEGA_N: f64 = 30.0;
/// The damping ratio of `computed_torque.kd = "auto"`: critical damping, kD = 2 ζ ωn = 60 1/s,
/// the same on every joint whatever its inertia (the PD torque gains as accelerations leave
/// light joints nearly undamped: ζ ≈ 0.1 on the PUMA's wrist).
pub const CT_ZETA: f64 = 1.0;

/// The word `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoWord {
    /// `"auto"`.
    Auto,
}

/// An outer-loop acceleration gain of computed torque: `"auto"` ([`CT_OMEGA_N`], [`CT_ZETA`])
/// or numbers per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AccelGain {
    /// `"auto"`.
    Auto(AutoWord),
    /// One number for every joint, or one per joint.
    Given(PerJoint),
}

/// `[computed_torque]`: the model-based alternative, τ = M̂(q)(q̈_des + kD ė + kP e) + Ĉq̇ + Ĝ
/// with outer-loop acceleration gains `kp`, `kd` (1/s², 1/s); without them, the `[pd]` gains
/// are used as acceleration gains (what it always did).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComputedTorqueConfig {
    /// Outer-loop kP per joint (1/s²): `"auto"` is ωn² with ωn = [`CT_OMEGA_N`]; absent (the
    /// default), `pd.kp`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<AccelGain>,
    /// Outer-loop kD per joint (1/s): `"auto"` is 2 ζ ωn with ζ = [`CT_ZETA`]; absent (the
    /// default), `pd.kd`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<AccelGain>,
    /// The controller's belief about the mass and rotational inertia of the link each joint
    /// moves, as multiples of the model's (default 1: a perfect model); per joint.
    pub mass_scale: PerJoint,
    /// Tell the believed model the truth about the scenarios it can model: a payload present
    /// from the start (`at_s = 0`; one arriving later is taken on at its time) and the added
    /// viscous damping (default false). Coulomb friction stays unknown.
    /// `scenario.model_error.informed` is an alias.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub informed: bool,
}

impl Default for ComputedTorqueConfig {
    /// A perfect, uninformed model.
    fn default() -> Self {
        ComputedTorqueConfig {
            kp: None,
            kd: None,
            mass_scale: PerJoint::All(1.0),
            informed: false,
        }
    }
}

impl Table for ComputedTorqueConfig {
    const NAME: &'static str = "computed_torque";

    /// Range checks: every mass scale > 0, kP ≥ 0, kD > 0.
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        if let Some(AccelGain::Given(kp)) = &self.kp {
            check_each(origin, "computed_torque.kp", kp, Range::NonNegative)?;
        }
        if let Some(AccelGain::Given(kd)) = &self.kd {
            check_each(origin, "computed_torque.kd", kd, Range::Positive)?;
        }
        check_each(
            origin,
            "computed_torque.mass_scale",
            &self.mass_scale,
            Range::Positive,
        )
    }

    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        let n = joints.names.len();
        let pd = Pd {
            kp: DVector::zeros(n),
            kd: DVector::zeros(n),
        };
        self.gains(&pd, joints)?;
        self.mass_scale(joints).map(drop)
    }
}

impl ComputedTorqueConfig {
    /// The outer-loop acceleration gains for the arm `joints`: `kp`, `kd` as given, `"auto"`
    /// (ωn², 2ζωn), or the PD gains `pd` where absent.
    pub fn gains(&self, pd: &Pd, joints: &Joints) -> Result<Pd, ConfigError> {
        let n = joints.names.len();
        let gain =
            |key: &str, given: &Option<AccelGain>, auto: f64, default: &DVector<f64>| match given {
                None => Ok(default.clone()),
                Some(AccelGain::Auto(_)) => Ok(DVector::from_element(n, auto)),
                Some(AccelGain::Given(v)) => joints.resolve(key, v),
            };
        Ok(Pd {
            kp: gain(
                "computed_torque.kp",
                &self.kp,
                CT_OMEGA_N * CT_OMEGA_N,
                &pd.kp,
            )?,
            kd: gain(
                "computed_torque.kd",
                &self.kd,
                2.0 * CT_ZETA * CT_OMEGA_N,
                &pd.kd,
            )?,
        })
    }

    /// `mass_scale` per joint for the arm `joints`.
    pub fn mass_scale(&self, joints: &Joints) -> Result<DVector<f64>, ConfigError> {
        joints.resolve("computed_torque.mass_scale", &self.mass_scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{two_link::TwoLink, ArmParams};

    #[test]
    fn its_own_gains_auto_given_or_the_pd_gains() {
        let names: Vec<String> = vec!["a".into(), "b".into()];
        let joints = Joints {
            origin: "test",
            model: std::path::Path::new("arm.xml"),
            names: &names,
        };
        let pd = Pd {
            kp: DVector::from_vec(vec![1000.0, 19.0]),
            kd: DVector::from_vec(vec![100.0, 1.9]),
        };
        let table: ComputedTorqueConfig =
            toml::from_str("mass_scale = 1\nkp = \"auto\"\nkd = [7, 8]").unwrap();
        let g = table.gains(&pd, &joints).unwrap();
        assert_eq!(g.kp.as_slice(), &[900.0, 900.0]);
        assert_eq!(g.kd.as_slice(), &[7.0, 8.0]);
        // Critically damped: kD² = 4 kP.
        let auto: ComputedTorqueConfig =
            toml::from_str("mass_scale = 1\nkp = \"auto\"\nkd = \"auto\"").unwrap();
        let g = auto.gains(&pd, &joints).unwrap();
        assert_eq!(g.kd[0] * g.kd[0], 4.0 * g.kp[0]);
        let absent = ComputedTorqueConfig::default().gains(&pd, &joints).unwrap();
        assert_eq!(absent, pd);
        let bad: ComputedTorqueConfig = toml::from_str("mass_scale = 1\nkd = 0").unwrap();
        assert!(bad
            .check("test")
            .unwrap_err()
            .to_string()
            .contains("computed_torque.kd"));
        let wrong: ComputedTorqueConfig = toml::from_str("mass_scale = 1\nkp = [1, 2, 3]").unwrap();
        assert!(wrong.gains(&pd, &joints).is_err());
        assert!(toml::from_str::<ComputedTorqueConfig>("mass_scale = 1\nkp = \"big\"").is_err());
    }

    #[test]
    fn with_the_true_model_it_cancels_the_dynamics() {
        let arm = ArmParams::paper();
        let pd = Pd {
            kp: DVector::from_vec(vec![100.0, 100.0]),
            kd: DVector::from_vec(vec![20.0, 20.0]),
        };
        let mut ct = ComputedTorque::new(Box::new(TwoLink::new(arm)), pd.clone());
        let mut input = ControlInput::new(2, 1e-3);
        input.q.copy_from_slice(&[-1.0, 0.4]);
        input.dq.copy_from_slice(&[0.3, -0.7]);
        input.q_des.copy_from_slice(&[-0.9, 0.5]);
        input.dq_des.copy_from_slice(&[0.1, 0.2]);
        input.ddq_des.copy_from_slice(&[2.0, -1.0]);
        input.update_errors();
        let mut out = ControlOutput::for_controller(&ct);
        ct.update(&input, &mut out);
        // The arm's acceleration under τ is q̈_des + kD ė + kP e exactly.
        let mut ddq = [0.0; 2];
        TwoLink::new(arm).forward(
            input.q.as_slice(),
            input.dq.as_slice(),
            out.tau.as_slice(),
            &mut ddq,
        );
        let mut wanted = DVector::zeros(2);
        pd.torque_into(&input, &mut wanted);
        wanted += &input.ddq_des;
        assert!((DVector::from_row_slice(&ddq) - wanted).norm() < 1e-9);
        assert!((&out.tau - (out.channel(0) - out.channel(1))).norm() < 1e-12);
    }
}
