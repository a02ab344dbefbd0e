//! Continuation in `N`: the optima of a multistart on a coarse grid, resampled
//! to grids twice as fine at a time and refined there, each on its branch.
//!
//! Coarse grids are cheap to search but admit optima that are artefacts of
//! the grid (a joint swinging several radians in one step), and rank the
//! genuine ones by a cost that is only `O(h²)` accurate. So the starts are
//! solved at `coarse_nodes`, the best [`REFINED_OPTIMA`] distinct optima (and
//! the cheapest resolved one if all of those look under-resolved; see
//! [`to_refine`]) are
//! carried — trajectory and multipliers — to a grid twice as fine, refined
//! there with at most [`REFINE_ITERATIONS`] iterations, and so on up to the
//! problem's own `N`; the best refined optimum is the answer. A refinement
//! from a grid half as fine starts close to its branch's optimum and
//! converges in a few iterations; one that wanders off is cut by the limit.
//! When every refinement on a grid ends so (the coarser grid's optima were
//! its artefacts), the starts are solved on that grid, and the continuation
//! goes on from its optima.
//!
//! What does not live here: which starts to solve (see [`crate::multistart`],
//! and the fish's own, which it hands to [`solve_with`]).

use crate::basin_hopping::{self, Hopping, Round};
use crate::multistart::{self, Multistart, NamedStart, StartRun};
use crate::ocp::{self, OcpError, OcpResult, StartPoint};
use crate::sqp::{Settings, Start, Status};
use crate::system::System;
use crate::transcription::{Dmoc, Guess, Layout, Spec};

/// How many distinct optima of each grid are refined on the next.
pub const REFINED_OPTIMA: usize = 3;

/// Iteration limit of a refinement. On the fish strikes measured a
/// refinement took 3–20 iterations; a head-only one that left its branch
/// took 223 iterations of slow convexified QP steps (13.5 s at N = 80) to
/// reach a costlier optimum than another refinement found in 10.
pub const REFINE_ITERATIONS: usize = 50;

/// The best [`REFINED_OPTIMA`] distinct optimal results of a multistart
/// (objectives apart by more than [`multistart::SAME_OPTIMUM`]), cheapest
/// first, each with the name of the first run that reached it.
pub fn best_distinct(ms: &Multistart) -> Vec<(String, OcpResult)> {
    ms.distinct_optima(REFINED_OPTIMA)
        .into_iter()
        .filter_map(|i| Some((ms.runs[i].name.clone(), ms.results[i].clone()?)))
        .collect()
}

/// The optima of `ms` to refine on the next grid: its [`best_distinct`], and,
/// when every one of those is flagged by [`ocp::resolution_warnings`], also
/// the cheapest optimum that is not.
///
/// A flagged optimum is likely an artefact of the grid (a joint swinging
/// radians in one step) whose branch ends on the finer grid: when the
/// cheapest few coarse optima are all such, every refinement failed and the
/// whole multistart ran again on the fine grid.
pub fn to_refine(ms: &Multistart) -> Vec<(String, OcpResult)> {
    let mut kept = best_distinct(ms);
    if kept.is_empty()
        || kept
            .iter()
            .any(|(_, r)| ocp::resolution_warnings(r).is_empty())
    {
        return kept;
    }
    let resolved = ms
        .results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.as_ref().map(|r| (i, r)))
        .filter(|(_, r)| r.status == Status::Optimal && ocp::resolution_warnings(r).is_empty())
        .min_by(|a, b| a.1.objective.total_cmp(&b.1.objective).then(a.0.cmp(&b.0)));
    if let Some((i, r)) = resolved {
        kept.push((ms.runs[i].name.clone(), r.clone()));
    }
    kept
}

/// A start on `fine` from `coarse`, an optimum of the same problem solved on
/// `coarse_layout`: its trajectory resampled ([`Dmoc::resample_into`]), a
/// free final velocity taken over, and its multipliers carried
/// ([`Layout::carry_multipliers`]).
pub fn refinement_start(
    fine: &Dmoc<'_>,
    coarse_layout: &Layout,
    name: &str,
    coarse: &OcpResult,
) -> NamedStart {
    let mut x = fine.guess(Guess::Linear, None);
    fine.resample_into(&mut x, &coarse.t, &coarse.q, &coarse.u);
    if let Some(r) = fine.layout().end_velocity() {
        for (idx, v) in r.zip(&coarse.final_qdot) {
            x[idx] = *v;
        }
    }
    fine.clamp(&mut x);
    NamedStart {
        name: name.to_string(),
        start: StartPoint::Point(Start {
            x,
            lambda: fine
                .layout()
                .carry_multipliers(coarse_layout, &coarse.lambda),
            z: None,
        }),
    }
}

/// One grid of a continuation: its node count and every solve's outcome.
#[derive(Clone, Debug)]
pub struct Level {
    /// `N` of this grid.
    pub nodes: usize,
    /// Whether its solves refine the optima of the grid before (else they
    /// are the starts themselves: on the coarse grid, or on the problem's
    /// own grid when nothing could be refined).
    pub refined: bool,
    /// The solves on it.
    pub runs: Vec<StartRun>,
}

/// The outcome of a continuation.
#[derive(Clone, Debug)]
pub struct Continuation {
    /// Every grid, coarsest first; the last is the problem's own `N`.
    pub levels: Vec<Level>,
    /// The solves on the problem's own grid — the refinements, or the starts
    /// when nothing could be refined; its best is the answer.
    pub last: Multistart,
    /// The basin hopping on the coarse grid (its hops are runs of
    /// `levels[0]`), and on a grid whose starts were solved because every
    /// refinement on it ended (runs of that level).
    pub hop_rounds: Vec<Round>,
    /// Problems met on the way: no optimum to refine, a grid on which every
    /// refinement ended (its starts solved there instead), or the cheapest
    /// coarse branch lost in a refinement.
    pub warnings: Vec<String>,
    /// Wall-clock seconds of the whole continuation.
    pub seconds: f64,
}

/// Continuation from `coarse_nodes` to `spec.nodes`, grids doubling: the
/// starts `starts(coarse)` (built on the coarse transcription) solved with
/// `settings`, then the refinements ([`refinement_start`]). If no refinement
/// on a grid below the problem's converges, the starts are solved on that
/// grid and its optima refined on from there, with a warning; if nothing is
/// left to refine even so (or on the coarse or the problem's own grid), the
/// starts `starts(fine)` are solved on the problem's own grid instead, with
/// a warning. Fails only on bad data (like [`multistart::solve`]) or a
/// `coarse_nodes` outside `3 ≤ coarse_nodes < N`.
pub fn solve(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    coarse_nodes: usize,
    starts: impl Fn(&Dmoc<'_>) -> Vec<NamedStart>,
) -> Result<Continuation, OcpError> {
    solve_with(
        sys,
        spec,
        settings,
        coarse_nodes,
        |nlp| Ok(starts(nlp)),
        |fine, layout, name, coarse| Ok(refinement_start(fine, layout, name, coarse)),
        None,
    )
}

/// [`solve`] with the refinement starts built by `refinement(fine,
/// coarse_layout, name, coarse_optimum)` and fallible start builders (a
/// problem's own starts, such as the fish's, which seed some starts by
/// solving other problems first); with `hopping`, the coarse multistart is
/// improved by basin hopping ([`basin_hopping::improve`]) before its best
/// optima are refined.
pub fn solve_with<E: From<OcpError>>(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    coarse_nodes: usize,
    starts: impl Fn(&Dmoc<'_>) -> Result<Vec<NamedStart>, E>,
    refinement: impl Fn(&Dmoc<'_>, &Layout, &str, &OcpResult) -> Result<NamedStart, E>,
    hopping: Option<&Hopping>,
) -> Result<Continuation, E> {
    let t0 = std::time::Instant::now();
    // The problem's own transcription first, so that bad data is reported for it.
    let own = Dmoc::new(sys, spec.clone()).map_err(OcpError::from)?;
    if coarse_nodes < 3 || coarse_nodes >= spec.nodes {
        return Err(OcpError::Continuation(format!(
            "the coarse grid needs at least 3 nodes and fewer than the problem's N = {}; got {coarse_nodes}",
            spec.nodes
        ))
        .into());
    }
    drop(own);
    let at = |nodes: usize| Spec {
        nodes,
        ..spec.clone()
    };
    let coarse = Dmoc::new(sys, at(coarse_nodes)).map_err(OcpError::from)?;
    let named = starts(&coarse)?;
    let mut layout = coarse.layout().clone();
    drop(coarse);
    let mut ms = multistart::solve(sys, &at(coarse_nodes), settings, &named)?;
    let mut hop_rounds = Vec::new();
    if let Some(h) = hopping {
        (ms, hop_rounds) = basin_hopping::improve(sys, &at(coarse_nodes), settings, ms, h)?;
    }
    let mut levels = vec![Level {
        nodes: coarse_nodes,
        refined: false,
        runs: ms.runs.clone(),
    }];
    let mut warnings = Vec::new();
    let refine = Settings {
        max_iterations: settings.max_iterations.min(REFINE_ITERATIONS),
        ..settings.clone()
    };
    let mut nodes = coarse_nodes;
    // The cheapest branch of the optima refined, if lost on the way.
    let mut lost: Option<String> = None;
    let mut kept: Vec<(String, OcpResult)> = to_refine(&ms)
        .into_iter()
        .map(|(name, r)| (format!("{name} (N = {coarse_nodes})"), r))
        .collect();
    while nodes < spec.nodes && !kept.is_empty() {
        nodes = (2 * nodes).min(spec.nodes);
        let refined_from = nodes;
        let fine = Dmoc::new(sys, at(nodes)).map_err(OcpError::from)?;
        let named = kept
            .iter()
            .map(|(name, r)| refinement(&fine, &layout, name, r))
            .collect::<Result<Vec<NamedStart>, E>>()?;
        layout = fine.layout().clone();
        drop(fine);
        ms = multistart::solve(sys, &at(nodes), &refine, &named)?;
        // `named` is cheapest branch first: say so if that branch is lost.
        if ms.runs[0].status != Status::Optimal && lost.is_none() {
            lost = Some(format!(
                "the refinement of the cheapest coarse branch ({}) ended {} at N = {nodes}; the optimum reported is a costlier branch's (a multistart on the fine grid itself would tell)",
                ms.runs[0].name, ms.runs[0].status
            ));
        }
        levels.push(Level {
            nodes,
            refined: true,
            runs: ms.runs.clone(),
        });
        kept = to_refine(&ms);
        if kept.is_empty() && refined_from < spec.nodes {
            // Every branch ended here: the coarser grid's optima were its
            // artefacts. The starts on this grid (with the hopping), and the
            // continuation on from its optima: on an `eua` strike at N = 160
            // the starts and hops at N = 80 took 7 s where the starts on the
            // problem's own grid took 45 s, and the refinement reached the
            // same optimum (BENCHMARKS.md, "Every variant against CasADi + IPOPT").
            warnings.push(format!(
                "no refinement converged at N = {nodes} (the optima of the grid before are artefacts of it): the starts were solved at N = {nodes}, and their optima refined from there"
            ));
            // Every branch was lost, the cheapest with them: said above.
            lost = None;
            let grid = Dmoc::new(sys, at(nodes)).map_err(OcpError::from)?;
            let named = starts(&grid)?;
            layout = grid.layout().clone();
            drop(grid);
            ms = multistart::solve(sys, &at(nodes), settings, &named)?;
            if let Some(h) = hopping {
                let rounds;
                (ms, rounds) = basin_hopping::improve(sys, &at(nodes), settings, ms, h)?;
                hop_rounds.extend(rounds);
            }
            levels.push(Level {
                nodes,
                refined: false,
                runs: ms.runs.clone(),
            });
            kept = to_refine(&ms)
                .into_iter()
                .map(|(name, r)| (format!("{name} (N = {nodes})"), r))
                .collect();
        }
    }
    warnings.extend(lost);
    if kept.is_empty() {
        // Nothing optimal to refine (on the coarse grid, or no refinement
        // on some grid converged): the starts on the problem's own grid.
        warnings.push(format!(
            "no solve on the grid of N = {nodes} was optimal, so nothing was refined further: every start was solved at N = {} instead",
            spec.nodes
        ));
        let own = Dmoc::new(sys, spec.clone()).map_err(OcpError::from)?;
        let named = starts(&own)?;
        drop(own);
        ms = multistart::solve(sys, spec, settings, &named)?;
        levels.push(Level {
            nodes: spec.nodes,
            refined: false,
            runs: ms.runs.clone(),
        });
    }
    Ok(Continuation {
        levels,
        last: ms,
        hop_rounds,
        warnings,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
