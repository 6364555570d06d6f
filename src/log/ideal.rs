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
