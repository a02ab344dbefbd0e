//! Solving an optimal control problem end to end: transcription, initial
//! point, SQP, and the result record written as JSON and CSV.
//!
//! What does not live here: parsing instances (see [`crate::instance`]) and
//! several starts (see [`crate::multistart`]).

use std::io::Write;

use crate::in_units::InUnits;
use crate::nlp::EvalError;
use crate::sqp::{Settings, SolveResult, Solver, SqpError, Start, Status};
use crate::system::System;
use crate::transcription::{Dmoc, Guess, Spec, TranscriptionError};

/// Where a solve starts.
#[derive(Clone, Debug, PartialEq)]
pub enum StartPoint {
    /// A shaped guess of the transcription.
    Guess(Guess),
    /// An explicit point of the transcription's variables (optionally with multipliers).
    Point(Start),
}

/// The result of an optimal control solve, as written to `result.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OcpResult {
    /// The problem file's type name.
    pub problem: String,
    /// How the solve ended.
    pub status: Status,
    /// Why it ended.
    pub message: String,
    /// The objective (with the time term of a free horizon).
    pub objective: f64,
    /// The discrete cost `C_d` alone.
    pub cost: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall-clock seconds of the SQP.
    pub solve_seconds: f64,
    /// Unscaled constraint violation.
    pub primal_infeasibility: f64,
    /// Scaled dual infeasibility.
    pub dual_infeasibility: f64,
    /// Scaled KKT error.
    pub kkt_error: f64,
    /// The step `h`.
    pub h: f64,
    /// The duration `(N−1) h`.
    pub duration: f64,
    /// Node times.
    pub t: Vec<f64>,
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// Control names.
    pub controls: Vec<String>,
    /// Node configurations (N × n).
    pub q: Vec<Vec<f64>>,
    /// Node controls (N × m).
    pub u: Vec<Vec<f64>>,
    /// The final velocity (prescribed, or recovered from the final momentum).
    pub final_qdot: Vec<f64>,
    /// Parameter values the system was built with.
    pub params: std::collections::BTreeMap<String, f64>,
    /// The transcription's variables at the solution (for warm starts).
    #[serde(skip)]
    pub x: Vec<f64>,
    /// The multipliers at the solution (for warm starts).
    #[serde(skip)]
    pub lambda: Vec<f64>,
    /// The bound multipliers at the solution (for warm starts).
    #[serde(skip)]
    pub z: Vec<f64>,
}

impl OcpResult {
    /// A warm start from this result for a problem of the same structure.
    pub fn warm_start(&self) -> StartPoint {
        StartPoint::Point(Start {
            x: self.x.clone(),
            lambda: Some(self.lambda.clone()),
            z: Some(self.z.clone()),
        })
    }

    /// Writes the trajectory as CSV: `t`, the coordinates, the controls.
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let header: Vec<&str> = std::iter::once("t")
            .chain(self.coordinates.iter().map(String::as_str))
            .chain(self.controls.iter().map(String::as_str))
            .collect();
        writeln!(out, "{}", header.join(","))?;
        for k in 0..self.t.len() {
            let row: Vec<String> = std::iter::once(self.t[k])
                .chain(self.q[k].iter().copied())
                .chain(self.u[k].iter().copied())
                .map(|v| format!("{v:.17e}"))
                .collect();
            writeln!(out, "{}", row.join(","))?;
        }
        Ok(())
    }
}

/// Why a solve could not run (the solver's own outcomes are [`Status`]es).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OcpError {
    /// The instance does not fit the problem file.
    #[error(transparent)]
    Transcription(#[from] TranscriptionError),
    /// The solver rejected the problem.
    #[error(transparent)]
    Sqp(#[from] SqpError),
    /// The solution could not be evaluated (final velocity recovery).
    #[error("reading the solution: {0}")]
    Evaluation(#[from] EvalError),
    /// A continuation in `N` that cannot run as asked (see [`crate::continuation`]).
    #[error("continuation in N: {0}")]
    Continuation(String),
}

/// Transcribes `sys` with `spec`, solves it from `start`, and reads off the result.
pub fn solve(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    start: &StartPoint,
) -> Result<OcpResult, OcpError> {
    solve_with(&mut Solver::new(settings.clone()), sys, spec, start)
}

/// [`solve`] with a given [`Solver`] and its settings: a solver that has
/// solved (or [prepared](Solver::prepare) for) the same structure skips the
/// KKT symbolic analysis.
pub fn solve_with(
    solver: &mut Solver,
    sys: &dyn System,
    spec: &Spec,
    start: &StartPoint,
) -> Result<OcpResult, OcpError> {
    let mut nlp = Dmoc::new(sys, spec.clone())?;
    let start = match start {
        StartPoint::Guess(g) => Start::cold(nlp.guess(*g, None)),
        StartPoint::Point(p) => p.clone(),
    };
    // In the spec's units, if it states them (crate::in_units).
    let result = match nlp.nlp_units() {
        Some(units) => {
            if solver.settings.verbose {
                eprintln!(
                    "in the spec's units (objective unit {:e}): the iteration log is in them",
                    units.objective
                );
            }
            let in_units = units.start_in_units(&start);
            let result = solver.solve(&mut InUnits::new(&mut nlp, &units), &in_units)?;
            units.result_from_units(&mut nlp, result)?
        }
        None => solver.solve(&mut nlp, &start)?,
    };
    record(&mut nlp, result)
}

/// The result record of an SQP solve of a transcription.
pub fn record(nlp: &mut Dmoc<'_>, result: SolveResult) -> Result<OcpResult, OcpError> {
    let sys = nlp.system();
    let info = sys.info();
    let traj = nlp.trajectory(&result.x)?;
    let cost = nlp.discrete_cost(&result.x)?;
    Ok(OcpResult {
        problem: info.name.to_string(),
        status: result.status,
        message: result.message,
        objective: result.objective,
        cost,
        iterations: result.iterations,
        solve_seconds: result.solve_seconds,
        primal_infeasibility: result.primal_infeasibility,
        dual_infeasibility: result.dual_infeasibility,
        kkt_error: result.kkt_error,
        h: traj.h,
        duration: traj.h * (traj.t.len() - 1) as f64,
        t: traj.t,
        coordinates: info.coords.iter().map(|s| s.to_string()).collect(),
        controls: info.controls.iter().map(|s| s.to_string()).collect(),
        q: traj.q,
        u: traj.u,
        final_qdot: traj.final_qdot,
        params: sys
            .parameters()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        x: result.x,
        lambda: result.lambda,
        z: result.z,
    })
}

/// Warnings that an optimum may be under-resolved by its grid.
///
/// Coarse grids admit optima that are artefacts of the discretization (a
/// joint swinging several radians in one step); they vanish when `N` grows.
/// Two signs are reported, per coordinate: one step carrying more than a third
/// of the coordinate's total motion (with at least 8 nodes), and a zigzag at
/// the grid's scale (a second difference larger than the largest first
/// difference). Either means: solve again at more nodes, starting from this
/// solution resampled (continuation in `N`), before trusting it. These are
/// signs read off the trajectory; [`crate::resolution::check`] measures it
/// (the optimum refined on a grid twice as fine).
pub fn resolution_warnings(r: &OcpResult) -> Vec<String> {
    let mut out = Vec::new();
    let n = r.q.len();
    if n < 3 {
        return out;
    }
    for (i, name) in r.coordinates.iter().enumerate() {
        let steps: Vec<f64> = (0..n - 1)
            .map(|k| (r.q[k + 1][i] - r.q[k][i]).abs())
            .collect();
        let total: f64 = steps.iter().sum();
        let largest = steps.iter().copied().fold(0.0, f64::max);
        if total <= 1e-9 {
            continue;
        }
        let zigzag = (1..n - 1)
            .map(|k| (r.q[k + 1][i] - 2.0 * r.q[k][i] + r.q[k - 1][i]).abs())
            .fold(0.0, f64::max);
        if n >= 8 && largest > total / 3.0 {
            out.push(format!(
                "coordinate `{name}` moves {largest:.3} in a single step ({:.0}% of its total motion {total:.3}): \
                 the optimum may be an artefact of the coarse grid; solve it again at more nodes",
                100.0 * largest / total
            ));
        } else if zigzag > largest && largest > 1e-6 {
            out.push(format!(
                "coordinate `{name}` zigzags at the scale of the grid (second difference {zigzag:.3} > largest step \
                 {largest:.3}): the optimum may be under-resolved; solve it again at more nodes"
            ));
        }
    }
    out
}
