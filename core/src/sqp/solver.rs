//! The SQP iteration: step, penalty, line search, termination.
//!
//! See the module header of [`crate::sqp`] for the method; this file holds
//! the loop and the bookkeeping of multipliers, the working set and the log.

use std::sync::Arc;
use std::time::Instant;

use crate::nlp::{Nlp, Structure};

use super::kkt::{Kkt, KktSymbolic};
use super::line_search::{
    self, Merit, above_noise, armijo, directional_derivative, update_penalty, violation_noise,
};
use super::measures::{Measures, measure};
use super::model::{Model, Point};
use super::multipliers;
use super::restoration;
use super::settings::Settings;
use super::status::{IterationRecord, SolveResult, SqpError, Status, StepKind};
use super::step::{self, Activity, WorkingSet};

/// `eprintln!` that ignores a closed standard error: the iteration log is
/// for people watching, and a reader that went away must not end a solve.
macro_rules! log_line {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

/// Where a solve starts: a primal point and, for a warm start, multipliers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Start {
    /// The starting point (projected onto the bounds).
    pub x: Vec<f64>,
    /// Constraint multipliers of a previous solve (same convention as [`SolveResult::lambda`]).
    pub lambda: Option<Vec<f64>>,
    /// Bound multipliers of a previous solve.
    pub z: Option<Vec<f64>>,
}

impl Start {
    /// A cold start from `x`.
    pub fn cold(x: Vec<f64>) -> Self {
        Start {
            x,
            lambda: None,
            z: None,
        }
    }
    /// A warm start from a previous result.
    pub fn warm(result: &SolveResult) -> Self {
        Start {
            x: result.x.clone(),
            lambda: Some(result.lambda.clone()),
            z: Some(result.z.clone()),
        }
    }
}

/// A reusable solver: keeps the KKT symbolic analysis between solves of
/// problems with the same structure (sweeps of neighbouring instances). A
/// clone shares that analysis and has buffers of its own, so parallel solves
/// of one structure analyse it once ([`Solver::prepare`], then a clone per
/// solve).
pub struct Solver {
    /// The settings every solve uses.
    pub settings: Settings,
    cache: Option<Cached>,
}

/// The KKT system a [`Solver`] keeps, with the structure it was built for.
struct Cached {
    n: usize,
    m: usize,
    structure: Arc<Structure>,
    kkt: Kkt,
}

impl Clone for Solver {
    fn clone(&self) -> Self {
        Solver {
            settings: self.settings.clone(),
            cache: self.cache.as_ref().map(|c| Cached {
                n: c.n,
                m: c.m,
                structure: Arc::clone(&c.structure),
                kkt: Kkt::from_symbolic(Arc::clone(c.kkt.symbolic())),
            }),
        }
    }
}

impl std::fmt::Debug for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solver")
            .field("settings", &self.settings)
            .finish()
    }
}

/// Solves `nlp` from `start` with `settings` (a one-off [`Solver`]).
pub fn solve(
    nlp: &mut dyn Nlp,
    start: &Start,
    settings: &Settings,
) -> Result<SolveResult, SqpError> {
    Solver::new(settings.clone()).solve(nlp, start)
}

impl Solver {
    /// A solver with the given settings.
    pub fn new(settings: Settings) -> Self {
        Solver {
            settings,
            cache: None,
        }
    }

    /// Builds the KKT symbolic analysis for `nlp`'s structure now, so that
    /// clones of this solver share it.
    pub fn prepare(&mut self, nlp: &dyn Nlp) -> Result<(), SqpError> {
        let (n, m, structure) = (nlp.num_variables(), nlp.num_constraints(), nlp.structure());
        let cached = self
            .cache
            .as_ref()
            .is_some_and(|c| c.n == n && c.m == m && *c.structure == structure);
        if !cached {
            let kkt = Kkt::new(n, m, &structure)?;
            self.cache = Some(Cached {
                n,
                m,
                structure: Arc::new(structure),
                kkt,
            });
        }
        Ok(())
    }

    /// The KKT symbolic analysis this solver keeps (and its clones share), if any.
    pub fn analysis(&self) -> Option<&Arc<KktSymbolic>> {
        self.cache.as_ref().map(|c| c.kkt.symbolic())
    }

    /// The kept KKT system if it fits `model`'s structure, else a new one.
    fn kkt_for(&mut self, model: &Model) -> Result<(Arc<Structure>, Kkt), SqpError> {
        if let Some(c) = self.cache.take()
            && c.n == model.n
            && c.m == model.m
            && *c.structure == model.structure
        {
            let mut kkt = c.kkt;
            // A reused factorization must not remember the last solve's
            // regularization: the same input gives the same bits.
            kkt.reset();
            return Ok((c.structure, kkt));
        }
        let kkt = Kkt::new(model.n, model.m, &model.structure)?;
        Ok((Arc::new(model.structure.clone()), kkt))
    }

    /// Solves `nlp` from `start`.
    pub fn solve(&mut self, nlp: &mut dyn Nlp, start: &Start) -> Result<SolveResult, SqpError> {
        let t0 = Instant::now();
        let settings = self.settings.clone();
        let mut model = Model::new(nlp)?;
        let (n, m) = (model.n, model.m);
        if start.x.len() != n {
            return Err(SqpError::InvalidProblem(format!(
                "the starting point has {} entries for {n} variables",
                start.x.len()
            )));
        }
        if let Some(j) = start.x.iter().position(|v| !v.is_finite()) {
            return Err(SqpError::InvalidProblem(format!(
                "the starting point is not finite at entry {j}"
            )));
        }
        let x0: Vec<f64> = model
            .scaled_x(&start.x)
            .iter()
            .enumerate()
            .map(|(j, v)| v.clamp(model.x_lo[j], model.x_hi[j]))
            .collect();
        let mut pt = model.new_point(x0);
        // A cold start evaluates its first point while choosing the scaling.
        let evaluated = match settings.scaling_max_gradient {
            Some(g) if start.lambda.is_none() => {
                model.choose_scaling_and_eval_cold(&mut pt, g)?;
                true
            }
            Some(g) => {
                model.choose_scaling(&pt.x, g)?;
                false
            }
            None => false,
        };
        let s_f = model.obj_scale;
        let mut lambda: Vec<f64> = match &start.lambda {
            Some(l) if l.len() == m => (0..m).map(|i| l[i] * s_f / model.con_scale[i]).collect(),
            Some(l) => {
                return Err(SqpError::InvalidProblem(format!(
                    "warm-start multipliers have {} entries for {m} constraints",
                    l.len()
                )));
            }
            None => vec![0.0; m],
        };
        let mut z: Vec<f64> = match &start.z {
            Some(v) if v.len() == n => (0..n).map(|j| v[j] * s_f * model.var_scale(j)).collect(),
            Some(v) => {
                return Err(SqpError::InvalidProblem(format!(
                    "warm-start bound multipliers have {} entries for {n} variables",
                    v.len()
                )));
            }
            None => vec![0.0; n],
        };
        let (structure, mut kkt) = self.kkt_for(&model)?;
        if !evaluated {
            model.eval_all(&mut pt, Some(&lambda))?;
        }
        // The trial point of a speculative full step (see `Speculation`).
        let mut spare = model.new_point(pt.x.clone());
        // Straight full steps accepted in a row (see `SPECULATE_AFTER`).
        let mut full_steps = 0usize;
        let mut lambda_full = vec![0.0; m];
        let mut ws = WorkingSet::initial(&model, &pt);
        // A warm start's multipliers tell which bounds and inequalities were active.
        if start.lambda.is_some() || start.z.is_some() {
            for j in 0..n {
                if model.x_lo[j] != model.x_hi[j] {
                    if z[j] < 0.0 && pt.x[j] <= model.x_lo[j] {
                        ws.vars[j] = Activity::Lower;
                    } else if z[j] > 0.0 && pt.x[j] >= model.x_hi[j] {
                        ws.vars[j] = Activity::Upper;
                    }
                }
            }
        }
        let mut nu = 0.0f64;
        let mut log: Vec<IterationRecord> = Vec::new();
        if settings.verbose {
            log_line!("{}", super::log::header(n, m, kkt.pattern().nnz(), s_f));
        }
        let mut iteration = 0usize;
        let mut step_seconds = 0.0;
        let mut floor = 0.0;
        let mut retries = 0;
        let mut stalled = 0;
        let mut null_steps = 0;
        let mut diverged = 0;
        let mut restorations = 0;
        let mut resets = 0;
        let mut infeasibility_test = InfeasibilityTest::default();
        let noise = violation_noise(&model, settings.constraint_tol);
        // Feasibility restoration where no step can be computed or taken
        // (see `super::restoration`): resumes the loop from the restored
        // point with fresh multipliers, or ends it with the status it proves.
        // New multipliers: the penalty, the regularization floor and the
        // counters of failed steps start again.
        macro_rules! afresh {
            () => {
                nu = 0.0;
                floor = 0.0;
                kkt.reset();
                retries = 0;
                stalled = 0;
                null_steps = 0;
                diverged = 0;
            };
        }
        // The last line of a solve that ends in restoration: the point it
        // ended at, measured (with zero multipliers), if it took steps.
        macro_rules! end_line {
            ($taken:expr) => {
                if !$taken.is_empty() {
                    log.pop();
                    log.push(record(
                        iteration,
                        &pt,
                        &measure(&model, &pt, &lambda, &z),
                        s_f,
                        0.0,
                    ));
                }
            };
        }
        macro_rules! restore_or_end {
            ($why:expr) => {{
                restorations += 1;
                let why: String = $why;
                let budget = settings.max_iterations.saturating_sub(iteration);
                if let Some(last) = log.last_mut() {
                    last.step_kind = Some(StepKind::Restoration);
                }
                let verbose = settings.verbose;
                let mut taken = Vec::new();
                let outcome = restoration::restore(
                    &mut model,
                    &pt,
                    &mut kkt,
                    &settings.inertia,
                    settings.constraint_tol,
                    budget,
                    |p, step_norm| taken.push((p.f, step_norm, p.c.clone())),
                );
                // Every point the restoration reached, logged as an iteration.
                for (f, step_norm, c) in &taken {
                    if let Some(last) = log.last_mut() {
                        last.step_norm = *step_norm;
                        last.step_length = 1.0;
                        if verbose {
                            log_line!("{}", super::log::line(last));
                        }
                    }
                    iteration += 1;
                    // Restoration points have no multipliers to measure stationarity with.
                    log.push(IterationRecord {
                        objective: f / s_f,
                        primal_infeasibility: model.unscaled_violation(c),
                        dual_infeasibility: f64::NAN,
                        kkt_error: f64::NAN,
                        step_kind: Some(StepKind::Restoration),
                        ..record_blank(iteration)
                    });
                }
                match outcome {
                    restoration::Outcome::Restored { point, .. } => {
                        // The loop's next line is the restored point's own.
                        log.pop();
                        pt = point;
                        lambda.fill(0.0);
                        z.fill(0.0);
                        if let Err(e) = model.eval_derivatives(&mut pt, &lambda) {
                            break (Status::NumericalError, format!("derivatives failed: {e}"));
                        }
                        ws = WorkingSet::initial(&model, &pt);
                        afresh!();
                        continue;
                    }
                    restoration::Outcome::Infeasible { point, steps, stationarity } => {
                        pt = point;
                        lambda.fill(0.0);
                        z.fill(0.0);
                        end_line!(taken);
                        break (
                            Status::LocallyInfeasible,
                            format!(
                                "{why}; restoration ({steps} steps) ended at a stationary point of the constraint violation {:.3e} (projected gradient {stationarity:.2e} relative)",
                                model.unscaled_violation(&pt.c)
                            ),
                        );
                    }
                    restoration::Outcome::Stuck { point, steps, reason } => {
                        pt = point;
                        lambda.fill(0.0);
                        z.fill(0.0);
                        end_line!(taken);
                        let theta = model.violation(&pt.c).0;
                        if stuck_infeasible(&model, &pt, theta, &settings) {
                            break (
                                Status::LocallyInfeasible,
                                format!(
                                    "{why}; after {steps} restoration steps the constraint violation {:.3e} is at a stationary point of its linearization",
                                    model.unscaled_violation(&pt.c)
                                ),
                            );
                        }
                        break (
                            Status::NumericalError,
                            format!("{why}; restoration ({steps} steps) failed: {reason}"),
                        );
                    }
                }
            }};
        }
        // Blown-up multipliers (see `super::multipliers`) replaced by the
        // least-squares estimate, and the iteration tried again from the
        // same point; at most `settings.max_multiplier_resets` times a solve.
        macro_rules! reset_blown_up_multipliers {
            // `retry`: the iteration is tried again, so its log line goes.
            ($retry:expr) => {
                if resets < settings.max_multiplier_resets
                    && let Some((l, zz)) = multipliers::reset_if_blown_up(
                        &model,
                        &pt,
                        &ws,
                        &mut kkt,
                        &settings.inertia,
                        &lambda,
                    )
                {
                    resets += 1;
                    lambda = l;
                    z = zz;
                    afresh!();
                    if let Err(e) = model.eval_derivatives(&mut pt, &lambda) {
                        break (Status::NumericalError, format!("derivatives failed: {e}"));
                    }
                    if $retry {
                        log.pop();
                    }
                    continue;
                }
            };
        }
        let mut polishing: Option<Converged> = None;
        // The Hessian at `pt` is not evaluated yet (see [`LIKELY_LAST_ERROR`]).
        let mut hessian_deferred = false;
        let (status, message) = loop {
            let meas = measure(&model, &pt, &lambda, &z);
            log.push(record(iteration, &pt, &meas, s_f, nu));
            let converged = meas.error <= settings.tol
                && meas.primal_unscaled <= settings.constraint_tol
                && meas.dual_unscaled <= settings.dual_tol;
            if converged {
                let polished = polishing
                    .as_ref()
                    .is_some_and(|c| iteration - c.iteration >= POLISH_ITERATIONS);
                if meas.primal_unscaled <= settings.polish_tol || polished {
                    break (Status::Optimal, CONVERGED.to_string());
                }
                if polishing.is_none() {
                    polishing = Some(Converged {
                        pt: pt.clone(),
                        lambda: lambda.clone(),
                        z: z.clone(),
                        iteration,
                        log_len: log.len(),
                    });
                }
            } else if polishing.is_some() {
                // Polishing left the tolerances: back to the converged point below.
                break (Status::NumericalError, String::new());
            }
            if iteration >= settings.max_iterations {
                break (
                    Status::IterationLimit,
                    format!(
                        "stopped after {iteration} iterations (KKT error {:.2e})",
                        meas.error
                    ),
                );
            }
            if t0.elapsed().as_secs_f64() >= settings.max_seconds {
                break (
                    Status::TimeLimit,
                    format!(
                        "stopped after {:.3} s (KKT error {:.2e})",
                        settings.max_seconds, meas.error
                    ),
                );
            }
            if hessian_deferred {
                hessian_deferred = false;
                if let Err(e) = model.eval_derivatives(&mut pt, &lambda) {
                    break (
                        Status::NumericalError,
                        format!("derivatives failed at the new point: {e}"),
                    );
                }
            }
            let current = line_search::merit(&model, &pt, noise);
            let t_step = Instant::now();
            let computed = step::compute(&model, &pt, &ws, &mut kkt, nu, &settings);
            step_seconds += t_step.elapsed().as_secs_f64();
            let step = match computed {
                Ok(s) => {
                    kkt.remember_delta_w(s.delta_w);
                    s
                }
                Err(e) => {
                    if stuck_infeasible(&model, &pt, current.theta, &settings) {
                        break (
                            Status::LocallyInfeasible,
                            format!(
                                "no search direction ({e}) at a stationary point of the constraint violation {:.3e}",
                                meas.primal_unscaled
                            ),
                        );
                    }
                    reset_blown_up_multipliers!(true);
                    if restorations < settings.max_restorations
                        && meas.primal_unscaled > settings.constraint_tol
                    {
                        restore_or_end!(format!("no search direction ({e})"));
                    }
                    break (Status::NumericalError, format!("no search direction: {e}"));
                }
            };
            let gd: f64 = pt.g.iter().zip(&step.d).map(|(a, b)| a * b).sum();
            let lambda_max = step.lambda.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let theta_lin = above_noise(step.linearized_violation, noise);
            nu = update_penalty(
                nu.max(step.penalty),
                gd,
                step.curvature,
                above_noise(current.theta, noise),
                theta_lin,
                lambda_max,
            );
            let stalled_elastic = step.kind == StepKind::Elastic
                && current.theta - step.linearized_violation <= 1e-8 * current.theta;
            if (nu > settings.max_penalty || stalled_elastic)
                && infeasibility_test.due(iteration, current.theta)
                && infeasibility_test.record(
                    !step_reduces_violation(&model, &pt, &step.d, current.theta, 1e-6)
                        && infeasible_stationary(
                            &model,
                            &pt,
                            current.theta,
                            settings.constraint_tol,
                            1e-6,
                        ),
                )
            {
                break (
                    Status::LocallyInfeasible,
                    format!(
                        "the constraint violation {:.3e} cannot be reduced to first order: a stationary point of the infeasibility",
                        meas.primal_unscaled
                    ),
                );
            }
            let dd = directional_derivative(gd, nu, above_noise(current.theta, noise), theta_lin);
            let step_size = step.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let x_size = pt.x.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            if step_size <= 1e-14 * x_size {
                // A null primal step: the subproblem only corrects the multipliers.
                // Unregularized and with the working set unchanged, the
                // multipliers it gives hardly depend on the ones it started
                // from: a run of them is a fixed point (up to round-off in
                // the multipliers), and every later iteration would repeat it.
                null_steps = if step.delta_w == 0.0 && step.working_set == ws {
                    null_steps + 1
                } else {
                    0
                };
                if null_steps >= NULL_STEP_REPEATS {
                    let why = if meas.error <= settings.tol {
                        "the scaled KKT conditions hold: the unscaled tolerances lie below this point's round-off"
                    } else {
                        "the KKT error cannot be reduced from this point"
                    };
                    break (
                        Status::NumericalError,
                        format!(
                            "no progress possible: {null_steps} null steps in a row (last ‖d‖∞ = {step_size:.3e}) with the working set unchanged and no regularization, at a KKT error of {:.3e} (tol {:.0e}), an unscaled constraint violation of {:.3e} (constraint_tol {:.0e}) and an unscaled dual infeasibility of {:.3e} (dual_tol {:.0e}); {why}",
                            meas.error,
                            settings.tol,
                            meas.primal_unscaled,
                            settings.constraint_tol,
                            meas.dual_unscaled,
                            settings.dual_tol
                        ),
                    );
                }
                lambda.copy_from_slice(&step.lambda);
                z.copy_from_slice(&step.z);
                ws = step.working_set;
                let last = log.last_mut().expect("a line per iteration");
                last.step_kind = Some(step.kind);
                last.step_length = 1.0;
                last.penalty = nu;
                last.regularization = step.delta_w;
                floor = floor_after_null_step(floor, step.delta_w, &settings);
                kkt.set_delta_floor(floor);
                if let Err(e) = model.eval_derivatives(&mut pt, &lambda) {
                    break (Status::NumericalError, format!("derivatives failed: {e}"));
                }
                iteration += 1;
                continue;
            }
            null_steps = 0;
            // An inexact KKT solve can leave the linearized violation a hair
            // above a violation that is already at round-off, so that the
            // bound on the directional derivative is not negative although the
            // step is a Newton step; the line search then asks for no increase
            // of the merit function instead of a predicted decrease.
            let not_descent = dd >= 0.0;
            let dd = if not_descent { 0.0 } else { dd };
            // An unregularized step after full steps is likely accepted in
            // full: its trial point gets its derivatives with its values, at
            // the multipliers and with the deferral the acceptance below
            // would give it.
            let deferred_if_full = step.kind == StepKind::Kkt && meas.error <= LIKELY_LAST_ERROR;
            let likely_full = full_steps >= SPECULATE_AFTER && step.delta_w == 0.0;
            let speculation = (settings.speculative_derivatives && likely_full).then(|| {
                for i in 0..m {
                    // The update below at α = 1, to the bit.
                    lambda_full[i] = lambda[i] + (step.lambda[i] - lambda[i]);
                }
                Speculation {
                    point: &mut spare,
                    lambda: (!deferred_if_full).then_some(&lambda_full[..]),
                }
            });
            let outcome = line_search_step(
                &mut model,
                &pt,
                &step,
                &mut kkt,
                nu,
                dd,
                current,
                &settings,
                speculation,
            );
            let streak = std::mem::take(&mut full_steps);
            let last = log.last_mut().expect("a line per iteration");
            last.step_norm = step.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            last.regularization = step.delta_w;
            last.qp_iterations = step.qp_iterations;
            last.penalty = nu;
            last.step_kind = Some(step.kind);
            let Some((alpha, x_new, f_new, c_new, soc, evaluated)) = outcome else {
                // A Newton step so poor that no step length decreases the
                // merit function: retry with more regularization, whose
                // steps turn towards steepest descent on the constraints'
                // null space, before giving up.
                if retries < MAX_REGULARIZED_RETRIES && step.kind == StepKind::Kkt {
                    retries += 1;
                    log.pop();
                    floor =
                        (RETRY_GROWTH * floor).max(RETRY_FLOOR * settings.inertia.first_delta_w);
                    kkt.set_delta_floor(floor);
                    continue;
                }
                if stuck_infeasible(&model, &pt, current.theta, &settings) {
                    break (
                        Status::LocallyInfeasible,
                        format!(
                            "the line search failed at a stationary point of the constraint violation {:.3e}",
                            meas.primal_unscaled
                        ),
                    );
                }
                reset_blown_up_multipliers!(true);
                if restorations < settings.max_restorations
                    && meas.primal_unscaled > settings.constraint_tol
                {
                    restore_or_end!(format!(
                        "the line search failed (step ‖d‖∞ = {:.3e}, KKT error {:.3e})",
                        last.step_norm, meas.error
                    ));
                }
                break (
                    Status::NumericalError,
                    if not_descent {
                        format!(
                            "the step is not a descent direction of the merit function and does not decrease it (‖d‖∞ = {:.3e}, KKT error {:.3e})",
                            last.step_norm, meas.error
                        )
                    } else {
                        format!(
                            "the line search failed (step ‖d‖∞ = {:.3e}, directional derivative {:.3e}, KKT error {:.3e})",
                            last.step_norm, dd, meas.error
                        )
                    },
                );
            };
            retries = 0;
            last.step_length = alpha;
            last.second_order_correction = soc;
            floor = next_floor(floor, alpha, &settings);
            kkt.set_delta_floor(floor);
            if settings.verbose {
                log_line!("{}", super::log::line(last));
            }
            for i in 0..m {
                lambda[i] += alpha * (step.lambda[i] - lambda[i]);
            }
            for j in 0..n {
                z[j] += alpha * (step.z[j] - z[j]);
            }
            // A full Newton step from near the solution most likely lands
            // on a converged point, where the Hessian would not be used.
            hessian_deferred = deferred_if_full && alpha == 1.0;
            full_steps = if alpha == 1.0 && !soc { streak + 1 } else { 0 };
            ws = step.working_set;
            let derivatives = if evaluated {
                // The speculative trial point is the new point, derivatives
                // and all; a deferred Hessian stays the old one, as below.
                std::mem::swap(&mut pt, &mut spare);
                if hessian_deferred {
                    std::mem::swap(&mut pt.hess, &mut spare.hess);
                }
                Ok(())
            } else {
                pt.x = x_new;
                pt.f = f_new;
                pt.c = c_new;
                if hessian_deferred {
                    model.eval_first_derivatives(&mut pt)
                } else {
                    model.eval_derivatives(&mut pt, &lambda)
                }
            };
            if let Err(e) = derivatives {
                break (
                    Status::NumericalError,
                    format!("derivatives failed at the new point: {e}"),
                );
            }
            iteration += 1;
            let moved = alpha * last.step_norm;
            stalled = if alpha <= STALL_ALPHA && moved <= STALL_STEP * x_size {
                stalled + 1
            } else {
                0
            };
            diverged = if nu >= DIVERGED_PENALTY && step.kind != StepKind::Kkt {
                diverged + 1
            } else {
                0
            };
            if diverged >= DIVERGED_ITERATIONS || stalled >= STALL_ITERATIONS {
                reset_blown_up_multipliers!(false);
            }
            if diverged >= DIVERGED_ITERATIONS {
                break (
                    Status::NumericalError,
                    format!(
                        "the multipliers diverged: {diverged} QP steps in a row with the penalty above {DIVERGED_PENALTY:.0e} (now {nu:.1e}; dual infeasibility {:.3e}, KKT error {:.3e})",
                        meas.dual, meas.error
                    ),
                );
            }
            if stalled >= STALL_ITERATIONS {
                break (
                    Status::NumericalError,
                    format!(
                        "stalled: {stalled} steps in a row cut to α ≤ {STALL_ALPHA:.0e} moved x by at most {STALL_STEP:.0e} of its size (last ‖d‖∞ = {:.3e} at α = {alpha:.2e}; KKT error {:.3e}, penalty {nu:.1e})",
                        last.step_norm, meas.error
                    ),
                );
            }
        };
        // Polishing that did not end at a converged point returns to the one it started from.
        let (status, message) = match polishing {
            Some(c) if status != Status::Optimal => {
                (pt, lambda, z, iteration) = (c.pt, c.lambda, c.z, c.iteration);
                log.truncate(c.log_len);
                (Status::Optimal, CONVERGED.to_string())
            }
            _ => (status, message),
        };
        let meas = measure(&model, &pt, &lambda, &z);
        if settings.verbose {
            log_line!("{}", super::log::line(log.last().expect("final line")));
            log_line!(
                "{}",
                super::log::footer(status, &message, iteration, t0.elapsed().as_secs_f64())
            );
        }
        let result = SolveResult {
            status,
            objective: pt.f / s_f,
            lambda: (0..m)
                .map(|i| lambda[i] * model.con_scale[i] / s_f)
                .collect(),
            z: (0..n).map(|j| z[j] / (s_f * model.var_scale(j))).collect(),
            x: model.unscaled_x(&pt.x).into_owned(),
            primal_infeasibility: meas.primal_unscaled,
            dual_infeasibility: meas.dual,
            complementarity: meas.complementarity,
            kkt_error: meas.error,
            objective_scale: s_f,
            iterations: iteration,
            solve_seconds: t0.elapsed().as_secs_f64(),
            evaluation_seconds: model.evaluation_seconds,
            step_seconds,
            log,
            message,
        };
        self.cache = Some(Cached {
            n,
            m,
            structure,
            kkt,
        });
        Ok(result)
    }
}

/// The most iterations a converged solve takes to bring its constraint
/// violation below [`Settings::polish_tol`].
pub const POLISH_ITERATIONS: usize = 2;

/// The scaled KKT error below which a full Newton step is expected to end
/// the solve: Newton's rate takes `E` to about `0.05 E²` on the fish strikes
/// (2e-5 → 3e-11), under the tolerance `1e-8` from `1e-4`. The point it
/// reaches gets its first derivatives only, enough to measure it; its
/// Hessian follows if the solve goes on. A wrong guess costs a gradient
/// evaluation; a right one saves the Hessian, a tenth of a short solve.
const LIKELY_LAST_ERROR: f64 = 1e-4;

/// The message of an optimal solve.
const CONVERGED: &str = "the scaled KKT conditions hold";

/// A converged iterate, kept while the iterations after it polish the
/// constraint violation, to return to if they leave the tolerances.
struct Converged {
    pt: Point,
    lambda: Vec<f64>,
    z: Vec<f64>,
    iteration: usize,
    log_len: usize,
}

/// A log line with nothing measured yet.
fn record_blank(iteration: usize) -> IterationRecord {
    IterationRecord {
        iteration,
        objective: 0.0,
        primal_infeasibility: 0.0,
        dual_infeasibility: 0.0,
        kkt_error: 0.0,
        step_norm: 0.0,
        step_length: 0.0,
        regularization: 0.0,
        qp_iterations: 0,
        penalty: 0.0,
        step_kind: None,
        second_order_correction: false,
    }
}

fn record(iteration: usize, pt: &Point, meas: &Measures, s_f: f64, nu: f64) -> IterationRecord {
    IterationRecord {
        objective: pt.f / s_f,
        primal_infeasibility: meas.primal_unscaled,
        dual_infeasibility: meas.dual,
        kkt_error: meas.error,
        penalty: nu,
        ..record_blank(iteration)
    }
}

/// Whether `pt` is a stationary point of the ℓ1 violation that is not feasible:
/// no step within a generous trust region reduces the linearized violation.
///
/// `slack` is the relative reduction below which it counts as none
/// (`1e-6` while iterating; looser, `1e-4`, once the line search has failed).
/// Whether a solver that cannot move on stands at a stationary point of a
/// positive constraint violation (tolerance `1e-4` on its first-order test).
fn stuck_infeasible(model: &Model, pt: &Point, theta: f64, settings: &Settings) -> bool {
    theta > 0.0 && infeasible_stationary(model, pt, theta, settings.constraint_tol, 1e-4)
}

/// When the test of [`infeasible_stationary`] runs while the iteration goes
/// on (the penalty above its cap, or an elastic step that reduces nothing).
///
/// The test is an LP solved by clarabel, about as costly as twenty SQP
/// iterations of a fish strike; a penalty inflated by blown-up multipliers
/// stays above its cap for dozens of iterations that do reduce the violation
/// (25 tests, all negative, in the default multistart of one paper-spread
/// `eua` strike, most of them at consecutive iterations of one start). So
/// the test backs off: after a negative one the next waits twice as many
/// iterations as the last wait, and none runs while the violation has at
/// least halved since the last one. A stationary point is still found, at
/// most as many iterations after the solver reached it as it took to get there.
#[derive(Debug, Default)]
struct InfeasibilityTest {
    /// The iteration from which the next test may run.
    next: usize,
    /// The wait after the last negative test (0: none run yet).
    wait: usize,
    /// The violation at the last negative test, or at the last halving since.
    theta: f64,
    /// The iteration and violation of the test [`Self::due`] last allowed.
    pending: (usize, f64),
}

impl InfeasibilityTest {
    /// Whether the test is due at `iteration` with violation `theta`.
    fn due(&mut self, iteration: usize, theta: f64) -> bool {
        if self.wait > 0 && theta <= 0.5 * self.theta {
            // Progress: the violation halved since the last test.
            self.theta = theta;
            return false;
        }
        if self.wait > 0 && iteration < self.next {
            return false;
        }
        self.pending = (iteration, theta);
        true
    }

    /// Records the outcome of the test [`Self::due`] last allowed; returns it.
    fn record(&mut self, stationary: bool) -> bool {
        if !stationary {
            self.wait = (2 * self.wait).max(1);
            self.next = self.pending.0 + self.wait;
            self.theta = self.pending.1;
        }
        stationary
    }
}

/// Whether the step `d` shows that `pt` is no stationary point of the
/// violation `theta`: within the bounds and the trust region of
/// [`infeasible_stationary`], it reduces the linearized violation by more
/// than `slack`, so that test's LP can do no worse and need not run.
///
/// The LP costs about twenty SQP iterations of a fish strike, and a penalty
/// above its cap asks for it while the working-set steps still satisfy the
/// linearized equalities: on the `eua` variant file, 61 of the default
/// multistart's 112 clarabel solves were these tests, all negative, and 7
/// of them still run (BENCHMARKS.md, "The infeasibility test's witness").
fn step_reduces_violation(model: &Model, pt: &Point, d: &[f64], theta: f64, slack: f64) -> bool {
    let radius = 1.0 + pt.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let inside = (0..model.n).all(|j| {
        let x = pt.x[j] + d[j];
        d[j].abs() <= radius && x >= model.x_lo[j] && x <= model.x_hi[j]
    });
    inside && step::linearized_violation(model, pt, d) < theta * (1.0 - slack)
}

fn infeasible_stationary(
    model: &Model,
    pt: &Point,
    theta: f64,
    constraint_tol: f64,
    slack: f64,
) -> bool {
    if model.unscaled_violation(&pt.c) <= constraint_tol {
        return false;
    }
    let radius = 1.0 + pt.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    match step::best_linearized_violation(model, pt, Some(radius)) {
        Some((best, _)) => best >= theta * (1.0 - slack),
        None => false,
    }
}

/// A rejected full KKT step gets a second-order correction when its violation
/// is above this fraction of the current one. `1` (only a grown violation)
/// left the pendulum swing-up creeping at half steps near its optimum.
const SOC_FRACTION: f64 = 0.5;

/// Straight full steps in a row after which an unregularized step's trial
/// point is evaluated with its derivatives ([`Speculation`]). A hit saves a
/// value evaluation, a miss costs a derivative evaluation in place of one,
/// about three times as much. Replayed on the iteration logs of the default
/// multistarts of the reference strike, the `rua`, time-free, `eua` and
/// head-only variant files and an exotic `eua` strike, after one full step
/// (whatever the regularization) the `eua`, head-only and exotic strikes
/// missed 31–57 % of the time and lost; after two and unregularized, 0–22 %
/// (the reference's 1 of 61), and every one gained (BENCHMARKS.md,
/// "Derivatives with the values of a likely step").
const SPECULATE_AFTER: usize = 2;

/// An accepted step: `α`, the new point, its `f` and `c`, whether it was
/// corrected (a second-order correction or the corrected arc), and whether
/// it is the [`Speculation`]'s point, evaluated with its derivatives.
type Accepted = (f64, Vec<f64>, f64, Vec<f64>, bool, bool);

/// A trial point to evaluate with its derivatives at the full step.
struct Speculation<'p> {
    /// Where the trial point is evaluated; it becomes the new point if the
    /// full step is accepted.
    point: &'p mut Point,
    /// The multipliers of the Hessian there; `None` defers the Hessian.
    lambda: Option<&'p [f64]>,
}

/// Backtracking on the merit function, with one second-order correction of
/// the full step and, after a rejected one, the corrected arc from `α = 1/8`.
#[allow(clippy::too_many_arguments)]
fn line_search_step(
    model: &mut Model,
    pt: &Point,
    step: &step::Step,
    kkt: &mut Kkt,
    nu: f64,
    dd: f64,
    current: Merit,
    settings: &Settings,
    mut speculation: Option<Speculation<'_>>,
) -> Option<Accepted> {
    let (n, m) = (model.n, model.m);
    let phi0 = current.value(nu);
    let mut alpha = 1.0;
    let mut c_trial = vec![0.0; m];
    let project = |model: &Model, x: &mut [f64]| {
        for j in 0..x.len() {
            x[j] = x[j].clamp(model.x_lo[j], model.x_hi[j]);
        }
    };
    // After a rejected correction of the full step: the arc `x + α d + α² d̂`
    // (see below).
    let mut arc: Option<Vec<f64>> = None;
    let mut x_trial = vec![0.0; n];
    while alpha >= settings.min_step {
        for j in 0..n {
            x_trial[j] = pt.x[j] + alpha * step.d[j];
        }
        project(model, &mut x_trial);
        let mut evaluated = false;
        let trial = match speculation.as_mut().filter(|_| alpha == 1.0) {
            Some(s) => {
                s.point.x.copy_from_slice(&x_trial);
                match model.eval_all(s.point, s.lambda) {
                    Ok(()) => {
                        evaluated = true;
                        c_trial.copy_from_slice(&s.point.c);
                        Ok(s.point.f)
                    }
                    // Values alone, as without the speculation: a failed
                    // derivative is reported at the new point.
                    Err(_) => model.eval_fc(&x_trial, &mut c_trial),
                }
            }
            None => model.eval_fc(&x_trial, &mut c_trial),
        };
        if let Ok(f) = trial {
            let theta_trial = model.violation(&c_trial).0;
            let phi = current.at(f, theta_trial).value(nu);
            if armijo(phi, phi0, settings.armijo, alpha, dd) {
                return Some((alpha, x_trial, f, c_trial, false, evaluated));
            }
            // The Maratos effect: the full step is spoiled by the constraints'
            // curvature (the violation fell by less than half, where a Newton
            // step would square it); correct it before backtracking.
            if alpha == 1.0
                && step.kind == StepKind::Kkt
                && theta_trial > SOC_FRACTION * current.theta
                && let Some(dc) = correction(model, pt, step, kkt, &c_trial, settings)
            {
                if let Some(acc) = corrected(model, &x_trial, &dc, nu, current, dd, settings) {
                    return Some(acc);
                }
                // Backtrack along the arc too: `d̂` removes the quadratic
                // part `c(x + d) − c − J d` of the violation, which at `α` is
                // `α²` times it. Along the straight line alone a long Newton
                // step through a curved valley (a time-free `eua` strike:
                // `‖d‖∞ = 87`, `θ(α) ≈ 6.9 α²`) was cut to `α = 1/256` at
                // every iteration.
                arc = Some(dc);
            }
        }
        if let Some(dc) = &arc
            && alpha <= ARC_FROM
        {
            let mut x_arc: Vec<f64> = (0..n)
                .map(|j| pt.x[j] + alpha * step.d[j] + alpha * alpha * dc[j])
                .collect();
            project(model, &mut x_arc);
            let mut c_arc = vec![0.0; m];
            if let Ok(f) = model.eval_fc(&x_arc, &mut c_arc) {
                let phi = current.at(f, model.violation(&c_arc).0).value(nu);
                if armijo(phi, phi0, settings.armijo, alpha, dd) {
                    return Some((alpha, x_arc, f, c_arc, true, false));
                }
            }
        }
        alpha *= 0.5;
    }
    None
}

/// The longest step at which backtracking also tries the corrected arc: once
/// the straight line has been cut three times. From every `α < 1` the arc
/// changed the path of steps the straight line takes at `α = 1/4`, and one
/// wild `eua` start (`δ_w` up to 1e7, the penalty to 1e13, both ways) then
/// ended in a failed QP instead of recovering.
const ARC_FROM: f64 = 0.125;

/// A solve stops as stalled (`NumericalError`) after `STALL_ITERATIONS`
/// accepted steps in a row cut by the line search to `α ≤ STALL_ALPHA` that
/// each move `x` by at most `STALL_STEP · max(1, ‖x‖∞)` (scaled). Such steps
/// change nothing a tolerance can see: a wild head-only start whose
/// multipliers had blown up (dual infeasibility 8e15, penalty 1e13) took
/// 450 of them, at `α = 7e-9` and a QP each, until the iteration limit —
/// 13 s for nothing. Full steps that are tiny do not count: after a huge
/// `δ_w` (1e19 on an `rua` start) the steps grow threefold an iteration as
/// it decays, and the solve recovers.
const STALL_ITERATIONS: usize = 10;

/// A solve stops (`NumericalError`) after `NULL_STEP_REPEATS` null primal
/// steps in a row, each unregularized and with the working set unchanged:
/// `x` does not move, and the multipliers they give have settled (a null
/// step's multipliers are the KKT system's at a fixed `x`, all but
/// independent of the ones it started from). Where no double-precision
/// point meets `constraint_tol` such steps went on to the iteration limit:
/// `10¹³ (x0 + x1) = 7·10¹²` (round-off 2e-3) took 500 iterations, and the
/// reference strike with every length ten times longer, under a
/// units-invariant scaling that was tried, 490 of them (BENCHMARKS.md, "The
/// reference strike in other units").
const NULL_STEP_REPEATS: usize = 5;

/// A solve stops as diverged (`NumericalError`) after `DIVERGED_ITERATIONS`
/// QP steps in a row with the merit penalty at `DIVERGED_PENALTY` or more:
/// its multipliers have blown up, the Hessian with them is meaningless, and
/// every step is a convexified QP cut by the line search.
const DIVERGED_ITERATIONS: usize = 20;
const DIVERGED_PENALTY: f64 = 1e14;
const STALL_STEP: f64 = 1e-9;
const STALL_ALPHA: f64 = 1e-3;

/// How often one iteration is retried with a raised `δ_w` floor after its
/// line search failed, and how: the floor grows `RETRY_GROWTH`-fold, to at
/// least `RETRY_FLOOR · first_delta_w`.
const MAX_REGULARIZED_RETRIES: usize = 4;
const RETRY_GROWTH: f64 = 100.0;
const RETRY_FLOOR: f64 = 1e4;

/// The next floor of `δ_w`: a Levenberg–Marquardt-like memory of cut steps.
///
/// IPOPT's inertia control tries `δ_w = 0` first at every iteration. Where
/// the reduced Hessian is positive but nearly singular along a curved valley
/// (the free final orientation of a head-only strike), the unregularized
/// Newton step is far too long, the line search cuts it to a few percent,
/// the next iteration needs regularization, the one after tries none again —
/// a zig-zag that took hundreds of iterations. A step cut to `α ≤ 1/8`
/// raises the floor below which `δ_w` is not tried ×4, one cut to `α = 1/4`
/// ×2 (both at least `10 · first_delta_w`); a step accepted with `α ≥ 1/2`
/// lowers it ÷4 (to 0 below `10 · first_delta_w`), so the final Newton
/// steps are unregularized and convergence stays superlinear. Without the ×2
/// at `α = 1/4` a head-only start crept for hundreds of iterations with
/// every step cut to a quarter and `δ_w` unchanged; on eleven head-only
/// instances the ×2 saved 17 % of the time (BENCHMARKS.md, "Primal
/// active-set steps before the QP").
fn next_floor(floor: f64, alpha: f64, settings: &Settings) -> f64 {
    let first = settings.inertia.first_delta_w;
    if alpha <= 0.125 {
        (4.0 * floor).max(10.0 * first)
    } else if alpha < 0.5 {
        (2.0 * floor).max(10.0 * first)
    } else {
        let f = 0.25 * floor;
        if f < 10.0 * first { 0.0 } else { f }
    }
}

/// The floor on `δ_w` after a null primal step taken with `δ_w`.
///
/// Where the floor is what crushed the step (`0 < δ_w ≤ floor`), it comes
/// down as after any full step ([`next_floor`] with `α = 1`): held, a floor of
/// 1e13 left after a multiplier blow-up on a head-only start crushed every
/// later step to nothing, and the solve repeated the same null step for 400
/// iterations to the limit. A `δ_w` above the floor is the inertia
/// control's own and falls by itself; lowering the floor under it let an
/// unregularized Newton step through as soon as `δ_w = 0` had the right
/// inertia (an `eua` start, `δ_w` 1e20 over a floor of 131, then failed in
/// the line search).
fn floor_after_null_step(floor: f64, delta_w: f64, settings: &Settings) -> f64 {
    if delta_w > 0.0 && delta_w <= floor {
        next_floor(floor, 1.0, settings)
    } else {
        floor
    }
}

/// The second-order correction `d̂` of a full step: `J_W d̂ = −(c(x + d) −
/// target)` on the step's working set, solved with the step's KKT matrix.
fn correction(
    model: &mut Model,
    pt: &Point,
    step: &step::Step,
    kkt: &mut Kkt,
    c_trial: &[f64],
    settings: &Settings,
) -> Option<Vec<f64>> {
    let (n, m) = (model.n, model.m);
    let ws = &step.working_set;
    let mut rhs = vec![0.0; n + m];
    for i in 0..m {
        let target = match ws.cons[i] {
            Activity::Lower => model.c_lo[i],
            Activity::Upper => model.c_hi[i],
            Activity::Inactive => continue,
        };
        rhs[n + i] = -(c_trial[i] - target);
    }
    // A step solved through the borders of an earlier factorization (see
    // `super::bordered`) left `K` factored for another working set.
    let roles = ws.roles();
    if !kkt.is_factored() || kkt.roles() != roles.as_slice() {
        kkt.assemble(&pt.hess, &pt.jac, &roles);
        if !kkt.factor_at(step.delta_w, 0.0, &settings.inertia) {
            return None;
        }
    }
    kkt.solve(&mut rhs, 1);
    rhs.truncate(n);
    rhs.iter().all(|v| v.is_finite()).then_some(rhs)
}

/// The corrected full step `x + d + d̂`, if it keeps the bounds and passes the Armijo test.
fn corrected(
    model: &mut Model,
    x_trial: &[f64],
    dc: &[f64],
    nu: f64,
    current: Merit,
    dd: f64,
    settings: &Settings,
) -> Option<Accepted> {
    let (n, m) = (model.n, model.m);
    let mut x_soc: Vec<f64> = (0..n).map(|j| x_trial[j] + dc[j]).collect();
    for j in 0..n {
        let tol = 1e-12 * (1.0 + x_soc[j].abs());
        if x_soc[j] < model.x_lo[j] - tol || x_soc[j] > model.x_hi[j] + tol {
            return None;
        }
        x_soc[j] = x_soc[j].clamp(model.x_lo[j], model.x_hi[j]);
    }
    let mut c_soc = vec![0.0; m];
    let f = model.eval_fc(&x_soc, &mut c_soc).ok()?;
    let phi = current.at(f, model.violation(&c_soc).0).value(nu);
    armijo(phi, current.value(nu), settings.armijo, 1.0, dd)
        .then_some((1.0, x_soc, f, c_soc, true, false))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_infeasibility_test_backs_off_and_waits_for_stagnation() {
        let mut test = InfeasibilityTest::default();
        // Which iterations a violation that never falls gets tested at: the
        // first, then after waits of 1, 2, 4, 8, ….
        let mut tested = Vec::new();
        for it in 0..40 {
            if test.due(it, 5.0) {
                tested.push(it);
                assert!(!test.record(false));
            }
        }
        assert_eq!(tested, [0, 1, 3, 7, 15, 31]);
        // A violation that halves between tests is not tested again until
        // it stops halving.
        let mut test = InfeasibilityTest::default();
        assert!(test.due(0, 8.0));
        test.record(false);
        assert!(!test.due(1, 4.0), "halved: progress");
        assert!(!test.due(2, 2.0), "halved again");
        assert!(test.due(3, 1.5), "no longer halving and the wait is over");
        // A positive test is reported as such.
        assert!(test.record(true));
    }

    /// `min x0² + x1²` s.t. `x0 + x1 = 1`, `0 ≤ x0 ≤ 0.2`.
    struct Line;

    impl crate::nlp::dense::DenseProblem<2> for Line {
        fn num_constraints(&self) -> usize {
            1
        }
        fn objective<D: crate::Dual>(&self, x: &[crate::Real<D>; 2]) -> crate::Real<D> {
            x[0] * x[0] + x[1] * x[1]
        }
        fn constraints<D: crate::Dual>(&self, x: &[crate::Real<D>; 2], c: &mut [crate::Real<D>]) {
            c[0] = x[0] + x[1] - 1.0;
        }
        fn bounds(&self) -> crate::nlp::Bounds {
            crate::nlp::Bounds {
                x_lo: vec![0.0, f64::NEG_INFINITY],
                x_hi: vec![0.2, f64::INFINITY],
                c_lo: vec![0.0],
                c_hi: vec![0.0],
            }
        }
    }

    #[test]
    fn a_step_is_a_witness_against_infeasibility_only_within_the_tests_region() {
        let mut nlp = crate::nlp::dense::DenseNlp(Line);
        let mut model = Model::new(&mut nlp).unwrap();
        let mut pt = model.new_point(vec![0.0, 0.0]);
        pt.f = model.eval_fc(&pt.x.clone(), &mut pt.c).unwrap();
        model.eval_first_derivatives(&mut pt).unwrap();
        let theta = model.violation(&pt.c).0;
        assert_eq!(theta, 1.0);
        let witness = |d: &[f64]| step_reduces_violation(&model, &pt, d, theta, 1e-6);
        // Within the bounds and the region (‖d‖∞ ≤ 1 + ‖x‖∞ = 1), reducing
        // the linearized violation: a witness, and the LP agrees.
        assert!(witness(&[0.2, 0.8]));
        assert!(witness(&[0.0, 0.5]));
        assert!(!infeasible_stationary(&model, &pt, theta, 1e-8, 1e-6));
        // Outside a bound, outside the region, or reducing nothing: none.
        assert!(!witness(&[0.3, 0.7]));
        assert!(!witness(&[0.2, 1.5]));
        assert!(!witness(&[0.0, 0.0]));
        assert!(!witness(&[0.0, 1e-7]));
    }

    #[test]
    fn a_null_step_lowers_the_floor_only_where_the_floor_crushed_it() {
        let settings = Settings::default();
        let first = settings.inertia.first_delta_w;
        // The floor bound: it comes down fourfold, like after a full step.
        let floor = 1.8e13;
        assert_eq!(floor_after_null_step(floor, floor, &settings), floor / 4.0);
        assert_eq!(
            floor_after_null_step(floor, floor, &settings),
            next_floor(floor, 1.0, &settings)
        );
        // Repeated null steps bring it to zero (below 10 · first_delta_w).
        let mut f = floor;
        let mut steps = 0;
        while f > 0.0 {
            f = floor_after_null_step(f, f, &settings);
            steps += 1;
            assert!(steps < 100, "the floor never reached zero");
        }
        // The k-th takes it to floor / 4^k, zero once that is below 10 · first_delta_w.
        let expected = (1..)
            .find(|&k| floor / 4f64.powi(k) < 10.0 * first)
            .unwrap();
        assert_eq!(steps, expected);
        // The inertia control's own δ_w above the floor, or no δ_w: held.
        assert_eq!(floor_after_null_step(131.0, 4.9e24, &settings), 131.0);
        assert_eq!(floor_after_null_step(131.0, 0.0, &settings), 131.0);
        assert_eq!(floor_after_null_step(0.0, 1e-4, &settings), 0.0);
    }
}
