//! Several starts of one optimal control problem, solved in parallel; the
//! best optimum kept.
//!
//! DMOC problems are not convex: an instance can have several local optima,
//! and which one a local solver reaches depends on where it starts. A
//! deterministic set of named starts is solved in parallel (each with its own
//! transcription), and the best optimal result is kept — ties broken by the
//! order of the starts, so the outcome does not depend on scheduling. The
//! outcome also says how many starts reached the best optimum, which tells a
//! user how much to trust it. What does not live here: which starts make
//! sense for a given system (see the problem files' own code, e.g. the fish).

use rayon::prelude::*;

use crate::ocp::{self, OcpError, OcpResult, StartPoint};
use crate::sqp::{Settings, Status};
use crate::system::System;
use crate::transcription::Spec;

/// A start with a name for reports.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedStart {
    /// E.g. `linear`, `roll-`.
    pub name: String,
    /// Where the solve starts.
    pub start: StartPoint,
}

/// One start's outcome, as reported.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartRun {
    /// The start's name.
    pub name: String,
    /// How its solve ended.
    pub status: Status,
    /// Its objective.
    pub objective: f64,
    /// Its iterations.
    pub iterations: usize,
    /// Its solve time.
    pub solve_seconds: f64,
    /// Whether it reached the best optimum (objective within `1e-6` relative).
    pub reached_best: bool,
}

/// The outcome of a multistart.
#[derive(Clone, Debug)]
pub struct Multistart {
    /// Every start's outcome, in the order given.
    pub runs: Vec<StartRun>,
    /// Every start's result (`None` where the solve could not run).
    pub results: Vec<Option<OcpResult>>,
    /// The index of the best optimal result, if any start was optimal.
    pub best: Option<usize>,
    /// Wall-clock seconds of the whole multistart.
    pub seconds: f64,
}

impl Multistart {
    /// The best optimal result.
    pub fn best_result(&self) -> Option<&OcpResult> {
        self.best.and_then(|i| self.results[i].as_ref())
    }
    /// How many starts reached the best optimum.
    pub fn reached_best(&self) -> usize {
        self.runs.iter().filter(|r| r.reached_best).count()
    }
}

/// Relative tolerance for "the same optimum" by objective.
pub const SAME_OPTIMUM: f64 = 1e-6;

/// Solves `sys` with `spec` from every start in parallel.
///
/// Fails only if the transcription itself cannot be built (bad data);
/// solver outcomes of single starts are reported in [`Multistart::runs`].
pub fn solve(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    starts: &[NamedStart],
) -> Result<Multistart, OcpError> {
    let t0 = std::time::Instant::now();
    // Validate once, so that bad data is an error rather than N failed starts.
    spec.validate(sys)?;
    let outcomes: Vec<Result<OcpResult, OcpError>> = starts
        .par_iter()
        .map(|s| ocp::solve(sys, spec, settings, &s.start))
        .collect();
    let mut best: Option<usize> = None;
    for (i, o) in outcomes.iter().enumerate() {
        if let Ok(r) = o
            && r.status == Status::Optimal
            && best.is_none_or(|b| match &outcomes[b] {
                Ok(rb) => r.objective < rb.objective,
                Err(_) => true,
            })
        {
            best = Some(i);
        }
    }
    let best_objective = best
        .and_then(|b| outcomes[b].as_ref().ok())
        .map(|r| r.objective);
    let runs = outcomes
        .iter()
        .zip(starts)
        .map(|(o, s)| match o {
            Ok(r) => StartRun {
                name: s.name.clone(),
                status: r.status,
                objective: r.objective,
                iterations: r.iterations,
                solve_seconds: r.solve_seconds,
                reached_best: r.status == Status::Optimal
                    && best_objective.is_some_and(|b| {
                        (r.objective - b).abs() <= SAME_OPTIMUM * b.abs().max(1.0)
                    }),
            },
            Err(_) => StartRun {
                name: s.name.clone(),
                status: Status::NumericalError,
                objective: f64::NAN,
                iterations: 0,
                solve_seconds: 0.0,
                reached_best: false,
            },
        })
        .collect();
    Ok(Multistart {
        runs,
        results: outcomes.into_iter().map(Result::ok).collect(),
        best,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
