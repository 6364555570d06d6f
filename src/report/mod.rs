//! What a run reports once it is over: the Theorem 2.2 check ([`theorem`]), the paper's claims
//! ([`mod@claims`]), `summary.json` ([`summary`]), and the long-horizon properties of a
//! run's `seconds.csv` ([`long_horizon`]). The tables render themselves (`Display`):
//! [`ClaimsTable`], [`HittingTimes`], and a whole [`Summary`] as `smfel run` prints it.

pub mod baseline;
pub mod claims;
pub mod html;
pub mod long_horizon;
pub mod phases;
pub mod study_html;
pub mod summary;
pub(crate) mod text;
pub mod theorem;

pub use self::baseline::Baseline;
pub use self::claims::{claims, Claim, ClaimId, ClaimsTable, Evidence, Verdict};
pub use self::summary::Summary;
pub use self::theorem::{HittingTimes, TheoremCheck};
