//! `trajectory.csv`: one row per control step, the state at the start of the step and the
//! torques applied over it, numbers at full round-trip precision (shortest representation that
//! parses back to the same double, as `ryu` writes it).
//!
//! Columns, each group one entry per joint j = 1..N, in this order:
//! `t, q_j, dq_j, q_des_j, dq_des_j, e_j, de_j, <channel>_j…, tau_j, s_p_j`. The channels are
//! the controller's ([`crate::control::Controller::channels`]); for the feedback-error-learning
//! family `tau_c_j, tau_n_j`. For the paper's two-link arm this is exactly the historical
//! header `t,q1,q2,dq1,dq2,q_des1,q_des2,dq_des1,dq_des2,e1,e2,de1,de2,tau_c1,tau_c2,tau_n1,
//! tau_n2,tau1,tau2,s_p1,s_p2`.
//!
//! When a scenario changes what the controller sees (sensor noise), two groups follow,
//! `q_meas_j, dq_meas_j` ([`columns_with_measured`]), and `q, dq, e, de` are the plant's true
//! state and error.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::sim::{Observer, Step, WriteError};

/// The CSV header for `dof` joints and the given channels, in column order.
pub fn columns(dof: usize, channels: &[&str]) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    let groups = ["q", "dq", "q_des", "dq_des", "e", "de"].into_iter();
    for prefix in groups.chain(channels.iter().copied()).chain(["tau", "s_p"]) {
        push_group(&mut names, prefix, dof);
    }
    names
}

/// The header of a log that also records the measured state (a scenario changes what the
/// controller sees): [`columns`], then `q_meas_j, dq_meas_j`. In such a log `q, dq, e, de` are
/// the plant's true state and error; the controller saw `q_meas, dq_meas` (and the errors
/// from them).
pub fn columns_with_measured(dof: usize, channels: &[&str]) -> Vec<String> {
    let mut names = columns(dof, channels);
    for prefix in ["q_meas", "dq_meas"] {
        push_group(&mut names, prefix, dof);
    }
    names
}

/// Appends one column group, `prefix_j` for the joints j = 1..=`dof`.
fn push_group(names: &mut Vec<String>, prefix: &str, dof: usize) {
    names.extend((1..=dof).map(|j| format!("{prefix}{j}")));
}

/// Streams steps to a CSV file (buffered). The header is written on creation, so even a run
/// that stops before its first step leaves a file pandas can read.
///
/// # Example
///
/// One step of a one-joint run, written and read back:
///
/// ```
/// use smfel::control::{ControlInput, ControlOutput};
/// use smfel::log::{CsvLog, LogFile};
/// use smfel::nalgebra::DVector;
/// use smfel::sim::{Observer, Step};
///
/// let path = std::env::temp_dir().join(format!("smfel-doc-{}.csv", std::process::id()));
/// let mut log = CsvLog::create(&path, 1, &["tau_c"])?;
/// let mut input = ControlInput::new(1, 1e-3);
/// input.q_des[0] = 0.25;
/// input.update_errors();
/// let mut output = ControlOutput::new(1, &["tau_c"]);
/// output.tau[0] = 2.5;
/// output.channel_mut(0)[0] = 2.5;
/// let s_p = DVector::from_element(1, 0.5);
/// let step = Step::unperturbed(0, &input, &output, &s_p);
/// log.observe(&step)?;
/// log.finish()?;
/// let text = std::fs::read_to_string(&path).unwrap();
/// assert_eq!(text, "t,q1,dq1,q_des1,dq_des1,e1,de1,tau_c1,tau1,s_p1\n0.0,0.0,0.0,0.25,0.0,0.25,0.0,2.5,2.5,0.5\n");
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), smfel::sim::WriteError>(())
/// ```
#[derive(Debug)]
pub struct CsvLog {
    path: PathBuf,
    writer: Option<csv::Writer<File>>,
    dof: usize,
    channels: usize,
    measured: bool,
    /// The first control step of each phase (empty: no `phase` column).
    phase_starts: Vec<u64>,
    phase: usize,
}

/// A per-step log of a run written into one file: handed an open file (a staged output) or
/// created at a path. [`CsvLog`] and, with the cargo feature `arrow`,
/// `log::binary::ArrowLog`.
pub trait LogFile: Sized {
    /// Writes the log into an open `file` (named `path` in messages), its header (or schema)
    /// first.
    fn from_file(
        file: File,
        path: &Path,
        dof: usize,
        channels: &[&str],
    ) -> Result<Self, WriteError>;

    /// Creates (truncates) `path` and writes the log into it ([`LogFile::from_file`]).
    fn create(path: &Path, dof: usize, channels: &[&str]) -> Result<Self, WriteError> {
        let file = File::create(path).map_err(WriteError::at(path))?;
        Self::from_file(file, path, dof, channels)
    }
}

impl LogFile for CsvLog {
    fn from_file(
        file: File,
        path: &Path,
        dof: usize,
        channels: &[&str],
    ) -> Result<Self, WriteError> {
        Self::from_file_measured(file, path, dof, channels, false)
    }
}

impl CsvLog {
    /// Like [`LogFile::from_file`], with the measured-state columns of
    /// [`columns_with_measured`] when `measured` is set.
    pub fn from_file_measured(
        file: File,
        path: &Path,
        dof: usize,
        channels: &[&str],
        measured: bool,
    ) -> Result<Self, WriteError> {
        Self::from_file_phased(file, path, dof, channels, measured, Vec::new())
    }

    /// Like [`CsvLog::from_file_measured`], with a last column `phase`: the index (from 0) of
    /// the phase each step belongs to, phase i starting at control step `phase_starts[i]`
    /// (the first 0, increasing). An empty `phase_starts` writes no such column.
    pub fn from_file_phased(
        file: File,
        path: &Path,
        dof: usize,
        channels: &[&str],
        measured: bool,
        phase_starts: Vec<u64>,
    ) -> Result<Self, WriteError> {
        let mut writer = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_writer(file);
        let mut log = CsvLog {
            path: path.to_path_buf(),
            writer: None,
            dof,
            channels: channels.len(),
            measured,
            phase: 0,
            phase_starts,
        };
        let mut header = if measured {
            columns_with_measured(dof, channels)
        } else {
            columns(dof, channels)
        };
        if !log.phase_starts.is_empty() {
            header.push("phase".into());
        }
        writer.write_record(header).map_err(|e| log.csv_err(e))?;
        log.writer = Some(writer);
        Ok(log)
    }

    fn csv_err(&self, e: csv::Error) -> WriteError {
        error(&self.path, e)
    }

    /// Flushes and closes the file (also syncing it to disk). Idempotent.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        match self.writer.take() {
            Some(writer) => close(writer, &self.path),
            None => Ok(()),
        }
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write_step(
        w: &mut csv::Writer<File>,
        step: &Step<'_>,
        channels: usize,
        measured: bool,
        phase: Option<usize>,
    ) -> csv::Result<()> {
        let mut buf = ryu::Buffer::new();
        row(step, channels, measured, |v| w.write_field(buf.format(v)))?;
        if let Some(p) = phase {
            let mut digits = [0u8; 20];
            w.write_field(decimal(p, &mut digits))?;
        }
        w.write_record(None::<&[u8]>)
    }
}

/// Hands `value` the numbers of one row of the log in column order: [`columns`], or with
/// `measured` [`columns_with_measured`] (then `q, dq, e, de` are the plant's true state and
/// error, and the measured state follows). Every per-step trajectory log writes its rows
/// through it. Allocates nothing.
pub(crate) fn row<E>(
    step: &Step<'_>,
    channels: usize,
    measured: bool,
    mut value: impl FnMut(f64) -> Result<(), E>,
) -> Result<(), E> {
    let input = step.input;
    value(input.t_s)?;
    if measured {
        for &v in step.q_true.iter().chain(step.dq_true) {
            value(v)?;
        }
        for &v in input.q_des.iter().chain(input.dq_des.iter()) {
            value(v)?;
        }
        let n = step.q_true.len();
        for j in 0..n {
            value(step.e_true(j))?;
        }
        for j in 0..n {
            value(step.de_true(j))?;
        }
    } else {
        for group in [
            &input.q,
            &input.dq,
            &input.q_des,
            &input.dq_des,
            &input.e,
            &input.de,
        ] {
            for &v in group.iter() {
                value(v)?;
            }
        }
    }
    for k in 0..channels {
        for &v in step.output.channel(k).iter() {
            value(v)?;
        }
    }
    for &v in step.applied {
        value(v)?;
    }
    for &v in step.s_p.iter() {
        value(v)?;
    }
    if measured {
        for &v in input.q.iter().chain(input.dq.iter()) {
            value(v)?;
        }
    }
    Ok(())
}

/// Opens `path` as a CSV to read, with the names of its header: how every CSV the crate reads
/// back (`seconds.csv`, a run's logs for its figures) starts.
pub(crate) fn open_with_header(path: &Path) -> csv::Result<(csv::Reader<File>, Vec<String>)> {
    let mut reader = csv::Reader::from_path(path)?;
    let header = reader.headers()?.iter().map(String::from).collect();
    Ok((reader, header))
}

/// `v` in decimal, written into `buf` without allocating.
fn decimal(mut v: usize, buf: &mut [u8; 20]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    &buf[i..]
}

/// A CSV error as a [`WriteError`] on `path` (the I/O error when there is one). Every CSV the
/// crate writes maps its errors this way.
pub(crate) fn error(path: &Path, e: csv::Error) -> WriteError {
    let source = match e.into_kind() {
        csv::ErrorKind::Io(io) => io,
        other => std::io::Error::other(format!("{other:?}")),
    };
    WriteError {
        path: path.to_path_buf(),
        source,
    }
}

/// Flushes `writer`, syncs its file to disk and closes it; errors name `path`. Every per-step
/// CSV of a run (`trajectory.csv`, `network.csv`, `seconds.csv`) ends this way.
pub(crate) fn close(writer: csv::Writer<File>, path: &Path) -> Result<(), WriteError> {
    let err = WriteError::at(path);
    let file = writer
        .into_inner()
        .map_err(|e| err(std::io::Error::new(e.error().kind(), e.error().to_string())))?;
    file.sync_all().or_else(ignore_unsupported).map_err(err)
}

/// `fsync` on a character device such as /dev/full reports EINVAL; that is not a data loss.
pub(crate) fn ignore_unsupported(e: std::io::Error) -> std::io::Result<()> {
    if e.kind() == std::io::ErrorKind::InvalidInput {
        Ok(())
    } else {
        Err(e)
    }
}

impl Observer for CsvLog {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        debug_assert_eq!(step.applied.len(), self.dof);
        let (channels, measured) = (self.channels, self.measured);
        let phase = if self.phase_starts.is_empty() {
            None
        } else {
            let starts = &self.phase_starts;
            while self.phase + 1 < starts.len() && step.k >= starts[self.phase + 1] {
                self.phase += 1;
            }
            Some(self.phase)
        };
        let result = match self.writer.as_mut() {
            Some(w) => Self::write_step(w, step, channels, measured, phase),
            None => return Ok(()),
        };
        result.map_err(|e| self.csv_err(e))
    }
}

impl Drop for CsvLog {
    fn drop(&mut self) {
        // Every exit path flushes; errors were already reported by `finish` where it mattered.
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn phase_indices_are_written_in_decimal() {
        let mut buf = [0u8; 20];
        assert_eq!(super::decimal(0, &mut buf), b"0");
        assert_eq!(super::decimal(1203, &mut buf), b"1203");
        assert_eq!(
            super::decimal(usize::MAX, &mut buf),
            usize::MAX.to_string().as_bytes()
        );
    }
}
