//! The search direction of one SQP iteration.
//!
//! 1. **Working-set KKT step.** With the working set `W` of the last
//!    iteration (equalities, the inequalities and bounds believed active),
//!    solve the equality-constrained QP by one sparse `LDLᵀ` of the KKT matrix
//!    with inertia control ([`super::kkt`]; rows that miss after one
//!    refinement step get two more). If the step keeps every other
//!    linearized inequality and bound, and the multipliers of `W` have the
//!    right signs, it solves the full QP: take it.
//! 2. **Primal active-set solve.** If only bounds or inequalities outside
//!    `W`, or the signs of its multipliers, are wrong, solve the QP by a
//!    primal active-set method from `W`; take its step if it descends the
//!    merit function. Each change of the working set is solved against the
//!    last factorization through the Schur complement of a bordered system
//!    ([`super::bordered`]) — a solve instead of a factorization — and
//!    factored afresh only when the borders refuse it. A working set that
//!    changes by a few members (a pitch bound reached at one more node) then
//!    costs a few solves, not a QP: the default multistarts of eleven
//!    head-only instances took 14 s instead of 26 s with a factorization per
//!    change (BENCHMARKS.md, "Primal active-set steps before the QP"), and
//!    with the borders a head-only multistart at N = 320 took 27 s instead
//!    of 43 s ("Bordered working-set changes"). A bound whose release opens
//!    negative curvature of the model is left along that direction, to the
//!    bound that stops it, instead of regularizing the model until it is
//!    convex again ("Negative curvature and the round-off floor").
//! 3. **Convex QP.** Otherwise solve the QP with clarabel and the
//!    element-wise convexified Hessian ([`super::qp`]), read the new working
//!    set off its solution, and try step 1 once more on that set (to keep
//!    Newton's rate once the active set is identified), then step 2 from it;
//!    if neither gives a usable step, take clarabel's step.
//! 4. **Elastic QP.** If the linearized constraints are inconsistent, solve
//!    the ℓ1-elastic QP, whose slacks are penalized by the merit parameter.
//!
//! Everything here is in the solver's scaled units.

use super::bordered::Bordered;
use super::kkt::{Kkt, KktError, Regularization, RowRole};
use super::model::{Model, Point, RowKind};
use super::qp::{self, QpOptions, QpOutcome};
use super::settings::Settings;
use super::status::StepKind;

/// Whether a bound or inequality is held active, and at which side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activity {
    /// Not in the working set.
    Inactive,
    /// Held at its lower bound (equalities and fixed variables always are).
    Lower,
    /// Held at its upper bound.
    Upper,
}

/// The working set: an activity per variable bound and per constraint.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorkingSet {
    /// Per variable.
    pub vars: Vec<Activity>,
    /// Per constraint.
    pub cons: Vec<Activity>,
}

impl WorkingSet {
    /// Equalities and fixed variables, plus inequalities and bounds active (or violated) at `pt`.
    pub fn initial(model: &Model, pt: &Point) -> Self {
        let vars = (0..model.n)
            .map(|j| {
                let (lo, hi, x) = (model.x_lo[j], model.x_hi[j], pt.x[j]);
                if lo == hi || x <= lo {
                    Activity::Lower
                } else if x >= hi {
                    Activity::Upper
                } else {
                    Activity::Inactive
                }
            })
            .collect();
        let cons = (0..model.m)
            .map(|i| match model.kind[i] {
                RowKind::Equality => Activity::Lower,
                RowKind::Free => Activity::Inactive,
                RowKind::Inequality => {
                    let c = pt.c[i];
                    let tol = 1e-9 * (1.0 + c.abs());
                    if c <= model.c_lo[i] + tol {
                        Activity::Lower
                    } else if c >= model.c_hi[i] - tol {
                        Activity::Upper
                    } else {
                        Activity::Inactive
                    }
                }
            })
            .collect();
        WorkingSet { vars, cons }
    }

    /// The row roles of `K` for this set: free variables and rows in the set are active.
    pub fn roles(&self) -> Vec<RowRole> {
        self.vars
            .iter()
            .map(|a| {
                if *a == Activity::Inactive {
                    RowRole::Active
                } else {
                    RowRole::Pinned
                }
            })
            .chain(self.cons.iter().map(|a| {
                if *a == Activity::Inactive {
                    RowRole::Pinned
                } else {
                    RowRole::Active
                }
            }))
            .collect()
    }

    /// Number of active inequalities and bounds (not counting equalities and fixed variables).
    pub fn active_inequalities(&self, model: &Model) -> usize {
        let v = (0..model.n)
            .filter(|&j| self.vars[j] != Activity::Inactive && model.x_lo[j] != model.x_hi[j])
            .count();
        let c = (0..model.m)
            .filter(|&i| self.cons[i] != Activity::Inactive && model.kind[i] == RowKind::Inequality)
            .count();
        v + c
    }
}

/// A computed search direction with its multiplier estimates.
#[derive(Clone, Debug)]
pub struct Step {
    /// The direction `d`.
    pub d: Vec<f64>,
    /// Constraint multipliers of the subproblem.
    pub lambda: Vec<f64>,
    /// Bound multipliers of the subproblem.
    pub z: Vec<f64>,
    /// How it was computed.
    pub kind: StepKind,
    /// `δ_w` of the KKT factorization (0 for clarabel steps).
    pub delta_w: f64,
    /// Clarabel iterations (0 for a KKT step).
    pub qp_iterations: usize,
    /// The linearized ℓ1 violation left at `x + d` (0 unless elastic).
    pub linearized_violation: f64,
    /// `dᵀ H̃ d` with the Hessian the step was computed with.
    pub curvature: f64,
    /// The working set the step was computed on.
    pub working_set: WorkingSet,
    /// The merit penalty the step was computed for (elastic steps), else 0.
    pub penalty: f64,
}

/// Why no direction could be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The KKT matrix could not be regularized.
    #[error(transparent)]
    Kkt(#[from] KktError),
    /// Clarabel failed.
    #[error("QP subproblem failed: {0}")]
    Qp(String),
}

fn bound_of(model: &Model, j: usize, a: Activity) -> f64 {
    match a {
        Activity::Lower => model.x_lo[j],
        Activity::Upper => model.x_hi[j],
        Activity::Inactive => f64::NAN,
    }
}

fn con_target(model: &Model, i: usize, a: Activity) -> f64 {
    match a {
        Activity::Lower => model.c_lo[i],
        Activity::Upper => model.c_hi[i],
        Activity::Inactive => f64::NAN,
    }
}

/// A working-set step with the products the checks of it need.
#[derive(Clone, Debug)]
pub struct KktStep {
    /// The primal step `d`.
    pub d: Vec<f64>,
    /// Constraint multipliers `λ`.
    pub lambda: Vec<f64>,
    /// Bound multipliers `z` of the pinned variables.
    pub z: Vec<f64>,
    /// The regularization of the factorization.
    pub reg: Regularization,
    /// `H d` (without `δ_w`).
    pub hd: Vec<f64>,
    /// `J d`.
    pub jd: Vec<f64>,
}

/// Solves the equality-constrained QP on `ws` by the KKT system. Returns the
/// step, multipliers and regularization.
pub fn working_set_step(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    kkt: &mut Kkt,
    settings: &Settings,
) -> Result<KktStep, KktError> {
    bordered_step(model, pt, ws, kkt, settings, None)
}

/// [`working_set_step`], solved through the borders of an earlier
/// factorization when they take the set (see [`super::bordered`]), and by a
/// factorization of its own otherwise.
fn bordered_step(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    kkt: &mut Kkt,
    settings: &Settings,
    border: Option<&mut Bordered>,
) -> Result<KktStep, KktError> {
    let (n, m) = (model.n, model.m);
    let roles = ws.roles();
    // Prescribed steps of pinned variables: t_j = bound − x_j.
    let mut t = vec![0.0; n];
    for j in 0..n {
        if ws.vars[j] != Activity::Inactive {
            t[j] = bound_of(model, j, ws.vars[j]) - pt.x[j];
        }
    }
    let mut ht = vec![0.0; n];
    let mut jt = vec![0.0; m];
    // Fixed variables sit at their values: usually nothing is prescribed.
    if t.iter().any(|&v| v != 0.0) {
        model.hess_mul(&pt.hess, &t, &mut ht);
        model.jac_mul(&pt.jac, &t, &mut jt);
    }
    let mut rhs = vec![0.0; n + m];
    for j in 0..n {
        rhs[j] = if ws.vars[j] == Activity::Inactive {
            -pt.g[j] - ht[j]
        } else {
            t[j]
        };
    }
    for i in 0..m {
        if ws.cons[i] != Activity::Inactive {
            rhs[n + i] = -(pt.c[i] - con_target(model, i, ws.cons[i])) - jt[i];
        }
    }
    let bordered = border.and_then(|b| b.solve(kkt, &roles, &mut rhs).then(|| b.delta_w()));
    // `J d` of the step if the check of its rows computed it and the step stayed.
    let mut checked_jd = None;
    let reg = match bordered {
        Some(delta_w) => Regularization {
            delta_w,
            delta_c: 0.0,
            factorizations: 0,
        },
        None => {
            kkt.assemble(&pt.hess, &pt.jac, &roles);
            let reg = kkt.factor_with_inertia_control(&settings.inertia)?;
            let b = rhs.clone();
            kkt.solve(&mut rhs, 1);
            // Rows that miss their linearization after one refinement step
            // get more, when the matrix is not regularized in `δ_c` (its
            // solves already refine ten times): a miss from round-off alone
            // would send the step to the QP (see `ROW_REFINEMENT_STEPS`).
            if reg.delta_c == 0.0 {
                let mut jd = vec![0.0; m];
                model.jac_mul(&pt.jac, &rhs[..n], &mut jd);
                if rows_hold(model, pt, ws, &jd) {
                    checked_jd = Some(jd);
                } else {
                    kkt.refine(&mut rhs, &b, ROW_REFINEMENT_STEPS);
                }
            }
            reg
        }
    };
    let d = rhs[..n].to_vec();
    let lambda = rhs[n..].to_vec();
    // Bound multipliers of pinned variables from stationarity: z = −(g + H d + Jᵀλ).
    let mut hd = vec![0.0; n];
    let mut jl = vec![0.0; n];
    model.hess_mul(&pt.hess, &d, &mut hd);
    let pinned: Vec<bool> = ws.vars.iter().map(|&a| a != Activity::Inactive).collect();
    model.jac_t_mul_where(&pt.jac, &lambda, &pinned, &mut jl);
    let jd = checked_jd.unwrap_or_else(|| {
        let mut jd = vec![0.0; m];
        model.jac_mul(&pt.jac, &d, &mut jd);
        jd
    });
    let z: Vec<f64> = (0..n)
        .map(|j| {
            if ws.vars[j] == Activity::Inactive {
                0.0
            } else {
                -(pt.g[j] + hd[j] + reg.delta_w * d[j] + jl[j])
            }
        })
        .collect();
    Ok(KktStep {
        d,
        lambda,
        z,
        reg,
        hd,
        jd,
    })
}

/// More refinement steps for a factored working-set step whose rows miss
/// their linearization by more than [`row_tolerance`] after the first. On
/// the `eua` strike `p31_0_eua` (robustness generator, seed 31) 54 of its
/// 1726 iterations were convexified QPs (10–25 ms each at N = 40 against
/// 0.7 ms for a KKT step), 36 of them only because a solve of a
/// well-posed set missed its rows by 1e-5 after one refinement; with two
/// more steps 18 (BENCHMARKS.md, "Refinement before the QP").
const ROW_REFINEMENT_STEPS: usize = 2;

/// How far a working-set row may miss its linearization `c + J d = target`:
/// about the solver's feasibility tolerance, or a hundredth of the row's current violation (an inexact
/// Newton step with a forcing term keeps the fast local rate, and near the
/// Euler-angle singularity the KKT systems are too ill-conditioned for more).
fn row_tolerance(c: f64, target: f64) -> f64 {
    (1e-8 * (1.0 + c.abs() + target.abs())).max(1e-2 * (c - target).abs())
}

/// Whether a working-set step solves the full QP: the rows of the working
/// set hold, its multipliers have the right signs, and every bound and
/// inequality outside it is kept by the linearization.
fn consistent(model: &Model, pt: &Point, ws: &WorkingSet, step: &KktStep) -> bool {
    rows_hold(model, pt, ws, &step.jd)
        && most_wrongly_signed(model, ws, &step.lambda, &step.z).is_none()
        && outside_kept(model, pt, ws, &step.d, &step.jd)
}

/// Whether `x + d` keeps every bound and linearized inequality outside the
/// working set (`jd = J d`).
fn outside_kept(model: &Model, pt: &Point, ws: &WorkingSet, d: &[f64], jd: &[f64]) -> bool {
    let bounds_kept = (0..model.n).all(|j| {
        let (lo, hi) = (model.x_lo[j], model.x_hi[j]);
        if lo == hi || ws.vars[j] != Activity::Inactive {
            return true;
        }
        let x = pt.x[j] + d[j];
        let tol = 1e-12 * (1.0 + x.abs());
        x >= lo - tol && x <= hi + tol
    });
    bounds_kept
        && (0..model.m).all(|i| {
            if model.kind[i] != RowKind::Inequality || ws.cons[i] != Activity::Inactive {
                return true;
            }
            let c = pt.c[i] + jd[i];
            let tol = 1e-9 * (1.0 + c.abs());
            c >= model.c_lo[i] - tol && c <= model.c_hi[i] + tol
        })
}

/// The working set a QP solution reveals.
fn working_set_of(model: &Model, pt: &Point, sol: &qp::QpSolution) -> WorkingSet {
    let mut ws = WorkingSet::initial(model, pt);
    let mut jd = vec![0.0; model.m];
    model.jac_mul(&pt.jac, &sol.d, &mut jd);
    let active = |slack: f64, mult: f64, bound: f64| {
        slack <= 1e-7 * (1.0 + bound.abs()) && mult.abs() > 1e-12
    };
    for j in 0..model.n {
        let (lo, hi) = (model.x_lo[j], model.x_hi[j]);
        if lo == hi {
            ws.vars[j] = Activity::Lower;
            continue;
        }
        let x = pt.x[j] + sol.d[j];
        ws.vars[j] = if lo.is_finite() && active(x - lo, sol.z[j], lo) && sol.z[j] < 0.0 {
            Activity::Lower
        } else if hi.is_finite() && active(hi - x, sol.z[j], hi) && sol.z[j] > 0.0 {
            Activity::Upper
        } else {
            Activity::Inactive
        };
    }
    for i in 0..model.m {
        if model.kind[i] != RowKind::Inequality {
            continue;
        }
        let c = pt.c[i] + jd[i];
        let l = sol.lambda[i];
        ws.cons[i] = if model.c_lo[i].is_finite()
            && active(c - model.c_lo[i], l, model.c_lo[i])
            && l < 0.0
        {
            Activity::Lower
        } else if model.c_hi[i].is_finite()
            && active(model.c_hi[i] - c, l, model.c_hi[i])
            && l > 0.0
        {
            Activity::Upper
        } else {
            Activity::Inactive
        };
    }
    ws
}

/// The ℓ1 violation of the linearized constraints at `x + d`.
pub fn linearized_violation(model: &Model, pt: &Point, d: &[f64]) -> f64 {
    let mut jd = vec![0.0; model.m];
    model.jac_mul(&pt.jac, d, &mut jd);
    violation_along(model, pt, &jd)
}

/// The ℓ1 violation of `c + J d`, given `jd = J d`.
fn violation_along(model: &Model, pt: &Point, jd: &[f64]) -> f64 {
    (0..model.m)
        .map(|i| model.row_violation(i, pt.c[i] + jd[i]))
        .sum()
}

fn curvature(model: &Model, hess: &[f64], d: &[f64], delta_w: f64) -> f64 {
    let mut hd = vec![0.0; model.n];
    model.hess_mul(hess, d, &mut hd);
    curvature_along(&hd, d, delta_w)
}

/// `dᵀ(H + δ_w I)d`, given `hd = H d`.
fn curvature_along(hd: &[f64], d: &[f64], delta_w: f64) -> f64 {
    hd.iter().zip(d).map(|(a, b)| a * b).sum::<f64>()
        + delta_w * d.iter().map(|x| x * x).sum::<f64>()
}

/// How many changes of the working set one active-set solve may make. With
/// 24 (when every change cost a factorization) a head-only strike at
/// N = 320, whose active stretch of the pitch bound moves one node per
/// change, ran out of changes 58 times in 105 iterations (35 convexified
/// QPs); with 48, twice in 60 (6 QPs) (BENCHMARKS.md, "Bordered
/// working-set changes").
const MAX_CHANGES: usize = 48;

/// Whether the rows in the working set hold at `x + d`, given `jd = J d` (a
/// regularized solve of an inconsistent working set satisfies them only in
/// a least-squares sense).
fn rows_hold(model: &Model, pt: &Point, ws: &WorkingSet, jd: &[f64]) -> bool {
    (0..model.m).all(|i| {
        ws.cons[i] == Activity::Inactive || {
            let target = con_target(model, i, ws.cons[i]);
            (pt.c[i] + jd[i] - target).abs() <= row_tolerance(pt.c[i], target)
        }
    })
}

/// What the working set holds: a variable's bound or a constraint row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Member {
    Var(usize),
    Con(usize),
}

/// The member of the working set whose multiplier has the most wrong sign, if any.
fn most_wrongly_signed(
    model: &Model,
    ws: &WorkingSet,
    lambda: &[f64],
    z: &[f64],
) -> Option<Member> {
    let scale = 1.0 + lambda.iter().chain(z).fold(0.0f64, |a, v| a.max(v.abs()));
    let mut worst = (1e-9 * scale, None);
    for j in 0..model.n {
        if model.x_lo[j] == model.x_hi[j] {
            continue;
        }
        let wrong = match ws.vars[j] {
            Activity::Lower => z[j],
            Activity::Upper => -z[j],
            Activity::Inactive => continue,
        };
        if wrong > worst.0 {
            worst = (wrong, Some(Member::Var(j)));
        }
    }
    for i in 0..model.m {
        if model.kind[i] != RowKind::Inequality {
            continue;
        }
        let wrong = match ws.cons[i] {
            Activity::Lower => lambda[i],
            Activity::Upper => -lambda[i],
            Activity::Inactive => continue,
        };
        if wrong > worst.0 {
            worst = (wrong, Some(Member::Con(i)));
        }
    }
    worst.1
}

/// The ratio test on the path `base + α·dir`, `α ∈ [0, 1]`: the largest `α`
/// keeping every bound and linearized inequality outside the working set
/// that holds at `base`, and the members that block it.
fn ratio_test(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    base: &[f64],
    dir: &[f64],
) -> (f64, Vec<(Member, Activity)>) {
    let mut hits: Vec<(Member, Activity, f64)> = Vec::new();
    for j in 0..model.n {
        let (lo, hi) = (model.x_lo[j], model.x_hi[j]);
        if lo == hi || ws.vars[j] != Activity::Inactive || dir[j] == 0.0 {
            continue;
        }
        let x = pt.x[j] + base[j];
        if dir[j] < 0.0 && lo.is_finite() {
            hits.push((
                Member::Var(j),
                Activity::Lower,
                ((lo - x) / dir[j]).max(0.0),
            ));
        } else if dir[j] > 0.0 && hi.is_finite() {
            hits.push((
                Member::Var(j),
                Activity::Upper,
                ((hi - x) / dir[j]).max(0.0),
            ));
        }
    }
    // Only inequality rows outside the working set can block (a fish strike has none).
    let rows = if model.kind.contains(&RowKind::Inequality) {
        model.m
    } else {
        0
    };
    let mut jb = vec![0.0; rows];
    let mut jd = vec![0.0; rows];
    if rows > 0 {
        model.jac_mul(&pt.jac, base, &mut jb);
        model.jac_mul(&pt.jac, dir, &mut jd);
    }
    for i in 0..rows {
        if model.kind[i] != RowKind::Inequality || ws.cons[i] != Activity::Inactive || jd[i] == 0.0
        {
            continue;
        }
        let c = pt.c[i] + jb[i];
        if jd[i] < 0.0 && model.c_lo[i].is_finite() && c >= model.c_lo[i] {
            hits.push((
                Member::Con(i),
                Activity::Lower,
                ((model.c_lo[i] - c) / jd[i]).max(0.0),
            ));
        } else if jd[i] > 0.0 && model.c_hi[i].is_finite() && c <= model.c_hi[i] {
            hits.push((
                Member::Con(i),
                Activity::Upper,
                ((model.c_hi[i] - c) / jd[i]).max(0.0),
            ));
        }
    }
    let alpha = hits.iter().map(|h| h.2).fold(1.0f64, f64::min);
    let blocking = hits
        .into_iter()
        .filter(|h| h.2 <= alpha + 1e-12)
        .map(|(m, s, _)| (m, s))
        .collect();
    (alpha, blocking)
}

fn set_activity(ws: &mut WorkingSet, m: Member, a: Activity) {
    match m {
        Member::Var(j) => ws.vars[j] = a,
        Member::Con(i) => ws.cons[i] = a,
    }
}

/// A primal active-set solve of the QP, started on `ws`, with one bordered
/// solve (or, when the borders refuse the set, one KKT factorization) per
/// change of the working set: the path starts at `d = 0`
/// and moves towards the working-set step; a bound or inequality outside
/// the set that blocks the path joins it there, and at the working-set
/// step itself the member with the most wrongly signed multiplier leaves
/// it (a bound whose release opens negative curvature of the model is left
/// along that direction to the bound that stops it, see
/// [`negative_curvature_direction`]). Ends when no member blocks and every
/// multiplier has the right sign — the QP's solution with the regularized
/// Hessian each factorization chose.
/// `first` is the working-set step on `ws` if already computed. `None` if a
/// working set is inconsistent, a factorization fails, or the set does not
/// settle within `MAX_CHANGES` changes.
fn active_set_step(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    kkt: &mut Kkt,
    settings: &Settings,
    qp_iterations: usize,
    mut first: Option<KktStep>,
) -> Option<Step> {
    // One model for the whole solve: `δ_w` never decreases within it. A
    // smaller set of active members may need more regularization than a
    // larger one; with each set's own `δ_w` a member dropped under one model
    // was crossed at once under the next and added back — a cycle (seen on a
    // head-only strike at N = 80, two pitch bounds, δ_w 0 ↔ 1).
    let floor = kkt.delta_floor();
    let mut used = 0.0f64;
    let step = (|| {
        let mut trial = ws.clone();
        let mut at = vec![0.0; model.n];
        // The changes since the last factorization, solved against it.
        let mut border: Option<Bordered> = None;
        for _ in 0..MAX_CHANGES {
            let step = match first.take() {
                Some(step) => step,
                None => {
                    kkt.set_delta_floor(floor.max(used));
                    bordered_step(model, pt, &trial, kkt, settings, border.as_mut()).ok()?
                }
            };
            if border.is_none() || step.reg.factorizations > 0 {
                border = Bordered::new(kkt, step.reg.delta_w);
            }
            used = used.max(step.reg.delta_w);
            if !rows_hold(model, pt, &trial, &step.jd) {
                return None;
            }
            let dir: Vec<f64> = step.d.iter().zip(&at).map(|(a, b)| a - b).collect();
            let (alpha, blocking) = ratio_test(model, pt, &trial, &at, &dir);
            if alpha < 1.0 {
                for (a, v) in at.iter_mut().zip(&dir) {
                    *a += alpha * v;
                }
                for (m, side) in blocking {
                    set_activity(&mut trial, m, side);
                }
                continue;
            }
            if let Some(m) = most_wrongly_signed(model, &trial, &step.lambda, &step.z) {
                let curve = match m {
                    Member::Var(i) => negative_curvature_direction(
                        model,
                        &trial,
                        i,
                        kkt,
                        border.as_mut(),
                        step.reg.delta_w,
                    ),
                    Member::Con(_) => None,
                };
                set_activity(&mut trial, m, Activity::Inactive);
                at = step.d;
                // Without the member the model curves down: the set alone
                // would need more regularization, and its step would only
                // creep (δ_w = 100 at every iteration of a head-only start,
                // 500 iterations). Follow the curve to the bound that stops
                // it, which joins the set (Gill & Murray's inertia-controlling
                // active-set methods).
                if let Some(p) = curve {
                    let big =
                        NEGATIVE_CURVATURE_REACH / p.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                    let dir: Vec<f64> = p.iter().map(|v| big * v).collect();
                    let (alpha, blocking) = ratio_test(model, pt, &trial, &at, &dir);
                    if alpha < 1.0 {
                        for (a, v) in at.iter_mut().zip(&dir) {
                            *a += alpha * v;
                        }
                        for (m, side) in blocking {
                            set_activity(&mut trial, m, side);
                        }
                    }
                }
                continue;
            }
            return Some(kkt_step(model, pt, step, trial, qp_iterations));
        }
        None
    })();
    kkt.set_delta_floor(floor);
    step
}

/// How far (`‖d‖∞`) a direction of negative curvature is followed in
/// search of a bound that stops it.
const NEGATIVE_CURVATURE_REACH: f64 = 1e3;

/// The direction `p` that releasing the pinned variable `i` of `ws` opens,
/// if the QP model curves down along it: `p_i = ±1` (into the feasible
/// side), the other pinned variables fixed, the working-set rows kept
/// (`J_W p = 0`) and the free variables minimizing `½ pᵀ(H + δ_w I)p` — the
/// solve of `ws`'s own KKT system with `p_i` prescribed. Its curvature is
/// `pᵀ(H + δ_w I)p = p_i (K_ii p_i + Σ_j K_ji [p; μ]_j)` over the unpinned
/// column of `i`. `None` unless it is negative: the set without `i` then has
/// the wrong inertia at this `δ_w`.
fn negative_curvature_direction(
    model: &Model,
    ws: &WorkingSet,
    i: usize,
    kkt: &mut Kkt,
    border: Option<&mut Bordered>,
    delta_w: f64,
) -> Option<Vec<f64>> {
    if kkt.roles()[i] != RowRole::Pinned || !kkt.is_factored() {
        return None;
    }
    let roles = ws.roles();
    let p_i = if ws.vars[i] == Activity::Upper {
        -1.0
    } else {
        1.0
    };
    let mut column = Vec::new();
    let diagonal = kkt.unpinned_column(i, &mut column) + delta_w;
    let mut rhs = vec![0.0; model.n + model.m];
    rhs[i] = p_i;
    for &(j, v) in &column {
        if roles[j] == RowRole::Active {
            rhs[j] = -v * p_i;
        }
    }
    if kkt.roles() == roles.as_slice() {
        kkt.solve(&mut rhs, 1);
    } else if !border.is_some_and(|b| b.solve(kkt, &roles, &mut rhs)) {
        return None;
    }
    let coupling: f64 = column
        .iter()
        .filter(|&&(j, _)| roles[j] == RowRole::Active)
        .map(|&(j, v)| v * rhs[j])
        .sum();
    let curvature = p_i * (diagonal * p_i + coupling);
    let scale = diagonal.abs() + coupling.abs();
    (curvature < -1e-10 * scale && rhs.iter().all(|v| v.is_finite()))
        .then(|| rhs[..model.n].to_vec())
}

/// Whether `step` is a descent direction of the merit function with the
/// penalty it would get (violations below `noise` count as zero, as in the
/// line search).
fn descends(model: &Model, pt: &Point, step: &Step, nu: f64, noise: f64) -> bool {
    use super::line_search::{above_noise, directional_derivative, update_penalty};
    let theta = above_noise(model.violation(&pt.c).0, noise);
    let theta_lin = above_noise(step.linearized_violation, noise);
    let gd: f64 = pt.g.iter().zip(&step.d).map(|(a, b)| a * b).sum();
    let lmax = step.lambda.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let nu = update_penalty(nu, gd, step.curvature, theta, theta_lin, lmax);
    let dd = directional_derivative(gd, nu, theta, theta_lin);
    dd < -1e-14 * (1.0 + pt.f.abs())
}

/// A KKT step record.
fn kkt_step(
    model: &Model,
    pt: &Point,
    step: KktStep,
    working_set: WorkingSet,
    qp_iterations: usize,
) -> Step {
    let KktStep {
        d,
        lambda,
        z,
        reg,
        hd,
        jd,
    } = step;
    let curvature = curvature_along(&hd, &d, reg.delta_w);
    let linearized_violation = violation_along(model, pt, &jd);
    Step {
        d,
        lambda,
        z,
        kind: StepKind::Kkt,
        delta_w: reg.delta_w,
        qp_iterations,
        linearized_violation,
        curvature,
        working_set,
        penalty: 0.0,
    }
}

/// Computes the search direction at `pt` (steps 1–3 of the module header).
pub fn compute(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    kkt: &mut Kkt,
    penalty: f64,
    settings: &Settings,
) -> Result<Step, StepError> {
    let noise = super::line_search::violation_noise(model, settings.constraint_tol);
    // Step 1 on the current working set: taken if it solves the QP; if only
    // bounds or inequalities outside the set, or the signs of its
    // multipliers, are wrong, the active-set solve from it (step 2).
    if let Ok(first) = working_set_step(model, pt, ws, kkt, settings) {
        if consistent(model, pt, ws, &first) {
            return Ok(kkt_step(model, pt, first, ws.clone(), 0));
        }
        if rows_hold(model, pt, ws, &first.jd)
            && let Some(step) = active_set_step(model, pt, ws, kkt, settings, 0, Some(first))
            && descends(model, pt, &step, penalty, noise)
        {
            return Ok(step);
        }
    }
    let p_vals = qp::convexify(model, &pt.hess);
    let plain = QpOptions {
        objective_weight: 1.0,
        elastic: None,
        trust_radius: None,
    };
    let mut sol = qp::solve(model, pt, &p_vals, &plain);
    if sol.outcome == QpOutcome::Unbounded {
        // Unbounded below along directions of no curvature: bound the step.
        let radius = 10.0 * (1.0 + pt.x.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        let bounded = QpOptions {
            trust_radius: Some(radius),
            ..plain
        };
        let iterations = sol.iterations;
        sol = qp::solve(model, pt, &p_vals, &bounded);
        sol.iterations += iterations;
    }
    match &sol.outcome {
        QpOutcome::Solved => {
            let new_ws = working_set_of(model, pt, &sol);
            // The Newton step on the working set the QP revealed keeps the
            // exact curvature the convexified QP lost, when it solves the QP.
            if let Ok(step) = working_set_step(model, pt, &new_ws, kkt, settings)
                && consistent(model, pt, &new_ws, &step)
            {
                return Ok(kkt_step(model, pt, step, new_ws, sol.iterations));
            }
            // Otherwise a primal active-set Newton step from that working set,
            // if it descends; the convexified QP's own step only as the last resort.
            if let Some(step) =
                active_set_step(model, pt, &new_ws, kkt, settings, sol.iterations, None)
                && descends(model, pt, &step, penalty, noise)
            {
                return Ok(step);
            }
            let curv = curvature(model, &p_vals, &sol.d, 0.0);
            let lin = linearized_violation(model, pt, &sol.d);
            Ok(Step {
                d: sol.d,
                lambda: sol.lambda,
                z: sol.z,
                kind: StepKind::Qp,
                delta_w: 0.0,
                qp_iterations: sol.iterations,
                linearized_violation: lin,
                curvature: curv,
                working_set: new_ws,
                penalty: 0.0,
            })
        }
        QpOutcome::Infeasible => {
            steered_elastic_step(model, pt, &p_vals, penalty.max(1.0), sol.iterations)
        }
        QpOutcome::Unbounded => Err(StepError::Qp(
            "the QP subproblem is unbounded even within a trust region".into(),
        )),
        QpOutcome::Failed(msg) => Err(StepError::Qp(msg.clone())),
    }
}

/// The largest penalty the elastic QP is steered to.
const MAX_ELASTIC_PENALTY: f64 = 1e8;

/// The elastic step with the penalty steered (Byrd, Nocedal & Waltz 2008):
/// raised tenfold until the step achieves a tenth of the reduction in
/// linearized violation that the best feasibility step could.
fn steered_elastic_step(
    model: &Model,
    pt: &Point,
    p_vals: &[f64],
    penalty: f64,
    previous_iterations: usize,
) -> Result<Step, StepError> {
    let theta = model.violation(&pt.c).0;
    let best = best_linearized_violation(model, pt, None)
        .map(|(b, _)| b)
        .unwrap_or(0.0);
    let wanted = 0.1 * (theta - best).max(0.0);
    let mut nu = penalty.max(1.0);
    let mut iterations = previous_iterations;
    let mut step = elastic_step(model, pt, p_vals, nu, iterations)?;
    for _ in 0..12 {
        let achieved = theta - step.linearized_violation;
        if step.linearized_violation <= 1e-12 * (1.0 + theta) || achieved >= wanted {
            break;
        }
        // Beyond this the QP is a feasibility problem in all but name, and
        // larger penalties only ruin its conditioning.
        if nu >= MAX_ELASTIC_PENALTY {
            break;
        }
        nu = (10.0 * nu).min(MAX_ELASTIC_PENALTY);
        iterations = step.qp_iterations;
        step = elastic_step(model, pt, p_vals, nu, iterations)?;
    }
    Ok(step)
}

/// The ℓ1-elastic QP step with slack penalty `penalty`.
pub fn elastic_step(
    model: &Model,
    pt: &Point,
    p_vals: &[f64],
    penalty: f64,
    previous_iterations: usize,
) -> Result<Step, StepError> {
    let opts = QpOptions {
        objective_weight: 1.0,
        elastic: Some(penalty),
        trust_radius: None,
    };
    let mut sol = qp::solve(model, pt, p_vals, &opts);
    if sol.outcome == QpOutcome::Unbounded {
        let radius = 10.0 * (1.0 + pt.x.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        let bounded = QpOptions {
            trust_radius: Some(radius),
            ..opts
        };
        let iterations = sol.iterations;
        sol = qp::solve(model, pt, p_vals, &bounded);
        sol.iterations += iterations;
    }
    match &sol.outcome {
        QpOutcome::Solved => {
            let ws = working_set_of(model, pt, &sol);
            let curv = curvature(model, p_vals, &sol.d, 0.0);
            Ok(Step {
                linearized_violation: sol.elastic_violation,
                d: sol.d,
                lambda: sol.lambda,
                z: sol.z,
                kind: StepKind::Elastic,
                delta_w: 0.0,
                qp_iterations: previous_iterations + sol.iterations,
                curvature: curv,
                working_set: ws,
                penalty,
            })
        }
        QpOutcome::Infeasible => Err(StepError::Qp(
            "the elastic QP reported infeasibility".into(),
        )),
        QpOutcome::Unbounded => Err(StepError::Qp("the elastic QP is unbounded".into())),
        QpOutcome::Failed(msg) => Err(StepError::Qp(msg.clone())),
    }
}

/// The best linearized ℓ1 violation reachable (within `‖d‖∞ ≤ radius` if given; an LP,
/// solved by clarabel): if it is no better than the current violation, the
/// point is a stationary point of the violation.
pub fn best_linearized_violation(
    model: &Model,
    pt: &Point,
    radius: Option<f64>,
) -> Option<(f64, Vec<f64>)> {
    let zeros = vec![0.0; model.structure.hessian_len()];
    let opts = QpOptions {
        objective_weight: 0.0,
        elastic: Some(1.0),
        trust_radius: radius,
    };
    let sol = qp::solve(model, pt, &zeros, &opts);
    match sol.outcome {
        QpOutcome::Solved => Some((sol.elastic_violation, sol.d)),
        _ => None,
    }
}
