//! The DMOC transcription: a discrete-mechanics optimal control problem as a
//! sparse nonlinear program.
//!
//! - [`spec`]: the run-time data (horizon, boundary conditions, fixed
//!   controls) and their validation against the problem file;
//! - [`layout`]: where every variable and constraint row lives;
//! - [`dmoc`]: the [`Nlp`](crate::nlp::Nlp) implementation with exact derivatives;
//! - [`trajectory`]: initial guesses and trajectories read off a solution.

pub mod dmoc;
pub mod layout;
pub mod spec;
pub mod trajectory;

pub use dmoc::Dmoc;
pub use layout::Layout;
pub use spec::{FreeTime, MAX_NODES, Spec, TranscriptionError};
pub use trajectory::{Guess, Trajectory};

#[cfg(test)]
mod tests;
