//! Several starts of one optimal control problem, solved in parallel; the
//! best optimum kept.
//!
//! DMOC problems are not convex: an instance can have several local optima,
//! and which one a local solver reaches depends on where it starts. A
//! deterministic set of named starts is solved in parallel (each with its own
//! transcription), and the best optimal result is kept — ties broken by the
//! order of the starts, so the outcome does not depend on scheduling. The
//! outcome also says how many starts reached the best optimum, which tells a
//! user how much to trust it. Here too: seeded random starts (smooth bumps
//! on a base guess, the same on every run) and the generic start list of
//! `dmoc solve --multistart`. What does not live here: which starts make
//! sense for a given system (see the problem files' own code, e.g. the fish).

use rayon::prelude::*;

use crate::ocp::{self, OcpError, OcpResult, StartPoint};
use crate::random::Xorshift;
use crate::sqp::{Settings, Solver, Start, Status};
use crate::system::System;
use crate::transcription::{Dmoc, Guess, Spec};

/// The most starts one multistart takes: every start is materialized (a
/// trajectory and its result) before the best is picked, so ten thousand
/// starts of a large transcription already hold gigabytes.
pub const MAX_STARTS: usize = 10_000;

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
    /// Its unscaled constraint violation at the end.
    pub primal_infeasibility: f64,
    /// Why its solve ended (the solver's message, or why it could not run).
    pub message: String,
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

    /// The indices of at most `k` distinct optima ([`same_optimum`]),
    /// cheapest first, each the earliest start that reached it (a basin hop
    /// that only repeats an optimum to round-off is not its origin).
    pub fn distinct_optima(&self, k: usize) -> Vec<usize> {
        let objective = |i: usize| self.results[i].as_ref().map_or(f64::NAN, |r| r.objective);
        let mut optimal: Vec<usize> = (0..self.results.len())
            .filter(|&i| {
                self.results[i]
                    .as_ref()
                    .is_some_and(|r| r.status == Status::Optimal)
            })
            .collect();
        // Stable: equal objectives keep the order of the starts.
        optimal.sort_by(|&a, &b| objective(a).total_cmp(&objective(b)));
        let mut distinct: Vec<usize> = Vec::new();
        for i in optimal {
            match distinct
                .iter()
                .position(|&d| same_optimum(objective(i), objective(d)))
            {
                Some(p) if i < distinct[p] => distinct[p] = i,
                Some(_) => {}
                None if distinct.len() < k => distinct.push(i),
                None => {}
            }
        }
        distinct
    }

    /// One line for progress reports: how many starts at `nodes` nodes were
    /// optimal, the best and where it came from, the wall time.
    pub fn summary(&self, nodes: usize) -> String {
        let optimal = self
            .runs
            .iter()
            .filter(|r| r.status == Status::Optimal)
            .count();
        let best = match self.best {
            Some(b) => format!(
                "best {:.6} ({}, reached by {})",
                self.runs[b].objective,
                self.runs[b].name,
                self.reached_best()
            ),
            None => "none optimal".to_string(),
        };
        format!(
            "{} start{} at N = {nodes}: {optimal} optimal, {best} — {:.2} s",
            self.runs.len(),
            if self.runs.len() == 1 { "" } else { "s" },
            self.seconds
        )
    }

    /// Appends the runs of `more` (solved after these); its best becomes the
    /// best if `takes_best`, and `reached_best` is recounted over all runs.
    pub fn append(&mut self, more: Multistart, takes_best: bool) {
        let offset = self.runs.len();
        if takes_best && let Some(b) = more.best {
            self.best = Some(offset + b);
        }
        self.runs.extend(more.runs);
        self.results.extend(more.results);
        self.seconds += more.seconds;
        let best = self.best_result().map(|r| r.objective);
        for run in &mut self.runs {
            run.reached_best = run.status == Status::Optimal
                && best.is_some_and(|b| same_optimum(run.objective, b));
        }
    }
}

/// Whether two objectives are the same optimum ([`SAME_OPTIMUM`]).
pub fn same_optimum(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_OPTIMUM * b.abs().max(1.0)
}

/// The seed of random start 0 (start `i` is seeded with `RANDOM_SEED + i`).
pub const RANDOM_SEED: u64 = 0x5EED;

/// Random start `i` (from 0), named `random-{i+1}`: `base` plus, on every
/// coordinate `c`, a half-sine `a sin(πt/T)` and a full sine `b sin(2πt/T)`
/// with `a` uniform in `±amplitudes[c]` and `b` in `±amplitudes[c]/2`, both
/// in units of `units[c]` (a body length, say; 1 for plain units),
/// projected onto the bounds. Both bumps vanish at the ends, so the
/// boundary values of `base` stay; the generator is seeded with
/// `RANDOM_SEED + i`, so start `i` is the same on every run and machine.
pub fn random_start(
    nlp: &Dmoc<'_>,
    base: &[f64],
    amplitudes: &[f64],
    units: &[f64],
    i: usize,
) -> NamedStart {
    let mut rng = Xorshift::new(RANDOM_SEED + i as u64);
    let mut x = base.to_vec();
    for (c, (&amp, &unit)) in amplitudes.iter().zip(units).enumerate() {
        let a = rng.uniform(-amp, amp) * unit;
        let b = rng.uniform(-0.5 * amp, 0.5 * amp) * unit;
        nlp.add_sine(&mut x, c, 1, a);
        nlp.add_sine(&mut x, c, 2, b);
    }
    nlp.clamp(&mut x);
    NamedStart {
        name: format!("random-{}", i + 1),
        start: StartPoint::Point(Start::cold(x)),
    }
}

/// The amplitude of the generic random starts on every coordinate: one unit
/// of the coordinate (a radian, a metre, or the spec's unit of it) — the
/// size of the swings of the pendulum-like systems `dmoc solve` serves.
pub const GENERIC_AMPLITUDE: f64 = 1.0;

/// The unit of every coordinate the spec is solved in: its
/// [`Units::coordinates`](crate::transcription::Units), or `1`.
pub fn coordinate_units(spec: &Spec) -> Vec<f64> {
    match &spec.units {
        Some(u) => u.coordinates.clone(),
        None => vec![1.0; spec.start_q.len()],
    }
}

/// `k` starts for any problem: the shape `first` (the instance's guess),
/// the other shape, then [`random_start`]s on the straight line with
/// [`GENERIC_AMPLITUDE`] on every coordinate, in [`coordinate_units`].
pub fn generic_starts(nlp: &Dmoc<'_>, first: Guess, k: usize) -> Vec<NamedStart> {
    let other = match first {
        Guess::Linear => Guess::Quadratic,
        Guess::Quadratic => Guess::Linear,
    };
    let name = |g: Guess| match g {
        Guess::Linear => "linear",
        Guess::Quadratic => "quadratic",
    };
    let mut starts: Vec<NamedStart> = [first, other]
        .into_iter()
        .take(k)
        .map(|g| NamedStart {
            name: name(g).to_string(),
            start: StartPoint::Guess(g),
        })
        .collect();
    if k > 2 {
        let base = nlp.guess(Guess::Linear, None);
        let units = coordinate_units(nlp.spec());
        let amplitudes = vec![GENERIC_AMPLITUDE; units.len()];
        starts.extend((0..k - 2).map(|i| random_start(nlp, &base, &amplitudes, &units, i)));
    }
    starts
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
    // Validate once, so that bad data is an error rather than N failed
    // starts; and with several starts analyse the KKT structure once, for
    // every start's solver (a single start analyses it in its own solve, and
    // its `solve_seconds` count the analysis, like IPOPT's own time).
    spec.validate(sys)?;
    log::info!(
        "solving {} start{} at N = {} …",
        starts.len(),
        if starts.len() == 1 { "" } else { "s" },
        spec.nodes
    );
    let mut solver = Solver::new(settings.clone());
    if starts.len() > 1 {
        solver.prepare(&Dmoc::new(sys, spec.clone())?)?;
    }
    let outcomes: Vec<Result<OcpResult, OcpError>> = starts
        .par_iter()
        .map(|s| ocp::solve_with(&mut solver.clone(), sys, spec, &s.start))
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
                    && best_objective.is_some_and(|b| same_optimum(r.objective, b)),
                primal_infeasibility: r.primal_infeasibility,
                message: r.message.clone(),
            },
            Err(e) => StartRun {
                name: s.name.clone(),
                status: Status::NumericalError,
                objective: f64::NAN,
                iterations: 0,
                solve_seconds: 0.0,
                reached_best: false,
                primal_infeasibility: f64::NAN,
                message: format!("the solve could not run: {e}"),
            },
        })
        .collect();
    let ms = Multistart {
        runs,
        results: outcomes.into_iter().map(Result::ok).collect(),
        best,
        seconds: t0.elapsed().as_secs_f64(),
    };
    log::info!("{}", ms.summary(spec.nodes));
    Ok(ms)
}
