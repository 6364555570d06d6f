//! What a run logs while it goes: the per-step CSV ([`csv::CsvLog`]) and the streaming
//! metrics ([`metrics::Metrics`]), and what the networks do ([`network`]: `network.csv` and
//! its summary; [`seconds`]: `seconds.csv`, per second of long runs), the benchmark figures of
//! `smfel compare` ([`robustness`]), the trajectory kept in memory instead of a file
//! ([`memory`]). All are [`crate::sim::Observer`]s.

pub mod binary;
pub mod csv;
pub mod decimate;
pub mod ideal;
pub mod memory;
pub mod metrics;
pub mod network;
pub mod phases;
pub mod robustness;
pub mod seconds;
mod window;

pub use self::binary::{TrajectoryFormat, TrajectoryLog};
pub use self::csv::{columns, CsvLog, LogFile};
pub use self::decimate::Every;
pub use self::ideal::IdealTorque;
pub use self::memory::{MemoryLog, Trajectory};
pub use self::metrics::{JointMetrics, Metrics, MetricsParams};
pub use self::network::{NetworkLog, NetworkStats, NetworkSummary};
pub use self::seconds::SecondsLog;
pub use crate::sim::WriteError;
