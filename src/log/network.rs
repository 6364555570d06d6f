//! What the networks do along a run: `network.csv` ([`NetworkLog`], the controller's
//! diagnostics per step, e.g. [`crate::control::fel::NETWORK_DIAGNOSTICS`]) and their summary
//! ([`NetworkStats`], the `network` key of `summary.json`). Both are observers that read the
//! diagnostics a controller writes into its [`crate::control::ControlOutput`]; neither
//! allocates per step.

use std::fs::File;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::window::Window;
use crate::sim::{Observer, Step, WriteError};

/// The header of `network.csv`: `t`, then each diagnostic for joints 1..N (`name_j`).
pub fn network_columns(dof: usize, names: &[&str]) -> Vec<String> {
    let mut out = vec!["t".to_string()];
    for name in names {
        for j in 1..=dof {
            out.push(format!("{name}{j}"));
        }
    }
    out
}

/// Streams a controller's diagnostics to a CSV file, one row per control step, numbers at
/// full round-trip precision (as `trajectory.csv`).
#[derive(Debug)]
pub struct NetworkLog {
    path: PathBuf,
    writer: Option<csv::Writer<File>>,
}

impl NetworkLog {
    /// Writes the log into an open `file` (named `path` in messages), header first.
    pub fn from_file(
        file: File,
        path: &Path,
        dof: usize,
        names: &[&str],
    ) -> Result<Self, WriteError> {
        let mut writer = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_writer(file);
        writer
            .write_record(network_columns(dof, names))
            .map_err(|e| crate::log::csv::error(path, e))?;
        Ok(NetworkLog {
            path: path.to_path_buf(),
            writer: Some(writer),
        })
    }

    /// Flushes, syncs and closes the file. Idempotent.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        match self.writer.take() {
            Some(writer) => super::csv::close(writer, &self.path),
            None => Ok(()),
        }
    }

    fn write_step(w: &mut csv::Writer<File>, step: &Step<'_>) -> csv::Result<()> {
        let mut buf = ryu::Buffer::new();
        w.write_field(buf.format(step.input.t_s))?;
        for k in 0..step.output.diagnostic_names().len() {
            for &v in step.output.diagnostic(k).iter() {
                w.write_field(buf.format(v))?;
            }
        }
        w.write_record(None::<&[u8]>)
    }
}

impl Observer for NetworkLog {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        let result = match self.writer.as_mut() {
            Some(w) => Self::write_step(w, step),
            None => return Ok(()),
        };
        result.map_err(|e| crate::log::csv::error(&self.path, e))
    }
}

impl Drop for NetworkLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// What [`NetworkStats`] needs to know about the run.
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkParams {
    /// Start of "after the transient" (s), `metrics.transient_s`.
    pub transient_s: f64,
    /// When the weights freeze (s), `nn.freeze_after_s`.
    pub freeze_after_s: Option<f64>,
    /// Number of control steps of the run; the last quarter starts at step ⌊3·steps/4⌋.
    pub steps: u64,
    /// The saturation threshold the controller used (relative to B_A), for the record.
    pub saturation_threshold: f64,
}

/// The summary's `network` key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkSummary {
    /// A hidden neuron counts as saturated when f'(·) < this · B_A.
    pub saturation_threshold: f64,
    /// When the weights froze (s), if they did.
    pub freeze_after_s: Option<f64>,
    /// Per joint, joint 1 first.
    pub joints: Vec<NetworkJoint>,
}

/// One joint's network over a run. "After" means t ≥ `metrics.transient_s`; the learning part
/// is after the transient and before the freeze (the whole of "after" when nothing freezes),
/// the frozen part from the freeze to the end. `None` where a part has no steps.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NetworkJoint {
    /// Mean over the steps after the transient of the fraction of saturated hidden neurons.
    pub mean_saturated_fraction_after: Option<f64>,
    /// Mean of Σ A_i w2_i² after the transient.
    pub mean_sum_a_w2_sq_after: Option<f64>,
    /// RMS per step of the learning part of the change of τn after the transient (N m).
    pub rms_dtau_n_weights_after_nm: Option<f64>,
    /// RMS per step of the input part of the change of τn after the transient (N m).
    pub rms_dtau_n_inputs_after_nm: Option<f64>,
    /// max |Δτn − (learning part + input part)| over the run: rounding only (N m).
    pub max_abs_split_residual_nm: Option<f64>,
    /// ‖W1‖ (Frobenius) at the last step.
    pub final_w1_norm: Option<f64>,
    /// ‖W2‖ at the last step.
    pub final_w2_norm: Option<f64>,
    /// The output bias w2_{n+1} at the last step (N m).
    pub final_w2_bias_nm: Option<f64>,
    /// ‖W1‖ at the first step of the last quarter of the run.
    pub w1_norm_last_quarter_start: Option<f64>,
    /// ‖W2‖ at the first step of the last quarter of the run.
    pub w2_norm_last_quarter_start: Option<f64>,
    /// ‖W1‖ growth over the last quarter: final − at its start.
    pub w1_norm_growth_last_quarter: Option<f64>,
    /// ‖W2‖ growth over the last quarter: final − at its start.
    pub w2_norm_growth_last_quarter: Option<f64>,
    /// RMS of e in the learning part (rad).
    pub learning_rms_e_rad: Option<f64>,
    /// RMS of e in the frozen part (rad).
    pub frozen_rms_e_rad: Option<f64>,
    /// RMS(τc)/RMS(τ) in the learning part.
    pub learning_tau_c_share: Option<f64>,
    /// RMS(τc)/RMS(τ) in the frozen part.
    pub frozen_tau_c_share: Option<f64>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    n_after: u64,
    sat: f64,
    saw2: f64,
    n_split: u64,
    weights2: f64,
    inputs2: f64,
    residual: f64,
    any_split: bool,
    final_norms: Option<(f64, f64, f64)>,
    quarter: Option<(f64, f64)>,
    learning: Window,
    frozen: Window,
}

/// Indices of the diagnostics the stats read.
#[derive(Debug, Clone, Copy)]
struct Index {
    sat: usize,
    saw2: usize,
    whole: usize,
    weights: usize,
    inputs: usize,
    w1: usize,
    w2: usize,
    bias: usize,
}

/// Streaming summary of [`crate::control::fel::NETWORK_DIAGNOSTICS`].
#[derive(Debug, Clone)]
pub struct NetworkStats {
    params: NetworkParams,
    index: Index,
    tau_c: Option<usize>,
    joints: Vec<Acc>,
}

impl NetworkStats {
    /// Stats over a run of `dof` joints whose controller writes the diagnostics `names`
    /// (`None` when they are not the network's) and τc in channel `tau_c`.
    pub fn new(
        params: NetworkParams,
        dof: usize,
        names: &[&str],
        tau_c: Option<usize>,
    ) -> Option<Self> {
        let at = |name: &str| names.iter().position(|n| *n == name);
        let index = Index {
            sat: at("saturated_fraction")?,
            saw2: at("sum_a_w2_sq")?,
            whole: at("dtau_n")?,
            weights: at("dtau_n_weights")?,
            inputs: at("dtau_n_inputs")?,
            w1: at("w1_norm")?,
            w2: at("w2_norm")?,
            bias: at("w2_bias")?,
        };
        Some(NetworkStats {
            params,
            index,
            tau_c,
            joints: vec![Acc::default(); dof],
        })
    }

    /// The summary of the steps seen.
    pub fn finish(&self) -> NetworkSummary {
        let mean = |sum: f64, n: u64| (n > 0).then(|| sum / n as f64);
        let rms = |sum: f64, n: u64| mean(sum, n).map(f64::sqrt);
        let joints = self
            .joints
            .iter()
            .map(|a| {
                let fin = a.final_norms;
                let growth = |k: usize| match (fin, a.quarter) {
                    (Some(f), Some(q)) => Some([f.0, f.1][k] - [q.0, q.1][k]),
                    _ => None,
                };
                NetworkJoint {
                    mean_saturated_fraction_after: mean(a.sat, a.n_after),
                    mean_sum_a_w2_sq_after: mean(a.saw2, a.n_after),
                    rms_dtau_n_weights_after_nm: rms(a.weights2, a.n_split),
                    rms_dtau_n_inputs_after_nm: rms(a.inputs2, a.n_split),
                    max_abs_split_residual_nm: a.any_split.then_some(a.residual),
                    final_w1_norm: fin.map(|f| f.0),
                    final_w2_norm: fin.map(|f| f.1),
                    final_w2_bias_nm: fin.map(|f| f.2),
                    w1_norm_last_quarter_start: a.quarter.map(|q| q.0),
                    w2_norm_last_quarter_start: a.quarter.map(|q| q.1),
                    w1_norm_growth_last_quarter: growth(0),
                    w2_norm_growth_last_quarter: growth(1),
                    learning_rms_e_rad: a.learning.rms_e(),
                    frozen_rms_e_rad: a.frozen.rms_e(),
                    learning_tau_c_share: a.learning.tau_c_share(),
                    frozen_tau_c_share: a.frozen.tau_c_share(),
                }
            })
            .collect();
        NetworkSummary {
            saturation_threshold: self.params.saturation_threshold,
            freeze_after_s: self.params.freeze_after_s,
            joints,
        }
    }
}

impl Observer for NetworkStats {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        let t = step.input.t_s;
        let after = t >= self.params.transient_s;
        let frozen = self.params.freeze_after_s.is_some_and(|f| t >= f);
        let quarter = step.k == self.params.steps * 3 / 4;
        let d = |k: usize, j: usize| step.output.diagnostic(k)[j];
        let ix = self.index;
        for (j, a) in self.joints.iter_mut().enumerate() {
            let (whole, weights, inputs) = (d(ix.whole, j), d(ix.weights, j), d(ix.inputs, j));
            if whole.is_finite() {
                a.any_split = true;
                a.residual = a.residual.max((whole - weights - inputs).abs());
                if after {
                    a.n_split += 1;
                    a.weights2 += weights * weights;
                    a.inputs2 += inputs * inputs;
                }
            }
            if after {
                a.n_after += 1;
                a.sat += d(ix.sat, j);
                a.saw2 += d(ix.saw2, j);
            }
            let norms = (d(ix.w1, j), d(ix.w2, j), d(ix.bias, j));
            a.final_norms = Some(norms);
            if quarter {
                a.quarter = Some((norms.0, norms.1));
            }
            if after || frozen {
                let part = if frozen {
                    &mut a.frozen
                } else {
                    &mut a.learning
                };
                let e = step.input.e[j];
                let tc = self.tau_c.map_or(0.0, |k| step.output.channel(k)[j]);
                let tau = step.applied[j];
                part.push(e, tc, tau);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::DVector;

    use super::*;
    use crate::control::fel::NETWORK_DIAGNOSTICS;
    use crate::control::{ControlInput, ControlOutput, FEL_CHANNELS};

    /// Four steps of one joint, worked by hand: transient until t = 1, frozen from t = 2, the
    /// last quarter from step ⌊3·3/4⌋ = 2 (a run planned for 3 steps that the test feeds 4).
    #[test]
    fn network_stats_by_hand() {
        let params = NetworkParams {
            transient_s: 1.0,
            freeze_after_s: Some(2.0),
            steps: 3,
            saturation_threshold: 0.01,
        };
        let mut stats = NetworkStats::new(params, 1, NETWORK_DIAGNOSTICS, Some(0)).unwrap();
        let mut input = ControlInput::new(1, 1.0);
        let mut out = ControlOutput::new(1, FEL_CHANNELS).with_diagnostics(NETWORK_DIAGNOSTICS);
        let s_p = DVector::zeros(1);
        // (t, e, τc, τ, saturated, Σ A w2², Δτn, learning part, input part, ‖W1‖, ‖W2‖)
        let rows = [
            (
                0.0,
                9.0,
                9.0,
                9.0,
                0.0,
                9.0,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                1.0,
                1.0,
            ),
            (1.0, 0.3, 1.0, 2.0, 0.2, 2.0, 0.5, 0.25, 0.25, 2.0, 3.0),
            (2.0, 0.4, 0.0, 4.0, 0.4, 0.0, -1.0, 0.0, -1.0, 2.0, 3.0),
            (3.0, 0.0, 3.0, 4.0, 0.6, 1.0, 2.0, 0.0, 2.0, 2.5, 3.5),
        ];
        for (k, r) in rows.iter().enumerate() {
            input.t_s = r.0;
            input.e[0] = r.1;
            out.channel_mut(0)[0] = r.2;
            out.tau[0] = r.3;
            let values = [r.4, r.5, r.6, r.7, r.8, r.9, r.10, -0.5];
            let (_, _, diag) = out.all_mut();
            for (d, v) in diag.iter_mut().zip(values) {
                d[0] = v;
            }
            let step = Step::unperturbed(k as u64, &input, &out, &s_p);
            stats.observe(&step).unwrap();
        }
        let j = &stats.finish().joints[0];
        assert!((j.mean_saturated_fraction_after.unwrap() - 0.4).abs() < 1e-15);
        assert_eq!(j.mean_sum_a_w2_sq_after, Some(1.0));
        assert_eq!(
            j.rms_dtau_n_weights_after_nm,
            Some((0.0625f64 / 3.0).sqrt())
        );
        assert_eq!(j.rms_dtau_n_inputs_after_nm, Some((5.0625f64 / 3.0).sqrt()));
        assert_eq!(j.max_abs_split_residual_nm, Some(0.0));
        assert_eq!((j.final_w1_norm, j.final_w2_norm), (Some(2.5), Some(3.5)));
        assert_eq!(j.final_w2_bias_nm, Some(-0.5));
        assert_eq!(j.w1_norm_last_quarter_start, Some(2.0));
        assert_eq!(j.w2_norm_last_quarter_start, Some(3.0));
        assert_eq!(j.w1_norm_growth_last_quarter, Some(0.5));
        assert_eq!(j.w2_norm_growth_last_quarter, Some(0.5));
        // Learning part: the step at t = 1 only; frozen part: t = 2 and 3.
        assert_eq!(j.learning_rms_e_rad, Some(0.3));
        assert_eq!(j.learning_tau_c_share, Some(0.5));
        assert!((j.frozen_rms_e_rad.unwrap() - 0.08f64.sqrt()).abs() < 1e-15);
        assert!((j.frozen_tau_c_share.unwrap() - (9.0f64 / 32.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_controller_without_network_diagnostics_has_no_stats() {
        let params = NetworkParams {
            transient_s: 1.0,
            freeze_after_s: None,
            steps: 4,
            saturation_threshold: 0.01,
        };
        assert!(NetworkStats::new(params, 2, &[], Some(0)).is_none());
        assert_eq!(
            network_columns(2, &["a", "b"]),
            ["t", "a1", "a2", "b1", "b2"]
        );
    }
}
