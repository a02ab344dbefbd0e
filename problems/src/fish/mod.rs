//! The knifefish prey strike (Postlethwaite et al. 2009), stated as in `shared/spec/fish-strike.md`.
//!
//! - [`body`]: the ellipsoid's masses, added masses and cost scales (spec §1);
//! - [`strike`]: the strike problem file (spec §3–§5), which its variants reuse.
pub mod body;
pub mod strike;
pub mod validation;

pub use strike::FishStrike;
