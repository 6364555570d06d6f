//! The PD-alone baseline a run is compared with: its own file, so that the claims and
//! `summary.json` both read it without importing each other.

use serde::{Deserialize, Serialize};

use crate::log::JointMetrics;

/// Metrics of the comparison run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Baseline {
    /// The comparison controller ("pd").
    pub controller: String,
    /// Its per-joint metrics.
    pub metrics: Vec<JointMetrics>,
    /// Its RMS e per phase, then per joint (rad), for a run with `[[phases]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases_rms_e_rad: Option<Vec<Vec<Option<f64>>>>,
}
