//! A sparse sequential quadratic programming solver with exact Hessians.
//!
//! Generic: any smooth [`Nlp`](crate::nlp::Nlp) can be posed to it; DMOC
//! transcriptions are one client. Each iteration:
//!
//! 1. **Step** ([`step`]): the QP model of the problem at the iterate, with
//!    the exact Lagrangian Hessian. When the working set (equalities plus the
//!    inequalities and bounds believed active) is consistent, the step is one
//!    sparse `LDLᵀ` solve of the KKT system ([`kkt`]), with inertia control
//!    regularizing a Hessian that is not positive definite on the constraints'
//!    null space. Otherwise clarabel solves the QP with an element-wise
//!    convexified Hessian ([`qp`]); inconsistent linearizations get the
//!    ℓ1-elastic QP.
//! 2. **Globalization** ([`line_search`]): backtracking on the ℓ1 exact-penalty
//!    merit function, with a second-order correction of the full step against
//!    the Maratos effect. Where a full step is likely (unregularized, after
//!    full steps), its trial point is evaluated with its derivatives, so that
//!    accepting it costs no second evaluation
//!    ([`Settings::speculative_derivatives`]; the iterates are the same).
//! 3. **Recovery**: where no step can be computed or no step length is
//!    accepted, multipliers that have blown up are replaced by their
//!    least-squares estimate ([`multipliers`]), and an infeasible iterate
//!    goes through feasibility restoration — Levenberg–Marquardt on the
//!    constraint violation ([`restoration`]) — before the solve gives up.
//! 4. **Termination** ([`measures`]): IPOPT's scaled KKT error, default `1e-8`;
//!    a stationary point of the constraint violation that is not feasible ends
//!    as [`Status::LocallyInfeasible`].
//!
//! Deterministic: the same input gives the same bits.

pub mod bordered;
pub mod kkt;
pub mod line_search;
pub mod log;
pub mod measures;
pub mod model;
pub mod multipliers;
pub mod qp;
pub mod restoration;
pub mod settings;
pub mod solver;
pub mod status;
pub mod step;
pub mod supernodal;

pub use settings::Settings;
pub use solver::{POLISH_ITERATIONS, Solver, Start, solve};
pub use status::{IterationRecord, SolveResult, SqpError, Status, StepKind};
