//! The resolution check: an optimum refined on a grid twice as fine, and
//! its objective compared.
//!
//! The midpoint rule's cost converges at second order in `h`, so from `N`
//! nodes to `2N − 1` (half the step) the objective of a resolved optimum
//! moves by about three quarters of its own discretization error — on the
//! fish reference strike 0.08 % at `N = 40`, 1.4 % at `N = 10`. An optimum
//! that is an artefact of the grid (a joint swinging radians in one step,
//! an Euler-angle pair spun through the pitch bound) moves by much more, or
//! its branch does not carry to the finer grid at all: the refinement then
//! wanders off and ends at the iteration limit. The check is that
//! refinement — from the optimum's trajectory resampled, with its
//! multipliers, like a step of continuation in `N` — and its verdict:
//! resolved when the refinement is optimal and the objective moved by at
//! most [`RESOLVED_CHANGE`].
//!
//! [`crate::ocp::resolution_warnings`] holds the cheap signs read off the
//! trajectory alone (one step carrying a third of a coordinate's motion, a
//! zigzag); they miss artefacts whose coordinates swing several times. What
//! does not live here: continuation itself ([`crate::continuation`]).

use crate::multistart::NamedStart;
use crate::ocp::{self, OcpError, OcpResult};
use crate::sqp::{Settings, Status};
use crate::system::System;
use crate::transcription::{Dmoc, Layout, MAX_NODES, Spec};

/// The largest relative change of the objective from `N` to `2N − 1` nodes
/// of an optimum called resolved: 2 %.
///
/// On 30 random fish strikes of every kind the defaults' optima moved by
/// 0.03–0.65 % at `N = 40` (one head-only strike 1.5 %); on 20–30 nodes
/// by 2.4–4.9 %, and optima the trajectory signs flagged did not carry to
/// the finer grid (BENCHMARKS.md, "The resolution check").
pub const RESOLVED_CHANGE: f64 = 0.02;

/// Iteration limit of a check's refinement: 25. On 30 random fish strikes
/// the refinements that converged took 3–16 iterations (the resolved ones
/// at most 12); those that ran on, to the continuation's
/// [`crate::continuation::REFINE_ITERATIONS`] and beyond,
/// had left their branch, and took up to 0.37 s at N = 79 and 2.4 s at
/// N = 159 doing so.
pub const CHECK_ITERATIONS: usize = 25;

/// Further iterations of a refinement that reached [`CHECK_ITERATIONS`]
/// with its objective still within [`RESOLVED_CHANGE`]: 100, from its last
/// iterate and multipliers. Such a refinement has not left the branch; it
/// is slow (a strike without a surge force, refined from 40 to 79 nodes,
/// crawled 113 iterations under a regularized Hessian to an optimum 0.007 %
/// from the coarse one), and a verdict read off its 25th iterate would be
/// a false alarm.
pub const EXTENDED_CHECK_ITERATIONS: usize = 100;

/// The grid a resolution check refines an `N`-node optimum on: `2N − 1`
/// nodes (half the step, the old nodes among the new), or `None` above
/// [`MAX_NODES`].
pub fn fine_nodes(nodes: usize) -> Option<usize> {
    let fine = (2 * nodes).checked_sub(1)?;
    (nodes >= 2 && fine <= MAX_NODES).then_some(fine)
}

/// The outcome of a resolution check.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ResolutionCheck {
    /// `N` of the optimum checked.
    pub nodes: usize,
    /// The finer grid's node count, `2N − 1`.
    pub fine_nodes: usize,
    /// How the refinement ended.
    pub status: Status,
    /// The optimum's objective on its own grid.
    pub objective: f64,
    /// The refinement's objective on the finer grid.
    pub fine_objective: f64,
    /// `(fine_objective − objective) / |objective|`.
    pub relative_change: f64,
    /// The refinement's unscaled constraint violation at its end (an
    /// unconverged refinement's objective is that of an infeasible point).
    pub fine_primal_infeasibility: f64,
    /// The largest change of every coordinate between the two trajectories
    /// at the nodes they share (node `k` of the optimum, `2k` of the refinement).
    pub largest_change: Vec<f64>,
    /// The refinement's iterations (with the [`EXTENDED_CHECK_ITERATIONS`] phase, if it ran).
    pub iterations: usize,
    /// Its wall-clock seconds.
    pub seconds: f64,
    /// Whether the optimum is resolved: the refinement optimal and
    /// `|relative_change| ≤` [`RESOLVED_CHANGE`].
    pub resolved: bool,
}

impl ResolutionCheck {
    /// One line for a summary: what the refinement found.
    pub fn summary(&self) -> String {
        format!(
            "resolution check: refined at N = {}, {} after {} iterations, objective {:.6} ({:+.3} %): {}",
            self.fine_nodes,
            self.status,
            self.iterations,
            self.fine_objective,
            100.0 * self.relative_change,
            if self.resolved {
                "resolved"
            } else {
                "under-resolved"
            }
        )
    }

    /// The warning of an optimum that is not resolved, if it is not.
    pub fn warning(&self) -> Option<String> {
        if self.resolved {
            return None;
        }
        Some(if self.status == Status::Optimal {
            format!(
                "the optimum is under-resolved at N = {}: refined at N = {} its objective moves by {:+.2} % \
                 (to {:.6}; a resolved optimum moves by at most {} %); solve it at more nodes",
                self.nodes,
                self.fine_nodes,
                100.0 * self.relative_change,
                self.fine_objective,
                100.0 * RESOLVED_CHANGE
            )
        } else {
            format!(
                "the optimum at N = {} does not carry to a finer grid: its refinement at N = {} ended {} \
                 after {} iterations (last iterate: objective {:.6}, {:+.2} %, constraint violation {:.2e}); \
                 it may be an artefact of the grid — solve it at more nodes",
                self.nodes,
                self.fine_nodes,
                self.status,
                self.iterations,
                self.fine_objective,
                100.0 * self.relative_change,
                self.fine_primal_infeasibility
            )
        })
    }
}

/// Checks the resolution of `best`, an optimum of `spec` (on `spec.nodes`
/// nodes, [`fine_nodes`] defined): refines it on `2N − 1` nodes with
/// `settings`, at most [`CHECK_ITERATIONS`] iterations (and
/// [`EXTENDED_CHECK_ITERATIONS`] more when the objective has not yet moved
/// by [`RESOLVED_CHANGE`]), from the start
/// `refinement(fine, coarse_layout, name, best)` builds (for most problems
/// [`crate::continuation::refinement_start`]).
///
/// Fails on bad data only; a refinement that does not converge is a verdict.
pub fn check<E: From<OcpError>>(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    best: &OcpResult,
    refinement: impl Fn(&Dmoc<'_>, &Layout, &str, &OcpResult) -> Result<NamedStart, E>,
) -> Result<ResolutionCheck, E> {
    let t0 = std::time::Instant::now();
    let Some(fine_n) = fine_nodes(spec.nodes) else {
        return Err(OcpError::Continuation(format!(
            "a resolution check of N = {} would need {} nodes, more than {MAX_NODES}",
            spec.nodes,
            (2 * spec.nodes).saturating_sub(1)
        ))
        .into());
    };
    let coarse = Dmoc::new(sys, spec.clone()).map_err(OcpError::from)?;
    let coarse_layout = coarse.layout().clone();
    drop(coarse);
    let fine_spec = Spec {
        nodes: fine_n,
        ..spec.clone()
    };
    let fine = Dmoc::new(sys, fine_spec.clone()).map_err(OcpError::from)?;
    let start = refinement(&fine, &coarse_layout, "resolution check", best)?;
    drop(fine);
    let refine = Settings {
        max_iterations: settings.max_iterations.min(CHECK_ITERATIONS),
        verbose: false,
        ..settings.clone()
    };
    let change = |r: &OcpResult| {
        (r.objective - best.objective) / best.objective.abs().max(f64::MIN_POSITIVE)
    };
    let mut r = ocp::solve(sys, &fine_spec, &refine, &start.start)?;
    let mut iterations = r.iterations;
    if r.status == Status::IterationLimit
        && change(&r).abs() <= RESOLVED_CHANGE
        && settings.max_iterations > CHECK_ITERATIONS
    {
        let more = Settings {
            max_iterations: (settings.max_iterations - CHECK_ITERATIONS)
                .min(EXTENDED_CHECK_ITERATIONS),
            ..refine
        };
        r = ocp::solve(sys, &fine_spec, &more, &r.warm_start())?;
        iterations += r.iterations;
    }
    let relative_change = change(&r);
    let dims = best.q.first().map_or(0, Vec::len);
    let largest_change = (0..dims)
        .map(|i| {
            best.q
                .iter()
                .zip(r.q.iter().step_by(2))
                .map(|(a, b)| (a[i] - b[i]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let resolved = r.status == Status::Optimal && relative_change.abs() <= RESOLVED_CHANGE;
    Ok(ResolutionCheck {
        nodes: spec.nodes,
        fine_nodes: fine_n,
        status: r.status,
        objective: best.objective,
        fine_objective: r.objective,
        relative_change,
        fine_primal_infeasibility: r.primal_infeasibility,
        largest_change,
        iterations,
        seconds: t0.elapsed().as_secs_f64(),
        resolved,
    })
}

/// How many next-cheapest distinct optima a `--prefer-resolved` checks when
/// the cheapest fails its check: 3.
pub const CANDIDATES: usize = 3;

/// A cheaper optimum passed over for the cheapest resolved one.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PassedOver {
    /// The start that reached it.
    pub start: String,
    /// Its objective.
    pub objective: f64,
    /// Its discrete cost `C_d`.
    pub cost: f64,
    /// Its resolution check, which it failed.
    pub resolution: ResolutionCheck,
}

/// The first of `candidates` (optima of `spec`, cheapest first) that passes
/// a resolution check ([`check`] with `refinement`), with its check; `None`
/// when none does. What the callers' `--prefer-resolved` reports instead of
/// a cheapest optimum that failed its own check.
pub fn first_resolved<E: From<OcpError>>(
    sys: &dyn System,
    spec: &Spec,
    settings: &Settings,
    candidates: &[&OcpResult],
    refinement: impl Fn(&Dmoc<'_>, &Layout, &str, &OcpResult) -> Result<NamedStart, E>,
) -> Result<Option<(usize, ResolutionCheck)>, E> {
    for (i, c) in candidates.iter().enumerate() {
        let verdict = check(sys, spec, settings, c, &refinement)?;
        if verdict.resolved {
            return Ok(Some((i, verdict)));
        }
    }
    Ok(None)
}

/// The warning of a `--prefer-resolved` that found no resolved optimum
/// among `candidates` next-cheapest distinct ones.
pub fn none_resolved_warning(candidates: usize) -> String {
    match candidates {
        0 => "no other distinct optimum was found to prefer to the cheapest, under-resolved one"
            .to_string(),
        k => format!(
            "no resolved optimum among the {k} next-cheapest distinct optima either; \
             the cheapest is reported"
        ),
    }
}

impl PassedOver {
    /// The warning of a result that reports an optimum of objective
    /// `reported` (resolved) instead of this one.
    pub fn warning(&self, reported: f64) -> String {
        format!(
            "the cheapest optimum found, {:.6} (start {}), is under-resolved: refined at N = {} it \
             ended {} at {:+.2} %; reporting the cheapest resolved one, {:+.2} % costlier \
             (`passed_over` in the result file)",
            self.objective,
            self.start,
            self.resolution.fine_nodes,
            self.resolution.status,
            100.0 * self.resolution.relative_change,
            100.0 * (reported - self.objective) / self.objective.abs().max(f64::MIN_POSITIVE)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_finer_grid_halves_the_step_and_respects_the_node_limit() {
        assert_eq!(fine_nodes(40), Some(79));
        assert_eq!(fine_nodes(3), Some(5));
        let top = MAX_NODES.div_ceil(2);
        assert_eq!(fine_nodes(top), Some(2 * top - 1));
        assert!(2 * top - 1 <= MAX_NODES);
        assert_eq!(fine_nodes(top + 1), None);
        assert_eq!(fine_nodes(1), None);
        assert_eq!(fine_nodes(0), None);
    }

    fn verdict(status: Status, change: f64) -> ResolutionCheck {
        ResolutionCheck {
            nodes: 40,
            fine_nodes: 79,
            status,
            objective: 100.0,
            fine_objective: 100.0 * (1.0 + change),
            relative_change: change,
            fine_primal_infeasibility: 0.0,
            largest_change: vec![0.0],
            iterations: 4,
            seconds: 0.0,
            resolved: status == Status::Optimal && change.abs() <= RESOLVED_CHANGE,
        }
    }

    #[test]
    fn a_warning_names_the_grids_and_the_change_and_only_when_not_resolved() {
        assert_eq!(verdict(Status::Optimal, -0.001).warning(), None);
        let moved = verdict(Status::Optimal, 0.109).warning().expect("moved");
        assert!(
            moved.contains("N = 40") && moved.contains("N = 79"),
            "{moved}"
        );
        assert!(moved.contains("+10.90 %"), "{moved}");
        let lost = verdict(Status::IterationLimit, 0.0)
            .warning()
            .expect("lost");
        assert!(
            lost.contains("does not carry") && lost.contains("iteration"),
            "{lost}"
        );
        assert!(lost.contains("constraint violation 0.00e0"), "{lost}");
        assert!(
            verdict(Status::Optimal, 0.05)
                .summary()
                .ends_with("under-resolved")
        );
    }

    #[test]
    fn a_passed_over_optimum_names_its_start_its_check_and_the_premium() {
        let p = PassedOver {
            start: "random-5".into(),
            objective: 100.0,
            cost: 100.0,
            resolution: verdict(Status::Optimal, 0.1),
        };
        let w = p.warning(125.0);
        for part in [
            "100.000000",
            "start random-5",
            "N = 79",
            "+10.00 %",
            "+25.00 % costlier",
        ] {
            assert!(w.contains(part), "{part}: {w}");
        }
        assert!(none_resolved_warning(0).contains("no other distinct optimum"));
        assert!(none_resolved_warning(3).contains("the 3 next-cheapest"));
    }
}
