//! Streaming metrics of a run: every "after the transient" figure, the τc elimination
//! windows, the hitting time of s_c = 0, the torque against the ideal inverse-dynamics torque of
//! the reference, the tracking error at the end of the run (definitions in the README,
//! unit-tested below).

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::ideal::{IdealTorque, ModelFit};
use crate::dynamics::{Chain, Dynamics};
use crate::sim::{Observer, SimParams, Step, WriteError};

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

/// What the metrics need to know: their definitions (the config's `[metrics]`) and the arm's
/// per-joint gains. The run's control period and length come from the loop's own
/// [`SimParams`], given to [`Metrics::new`].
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
/// use smfel::sim::{Observer, SimParams, Step};
///
/// let params = MetricsParams {
///     transient_s: 1.0,
///     elim_fraction: 0.1,
///     window_s: 0.1,
///     delta: DVector::from_element(1, 0.05),
///     kd: DVector::from_element(1, 100.0),
/// };
/// let sim = SimParams {
///     dt_s: 1e-3,
///     steps: 2000,
///     max_abs_dq_rad_s: 100.0,
///     lambda: DVector::from_element(1, 10.0),
/// };
/// let mut metrics = Metrics::new(params, 1, &sim, None);
/// let mut input = ControlInput::new(1, 1e-3);
/// let output = ControlOutput::new(1, &[]);
/// let s_p = DVector::zeros(1);
/// for k in 0..2000 {
///     input.t_s = k as f64 * 1e-3;
///     input.q_des[0] = if input.t_s < 1.0 { 0.5 } else { 2e-3 };
///     input.update_errors(); // the arm stays at q = 0: e = q_des
///     let step = Step::unperturbed(k, &input, &output, &s_p);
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
    /// The loop's control period (s), [`SimParams::dt_s`].
    dt_s: f64,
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
    /// Metrics for the run `sim` plans (its control period [`SimParams::dt_s`] and its
    /// [`SimParams::steps`]) of `dof` joints, τc read from channel `tau_c` of the controller's
    /// output (if it has one).
    pub fn new(params: MetricsParams, dof: usize, sim: &SimParams, tau_c: Option<usize>) -> Self {
        let (dt_s, steps) = (sim.dt_s, sim.steps);
        let window_len = ((params.window_s / dt_s).round() as u64).max(1);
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
            dt_s,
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
            Some(i) => Some((i as u64 + 1) as f64 * self.window_len as f64 * self.dt_s),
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
            end_window_from_s: Some(self.end_from as f64 * self.dt_s),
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
mod tests;
