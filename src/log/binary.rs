//! The trajectory log in one of its formats (`log.trajectory`): `trajectory.csv` (the
//! default, [`CsvLog`]), `trajectory.arrow` (an Arrow IPC file, `ArrowLog`, with the cargo
//! feature `arrow`), or none.
//!
//! `trajectory.arrow` has the CSV's columns, in the same order and with the same names
//! ([`super::csv::columns`]), all `Float64`, not null, in record batches of
//! [`ARROW_BATCH_ROWS`] rows.
//! pandas reads it with `pandas.read_feather("trajectory.arrow")` (pyarrow), polars with
//! `polars.read_ipc("trajectory.arrow")`. The numbers are the doubles themselves, so they are
//! exactly the CSV's (which writes the shortest text that parses back to the same double).
//!
//! Why Arrow IPC and not Parquet: both are read by pandas and polars directly. Measured on this
//! repo's machine (README, "Performance and scale"): a clean one-core release build of
//! `arrow-ipc` took 1 min 54 s of CPU, of `parquet` with its arrow writer 5 min 32 s; the IPC
//! file is the raw doubles plus a few hundred bytes of metadata per batch, which costs a copy
//! and no encoding per value.

use std::fs::File;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::csv::CsvLog;
#[cfg(feature = "arrow")]
use super::csv::{columns, row, LogFile};
use crate::sim::{Observer, Step, WriteError};

/// Rows per Arrow record batch: the writer keeps one batch of columns in memory (8192 rows ×
/// 21 columns × 8 bytes ≈ 1.4 MB on the paper's arm) and allocates once per batch, not per
/// step.
pub const ARROW_BATCH_ROWS: usize = 8192;

/// Which trajectory log a run writes (`log.trajectory`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrajectoryFormat {
    /// `trajectory.csv` (the default).
    #[default]
    Csv,
    /// `trajectory.arrow`, an Arrow IPC file (needs the cargo feature `arrow`).
    Arrow,
    /// No per-step log (metrics, claims and figures are still computed from every step).
    None,
}

/// The Arrow log's file name.
pub const TRAJECTORY_ARROW: &str = "trajectory.arrow";

impl TrajectoryFormat {
    /// Whether this build can write the format; the reason when it cannot.
    pub fn available(self) -> Result<(), String> {
        if self == TrajectoryFormat::Arrow && !cfg!(feature = "arrow") {
            return Err(
                "\"arrow\" needs smfel built with the cargo feature `arrow` \
                        (cargo build --release --features arrow); use \"csv\" or \"none\""
                    .into(),
            );
        }
        Ok(())
    }

    /// The file it writes, if any.
    pub fn file_name(self) -> Option<&'static str> {
        match self {
            TrajectoryFormat::Csv => Some("trajectory.csv"),
            TrajectoryFormat::Arrow => Some(TRAJECTORY_ARROW),
            TrajectoryFormat::None => None,
        }
    }
}

/// The trajectory log of a run, in its format.
// One per run, stepped every step: kept inline rather than boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum TrajectoryLog {
    /// `trajectory.csv`.
    Csv(CsvLog),
    /// `trajectory.arrow`.
    #[cfg(feature = "arrow")]
    Arrow(ArrowLog),
    /// No log.
    Off,
}

impl TrajectoryLog {
    /// Writes the log of `format` into an open `file` (named `path` in messages); with
    /// `measured`, the CSV also records the measured state (`q_meas_j, dq_meas_j`). The Arrow
    /// log does not (the config refuses `log.trajectory = "arrow"` under sensor noise).
    pub fn from_file(
        format: TrajectoryFormat,
        file: File,
        path: &Path,
        dof: usize,
        channels: &[&str],
        measured: bool,
    ) -> Result<Self, WriteError> {
        match format {
            TrajectoryFormat::Csv => Ok(TrajectoryLog::Csv(CsvLog::from_file_measured(
                file, path, dof, channels, measured,
            )?)),
            #[cfg(feature = "arrow")]
            TrajectoryFormat::Arrow => Ok(TrajectoryLog::Arrow(ArrowLog::from_file(
                file, path, dof, channels,
            )?)),
            #[cfg(not(feature = "arrow"))]
            TrajectoryFormat::Arrow => Err(WriteError {
                path: path.to_path_buf(),
                source: std::io::Error::other(TrajectoryFormat::Arrow.available().unwrap_err()),
            }),
            TrajectoryFormat::None => Ok(TrajectoryLog::Off),
        }
    }

    /// Flushes and closes the file. Idempotent.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        match self {
            TrajectoryLog::Csv(log) => log.finish(),
            #[cfg(feature = "arrow")]
            TrajectoryLog::Arrow(log) => log.finish(),
            TrajectoryLog::Off => Ok(()),
        }
    }
}

impl Observer for TrajectoryLog {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        match self {
            TrajectoryLog::Csv(log) => log.observe(step),
            #[cfg(feature = "arrow")]
            TrajectoryLog::Arrow(log) => log.observe(step),
            TrajectoryLog::Off => Ok(()),
        }
    }
}

#[cfg(feature = "arrow")]
use super::csv::ignore_unsupported;

/// Streams steps to an Arrow IPC file, one record batch per [`ARROW_BATCH_ROWS`] rows.
#[cfg(feature = "arrow")]
pub struct ArrowLog {
    path: std::path::PathBuf,
    writer: Option<arrow_ipc::writer::FileWriter<std::io::BufWriter<File>>>,
    schema: std::sync::Arc<arrow_schema::Schema>,
    /// One buffer per column, each of capacity [`ARROW_BATCH_ROWS`].
    columns: Vec<Vec<f64>>,
    channels: usize,
}

#[cfg(feature = "arrow")]
impl std::fmt::Debug for ArrowLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArrowLog")
            .field("path", &self.path)
            .field("columns", &self.columns.len())
            .finish()
    }
}

#[cfg(feature = "arrow")]
impl LogFile for ArrowLog {
    fn from_file(
        file: File,
        path: &Path,
        dof: usize,
        channels: &[&str],
    ) -> Result<Self, WriteError> {
        use arrow_schema::{DataType, Field, Schema};
        let names = columns(dof, channels);
        let schema = std::sync::Arc::new(Schema::new(
            names
                .iter()
                .map(|n| Field::new(n, DataType::Float64, false))
                .collect::<Vec<_>>(),
        ));
        let writer = arrow_ipc::writer::FileWriter::try_new_buffered(file, &schema)
            .map_err(|e| arrow_err(path, e))?;
        Ok(ArrowLog {
            path: path.to_path_buf(),
            writer: Some(writer),
            columns: (0..names.len())
                .map(|_| Vec::with_capacity(ARROW_BATCH_ROWS))
                .collect(),
            schema,
            channels: channels.len(),
        })
    }
}

#[cfg(feature = "arrow")]
impl ArrowLog {
    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the buffered rows as one record batch.
    fn flush_batch(&mut self) -> Result<(), WriteError> {
        use arrow_array::{ArrayRef, Float64Array, RecordBatch};
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        if self.columns.first().is_none_or(|c| c.is_empty()) {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .map(|c| {
                let full = std::mem::replace(c, Vec::with_capacity(ARROW_BATCH_ROWS));
                std::sync::Arc::new(Float64Array::from(full)) as ArrayRef
            })
            .collect();
        let batch = RecordBatch::try_new(self.schema.clone(), arrays)
            .map_err(|e| arrow_err(&self.path, e))?;
        writer.write(&batch).map_err(|e| arrow_err(&self.path, e))
    }

    /// Writes the last batch and the footer, flushes and syncs the file. Idempotent.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        self.flush_batch()?;
        if let Some(mut writer) = self.writer.take() {
            writer.finish().map_err(|e| arrow_err(&self.path, e))?;
            let file = writer
                .into_inner()
                .map_err(|e| arrow_err(&self.path, e))?
                .into_inner()
                .map_err(|e| WriteError {
                    path: self.path.clone(),
                    source: std::io::Error::new(e.error().kind(), e.error().to_string()),
                })?;
            file.sync_all()
                .or_else(ignore_unsupported)
                .map_err(WriteError::at(&self.path))?;
        }
        Ok(())
    }
}

#[cfg(feature = "arrow")]
fn arrow_err(path: &Path, e: arrow_schema::ArrowError) -> WriteError {
    let source = match e {
        arrow_schema::ArrowError::IoError(_, io) => io,
        other => std::io::Error::other(other.to_string()),
    };
    WriteError {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(feature = "arrow")]
impl Observer for ArrowLog {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        if self.writer.is_none() {
            return Ok(());
        }
        let channels = self.channels;
        let mut cols = self.columns.iter_mut();
        let pushed = row(step, channels, false, |v| {
            if let Some(c) = cols.next() {
                c.push(v);
            }
            Ok::<(), std::convert::Infallible>(())
        });
        let Ok(()) = pushed;
        if self.columns[0].len() >= ARROW_BATCH_ROWS {
            self.flush_batch()?;
        }
        Ok(())
    }
}

#[cfg(feature = "arrow")]
impl Drop for ArrowLog {
    fn drop(&mut self) {
        // Every exit path writes the footer; errors were reported by `finish` where it mattered.
        let _ = self.finish();
    }
}

/// Reads a `trajectory.arrow` back: the column names and the columns (for tests and tools).
#[cfg(feature = "arrow")]
pub fn read_arrow(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    use arrow_array::Array;
    let file = File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let reader = arrow_ipc::reader::FileReader::try_new_buffered(file, None)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let names: Vec<String> = reader
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for batch in reader {
        let batch = batch.map_err(|e| format!("{}: {e}", path.display()))?;
        for (c, col) in cols.iter_mut().enumerate() {
            let array = batch
                .column(c)
                .as_any()
                .downcast_ref::<arrow_array::Float64Array>()
                .ok_or_else(|| format!("{}: column {c} is not Float64", path.display()))?;
            if array.null_count() > 0 {
                return Err(format!("{}: column {c} has nulls", path.display()));
            }
            col.extend_from_slice(array.values());
        }
    }
    Ok((names, cols))
}
