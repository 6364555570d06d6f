//! The standard figures of a controller benchmark, defined once (here) and streamed, for
//! `smfel compare`. Per joint, over the steps with t ≥ transient_s (t' = t − transient_s, the
//! time since the window opened; every integral is the rectangle sum Σ f(t_k) dt):
//!
//! * RMS e and max |e| (rad), with e the plant's *true* tracking error q_des − q;
//! * IAE = ∫|e| dt' (rad s), ISE = ∫e² dt' (rad² s), ITAE = ∫t' |e| dt' (rad s²);
//! * max |τ| (N m), control effort ∫τ² dt' (N² m² s), mechanical energy ∫|τ q̇| dt' (J),
//!   smoothness std(Δτ) of the step-to-step torque change (N m);
//! * the τc share RMS(τc)/RMS(τ) when the controller has a τc channel;
//!
//! and, over the whole run, the settling time of the error envelope: with the envelope
//! E(t) = max_{t'' ≥ t} |e(t'')|, the first control-step time t at which E(t) ≤ band
//! ([`RobustParams::settle_band_rad`]), i.e. the time from which |e| stays in the band to the
//! end of the run; `None` when the last step is outside it.
//!
//! Also keeps a decimated trace of ‖e‖ (the Euclidean norm over the joints, rad) for the
//! figures, sized once.

use serde::Serialize;

use crate::sim::{Observer, Step, WriteError};

/// IAE, ISE, ITAE and the RMS and max of a sampled error, the rectangle sums of the module
/// docs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ErrorIntegrals {
    /// Samples seen.
    pub n: u64,
    /// ∫|e| dt.
    pub iae: f64,
    /// ∫e² dt.
    pub ise: f64,
    /// ∫t |e| dt.
    pub itae: f64,
    /// Σ e², for the RMS.
    pub sum_e2: f64,
    /// max |e|.
    pub max_abs: f64,
}

impl ErrorIntegrals {
    /// Adds the sample e at time t (since the window opened) held over dt.
    pub fn push(&mut self, t_s: f64, e: f64, dt_s: f64) {
        let a = e.abs();
        self.n += 1;
        self.iae += a * dt_s;
        self.ise += e * e * dt_s;
        self.itae += t_s * a * dt_s;
        self.sum_e2 += e * e;
        self.max_abs = self.max_abs.max(a);
    }

    /// RMS e over the samples (`None` before the first).
    pub fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum_e2 / self.n as f64).sqrt())
    }
}

/// The settling time of the error envelope (see the module docs), streamed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Settling {
    /// Time of the last sample outside the band, if any.
    last_out_s: Option<f64>,
    /// Time of the last sample.
    last_s: Option<f64>,
}

impl Settling {
    /// Adds the sample e at time t; `band` is the band's half-width.
    pub fn push(&mut self, t_s: f64, e: f64, band: f64) {
        // NaN counts as outside.
        if e.abs() > band || e.is_nan() {
            self.last_out_s = Some(t_s);
        }
        self.last_s = Some(t_s);
    }
    /// The first sample time from which |e| stays in the band (the sample after the last one
    /// outside it, `dt` later; 0 when none was outside); `None` when the last sample is outside
    /// or there were none.
    pub fn time_s(&self, dt_s: f64) -> Option<f64> {
        match (self.last_s, self.last_out_s) {
            (None, _) => None,
            (Some(_), None) => Some(0.0),
            (Some(last), Some(out)) if out + 0.5 * dt_s < last => Some(out + dt_s),
            _ => None,
        }
    }
}

/// Mean and standard deviation, streamed (Welford).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Welford {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Welford {
    /// Adds a value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }
    /// Population standard deviation (`None` before the first value).
    pub fn std(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.m2 / self.n as f64).sqrt())
    }
}

/// The definitions' parameters. The run's control period and length are the loop's
/// ([`crate::sim::SimParams`]), given to [`RobustMetrics::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustParams {
    /// Start of the window (s).
    pub transient_s: f64,
    /// Half-width of the settling band (rad).
    pub settle_band_rad: f64,
    /// Keep every `trace_every`-th step's ‖e‖ for the figures.
    pub trace_every: u64,
}

/// One joint's figures (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustJoint {
    /// RMS e (rad).
    pub rms_e_rad: Option<f64>,
    /// max |e| (rad).
    pub max_abs_e_rad: Option<f64>,
    /// ∫|e| dt (rad s).
    pub iae_rad_s: Option<f64>,
    /// ∫e² dt (rad² s).
    pub ise_rad2_s: Option<f64>,
    /// ∫t |e| dt (rad s²).
    pub itae_rad_s2: Option<f64>,
    /// max |τ| (N m).
    pub max_abs_tau_nm: Option<f64>,
    /// ∫τ² dt (N² m² s).
    pub effort_nm2_s: Option<f64>,
    /// ∫|τ q̇| dt (J).
    pub energy_j: Option<f64>,
    /// std(Δτ) (N m).
    pub smoothness_nm: Option<f64>,
    /// RMS(τc)/RMS(τ).
    pub tau_c_share: Option<f64>,
    /// Settling time of the error envelope (s).
    pub settling_time_s: Option<f64>,
}

#[derive(Debug, Clone, Default)]
struct Acc {
    e: ErrorIntegrals,
    max_tau: f64,
    effort: f64,
    energy: f64,
    dtau: Welford,
    last_tau: Option<f64>,
    sum_tc2: f64,
    sum_t2: f64,
    settle: Settling,
}

/// The streaming observer.
#[derive(Debug, Clone)]
pub struct RobustMetrics {
    params: RobustParams,
    /// The loop's control period (s), [`crate::sim::SimParams::dt_s`].
    dt_s: f64,
    joints: Vec<Acc>,
    tau_c: Option<Option<usize>>,
    trace: Vec<(f64, f64)>,
}

impl RobustMetrics {
    /// Metrics for `dof` joints over a run of `steps` control steps of `dt_s` seconds: the
    /// loop's [`crate::sim::SimParams::dt_s`] and [`crate::sim::SimParams::steps`] (`smfel
    /// compare` builds this observer before the run's `SimParams` exists, from the config
    /// they come from). The trace is sized for `steps` here.
    pub fn new(params: RobustParams, dof: usize, dt_s: f64, steps: u64) -> Self {
        let cap = (steps / params.trace_every.max(1) + 2) as usize;
        RobustMetrics {
            params,
            dt_s,
            joints: vec![Acc::default(); dof],
            tau_c: None,
            trace: Vec::with_capacity(cap),
        }
    }

    /// The decimated trace (t, ‖e‖).
    pub fn trace(&self) -> &[(f64, f64)] {
        &self.trace
    }

    /// The figures, joint 1 first.
    pub fn finish(&self) -> Vec<RobustJoint> {
        let dt = self.dt_s;
        self.joints
            .iter()
            .map(|a| {
                let some = |v: f64| (a.e.n > 0).then_some(v);
                RobustJoint {
                    rms_e_rad: a.e.rms(),
                    max_abs_e_rad: some(a.e.max_abs),
                    iae_rad_s: some(a.e.iae),
                    ise_rad2_s: some(a.e.ise),
                    itae_rad_s2: some(a.e.itae),
                    max_abs_tau_nm: some(a.max_tau),
                    effort_nm2_s: some(a.effort),
                    energy_j: some(a.energy),
                    smoothness_nm: a.dtau.std(),
                    tau_c_share: match self.tau_c {
                        Some(Some(_)) if a.sum_t2 > 0.0 => Some((a.sum_tc2 / a.sum_t2).sqrt()),
                        _ => None,
                    },
                    settling_time_s: a.settle.time_s(dt),
                }
            })
            .collect()
    }
}

impl Observer for RobustMetrics {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        let t = step.input.t_s;
        let dt = self.dt_s;
        let tau_c = *self
            .tau_c
            .get_or_insert_with(|| step.output.channel_index("tau_c"));
        let after = t >= self.params.transient_s - 1e-12;
        let t_rel = t - self.params.transient_s;
        let mut norm2 = 0.0;
        for (j, a) in self.joints.iter_mut().enumerate() {
            let e = step.e_true(j);
            norm2 += e * e;
            a.settle.push(t, e, self.params.settle_band_rad);
            if !after {
                continue;
            }
            let tau = step.applied[j];
            a.e.push(t_rel, e, dt);
            a.max_tau = a.max_tau.max(tau.abs());
            a.effort += tau * tau * dt;
            a.energy += (tau * step.dq_true[j]).abs() * dt;
            if let Some(prev) = a.last_tau {
                a.dtau.push(tau - prev);
            }
            a.last_tau = Some(tau);
            if let Some(k) = tau_c {
                let c = step.output.channel(k)[j];
                a.sum_tc2 += c * c;
            }
            a.sum_t2 += tau * tau;
        }
        if step.k.is_multiple_of(self.params.trace_every.max(1))
            && self.trace.len() < self.trace.capacity()
        {
            self.trace.push((t, norm2.sqrt()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrals_of_e_to_the_minus_t_match_their_closed_forms() {
        // e(t) = e^−t on [0, 40]: IAE = 1, ISE = 1/2, ITAE = 1; the rectangle sums are off
        // by O(dt).
        let dt = 1e-4;
        let mut i = ErrorIntegrals::default();
        for k in 0..400_000 {
            let t = k as f64 * dt;
            i.push(t, (-t).exp(), dt);
        }
        assert!((i.iae - 1.0).abs() < 1e-4, "IAE {}", i.iae);
        assert!((i.ise - 0.5).abs() < 1e-4, "ISE {}", i.ise);
        assert!((i.itae - 1.0).abs() < 1e-4, "ITAE {}", i.itae);
        assert_eq!(i.max_abs, 1.0);
        // RMS over [0, T] of e^−t: sqrt((1 − e^−2T)/(2T)).
        let expected = (1.0f64 / 80.0).sqrt();
        assert!((i.rms().unwrap() - expected).abs() < 1e-4);
        // A negative error counts by its size.
        let mut m = ErrorIntegrals::default();
        m.push(1.0, -2.0, 0.5);
        assert_eq!((m.iae, m.ise, m.itae, m.max_abs), (1.0, 2.0, 1.0, 2.0));
    }

    #[test]
    fn settling_is_the_time_from_which_the_error_stays_in_the_band() {
        // e(t) = e^−t with a band of 0.1: |e| ≤ 0.1 from t = ln 10 ≈ 2.3026 on.
        let dt = 1e-3;
        let mut s = Settling::default();
        assert_eq!(s.time_s(dt), None);
        for k in 0..5000 {
            let t = k as f64 * dt;
            s.push(t, (-t).exp(), 0.1);
        }
        let t = s.time_s(dt).unwrap();
        assert!((t - 10f64.ln()).abs() <= dt, "{t}");
        // Leaving the band again later moves it; ending outside means it never settled.
        s.push(5.0, 0.2, 0.1);
        assert_eq!(s.time_s(dt), None);
        s.push(5.001, 0.0, 0.1);
        assert_eq!(s.time_s(dt), Some(5.001));
        let mut inside = Settling::default();
        inside.push(0.0, 0.01, 0.1);
        assert_eq!(inside.time_s(dt), Some(0.0));
        let mut nan = Settling::default();
        nan.push(0.0, f64::NAN, 0.1);
        assert_eq!(nan.time_s(dt), None);
    }

    #[test]
    fn welford_gives_the_population_std() {
        let mut w = Welford::default();
        assert_eq!(w.std(), None);
        for x in [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0] {
            w.push(x);
        }
        assert!((w.std().unwrap() - 2.0).abs() < 1e-12);
    }
}
