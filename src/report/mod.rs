//! What a run reports once it is over: the Theorem 2.2 check ([`theorem`]), the paper's claims
//! ([`mod@claims`]), `summary.json` ([`summary`]), and the long-horizon properties of a
//! run's `seconds.csv` ([`long_horizon`]).

pub mod claims;
pub mod long_horizon;
pub mod summary;
pub mod theorem;

pub use self::claims::{claims, Claim, Evidence};
pub use self::summary::{Baseline, Summary};
pub use self::theorem::TheoremCheck;
