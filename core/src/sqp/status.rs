//! Solver outcomes: the status, the final figures and the iteration log.

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The scaled KKT conditions hold to the tolerance.
    Optimal,
    /// The iterates converged to a stationary point of the constraint violation
    /// that is not feasible: the problem is (locally) infeasible.
    LocallyInfeasible,
    /// The iteration limit was reached.
    IterationLimit,
    /// The time limit was reached.
    TimeLimit,
    /// The solver could not make progress (line search or linear algebra failure).
    NumericalError,
}

impl Status {
    /// The status as a word, e.g. `optimal`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::LocallyInfeasible => "locally_infeasible",
            Status::IterationLimit => "iteration_limit",
            Status::TimeLimit => "time_limit",
            Status::NumericalError => "numerical_error",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a step was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Direct sparse KKT solve on the working set.
    Kkt,
    /// Convex QP (clarabel) with the convexified Hessian.
    Qp,
    /// Elastic (ℓ1) QP: the linearized constraints were inconsistent.
    Elastic,
    /// A Levenberg–Marquardt step of feasibility restoration (no SQP step could be computed or taken).
    Restoration,
}

/// One line of the iteration log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct IterationRecord {
    /// Iteration number (0 is the starting point).
    pub iteration: usize,
    /// Objective (unscaled).
    pub objective: f64,
    /// Unscaled constraint violation `‖c − proj(c)‖∞`.
    pub primal_infeasibility: f64,
    /// Scaled dual infeasibility.
    pub dual_infeasibility: f64,
    /// The scaled KKT error that termination tests.
    pub kkt_error: f64,
    /// `‖d‖∞` of the step taken from this point (0 on the last line).
    pub step_norm: f64,
    /// Step length `α`.
    pub step_length: f64,
    /// Hessian regularization `δ_w`.
    pub regularization: f64,
    /// QP solver iterations (0 for a direct KKT step).
    pub qp_iterations: usize,
    /// Penalty parameter of the merit function.
    pub penalty: f64,
    /// How the step was computed.
    pub step_kind: Option<StepKind>,
    /// Whether a second-order correction was accepted.
    pub second_order_correction: bool,
}

/// The result of a solve.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SolveResult {
    /// How the solve ended.
    pub status: Status,
    /// The final point.
    pub x: Vec<f64>,
    /// Constraint multipliers (stationarity `∇f + Jᵀλ + z = 0`).
    pub lambda: Vec<f64>,
    /// Bound multipliers (`z_j ≤ 0` at a lower bound, `≥ 0` at an upper bound).
    pub z: Vec<f64>,
    /// Objective at `x`.
    pub objective: f64,
    /// Unscaled constraint violation at `x`.
    pub primal_infeasibility: f64,
    /// Scaled dual infeasibility at `x`.
    pub dual_infeasibility: f64,
    /// Scaled complementarity at `x`.
    pub complementarity: f64,
    /// The scaled KKT error at `x`.
    pub kkt_error: f64,
    /// The objective scale `s_f` the solver chose at the start (1: unscaled).
    pub objective_scale: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Wall-clock seconds.
    pub solve_seconds: f64,
    /// Of which in evaluations of the NLP (functions and derivatives).
    pub evaluation_seconds: f64,
    /// Of which in computing steps (KKT factorizations and solves, QPs).
    pub step_seconds: f64,
    /// The iteration log.
    pub log: Vec<IterationRecord>,
    /// A sentence on why the solve ended.
    pub message: String,
}

/// Errors that prevent a solve from starting.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SqpError {
    /// The problem data are inconsistent.
    #[error("invalid problem: {0}")]
    InvalidProblem(String),
    /// The starting point cannot be evaluated.
    #[error("cannot evaluate the problem at the starting point: {0}")]
    Evaluation(#[from] crate::nlp::EvalError),
    /// The KKT structure cannot be analysed.
    #[error(transparent)]
    Kkt(#[from] super::kkt::KktError),
}
