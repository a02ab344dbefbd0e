//! Forward simulation: the variational (DEL) integrator and a classical
//! Runge–Kutta reference on the continuous Euler–Lagrange equations.
//!
//! - [`variational`]: step the discrete Lagrange–d'Alembert equations
//!   (A13)–(A14) forward by Newton's method with the exact Jacobian;
//! - [`runge_kutta`]: classical RK4 on `q̈ = a(q, q̇, u)`, the non-geometric
//!   peer used to show what a variational integrator buys.

pub mod runge_kutta;
pub mod variational;

pub use runge_kutta::rk4;
pub use variational::{DiscreteTrajectory, IntegratorError, NewtonSettings, simulate};
