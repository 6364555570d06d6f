//! The errors of the MuJoCo layer: [`MjError`], MuJoCo's [`Warning`] kinds, and the
//! [`IndexError`] of the per-index accessors.

use std::path::PathBuf;

use super::ffi;

/// Errors raised by the MuJoCo layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The MJCF file could not be read or compiled.
    #[error("{}: {reason}", path.display())]
    Load {
        /// The model file.
        path: PathBuf,
        /// What went wrong, in MuJoCo's or the OS's words.
        reason: String,
    },
    /// The shared library is not the version the bindings were generated from.
    #[error(
        "libmujoco reports version {library}, but smfel was built against the 2.2 header \
         version {header}; install libmujoco2.2.2 or rebuild against the installed headers"
    )]
    Version {
        /// `mj_version()` of the loaded library.
        library: i32,
        /// `mjVERSION_HEADER` of the headers.
        header: i32,
    },
    /// `mj_makeData` returned null.
    #[error("mj_makeData failed to allocate the simulation data")]
    MakeData,
    /// MuJoCo raised a warning during a step (it may have reset the state).
    #[error("MuJoCo warning {kind} (info {info}) at simulated time {time_s} s{}", message_suffix(.message))]
    Warning {
        /// Which warning (`mjWARN_*`).
        kind: Warning,
        /// MuJoCo's `lastinfo` (for bad numbers: the index of the offending dof).
        info: i32,
        /// Simulated time before the step that raised it.
        time_s: f64,
        /// MuJoCo's own message, if its warning hook delivered one.
        message: Option<String>,
    },
}

fn message_suffix(message: &Option<String>) -> String {
    message
        .as_ref()
        .map(|m| format!(": {m}"))
        .unwrap_or_default()
}

/// MuJoCo's warning kinds (`mjtWarning`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[non_exhaustive]
pub enum Warning {
    /// (Near) singular inertia matrix.
    Inertia,
    /// Too many contacts.
    ContactFull,
    /// Too many constraints.
    ConstraintFull,
    /// Too many visual geoms.
    VGeomFull,
    /// Bad number in qpos; the engine reset the state.
    BadQpos,
    /// Bad number in qvel; the engine reset the state.
    BadQvel,
    /// Bad number in qacc; the engine reset the state.
    BadQacc,
    /// Bad number in ctrl; the engine zeroed the controls.
    BadCtrl,
}

impl Warning {
    pub(super) const ALL: [Warning; 8] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Warning::Inertia => "mjWARN_INERTIA",
            Warning::ContactFull => "mjWARN_CONTACTFULL",
            Warning::ConstraintFull => "mjWARN_CNSTRFULL",
            Warning::VGeomFull => "mjWARN_VGEOMFULL",
            Warning::BadQpos => "mjWARN_BADQPOS",
            Warning::BadQvel => "mjWARN_BADQVEL",
            Warning::BadQacc => "mjWARN_BADQACC",
            Warning::BadCtrl => "mjWARN_BADCTRL",
        };
        f.write_str(name)
    }
}

pub(super) const N_WARNINGS: usize = ffi::mjNWARNING as usize;
const _: () = assert!(N_WARNINGS >= Warning::ALL.len());

/// An index past the end of one of the model's arrays (the `*_at` accessors of [`Model`](super::Model)).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("index {index} is out of range for `{array}`, which has {len} elements")]
#[non_exhaustive]
pub struct IndexError {
    /// The accessor's name, e.g. `body_mass`.
    pub array: &'static str,
    /// The index asked for.
    pub index: usize,
    /// How many elements the array has.
    pub len: usize,
}
