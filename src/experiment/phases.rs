//! A run's `[[phases]]` in the loop: the reference of the phase in force at each step (on
//! absolute time), and the summary's `phases` from the per-phase metrics.

use crate::config::BoundPhase;
use crate::log::phases::PhaseJoint;
use crate::report::phases::{Jump, PhaseReport};
use crate::trajectory::{AnyReference, Reference};

/// The reference of a run: phase i's from its start time on (one phase, `[trajectory]`'s, in
/// a run without `[[phases]]`). Sampling allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct PhasedReference {
    starts_s: Vec<f64>,
    refs: Vec<AnyReference>,
}

impl PhasedReference {
    /// `phases`' references, or `base` alone when there are none.
    pub fn new(base: &AnyReference, phases: &[BoundPhase]) -> Self {
        if phases.is_empty() {
            return PhasedReference {
                starts_s: vec![0.0],
                refs: vec![base.clone()],
            };
        }
        PhasedReference {
            starts_s: phases.iter().map(|p| p.start_s).collect(),
            refs: phases.iter().map(|p| p.reference.clone()).collect(),
        }
    }

    /// The reference of the first phase, where the arm starts.
    pub fn first(&self) -> &AnyReference {
        &self.refs[0]
    }
}

impl Reference for PhasedReference {
    fn dof(&self) -> usize {
        self.refs[0].dof()
    }

    #[inline]
    fn sample(&self, t_s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        // The last phase that has started (the steps' t_k = k dt against start_step · dt).
        let i = self.starts_s.iter().rposition(|&s| t_s >= s).unwrap_or(0);
        self.refs[i].sample(t_s, q, dq, ddq);
    }
}

/// The first control step of each phase.
pub(super) fn starts(phases: &[BoundPhase]) -> Vec<u64> {
    phases.iter().map(|p| p.start_step).collect()
}

/// The first step each phase measures (after its own first `transient_s`), as
/// [`PhaseMetrics`](crate::log::phases::PhaseMetrics) counts it.
fn first_measured(p: &BoundPhase, dt_s: f64, transient_s: f64) -> u64 {
    let from_s = p.start_step as f64 * dt_s + transient_s - 1e-12;
    ((from_s / dt_s).ceil().max(0.0) as u64).clamp(p.start_step, p.end_step)
}

/// Per phase, the first step of its end window: for a learning phase that a later frozen
/// phase is judged against (the last learning phase before it), its last as many measured
/// steps as the longest such frozen phase measures, so that the frozen phase is compared with
/// the controller as it learned just before it froze, over a window as long; `None` for the
/// other phases.
pub(super) fn end_windows(phases: &[BoundPhase], dt_s: f64, transient_s: f64) -> Vec<Option<u64>> {
    let mut longest = vec![None::<u64>; phases.len()];
    for (f, frozen) in phases.iter().enumerate() {
        if frozen.learn {
            continue;
        }
        if let Some(l) = (0..f).rev().find(|&i| phases[i].learn) {
            let n = frozen.end_step - first_measured(frozen, dt_s, transient_s);
            longest[l] = Some(longest[l].map_or(n, |m: u64| m.max(n)));
        }
    }
    phases
        .iter()
        .zip(longest)
        .map(|(p, n)| {
            n.map(|n| {
                p.end_step
                    .saturating_sub(n)
                    .max(first_measured(p, dt_s, transient_s))
            })
        })
        .collect()
}

/// The summary's `phases`: each phase with its jump at the start, its metrics and PD alone's
/// RMS e on it (when the baseline ran).
pub(super) fn reports(
    phases: &[BoundPhase],
    metrics: Vec<Vec<PhaseJoint>>,
    baseline: Option<&[Vec<Option<f64>>]>,
    end_windows: &[Option<u64>],
    dt_s: f64,
) -> Vec<PhaseReport> {
    phases
        .iter()
        .zip(metrics)
        .zip(end_windows)
        .enumerate()
        .map(|(i, ((p, metrics), end))| PhaseReport {
            start_s: p.start_s,
            end_s: p.end_s,
            learn: p.learn,
            trajectory: p.table.clone(),
            jump_at_start: (i > 0).then(|| {
                phases[i - 1]
                    .reference
                    .jump_at(&p.reference, p.start_s)
                    .into_iter()
                    .map(|r| Jump {
                        q_rad: r.q_rad,
                        dq_rad_s: r.dq_rad_s,
                        ddq_rad_s2: r.ddq_rad_s2,
                    })
                    .collect()
            }),
            metrics,
            baseline_rms_e_rad: baseline.and_then(|b| b.get(i).cloned()),
            end_window_s: end.map(|k| (p.end_step - k) as f64 * dt_s),
        })
        .collect()
}
