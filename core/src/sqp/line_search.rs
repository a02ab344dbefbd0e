//! Globalization: the ℓ1 exact-penalty merit function, its penalty update,
//! and a backtracking line search with a second-order correction.
//!
//! ```text
//! φ_ν(x) = f(x) + ν θ(x),     θ(x) = Σ_i dist(c_i(x), [c_lo_i, c_hi_i])
//! D φ_ν(x; d) ≤ ∇fᵀd − ν (θ(x) − θ_lin(d))                      (directional derivative)
//! ν ≥ (∇fᵀd + ½ max(dᵀH̃d, 0)) / ((1 − ρ)(θ(x) − θ_lin(d)))     (Nocedal & Wright 18.36)
//! ```
//!
//! A full step rejected because the constraints' curvature spoils it (the
//! Maratos effect) is corrected by `d̂` solving `J d̂ = −c(x + d)` on the
//! working set with the step's KKT factorization, and `x + d + d̂` is tried
//! before backtracking.

use super::model::{Model, Point};

/// `ρ` of the penalty update.
const RHO: f64 = 0.1;

/// The merit function's value at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Merit {
    /// Scaled objective.
    pub f: f64,
    /// ℓ1 violation of the scaled constraints.
    pub theta: f64,
}

impl Merit {
    /// `f + ν θ`.
    pub fn value(&self, nu: f64) -> f64 {
        self.f + nu * self.theta
    }
}

/// The merit of a point.
pub fn merit(model: &Model, pt: &Point) -> Merit {
    Merit {
        f: pt.f,
        theta: model.violation(&pt.c).0,
    }
}

/// Fraction `κ` of Powell's multiplier rule in [`update_penalty`].
const MULTIPLIER_FRACTION: f64 = 0.1;

/// The penalty for a step: at least what makes the step a descent direction
/// of the merit function (N&W 18.36), and at least a fraction of Powell's
/// smoothed multiplier rule, `ν ≥ max(κ‖λ‖∞, ½(ν_prev + κ‖λ‖∞))`.
///
/// Without the second rule a step whose model decreases the objective needs
/// no penalty at all, and a violation can grow unchecked (HS007 from its
/// standard start jumped from 25 to 5e4). With the full rule (`κ = 1`, exact
/// for `ν > ‖λ*‖∞`) the merit function chokes Newton steps on the fish
/// strike (up to 171 iterations from a yawing start instead of 9). `κ = 0.1`
/// keeps every Hock–Schittkowski test and the fish starts at their best
/// iteration counts (measured with `tests/solver.rs` and `dmoc fish strike`).
pub fn update_penalty(
    nu: f64,
    gd: f64,
    curvature: f64,
    theta: f64,
    theta_lin: f64,
    lambda_max: f64,
) -> f64 {
    let k = MULTIPLIER_FRACTION * lambda_max;
    // A positive floor: with a constant objective (a feasibility problem) λ = 0.
    let powell = k.max(0.5 * (nu + k)).max(1e-4);
    let reduction = theta - theta_lin;
    if reduction <= 1e-14 * (1.0 + theta) {
        return powell;
    }
    let needed = (gd + 0.5 * curvature.max(0.0)) / ((1.0 - RHO) * reduction);
    if needed > powell {
        (1.5 * needed).max(1e-8)
    } else {
        powell
    }
}

/// The directional derivative bound `D` used by the Armijo test.
pub fn directional_derivative(gd: f64, nu: f64, theta: f64, theta_lin: f64) -> f64 {
    gd - nu * (theta - theta_lin)
}

/// Whether a trial merit value passes the Armijo test.
pub fn armijo(trial: f64, current: f64, eta: f64, alpha: f64, d: f64) -> bool {
    // Allow for round-off in the merit values near convergence.
    let slack = 10.0 * f64::EPSILON * current.abs().max(1.0);
    trial <= current + eta * alpha * d + slack
}
