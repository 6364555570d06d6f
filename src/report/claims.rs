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
    /// Long run (W): weight envelopes, last quarter ≤ 1.05 × second quarter
    /// ([`super::long_horizon`], runs of 60 s or more).
    LongWeights,
    /// Long run (τ): max |τ| after 1 s ≤ 2 × max |τ*|.
    LongTorque,
    /// Long run (e): RMS e over the last 10 s < 2 mrad.
    LongTracking,
    /// Long run (τc): the τc share of every second after the first < 10 %.
    LongTauCShare,
    /// Long run (Δτ): std(Δτ) after 1 s ≤ 10 × std(Δτ*).
    LongChatter,
}

impl ClaimId {
    /// The claims of a run with `[[phases]]` that has a frozen phase after a learning one,
    /// after those of [`ClaimId::ALL`].
    pub const PHASES: [ClaimId; 2] = [ClaimId::ModelLearned, ClaimId::ModelPredicts];

    /// The five long-run properties, per joint after the other claims, in runs of
    /// [`super::long_horizon::LONG_RUN_MIN_S`] or more.
    pub const LONG_RUN: [ClaimId; 5] = [
        ClaimId::LongWeights,
        ClaimId::LongTorque,
        ClaimId::LongTracking,
        ClaimId::LongTauCShare,
        ClaimId::LongChatter,
    ];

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
            ClaimId::LongWeights => "long run (W)",
            ClaimId::LongTorque => "long run (τ)",
            ClaimId::LongTracking => "long run (e)",
            ClaimId::LongTauCShare => "long run (τc)",
            ClaimId::LongChatter => "long run (Δτ)",
        }
    }

    /// The id of a claim's text as [`claims`] writes it (e.g. read from `summary.json`), or
    /// `None` for a text no claim has.
    pub fn of_text(text: &str) -> Option<ClaimId> {
        ClaimId::ALL
            .into_iter()
            .chain(ClaimId::PHASES)
            .chain(ClaimId::LONG_RUN)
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

/// The claims table as `smfel run` prints it, at most [`TABLE_WIDTH`] columns wide: one row
/// per claim, one column per joint (each cell the verdict, pass, FAIL or n/a, and this run's
/// figure without its parenthesised detail; nothing is cut), the paper's figure beside the
/// claim when it fits, joints in blocks when they do not fit side by side; then a one-line
/// verdict ("16 of 18 claims pass …"). The full texts, the paper's figures and thresholds
/// among them, are `summary.json`'s `claims` and `report.html`'s table.
#[derive(Debug, Clone, Copy)]
pub struct ClaimsTable<'a>(pub &'a [Claim]);

/// The widest line of a [`ClaimsTable`].
pub const TABLE_WIDTH: usize = 100;

/// The columns `text` takes on a terminal (combining marks such as the dot of q̇ take none).
fn width(text: &str) -> usize {
    text.chars()
        .filter(|c| !('\u{0300}'..='\u{036f}').contains(c))
        .count()
}

/// A claim's verdict as the tables print it.
fn verdict_word(pass: Option<bool>) -> &'static str {
    match pass {
        Some(true) => "pass",
        Some(false) => "FAIL",
        None => "n/a",
    }
}

/// `text` without a trailing parenthesised detail ("1.16 × (93.1/80.3 N m)" → "1.16 ×").
fn compact(text: &str) -> &str {
    match text.find(" (") {
        Some(i) if i > 0 => &text[..i],
        _ => text,
    }
}

impl std::fmt::Display for ClaimsTable<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use super::text::pad;
        let claims = self.0;
        // The claims in their order of first appearance, the joints in theirs.
        let mut ids: Vec<ClaimId> = Vec::new();
        let mut joints: Vec<u32> = Vec::new();
        for c in claims {
            if !ids.contains(&c.id) {
                ids.push(c.id);
            }
            if !joints.contains(&c.joint) {
                joints.push(c.joint);
            }
        }
        let find = |id: ClaimId, joint: u32| claims.iter().find(|c| c.id == id && c.joint == joint);
        let cell = |c: Option<&Claim>| match c {
            Some(c) => format!("{} {}", verdict_word(c.pass), compact(&c.this_run)),
            None => String::new(),
        };
        let cells: Vec<Vec<String>> = ids
            .iter()
            .map(|&id| joints.iter().map(|&j| cell(find(id, j))).collect())
            .collect();
        let label_w = ids
            .iter()
            .map(|id| width(id.lead()))
            .max()
            .unwrap_or(0)
            .max(5);
        let cell_w = cells
            .iter()
            .flatten()
            .map(|c| width(c))
            .chain(joints.iter().map(|j| width(&format!("joint {j}"))))
            .max()
            .unwrap_or(0);
        let paper = |id: ClaimId| {
            claims
                .iter()
                .find(|c| c.id == id)
                .map(|c| c.paper.as_str())
                .unwrap_or_default()
        };
        let paper_w = ids
            .iter()
            .map(|&id| width(paper(id)))
            .max()
            .unwrap_or(0)
            .max(5);
        let fits = |with_paper: bool, n: usize| {
            label_w + if with_paper { 2 + paper_w } else { 0 } + n * (2 + cell_w) <= TABLE_WIDTH
        };
        let with_paper = fits(true, joints.len());
        let per_block = (1..=joints.len().max(1))
            .rev()
            .find(|&n| fits(with_paper, n))
            .unwrap_or(1);
        for (b, block) in (0..joints.len())
            .collect::<Vec<_>>()
            .chunks(per_block)
            .enumerate()
        {
            if b > 0 {
                writeln!(f)?;
            }
            let mut line = pad("claim", label_w);
            if with_paper {
                line += &format!("  {}", pad("paper", paper_w));
            }
            for &k in block {
                line += &format!("  {}", pad(&format!("joint {}", joints[k]), cell_w));
            }
            writeln!(f, "{}", line.trim_end())?;
            for (i, &id) in ids.iter().enumerate() {
                let mut line = pad(id.lead(), label_w);
                if with_paper {
                    line += &format!("  {}", pad(paper(id), paper_w));
                }
                for &k in block {
                    line += &format!("  {}", pad(&cells[i][k], cell_w));
                }
                writeln!(f, "{}", line.trim_end())?;
            }
        }
        writeln!(f, "{}", Verdict(claims))
    }
}

/// The one-line verdict of a run's claims: "16 of 18 claims pass; FAIL: condition (11)
/// (joints 1, 2)", with the n/a count when there are any.
#[derive(Debug, Clone, Copy)]
pub struct Verdict<'a>(pub &'a [Claim]);

impl std::fmt::Display for Verdict<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let claims = self.0;
        let count = |v: Option<bool>| claims.iter().filter(|c| c.pass == v).count();
        write!(f, "{} of {} claims pass", count(Some(true)), claims.len())?;
        let na = count(None);
        if na > 0 {
            write!(f, ", {na} n/a")?;
        }
        let mut failed: Vec<(ClaimId, Vec<u32>)> = Vec::new();
        for c in claims.iter().filter(|c| c.pass == Some(false)) {
            match failed.iter_mut().find(|(id, _)| *id == c.id) {
                Some((_, joints)) => joints.push(c.joint),
                None => failed.push((c.id, vec![c.joint])),
            }
        }
        if !failed.is_empty() {
            // Which joints, or how many when the list would not fit the table's width.
            let list = |named: bool| -> String {
                let items: Vec<String> = failed
                    .iter()
                    .map(|(id, joints)| {
                        let noun = if joints.len() == 1 { "joint" } else { "joints" };
                        if named {
                            let joints: Vec<String> = joints.iter().map(u32::to_string).collect();
                            format!("{id} ({noun} {})", joints.join(", "))
                        } else {
                            format!("{id} ({} {noun})", joints.len())
                        }
                    })
                    .collect();
                items.join("; ")
            };
            let head = width(&format!(
                "{} of {} claims pass",
                count(Some(true)),
                claims.len()
            ));
            let named = list(true);
            let fits = head + 8 + width(&named) + if na > 0 { 8 } else { 0 } <= TABLE_WIDTH;
            write!(f, "; FAIL: {}", if fits { named } else { list(false) })?;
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

/// `v` rounded to four significant digits, written as briefly as it reads back (300 stays
/// "300", 25 "25", a derived 1.2952177960303877 becomes "1.295").
fn sig4_short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let scale = 10f64.powi(3 - v.abs().log10().floor() as i32);
    format!("{}", (v * scale).round() / scale)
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
                this_run: format!("α = {} vs {:.4e}", sig4_short(t.alpha), t.condition_11_rhs),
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
mod tests;
