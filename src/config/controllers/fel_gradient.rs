//! `fel_gradient`: PD + NNFC trained by Gomi and Kawato's gradient law (learning rate
//! `nn.eta`), the classical feedback-error learning.

use super::fel;
use crate::config::registry::Entry;
use crate::control::any::AnyController;
use crate::control::fel::any_law::AnyLaw;
use crate::control::fel::law::Gradient;

/// The registry entry.
pub fn entry() -> Entry {
    Entry::new(
        "fel_gradient",
        "PD + NNFC trained by Gomi and Kawato's gradient law (nn.eta)",
        |c, b, _| {
            let laws = b
                .eta
                .iter()
                .map(|&eta| AnyLaw::Gradient(Gradient { eta }))
                .collect();
            Ok(AnyController::fel(fel(c, b, laws)))
        },
    )
}
