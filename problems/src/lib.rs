//! dmoc-problems: one problem file per system, and the fish-study code.
//!
//! Every problem file is a `problem!` invocation; [`registry`] lists them
//! with their default instances for the command line.

#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]

pub mod cartpole;
pub mod double_pendulum;
pub mod fish;
pub mod pendulum;
pub mod registry;
pub mod rigid_body;

pub use cartpole::CartPole;
pub use double_pendulum::DoublePendulum;
pub use pendulum::Pendulum;
pub use rigid_body::RigidBody;
