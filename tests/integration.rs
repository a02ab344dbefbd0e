//! The workspace's integration tests, all but [`mechanics`](../mechanics.rs)
//! (which the book runs by name), as the modules of one test binary: every
//! test binary is a whole-program (fat LTO) link of the release profile, and
//! six of them were the longest step of CI on two cores.
//!
//! Run one part by its module, e.g. `cargo test --release --test integration fish::`.

#[path = "cli.rs"]
mod cli;
#[path = "dsl.rs"]
mod dsl;
#[path = "fish.rs"]
mod fish;
#[path = "ocp.rs"]
mod ocp;
#[path = "solver.rs"]
mod solver;
