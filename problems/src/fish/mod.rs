//! The knifefish prey strike (Postlethwaite et al. 2009), stated as in `shared/spec/fish-strike.md`.
//!
//! - [`body`]: the ellipsoid's masses, added masses and cost scales (spec §1);
//! - [`strike`]: the strike problem file (spec §3–§5), which its variants reuse;
//! - [`variants`]: fixed end velocity, head-only terminal, time-free;
//! - [`instance`]: the fish instance schema and the reference instance (§7);
//! - [`reachability`]: what a strike without a body force cannot reach;
//! - [`solve`]: initial guesses, the default multistart, and the result record;
//! - [`units`]: the units a strike is solved in (a fish of ordinary size);
//! - [`validation`]: the discretization checks of §6.
pub mod body;
pub mod instance;
pub mod reachability;
pub mod solve;
pub mod strike;
pub mod units;
pub mod validation;
pub mod variants;

pub use strike::FishStrike;
pub use variants::{FishFixedVelocity, FishHeadOnly, FishTimeFree};
