//! `pd`: the PD law (2) alone, the CFC without the network.

use crate::config::registry::Entry;
use crate::control::any::AnyController;

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new(
        "pd",
        "the PD law alone (the CFC without the network)",
        |_, b, _| Ok(AnyController::pd(b.pd.clone())),
    )
}
