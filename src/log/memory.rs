//! The trajectory kept in memory instead of `trajectory.csv`: the same columns, the same
//! numbers (the rows come from the one row writer every trajectory log uses), one `Vec<f64>`
//! per column, reserved for every planned row before the loop so that a step allocates
//! nothing. What a run without an output folder returns (the Python bindings' `Run.trajectory`).

use super::csv::{columns, columns_with_measured, row};
use crate::sim::{Observer, Step, WriteError};

/// The columns of a run's trajectory, as `trajectory.csv` would hold them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// The column names, in the CSV's order ([`columns`] or [`columns_with_measured`], then
    /// `phase` for a run with `[[phases]]`).
    pub names: Vec<String>,
    /// One vector per column of [`Trajectory::names`] but `phase`, one entry per logged row.
    pub values: Vec<Vec<f64>>,
    /// The `phase` column (the index from 0 of each row's phase), for a run with `[[phases]]`.
    pub phase: Option<Vec<u64>>,
}

impl Trajectory {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.values.first().map_or(0, Vec::len)
    }
}

/// An [`Observer`] that keeps every step it sees as a row of a [`Trajectory`].
///
/// # Example
///
/// ```
/// use smfel::control::{ControlInput, ControlOutput};
/// use smfel::log::memory::MemoryLog;
/// use smfel::nalgebra::DVector;
/// use smfel::sim::{Observer, Step};
///
/// let mut log = MemoryLog::new(1, &["tau_c"], false, Vec::new(), 10);
/// let mut input = ControlInput::new(1, 1e-3);
/// input.q_des[0] = 0.25;
/// input.update_errors();
/// let mut output = ControlOutput::new(1, &["tau_c"]);
/// output.tau[0] = 2.5;
/// let s_p = DVector::from_element(1, 0.5);
/// log.observe(&Step::unperturbed(0, &input, &output, &s_p))?;
/// let t = log.finish();
/// assert_eq!(t.names, ["t", "q1", "dq1", "q_des1", "dq_des1", "e1", "de1", "tau_c1", "tau1", "s_p1"]);
/// assert_eq!(t.values[3], [0.25]);
/// assert_eq!(t.rows(), 1);
/// # Ok::<(), smfel::sim::WriteError>(())
/// ```
#[derive(Debug)]
pub struct MemoryLog {
    trajectory: Trajectory,
    channels: usize,
    measured: bool,
    phase_starts: Vec<u64>,
    phase: usize,
}

impl MemoryLog {
    /// A log of `dof` joints with the controller's `channels`, the measured-state columns when
    /// `measured`, a `phase` column when `phase_starts` (the first control step of each phase)
    /// is not empty, and room for `rows` rows (more rows grow the columns, allocating).
    pub fn new(
        dof: usize,
        channels: &[&str],
        measured: bool,
        phase_starts: Vec<u64>,
        rows: usize,
    ) -> Self {
        let names = if measured {
            columns_with_measured(dof, channels)
        } else {
            columns(dof, channels)
        };
        let values = names.iter().map(|_| Vec::with_capacity(rows)).collect();
        let phase = (!phase_starts.is_empty()).then(|| Vec::with_capacity(rows));
        let mut names = names;
        if phase.is_some() {
            names.push("phase".into());
        }
        MemoryLog {
            trajectory: Trajectory {
                names,
                values,
                phase,
            },
            channels: channels.len(),
            measured,
            phase_starts,
            phase: 0,
        }
    }

    /// The rows kept.
    pub fn finish(self) -> Trajectory {
        self.trajectory
    }
}

impl Observer for MemoryLog {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        let mut columns = self.trajectory.values.iter_mut();
        row::<std::convert::Infallible>(step, self.channels, self.measured, |v| {
            if let Some(c) = columns.next() {
                c.push(v);
            }
            Ok(())
        })
        .unwrap_or_else(|never| match never {});
        if let Some(phase) = self.trajectory.phase.as_mut() {
            let starts = &self.phase_starts;
            while self.phase + 1 < starts.len() && step.k >= starts[self.phase + 1] {
                self.phase += 1;
            }
            phase.push(self.phase as u64);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::MemoryLog;
    use crate::control::{ControlInput, ControlOutput};
    use crate::sim::{Observer, Step};
    use nalgebra::DVector;

    #[test]
    fn rows_follow_the_phases_and_the_columns_the_csv() {
        let mut log = MemoryLog::new(2, &[], false, vec![0, 2], 4);
        let mut input = ControlInput::new(2, 0.5);
        let output = ControlOutput::new(2, &[]);
        let s_p = DVector::zeros(2);
        for k in 0..4 {
            input.t_s = k as f64 * 0.5;
            input.q[1] = k as f64;
            log.observe(&Step::unperturbed(k, &input, &output, &s_p))
                .unwrap();
        }
        let t = log.finish();
        assert_eq!(
            t.names,
            super::columns(2, &[])
                .into_iter()
                .chain(["phase".to_string()])
                .collect::<Vec<_>>()
        );
        assert_eq!(t.values[0], [0.0, 0.5, 1.0, 1.5]);
        assert_eq!(t.values[2], [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(t.phase.as_deref(), Some(&[0, 0, 1, 1][..]));
        assert_eq!(t.rows(), 4);
    }

    #[test]
    fn the_planned_rows_fit_in_what_was_reserved() {
        // Every column keeps the buffer it got before the loop: a step allocates nothing.
        let mut log = MemoryLog::new(2, &["tau_c"], true, Vec::new(), 100);
        let before: Vec<*const f64> = log.trajectory.values.iter().map(|c| c.as_ptr()).collect();
        let input = ControlInput::new(2, 1e-3);
        let output = ControlOutput::new(2, &["tau_c"]);
        let s_p = DVector::zeros(2);
        for k in 0..100 {
            log.observe(&Step::unperturbed(k, &input, &output, &s_p))
                .unwrap();
        }
        let after: Vec<*const f64> = log.trajectory.values.iter().map(|c| c.as_ptr()).collect();
        assert_eq!(before, after);
        assert_eq!(log.trajectory.names.len(), 1 + 6 * 2 + 2 + 2 + 2 + 2 * 2);
        assert!(log.trajectory.values.iter().all(|c| c.len() == 100));
    }
}
