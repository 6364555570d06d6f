//! Feedback-error learning: a PD controller (the CFC) beside one neural feedback controller
//! (NNFC) per joint, τ = τc − τn (1), τc = kD ė + kP e (2), the network trained online on the
//! learning error s_c = τc (4) by a [`law::LearningLaw`]. With [`law::SlidingMode`] this is the
//! paper's scheme.
//!
//! * [`network`]: the two-layer network (8), its inputs and activations;
//! * [`law`]: the learning laws, the paper's sliding-mode law (10) first;
//! * [`robust`]: robust variants of law (10) (dead zone, e-/σ-modification, projection,
//!   adaptive α), none of them in the paper.
//!
//! Besides the torques the controller measures, along the run, the bounds (5)–(7) that
//! Theorem 2.2 assumes ([`TheoremBounds`]); the report checks condition (11) against them.
//! It also publishes, as diagnostics ([`NETWORK_DIAGNOSTICS`]), what each network does from
//! step to step: how many hidden neurons are saturated, Σ A_i w2_i², and the change of τn split
//! into the part due to learning and the part due to the inputs moving.

pub mod any_law;
pub mod law;
pub mod network;
pub mod robust;

use nalgebra::{DMatrix, DVector};

use self::law::LearningLaw;
use self::network::{Input, InputMap, Network, NetworkWeights};
use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};

/// A hidden neuron counts as saturated when its slope A_i = f'(·) is below this fraction of
/// B_A (for tanh: f' < 0.01, i.e. |z| > 3.0).
pub const SATURATION_THRESHOLD: f64 = 0.01;

/// The per-joint diagnostics of a [`Fel`] controller at control step k, in this order:
///
/// * `saturated_fraction`: hidden neurons with A_i(k) < [`SATURATION_THRESHOLD`] · B_A, as a
///   fraction of n;
/// * `sum_a_w2_sq`: Σ_i A_i(k) w2_i(k)², the factor of the learning term in identity (15);
/// * `dtau_n`: the whole change of the network's output into this step, τn(k) − τn(k−1)
///   (N m), with τn(k) = τn(W(k), X(k));
/// * `dtau_n_weights`: the part of it from learning, at the old inputs:
///   τn(W(k), X(k−1)) − τn(W(k−1), X(k−1)); ≈ −α sgn(s_c)(1 + Σ A_i w2_i²) dt under law (10),
///   the first term of (15); 0 once the weights are frozen (up to rounding: the forward pass
///   and [`Network::output_at`] sum in different orders);
/// * `dtau_n_inputs`: the part from the inputs moving, at the new weights:
///   τn(W(k), X(k)) − τn(W(k), X(k−1)); ≈ Σ_i A_i w2_i Σ_j w1_ij ẋ_j dt, the second term of
///   (15). The two add up to `dtau_n` (up to rounding);
/// * `w1_norm`: ‖W1(k)‖, Frobenius, bias column included;
/// * `w2_norm`: ‖W2(k)‖, output bias included;
/// * `w2_bias`: the output bias weight w2_{n+1}(k) (N m), what is left of the network when all
///   its hidden neurons saturate;
/// * `alpha`: the variable-structure gain α(k) in force at the step (N m/s): `nn.alpha`, or
///   the adapted one under `nn.robust`'s adaptive α; NaN for the gradient law, which has none.
///
/// At the first step, which has no previous one, the three `dtau_n*` are NaN.
pub const NETWORK_DIAGNOSTICS: &[&str] = &[
    "saturated_fraction",
    "sum_a_w2_sq",
    "dtau_n",
    "dtau_n_weights",
    "dtau_n_inputs",
    "w1_norm",
    "w2_norm",
    "w2_bias",
    "alpha",
];

/// When a learning controller learns: every step, except those that start inside one of its
/// frozen intervals [from, until) (s). `nn.freeze_after_s` is the interval [t, ∞); a run's
/// phases with `learn = false` add one each. Built once; [`LearnSchedule::learns_at`] allocates
/// nothing.
///
/// ```
/// use smfel::control::fel::LearnSchedule;
///
/// let s = LearnSchedule::always().frozen(1.0, 2.0).frozen(3.0, f64::INFINITY);
/// assert!(s.learns_at(0.999) && !s.learns_at(1.0) && s.learns_at(2.0) && !s.learns_at(7.0));
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LearnSchedule {
    frozen: Vec<(f64, f64)>,
}

impl LearnSchedule {
    /// Learning at every step.
    pub fn always() -> Self {
        LearnSchedule::default()
    }

    /// The same schedule, also frozen over the steps that start at t in [`from_s`, `until_s`).
    pub fn frozen(mut self, from_s: f64, until_s: f64) -> Self {
        self.frozen.push((from_s, until_s));
        self
    }

    /// The frozen intervals [from, until) (s), in the order given.
    pub fn frozen_intervals(&self) -> &[(f64, f64)] {
        &self.frozen
    }

    /// Whether the step that starts at `t_s` learns.
    #[inline]
    pub fn learns_at(&self, t_s: f64) -> bool {
        !self.frozen.iter().any(|&(a, b)| t_s >= a && t_s < b)
    }

    /// The start of the first interval that never ends (what `nn.freeze_after_s` gives), or ∞.
    pub fn frozen_for_good_from(&self) -> f64 {
        self.frozen
            .iter()
            .filter(|(_, b)| *b == f64::INFINITY)
            .fold(f64::INFINITY, |m, (a, _)| m.min(*a))
    }
}

/// A controller that learns by a [`LearnSchedule`] ([`Fel`], whose weights freeze, and
/// [`super::integrator::Integrator`], whose τn holds): the builders of its schedule, written
/// once.
pub trait Scheduled: Sized {
    /// Its schedule, to be replaced.
    fn schedule_mut(&mut self) -> &mut LearnSchedule;

    /// The same controller learning by `schedule` (which generalises
    /// [`Scheduled::frozen_after`]: it replaces any freeze given before); over a frozen
    /// interval it holds, and learns again after it.
    fn with_schedule(mut self, schedule: LearnSchedule) -> Self {
        *self.schedule_mut() = schedule;
        self
    }

    /// The same controller frozen (no learning) from the first step that starts at t ≥ `t_s`
    /// (s), as `nn.freeze_after_s` asks: from then on a network is a fixed map from its inputs
    /// to τn.
    fn frozen_after(mut self, t_s: f64) -> Self {
        let schedule = std::mem::take(self.schedule_mut());
        self.with_schedule(schedule.frozen(t_s, f64::INFINITY))
    }
}

/// The bounds of Theorem 2.2, (5) to (7), measured along a run: the largest value seen.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct TheoremBounds {
    /// B_X ≥ ‖X(t)‖.
    #[serde(with = "crate::nonfinite::number")]
    pub b_x: f64,
    /// B_Ẋ ≥ ‖Ẋ(t)‖ (finite difference over a control step).
    #[serde(with = "crate::nonfinite::number")]
    pub b_xdot: f64,
    /// B_W1 ≥ ‖W1_i(t)‖ (rows, bias column included).
    #[serde(with = "crate::nonfinite::number")]
    pub b_w1: f64,
    /// B_W2 ≥ |w2_i(t)| (hidden weights, as in the proof).
    #[serde(with = "crate::nonfinite::number")]
    pub b_w2: f64,
    /// B_A ≥ A_i(t) = f'(·).
    #[serde(with = "crate::nonfinite::number")]
    pub b_a: f64,
    /// B_τ̇ ≥ |τ̇(t)| (finite difference of the applied torque over a control step, N m/s).
    #[serde(with = "crate::nonfinite::number")]
    pub b_taudot: f64,
}

/// PD + NNFC per joint, τ = τc − τn, each network learning online by its own law `L` (so
/// gains may differ per joint, and an adaptive law keeps its state per joint).
#[derive(Debug, Clone)]
pub struct Fel<L> {
    pd: Pd,
    laws: Vec<L>,
    inputs: InputMap,
    nets: Vec<Network>,
    bounds: Vec<TheoremBounds>,
    prev_x: Vec<DVector<f64>>,
    prev_tau: DVector<f64>,
    prev_tau_n: DVector<f64>,
    schedule: LearnSchedule,
    diagnostics: bool,
    first: bool,
    /// With [`Fel::with_shared_hidden`]: the shared W1 before this step's learning, and the
    /// sum being formed (allocated once).
    shared: Option<(DMatrix<f64>, DMatrix<f64>)>,
}

impl<L: LearningLaw> Fel<L> {
    /// A controller from its parts: one network and one law per joint of `pd`, each network
    /// taking the signals `inputs` expand to (one each, a whole-arm input one per joint;
    /// unscaled, see [`Fel::with_inputs`]).
    ///
    /// # Panics
    /// If the counts disagree (a programming error).
    ///
    /// ```
    /// use smfel::control::fel::law::SlidingMode;
    /// use smfel::control::fel::network::{Activation, Input, Network};
    /// use smfel::control::fel::Fel;
    /// use smfel::control::pd::Pd;
    /// use smfel::control::{ControlInput, ControlOutput, Controller};
    /// use smfel::nalgebra::{dmatrix, dvector};
    ///
    /// // One joint: the PD (2), law (10) with the paper's α = 25 N m/s and δ = 0.05 N m, and a
    /// // network of two hidden neurons on e and ė (a column each, then the bias).
    /// let pd = Pd { kp: dvector![1000.0], kd: dvector![100.0] };
    /// let law = SlidingMode { alpha: 25.0, delta: 0.05 };
    /// let w1 = dmatrix![0.1, -0.2, 0.05; 0.3, 0.1, -0.1];
    /// let net = Network::new(Activation::Tanh, w1, dvector![0.2, -0.1, 0.0]);
    /// let mut fel = Fel::new(pd, vec![law], vec![Input::E, Input::De], vec![net]);
    ///
    /// let mut input = ControlInput::new(1, 1e-3);
    /// input.q_des[0] = 0.01;
    /// input.update_errors();
    /// let mut out = ControlOutput::for_controller(&fel);
    /// fel.update(&input, &mut out);
    /// let (tau_c, tau_n) = (out.channel(0)[0], out.channel(1)[0]);
    /// assert_eq!(tau_c, 1000.0 * 0.01); // (2)
    /// assert_eq!(out.tau[0], tau_c - tau_n); // (1)
    /// // Its own name is the family's; a run names it after its registry entry ("smfel").
    /// assert_eq!(fel.name(), "fel");
    /// ```
    pub fn new(pd: Pd, laws: Vec<L>, inputs: Vec<Input>, nets: Vec<Network>) -> Self {
        assert_eq!(nets.len(), pd.kp.len(), "one network per joint");
        assert_eq!(laws.len(), pd.kp.len(), "one law per joint");
        let inputs = InputMap::new(&inputs, pd.kp.len());
        for net in &nets {
            assert_eq!(net.x().len(), inputs.len() + 1, "network input count");
        }
        let prev_x = nets.iter().map(|n| n.x().clone()).collect();
        let dof = nets.len();
        Fel {
            pd,
            laws,
            inputs,
            bounds: vec![TheoremBounds::default(); dof],
            nets,
            prev_x,
            prev_tau: DVector::zeros(dof),
            prev_tau_n: DVector::zeros(dof),
            schedule: LearnSchedule::always(),
            diagnostics: false,
            first: true,
            shared: None,
        }
    }

    /// One network with N outputs instead of N networks (`nn.shared_hidden`): every joint's
    /// network gets joint 1's hidden layer W1, and from then on each step moves the shared W1
    /// by the sum of what each joint's law moves it by (for the gradient law, the gradient of
    /// Σ_j ½ s_c,j²), while each joint keeps its own output weights w2. The networks must see
    /// the same X (whole-arm inputs), have the same shape, and their laws must move W1
    /// additively (law (10), the gradient law; not the robust variants, whose bounds and
    /// leakage are per network: the config refuses them).
    ///
    /// # Panics
    /// If the networks' shapes or input factors differ between joints (a programming error;
    /// the config checks its inputs).
    ///
    /// ```
    /// use smfel::control::fel::law::Gradient;
    /// use smfel::control::fel::network::{Activation, Input, Network};
    /// use smfel::control::fel::Fel;
    /// use smfel::control::pd::Pd;
    /// use smfel::control::{ControlInput, ControlOutput, Controller};
    /// use smfel::nalgebra::{dmatrix, dvector};
    ///
    /// let pd = Pd { kp: dvector![100.0, 50.0], kd: dvector![10.0, 5.0] };
    /// let net = |w1, w2| Network::new(Activation::Tanh, w1, w2);
    /// let nets = vec![
    ///     net(dmatrix![0.1, -0.2, 0.3; 0.2, 0.1, -0.1], dvector![0.5, -0.4, 0.1]),
    ///     net(dmatrix![9.0, 9.0, 9.0; 9.0, 9.0, 9.0], dvector![-0.3, 0.2, 0.0]),
    /// ];
    /// let laws = vec![Gradient { eta: 50.0 }, Gradient { eta: 50.0 }];
    /// let mut fel = Fel::new(pd, laws, vec![Input::ArmQDes], nets).with_shared_hidden();
    /// assert_eq!(fel.networks()[1].w1(), fel.networks()[0].w1()); // joint 1's W1
    ///
    /// let mut input = ControlInput::new(2, 1e-3);
    /// input.q_des.copy_from_slice(&[0.3, -0.2]);
    /// input.update_errors();
    /// let mut out = ControlOutput::for_controller(&fel);
    /// fel.update(&input, &mut out);
    /// // Both joints learned into the one hidden layer, and it stayed one.
    /// assert_eq!(fel.networks()[1].w1(), fel.networks()[0].w1());
    /// assert_ne!(fel.networks()[0].w1(), &dmatrix![0.1, -0.2, 0.3; 0.2, 0.1, -0.1]);
    /// ```
    pub fn with_shared_hidden(mut self) -> Self {
        let scale = self.inputs.scale();
        for j in 1..self.nets.len() {
            assert_eq!(
                self.nets[j].w1().shape(),
                self.nets[0].w1().shape(),
                "shared hidden layer: one shape"
            );
            assert_eq!(
                scale.row(j),
                scale.row(0),
                "shared hidden layer: every joint's network sees the same X"
            );
        }
        let w1 = self.nets[0].w1().clone();
        for net in &mut self.nets[1..] {
            net.parts_mut().0.copy_from(&w1);
        }
        self.shared = Some((w1.clone(), w1));
        self
    }

    /// Whether the joints share one hidden layer ([`Fel::with_shared_hidden`]).
    pub fn shares_hidden(&self) -> bool {
        self.shared.is_some()
    }

    /// The same controller with its inputs expanded and scaled by `inputs` (by default the
    /// inputs given to [`Fel::new`], unscaled).
    ///
    /// # Panics
    /// If `inputs` has another number of signals or joints (a programming error).
    pub fn with_inputs(mut self, inputs: InputMap) -> Self {
        assert_eq!(inputs.len(), self.inputs.len(), "network input count");
        assert_eq!(inputs.scale().nrows(), self.nets.len(), "one row per joint");
        self.inputs = inputs;
        self
    }

    /// The networks' inputs, expanded and scaled.
    pub fn inputs(&self) -> &InputMap {
        &self.inputs
    }

    /// The same controller publishing its per-step [`NETWORK_DIAGNOSTICS`] (off by default:
    /// they cost one more forward pass per joint and step, about as much as the controller
    /// itself).
    pub fn with_diagnostics(mut self) -> Self {
        self.diagnostics = true;
        self
    }

    /// When it learns.
    pub fn schedule(&self) -> &LearnSchedule {
        &self.schedule
    }

    /// When the weights freeze for good (s); infinite when they never do.
    pub fn freeze_after_s(&self) -> f64 {
        self.schedule.frozen_for_good_from()
    }

    /// The networks, joint 1 first.
    pub fn networks(&self) -> &[Network] {
        &self.nets
    }
    /// The weights of every network, in the summary's layout.
    pub fn weights(&self) -> Vec<NetworkWeights> {
        self.nets.iter().map(Network::weights).collect()
    }
    /// The PD part.
    pub fn pd(&self) -> &Pd {
        &self.pd
    }
    /// The learning laws, joint 1 first.
    pub fn laws(&self) -> &[L] {
        &self.laws
    }
    /// Theorem 2.2's bounds measured so far, per joint.
    pub fn bounds(&self) -> &[TheoremBounds] {
        &self.bounds
    }
}

impl<L: LearningLaw> Scheduled for Fel<L> {
    fn schedule_mut(&mut self) -> &mut LearnSchedule {
        &mut self.schedule
    }
}

impl<L: LearningLaw> Controller for Fel<L> {
    /// "fel": the law does not name the controller; a run names it after its registry entry
    /// (`smfel`, `fel_gradient`, see [`crate::config::registry`]).
    fn name(&self) -> &'static str {
        "fel"
    }
    fn dof(&self) -> usize {
        self.nets.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }
    fn diagnostics(&self) -> &'static [&'static str] {
        if self.diagnostics {
            NETWORK_DIAGNOSTICS
        } else {
            &[]
        }
    }

    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        let dt_s = input.dt_s;
        let learning = self.schedule.learns_at(input.t_s);
        let (tau, ch, diag) = out.all_mut();
        let [tau_c, tau_n] = ch else {
            panic!("Fel writes exactly the FEL channels")
        };
        self.pd.torque_into(input, tau_c);
        for j in 0..self.nets.len() {
            let net = &mut self.nets[j];
            self.inputs.write(input, j, net.inputs_mut());
            tau_n[j] = net.forward();

            if diag.len() == NETWORK_DIAGNOSTICS.len() {
                let (whole, by_weights, by_inputs) = if self.first {
                    (f64::NAN, f64::NAN, f64::NAN)
                } else {
                    // W(k) at X(k−1): between the old output and the new one.
                    let mid = net.output_at(&self.prev_x[j]);
                    let old = self.prev_tau_n[j];
                    (tau_n[j] - old, mid - old, tau_n[j] - mid)
                };
                let values = [
                    net.saturated_fraction(SATURATION_THRESHOLD),
                    net.sum_a_w2_squared(),
                    whole,
                    by_weights,
                    by_inputs,
                    net.w1().norm(),
                    net.w2().norm(),
                    net.w2()[net.hidden()],
                    self.laws[j].alpha(),
                ];
                for (d, v) in diag.iter_mut().zip(values) {
                    d[j] = v;
                }
            }
            self.prev_tau_n[j] = tau_n[j];

            let b = &mut self.bounds[j];
            let x = net.x();
            b.b_x = b.b_x.max(x.norm());
            if !self.first {
                let mut d2 = 0.0;
                for (x, px) in x.iter().zip(self.prev_x[j].iter()) {
                    d2 += (x - px) * (x - px);
                }
                b.b_xdot = b.b_xdot.max(d2.sqrt() / dt_s);
            }
            self.prev_x[j].copy_from(x);
            for i in 0..net.hidden() {
                b.b_w1 = b.b_w1.max(net.w1().row(i).norm());
                b.b_w2 = b.b_w2.max(net.w2()[i].abs());
                b.b_a = b.b_a.max(net.slopes()[i]);
            }

            if learning {
                self.laws[j].learn(net, tau_c[j], dt_s);
            }
            tau[j] = tau_c[j] - tau_n[j];
        }
        if let (true, Some((before, sum))) = (learning, self.shared.as_mut()) {
            // Each joint's law moved its copy of W1 from `before`: the shared W1 moves by the
            // sum of those steps, and every copy takes it.
            sum.copy_from(before);
            for net in &self.nets {
                for ((s, w), b) in sum.iter_mut().zip(net.w1().iter()).zip(before.iter()) {
                    *s += w - b;
                }
            }
            for net in &mut self.nets {
                net.parts_mut().0.copy_from(sum);
            }
            before.copy_from(sum);
        }
        for j in 0..self.nets.len() {
            if !self.first {
                let rate = (tau[j] - self.prev_tau[j]).abs() / dt_s;
                self.bounds[j].b_taudot = self.bounds[j].b_taudot.max(rate);
            }
            self.prev_tau[j] = tau[j];
        }
        self.first = false;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{dmatrix, dvector};

    use super::law::{Gradient, SlidingMode};
    use super::network::{Activation, Input, Network};
    use super::*;

    fn one_joint<L: LearningLaw>(law: L) -> Fel<L> {
        let net = Network::new(
            Activation::Tanh,
            dmatrix![0.5, -0.25, 0.1; -0.3, 0.8, -0.2],
            dvector![0.7, -1.1, 0.05],
        );
        let pd = Pd {
            kp: dvector![100.0],
            kd: dvector![10.0],
        };
        Fel::new(pd, vec![law], vec![Input::E, Input::De], vec![net]).with_diagnostics()
    }

    fn step<L: LearningLaw>(fel: &mut Fel<L>, out: &mut ControlOutput, t: f64, e: f64, de: f64) {
        let mut input = ControlInput::new(1, 1e-3);
        input.t_s = t;
        input.q_des[0] = e;
        input.dq_des[0] = de;
        input.update_errors();
        fel.update(&input, out);
    }

    fn diag(out: &ControlOutput, name: &str) -> f64 {
        out.diagnostic(out.diagnostic_index(name).unwrap())[0]
    }

    /// The change of τn into a step splits exactly into a learning part (new weights, old
    /// inputs) and an input part (new inputs, new weights), each checked against the network
    /// evaluated by hand at those weights and inputs.
    #[test]
    fn the_change_of_tau_n_splits_into_learning_and_inputs() {
        let mut fel = one_joint(SlidingMode {
            alpha: 300.0,
            delta: 0.05,
        });
        let mut out = ControlOutput::for_controller(&fel);
        step(&mut fel, &mut out, 0.0, 0.2, -0.4);
        assert!(diag(&out, "dtau_n").is_nan(), "no previous step");
        let tau_n0 = out.channel(1)[0];
        // The weights W(1) after the first step's learning, at the old input X(0).
        let w1 = fel.networks()[0].clone();
        let mid = w1.output_at(&dvector![0.2, -0.4, 1.0]);
        step(&mut fel, &mut out, 1e-3, 0.25, -0.3);
        let tau_n1 = out.channel(1)[0];
        let (whole, a, b) = (
            diag(&out, "dtau_n"),
            diag(&out, "dtau_n_weights"),
            diag(&out, "dtau_n_inputs"),
        );
        assert!((whole - (tau_n1 - tau_n0)).abs() < 1e-15);
        assert!((a - (mid - tau_n0)).abs() < 1e-15);
        assert!((b - (tau_n1 - mid)).abs() < 1e-15);
        assert!((a + b - whole).abs() < 1e-15);
        // Law (10) at the first step's s_c = 100·0.2 + 10·(−0.4) = 16 moved τn by about
        // −α sgn(s_c)(1 + Σ A w2²) dt, the first term of (15) (the residual is O(dt²)).
        let mut n0 = one_joint(SlidingMode {
            alpha: 300.0,
            delta: 0.05,
        })
        .networks()[0]
            .clone();
        n0.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        n0.forward();
        let predicted = -300.0 * (16.0 / 16.05) * (1.0 + n0.sum_a_w2_squared()) * 1e-3;
        assert!(
            (a - predicted).abs() < 0.02 * predicted.abs(),
            "{a} vs {predicted}"
        );
        // The norms and the bias are those of the weights the step used, W(1).
        assert_eq!(diag(&out, "w2_bias"), w1.w2()[2]);
        assert_eq!(diag(&out, "w1_norm"), w1.w1().norm());
        assert_eq!(diag(&out, "w2_norm"), w1.w2().norm());
    }

    /// Frozen weights: the learning part is zero (up to the rounding of two summation orders),
    /// the whole change is the inputs'.
    #[test]
    fn frozen_weights_do_not_learn() {
        let mut fel = one_joint(Gradient { eta: 50.0 }).frozen_after(1e-3);
        assert_eq!(fel.name(), "fel");
        let mut out = ControlOutput::for_controller(&fel);
        step(&mut fel, &mut out, 0.0, 0.2, -0.4);
        let learned = fel.networks()[0].weights();
        assert_ne!(
            learned,
            one_joint(Gradient { eta: 50.0 }).networks()[0].weights()
        );
        // Step 1 is the first frozen one; its change of τn still holds step 0's learning.
        step(&mut fel, &mut out, 1e-3, 0.21, -0.4);
        assert_ne!(diag(&out, "dtau_n_weights"), 0.0);
        for k in 2..6 {
            step(
                &mut fel,
                &mut out,
                k as f64 * 1e-3,
                0.2 + 0.01 * k as f64,
                -0.4,
            );
            assert!(diag(&out, "dtau_n_weights").abs() < 1e-14);
            assert!((diag(&out, "dtau_n_inputs") - diag(&out, "dtau_n")).abs() < 1e-14);
        }
        assert_eq!(fel.networks()[0].weights(), learned);
    }

    /// A shared hidden layer moves by the sum of the joints' own steps, each computed here on
    /// a separate copy of the network from the same X and s_c; each joint's w2 moves by its own
    /// step only. Without sharing the joints' W1 stay apart.
    #[test]
    fn a_shared_hidden_layer_moves_by_the_sum_of_the_joints_steps() {
        let pd = Pd {
            kp: dvector![100.0, 50.0],
            kd: dvector![10.0, 5.0],
        };
        let w1 = dmatrix![0.5, -0.25, 0.3, 0.1, 0.2; -0.3, 0.8, -0.2, 0.05, -0.1];
        let nets = vec![
            Network::new(Activation::Tanh, w1.clone(), dvector![0.7, -1.1, 0.05]),
            Network::new(Activation::Tanh, w1 * 2.0, dvector![-0.4, 0.6, 0.2]),
        ];
        let law = Gradient { eta: 50.0 };
        let inputs = vec![Input::ArmQDes, Input::ArmDqDes];
        let build = |shared: bool| {
            let f = Fel::new(pd.clone(), vec![law; 2], inputs.clone(), nets.clone());
            if shared {
                f.with_shared_hidden()
            } else {
                f
            }
        };
        let mut fel = build(true);
        assert!(fel.shares_hidden() && !build(false).shares_hidden());
        let start: Vec<Network> = fel.networks().to_vec();
        assert_eq!(start[1].w1(), start[0].w1(), "joint 1's W1 for both");
        let mut out = ControlOutput::for_controller(&fel);
        let mut input = ControlInput::new(2, 1e-3);
        input.q_des.copy_from_slice(&[0.2, -0.1]);
        input.dq_des.copy_from_slice(&[-0.4, 0.3]);
        input.update_errors();
        fel.update(&input, &mut out);
        let s_c = out.channel(0).clone_owned();
        let mut want_w1 = start[0].w1().clone();
        for (j, net) in start.iter().enumerate() {
            let mut own = net.clone();
            own.inputs_mut().copy_from_slice(&[0.2, -0.1, -0.4, 0.3]);
            own.forward();
            let mut own_law = law;
            own_law.learn(&mut own, s_c[j], 1e-3);
            want_w1 += own.w1() - net.w1();
            assert_eq!(fel.networks()[j].w2(), own.w2(), "joint {j}'s own w2 step");
        }
        for net in fel.networks() {
            assert!((net.w1() - &want_w1).amax() < 1e-15);
        }
        let mut apart = build(false);
        apart.update(&input, &mut out);
        assert_ne!(apart.networks()[0].w1(), apart.networks()[1].w1());
    }

    #[test]
    fn b_taudot_is_the_largest_torque_rate_between_steps() {
        // Theorem 2.2's B_τ̇ as measured: max over steps of |τ(k) − τ(k−1)| / dt, computed here
        // from the torques the controller wrote, independently of its own bookkeeping.
        let mut fel = one_joint(SlidingMode {
            alpha: 50.0,
            delta: 0.05,
        });
        let mut out = ControlOutput::for_controller(&fel);
        let dt = 1e-3;
        let mut taus = Vec::new();
        for k in 0..200 {
            let t = k as f64 * dt;
            step(
                &mut fel,
                &mut out,
                t,
                0.2 * (7.0 * t).sin(),
                1.4 * (7.0 * t).cos(),
            );
            taus.push(out.tau[0]);
        }
        let want = taus
            .windows(2)
            .map(|w| (w[1] - w[0]).abs() / dt)
            .fold(0.0f64, f64::max);
        assert!(want > 0.0);
        assert_eq!(fel.bounds()[0].b_taudot, want);
    }
}
