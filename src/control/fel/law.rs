//! Learning laws: how a network's weights follow the learning error s_c = τc (4).
//!
//! A [`LearningLaw`] updates one joint's [`Network`] once per control step, after its forward
//! pass, from the learning error and the step length. The network code is shared; the laws
//! differ. [`SlidingMode`] is the paper's law (10); [`Gradient`] is the gradient rule of
//! feedback-error learning that the paper's law replaces (its ref. \[15\]).

use super::network::Network;

/// The boundary-layer substitute (23) for sign(s): s / (|s| + δ).
#[inline]
pub fn smooth_sign(s: f64, delta: f64) -> f64 {
    s / (s.abs() + delta)
}

/// A rule that moves a network's weights from the learning error of one control step.
pub trait LearningLaw: std::fmt::Debug {
    /// Short name, for summaries.
    fn name(&self) -> &'static str;
    /// One step of learning over `dt_s`, on the learning error `s_c` (N m), using X, T_H and A
    /// from the network's last forward pass and its weights W(k) as they are now. Must not
    /// allocate.
    fn learn(&mut self, net: &mut Network, s_c: f64, dt_s: f64);
    /// The variable-structure gain α in force (N m/s), for the diagnostics; NaN for a law
    /// without one.
    fn alpha(&self) -> f64 {
        f64::NAN
    }
}

/// Learning law (10) of the paper, with the boundary-layer sign (23) sgn(s) ≈ s / (|s| + δ):
///
/// ```text
/// ẇ1_ij = −(w2_i x_j / XᵀX) α sgn(s_c)        i = 1..n (hidden weights only), j = 1..p
/// ẇ2_i  = −(τH_i / T_HᵀT_H) α sgn(s_c)         i = 1..n+1 (output bias included)
/// ```
///
/// discretised by forward Euler within the control step: the rates come from W(k), X(k),
/// T_H(k) and s_c(k), then W(k+1) = W(k) + dt · Ẇ(k). With frozen inputs this moves the output
/// by τ̇n = −α sgn(s_c) (1 + Σ_i A_i w2_i²), A_i = f'(·), which is identity (15).
///
/// ```
/// use smfel::control::fel::law::{smooth_sign, LearningLaw, SlidingMode};
/// use smfel::control::fel::network::{Activation, Network};
/// use smfel::nalgebra::{dmatrix, dvector};
///
/// // Two hidden neurons on one input (and the bias), as the network (8) of one joint.
/// let (w1, w2) = (dmatrix![0.3, -0.1; -0.2, 0.4], dvector![0.5, -0.3, 0.1]);
/// let mut net = Network::new(Activation::Tanh, w1, w2);
/// net.inputs_mut()[0] = 0.2;
/// let before = net.forward();
/// let mut law = SlidingMode { alpha: 25.0, delta: 0.05 };
/// let (s_c, dt) = (1.0, 1e-3); // the learning error s_c = τc (N m), over one 1 ms step
/// // Identity (15): with the inputs frozen τn moves by −α sgn(s_c)(1 + Σ A_i w2_i²) dt.
/// let predicted = -25.0 * smooth_sign(s_c, 0.05) * (1.0 + net.sum_a_w2_squared()) * dt;
/// law.learn(&mut net, s_c, dt);
/// let moved = net.forward() - before;
/// assert!((moved - predicted).abs() < 0.01 * predicted.abs());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingMode {
    /// Variable-structure gain α (N m/s).
    pub alpha: f64,
    /// Boundary-layer width δ of (23) (N m).
    pub delta: f64,
}

impl LearningLaw for SlidingMode {
    fn name(&self) -> &'static str {
        "sliding_mode"
    }
    fn alpha(&self) -> f64 {
        self.alpha
    }

    fn learn(&mut self, net: &mut Network, s_c: f64, dt_s: f64) {
        self.step(net, s_c, dt_s, &());
    }
}

/// What a step of law (10) adds to each weight's forward-Euler update: the leakage terms of
/// [`super::robust::Robust`]. Each method gets the weight at step k, `w`, and law (10)'s new
/// value for it, `next` = w + dt · L(k), and returns the weight at k + 1. `()` adds nothing.
pub trait Leakage {
    /// A weight of W1.
    fn w1(&self, w: f64, next: f64) -> f64;
    /// A hidden output weight w2_i, i = 1..n.
    fn w2(&self, w: f64, next: f64) -> f64;
    /// The output bias w2_(n+1).
    fn bias(&self, w: f64, next: f64) -> f64;
}

impl Leakage for () {
    #[inline]
    fn w1(&self, _: f64, next: f64) -> f64 {
        next
    }
    #[inline]
    fn w2(&self, _: f64, next: f64) -> f64 {
        next
    }
    #[inline]
    fn bias(&self, _: f64, next: f64) -> f64 {
        next
    }
}

impl SlidingMode {
    /// One forward-Euler step of law (10) over `dt_s`, every weight's update passed through
    /// `leak` (`&()`: law (10) alone). The only place law (10) is written: [`LearningLaw::learn`]
    /// and [`super::robust::Robust`] both step through it. Allocates nothing.
    #[inline]
    pub fn step<L: Leakage>(&self, net: &mut Network, s_c: f64, dt_s: f64, leak: &L) {
        let gain = self.alpha * smooth_sign(s_c, self.delta) * dt_s;
        let hidden = net.trains_hidden();
        let (w1, w2, x, th, _) = net.parts_mut();
        let xx = x.norm_squared();
        let tt = th.norm_squared();
        let n = w1.nrows();
        // W1 first: its rate uses the hidden w2_i at time k (an RBF network's are fixed).
        for i in (0..n).filter(|_| hidden) {
            let c = gain * w2[i] / xx;
            for (j, xj) in x.iter().enumerate() {
                let w = w1[(i, j)];
                w1[(i, j)] = leak.w1(w, w - c * xj);
            }
        }
        let g2 = -gain / tt;
        for i in 0..n {
            let w = w2[i];
            w2[i] = leak.w2(w, w + g2 * th[i]);
        }
        let w = w2[n];
        w2[n] = leak.bias(w, w + g2 * th[n]);
    }
}

/// Gomi and Kawato's feedback-error learning (the paper's ref. \[15\]): gradient descent on the
/// squared learning error ½ s_c², with the same network, inputs and learning error s_c = τc as
/// law (10):
///
/// ```text
/// Ẇ = −η s_c ∂τn/∂W,   ∂τn/∂w2_i = τH_i (i = 1..n+1),   ∂τn/∂w1_ij = w2_i A_i x_j
/// ```
///
/// **Sign.** With the paper's convention τ = τc − τn (1), s_c = τc = τn + τ (4), so at a given
/// applied torque ∂(½ s_c²)/∂W = s_c ∂τn/∂W, and descent is the minus sign above. Gomi and
/// Kawato write τ = τc + τn and the rule with a plus sign, W ← W + η τc ∂τn/∂W; the two are the
/// same rule for opposite signs of τn. Either way it moves τn so as to shrink the feedback
/// torque: with s_c > 0 it lowers τn, raising τ = τc − τn, as law (10) does. With frozen
/// inputs the output moves by τ̇n = −η s_c ‖∂τn/∂W‖², against s_c at a rate proportional to
/// it (law (10) moves it at a rate of magnitude ≈ α, whatever |s_c|).
///
/// Discretised like [`SlidingMode`]: forward Euler within the control step, the rates from
/// W(k), X(k), T_H(k), A(k) and s_c(k), then W(k+1) = W(k) + dt · Ẇ(k).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient {
    /// Learning rate η (per second of the loop: one step scales the gradient by η · dt; the
    /// gradient of ½ s_c² is in N m times the units of ∂τn/∂W, so η has no single unit across
    /// the two layers, as in any plain gradient rule).
    pub eta: f64,
}

impl LearningLaw for Gradient {
    fn name(&self) -> &'static str {
        "gradient"
    }

    fn learn(&mut self, net: &mut Network, s_c: f64, dt_s: f64) {
        let gain = self.eta * s_c * dt_s;
        let hidden = net.trains_hidden();
        let (w1, w2, x, th, a) = net.parts_mut();
        // W1 first: its gradient uses the hidden w2_i at time k (an RBF network's are fixed:
        // LMS on fixed features).
        for i in (0..w1.nrows()).filter(|_| hidden) {
            let c = gain * w2[i] * a[i];
            for (j, xj) in x.iter().enumerate() {
                w1[(i, j)] -= c * xj;
            }
        }
        w2.axpy(-gain, th, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::fel::network::tests::net;
    use crate::control::fel::network::Activation;

    /// Identity (15) with frozen inputs: τn(k+1) − τn(k) = −α sgn(s_c)(1 + Σ A_i w2_i²) dt
    /// to first order in dt, with the boundary-layer sign (23).
    #[test]
    fn learning_law_obeys_identity_15() {
        for &activation in &[Activation::Tanh, Activation::Logistic] {
            for &s_c in &[3.0, -0.7, 0.01] {
                let (alpha, delta) = (25.0, 0.05);
                let mut n = Network::new(activation, net().w1().clone(), net().w2().clone());
                n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
                let before = n.forward();
                let predicted_rate =
                    -alpha * smooth_sign(s_c, delta) * (1.0 + n.sum_a_w2_squared());
                let mut errors = Vec::new();
                for &dt in &[1e-3, 1e-4] {
                    let mut m = n.clone();
                    SlidingMode { alpha, delta }.learn(&mut m, s_c, dt);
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
        SlidingMode {
            alpha: 25.0,
            delta: 0.05,
        }
        .learn(&mut n, 1.0, 1e-3);
        assert!(n.forward() < before);
    }

    /// ½ s_c² with s_c = τ + τn(W) at a fixed applied torque τ, for a network with weights
    /// (w1, w2) at the input [0.2, −0.4].
    fn half_sc2(w1: &nalgebra::DMatrix<f64>, w2: &nalgebra::DVector<f64>, tau: f64) -> f64 {
        let mut n = Network::new(Activation::Tanh, w1.clone(), w2.clone());
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        let s_c = tau + n.forward();
        0.5 * s_c * s_c
    }

    /// One step of the gradient law is −η dt ∇(½ s_c²), against a central finite difference in
    /// every weight, hidden and output, bias included.
    #[test]
    fn gradient_law_is_the_gradient_of_half_s_c_squared() {
        let (eta, dt, tau) = (7.0, 1e-3, 1.3);
        let mut n = net();
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        let s_c = tau + n.forward();
        let (w1, w2) = (n.w1().clone(), n.w2().clone());
        let mut m = n.clone();
        Gradient { eta }.learn(&mut m, s_c, dt);
        let h = 1e-6;
        let mut checked = 0;
        for r in 0..w1.nrows() {
            for c in 0..w1.ncols() {
                let (mut up, mut down) = (w1.clone(), w1.clone());
                up[(r, c)] += h;
                down[(r, c)] -= h;
                let fd = (half_sc2(&up, &w2, tau) - half_sc2(&down, &w2, tau)) / (2.0 * h);
                let step = (m.w1()[(r, c)] - w1[(r, c)]) / (eta * dt);
                assert!((step + fd).abs() < 1e-8, "w1[{r},{c}]: {step} vs −{fd}");
                checked += 1;
            }
        }
        for i in 0..w2.len() {
            let (mut up, mut down) = (w2.clone(), w2.clone());
            up[i] += h;
            down[i] -= h;
            let fd = (half_sc2(&w1, &up, tau) - half_sc2(&w1, &down, tau)) / (2.0 * h);
            let step = (m.w2()[i] - w2[i]) / (eta * dt);
            assert!((step + fd).abs() < 1e-8, "w2[{i}]: {step} vs −{fd}");
            checked += 1;
        }
        assert_eq!(checked, 2 * 3 + 3, "every weight, biases included");
    }

    /// With frozen inputs and applied torque, one step lowers ½ s_c², s_c = τ + τn, by
    /// η dt s_c² ‖∂τn/∂W‖² to first order in dt.
    #[test]
    fn one_gradient_step_lowers_the_feedback_error_to_first_order() {
        for &tau in &[1.3, -2.0, 0.02] {
            let eta = 5.0;
            let mut n = net();
            n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
            let tau_n = n.forward();
            let s_c = tau + tau_n;
            let mut grad2: f64 = n.hidden_output().norm_squared();
            for i in 0..n.hidden() {
                let g = n.w2()[i] * n.slopes()[i];
                grad2 += g * g * n.x().norm_squared();
            }
            let mut residuals = Vec::new();
            for &dt in &[1e-3, 1e-4] {
                let mut m = n.clone();
                Gradient { eta }.learn(&mut m, s_c, dt);
                let after = tau + m.forward();
                let drop = 0.5 * s_c * s_c - 0.5 * after * after;
                let predicted = eta * dt * s_c * s_c * grad2;
                assert!(drop > 0.0, "τ = {tau}: ½ s_c² must fall, fell by {drop}");
                residuals.push((drop - predicted).abs() / predicted);
            }
            // First order: the relative residual is O(dt), ~10x smaller for a 10x smaller dt.
            assert!(residuals[1] < residuals[0] / 5.0, "{residuals:?}");
            assert!(residuals[0] < 0.05, "{residuals:?}");
        }
    }
}
