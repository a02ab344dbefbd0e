//! Solver settings, with their documented defaults.

use super::kkt::InertiaSettings;

/// Settings of the SQP solver. `Settings::default()` is what `dmoc solve` uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Tolerance on the scaled KKT error (IPOPT's overall NLP error). Default `1e-8`.
    pub tol: f64,
    /// Tolerance on the unscaled constraint violation `‖c − proj(c)‖∞`. Default `1e-8`.
    pub constraint_tol: f64,
    /// Constraint violation that a converged solve polishes down to: once the
    /// tolerances above hold with a larger unscaled violation, at most
    /// [`POLISH_ITERATIONS`](super::POLISH_ITERATIONS) more iterations
    /// are taken (Newton steps converge quadratically there), and the converged
    /// point is kept if they leave the tolerances. `constraint_tol` or more
    /// switches polishing off. Default `1e-10`.
    pub polish_tol: f64,
    /// Tolerance on the unscaled dual infeasibility `‖∇f + Jᵀλ + z‖∞`. Default `1e-4`.
    pub dual_tol: f64,
    /// Iteration limit. Default 500.
    pub max_iterations: usize,
    /// Wall-clock limit in seconds. Default unlimited.
    pub max_seconds: f64,
    /// Print the iteration log to standard error. Default `false`.
    pub verbose: bool,
    /// Gradient-based scaling of objective and constraints at the starting
    /// point, so that no gradient entry exceeds this (IPOPT's
    /// `nlp_scaling_max_gradient`); `None` disables scaling. Default `Some(100.0)`.
    pub scaling_max_gradient: Option<f64>,
    /// Armijo constant of the line search. Default `1e-4`.
    pub armijo: f64,
    /// Smallest step length before the line search gives up. Default `1e-12`.
    pub min_step: f64,
    /// Largest penalty parameter of the ℓ1 merit function before the problem
    /// is examined for local infeasibility. Default `1e10`.
    pub max_penalty: f64,
    /// Feasibility restorations a solve may start where no step can be
    /// computed or taken (see [`super::restoration`]); `0` disables them.
    /// Default 3.
    pub max_restorations: usize,
    /// Resets of blown-up multipliers to their least-squares estimate a
    /// solve may make where it cannot go on (see [`super::multipliers`]);
    /// `0` disables them. Default 3.
    pub max_multiplier_resets: usize,
    /// Where a full step is likely (an unregularized step after two full
    /// steps), evaluate its trial point with its derivatives in one
    /// evaluation, so that accepting it needs no second one; a rejected trial
    /// then costs a derivative evaluation instead of a value evaluation. The
    /// iterates are the same either way. Default `true`.
    pub speculative_derivatives: bool,
    /// Inertia-control parameters of the KKT factorization.
    pub inertia: InertiaSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-8,
            constraint_tol: 1e-8,
            polish_tol: 1e-10,
            dual_tol: 1e-4,
            max_iterations: 500,
            max_seconds: f64::INFINITY,
            verbose: false,
            scaling_max_gradient: Some(100.0),
            armijo: 1e-4,
            min_step: 1e-12,
            max_penalty: 1e10,
            max_restorations: 3,
            max_multiplier_resets: 3,
            speculative_derivatives: true,
            inertia: InertiaSettings::default(),
        }
    }
}
