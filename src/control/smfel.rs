//! The paper's controller: PD plus one neural feedback controller (NNFC) per joint, trained
//! online by the sliding-mode feedback-error-learning law.
//!
//! Per joint, a two-layer network (8) with bias-augmented input X (p entries, the bias 1 last),
//! n hidden neurons τH_i = f(Σ_j w1_ij x_j), bias-augmented hidden output T_H (n + 1 entries,
//! the bias 1 last) and a linear output τn = Σ_i w2_i τH_i. The applied torque is
//! τ = τc − τn (1) with τc = kD ė + kP e (2), and the learning error is s_c = τc (4).
//!
//! Learning law (10), with the boundary-layer sign (23) sgn(s) ≈ s / (|s| + δ):
//!
//! ```text
//! ẇ1_ij = −(w2_i x_j / XᵀX) α sgn(s_c)        i = 1..n (hidden weights only), j = 1..p
//! ẇ2_i  = −(τH_i / T_HᵀT_H) α sgn(s_c)         i = 1..n+1 (output bias included)
//! ```
//!
//! discretised by forward Euler within the control step: τn(k) and the rates come from W(k),
//! X(k), T_H(k) and τc(k); then W(k+1) = W(k) + dt · Ẇ(k). With frozen inputs this moves the
//! output by τ̇n = −α sgn(s_c) (1 + Σ_i A_i w2_i²), A_i = f'(·), which is identity (15).
//!
//! The weights live in nalgebra matrices sized once at construction; the per-step path writes
//! into them in place and allocates nothing.

use nalgebra::{DMatrix, DVector, Vector2};
use rand::Rng;

use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller};

/// Activation f(·) of the hidden neurons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// f(z) = tanh z, f'(z) = 1 − tanh² z, B_A = 1.
    Tanh,
    /// f(z) = 1 / (1 + e^−z), f'(z) = f (1 − f), B_A = 1/4.
    Logistic,
}

impl Activation {
    /// f(z) and its derivative f'(z).
    #[inline]
    pub fn eval(self, z: f64) -> (f64, f64) {
        match self {
            Activation::Tanh => {
                let f = z.tanh();
                (f, 1.0 - f * f)
            }
            Activation::Logistic => {
                let f = 1.0 / (1.0 + (-z).exp());
                (f, f * (1.0 - f))
            }
        }
    }
}

/// A signal that can feed a joint's network (the bias 1 is always appended).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// Tracking error e_j (rad).
    E,
    /// Tracking-error rate ė_j (rad/s).
    De,
    /// Desired angle q_des_j (rad).
    QDes,
    /// Desired velocity q̇_des_j (rad/s).
    DqDes,
    /// Measured angle q_j (rad).
    Q,
    /// Measured velocity q̇_j (rad/s).
    Dq,
}

impl Input {
    /// The value of this signal for joint `j`.
    #[inline]
    pub fn value(self, input: &ControlInput, j: usize) -> f64 {
        match self {
            Input::E => input.q_des[j] - input.q[j],
            Input::De => input.dq_des[j] - input.dq[j],
            Input::QDes => input.q_des[j],
            Input::DqDes => input.dq_des[j],
            Input::Q => input.q[j],
            Input::Dq => input.dq[j],
        }
    }
}

/// The boundary-layer substitute (23) for sign(s): s / (|s| + δ).
#[inline]
pub fn smooth_sign(s: f64, delta: f64) -> f64 {
    s / (s.abs() + delta)
}

/// Weights of one network, as written to `summary.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NetworkWeights {
    /// W1, hidden × inputs, the bias column last.
    pub w1: Vec<Vec<f64>>,
    /// W2, one per hidden neuron, the output bias last.
    pub w2: Vec<f64>,
}

/// One two-layer network with a scalar linear output, equation (8).
#[derive(Debug, Clone)]
pub struct Network {
    activation: Activation,
    /// n × p, bias column last.
    w1: DMatrix<f64>,
    /// n + 1, output bias last.
    w2: DVector<f64>,
    /// X, p entries, bias 1 last.
    x: DVector<f64>,
    /// T_H, n + 1 entries, bias 1 last.
    th: DVector<f64>,
    /// A_i = f'(Σ_j w1_ij x_j), n entries.
    a: DVector<f64>,
}

impl Network {
    /// A network with given weights: `w1` is n × p (bias column last), `w2` has n + 1 entries.
    ///
    /// # Panics
    /// If the shapes disagree (a programming error).
    pub fn new(activation: Activation, w1: DMatrix<f64>, w2: DVector<f64>) -> Self {
        let (n, p) = w1.shape();
        assert!(
            n >= 1 && p >= 1,
            "a network needs a hidden neuron and the bias input"
        );
        assert_eq!(
            w2.len(),
            n + 1,
            "w2 must have one entry per hidden neuron plus the bias"
        );
        let mut x = DVector::zeros(p);
        x[p - 1] = 1.0;
        let mut th = DVector::zeros(n + 1);
        th[n] = 1.0;
        Network {
            activation,
            w1,
            w2,
            x,
            th,
            a: DVector::zeros(n),
        }
    }

    /// A network with `hidden` neurons and `inputs` signals (plus the bias), all weights drawn
    /// uniformly from [−range, range].
    pub fn random(
        activation: Activation,
        hidden: usize,
        inputs: usize,
        range: f64,
        rng: &mut impl Rng,
    ) -> Self {
        let mut draw = || {
            if range > 0.0 {
                rng.gen_range(-range..=range)
            } else {
                0.0
            }
        };
        let w1 = DMatrix::from_fn(hidden, inputs + 1, |_, _| draw());
        let w2 = DVector::from_fn(hidden + 1, |_, _| draw());
        Network::new(activation, w1, w2)
    }

    /// Number of hidden neurons n.
    pub fn hidden(&self) -> usize {
        self.a.len()
    }

    /// The input signals (X without its bias entry), to be written before [`Network::forward`].
    pub fn inputs_mut(&mut self) -> &mut [f64] {
        let p = self.x.len();
        &mut self.x.as_mut_slice()[..p - 1]
    }

    /// Forward pass (8): fills T_H and A from the current X and returns τn.
    pub fn forward(&mut self) -> f64 {
        let n = self.hidden();
        for i in 0..n {
            let mut z = 0.0;
            for (j, x) in self.x.iter().enumerate() {
                z += self.w1[(i, j)] * x;
            }
            let (f, df) = self.activation.eval(z);
            self.th[i] = f;
            self.a[i] = df;
        }
        self.w2.dot(&self.th)
    }

    /// One forward-Euler step of learning law (10) on s_c, using X, T_H from the last
    /// [`Network::forward`] and the weights W(k) as they are now.
    pub fn learn(&mut self, s_c: f64, alpha: f64, delta: f64, dt_s: f64) {
        let gain = alpha * smooth_sign(s_c, delta) * dt_s;
        let xx = self.x.norm_squared();
        let tt = self.th.norm_squared();
        let n = self.hidden();
        // W1 first: its rate uses the hidden w2_i at time k.
        for i in 0..n {
            let c = gain * self.w2[i] / xx;
            for (j, x) in self.x.iter().enumerate() {
                self.w1[(i, j)] -= c * x;
            }
        }
        self.w2.axpy(-gain / tt, &self.th, 1.0);
    }

    /// Σ_i A_i w2_i² over the hidden neurons, the factor in identity (15).
    pub fn sum_a_w2_squared(&self) -> f64 {
        (0..self.hidden())
            .map(|i| self.a[i] * self.w2[i] * self.w2[i])
            .sum()
    }

    /// The input vector X (bias last).
    pub fn x(&self) -> &DVector<f64> {
        &self.x
    }
    /// The hidden output T_H (bias last).
    pub fn hidden_output(&self) -> &DVector<f64> {
        &self.th
    }
    /// The activation slopes A_i.
    pub fn slopes(&self) -> &DVector<f64> {
        &self.a
    }
    /// W1, n × p.
    pub fn w1(&self) -> &DMatrix<f64> {
        &self.w1
    }
    /// W2, n + 1.
    pub fn w2(&self) -> &DVector<f64> {
        &self.w2
    }

    /// A copy of the weights in the summary's layout.
    pub fn weights(&self) -> NetworkWeights {
        NetworkWeights {
            w1: self
                .w1
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            w2: self.w2.iter().copied().collect(),
        }
    }
}

/// The bounds of Theorem 2.2, (5) to (7), measured along a run: the largest value seen.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct TheoremBounds {
    /// B_X ≥ ‖X(t)‖.
    pub b_x: f64,
    /// B_Ẋ ≥ ‖Ẋ(t)‖ (finite difference over a control step).
    pub b_xdot: f64,
    /// B_W1 ≥ ‖W1_i(t)‖ (rows, bias column included).
    pub b_w1: f64,
    /// B_W2 ≥ |w2_i(t)| (hidden weights, as in the proof).
    pub b_w2: f64,
    /// B_A ≥ A_i(t) = f'(·).
    pub b_a: f64,
    /// B_τ̇ ≥ |τ̇(t)| (finite difference of the applied torque over a control step, N m/s).
    pub b_taudot: f64,
}

/// Parameters of the sliding-mode learning law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawParams {
    /// Variable-structure gain α (N m/s).
    pub alpha: f64,
    /// Boundary-layer width δ of (23) (N m).
    pub delta: f64,
    /// Control period dt (s), the Euler step of the law.
    pub dt_s: f64,
}

/// PD + NNFC per joint, τ = τc − τn, learning online by law (10).
#[derive(Debug, Clone)]
pub struct Smfel {
    pd: Pd,
    law: LawParams,
    inputs: Vec<Input>,
    nets: [Network; 2],
    bounds: [TheoremBounds; 2],
    prev_x: [DVector<f64>; 2],
    prev_tau: Option<Vector2<f64>>,
}

impl Smfel {
    /// A controller from its parts; each network must take `inputs.len()` signals.
    ///
    /// # Panics
    /// If a network's input count does not match `inputs` (a programming error).
    pub fn new(pd: Pd, law: LawParams, inputs: Vec<Input>, nets: [Network; 2]) -> Self {
        for net in &nets {
            assert_eq!(net.x.len(), inputs.len() + 1, "network input count");
        }
        let prev_x = [nets[0].x.clone(), nets[1].x.clone()];
        Smfel {
            pd,
            law,
            inputs,
            nets,
            bounds: [TheoremBounds::default(); 2],
            prev_x,
            prev_tau: None,
        }
    }

    /// The networks, joint 1 first.
    pub fn networks(&self) -> &[Network; 2] {
        &self.nets
    }
    /// The PD part.
    pub fn pd(&self) -> &Pd {
        &self.pd
    }
    /// The learning-law parameters.
    pub fn law(&self) -> &LawParams {
        &self.law
    }
    /// Theorem 2.2's bounds measured so far, per joint.
    pub fn bounds(&self) -> &[TheoremBounds; 2] {
        &self.bounds
    }
}

impl Controller for Smfel {
    fn name(&self) -> &'static str {
        "smfel"
    }

    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        let tau_c = self.pd.torque(input);
        let mut tau_n = Vector2::zeros();
        let first = self.prev_tau.is_none();
        for j in 0..2 {
            let net = &mut self.nets[j];
            for (slot, signal) in net.inputs_mut().iter_mut().zip(&self.inputs) {
                *slot = signal.value(input, j);
            }
            tau_n[j] = net.forward();

            let b = &mut self.bounds[j];
            b.b_x = b.b_x.max(net.x.norm());
            if !first {
                let mut d2 = 0.0;
                for (x, px) in net.x.iter().zip(self.prev_x[j].iter()) {
                    d2 += (x - px) * (x - px);
                }
                b.b_xdot = b.b_xdot.max(d2.sqrt() / self.law.dt_s);
            }
            self.prev_x[j].copy_from(&net.x);
            for i in 0..net.hidden() {
                b.b_w1 = b.b_w1.max(net.w1.row(i).norm());
                b.b_w2 = b.b_w2.max(net.w2[i].abs());
                b.b_a = b.b_a.max(net.a[i]);
            }

            net.learn(tau_c[j], self.law.alpha, self.law.delta, self.law.dt_s);
        }
        let tau = tau_c - tau_n;
        if let Some(prev) = self.prev_tau {
            for j in 0..2 {
                let rate = (tau[j] - prev[j]).abs() / self.law.dt_s;
                self.bounds[j].b_taudot = self.bounds[j].b_taudot.max(rate);
            }
        }
        self.prev_tau = Some(tau);
        ControlOutput { tau_c, tau_n, tau }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;
    use nalgebra::dvector;

    fn net() -> Network {
        Network::new(
            Activation::Tanh,
            dmatrix![0.5, -0.25, 0.1; -0.3, 0.8, -0.2],
            dvector![0.7, -1.1, 0.05],
        )
    }

    #[test]
    fn forward_pass_by_hand() {
        let mut n = net();
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        let z1: f64 = 0.5 * 0.2 + (-0.25) * (-0.4) + 0.1;
        let z2: f64 = -0.3 * 0.2 + 0.8 * (-0.4) - 0.2;
        let expected = 0.7 * z1.tanh() - 1.1 * z2.tanh() + 0.05;
        assert!((n.forward() - expected).abs() < 1e-15);
        assert!((n.slopes()[0] - (1.0 - z1.tanh().powi(2))).abs() < 1e-15);
        assert_eq!(n.hidden_output()[2], 1.0);
        assert_eq!(n.x()[2], 1.0);
    }

    #[test]
    fn logistic_forward_pass_by_hand() {
        let mut n = Network::new(
            Activation::Logistic,
            dmatrix![1.0, -2.0],
            dvector![3.0, 0.5],
        );
        n.inputs_mut()[0] = 0.3;
        let z: f64 = 0.3 - 2.0;
        let f = 1.0 / (1.0 + (-z).exp());
        assert!((n.forward() - (3.0 * f + 0.5)).abs() < 1e-15);
        assert!((n.slopes()[0] - f * (1.0 - f)).abs() < 1e-15);
    }

    /// Identity (15) with frozen inputs: τn(k+1) − τn(k) = −α sgn(s_c)(1 + Σ A_i w2_i²) dt
    /// to first order in dt, with the boundary-layer sign (23).
    #[test]
    fn learning_law_obeys_identity_15() {
        for &activation in &[Activation::Tanh, Activation::Logistic] {
            for &s_c in &[3.0, -0.7, 0.01] {
                let (alpha, delta) = (25.0, 0.05);
                let mut n = Network::new(activation, net().w1.clone(), net().w2.clone());
                n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
                let before = n.forward();
                let predicted_rate =
                    -alpha * smooth_sign(s_c, delta) * (1.0 + n.sum_a_w2_squared());
                let mut errors = Vec::new();
                for &dt in &[1e-3, 1e-4] {
                    let mut m = n.clone();
                    m.learn(s_c, alpha, delta, dt);
                    let after = m.forward();
                    errors.push(((after - before) - predicted_rate * dt).abs());
                }
                // First order: the residual is O(dt²), so it shrinks ~100x for a 10x smaller dt.
                assert!(
                    errors[1] < errors[0] / 50.0,
                    "{activation:?} s_c={s_c}: {errors:?}"
                );
                // At the paper's dt = 1 ms the first-order prediction is already within 1 %.
                assert!(
                    errors[0] < 1e-2 * (predicted_rate * 1e-3).abs(),
                    "{errors:?}"
                );
            }
        }
    }

    #[test]
    fn learning_moves_tau_n_towards_tau_c() {
        // With s_c > 0 the law lowers τn, so τ = τc − τn rises and drives e towards zero.
        let mut n = net();
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        let before = n.forward();
        n.learn(1.0, 25.0, 0.05, 1e-3);
        assert!(n.forward() < before);
    }

    #[test]
    fn random_weights_are_seeded_and_in_range() {
        use rand::SeedableRng;
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let na = Network::random(Activation::Tanh, 5, 2, 0.3, &mut a);
        let nb = Network::random(Activation::Tanh, 5, 2, 0.3, &mut b);
        assert_eq!(na.weights(), nb.weights());
        assert_eq!(na.w1().shape(), (5, 3));
        assert_eq!(na.w2().len(), 6);
        assert!(na.w1().iter().chain(na.w2().iter()).all(|w| w.abs() <= 0.3));
    }
}
