//! `integrator`: PD + the bias-only sliding-mode integrator τ̇n = −α sgn_δ(τc), the network of
//! `smfel` with all its hidden neurons saturated (`nn.alpha`, `nn.delta`).

use crate::config::registry::Entry;
use crate::control::any::AnyController;
use crate::control::fel::Scheduled;
use crate::control::integrator::Integrator;

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new(
        "integrator",
        "PD + the bias-only sliding-mode integrator (nn.alpha, nn.delta)",
        |c, b, _| {
            let i = Integrator::new(b.pd.clone(), b.alpha.clone(), b.delta.clone());
            Ok(AnyController::integrator(
                i.with_schedule(c.learning_schedule()),
            ))
        },
    )
    .alpha_in_titles()
}
