//! The DMOC transcription: a discrete-mechanics optimal control problem as a
//! sparse nonlinear program.
//!
//! - [`spec`]: the run-time data (horizon, boundary conditions, fixed
//!   controls) and their validation against the problem file;
//! - [`layout`]: where every variable and constraint row lives;
//! - [`dmoc`]: the [`Nlp`](crate::nlp::Nlp) implementation with exact derivatives;
//! - [`trajectory`]: initial guesses and trajectories read off a solution;
//! - [`units`]: the units a spec's quantities are measured in;
//! - [`characteristic_units`](mod@characteristic_units): the units of a spec that states none.

pub mod characteristic_units;
pub mod dmoc;
pub mod layout;
pub mod spec;
pub mod trajectory;
pub mod units;

pub use characteristic_units::characteristic_units;
pub use dmoc::Dmoc;
pub use layout::Layout;
pub use spec::{FreeTime, MAX_NODES, Spec, TranscriptionError};
pub use trajectory::{Guess, Trajectory};
pub use units::Units;

#[cfg(test)]
mod tests;
