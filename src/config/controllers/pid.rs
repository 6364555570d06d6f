//! `pid`: PID, τ = kP e + kI ∫e + kD ė with the `[pd]` gains and `[pid]`.

use crate::config::registry::Entry;
use crate::config::Joints;
use crate::control::any::AnyController;
use crate::control::pid::{Pid, PidConfig};

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new("pid", "PID ([pd] gains and [pid])", |c, b, m| {
        let joints = Joints {
            origin: &c.origin,
            model: m.path(),
            names: &b.joints,
        };
        let ki = c
            .table::<PidConfig>()
            .and_then(|t| t.ki(&b.pd, &joints))?;
        Ok(AnyController::pid(Pid::new(b.pd.clone(), ki)))
    })
    .table::<PidConfig>()
}
