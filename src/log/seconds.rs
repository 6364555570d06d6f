//! `seconds.csv`: a record of long runs, one row per second of simulated time and joint
//! (long format), each figure taken over **every** control step of that second, never a
//! sample: max |τ|, RMS e, max |e|, RMS τc, RMS τ, the τc share RMS(τc)/RMS(τ), and the
//! weight norms at the second's last step. A 600 s run is 1200 rows for the paper arm where
//! `trajectory.csv` is 600 000.
//!
//! Columns: `t_s` (start of the second), `joint` (1-based), `steps`, `max_abs_tau_nm`,
//! `rms_e_rad`, `max_abs_e_rad`, `rms_tau_c_nm`, `rms_tau_nm`, `tau_c_share`, `w1_norm`,
//! `w2_norm`, `w2_bias_nm`. τ is the torque the motors apply ([`Step::applied`]); the norms
//! are ‖W1(k)‖_F, ‖w2(k)‖ (output bias included) and the output bias w2_(n+1)(k) of the
//! network the last step of the second used (before that step's learning), read from the
//! controller's diagnostics ([`crate::control::fel::NETWORK_DIAGNOSTICS`]); NaN for a
//! controller without networks. A last, incomplete second is written with its own `steps`.
//! The last two, `model_smse` and `model_variance_explained`, score the controller's
//! feedforward −τn against τ* over the second ([`crate::log::ideal::ModelFit`]; NaN without
//! the analytic model, [`SecondsLog::with_ideal_torque`]).

use std::fs::File;
use std::path::{Path, PathBuf};

use super::ideal::{IdealTorque, ModelFit};
use crate::dynamics::Chain;
use crate::sim::{Observer, Step, WriteError};

/// The header of `seconds.csv`.
pub const SECONDS_COLUMNS: [&str; 14] = [
    "t_s",
    "joint",
    "steps",
    "max_abs_tau_nm",
    "rms_e_rad",
    "max_abs_e_rad",
    "rms_tau_c_nm",
    "rms_tau_nm",
    "tau_c_share",
    "w1_norm",
    "w2_norm",
    "w2_bias_nm",
    "model_smse",
    "model_variance_explained",
];

/// The columns of the files written before `model_smse` (read back with those two as NaN).
const OLD_COLUMNS: usize = 12;

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    max_abs_tau: f64,
    e2: f64,
    max_abs_e: f64,
    tc2: f64,
    t2: f64,
    norms: (f64, f64, f64),
    model: ModelFit,
}

/// One row of `seconds.csv`, as [`read_seconds`] returns it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondRow {
    /// Start of the second (s).
    pub t_s: f64,
    /// Joint, 1-based.
    pub joint: usize,
    /// Control steps in the second.
    pub steps: u64,
    /// max |τ| (N m).
    pub max_abs_tau_nm: f64,
    /// RMS e (rad).
    pub rms_e_rad: f64,
    /// max |e| (rad).
    pub max_abs_e_rad: f64,
    /// RMS τc (N m).
    pub rms_tau_c_nm: f64,
    /// RMS τ (N m).
    pub rms_tau_nm: f64,
    /// RMS(τc)/RMS(τ).
    pub tau_c_share: f64,
    /// ‖W1‖_F at the second's last step.
    pub w1_norm: f64,
    /// ‖w2‖ at the second's last step.
    pub w2_norm: f64,
    /// w2_(n+1) at the second's last step (N m).
    pub w2_bias_nm: f64,
    /// SMSE of −τn against τ* over the second.
    pub model_smse: f64,
    /// 1 − SMSE.
    pub model_variance_explained: f64,
}

/// The per-second observer. Allocates nothing per step.
#[derive(Debug)]
pub struct SecondsLog {
    path: PathBuf,
    writer: Option<csv::Writer<File>>,
    steps_per_second: u64,
    start_s: f64,
    n: u64,
    norms: Option<(usize, usize, usize)>,
    tau_c: Option<usize>,
    /// The controller's τn channel, looked up at the first step.
    tau_n: Option<Option<usize>>,
    ideal: Option<IdealTorque>,
    joints: Vec<Acc>,
}

impl SecondsLog {
    /// Writes the record into an open `file` (named `path` in messages), header first, for a
    /// loop of period `dt_s` over `dof` joints whose controller writes the diagnostics
    /// `diagnostics` and τc in channel `tau_c`.
    pub fn from_file(
        file: File,
        path: &Path,
        dof: usize,
        dt_s: f64,
        diagnostics: &[&str],
        tau_c: Option<usize>,
    ) -> Result<Self, WriteError> {
        let mut writer = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_writer(file);
        writer
            .write_record(SECONDS_COLUMNS)
            .map_err(|e| crate::log::csv::error(path, e))?;
        let at = |name: &str| diagnostics.iter().position(|n| *n == name);
        let norms = match (at("w1_norm"), at("w2_norm"), at("w2_bias")) {
            (Some(a), Some(b), Some(c)) => Some((a, b, c)),
            _ => None,
        };
        Ok(SecondsLog {
            path: path.to_path_buf(),
            writer: Some(writer),
            steps_per_second: ((1.0 / dt_s).round() as u64).max(1),
            start_s: 0.0,
            n: 0,
            norms,
            tau_c,
            tau_n: None,
            ideal: None,
            joints: vec![Acc::default(); dof],
        })
    }

    /// The same record, also scoring −τn against τ* of the reference on `model` every step
    /// (the `model_*` columns; NaN without it).
    pub fn with_ideal_torque(mut self, model: Chain) -> Self {
        self.ideal = Some(IdealTorque::new(model));
        self
    }

    fn write_rows(&mut self) -> Result<(), WriteError> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let n = self.n as f64;
        let mut buf = ryu::Buffer::new();
        let mut int = itoa_buffer();
        let has_ideal = self.ideal.is_some();
        let mut row = |w: &mut csv::Writer<File>, j: usize, a: &Acc| -> csv::Result<()> {
            let (rms_tc, rms_t) = ((a.tc2 / n).sqrt(), (a.t2 / n).sqrt());
            let smse = if has_ideal {
                a.model.smse().unwrap_or(f64::NAN)
            } else {
                f64::NAN
            };
            w.write_field(buf.format(self.start_s))?;
            w.write_field(int.format(j as u64 + 1))?;
            w.write_field(int.format(self.n))?;
            for v in [
                a.max_abs_tau,
                (a.e2 / n).sqrt(),
                a.max_abs_e,
                rms_tc,
                rms_t,
                rms_tc / rms_t,
                a.norms.0,
                a.norms.1,
                a.norms.2,
                smse,
                1.0 - smse,
            ] {
                w.write_field(buf.format(v))?;
            }
            w.write_record(None::<&[u8]>)
        };
        for (j, a) in self.joints.iter().enumerate() {
            row(w, j, a).map_err(|e| crate::log::csv::error(&self.path, e))?;
        }
        for a in &mut self.joints {
            *a = Acc::default();
        }
        self.n = 0;
        Ok(())
    }

    /// Writes the last, incomplete second if there is one, then flushes, syncs and closes the
    /// file. Idempotent.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        if self.n > 0 {
            self.write_rows()?;
        }
        match self.writer.take() {
            Some(writer) => super::csv::close(writer, &self.path),
            None => Ok(()),
        }
    }
}

/// Integers without allocation (ryu formats floats only).
struct IntBuffer([u8; 20]);

fn itoa_buffer() -> IntBuffer {
    IntBuffer([0; 20])
}

impl IntBuffer {
    fn format(&mut self, mut v: u64) -> &str {
        let mut i = self.0.len();
        loop {
            i -= 1;
            self.0[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        // Only ASCII digits were written.
        std::str::from_utf8(&self.0[i..]).unwrap_or("0")
    }
}

impl Observer for SecondsLog {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        if self.writer.is_none() {
            return Ok(());
        }
        if self.n == 0 {
            self.start_s = step.input.t_s;
        }
        self.n += 1;
        let tau_n = self
            .tau_n
            .get_or_insert_with(|| step.output.channel_index("tau_n"))
            .map(|k| step.output.channel(k));
        let ideal = self.ideal.as_mut().map(|m| {
            let i = step.input;
            m.of(
                i.q_des.as_slice(),
                i.dq_des.as_slice(),
                i.ddq_des.as_slice(),
            )
        });
        for (j, a) in self.joints.iter_mut().enumerate() {
            if let Some(tau_star) = &ideal {
                a.model.push(tau_star[j], -tau_n.map_or(0.0, |c| c[j]));
            }
            // The true tracking error, as in the metrics.
            let e = step.e_true(j);
            let tau = step.applied[j];
            let tc = self.tau_c.map_or(f64::NAN, |k| step.output.channel(k)[j]);
            a.max_abs_tau = a.max_abs_tau.max(tau.abs());
            a.max_abs_e = a.max_abs_e.max(e.abs());
            a.e2 += e * e;
            a.tc2 += tc * tc;
            a.t2 += tau * tau;
            a.norms = match self.norms {
                Some((w1, w2, b)) => (
                    step.output.diagnostic(w1)[j],
                    step.output.diagnostic(w2)[j],
                    step.output.diagnostic(b)[j],
                ),
                None => (f64::NAN, f64::NAN, f64::NAN),
            };
        }
        if (step.k + 1).is_multiple_of(self.steps_per_second) {
            self.write_rows()?;
        }
        Ok(())
    }
}

impl Drop for SecondsLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Reads a `seconds.csv` back (for figures, tables and tests); an error names the file.
pub fn read_seconds(path: &Path) -> Result<Vec<SecondRow>, String> {
    let fail = |m: String| format!("{}: {m}", path.display());
    let (mut reader, header) =
        super::csv::open_with_header(path).map_err(|e| fail(e.to_string()))?;
    if header != SECONDS_COLUMNS && header[..] != SECONDS_COLUMNS[..OLD_COLUMNS] {
        return Err(fail(format!("not a seconds.csv header: {header:?}")));
    }
    let mut rows = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| fail(e.to_string()))?;
        let mut v = [f64::NAN; SECONDS_COLUMNS.len()];
        for (k, field) in record.iter().enumerate().take(SECONDS_COLUMNS.len()) {
            v[k] = field
                .parse()
                .map_err(|_| fail(format!("row {}: `{field}` is not a number", line + 2)))?;
        }
        rows.push(SecondRow {
            t_s: v[0],
            joint: v[1] as usize,
            steps: v[2] as u64,
            max_abs_tau_nm: v[3],
            rms_e_rad: v[4],
            max_abs_e_rad: v[5],
            rms_tau_c_nm: v[6],
            rms_tau_nm: v[7],
            tau_c_share: v[8],
            w1_norm: v[9],
            w2_norm: v[10],
            w2_bias_nm: v[11],
            model_smse: v[12],
            model_variance_explained: v[13],
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use nalgebra::DVector;

    use super::*;
    use crate::control::fel::NETWORK_DIAGNOSTICS;
    use crate::control::{ControlInput, ControlOutput, FEL_CHANNELS};

    /// 2.5 s of 0.5 s steps (dt = 0.5, two steps a second), one joint, worked by hand: two
    /// full seconds and a last half one; every step counts, the spike at one step too.
    #[test]
    fn seconds_by_hand() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("seconds.csv");
        let file = File::create(&path).unwrap();
        let mut log =
            SecondsLog::from_file(file, &path, 1, 0.5, NETWORK_DIAGNOSTICS, Some(0)).unwrap();
        let mut input = ControlInput::new(1, 0.5);
        let mut out = ControlOutput::new(1, FEL_CHANNELS).with_diagnostics(NETWORK_DIAGNOSTICS);
        let s_p = DVector::zeros(1);
        let w1 = NETWORK_DIAGNOSTICS
            .iter()
            .position(|n| *n == "w1_norm")
            .unwrap();
        // (e, τc, τ, ‖W1‖)
        let steps = [
            (0.3, 1.0, 2.0, 1.0),
            (-0.4, -1.0, -100.0, 2.0),
            (0.0, 3.0, 4.0, 3.0),
            (0.0, 4.0, 3.0, 4.0),
            (0.1, 0.0, -1.0, 5.0),
        ];
        for (k, &(e, tc, tau, n1)) in steps.iter().enumerate() {
            input.t_s = k as f64 * 0.5;
            input.q_des[0] = e;
            input.e[0] = e;
            out.channel_mut(0)[0] = tc;
            out.tau[0] = tau;
            let (_, _, diag) = out.all_mut();
            for d in diag.iter_mut() {
                d[0] = 7.0;
            }
            diag[w1][0] = n1;
            let step = Step::unperturbed(k as u64, &input, &out, &s_p);
            log.observe(&step).unwrap();
        }
        log.finish().unwrap();
        let rows = read_seconds(&path).unwrap();
        assert_eq!(rows.len(), 3);
        let r = rows[0];
        assert_eq!((r.t_s, r.joint, r.steps), (0.0, 1, 2));
        assert_eq!(r.max_abs_tau_nm, 100.0);
        assert_eq!(r.rms_e_rad, (0.25f64 / 2.0).sqrt());
        assert_eq!(r.max_abs_e_rad, 0.4);
        assert_eq!(r.rms_tau_c_nm, 1.0);
        assert_eq!(r.tau_c_share, 1.0 / (10004.0f64 / 2.0).sqrt());
        assert_eq!((r.w1_norm, r.w2_norm), (2.0, 7.0), "the second's last step");
        let r = rows[1];
        assert_eq!(
            (r.t_s, r.steps, r.max_abs_tau_nm, r.w1_norm),
            (1.0, 2, 4.0, 4.0)
        );
        assert_eq!(r.tau_c_share, (25.0f64 / 25.0).sqrt());
        let r = rows[2];
        assert_eq!(
            (r.t_s, r.steps, r.max_abs_tau_nm, r.rms_e_rad),
            (2.0, 1, 1.0, 0.1)
        );
        assert_eq!(r.w1_norm, 5.0);
        // No analytic model given: the model columns are NaN.
        assert!(rows.iter().all(|r| r.model_smse.is_nan()));
    }
}
