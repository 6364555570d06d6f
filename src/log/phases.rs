//! Per-phase metrics of a run with `[[phases]]`: per phase and joint, after that phase's own
//! first `metrics.transient_s`, the RMS and max |e| (true error), max |τ| (applied), the τc
//! share RMS(τc)/RMS(τ), and how well −τn predicts τ* ([`ModelFit`]: SMSE and variance
//! explained); optionally the RMS e over a window at a phase's end
//! ([`PhaseMetrics::with_end_windows`]). Streaming, sized once, allocation-free per step.

use serde::{Deserialize, Serialize};

use super::ideal::{IdealTorque, ModelFit};
use super::window::Window;
use crate::dynamics::Chain;
use crate::sim::{Observer, Step, WriteError};

/// One joint's metrics over one phase (after its transient); `None` where the phase has no
/// step after its transient (or, for the τc share and the fit, no τc / τn / τ*).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PhaseJoint {
    /// RMS of the true tracking error e (rad).
    pub rms_e_rad: Option<f64>,
    /// max |e| (rad).
    pub max_abs_e_rad: Option<f64>,
    /// max |τ| applied (N m).
    pub max_abs_tau_nm: Option<f64>,
    /// RMS(τc)/RMS(τ).
    pub tau_c_share: Option<f64>,
    /// SMSE of −τn against τ* (τ = τc − τn; PD alone scores 1 + mean(τ*)²/var(τ*)).
    pub model_smse: Option<f64>,
    /// 1 − SMSE.
    pub model_variance_explained: Option<f64>,
    /// RMS of e over the phase's end window (rad), for the phases given one
    /// ([`PhaseMetrics::with_end_windows`]); absent (not `null`) for the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_rms_e_rad: Option<f64>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    window: Window,
    end: Window,
    max_e: f64,
    max_tau: f64,
    fit: ModelFit,
}

/// The observer: phase i runs from control step `starts[i]` to the next start.
#[derive(Debug, Clone)]
pub struct PhaseMetrics {
    starts: Vec<u64>,
    /// Measured from t ≥ start_s + transient_s of each phase.
    from_s: Vec<f64>,
    /// Per phase, the first control step of its end window (`u64::MAX`: none).
    end_from: Vec<u64>,
    acc: Vec<Vec<Acc>>,
    current: usize,
    ideal: Option<IdealTorque>,
    tau_c: Option<usize>,
    tau_n: Option<usize>,
}

impl PhaseMetrics {
    /// Metrics of the phases starting at control steps `starts` (the first 0, increasing) of a
    /// run with control period `dt_s`, each measured after its own first `transient_s`, for
    /// `dof` joints; `tau_c`, `tau_n` are the channels' indices in the controller's output.
    ///
    /// # Panics
    /// If `starts` is empty.
    pub fn new(
        starts: Vec<u64>,
        dt_s: f64,
        transient_s: f64,
        dof: usize,
        tau_c: Option<usize>,
        tau_n: Option<usize>,
    ) -> Self {
        assert!(!starts.is_empty(), "PhaseMetrics: at least one phase");
        let from_s = starts
            .iter()
            .map(|&k| k as f64 * dt_s + transient_s - 1e-12)
            .collect();
        PhaseMetrics {
            acc: vec![vec![Acc::default(); dof]; starts.len()],
            end_from: vec![u64::MAX; starts.len()],
            starts,
            from_s,
            current: 0,
            ideal: None,
            tau_c,
            tau_n,
        }
    }

    /// The same metrics, also scoring −τn against τ* on `model`.
    pub fn with_ideal_torque(mut self, model: Chain) -> Self {
        self.ideal = Some(IdealTorque::new(model));
        self
    }

    /// The same metrics, also the RMS e of phase i over its control steps from
    /// `end_from[i]` to its end (`None`: no end window); an end window starts no earlier than
    /// its phase's transient ends.
    ///
    /// # Panics
    /// If `end_from` does not have one entry per phase.
    pub fn with_end_windows(mut self, end_from: &[Option<u64>]) -> Self {
        assert_eq!(
            end_from.len(),
            self.starts.len(),
            "one end window per phase"
        );
        self.end_from = end_from.iter().map(|k| k.unwrap_or(u64::MAX)).collect();
        self
    }

    /// The metrics, per phase then per joint.
    pub fn finish(&self) -> Vec<Vec<PhaseJoint>> {
        self.acc
            .iter()
            .map(|joints| {
                joints
                    .iter()
                    .map(|a| {
                        let some = a.window.n() > 0;
                        PhaseJoint {
                            rms_e_rad: a.window.rms_e(),
                            max_abs_e_rad: some.then_some(a.max_e),
                            max_abs_tau_nm: some.then_some(a.max_tau),
                            tau_c_share: self.tau_c.and(a.window.tau_c_share()),
                            model_smse: a.fit.smse(),
                            model_variance_explained: a.fit.variance_explained(),
                            end_rms_e_rad: a.end.rms_e(),
                        }
                    })
                    .collect()
            })
            .collect()
    }
}

impl Observer for PhaseMetrics {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        while self.current + 1 < self.starts.len() && step.k >= self.starts[self.current + 1] {
            self.current += 1;
        }
        let p = self.current;
        if step.input.t_s < self.from_s[p] {
            return Ok(());
        }
        let input = step.input;
        let tau_star = self.ideal.as_mut().map(|ideal| {
            ideal.of(
                input.q_des.as_slice(),
                input.dq_des.as_slice(),
                input.ddq_des.as_slice(),
            )
        });
        let tau_c = self.tau_c.map(|k| step.output.channel(k));
        let tau_n = self.tau_n.map(|k| step.output.channel(k));
        let in_end = step.k >= self.end_from[p];
        for (j, a) in self.acc[p].iter_mut().enumerate() {
            let e = step.e_true(j);
            let tau = step.applied[j];
            let c = tau_c.map_or(0.0, |c| c[j]);
            a.window.push(e, c, tau);
            if in_end {
                a.end.push(e, c, tau);
            }
            a.max_e = a.max_e.max(e.abs());
            a.max_tau = a.max_tau.max(tau.abs());
            if let Some(ts) = tau_star {
                a.fit.push(ts[j], -tau_n.map_or(0.0, |c| c[j]));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControlInput, ControlOutput, FEL_CHANNELS};
    use nalgebra::DVector;

    /// Two phases of one joint, by hand: steps 0..4 and 4..8 at dt = 0.5 s, transient 1 s, so
    /// phase 0 measures steps 2, 3 and phase 1 steps 6, 7.
    #[test]
    fn each_phase_skips_its_own_transient() {
        let mut m = PhaseMetrics::new(vec![0, 4], 0.5, 1.0, 1, Some(0), Some(1));
        let mut input = ControlInput::new(1, 0.5);
        let mut out = ControlOutput::new(1, FEL_CHANNELS);
        let s_p = DVector::zeros(1);
        for k in 0..8u64 {
            input.t_s = k as f64 * 0.5;
            input.q_des[0] = k as f64 * 0.1;
            input.update_errors();
            out.tau[0] = if k < 4 { 2.0 } else { -4.0 };
            out.channel_mut(0)[0] = 1.0;
            let step = Step::unperturbed(k, &input, &out, &s_p);
            m.observe(&step).unwrap();
        }
        let r = m.finish();
        let rms = |a: f64, b: f64| ((a * a + b * b) / 2.0).sqrt();
        assert!((r[0][0].rms_e_rad.unwrap() - rms(0.2, 0.3)).abs() < 1e-15);
        assert!((r[1][0].rms_e_rad.unwrap() - rms(0.6, 0.7)).abs() < 1e-15);
        assert!((r[1][0].max_abs_e_rad.unwrap() - 0.7).abs() < 1e-15);
        assert_eq!(r[0][0].max_abs_tau_nm, Some(2.0));
        assert_eq!(r[1][0].max_abs_tau_nm, Some(4.0));
        assert_eq!(r[0][0].tau_c_share, Some(0.5));
        assert_eq!(r[1][0].tau_c_share, Some(0.25));
        assert_eq!(r[0][0].model_smse, None, "no τ* without a model");
        assert_eq!(r[0][0].end_rms_e_rad, None, "no end window asked for");
    }

    /// Phase 0 (steps 0..6) with its end window from step 4: its RMS e over steps 2..6 (after
    /// the transient), its end RMS over steps 4, 5 only; phase 1 has none.
    #[test]
    fn end_window_covers_the_phase_end_only() {
        let mut m = PhaseMetrics::new(vec![0, 6], 0.5, 1.0, 1, None, None)
            .with_end_windows(&[Some(4), None]);
        let mut input = ControlInput::new(1, 0.5);
        let out = ControlOutput::new(1, &[]);
        let s_p = DVector::zeros(1);
        for k in 0..9u64 {
            input.t_s = k as f64 * 0.5;
            input.q_des[0] = k as f64 * 0.1;
            input.update_errors();
            m.observe(&Step::unperturbed(k, &input, &out, &s_p))
                .unwrap();
        }
        let r = m.finish();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        assert!((r[0][0].rms_e_rad.unwrap() - rms(&[0.2, 0.3, 0.4, 0.5])).abs() < 1e-15);
        assert!((r[0][0].end_rms_e_rad.unwrap() - rms(&[0.4, 0.5])).abs() < 1e-15);
        assert_eq!(r[1][0].end_rms_e_rad, None);
    }
}
