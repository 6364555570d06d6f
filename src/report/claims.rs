//! The paper's claims, judged from a run's metrics: every verdict can read FAIL on a bad run,
//! and reads n/a when the run is too short to tell.

use serde::{Deserialize, Serialize};

use super::baseline::Baseline;
use super::theorem::TheoremCheck;
use crate::log::JointMetrics;
use crate::sim::Status;

/// Which claim a [`Claim`] is: code and tests select claims by this, never by their prose.
///
/// `summary.json` stores no id (its `claims` entries stay as they were); a claim read back
/// from it gets its id from its text by [`ClaimId::of_text`], the inverse of the
/// constructors in [`claims`], which a unit test checks for every id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ClaimId {
    /// τc is eliminated after a short transient (the paper: ≈ 0.25 s).
    TauCEliminated,
    /// RMS(τc)/RMS(τ) after the transient: the network carries the torque.
    TauCShare,
    /// RMS tracking error after the transient.
    TrackingError,
    /// s_p = 0 is attracting: RMS(s_p) after the transient against PD alone.
    SlidingSurface,
    /// Condition (11) of Theorem 2.2: α > n B_A B_W1 B_Ẋ B_W2 + B_τ̇.
    Condition11,
    /// Bounded torque (7): max |τ| against max |τ*|.
    BoundedTorque,
    /// No chattering (23): std(Δτ) against std(Δτ*).
    NoChattering,
    /// The weights settle (6): ‖W1‖_F and ‖w2‖ stop growing.
    WeightsSettle,
    /// End of run: RMS e over the end window no worse than PD alone's.
    EndOfRun,
    /// A frozen phase after a learning one tracks within 1.5 × the learning phase's RMS e and
    /// 0.1 × PD alone's ([`super::phases`], runs with `[[phases]]` only).
    ModelLearned,
    /// The frozen network's −τn predicts τ*: SMSE ≤ 0.05 ([`super::phases`]).
    ModelPredicts,
}

impl ClaimId {
    /// The claims of a run with `[[phases]]` that has a frozen phase after a learning one,
    /// after those of [`ClaimId::ALL`].
    pub const PHASES: [ClaimId; 2] = [ClaimId::ModelLearned, ClaimId::ModelPredicts];

    /// Every claim of a run without phases, in the order of the table.
    pub const ALL: [ClaimId; 9] = [
        ClaimId::TauCEliminated,
        ClaimId::TauCShare,
        ClaimId::TrackingError,
        ClaimId::SlidingSurface,
        ClaimId::Condition11,
        ClaimId::BoundedTorque,
        ClaimId::NoChattering,
        ClaimId::WeightsSettle,
        ClaimId::EndOfRun,
    ];

    /// The words the claim's text starts with, whatever its parameters.
    pub const fn lead(self) -> &'static str {
        match self {
            ClaimId::TauCEliminated => "τc eliminated",
            ClaimId::TauCShare => "RMS(τc)/RMS(τ)",
            ClaimId::TrackingError => "RMS tracking error",
            ClaimId::SlidingSurface => "s_p = 0 attracting",
            ClaimId::Condition11 => "condition (11)",
            ClaimId::BoundedTorque => "bounded torque",
            ClaimId::NoChattering => "no chattering",
            ClaimId::WeightsSettle => "weights settle",
            ClaimId::EndOfRun => "end of run",
            ClaimId::ModelLearned => "a model was learned",
            ClaimId::ModelPredicts => "the network predicts the inverse dynamics",
        }
    }

    /// The id of a claim's text as [`claims`] writes it (e.g. read from `summary.json`), or
    /// `None` for a text no claim has.
    pub fn of_text(text: &str) -> Option<ClaimId> {
        ClaimId::ALL
            .into_iter()
            .chain(ClaimId::PHASES)
            .find(|id| text.starts_with(id.lead()))
    }

    /// Whether it is one of the paper's own claims (the first four), as opposed to the
    /// condition check and the engineering claims.
    pub fn is_papers(self) -> bool {
        matches!(
            self,
            ClaimId::TauCEliminated
                | ClaimId::TauCShare
                | ClaimId::TrackingError
                | ClaimId::SlidingSurface
        )
    }
}

impl std::fmt::Display for ClaimId {
    /// The claim's [`lead`](ClaimId::lead).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.lead())
    }
}

/// A claim's text that no [`ClaimId`] starts with, met reading a summary back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown claim `{0}`")]
pub struct UnknownClaim(pub String);

/// A claim as `summary.json` stores it, without its id.
#[derive(Deserialize)]
struct ClaimRecord {
    claim: String,
    joint: u32,
    paper: String,
    this_run: String,
    pass: Option<bool>,
}

impl TryFrom<ClaimRecord> for Claim {
    type Error = UnknownClaim;

    fn try_from(r: ClaimRecord) -> Result<Self, UnknownClaim> {
        let id = ClaimId::of_text(&r.claim).ok_or_else(|| UnknownClaim(r.claim.clone()))?;
        Ok(Claim {
            id,
            claim: r.claim,
            joint: r.joint,
            paper: r.paper,
            this_run: r.this_run,
            pass: r.pass,
        })
    }
}

/// One line of the claims table: a claim of the paper, and what this run shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ClaimRecord")]
pub struct Claim {
    /// Which claim it is (not serialized: `summary.json` keeps its keys).
    #[serde(skip_serializing)]
    pub id: ClaimId,
    /// What is claimed.
    pub claim: String,
    /// Joint (1-based).
    pub joint: u32,
    /// The paper's figure or wording.
    pub paper: String,
    /// This run's figure.
    pub this_run: String,
    /// Whether the run supports the claim; null when the run is too short to tell.
    pub pass: Option<bool>,
}

/// The claims table as `smfel run` prints it: a header line, then one line per claim with its
/// joint, the paper's figure, this run's and the verdict (pass, FAIL or n/a).
#[derive(Debug, Clone, Copy)]
pub struct ClaimsTable<'a>(pub &'a [Claim]);

impl std::fmt::Display for ClaimsTable<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use super::text::pad;
        let mut line = |claim: &str, joint: &str, paper: &str, this_run: &str, verdict: &str| {
            writeln!(
                f,
                "{}  {:>5}  {}  {}  {verdict}",
                pad(claim, 62),
                joint,
                pad(paper, 40),
                pad(this_run, 28)
            )
        };
        line("metric", "joint", "paper", "this run", "verdict")?;
        for c in self.0 {
            let verdict = match c.pass {
                Some(true) => "pass",
                Some(false) => "FAIL",
                None => "n/a",
            };
            line(
                &c.claim,
                &c.joint.to_string(),
                &c.paper,
                &c.this_run,
                verdict,
            )?;
        }
        Ok(())
    }
}

/// The torque bound: max |τ| after the transient may be this many times max |τ*|, the largest
/// ideal inverse-dynamics torque of the reference.
pub const TORQUE_BOUND_FACTOR: f64 = 2.0;

/// The smoothness bound: std(Δτ) after the transient may be this many times std(Δτ*). Smooth
/// tracking runs of the paper arm measure 1.0 to 3.8 (τ ≈ τ* plus a slowly varying
/// correction; 8.4 where the default run's drift begins), the chattering 30 s default run
/// 6·10⁴ (see the README's Definitions).
pub const CHATTER_FACTOR: f64 = 10.0;

/// The weights settle when ‖W1‖_F and ‖w2‖ each grow by less than this fraction over the last
/// quarter of the run.
pub const WEIGHT_GROWTH_LIMIT: f64 = 0.05;

/// Why some evidence of a run is missing, for the claims that then read n/a.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Evidence {
    /// Why there is no ideal torque τ* (the analytic model refused the arm), if there is none.
    pub ideal_torque_missing: Option<String>,
    /// Why there are no weight norms (no weights, a run shorter than 2 × transient), if there
    /// are none.
    pub weights_missing: Option<String>,
}

/// "n/a (reason)", or "n/a".
fn na(reason: Option<&str>) -> String {
    match reason {
        Some(r) => format!("n/a ({r})"),
        None => "n/a".into(),
    }
}

/// a / b when both are known and b > 0.
fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

/// `v` to three significant digits (all the integer digits of a large one).
fn sig3(v: f64) -> String {
    let digits = if v.is_finite() && v != 0.0 {
        (2 - v.abs().log10().floor() as i32).max(0) as usize
    } else {
        0
    };
    format!("{v:.digits$}")
}

fn fmt_opt(v: Option<f64>, scale: f64, unit: &str, digits: usize) -> String {
    match v {
        Some(v) => format!("{:.*} {unit}", digits, v * scale),
        None => "n/a".into(),
    }
}

/// The paper's claims for one run, judged from its metrics.
///
/// A run that diverged fails every claim (whatever its rows before the divergence showed); a
/// claim whose evidence the run does not have (it ended before `transient_s`, it has no
/// baseline, no weights, no analytic model: `evidence` says why) reads n/a.
pub fn claims(
    metrics: &[JointMetrics],
    theorem: Option<&[TheoremCheck]>,
    baseline: Option<&Baseline>,
    transient_s: f64,
    evidence: &Evidence,
    status: &Status,
) -> Vec<Claim> {
    let mut out = verdicts(metrics, theorem, baseline, transient_s, evidence);
    if let Status::Diverged { t_s, .. } = status {
        for c in &mut out {
            c.pass = Some(false);
            c.this_run = format!("diverged at t = {t_s:.3} s ({})", c.this_run);
        }
    }
    out
}

fn verdicts(
    metrics: &[JointMetrics],
    theorem: Option<&[TheoremCheck]>,
    baseline: Option<&Baseline>,
    transient_s: f64,
    evidence: &Evidence,
) -> Vec<Claim> {
    let mut out = Vec::new();
    for (j, m) in metrics.iter().enumerate() {
        let joint = j as u32 + 1;
        let first = out.len();
        out.push(Claim {
            id: ClaimId::TauCEliminated,
            claim: "τc eliminated after a short transient".into(),
            joint,
            paper: "≈ 0.25 s".into(),
            this_run: match (m.rms_e_after_rad, m.tau_c_eliminated_from_s) {
                (Some(_), None) if m.tau_c_share_after.is_some() => "never".into(),
                (_, v) => fmt_opt(v, 1.0, "s", 3),
            },
            // Evidence: the run must go past the transient, or "eliminated from 0 s" of a
            // one-row run would pass.
            pass: m
                .rms_e_after_rad
                .map(|_| m.tau_c_eliminated_from_s.is_some_and(|t| t < 1.0)),
        });
        out.push(Claim {
            id: ClaimId::TauCShare,
            claim: format!("RMS(τc)/RMS(τ) for t ≥ {transient_s} s"),
            joint,
            paper: "≈ 0 (< 10 %)".into(),
            this_run: fmt_opt(m.tau_c_share_after, 100.0, "%", 2),
            pass: m.tau_c_share_after.map(|s| s < 0.10),
        });
        out.push(Claim {
            id: ClaimId::TrackingError,
            claim: format!("RMS tracking error for t ≥ {transient_s} s"),
            joint,
            paper: "follows closely (< 5 mrad)".into(),
            this_run: fmt_opt(m.rms_e_after_rad, 1e3, "mrad", 3),
            pass: m.rms_e_after_rad.map(|e| e < 5e-3),
        });
        if let Some(base) = baseline {
            let ratio = match (m.rms_s_p_after, base.metrics[j].rms_s_p_after) {
                (Some(a), Some(b)) if b > 0.0 => Some(a / b),
                _ => None,
            };
            out.push(Claim {
                id: ClaimId::SlidingSurface,
                claim: format!("s_p = 0 attracting: RMS(s_p), t ≥ {transient_s} s, vs PD alone"),
                joint,
                paper: "error held near s_p = 0 (< 10 %)".into(),
                this_run: fmt_opt(ratio, 100.0, "%", 2),
                pass: ratio.map(|r| r < 0.10),
            });
        }
        if let Some(th) = theorem {
            let t = &th[j];
            out.push(Claim {
                id: ClaimId::Condition11,
                claim: "condition (11): α > n B_A B_W1 B_Ẋ B_W2 + B_τ̇".into(),
                joint,
                paper: "sufficient for finite-time s_c = 0".into(),
                this_run: format!("α = {} vs {:.4e}", t.alpha, t.condition_11_rhs),
                pass: Some(t.condition_11_holds),
            });
        }
        out.extend(engineering_claims(
            m,
            baseline.map(|b| &b.metrics[j]),
            transient_s,
            evidence,
            joint,
        ));
        // Evidence for every claim: a run that ends before the transient judges none. Its
        // bounds of condition (11) are maxima over a few steps (one step measures B_τ̇ = 0) and
        // its end window holds the transient itself ("0.000 vs 0.000 mrad" on one step).
        if m.rms_e_after_rad.is_none() {
            for c in &mut out[first..] {
                c.pass = None;
                if !c.this_run.starts_with("n/a (") {
                    c.this_run = na(Some("the run ends before the transient"));
                }
            }
        }
    }
    out
}

/// What a control engineer checks before trusting the table: the torque is bounded and smooth
/// relative to the ideal torque of the reference, the weights settle, and the tracking at the
/// end is no worse than PD alone's.
fn engineering_claims(
    m: &JointMetrics,
    pd: Option<&JointMetrics>,
    transient_s: f64,
    evidence: &Evidence,
    joint: u32,
) -> [Claim; 4] {
    let ideal_missing = evidence.ideal_torque_missing.as_deref();
    // n/a: the run ended before the transient, or τ* is missing (and why), or the scale from
    // τ* is zero.
    let torque_na = |own: Option<f64>, ideal: Option<f64>, zero: &str| match (own, ideal_missing) {
        (None, _) => na(Some("the run ends before the transient")),
        (_, Some(reason)) => na(Some(reason)),
        _ if ideal.is_some() => na(Some(zero)),
        _ => na(None),
    };
    let bound = ratio(m.max_abs_tau_after_nm, m.max_abs_tau_ideal_nm);
    let smooth = ratio(m.std_dtau_after_nm, m.std_dtau_ideal_nm);
    let pct = |g: f64| format!("{:+.1} %", 100.0 * g);
    let growth = match (m.w1_norm_growth_last_quarter, m.w2_norm_growth_last_quarter) {
        (Some(a), Some(b)) => Some((a, b)),
        _ => None,
    };
    let end = (m.rms_e_end_rad, pd.and_then(|p| p.rms_e_end_rad));
    [
        Claim {
            id: ClaimId::BoundedTorque,
            claim: format!(
                "bounded torque: max |τ|, t ≥ {transient_s} s, ≤ {TORQUE_BOUND_FACTOR} × max |τ*|"
            ),
            joint,
            paper: "(7): |τ| ≤ B_τ".into(),
            this_run: match (bound, m.max_abs_tau_after_nm, m.max_abs_tau_ideal_nm) {
                (Some(r), Some(a), Some(b)) => {
                    format!("{} × ({}/{} N m)", sig3(r), sig3(a), sig3(b))
                }
                _ => torque_na(m.max_abs_tau_after_nm, m.max_abs_tau_ideal_nm, "τ* is zero"),
            },
            pass: bound.map(|r| r <= TORQUE_BOUND_FACTOR),
        },
        Claim {
            id: ClaimId::NoChattering,
            claim: format!(
                "no chattering: std(Δτ), t ≥ {transient_s} s, ≤ {CHATTER_FACTOR} × std(Δτ*)"
            ),
            joint,
            paper: "(23) alleviates chattering".into(),
            this_run: match (smooth, m.std_dtau_after_nm, m.std_dtau_ideal_nm) {
                (Some(r), Some(a), Some(b)) => {
                    format!("{} × ({}/{} N m)", sig3(r), sig3(a), sig3(b))
                }
                _ => torque_na(m.std_dtau_after_nm, m.std_dtau_ideal_nm, "τ* is constant"),
            },
            pass: smooth.map(|r| r <= CHATTER_FACTOR),
        },
        Claim {
            id: ClaimId::WeightsSettle,
            claim: format!(
                "weights settle: ‖W1‖_F, ‖w2‖ each grow < {} % in the last 1/4",
                100.0 * WEIGHT_GROWTH_LIMIT
            ),
            joint,
            paper: "(6): ‖W1_i‖ ≤ B_W1, |w2_i| ≤ B_W2".into(),
            this_run: match growth {
                Some((a, b)) => format!("W1 {}, w2 {}", pct(a), pct(b)),
                None => na(evidence.weights_missing.as_deref()),
            },
            pass: growth.map(|(a, b)| a < WEIGHT_GROWTH_LIMIT && b < WEIGHT_GROWTH_LIMIT),
        },
        Claim {
            id: ClaimId::EndOfRun,
            claim: match m.end_window_from_s {
                Some(t) => format!("end of run: RMS e for t ≥ {t} s ≤ PD alone's"),
                None => "end of run: RMS e over the last 10 % ≤ PD alone's".into(),
            },
            joint,
            paper: "learning improves on the CFC alone".into(),
            this_run: match end {
                (Some(a), Some(b)) => format!("{:.3} vs {:.3} mrad", a * 1e3, b * 1e3),
                (None, _) => na(Some("the run ends before the window")),
                (_, None) => na(Some("no PD-alone baseline")),
            },
            pass: match end {
                (Some(a), Some(b)) => Some(a <= b),
                _ => None,
            },
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joint that passes every claim: the 4 s default run's joint 1, rounded.
    fn good() -> JointMetrics {
        let mut m = JointMetrics {
            rms_e_after_rad: Some(1e-4),
            tau_c_share_after: Some(0.01),
            tau_c_eliminated_from_s: Some(0.1),
            rms_s_p_after: Some(0.01),
            max_abs_tau_after_nm: Some(93.0),
            max_abs_tau_ideal_nm: Some(80.0),
            std_dtau_after_nm: Some(0.3),
            std_dtau_ideal_nm: Some(0.08),
            end_window_from_s: Some(3.6),
            rms_e_end_rad: Some(1.7e-3),
            ..JointMetrics::default()
        };
        m.set_weight_norms((1245.0, 31.7), (784.0, 11.7));
        m
    }

    /// PD alone: ten times the error.
    fn baseline(ours: &JointMetrics) -> Baseline {
        let pd = JointMetrics {
            rms_s_p_after: ours.rms_s_p_after.map(|v| 10.0 * v),
            rms_e_end_rad: ours.rms_e_end_rad.map(|v| 10.0 * v),
            ..ours.clone()
        };
        Baseline {
            controller: "pd".into(),
            metrics: vec![pd],
            phases_rms_e_rad: None,
        }
    }

    fn find(claims: &[Claim], id: ClaimId) -> &Claim {
        claims
            .iter()
            .find(|c| c.id == id)
            .unwrap_or_else(|| panic!("no claim {id:?}: {claims:#?}"))
    }

    fn judge(m: JointMetrics, base: Option<&Baseline>, evidence: &Evidence) -> Vec<Claim> {
        claims(&[m], None, base, 1.0, evidence, &Status::Completed)
    }

    #[test]
    fn the_torque_claims_read_fail_on_a_chattering_run_and_state_their_factors() {
        // The 30 s default run's joint 1, rounded: kN m spikes, increments 6e4 × the ideal's.
        let chattering = JointMetrics {
            max_abs_tau_after_nm: Some(5108.0),
            std_dtau_after_nm: Some(4806.0),
            std_dtau_ideal_nm: Some(0.079),
            ..good()
        };
        let c = judge(chattering, None, &Evidence::default());
        let bound = find(&c, ClaimId::BoundedTorque);
        assert_eq!(bound.pass, Some(false));
        assert!(bound.claim.contains("≤ 2 × max |τ*|"), "{}", bound.claim);
        assert_eq!(bound.this_run, "63.9 × (5108/80.0 N m)");
        let smooth = find(&c, ClaimId::NoChattering);
        assert_eq!(smooth.pass, Some(false));
        assert!(smooth.claim.contains("≤ 10 × std(Δτ*)"), "{}", smooth.claim);
        // Exactly at the factors the claims still pass; just above, they fail.
        for (scale, pass) in [(1.0, true), (1.001, false)] {
            let edge = JointMetrics {
                max_abs_tau_after_nm: Some(TORQUE_BOUND_FACTOR * 80.0 * scale),
                std_dtau_after_nm: Some(CHATTER_FACTOR * 0.08 * scale),
                ..good()
            };
            let c = judge(edge, None, &Evidence::default());
            assert_eq!(find(&c, ClaimId::BoundedTorque).pass, Some(pass));
            assert_eq!(find(&c, ClaimId::NoChattering).pass, Some(pass));
        }
    }

    #[test]
    fn without_an_analytic_model_the_torque_claims_read_na_with_the_reason() {
        let refused = JointMetrics {
            max_abs_tau_ideal_nm: None,
            std_dtau_ideal_nm: None,
            ..good()
        };
        let evidence = Evidence {
            ideal_torque_missing: Some("joint 'elbow' has stiffness 1 N m/rad".into()),
            weights_missing: None,
        };
        let c = judge(refused, None, &evidence);
        for id in [ClaimId::BoundedTorque, ClaimId::NoChattering] {
            let claim = find(&c, id);
            assert_eq!(claim.pass, None);
            assert!(claim.this_run.contains("stiffness"), "{}", claim.this_run);
        }
        // A constant reference has no scale for the increments: n/a, not a division by 0.
        let still = JointMetrics {
            std_dtau_ideal_nm: Some(0.0),
            ..good()
        };
        let claim = find(
            &judge(still, None, &Evidence::default()),
            ClaimId::NoChattering,
        )
        .clone();
        assert_eq!(claim.pass, None);
        assert!(claim.this_run.contains("constant"), "{}", claim.this_run);
    }

    #[test]
    fn weights_that_grow_fail_and_missing_weights_say_why() {
        let mut growing = good();
        growing.set_weight_norms((100.0, 10.0), (104.0, 10.6));
        let c = judge(growing, None, &Evidence::default());
        let w = find(&c, ClaimId::WeightsSettle);
        assert_eq!(w.pass, Some(false), "‖w2‖ grew 6 %");
        assert_eq!(w.this_run, "W1 +4.0 %, w2 +6.0 %");
        let mut settled = good();
        settled.set_weight_norms((100.0, 10.0), (104.9, 9.0));
        let c = judge(settled, None, &Evidence::default());
        assert_eq!(find(&c, ClaimId::WeightsSettle).pass, Some(true));
        let none = JointMetrics {
            w1_norm_growth_last_quarter: None,
            w2_norm_growth_last_quarter: None,
            ..good()
        };
        let evidence = Evidence {
            ideal_torque_missing: None,
            weights_missing: Some("integrator has no weights".into()),
        };
        let w = find(&judge(none, None, &evidence), ClaimId::WeightsSettle).clone();
        assert_eq!(w.pass, None);
        assert_eq!(w.this_run, "n/a (integrator has no weights)");
    }

    #[test]
    fn the_end_of_run_tracking_is_judged_against_pd_alone() {
        let ours = good();
        let worse = Baseline {
            controller: "pd".into(),
            metrics: vec![JointMetrics {
                rms_e_end_rad: Some(1e-3),
                ..good()
            }],
            phases_rms_e_rad: None,
        };
        let c = judge(ours.clone(), Some(&worse), &Evidence::default());
        let end = find(&c, ClaimId::EndOfRun);
        assert_eq!(end.pass, Some(false), "1.7 mrad against PD's 1.0");
        assert!(end.claim.contains("t ≥ 3.6 s"), "{}", end.claim);
        assert_eq!(end.this_run, "1.700 vs 1.000 mrad");
        let c = judge(ours, None, &Evidence::default());
        let end = find(&c, ClaimId::EndOfRun);
        assert_eq!(end.pass, None);
        assert!(end.this_run.contains("no PD-alone baseline"));
    }

    #[test]
    fn too_little_evidence_reads_na_and_a_bad_run_reads_fail() {
        let short = vec![JointMetrics::default(); 2];
        let verdicts = claims(
            &short,
            None,
            None,
            1.0,
            &Evidence::default(),
            &Status::Completed,
        );
        assert!(verdicts.iter().all(|c| c.pass.is_none()), "{verdicts:#?}");
        let share = find(&verdicts, ClaimId::TauCShare);
        assert_eq!(share.pass, None);
        let bad = JointMetrics {
            rms_e_after_rad: Some(0.05),
            tau_c_share_after: Some(0.5),
            ..JointMetrics::default()
        };
        let verdicts = claims(
            &[bad.clone(), bad.clone(), bad],
            None,
            None,
            1.0,
            &Evidence::default(),
            &Status::Completed,
        );
        assert_eq!(verdicts.len(), 21, "seven claims for each of three joints");
        // The three old claims fail; the four new ones lack their evidence.
        let judged: Vec<&Claim> = verdicts.iter().filter(|c| c.pass.is_some()).collect();
        assert_eq!(judged.len(), 9, "{verdicts:#?}");
        assert!(
            judged.iter().all(|c| c.pass == Some(false)),
            "{verdicts:#?}"
        );
        assert_eq!(verdicts[20].joint, 3);
    }

    #[test]
    fn a_diverged_run_fails_every_claim_even_where_its_numbers_look_good() {
        let good = good();
        let diverged = Status::Diverged {
            step: 1500,
            t_s: 1.5,
            reason: "x".into(),
        };
        let base = baseline(&good);
        let ok = claims(
            std::slice::from_ref(&good),
            None,
            Some(&base),
            1.0,
            &Evidence::default(),
            &Status::Completed,
        );
        assert_eq!(ok.len(), 8);
        assert!(ok.iter().all(|c| c.pass == Some(true)), "{ok:#?}");
        let bad = claims(
            &[good],
            None,
            Some(&base),
            1.0,
            &Evidence::default(),
            &diverged,
        );
        assert!(bad.iter().all(|c| c.pass == Some(false)), "{bad:#?}");
        assert!(bad[0].this_run.starts_with("diverged at t = 1.500 s"));
    }

    #[test]
    fn every_claim_is_recognised_by_its_text_and_read_back_with_its_id() {
        let good = good();
        let th = TheoremCheck {
            bounds: crate::control::fel::TheoremBounds::default(),
            n_hidden: 200,
            alpha: 25.0,
            condition_11_rhs: 1.0,
            condition_11_holds: true,
            abs_s_c0_nm: None,
            hitting_time_bound_12_s: None,
            hitting_time_measured_s: None,
            design: None,
        };
        for end_window in [Some(3.6), None] {
            let m = JointMetrics {
                end_window_from_s: end_window,
                ..good.clone()
            };
            let base = baseline(&m);
            let all = claims(
                &[m],
                Some(std::slice::from_ref(&th)),
                Some(&base),
                1.0,
                &Evidence::default(),
                &Status::Completed,
            );
            let ids: Vec<ClaimId> = all.iter().map(|c| c.id).collect();
            assert_eq!(ids, ClaimId::ALL, "one claim of each id, in table order");
            for c in &all {
                assert_eq!(ClaimId::of_text(&c.claim), Some(c.id), "{}", c.claim);
                let json = serde_json::to_value(c).unwrap();
                assert!(json.get("id").is_none(), "summary.json keeps its keys");
                let back: Claim = serde_json::from_value(json).unwrap();
                assert_eq!(&back, c);
            }
        }
        assert!(ClaimId::of_text("something else").is_none());
    }
}
