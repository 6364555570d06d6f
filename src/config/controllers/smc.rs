//! `smc`: boundary-layer sliding-mode control τ = kD s_p + K sat(s_p/φ) (`[smc]`).

use crate::config::registry::Entry;
use crate::config::Joints;
use crate::control::any::AnyController;
use crate::control::smc::{Smc, SmcConfig};

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new(
        "smc",
        "boundary-layer sliding-mode control ([smc])",
        |c, b, m| {
            let joints = Joints {
                origin: &c.origin,
                model: m.path(),
                names: &b.joints,
            };
            let (gain, phi) = c
                .table::<SmcConfig>()
                .and_then(|t| t.bind(&joints))?;
            Ok(AnyController::smc(Smc {
                pd: b.pd.clone(),
                gain,
                phi,
            }))
        },
    )
    .table::<SmcConfig>()
}
