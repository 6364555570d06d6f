//! What a run leaves behind: the per-step CSV rows, streaming metrics, and the summary.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::control::smfel::{NetworkWeights, TheoremBounds};
use crate::control::{ControlInput, ControlOutput};
use crate::sim::Status;

/// One row of `trajectory.csv`: the state at the start of a control step and the torques
/// applied over it. Angles in rad, rates in rad/s, torques in N m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Row {
    pub t: f64,
    pub q1: f64,
    pub q2: f64,
    pub dq1: f64,
    pub dq2: f64,
    pub q_des1: f64,
    pub q_des2: f64,
    pub dq_des1: f64,
    pub dq_des2: f64,
    pub e1: f64,
    pub e2: f64,
    pub de1: f64,
    pub de2: f64,
    pub tau_c1: f64,
    pub tau_c2: f64,
    pub tau_n1: f64,
    pub tau_n2: f64,
    pub tau1: f64,
    pub tau2: f64,
    pub s_p1: f64,
    pub s_p2: f64,
}

/// The CSV header, in column order.
pub const COLUMNS: [&str; 21] = [
    "t", "q1", "q2", "dq1", "dq2", "q_des1", "q_des2", "dq_des1", "dq_des2", "e1", "e2", "de1",
    "de2", "tau_c1", "tau_c2", "tau_n1", "tau_n2", "tau1", "tau2", "s_p1", "s_p2",
];

impl Row {
    /// Builds a row; s_p = ė + λ e (3).
    pub fn new(input: &ControlInput, out: &ControlOutput, lambda: &Vector2<f64>) -> Self {
        let (e, de) = (input.e(), input.de());
        let s_p = de + lambda.component_mul(&e);
        Row {
            t: input.t_s,
            q1: input.q[0],
            q2: input.q[1],
            dq1: input.dq[0],
            dq2: input.dq[1],
            q_des1: input.q_des[0],
            q_des2: input.q_des[1],
            dq_des1: input.dq_des[0],
            dq_des2: input.dq_des[1],
            e1: e[0],
            e2: e[1],
            de1: de[0],
            de2: de[1],
            tau_c1: out.tau_c[0],
            tau_c2: out.tau_c[1],
            tau_n1: out.tau_n[0],
            tau_n2: out.tau_n[1],
            tau1: out.tau[0],
            tau2: out.tau[1],
            s_p1: s_p[0],
            s_p2: s_p[1],
        }
    }

    /// Joint `j`'s (e, ė, τc, τ, s_p).
    pub fn joint(&self, j: usize) -> JointSample {
        if j == 0 {
            JointSample {
                e: self.e1,
                de: self.de1,
                tau_c: self.tau_c1,
                tau: self.tau1,
                s_p: self.s_p1,
            }
        } else {
            JointSample {
                e: self.e2,
                de: self.de2,
                tau_c: self.tau_c2,
                tau: self.tau2,
                s_p: self.s_p2,
            }
        }
    }
}

/// One joint's part of a [`Row`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct JointSample {
    pub e: f64,
    pub de: f64,
    pub tau_c: f64,
    pub tau: f64,
    pub s_p: f64,
}

/// A failed write, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// The OS error.
    #[source]
    pub source: std::io::Error,
}

/// Something that takes the rows of a run as they are produced.
pub trait Recorder {
    /// Takes one row.
    fn record(&mut self, row: &Row) -> Result<(), WriteError>;
}

impl Recorder for () {
    fn record(&mut self, _row: &Row) -> Result<(), WriteError> {
        Ok(())
    }
}

impl<A: Recorder, B: Recorder> Recorder for (A, B) {
    fn record(&mut self, row: &Row) -> Result<(), WriteError> {
        self.0.record(row)?;
        self.1.record(row)
    }
}

impl<R: Recorder + ?Sized> Recorder for &mut R {
    fn record(&mut self, row: &Row) -> Result<(), WriteError> {
        (**self).record(row)
    }
}

/// Streams rows to a CSV file (buffered; numbers at full round-trip precision).
#[derive(Debug)]
pub struct CsvRecorder {
    path: PathBuf,
    writer: Option<csv::Writer<File>>,
}

impl CsvRecorder {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self, WriteError> {
        let err = |source| WriteError {
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(err)?;
        let writer = csv::WriterBuilder::new()
            .has_headers(true)
            .buffer_capacity(1 << 16)
            .from_writer(file);
        Ok(CsvRecorder {
            path: path.to_path_buf(),
            writer: Some(writer),
        })
    }

    fn csv_err(&self, e: csv::Error) -> WriteError {
        let source = match e.into_kind() {
            csv::ErrorKind::Io(io) => io,
            other => std::io::Error::other(format!("{other:?}")),
        };
        WriteError {
            path: self.path.clone(),
            source,
        }
    }

    /// Flushes and closes the file (also syncing it to disk). Idempotent.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        if let Some(writer) = self.writer.take() {
            let file = writer.into_inner().map_err(|e| WriteError {
                path: self.path.clone(),
                source: std::io::Error::new(e.error().kind(), e.error().to_string()),
            })?;
            file.sync_all()
                .or_else(ignore_unsupported)
                .map_err(|source| WriteError {
                    path: self.path.clone(),
                    source,
                })?;
        }
        Ok(())
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// `fsync` on a character device such as /dev/full reports EINVAL; that is not a data loss.
fn ignore_unsupported(e: std::io::Error) -> std::io::Result<()> {
    if e.kind() == std::io::ErrorKind::InvalidInput {
        Ok(())
    } else {
        Err(e)
    }
}

impl Recorder for CsvRecorder {
    fn record(&mut self, row: &Row) -> Result<(), WriteError> {
        let result = match self.writer.as_mut() {
            Some(w) => w.serialize(row),
            None => return Ok(()),
        };
        result.map_err(|e| self.csv_err(e))
    }
}

impl Drop for CsvRecorder {
    fn drop(&mut self) {
        // Every exit path flushes; errors were already reported by `finish` where it mattered.
        let _ = self.finish();
    }
}

/// Per-joint metrics of a run (see the README for the definitions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointMetrics {
    /// RMS of e for t ≥ transient_s (rad).
    pub rms_e_after_rad: Option<f64>,
    /// max |e| for t ≥ transient_s (rad).
    pub max_abs_e_after_rad: Option<f64>,
    /// RMS(τc) / RMS(τ) for t ≥ transient_s.
    pub tau_c_share_after: Option<f64>,
    /// RMS(τ) for t ≥ transient_s (N m).
    pub rms_tau_after_nm: Option<f64>,
    /// max |τc| for t ≥ transient_s (N m): the largest residual spike of the PD torque.
    pub max_abs_tau_c_after_nm: Option<f64>,
    /// The elimination threshold elim_fraction · RMS(τ for t ≥ transient_s) (N m); over the
    /// whole run when the run ends before transient_s.
    pub elimination_threshold_nm: f64,
    /// Start of the first window of `metrics.window_s` from which the RMS of τc in every
    /// window up to the end of the run stays at or below the threshold (s); null if the last
    /// window is above it.
    pub tau_c_eliminated_from_s: Option<f64>,
    /// When the reaching phase starts: the first step with |s_c| > δ (s).
    pub reaching_start_s: Option<f64>,
    /// s_c = τc at the reaching start (N m).
    pub s_c_at_reaching_start_nm: Option<f64>,
    /// Hitting time of s_c = 0: time from the reaching start to the first step at which s_c
    /// has changed sign (s).
    pub hitting_time_s: Option<f64>,
    /// RMS of s_p for t < transient_s (rad/s).
    pub rms_s_p_before: Option<f64>,
    /// RMS of s_p for t ≥ transient_s (rad/s).
    pub rms_s_p_after: Option<f64>,
    /// max |s_c − kD s_p| over the run, how well (20) holds in the log (N m).
    pub max_abs_s_c_minus_kd_s_p_nm: f64,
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
}

/// Streaming metrics over a run's rows; memory is one number per window and joint, reserved
/// up front, so recording allocates nothing (for runs of up to a million windows).
#[derive(Debug, Clone)]
pub struct Metrics {
    joints: [JointAcc; 2],
    transient_s: f64,
    elim_fraction: f64,
    delta: f64,
    kd: Vector2<f64>,
    dt_s: f64,
    window_len: u64,
    rows: u64,
}

impl Metrics {
    /// Metrics for a run of `steps` control steps under `config`.
    pub fn new(config: &Config, steps: u64) -> Self {
        let window_len = ((config.metrics.window_s / config.sim.dt_s).round() as u64).max(1);
        // Each joint reserves its own windows (a clone would drop the reserved capacity), up
        // to a million; beyond that (runs of days) the vector grows, rarely and amortized.
        let windows = (steps.div_ceil(window_len) as usize + 1).min(1 << 20);
        let joint = || JointAcc {
            window_rms: Vec::with_capacity(windows),
            ..JointAcc::default()
        };
        Metrics {
            joints: [joint(), joint()],
            transient_s: config.metrics.transient_s,
            elim_fraction: config.metrics.elim_fraction,
            delta: config.nn.delta,
            kd: Vector2::from(config.pd.kd),
            dt_s: config.sim.dt_s,
            window_len,
            rows: 0,
        }
    }

    /// The metrics of the rows seen so far.
    pub fn finish(&self) -> [JointMetrics; 2] {
        [0, 1].map(|j| self.joint_metrics(j))
    }

    fn joint_metrics(&self, j: usize) -> JointMetrics {
        let a = &self.joints[j];
        let after = a.n_after > 0;
        let rms = |sum: f64, n: u64| (sum / n as f64).sqrt();
        let rms_tau_after = after.then(|| rms(a.sum_t2_after, a.n_after));
        let tau_scale = rms_tau_after.unwrap_or_else(|| rms(a.sum_t2_all, a.n_all.max(1)));
        let threshold = self.elim_fraction * tau_scale;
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
            tau_c_share_after: after.then(|| (a.sum_tc2_after / a.sum_t2_after).sqrt()),
            rms_tau_after_nm: rms_tau_after,
            max_abs_tau_c_after_nm: after.then_some(a.max_tc_after),
            elimination_threshold_nm: threshold,
            tau_c_eliminated_from_s: eliminated_from,
            reaching_start_s: a.reach.map(|r| r.0),
            s_c_at_reaching_start_nm: a.reach.map(|r| r.1),
            hitting_time_s: a.hit,
            rms_s_p_before: (a.n_before > 0).then(|| rms(a.sum_sp2_before, a.n_before)),
            rms_s_p_after: after.then(|| rms(a.sum_sp2_after, a.n_after)),
            max_abs_s_c_minus_kd_s_p_nm: a.max_identity,
        }
    }
}

impl Recorder for Metrics {
    fn record(&mut self, row: &Row) -> Result<(), WriteError> {
        let after = row.t >= self.transient_s - 1e-12;
        let window_end = (self.rows + 1) % self.window_len == 0;
        for j in 0..2 {
            let s = row.joint(j);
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
            } else {
                a.n_before += 1;
                a.sum_sp2_before += sp2;
            }
            a.window_sum += s.tau_c * s.tau_c;
            if window_end {
                a.window_rms
                    .push((a.window_sum / self.window_len as f64).sqrt());
                a.window_sum = 0.0;
            }
            let s_c = s.tau_c;
            match (a.reach, a.hit) {
                (None, _) if s_c.abs() > self.delta => a.reach = Some((row.t, s_c)),
                (Some((t0, s0)), None) if s_c * s0 <= 0.0 => a.hit = Some(row.t - t0),
                _ => {}
            }
            a.max_identity = a.max_identity.max((s_c - self.kd[j] * s.s_p).abs());
        }
        self.rows += 1;
        Ok(())
    }
}

/// Theorem 2.2 checked against the bounds measured along a run, for one joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TheoremCheck {
    /// The measured bounds (5)–(7).
    pub bounds: TheoremBounds,
    /// Hidden neurons n.
    pub n_hidden: usize,
    /// α.
    pub alpha: f64,
    /// Right-hand side of (11): n B_A B_W1 B_Ẋ B_W2 + B_τ̇.
    pub condition_11_rhs: f64,
    /// Whether α exceeded it, i.e. the theorem's sufficient condition held.
    pub condition_11_holds: bool,
    /// |s_c(0)|, taken at the reaching start (N m).
    pub abs_s_c0_nm: Option<f64>,
    /// Bound (12) on the hitting time with the corrected denominator
    /// α − (n B_A B_W2 B_W1 B_Ẋ + B_τ̇); null when (11) fails and the bound says nothing.
    pub hitting_time_bound_12_s: Option<f64>,
    /// The measured hitting time (s).
    pub hitting_time_measured_s: Option<f64>,
}

impl TheoremCheck {
    /// Builds the check from the measured bounds and the joint's metrics.
    pub fn new(bounds: TheoremBounds, n_hidden: usize, alpha: f64, metrics: &JointMetrics) -> Self {
        let rhs = n_hidden as f64 * bounds.b_a * bounds.b_w1 * bounds.b_xdot * bounds.b_w2
            + bounds.b_taudot;
        let holds = alpha > rhs;
        let s0 = metrics.s_c_at_reaching_start_nm.map(f64::abs);
        TheoremCheck {
            bounds,
            n_hidden,
            alpha,
            condition_11_rhs: rhs,
            condition_11_holds: holds,
            abs_s_c0_nm: s0,
            hitting_time_bound_12_s: if holds {
                s0.map(|s| s / (alpha - rhs))
            } else {
                None
            },
            hitting_time_measured_s: metrics.hitting_time_s,
        }
    }
}

/// One line of the claims table: a claim of the paper, and what this run shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// What is claimed.
    pub claim: String,
    /// Joint (1 or 2).
    pub joint: u8,
    /// The paper's figure or wording.
    pub paper: String,
    /// This run's figure.
    pub this_run: String,
    /// Whether the run supports the claim; null when the run is too short to tell.
    pub pass: Option<bool>,
}

fn fmt_opt(v: Option<f64>, scale: f64, unit: &str, digits: usize) -> String {
    match v {
        Some(v) => format!("{:.*} {unit}", digits, v * scale),
        None => "n/a".into(),
    }
}

/// The paper's claims for one run, judged from its metrics.
pub fn claims(
    metrics: &[JointMetrics; 2],
    theorem: Option<&[TheoremCheck; 2]>,
    baseline: Option<&Baseline>,
    transient_s: f64,
) -> Vec<Claim> {
    let mut out = Vec::new();
    for (j, m) in metrics.iter().enumerate() {
        let joint = j as u8 + 1;
        out.push(Claim {
            claim: "τc eliminated after a short transient".into(),
            joint,
            paper: "≈ 0.25 s".into(),
            this_run: fmt_opt(m.tau_c_eliminated_from_s, 1.0, "s", 3),
            pass: Some(m.tau_c_eliminated_from_s.is_some_and(|t| t < 1.0)),
        });
        out.push(Claim {
            claim: format!("RMS(τc)/RMS(τ) for t ≥ {transient_s} s"),
            joint,
            paper: "≈ 0 (< 10 %)".into(),
            this_run: fmt_opt(m.tau_c_share_after, 100.0, "%", 2),
            pass: m.tau_c_share_after.map(|s| s < 0.10),
        });
        out.push(Claim {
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
                claim: "condition (11): α > n B_A B_W1 B_Ẋ B_W2 + B_τ̇".into(),
                joint,
                paper: "sufficient for finite-time s_c = 0".into(),
                this_run: format!("α = {} vs {:.4e}", t.alpha, t.condition_11_rhs),
                pass: Some(t.condition_11_holds),
            });
        }
    }
    out
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// smfel's version.
    pub smfel_version: String,
    /// `mj_version()`.
    pub mujoco_version: i32,
    /// The model file.
    pub model: PathBuf,
    /// "mujoco" or "analytic".
    pub plant: String,
    /// How the run ended.
    pub status: Status,
    /// Rows in trajectory.csv.
    pub rows: u64,
    /// Simulated time covered by the rows (s).
    pub simulated_s: f64,
    /// The full resolved configuration.
    pub config: Config,
    /// Initial weights per joint (smfel controller only).
    pub initial_weights: Option<Vec<NetworkWeights>>,
    /// Final weights per joint (smfel controller only).
    pub final_weights: Option<Vec<NetworkWeights>>,
    /// Per-joint metrics.
    pub metrics: Vec<JointMetrics>,
    /// Theorem 2.2 per joint (smfel controller only).
    pub theorem: Option<Vec<TheoremCheck>>,
    /// The classical alternative on the same plant and reference: PD alone with the same
    /// gains (smfel runs that completed only).
    pub baseline: Option<Baseline>,
    /// The paper's claims and this run's verdicts.
    pub claims: Vec<Claim>,
}

/// Metrics of the comparison run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Baseline {
    /// The comparison controller ("pd").
    pub controller: String,
    /// Its per-joint metrics.
    pub metrics: Vec<JointMetrics>,
}

impl Summary {
    /// Writes the summary as pretty JSON, atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> Result<(), WriteError> {
        let tmp = path.with_extension("json.tmp");
        let err = |p: &Path| {
            let p = p.to_path_buf();
            move |source| WriteError { path: p, source }
        };
        let mut text = serde_json::to_vec_pretty(self).map_err(|e| WriteError {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        })?;
        text.push(b'\n');
        let mut file = File::create(&tmp).map_err(err(&tmp))?;
        file.write_all(&text).map_err(err(&tmp))?;
        file.sync_all().map_err(err(&tmp))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(err(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, e: f64, tau_c: f64, tau: f64) -> Row {
        Row {
            t,
            q1: 0.0,
            q2: 0.0,
            dq1: 0.0,
            dq2: 0.0,
            q_des1: e,
            q_des2: 0.0,
            dq_des1: 0.0,
            dq_des2: 0.0,
            e1: e,
            e2: 0.0,
            de1: 0.0,
            de2: 0.0,
            tau_c1: tau_c,
            tau_c2: 0.0,
            tau_n1: tau_c - tau,
            tau_n2: -1.0,
            tau1: tau,
            tau2: 1.0,
            s_p1: tau_c / 100.0,
            s_p2: 0.0,
        }
    }

    fn metrics_of(rows: impl Iterator<Item = Row>, steps: u64) -> [JointMetrics; 2] {
        let config = Config::default_preset();
        let mut m = Metrics::new(&config, steps);
        for r in rows {
            m.record(&r).unwrap();
        }
        m.finish()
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
        assert!(m.max_abs_s_c_minus_kd_s_p_nm < 1e-12);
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
    fn short_runs_have_no_after_transient_metrics_and_na_claims() {
        let rows = (0..100).map(|k| row(k as f64 * 1e-3, 0.0, 1.0, 2.0));
        let m = metrics_of(rows, 100);
        assert_eq!(m[0].rms_e_after_rad, None);
        let claims = claims(&m, None, None, 1.0);
        let share = claims
            .iter()
            .find(|c| c.claim.starts_with("RMS(τc)"))
            .unwrap();
        assert_eq!(share.pass, None);
    }

    #[test]
    fn theorem_condition_and_corrected_bound() {
        let bounds = TheoremBounds {
            b_x: 1.0,
            b_xdot: 2.0,
            b_w1: 3.0,
            b_w2: 0.5,
            b_a: 1.0,
            b_taudot: 10.0,
        };
        let m = JointMetrics {
            s_c_at_reaching_start_nm: Some(-6.0),
            hitting_time_s: Some(0.01),
            ..metrics_of(std::iter::empty(), 1)[0].clone()
        };
        // rhs = 5 · 1 · 3 · 2 · 0.5 + 10 = 25.
        let held = TheoremCheck::new(bounds, 5, 40.0, &m);
        assert_eq!(held.condition_11_rhs, 25.0);
        assert!(held.condition_11_holds);
        assert_eq!(held.hitting_time_bound_12_s, Some(6.0 / 15.0));
        let failed = TheoremCheck::new(bounds, 5, 20.0, &m);
        assert!(!failed.condition_11_holds);
        assert_eq!(failed.hitting_time_bound_12_s, None);
    }
}
