//! `smfel`: the paper's scheme, PD + NNFC trained by the sliding-mode law (10), with the robust
//! variants of `[nn.robust]` around it when given.

use super::fel;
use crate::config::registry::Entry;
use crate::config::{Bound, Config};
use crate::control::any::AnyController;
use crate::control::fel::any_law::AnyLaw;
use crate::control::fel::law::SlidingMode;
use crate::control::fel::robust::Robust;

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new(
        "smfel",
        "PD + NNFC trained by the sliding-mode law (10): the paper's scheme",
        |c, b, _| Ok(AnyController::fel(fel(c, b, laws(c, b)))),
    )
    .alpha_in_titles()
}

/// Law (10) per joint (`nn.alpha`, `nn.delta`), with the robust variants of `nn.robust`.
fn laws(config: &Config, bound: &Bound) -> Vec<AnyLaw> {
    (0..bound.alpha.len())
        .map(|j| {
            let law = SlidingMode {
                alpha: bound.alpha[j],
                delta: bound.delta[j],
            };
            AnyLaw::SlidingMode(match &config.nn.robust {
                Some(r) => r.law(law),
                None => Robust::paper(law),
            })
        })
        .collect()
}
