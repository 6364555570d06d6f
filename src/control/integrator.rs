//! The bias-only sliding-mode integrator: what a network trained by law (10) collapses to when
//! all its hidden neurons saturate.
//!
//! With every A_i = 0, the hidden outputs τH_i = ±1 are constants, only the output weights move,
//! and by (10) the output changes by τ̇n = ẇ2ᵀ T_H = −α sgn(s_c) (T_HᵀT_H)/(T_HᵀT_H) =
//! −α sgn(s_c): identity (15) with Σ A_i w2_i² = 0 and no input term. The network is then an
//! integrator of sgn(τc) and no longer a map of its inputs. Running that integrator alone,
//! beside the same PD, tells how much of what the paper's scheme achieves needs the network.

use nalgebra::DVector;

use super::fel::law::smooth_sign;
use super::fel::{LearnSchedule, Scheduled};
use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};

/// PD plus a sliding-mode integrator per joint:
///
/// ```text
/// τ = τc − τn,   τc = kD ė + kP e (2),   τn_j(k+1) = τn_j(k) − α_j sgn_δ(τc_j(k)) dt
/// ```
///
/// with the boundary-layer sign (23) sgn_δ(s) = s / (|s| + δ) and τn(0) = 0: the output-bias
/// part of law (10) with T_HᵀT_H = 1, forward Euler within the step like
/// [`super::fel::law::SlidingMode`]. Publishes τc and τn.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrator {
    /// The PD part.
    pub pd: Pd,
    /// α per joint (N m/s), `nn.alpha`.
    pub alpha: DVector<f64>,
    /// δ per joint (N m), `nn.delta`.
    pub delta: DVector<f64>,
    tau_n: DVector<f64>,
    schedule: LearnSchedule,
}

impl Integrator {
    /// An integrator starting at τn = 0, never frozen.
    ///
    /// # Panics
    /// If the per-joint lengths disagree (a programming error).
    pub fn new(pd: Pd, alpha: DVector<f64>, delta: DVector<f64>) -> Self {
        let n = pd.kp.len();
        assert!(
            alpha.len() == n && delta.len() == n,
            "one α and δ per joint"
        );
        Integrator {
            pd,
            alpha,
            delta,
            tau_n: DVector::zeros(n),
            schedule: LearnSchedule::always(),
        }
    }
}

/// [`Scheduled::frozen_after`] stops τn integrating (it holds) as `nn.freeze_after_s` freezes
/// a network's weights; [`Scheduled::with_schedule`] holds it over the frozen intervals.
impl Scheduled for Integrator {
    fn schedule_mut(&mut self) -> &mut LearnSchedule {
        &mut self.schedule
    }
}

impl Controller for Integrator {
    fn name(&self) -> &'static str {
        "integrator"
    }
    fn dof(&self) -> usize {
        self.pd.kp.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        let learning = self.schedule.learns_at(input.t_s);
        let (alpha, delta, state) = (&self.alpha, &self.delta, &mut self.tau_n);
        self.pd.update_with(input, out, |j, tau_c| {
            let tau_n = state[j];
            if learning {
                state[j] -= alpha[j] * smooth_sign(tau_c, delta[j]) * input.dt_s;
            }
            tau_n
        });
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::dvector;

    use super::*;

    #[test]
    fn integrator_by_hand() {
        let pd = Pd {
            kp: dvector![100.0, 10.0],
            kd: dvector![10.0, 1.0],
        };
        let mut c = Integrator::new(pd, dvector![300.0, 20.0], dvector![0.05, 1.0]);
        let mut input = ControlInput::new(2, 1e-3);
        input.q_des.copy_from_slice(&[0.1, -0.5]);
        input.update_errors();
        let mut out = ControlOutput::for_controller(&c);
        c.update(&input, &mut out);
        // Step 0: τn = 0, τ = τc = kP e.
        assert_eq!(out.tau.as_slice(), &[10.0, -5.0]);
        assert_eq!(out.channel(1).as_slice(), &[0.0, 0.0]);
        c.update(&input, &mut out);
        // Step 1: τn = −α τc/(|τc| + δ) dt from step 0's τc.
        let n1 = -300.0 * 10.0 / 10.05 * 1e-3;
        let n2 = -20.0 * -5.0 / 6.0 * 1e-3;
        assert_eq!(out.channel(1).as_slice(), &[n1, n2]);
        assert_eq!(out.tau[0], 10.0 - n1);
        // Frozen from t = 5 ms: τn holds.
        let mut c = c.frozen_after(5e-3);
        input.t_s = 5e-3;
        c.update(&input, &mut out);
        c.update(&input, &mut out);
        assert_eq!(out.channel(1)[0], 2.0 * n1);
    }

    #[test]
    fn a_schedule_holds_tau_n_over_its_frozen_interval_and_integrates_after_it() {
        let pd = Pd {
            kp: dvector![100.0],
            kd: dvector![10.0],
        };
        let schedule = LearnSchedule::always().frozen(2e-3, 4e-3);
        let mut c = Integrator::new(pd, dvector![300.0], dvector![0.05]).with_schedule(schedule);
        let mut input = ControlInput::new(1, 1e-3);
        input.q_des[0] = 0.1;
        input.update_errors();
        let mut out = ControlOutput::for_controller(&c);
        let mut tau_n = Vec::new();
        for k in 0..7 {
            input.t_s = k as f64 * 1e-3;
            c.update(&input, &mut out);
            tau_n.push(out.channel(1)[0]);
        }
        // Steps 0, 1 learn; 2, 3 (t in [2 ms, 4 ms)) hold; 4, 5 learn again.
        let d: Vec<f64> = tau_n.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(d[0] < 0.0 && d[1] < 0.0, "{d:?}");
        assert_eq!((d[2], d[3]), (0.0, 0.0), "{d:?}");
        assert!(d[4] < 0.0 && d[5] < 0.0, "{d:?}");
    }
}
