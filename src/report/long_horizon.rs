//! The four properties of learning that stays bounded (issue "Learning that stays bounded"),
//! judged from a run's `seconds.csv` ([`crate::log::seconds`]) and the largest ideal torque
//! of its reference (`max_abs_tau_ideal_nm` in `summary.json`), per joint:
//!
//! * **weights settle**: ‖W1‖_F and ‖w2‖ at the end of the run within 5 % (either way) of
//!   their values at half the run (the last step of the second that ends there);
//! * **bounded torque**: max |τ| over every second from 1 s on ≤ 2 × max |τ*|;
//! * **tracking**: RMS e over the last 10 s < 2 mrad;
//! * **τc share**: RMS(τc)/RMS(τ) < 10 % in every second from 1 s on.
//!
//! Every figure is over all control steps of the seconds it covers (the file holds max and
//! RMS per second, and RMS over whole seconds of equal length composes exactly).
//!
//! **The five long-run properties** ([`LongRun`], issue 18) replace the weight property above
//! (which compared two instants half a reference period apart) with envelopes, and add the
//! smoothness of τ. One definition, used by the claims table of every run of
//! [`LONG_RUN_MIN_S`] or more ([`long_run_claims`]), per joint:
//!
//! * **(W)** max ‖W1‖_F and max ‖w2‖ over the last quarter of the run ≤ [`ENVELOPE_LIMIT`]
//!   (1.05) × their maxima over the second quarter (the norms at the last step of each second
//!   of `seconds.csv`): a norm that swings with the reference passes, a drift fails;
//! * **(τ)** max |τ| after the transient (1 s) ≤ 2 × max |τ*| (the metrics' values);
//! * **(e)** RMS e over the last 10 s < 2 mrad;
//! * **(τc)** the τc share of every second after the first < 10 %;
//! * **(Δτ)** std(Δτ) after the transient ≤ [`CHATTER_LIMIT`] (10) × std(Δτ*) (the metrics').

use super::claims::{Claim, ClaimId};
use crate::log::seconds::SecondRow;
use crate::log::JointMetrics;

/// Runs this long or longer (s) get the five long-run properties in their claims.
pub const LONG_RUN_MIN_S: f64 = 60.0;
/// (W): last-quarter envelope ≤ this × the second quarter's.
pub const ENVELOPE_LIMIT: f64 = 1.05;
/// (Δτ): std(Δτ) ≤ this × std(Δτ*).
pub const CHATTER_LIMIT: f64 = 10.0;

/// One joint's five long-run figures; `None` where the run has no evidence (no weights, no τ*).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongRun {
    /// max ‖W1‖_F over the last quarter / over the second quarter.
    pub w1_envelope: Option<f64>,
    /// max ‖w2‖ over the last quarter / over the second quarter.
    pub w2_envelope: Option<f64>,
    /// max |τ| after the transient / max |τ*|.
    pub torque_ratio: Option<f64>,
    /// RMS e over the last 10 s (rad).
    pub end_rms_e_rad: f64,
    /// The largest τc share of a second after the first.
    pub max_tau_c_share: f64,
    /// std(Δτ) / std(Δτ*) after the transient.
    pub chatter_ratio: Option<f64>,
}

impl LongRun {
    /// The verdicts (W), (τ), (e), (τc), (Δτ); `None` without evidence.
    pub fn verdicts(&self) -> [Option<bool>; 5] {
        let w = match (self.w1_envelope, self.w2_envelope) {
            (Some(a), Some(b)) => Some(a <= ENVELOPE_LIMIT && b <= ENVELOPE_LIMIT),
            _ => None,
        };
        [
            w,
            self.torque_ratio.map(|r| r <= TORQUE_RATIO_LIMIT),
            Some(self.end_rms_e_rad < END_RMS_E_LIMIT_RAD),
            Some(self.max_tau_c_share < TAU_C_SHARE_LIMIT),
            self.chatter_ratio.map(|r| r <= CHATTER_LIMIT),
        ]
    }
}

/// The five properties of `joint` (1-based) from the rows of `seconds.csv` and the joint's
/// metrics, in a run planned for `duration_s`; `None` when the rows do not cover the run.
pub fn long_run(
    rows: &[SecondRow],
    joint: usize,
    duration_s: f64,
    metrics: &JointMetrics,
) -> Option<LongRun> {
    let r: Vec<&SecondRow> = rows.iter().filter(|r| r.joint == joint).collect();
    let last = r.last()?;
    if last.t_s + 1.0 < duration_s - 1e-9 {
        return None;
    }
    let eps = 1e-9;
    let within = |lo: f64, hi: f64| {
        r.iter()
            .filter(move |x| x.t_s >= lo - eps && x.t_s + 1.0 <= hi + eps)
            .copied()
    };
    let max = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::NEG_INFINITY, f64::max);
    let envelope = |f: fn(&SecondRow) -> f64| {
        let second = max(&mut within(duration_s / 4.0, duration_s / 2.0).map(f));
        let end = max(&mut within(0.75 * duration_s, duration_s).map(f));
        (second.is_finite() && end.is_finite() && second > 0.0).then(|| end / second)
    };
    let end: Vec<&SecondRow> = within(duration_s - END_WINDOW_S, duration_s).collect();
    let steps: f64 = end.iter().map(|x| x.steps as f64).sum();
    let e2: f64 = end
        .iter()
        .map(|x| x.rms_e_rad * x.rms_e_rad * x.steps as f64)
        .sum();
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    };
    Some(LongRun {
        w1_envelope: envelope(|x| x.w1_norm),
        w2_envelope: envelope(|x| x.w2_norm),
        torque_ratio: ratio(metrics.max_abs_tau_after_nm, metrics.max_abs_tau_ideal_nm),
        end_rms_e_rad: (e2 / steps).sqrt(),
        max_tau_c_share: max(&mut r
            .iter()
            .filter(|x| x.t_s >= 1.0 - eps)
            .map(|x| x.tau_c_share)),
        chatter_ratio: ratio(metrics.std_dtau_after_nm, metrics.std_dtau_ideal_nm),
    })
}

/// The five long-run claims of every joint, for a run of `duration_s` ≥ [`LONG_RUN_MIN_S`]
/// (none for a shorter run). `rows` are its `seconds.csv` rows, `Err` with the reason when it
/// has none (`log.seconds = false`); a property without evidence reads n/a.
pub fn long_run_claims(
    rows: Result<&[SecondRow], &str>,
    metrics: &[JointMetrics],
    duration_s: f64,
) -> Vec<Claim> {
    if duration_s < LONG_RUN_MIN_S {
        return Vec::new();
    }
    let mut out = Vec::new();
    for (j, m) in metrics.iter().enumerate() {
        let joint = j + 1;
        let p = rows.map(|r| long_run(r, joint, duration_s, m));
        // A run that stopped before its planned end did not hold for the run: FAIL.
        let verdicts = match &p {
            Ok(Some(p)) => p.verdicts(),
            Ok(None) => [Some(false); 5],
            Err(_) => [None; 5],
        };
        let texts: [(&str, &str, String); 5] = [
            (
                "max ‖W1‖_F, ‖w2‖, last 1/4 ≤ 1.05 × 2nd 1/4",
                "(6): ‖W1_i‖ ≤ B_W1, |w2_i| ≤ B_W2",
                match &p {
                    Ok(Some(LongRun {
                        w1_envelope: Some(a),
                        w2_envelope: Some(b),
                        ..
                    })) => format!("W1 {a:.3} ×, w2 {b:.3} ×"),
                    _ => String::new(),
                },
            ),
            (
                "max |τ|, t ≥ 1 s, ≤ 2 × max |τ*|",
                "(7): |τ| ≤ B_τ",
                match &p {
                    Ok(Some(LongRun {
                        torque_ratio: Some(r),
                        ..
                    })) => format!("{r:.3} ×"),
                    _ => String::new(),
                },
            ),
            (
                "RMS e over the last 10 s < 2 mrad",
                "follows closely",
                match &p {
                    Ok(Some(p)) => format!("{:.3} mrad", p.end_rms_e_rad * 1e3),
                    _ => String::new(),
                },
            ),
            (
                "τc share of every second after the first < 10 %",
                "≈ 0",
                match &p {
                    Ok(Some(p)) => format!("max {:.2} %", p.max_tau_c_share * 100.0),
                    _ => String::new(),
                },
            ),
            (
                "std(Δτ), t ≥ 1 s, ≤ 10 × std(Δτ*)",
                "(23) alleviates chattering",
                match &p {
                    Ok(Some(LongRun {
                        chatter_ratio: Some(r),
                        ..
                    })) => format!("{r:.3} ×"),
                    _ => String::new(),
                },
            ),
        ];
        for ((id, (what, paper, value)), pass) in
            ClaimId::LONG_RUN.into_iter().zip(texts).zip(verdicts)
        {
            let this_run = if !value.is_empty() {
                value
            } else {
                match &p {
                    Err(reason) => format!("n/a ({reason})"),
                    Ok(None) => "the run ended before its planned end".into(),
                    Ok(Some(_)) => "n/a (no weights or no τ*)".into(),
                }
            };
            out.push(Claim {
                id,
                claim: format!("{}: {what}", id.lead()),
                joint: joint as u32,
                paper: paper.into(),
                this_run,
                pass,
            });
        }
    }
    out
}

/// Limits of the four properties.
pub const WEIGHT_CHANGE_LIMIT: f64 = 0.05;
/// max |τ| ≤ this × max |τ*|.
pub const TORQUE_RATIO_LIMIT: f64 = 2.0;
/// RMS e over the last [`END_WINDOW_S`] below this (rad).
pub const END_RMS_E_LIMIT_RAD: f64 = 2e-3;
/// The end window (s).
pub const END_WINDOW_S: f64 = 10.0;
/// τc share below this in every second after the first.
pub const TAU_C_SHARE_LIMIT: f64 = 0.1;

/// One joint's verdicts and the numbers behind them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointProperties {
    /// ‖W1‖ at the end / at half the run − 1.
    pub w1_change: f64,
    /// ‖w2‖ at the end / at half the run − 1.
    pub w2_change: f64,
    /// max ‖W1‖ over the second half / max over the first half, a measure of drift (not one
    /// of the four properties).
    pub w1_envelope_ratio: f64,
    /// max |τ| from 1 s on / max |τ*|.
    pub torque_ratio: f64,
    /// RMS e over the last 10 s (rad).
    pub end_rms_e_rad: f64,
    /// The largest per-second τc share from 1 s on.
    pub max_tau_c_share: f64,
}

impl JointProperties {
    /// The verdicts: weights, torque, tracking, τc share.
    pub fn verdicts(&self) -> [bool; 4] {
        [
            self.w1_change.abs() <= WEIGHT_CHANGE_LIMIT
                && self.w2_change.abs() <= WEIGHT_CHANGE_LIMIT,
            self.torque_ratio <= TORQUE_RATIO_LIMIT,
            self.end_rms_e_rad < END_RMS_E_LIMIT_RAD,
            self.max_tau_c_share < TAU_C_SHARE_LIMIT,
        ]
    }
}

/// The properties of `joint` (1-based) in a run planned for `duration_s`, with the largest
/// ideal torque `ideal_nm`; `None` when the file does not cover the whole run (a run that
/// diverged or stopped).
pub fn joint_properties(
    rows: &[SecondRow],
    joint: usize,
    duration_s: f64,
    ideal_nm: f64,
) -> Option<JointProperties> {
    let r: Vec<&SecondRow> = rows.iter().filter(|r| r.joint == joint).collect();
    let last = r.last()?;
    if last.t_s + 1.0 < duration_s - 1e-9 {
        return None;
    }
    let half = duration_s / 2.0;
    let mid = r.iter().find(|x| (x.t_s + 1.0 - half).abs() < 1e-6)?;
    let after: Vec<&&SecondRow> = r.iter().filter(|x| x.t_s >= 1.0 - 1e-9).collect();
    let end: Vec<&&SecondRow> = r
        .iter()
        .filter(|x| x.t_s >= duration_s - END_WINDOW_S - 1e-9)
        .collect();
    let max = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::NEG_INFINITY, f64::max);
    let steps: f64 = end.iter().map(|x| x.steps as f64).sum();
    let e2: f64 = end
        .iter()
        .map(|x| x.rms_e_rad * x.rms_e_rad * x.steps as f64)
        .sum();
    Some(JointProperties {
        w1_change: last.w1_norm / mid.w1_norm - 1.0,
        w2_change: last.w2_norm / mid.w2_norm - 1.0,
        w1_envelope_ratio: max(&mut r.iter().filter(|x| x.t_s >= half).map(|x| x.w1_norm))
            / max(&mut r.iter().filter(|x| x.t_s < half).map(|x| x.w1_norm)),
        torque_ratio: max(&mut after.iter().map(|x| x.max_abs_tau_nm)) / ideal_nm,
        end_rms_e_rad: (e2 / steps).sqrt(),
        max_tau_c_share: max(&mut after.iter().map(|x| x.tau_c_share)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t_s: f64, tau: f64, e: f64, share: f64, w: f64) -> SecondRow {
        SecondRow {
            t_s,
            joint: 1,
            steps: 1000,
            max_abs_tau_nm: tau,
            rms_e_rad: e,
            max_abs_e_rad: e,
            rms_tau_c_nm: share,
            rms_tau_nm: 1.0,
            tau_c_share: share,
            w1_norm: w,
            w2_norm: 2.0 * w,
            w2_bias_nm: 0.0,
            model_smse: f64::NAN,
            model_variance_explained: f64::NAN,
        }
    }

    /// A 20 s run by hand: the first second is ignored for torque and share; the last 10 s
    /// compose their RMS; half the run is the row of second 9 (ending at 10 s).
    #[test]
    fn properties_by_hand() {
        let mut rows: Vec<SecondRow> = (0..20)
            .map(|k| row(k as f64, 10.0, 1e-3, 0.05, 100.0 + k as f64))
            .collect();
        rows[0] = row(0.0, 1000.0, 1.0, 0.9, 1.0);
        rows[15].rms_e_rad = 6e-3;
        let p = joint_properties(&rows, 1, 20.0, 6.0).unwrap();
        assert!((p.w1_change - (119.0 / 109.0 - 1.0)).abs() < 1e-15);
        assert_eq!(p.torque_ratio, 10.0 / 6.0);
        let e = ((9.0 * 1e-6 + 36e-6) / 10.0f64).sqrt();
        assert!((p.end_rms_e_rad - e).abs() < 1e-15);
        assert_eq!(p.max_tau_c_share, 0.05);
        assert_eq!(p.verdicts(), [false, true, false, true]);
        assert_eq!(p.w1_envelope_ratio, 119.0 / 109.0);
        // A run that stopped early has no verdict.
        assert!(joint_properties(&rows[..15], 1, 20.0, 6.0).is_none());
    }
}
