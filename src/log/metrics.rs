//! Streaming metrics of a run: every "after the transient" figure, the τc elimination
//! windows, the hitting time of s_c = 0, the torque against the ideal inverse-dynamics torque of
//! the reference, the tracking error at the end of the run (definitions in the README,
//! unit-tested below).

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::ideal::{IdealTorque, ModelFit};
use crate::dynamics::{Chain, Dynamics};
use crate::sim::{Observer, Step, WriteError};

/// One joint's part of a step, as the metrics read it.
#[derive(Debug, Clone, Copy)]
struct JointSample {
    e: f64,
    tau_c: f64,
    tau: f64,
    s_p: f64,
}

/// Per-joint metrics of a run (see the README for the definitions).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointMetrics {
    /// RMS of e for t ≥ transient_s (rad).
    #[serde(default, with = "crate::nonfinite::option")]
    pub rms_e_after_rad: Option<f64>,
    /// max |e| for t ≥ transient_s (rad).
    #[serde(default, with = "crate::nonfinite::option")]
    pub max_abs_e_after_rad: Option<f64>,
    /// RMS(τc) / RMS(τ) for t ≥ transient_s.
    #[serde(default, with = "crate::nonfinite::option")]
    pub tau_c_share_after: Option<f64>,
    /// RMS(τ) for t ≥ transient_s (N m).
    #[serde(default, with = "crate::nonfinite::option")]
    pub rms_tau_after_nm: Option<f64>,
    /// max |τc| for t ≥ transient_s (N m): the largest residual spike of the PD torque.
    #[serde(default, with = "crate::nonfinite::option")]
    pub max_abs_tau_c_after_nm: Option<f64>,
    /// The elimination threshold elim_fraction · RMS(τ for t ≥ transient_s) (N m); over the
    /// whole run when the run ends before transient_s.
    #[serde(with = "crate::nonfinite::number")]
    pub elimination_threshold_nm: f64,
    /// Start of the first window of `metrics.window_s` from which the RMS of τc in every
    /// window up to the end of the run stays at or below the threshold (s); null if the last
    /// window is above it.
    #[serde(default, with = "crate::nonfinite::option")]
    pub tau_c_eliminated_from_s: Option<f64>,
    /// When the reaching phase starts: the first step with |s_c| > δ (s).
    #[serde(default, with = "crate::nonfinite::option")]
    pub reaching_start_s: Option<f64>,
    /// s_c = τc at the reaching start (N m).
    #[serde(default, with = "crate::nonfinite::option")]
    pub s_c_at_reaching_start_nm: Option<f64>,
    /// Hitting time of s_c = 0: time from the reaching start to the first step at which s_c
    /// has changed sign (s).
    #[serde(default, with = "crate::nonfinite::option")]
    pub hitting_time_s: Option<f64>,
    /// RMS of s_p for t < transient_s (rad/s).
    #[serde(default, with = "crate::nonfinite::option")]
    pub rms_s_p_before: Option<f64>,
    /// RMS of s_p for t ≥ transient_s (rad/s).
    #[serde(default, with = "crate::nonfinite::option")]
    pub rms_s_p_after: Option<f64>,
    /// max |s_c − kD s_p| over the run, how well (20) holds in the log (N m).
    #[serde(default, with = "crate::nonfinite::option")]
    pub max_abs_s_c_minus_kd_s_p_nm: Option<f64>,
    /// max |τ| for t ≥ transient_s (N m).
    #[serde(default, with = "crate::nonfinite::option")]
    pub max_abs_tau_after_nm: Option<f64>,
    /// max |τ*| for t ≥ transient_s (N m), τ* = M(q_des) q̈_des + C(q_des, q̇_des) q̇_des +
    /// G(q_des) − τ_passive(q̇_des), the ideal inverse-dynamics torque of the reference on the
    /// analytic model; null when the analytic model refused the arm.
    #[serde(default, with = "crate::nonfinite::option")]
    pub max_abs_tau_ideal_nm: Option<f64>,
    /// Smoothness of τ: the (population) standard deviation of Δτ_k = τ_k − τ_(k−1) over the
    /// consecutive steps with t ≥ transient_s (N m); null with fewer than two such steps.
    #[serde(default, with = "crate::nonfinite::option")]
    pub std_dtau_after_nm: Option<f64>,
    /// The same for τ* (N m).
    #[serde(default, with = "crate::nonfinite::option")]
    pub std_dtau_ideal_nm: Option<f64>,
    /// Start of the end window: the last 10 % of the planned run, at least one
    /// `metrics.window_s` (s).
    #[serde(default, with = "crate::nonfinite::option")]
    pub end_window_from_s: Option<f64>,
    /// RMS of e over the end window (rad); null when the run ended before it.
    #[serde(default, with = "crate::nonfinite::option")]
    pub rms_e_end_rad: Option<f64>,
    /// ‖W1‖_F of the joint's network at 75 % of the planned run (before the update of step
    /// ⌊3·steps/4⌋); null for controllers without weights and runs shorter than
    /// 2 × transient_s.
    #[serde(default, with = "crate::nonfinite::option")]
    pub w1_norm_at_75pct: Option<f64>,
    /// ‖W1‖_F at the end of the run.
    #[serde(default, with = "crate::nonfinite::option")]
    pub w1_norm_at_end: Option<f64>,
    /// ‖w2‖ (output bias included) at 75 % of the run.
    #[serde(default, with = "crate::nonfinite::option")]
    pub w2_norm_at_75pct: Option<f64>,
    /// ‖w2‖ at the end of the run.
    #[serde(default, with = "crate::nonfinite::option")]
    pub w2_norm_at_end: Option<f64>,
    /// Relative growth of ‖W1‖_F over the last quarter: (end − at 75 %) / at 75 %.
    #[serde(default, with = "crate::nonfinite::option")]
    pub w1_norm_growth_last_quarter: Option<f64>,
    /// Relative growth of ‖w2‖ over the last quarter.
    #[serde(default, with = "crate::nonfinite::option")]
    pub w2_norm_growth_last_quarter: Option<f64>,
    /// How well the controller's feedforward −τn (τ = τc − τn; 0 for a controller without a
    /// τn channel) predicts τ* for t ≥ transient_s: SMSE = mean((−τn − τ*)²) / var(τ*)
    /// ([`super::ideal::ModelFit`]); null when the analytic model refused the arm.
    #[serde(default, with = "crate::nonfinite::option")]
    pub model_smse_after: Option<f64>,
    /// 1 − `model_smse_after`: the fraction of τ*'s variance −τn explains.
    #[serde(default, with = "crate::nonfinite::option")]
    pub model_variance_explained_after: Option<f64>,
}

impl JointMetrics {
    /// Records the weight norms (‖W1‖_F, ‖w2‖) at 75 % of the run and at its end, and their
    /// relative growth over the last quarter.
    pub fn set_weight_norms(&mut self, at_75pct: (f64, f64), at_end: (f64, f64)) {
        let growth = |a: f64, b: f64| (b - a) / a;
        self.w1_norm_at_75pct = Some(at_75pct.0);
        self.w2_norm_at_75pct = Some(at_75pct.1);
        self.w1_norm_at_end = Some(at_end.0);
        self.w2_norm_at_end = Some(at_end.1);
        self.w1_norm_growth_last_quarter = Some(growth(at_75pct.0, at_end.0));
        self.w2_norm_growth_last_quarter = Some(growth(at_75pct.1, at_end.1));
    }
}

/// Streaming mean and variance (Welford's update), allocation-free.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Moments {
    fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Population standard deviation; `None` without samples.
    fn std(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.m2 / self.n as f64).sqrt())
    }
}

/// Max |x| and the moments of Δx over consecutive samples of one signal.
#[derive(Debug, Clone, Copy, Default)]
struct Increments {
    max_abs: f64,
    prev: Option<f64>,
    diff: Moments,
}

impl Increments {
    fn push(&mut self, x: f64) {
        self.max_abs = self.max_abs.max(x.abs());
        if let Some(p) = self.prev {
            self.diff.push(x - p);
        }
        self.prev = Some(x);
    }
}

#[derive(Debug, Clone, Default)]
struct JointAcc {
    n_after: u64,
    sum_e2_after: f64,
    max_e_after: f64,
    sum_tc2_after: f64,
    max_tc_after: f64,
    sum_t2_after: f64,
    sum_sp2_after: f64,
    n_before: u64,
    sum_sp2_before: f64,
    n_all: u64,
    sum_t2_all: f64,
    /// RMS of τc per completed window.
    window_rms: Vec<f64>,
    window_sum: f64,
    reach: Option<(f64, f64)>,
    hit: Option<f64>,
    max_identity: f64,
    /// τ after the transient.
    tau_after: Increments,
    /// τ* after the transient.
    ideal_after: Increments,
    n_end: u64,
    sum_e2_end: f64,
    /// −τn against τ* after the transient.
    model: ModelFit,
}

/// What the metrics need to know: their definitions (the config's `[metrics]`) and the run's.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsParams {
    /// Start of "after the transient" (s).
    pub transient_s: f64,
    /// τc counts as eliminated in a window whose RMS(τc) ≤ elim_fraction · RMS(τ after the
    /// transient).
    pub elim_fraction: f64,
    /// Length of those windows (s).
    pub window_s: f64,
    /// Boundary layer δ per joint (N m): the reaching phase starts at the first |s_c| > δ.
    pub delta: DVector<f64>,
    /// kD per joint, for the log's check of (20).
    pub kd: DVector<f64>,
    /// The control period (s), [`crate::sim::SimParams::dt_s`].
    pub dt_s: f64,
}

/// Streaming metrics over a run's steps; memory is one number per window and joint, reserved
/// up front, so observing allocates nothing (for runs of up to a million windows).
///
/// Metrics that need τc (its share, its elimination, the hitting time, identity (20)) are
/// computed from the controller's `tau_c` channel, and are `None` for a controller without one.
///
/// # Example
///
/// Two seconds of one joint whose true error is 0.5 rad before the 1 s transient and 2 mrad
/// after it, fed by hand (in a run, [`crate::sim::run`] shows each step):
///
/// ```
/// use smfel::control::{ControlInput, ControlOutput};
/// use smfel::log::{Metrics, MetricsParams};
/// use smfel::nalgebra::DVector;
/// use smfel::sim::{Observer, Step};
///
/// let params = MetricsParams {
///     transient_s: 1.0,
///     elim_fraction: 0.1,
///     window_s: 0.1,
///     delta: DVector::from_element(1, 0.05),
///     kd: DVector::from_element(1, 100.0),
///     dt_s: 1e-3,
/// };
/// let mut metrics = Metrics::new(params, 1, 2000, None);
/// let mut input = ControlInput::new(1, 1e-3);
/// let output = ControlOutput::new(1, &[]);
/// let s_p = DVector::zeros(1);
/// for k in 0..2000 {
///     input.t_s = k as f64 * 1e-3;
///     input.q_des[0] = if input.t_s < 1.0 { 0.5 } else { 2e-3 };
///     input.update_errors(); // the arm stays at q = 0: e = q_des
///     let step = Step {
///         k,
///         input: &input,
///         output: &output,
///         applied: output.tau.as_slice(),
///         s_p: &s_p,
///         q_true: input.q.as_slice(),
///         dq_true: input.dq.as_slice(),
///     };
///     metrics.observe(&step)?;
/// }
/// let m = &metrics.finish()[0];
/// assert!((m.rms_e_after_rad.unwrap() - 2e-3).abs() < 1e-15);
/// assert_eq!(m.max_abs_e_after_rad, Some(2e-3));
/// assert_eq!(m.tau_c_share_after, None, "no τc channel");
/// # Ok::<(), smfel::sim::WriteError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Metrics {
    joints: Vec<JointAcc>,
    params: MetricsParams,
    tau_c: Option<usize>,
    window_len: u64,
    rows: u64,
    /// First step of the end window.
    end_from: u64,
    ideal: Option<IdealTorque>,
    /// The controller's τn channel, looked up at the first step.
    tau_n: Option<Option<usize>>,
}

impl Metrics {
    /// Metrics for a run of `steps` control steps of `dof` joints, τc read from channel
    /// `tau_c` of the controller's output (if it has one).
    pub fn new(params: MetricsParams, dof: usize, steps: u64, tau_c: Option<usize>) -> Self {
        let window_len = ((params.window_s / params.dt_s).round() as u64).max(1);
        // Each joint reserves its own windows (a clone would drop the reserved capacity), up
        // to a million; beyond that (runs of days) the vector grows, rarely and amortized.
        let windows = (steps.div_ceil(window_len) as usize + 1).min(1 << 20);
        let joint = || JointAcc {
            window_rms: Vec::with_capacity(windows),
            ..JointAcc::default()
        };
        // The end window: the last 10 % of the planned steps, at least one window, at most all.
        let end_len = steps.div_ceil(10).max(window_len).min(steps);
        Metrics {
            joints: (0..dof).map(|_| joint()).collect(),
            params,
            tau_c,
            window_len,
            rows: 0,
            end_from: steps - end_len,
            ideal: None,
            tau_n: None,
        }
    }

    /// The same metrics, also comparing τ with the ideal inverse-dynamics torque of the
    /// reference, τ* = `model.inverse(q_des, q̇_des, q̈_des)` (the torque that makes the model
    /// follow the reference exactly), computed at every step in a workspace sized here.
    ///
    /// # Panics
    /// If `model` has another number of joints than these metrics.
    pub fn with_ideal_torque(mut self, model: Chain) -> Self {
        let dof = self.joints.len();
        assert_eq!(model.dof(), dof, "Metrics::with_ideal_torque: joint count");
        self.ideal = Some(IdealTorque::new(model));
        self
    }

    /// Joint `j`'s −τn against τ* after the transient, so far.
    pub fn model_fit(&self, j: usize) -> &ModelFit {
        &self.joints[j].model
    }

    /// The definitions these metrics use.
    pub fn params(&self) -> &MetricsParams {
        &self.params
    }

    /// The metrics of the steps seen so far, per joint.
    pub fn finish(&self) -> Vec<JointMetrics> {
        (0..self.joints.len())
            .map(|j| self.joint_metrics(j))
            .collect()
    }

    fn joint_metrics(&self, j: usize) -> JointMetrics {
        let a = &self.joints[j];
        let after = a.n_after > 0;
        let rms = |sum: f64, n: u64| (sum / n as f64).sqrt();
        let rms_tau_after = after.then(|| rms(a.sum_t2_after, a.n_after));
        let tau_scale = rms_tau_after.unwrap_or_else(|| rms(a.sum_t2_all, a.n_all.max(1)));
        let threshold = self.params.elim_fraction * tau_scale;
        let has_tc = self.tau_c.is_some();
        let mut windows = a.window_rms.clone();
        let partial = self.rows % self.window_len;
        if partial != 0 {
            windows.push(rms(a.window_sum, partial));
        }
        // A NaN (from a diverged last row) counts as not eliminated.
        let eliminated_from = match windows
            .iter()
            .rposition(|&m| m > threshold || m.is_nan() || threshold.is_nan())
        {
            _ if windows.is_empty() => None,
            None => Some(0.0),
            Some(i) if i + 1 == windows.len() => None,
            Some(i) => Some((i as u64 + 1) as f64 * self.window_len as f64 * self.params.dt_s),
        };
        JointMetrics {
            rms_e_after_rad: after.then(|| rms(a.sum_e2_after, a.n_after)),
            max_abs_e_after_rad: after.then_some(a.max_e_after),
            tau_c_share_after: (after && has_tc).then(|| (a.sum_tc2_after / a.sum_t2_after).sqrt()),
            rms_tau_after_nm: rms_tau_after,
            max_abs_tau_c_after_nm: (after && has_tc).then_some(a.max_tc_after),
            elimination_threshold_nm: threshold,
            tau_c_eliminated_from_s: eliminated_from.filter(|_| has_tc),
            reaching_start_s: a.reach.map(|r| r.0),
            s_c_at_reaching_start_nm: a.reach.map(|r| r.1),
            hitting_time_s: a.hit,
            rms_s_p_before: (a.n_before > 0).then(|| rms(a.sum_sp2_before, a.n_before)),
            rms_s_p_after: after.then(|| rms(a.sum_sp2_after, a.n_after)),
            max_abs_s_c_minus_kd_s_p_nm: has_tc.then_some(a.max_identity),
            max_abs_tau_after_nm: after.then_some(a.tau_after.max_abs),
            max_abs_tau_ideal_nm: (after && self.ideal.is_some()).then_some(a.ideal_after.max_abs),
            std_dtau_after_nm: a.tau_after.diff.std(),
            std_dtau_ideal_nm: a.ideal_after.diff.std(),
            end_window_from_s: Some(self.end_from as f64 * self.params.dt_s),
            rms_e_end_rad: (a.n_end > 0).then(|| rms(a.sum_e2_end, a.n_end)),
            model_smse_after: a.model.smse(),
            model_variance_explained_after: a.model.variance_explained(),
            ..JointMetrics::default()
        }
    }
}

impl Observer for Metrics {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        let t = step.input.t_s;
        let after = t >= self.params.transient_s - 1e-12;
        let window_end = (self.rows + 1).is_multiple_of(self.window_len);
        let tau_c = self.tau_c.map(|k| step.output.channel(k));
        let end = step.k >= self.end_from;
        let tau_n = self
            .tau_n
            .get_or_insert_with(|| step.output.channel_index("tau_n"))
            .map(|k| step.output.channel(k));
        if let (Some(ideal), true) = (self.ideal.as_mut(), after) {
            let i = step.input;
            ideal.of(
                i.q_des.as_slice(),
                i.dq_des.as_slice(),
                i.ddq_des.as_slice(),
            );
        }
        for j in 0..self.joints.len() {
            let s = JointSample {
                // The true tracking error q_des − q (the measured one without sensor noise).
                e: step.e_true(j),
                tau_c: tau_c.map_or(0.0, |c| c[j]),
                tau: step.applied[j],
                s_p: step.s_p[j],
            };
            let a = &mut self.joints[j];
            a.n_all += 1;
            a.sum_t2_all += s.tau * s.tau;
            let sp2 = s.s_p * s.s_p;
            if after {
                a.n_after += 1;
                a.sum_e2_after += s.e * s.e;
                a.max_e_after = a.max_e_after.max(s.e.abs());
                a.sum_tc2_after += s.tau_c * s.tau_c;
                a.max_tc_after = a.max_tc_after.max(s.tau_c.abs());
                a.sum_t2_after += s.tau * s.tau;
                a.sum_sp2_after += sp2;
                a.tau_after.push(s.tau);
                if let Some(ideal) = &self.ideal {
                    a.ideal_after.push(ideal.last()[j]);
                    a.model.push(ideal.last()[j], -tau_n.map_or(0.0, |c| c[j]));
                }
            } else {
                a.n_before += 1;
                a.sum_sp2_before += sp2;
            }
            if end {
                a.n_end += 1;
                a.sum_e2_end += s.e * s.e;
            }
            a.window_sum += s.tau_c * s.tau_c;
            if window_end {
                a.window_rms
                    .push((a.window_sum / self.window_len as f64).sqrt());
                a.window_sum = 0.0;
            }
            if tau_c.is_some() {
                let s_c = s.tau_c;
                match (a.reach, a.hit) {
                    (None, _) if s_c.abs() > self.params.delta[j] => a.reach = Some((t, s_c)),
                    (Some((t0, s0)), None) if s_c * s0 <= 0.0 => a.hit = Some(t - t0),
                    _ => {}
                }
                let identity = (s_c - self.params.kd[j] * s.s_p).abs();
                a.max_identity = a.max_identity.max(identity);
            }
        }
        self.rows += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::control::{ControlInput, ControlOutput, FEL_CHANNELS};

    /// Joint 1's (t, e, τc, τ) as one step of a two-joint run; joint 2 is quiet.
    type Row = (f64, f64, f64, f64);

    fn row(t: f64, e: f64, tau_c: f64, tau: f64) -> Row {
        (t, e, tau_c, tau)
    }

    fn params() -> MetricsParams {
        MetricsParams {
            transient_s: 1.0,
            elim_fraction: 0.1,
            window_s: 0.1,
            delta: DVector::from_element(2, 0.05),
            kd: DVector::from_element(2, 100.0),
            dt_s: 1e-3,
        }
    }

    fn metrics_with(
        rows: impl Iterator<Item = Row>,
        steps: u64,
        tau_c: Option<usize>,
    ) -> Vec<JointMetrics> {
        let mut m = Metrics::new(params(), 2, steps, tau_c);
        let mut input = ControlInput::new(2, 1e-3);
        let mut out = ControlOutput::new(2, FEL_CHANNELS);
        for (k, (t, e, tc, tau)) in rows.enumerate() {
            input.t_s = t;
            // q = 0: the true error q_des − q is e, as the controller saw it.
            input.q_des[0] = e;
            input.e[0] = e;
            out.channel_mut(0)[0] = tc;
            out.channel_mut(1)[0] = tc - tau;
            out.tau[0] = tau;
            out.tau[1] = 1.0;
            let s_p = DVector::from_row_slice(&[tc / 100.0, 0.0]);
            let step = Step {
                k: k as u64,
                input: &input,
                output: &out,
                applied: out.tau.as_slice(),
                s_p: &s_p,
                q_true: input.q.as_slice(),
                dq_true: input.dq.as_slice(),
            };
            m.observe(&step).unwrap();
        }
        m.finish()
    }

    fn metrics_of(rows: impl Iterator<Item = Row>, steps: u64) -> Vec<JointMetrics> {
        metrics_with(rows, steps, Some(0))
    }

    #[test]
    fn elimination_hitting_time_and_rms_by_hand() {
        // 2 s at 1 ms: τc = +20 N m for 0.3 s, then −20 until 0.5 s, then 0.5 N m; τ = 50 N m.
        let rows = (0..2000).map(|k| {
            let t = k as f64 * 1e-3;
            let tau_c = if t < 0.3 {
                20.0
            } else if t < 0.5 {
                -20.0
            } else {
                0.5
            };
            row(t, if t >= 1.0 { 2e-3 } else { 0.1 }, tau_c, 50.0)
        });
        let m = &metrics_of(rows, 2000)[0];
        assert!((m.rms_e_after_rad.unwrap() - 2e-3).abs() < 1e-15);
        assert!((m.tau_c_share_after.unwrap() - 0.01).abs() < 1e-12);
        assert!((m.elimination_threshold_nm - 5.0).abs() < 1e-12);
        assert!((m.tau_c_eliminated_from_s.unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(m.reaching_start_s, Some(0.0));
        assert_eq!(m.s_c_at_reaching_start_nm, Some(20.0));
        assert!((m.hitting_time_s.unwrap() - 0.3).abs() < 1e-12);
        assert!(m.max_abs_s_c_minus_kd_s_p_nm.unwrap() < 1e-12);
        assert_eq!(m.max_abs_tau_c_after_nm, Some(0.5));
    }

    #[test]
    fn a_late_burst_means_not_eliminated() {
        let rows = (0..2000).map(|k| {
            let t = k as f64 * 1e-3;
            row(t, 0.0, if t > 1.95 { 30.0 } else { 0.0 }, 50.0)
        });
        let m = &metrics_of(rows, 2000)[0];
        assert_eq!(m.tau_c_eliminated_from_s, None);
        // One burst in the middle: eliminated from the end of its window.
        let rows = (0..2000).map(|k| {
            let t = k as f64 * 1e-3;
            row(
                t,
                0.0,
                if (1.2..1.25).contains(&t) { 30.0 } else { 0.0 },
                50.0,
            )
        });
        let m = &metrics_of(rows, 2000)[0];
        assert!((m.tau_c_eliminated_from_s.unwrap() - 1.3).abs() < 1e-12);
    }

    #[test]
    fn short_runs_have_no_after_transient_metrics() {
        let rows = (0..100).map(|k| row(k as f64 * 1e-3, 0.0, 1.0, 2.0));
        let m = metrics_of(rows, 100);
        assert_eq!(m[0].rms_e_after_rad, None);
        assert_eq!(m[0].tau_c_share_after, None);
    }

    #[test]
    fn torque_bound_and_smoothness_by_hand() {
        // 2 s at 1 ms, transient 1 s: τ = 50 + 3 (−1)^k. After the transient (k = 1000..=2000,
        // 1001 steps) Δτ alternates −6, +6, ..., 1000 increments of mean 0: std(Δτ) = 6 N m,
        // and max |τ| = 53 N m. Before the transient τ = 500 N m, which neither figure sees.
        let rows = (0..2001).map(|k| {
            let t = k as f64 * 1e-3;
            let alt = if k % 2 == 0 { 3.0 } else { -3.0 };
            row(t, 0.0, 0.0, if t >= 1.0 { 50.0 + alt } else { 500.0 })
        });
        let m = &metrics_of(rows, 2001)[0];
        assert_eq!(m.max_abs_tau_after_nm, Some(53.0));
        assert!((m.std_dtau_after_nm.unwrap() - 6.0).abs() < 1e-12, "{m:?}");
        // Without an analytic model there is no τ*.
        assert_eq!(m.max_abs_tau_ideal_nm, None);
        assert_eq!(m.std_dtau_ideal_nm, None);
        // An uneven ramp: τ = 0, 1, 3, 6 after the transient, Δτ = 1, 2, 3: mean 2, population
        // variance ((−1)² + 0² + 1²) / 3 = 2/3.
        let rows = [0.0, 1.0, 3.0, 6.0]
            .into_iter()
            .enumerate()
            .map(|(k, tau)| row(1.0 + k as f64 * 1e-3, 0.0, 0.0, tau));
        let m = &metrics_of(rows, 4)[0];
        assert!((m.std_dtau_after_nm.unwrap() - (2.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(m.max_abs_tau_after_nm, Some(6.0));
        // One step after the transient has no increment.
        let m = &metrics_of(std::iter::once(row(1.0, 0.0, 0.0, 2.0)), 1)[0];
        assert_eq!(m.std_dtau_after_nm, None);
        assert_eq!(m.max_abs_tau_after_nm, Some(2.0));
    }

    #[test]
    fn the_end_window_is_the_last_tenth_and_at_least_one_window() {
        // 2000 planned steps: the last 10 % is 200 steps (≥ one 100-step window), from 1.8 s.
        let rows = (0..2000).map(|k| {
            let t = k as f64 * 1e-3;
            row(t, if k >= 1800 { 2e-3 } else { 0.05 }, 0.0, 1.0)
        });
        let m = &metrics_of(rows, 2000)[0];
        assert!((m.end_window_from_s.unwrap() - 1.8).abs() < 1e-12);
        assert!((m.rms_e_end_rad.unwrap() - 2e-3).abs() < 1e-15);
        // 500 steps: 10 % is 50 steps, less than a window, so the window is 100 steps.
        let rows =
            (0..500).map(|k| row(k as f64 * 1e-3, if k >= 400 { 1e-3 } else { 1.0 }, 0.0, 1.0));
        let m = &metrics_of(rows, 500)[0];
        assert!((m.end_window_from_s.unwrap() - 0.4).abs() < 1e-12);
        assert!((m.rms_e_end_rad.unwrap() - 1e-3).abs() < 1e-15);
        // 50 steps, shorter than a window: the whole run.
        let m = &metrics_of((0..50).map(|k| row(k as f64 * 1e-3, 0.5, 0.0, 1.0)), 50)[0];
        assert_eq!(m.end_window_from_s, Some(0.0));
        assert!((m.rms_e_end_rad.unwrap() - 0.5).abs() < 1e-15);
        // A run that stops before its end window has no end figure.
        let m = &metrics_of((0..1000).map(|k| row(k as f64 * 1e-3, 0.5, 0.0, 1.0)), 2000)[0];
        assert_eq!(m.rms_e_end_rad, None);
    }

    #[test]
    fn weight_growth_by_hand() {
        let mut m = JointMetrics::default();
        m.set_weight_norms((10.0, 2.0), (10.4, 1.0));
        assert!((m.w1_norm_growth_last_quarter.unwrap() - 0.04).abs() < 1e-15);
        assert_eq!(m.w2_norm_growth_last_quarter, Some(-0.5));
        assert_eq!(
            (m.w1_norm_at_75pct, m.w2_norm_at_end),
            (Some(10.0), Some(1.0))
        );
    }

    #[test]
    fn ideal_torque_of_the_reference_is_the_two_link_closed_form() {
        use crate::dynamics::ArmParams;
        use crate::mujoco::Model;
        use nalgebra::Vector2;

        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
        let model = Model::from_xml(path).unwrap();
        let arm = ArmParams::from_model(&model).unwrap();
        let chain = Chain::from_model(&model).unwrap();
        // Hand states of the reference (q_des, q̇_des, q̈_des), both after the transient.
        let states = [
            ([0.3, -0.7], [1.1, -0.4], [2.0, 3.0]),
            ([-1.2, 2.1], [-0.5, 0.9], [-4.0, 1.5]),
            ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
        ];
        let ideal: Vec<Vector2<f64>> = states
            .iter()
            .map(|(q, dq, ddq)| {
                arm.inverse(
                    &Vector2::from(*q),
                    &Vector2::from(*dq),
                    &Vector2::from(*ddq),
                )
            })
            .collect();
        let mut m = Metrics::new(params(), 2, 3, Some(0)).with_ideal_torque(chain);
        let mut input = ControlInput::new(2, 1e-3);
        let out = ControlOutput::new(2, FEL_CHANNELS);
        let s_p = DVector::zeros(2);
        for (k, (q, dq, ddq)) in states.iter().enumerate() {
            input.t_s = 1.0 + k as f64 * 1e-3;
            input.q_des.copy_from_slice(q);
            input.dq_des.copy_from_slice(dq);
            input.ddq_des.copy_from_slice(ddq);
            let step = Step {
                k: k as u64,
                input: &input,
                output: &out,
                applied: out.tau.as_slice(),
                s_p: &s_p,
                q_true: input.q.as_slice(),
                dq_true: input.dq.as_slice(),
            };
            m.observe(&step).unwrap();
        }
        let m = m.finish();
        for j in 0..2 {
            // max |τ*| and the spread of its two increments, from the closed form.
            let max = ideal.iter().map(|t| t[j].abs()).fold(0.0, f64::max);
            let (d1, d2) = (ideal[1][j] - ideal[0][j], ideal[2][j] - ideal[1][j]);
            let std = (d1 - d2).abs() / 2.0;
            let got_max = m[j].max_abs_tau_ideal_nm.unwrap();
            let got_std = m[j].std_dtau_ideal_nm.unwrap();
            assert!(
                (got_max - max).abs() < 1e-10 * max,
                "joint {j}: {got_max} vs {max}"
            );
            assert!(
                (got_std - std).abs() < 1e-10 * std,
                "joint {j}: {got_std} vs {std}"
            );
        }
        // At rest τ* is the gravity torque, which the shoulder feels.
        assert!(ideal[2][0].abs() > 1.0, "{ideal:?}");
    }

    #[test]
    fn without_a_tau_c_channel_the_tau_c_metrics_do_not_exist() {
        let rows = (0..2000).map(|k| row(k as f64 * 1e-3, 1e-3, 5.0, 50.0));
        let m = &metrics_with(rows, 2000, None)[0];
        assert!((m.rms_e_after_rad.unwrap() - 1e-3).abs() < 1e-15);
        assert_eq!(m.tau_c_share_after, None);
        assert_eq!(m.tau_c_eliminated_from_s, None);
        assert_eq!(m.hitting_time_s, None);
        assert_eq!(m.max_abs_s_c_minus_kd_s_p_nm, None);
    }
}
