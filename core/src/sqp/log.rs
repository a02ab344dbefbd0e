//! The iteration log, printed on request (`Settings::verbose`).

use super::status::{IterationRecord, Status, StepKind};

/// The header: problem size, the objective scale `s_f` and column titles.
pub fn header(n: usize, m: usize, nnz: usize, objective_scale: f64) -> String {
    format!(
        "dmoc SQP: {n} variables, {m} constraints, KKT nonzeros {nnz}, objective scale {objective_scale:.3e}\n\
         iter      objective    primal inf     dual inf    KKT error   ‖d‖∞       alpha     δ_w      penalty  qp  step"
    )
}

/// One line of the log.
pub fn line(r: &IterationRecord) -> String {
    let kind = match r.step_kind {
        None => "",
        Some(StepKind::Kkt) if r.second_order_correction => "kkt+soc",
        Some(StepKind::Kkt) => "kkt",
        Some(StepKind::Qp) => "qp",
        Some(StepKind::Elastic) => "elastic",
        Some(StepKind::Restoration) => "rest",
    };
    // Restoration points have no multipliers: no dual infeasibility, no KKT error.
    let measured = |v: f64| {
        if v.is_nan() {
            format!("{:>7}", "—")
        } else {
            format!("{v:.3e}")
        }
    };
    format!(
        "{:4}  {:+.8e}  {:.3e}  {}  {}  {:.2e}  {:.2e}  {:.1e}  {:.1e}  {:3}  {}",
        r.iteration,
        r.objective,
        r.primal_infeasibility,
        measured(r.dual_infeasibility),
        measured(r.kkt_error),
        r.step_norm,
        r.step_length,
        r.regularization,
        r.penalty,
        r.qp_iterations,
        kind
    )
}

/// The closing line.
pub fn footer(status: Status, message: &str, iterations: usize, seconds: f64) -> String {
    format!("status: {status} after {iterations} iterations, {seconds:.4} s: {message}")
}
