//! Globalization: the ℓ1 exact-penalty merit function, its penalty update,
//! and a backtracking line search with a second-order correction.
//!
//! ```text
//! φ_ν(x) = f(x) + ν θ₊(x),    θ(x) = Σ_i dist(c_i(x), [c_lo_i, c_hi_i]),  θ₊ = max(θ − θ_noise, 0)
//! D φ_ν(x; d) ≤ ∇fᵀd − ν (θ(x) − θ_lin(d))                      (directional derivative)
//! ν ≥ (∇fᵀd + ½ max(dᵀH̃d, 0)) / ((1 − ρ)(θ(x) − θ_lin(d)))     (Nocedal & Wright 18.36)
//! ```
//!
//! A full step rejected because the constraints' curvature spoils it (the
//! Maratos effect) is corrected by `d̂` solving `J d̂ = −c(x + d)` on the
//! working set with the step's KKT factorization, and `x + d + d̂` is tried
//! before backtracking; if it fails too, each backtracking step from
//! `α = 1/8` down tries the arc `x + α d + α² d̂` after the straight line
//! (the quadratic part of the violation at `α` is `α²` times that at the
//! full step).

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
    /// The violation the penalty term ignores (see [`violation_noise`]).
    pub noise: f64,
}

impl Merit {
    /// `f + ν θ₊`, with `θ₊ = max(θ − noise, 0)` (see [`above_noise`]).
    pub fn value(&self, nu: f64) -> f64 {
        self.f + nu * above_noise(self.theta, self.noise)
    }

    /// The merit of another point of the same solve.
    pub fn at(&self, f: f64, theta: f64) -> Merit {
        Merit { f, theta, ..*self }
    }
}

/// The merit of a point, `noise` as [`violation_noise`] gives it.
pub fn merit(model: &Model, pt: &Point, noise: f64) -> Merit {
    Merit {
        f: pt.f,
        theta: model.violation(&pt.c).0,
        noise,
    }
}

/// Fraction of the constraint tolerance below which the penalty term treats
/// the violation as round-off.
const NOISE_FRACTION: f64 = 1e-2;

/// The scaled ℓ1 violation counted as round-off: `NOISE_FRACTION ·
/// constraint_tol · min(1, min_i s_i)` — below it every row is a hundred
/// times inside the (unscaled) constraint tolerance.
///
/// At a feasible point the violation is round-off (`θ ≈ 1e-13`) that no step
/// can reduce, while a penalty driven up earlier in the solve (`ν = 4e6` on
/// a time-free `eua` strike) multiplies it: every trial's `ν Δθ ≈ 1e-6`
/// outweighed its objective decrease (`1e-7`), the line search cut the step
/// to `α = 1e-8` and the solve stalled at a KKT error of `5e-4` until the
/// iteration limit. Counting `θ` only above this floor, the Armijo test
/// there is on `f` alone, as in IPOPT's filter once `θ` is tiny.
pub fn violation_noise(model: &Model, constraint_tol: f64) -> f64 {
    let smallest = model.con_scale.iter().fold(1.0f64, |a, &s| a.min(s));
    NOISE_FRACTION * constraint_tol * smallest
}

/// `max(θ − noise, 0)`: the violation the penalty term sees.
pub fn above_noise(theta: f64, noise: f64) -> f64 {
    (theta - noise).max(0.0)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_penalty_term_ignores_a_violation_below_the_noise() {
        let noise = 1e-10;
        let current = Merit {
            f: 1.0,
            theta: 4e-13,
            noise,
        };
        let nu = 4e6;
        assert_eq!(current.value(nu), 1.0);
        assert_eq!(current.at(1.0, 3e-10).value(nu), 1.0 + nu * 2e-10);
        // The stalled time-free `eua` iterate: the objective falls by 1e-7,
        // the round-off of the violation rises by 2e-13, ν = 4e6. Below the
        // noise the step passes on the objective alone...
        let trial = current.at(1.0 - 1e-7, 6e-13);
        let dd = directional_derivative(-1e-7, nu, above_noise(4e-13, noise), 0.0);
        assert!(armijo(trial.value(nu), current.value(nu), 1e-4, 1.0, dd));
        // ...where the plain ℓ1 merit rejects every step length.
        let plain = |m: Merit| m.f + nu * m.theta;
        let dd_plain = directional_derivative(-1e-7, nu, 4e-13, 0.0);
        for k in 0..40 {
            let alpha = 0.5f64.powi(k);
            let t = current.at(1.0 - alpha * 1e-7, 4e-13 + 2e-13);
            assert!(!armijo(plain(t), plain(current), 1e-4, alpha, dd_plain));
        }
        // A violation above the noise still counts in full beyond it.
        let worse = current.at(1.0 - 1e-7, 1e-9);
        assert!(!armijo(worse.value(nu), current.value(nu), 1e-4, 1.0, dd));
    }
}
