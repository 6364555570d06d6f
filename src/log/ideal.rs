//! τ*, the ideal inverse-dynamics torque of a reference: τ* = M(q_des) q̈_des +
//! C(q_des, q̇_des) q̇_des + G(q_des) − τ_passive(q̇_des) on the analytic model, the torque that
//! makes the model follow the reference exactly. The one place it is computed: the metrics'
//! max |τ*| and std(Δτ*) after the transient, and the default study's torque scale over the
//! whole reference ([`IdealTorque::max_abs_over`]).

use crate::dynamics::{Chain, Dynamics};
use crate::trajectory::Reference;

/// τ* on an analytic model, with its workspace sized once: computing it allocates nothing.
#[derive(Debug, Clone)]
pub struct IdealTorque<D: Dynamics = Chain> {
    model: D,
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
    tau: Vec<f64>,
}

impl<D: Dynamics> IdealTorque<D> {
    /// τ* on `model`.
    pub fn new(model: D) -> Self {
        let n = model.dof();
        IdealTorque {
            model,
            q: vec![0.0; n],
            dq: vec![0.0; n],
            ddq: vec![0.0; n],
            tau: vec![0.0; n],
        }
    }

    /// The number of joints.
    pub fn dof(&self) -> usize {
        self.tau.len()
    }

    /// τ* (N m) of the reference state (q_des, q̇_des, q̈_des), one per joint.
    ///
    /// # Panics
    /// If a slice has another length than [`IdealTorque::dof`].
    pub fn of(&mut self, q_des: &[f64], dq_des: &[f64], ddq_des: &[f64]) -> &[f64] {
        self.model.inverse(q_des, dq_des, ddq_des, &mut self.tau);
        &self.tau
    }

    /// τ* (N m) of `reference` at time `t_s`.
    pub fn at(&mut self, reference: &(impl Reference + ?Sized), t_s: f64) -> &[f64] {
        reference.sample(t_s, &mut self.q, &mut self.dq, &mut self.ddq);
        self.model
            .inverse(&self.q, &self.dq, &self.ddq, &mut self.tau);
        &self.tau
    }

    /// The last τ* computed (N m; zeros before the first).
    pub fn last(&self) -> &[f64] {
        &self.tau
    }

    /// The largest |τ*_j| of `reference` over the control steps t_k = k dt, k < `steps`
    /// (N m, per joint).
    ///
    /// ```
    /// use smfel::log::ideal::IdealTorque;
    /// use smfel::mujoco::Model;
    /// use smfel::trajectory::Reference;
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
    /// let model = Model::from_xml(path)?;
    /// let chain = smfel::dynamics::Chain::from_model(&model)?;
    /// let mut ideal = IdealTorque::new(chain);
    /// // The arm held still at q = 0: τ* is the gravity torque, which the shoulder feels.
    /// struct Still;
    /// impl Reference for Still {
    ///     fn dof(&self) -> usize { 2 }
    ///     fn sample(&self, _t: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
    ///         for v in q.iter_mut().chain(dq.iter_mut()).chain(ddq.iter_mut()) {
    ///             *v = 0.0;
    ///         }
    ///     }
    /// }
    /// let max = ideal.max_abs_over(&Still, 10, 1e-3);
    /// assert!(max[0] > 1.0);
    /// assert_eq!(max[0], ideal.of(&[0.0; 2], &[0.0; 2], &[0.0; 2])[0].abs());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn max_abs_over(
        &mut self,
        reference: &(impl Reference + ?Sized),
        steps: u64,
        dt_s: f64,
    ) -> Vec<f64> {
        let mut max = vec![0.0f64; self.dof()];
        for k in 0..steps {
            let tau = self.at(reference, k as f64 * dt_s);
            for (m, t) in max.iter_mut().zip(tau) {
                *m = m.max(t.abs());
            }
        }
        max
    }
}

/// How well a feedforward predicts τ* over a window, per joint: the standardised mean squared
/// error SMSE = mean((p − τ*)²) / var(τ*) of the predictions p (for feedback-error learning
/// p = −τn, the network's share of τ = τc − τn), and the variance explained 1 − SMSE.
///
/// SMSE is 0 for a perfect prediction and 1 for the constant mean(τ*); a prediction of 0 (PD
/// alone) scores 1 + mean(τ*)²/var(τ*). Streaming (Welford's update for var(τ*), population
/// variance), allocation-free, and [`ModelFit::reset`] starts a new window.
///
/// ```
/// use smfel::log::ideal::ModelFit;
///
/// let mut fit = ModelFit::default();
/// for k in 0..1000 {
///     let tau_star = (2.0 * std::f64::consts::PI * k as f64 / 1000.0).sin(); // one period
///     fit.push(tau_star, 0.9 * tau_star); // a prediction 10 % short
/// }
/// // mean((0.1 τ*)²)/var(τ*) = 0.01 for a τ* of zero mean.
/// assert!((fit.smse().unwrap() - 0.01).abs() < 1e-12);
/// assert!((fit.variance_explained().unwrap() - 0.99).abs() < 1e-12);
/// fit.reset();
/// assert_eq!(fit.smse(), None);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ModelFit {
    n: u64,
    sum_err2: f64,
    mean: f64,
    m2: f64,
}

impl ModelFit {
    /// Adds one step: the target τ* and the prediction (N m).
    #[inline]
    pub fn push(&mut self, tau_ideal: f64, prediction: f64) {
        let err = prediction - tau_ideal;
        self.sum_err2 += err * err;
        self.n += 1;
        let d = tau_ideal - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (tau_ideal - self.mean);
    }

    /// Forgets every step: a new window.
    pub fn reset(&mut self) {
        *self = ModelFit::default();
    }

    /// The number of steps in the window.
    pub fn steps(&self) -> u64 {
        self.n
    }

    /// mean((p − τ*)²) (N² m²); `None` without steps.
    pub fn mse(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum_err2 / self.n as f64)
    }

    /// The population variance of τ* (N² m²); `None` without steps.
    pub fn var_ideal(&self) -> Option<f64> {
        (self.n > 0).then(|| self.m2 / self.n as f64)
    }

    /// SMSE = mean((p − τ*)²) / var(τ*); `None` without steps (infinite or NaN for a constant
    /// τ*).
    pub fn smse(&self) -> Option<f64> {
        Some(self.mse()? / self.var_ideal()?)
    }

    /// 1 − SMSE, the fraction of τ*'s variance the prediction explains.
    pub fn variance_explained(&self) -> Option<f64> {
        self.smse().map(|s| 1.0 - s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_fit_by_closed_form() {
        // τ* = 3 + sin over whole periods: mean 3, var 1/2.
        let n = 4000;
        let series = |k: usize| 3.0 + (2.0 * std::f64::consts::PI * k as f64 / n as f64).sin();
        let mut exact = ModelFit::default();
        let mut zero = ModelFit::default();
        let mut mean_only = ModelFit::default();
        let mut offset = ModelFit::default();
        for k in 0..n {
            let t = series(k);
            exact.push(t, t);
            zero.push(t, 0.0);
            mean_only.push(t, 3.0);
            offset.push(t, t + 0.1);
        }
        assert_eq!(exact.smse(), Some(0.0));
        assert_eq!(exact.variance_explained(), Some(1.0));
        assert!((exact.var_ideal().unwrap() - 0.5).abs() < 1e-12);
        // τn = 0 (PD alone): mean(τ*²)/var = (9 + 1/2)/(1/2) = 19; 1 when τ* has zero mean.
        assert!((zero.smse().unwrap() - 19.0).abs() < 1e-9);
        assert!((mean_only.smse().unwrap() - 1.0).abs() < 1e-12);
        assert!((offset.smse().unwrap() - 0.02).abs() < 1e-12);
        let mut centred = ModelFit::default();
        for k in 0..n {
            centred.push(series(k) - 3.0, 0.0);
        }
        assert!((centred.smse().unwrap() - 1.0).abs() < 1e-12);
        // A reset starts a new window.
        offset.reset();
        assert_eq!((offset.steps(), offset.smse()), (0, None));
        offset.push(1.0, 1.0);
        offset.push(3.0, 2.0);
        // mse = 1/2, var = 1.
        assert_eq!(offset.smse(), Some(0.5));
    }
}
