//! # dmoc — discrete mechanics and optimal control
//!
//! A user declares a mechanical system — its Lagrangian, the forces that
//! drive it, a cost and constraints — in a short problem file with
//! [`problem!`]. dmoc derives the discrete Euler–Lagrange (Lagrange–
//! d'Alembert) equations by the midpoint rule, gets exact derivatives of the
//! discrete action from num-dual, transcribes everything into a sparse
//! nonlinear program and solves it with its own sparse SQP.
//!
//! This crate is the facade: it re-exports [`dmoc_core`] (the engine), the
//! problem files of [`problems`], and [`nalgebra`] for use inside problem
//! files. The `dmoc` command-line program lives here too.
//!
//! ## A problem file
//!
//! ```
//! dmoc::problem! {
//!     /// A pendulum swung up by a bounded torque.
//!     pub Pendulum {
//!         params { m = 1.0, l = 1.0, g = 9.81, tau_max = 2.0 }
//!         coords { theta }
//!         controls { tau }
//!         lagrangian { 0.5 * m * l * l * qd.theta * qd.theta + m * g * l * q.theta.cos() }
//!         forces { theta: u.tau }
//!         cost { u.tau * u.tau }
//!         constraints { -tau_max <= u.tau <= tau_max }
//!     }
//! }
//! # fn main() {
//! use dmoc::Problem;
//! let p = Pendulum::with_params(&[("l".into(), 0.5)]).unwrap();
//! assert_eq!(p.l, 0.5);
//! # }
//! ```
//!
//! ## The grammar
//!
//! A file is `doc* vis? Name { section* }`; every section is a keyword and a
//! braced body. Expressions are ordinary Rust over `q.<coordinate>`,
//! `qd.<coordinate>` (velocities), `u.<control>` and the parameters (plain
//! `f64`); they are evaluated in [`Real`] numbers that carry exact
//! derivatives.
//!
//! | section | meaning |
//! |---|---|
//! | `params { m = 1.0, ... }` | parameters with defaults, overridable at run time (`--param m=2`); a default may use earlier parameters |
//! | `derived { let ...; name = expr; }` | ordinary Rust run once per instance; `name = expr;` defines a derived parameter; `?` and `return Err(...)` reject bad parameters |
//! | `coords { theta, ... }`, `controls { tau, ... }` | generalized coordinates and controls, by name |
//! | `lagrangian { L }` | the Lagrangian `L(q, q̇)` (general path) |
//! | `mass_matrix { M }` `potential { V }` | `L = ½ q̇ᵀ M(q) q̇ − V(q)`: derivatives in the space of the coordinates `M` and `V` use (fast path) |
//! | `forces { let ...; theta: expr, ... }` | generalized forces `Q(q, u)` per coordinate (others zero) |
//! | `input_matrix { B }` | `Q = B(q) u`: the fast path for forces linear in the controls |
//! | `cost { K }` | running cost `K(q, u)` at the nodes, trapezoidal rule |
//! | `midpoint_cost { K }` | running cost `K(q̄, q̇̄)` at interval midpoints, midpoint rule |
//! | `constraints { lo <= e <= hi; e >= lo; e == v }` | path constraints at every node on `q`, `u`; `lo <= u.tau <= hi` on a single variable is a simple bound |
//! | `midpoint_constraints { ... }` | path constraints at every interval midpoint on `q`, `qd` |
//! | `outputs { nose: [x, y, z] }` | named functions of `q`; an instance may prescribe them at the end |
//! | `terminal { configuration = q, velocity = free }` | what the end condition must be (`q`, an output, `free` or `any`; `free`, `fixed` or `any`) |
//! | `time { fixed }` | `fixed`, `free` (the step is an unknown) or `any` |
//!
//! A variant reuses another file's system: `pub B = A { terminal { ... } time { ... } }`.

pub use dmoc_core::problem;
pub use dmoc_core::*;

/// The problem files shipped with dmoc.
pub mod problems {
    pub use dmoc_problems::*;
}
