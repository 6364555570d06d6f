//! `summary.json`'s `phases` (runs with `[[phases]]` only) and the two claims that judge a
//! learned model: per frozen phase that follows a learning phase,
//!
//! * *a model was learned*: per joint, the frozen phase's RMS e ≤ [`FROZEN_VS_LEARNING`] × the
//!   RMS e at the end of the last learning phase before it (its end window, as long as the
//!   frozen phase measures: the controller as it learned just before it froze, not the whole
//!   phase with its early, larger errors), and ≤ [`FROZEN_VS_PD`] × PD alone's on the same
//!   phase;
//! * *the network predicts the inverse dynamics*: SMSE of −τn against τ* ≤ [`MAX_SMSE`] in
//!   the frozen phase.
//!
//! A run with phases but no frozen phase after a learning one gets one n/a row per claim and
//! joint, with the reason.

use serde::{Deserialize, Serialize};

use super::claims::{Claim, ClaimId};
use crate::log::phases::PhaseJoint;
use crate::sim::Status;
use crate::trajectory::TrajectoryConfig;

/// The frozen phase's RMS e may be this many times the end of the last learning phase's.
pub const FROZEN_VS_LEARNING: f64 = 1.5;
/// The frozen phase's RMS e may be this fraction of PD alone's on the same phase.
pub const FROZEN_VS_PD: f64 = 0.1;
/// The largest SMSE of −τn against τ* for the network to count as predicting τ*.
pub const MAX_SMSE: f64 = 0.05;

/// How far the reference jumps at a phase's start, per joint: |Δq_des|, |Δq̇_des|, |Δq̈_des|
/// (zero where the switch is continuous).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Jump {
    /// |Δq_des| (rad).
    pub q_rad: f64,
    /// |Δq̇_des| (rad/s).
    pub dq_rad_s: f64,
    /// |Δq̈_des| (rad/s²).
    pub ddq_rad_s2: f64,
}

/// One phase of a run, as `summary.json` reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseReport {
    /// Its start (s).
    pub start_s: f64,
    /// Its end (s).
    pub end_s: f64,
    /// Whether the controllers learned.
    pub learn: bool,
    /// The reference table in force (`[trajectory]` with the phase's laid over it).
    pub trajectory: TrajectoryConfig,
    /// The jump of the reference at its start, per joint (none for the first phase).
    pub jump_at_start: Option<Vec<Jump>>,
    /// Per joint, after the phase's own first `metrics.transient_s`.
    pub metrics: Vec<PhaseJoint>,
    /// PD alone's RMS e on the same phase, per joint (rad), when the baseline ran.
    pub baseline_rms_e_rad: Option<Vec<Option<f64>>>,
    /// The length of the phase's end window (s; the metrics' `end_rms_e_rad`): a learning
    /// phase that a later frozen phase is judged against has one, as long as the longest of
    /// those frozen phases measures; absent for the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_window_s: Option<f64>,
}

fn rows_na(dof: usize, reason: &str) -> Vec<Claim> {
    let mut out = Vec::new();
    for j in 0..dof {
        for (id, claim) in [
            (
                ClaimId::ModelLearned,
                ClaimId::ModelLearned.lead().to_string(),
            ),
            (
                ClaimId::ModelPredicts,
                ClaimId::ModelPredicts.lead().to_string(),
            ),
        ] {
            out.push(Claim {
                id,
                claim,
                joint: j as u32 + 1,
                paper: "(not in the paper)".into(),
                this_run: format!("n/a ({reason})"),
                pass: None,
            });
        }
    }
    out
}

/// The claims of a run's phases (see the module docs); every claim FAILs when the run
/// diverged.
pub fn claims(phases: &[PhaseReport], dof: usize, status: &Status) -> Vec<Claim> {
    let mut out = Vec::new();
    for (f, frozen) in phases.iter().enumerate() {
        if frozen.learn {
            continue;
        }
        let Some(l) = (0..f).rev().find(|&i| phases[i].learn) else {
            continue;
        };
        let learning = &phases[l];
        for j in 0..dof {
            let joint = j as u32 + 1;
            let e_f = frozen.metrics[j].rms_e_rad;
            let e_l = learning.metrics[j].end_rms_e_rad;
            let e_pd = frozen
                .baseline_rms_e_rad
                .as_ref()
                .and_then(|b| b.get(j).copied().flatten());
            let (this_run, pass) = match (e_f, e_l, e_pd) {
                (Some(ef), Some(el), Some(pd)) if el > 0.0 && pd > 0.0 => (
                    format!(
                        "{:.2} × end of learning, {:.3} × PD ({:.3} mrad)",
                        ef / el,
                        ef / pd,
                        ef * 1e3
                    ),
                    Some(ef <= FROZEN_VS_LEARNING * el && ef <= FROZEN_VS_PD * pd),
                ),
                (None, _, _) | (_, None, _) => {
                    ("n/a (a phase shorter than its transient)".into(), None)
                }
                _ => ("n/a (no PD-alone baseline)".into(), None),
            };
            out.push(Claim {
                id: ClaimId::ModelLearned,
                claim: format!(
                    "{}: RMS e, phase {f} (frozen) vs the last {} s of {l}, PD",
                    ClaimId::ModelLearned.lead(),
                    learning
                        .end_window_s
                        .map_or("?".into(), |s| format!("{s:.3}"))
                ),
                joint,
                paper: format!("≤ {FROZEN_VS_LEARNING} × end of learning, ≤ {FROZEN_VS_PD} × PD"),
                this_run,
                pass,
            });
            let smse = frozen.metrics[j].model_smse;
            out.push(Claim {
                id: ClaimId::ModelPredicts,
                claim: format!("{}: phase {f}", ClaimId::ModelPredicts.lead()),
                joint,
                paper: format!("SMSE(−τn, τ*) ≤ {MAX_SMSE}"),
                this_run: match smse {
                    Some(s) => format!("{s:.4}"),
                    None => "n/a (no τ*, or a phase shorter than its transient)".into(),
                },
                pass: smse.map(|s| s <= MAX_SMSE),
            });
        }
    }
    if out.is_empty() && !phases.is_empty() {
        out = rows_na(dof, "no frozen phase after a learning phase");
    }
    if let Status::Diverged { t_s, .. } = status {
        for c in &mut out {
            c.pass = Some(false);
            c.this_run = format!("diverged at t = {t_s:.3} s ({})", c.this_run);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(learn: bool, rms: [f64; 2], smse: [f64; 2], pd: [f64; 2]) -> PhaseReport {
        let table: TrajectoryConfig =
            toml::from_str("offset_rad = 0\namplitude_rad = 1\nperiod_s = 1\nphase_rad = 0")
                .unwrap();
        PhaseReport {
            start_s: 0.0,
            end_s: 1.0,
            learn,
            trajectory: table,
            jump_at_start: None,
            metrics: (0..2)
                .map(|j| PhaseJoint {
                    rms_e_rad: Some(rms[j]),
                    model_smse: Some(smse[j]),
                    end_rms_e_rad: learn.then_some(rms[j]),
                    ..PhaseJoint::default()
                })
                .collect(),
            baseline_rms_e_rad: Some(pd.iter().map(|v| Some(*v)).collect()),
            end_window_s: learn.then_some(1.0),
        }
    }

    fn verdicts(phases: &[PhaseReport]) -> Vec<(ClaimId, u32, Option<bool>)> {
        claims(phases, 2, &Status::Completed)
            .into_iter()
            .map(|c| {
                assert_eq!(ClaimId::of_text(&c.claim), Some(c.id), "{}", c.claim);
                (c.id, c.joint, c.pass)
            })
            .collect()
    }

    #[test]
    fn a_learned_model_passes_and_each_bound_can_fail_it() {
        use ClaimId::{ModelLearned as L, ModelPredicts as P};
        let learn = phase(true, [1e-3, 2e-3], [0.5, 0.5], [20e-3, 20e-3]);
        // Frozen at 1.4 × learning, 0.07 × and 0.14 × PD, SMSE 0.02 and 0.06.
        let frozen = phase(false, [1.4e-3, 2.8e-3], [0.02, 0.06], [20e-3, 20e-3]);
        let v = verdicts(&[learn.clone(), frozen.clone()]);
        assert_eq!(
            v,
            [
                (L, 1, Some(true)),
                (P, 1, Some(true)),
                (L, 2, Some(false)),
                (P, 2, Some(false))
            ]
        );
        // Joint 1 frozen at 1.6 × learning: fails although far below PD.
        let mut worse = frozen.clone();
        worse.metrics[0].rms_e_rad = Some(1.6e-3);
        assert_eq!(verdicts(&[learn.clone(), worse])[0], (L, 1, Some(false)));
        // The bound is the end of learning, not the whole phase with its early errors: a
        // learning phase at 3 mrad over all but 1 mrad at its end, frozen at 2 mrad, fails.
        let mut early = learn.clone();
        early.metrics[0].rms_e_rad = Some(3e-3);
        let mut frozen_2 = frozen.clone();
        frozen_2.metrics[0].rms_e_rad = Some(2e-3);
        let c = claims(&[early, frozen_2], 2, &Status::Completed);
        assert_eq!((c[0].id, c[0].pass), (L, Some(false)), "{}", c[0].this_run);
        assert!(
            c[0].this_run.starts_with("2.00 × end of learning"),
            "{}",
            c[0].this_run
        );
        assert!(
            c[0].claim.contains("the last 1.000 s of 0"),
            "{}",
            c[0].claim
        );
        // Only frozen phases after a learning one are judged, against the last learning one.
        let v = verdicts(&[
            frozen.clone(),
            learn.clone(),
            frozen.clone(),
            frozen.clone(),
        ]);
        assert_eq!(v.len(), 8);
        // No frozen phase after learning: n/a with the reason.
        let c = claims(&[learn.clone(), learn], 2, &Status::Completed);
        assert_eq!(c.len(), 4);
        assert!(c
            .iter()
            .all(|c| c.pass.is_none() && c.this_run.contains("no frozen phase")));
        // Diverged: FAIL.
        let status = Status::Diverged {
            step: 1,
            t_s: 0.001,
            reason: "x".into(),
        };
        let c = claims(
            &[phase(true, [1.0; 2], [0.0; 2], [1.0; 2]), frozen],
            2,
            &status,
        );
        assert!(c.iter().all(|c| c.pass == Some(false)));
    }
}
