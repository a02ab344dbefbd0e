//! The convex QP subproblem, solved by clarabel, for steps where
//! inequalities are really in play (and the elastic and feasibility variants).
//!
//! ```text
//! minimize   ½ dᵀ P d + w gᵀ d + ν Σ (p_i + n_i)
//! subject to c_lo ≤ c + J d − p + n ≤ c_hi      (p = n = 0 unless elastic)
//!            x_lo ≤ x + d ≤ x_hi,  ‖d‖∞ ≤ Δ (feasibility mode only)
//! ```
//!
//! `P` is the Lagrangian Hessian made positive semidefinite *element by
//! element*: every dense block the NLP declares is projected by flipping its
//! negative eigenvalues (`|λ|`, floored at a small multiple of the largest),
//! and the sum of positive semidefinite blocks is positive semidefinite. This
//! keeps the curvature the blocks carry, where a uniform shift `H + σI`
//! large enough to convexify makes the QP badly conditioned.
//!
//! Why clarabel, and why only here: clarabel is a well-kept interior-point
//! QP solver, robust on degenerate and infeasible QPs, but it cannot be
//! warm-started and solves each QP from scratch (milliseconds where a KKT
//! solve takes a fraction of one). Its optional faer backend pins an older
//! faer (0.22) than dmoc's, so dmoc uses clarabel's built-in QDLDL solver and
//! keeps its own faer for the direct KKT path, which handles every step
//! whose working set is consistent.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};
use nalgebra::{DMatrix, SymmetricEigen};

use super::model::{Model, Point, RowKind};

/// Options of one QP solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpOptions {
    /// Weight `w` of the objective gradient (0 for a pure feasibility step).
    pub objective_weight: f64,
    /// Penalty `ν` of the elastic slacks; `None` for the plain QP.
    pub elastic: Option<f64>,
    /// Trust radius `Δ` on `‖d‖∞`, if any.
    pub trust_radius: Option<f64>,
}

/// How the QP solve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum QpOutcome {
    /// Solved (possibly to reduced accuracy).
    Solved,
    /// The linearized constraints are inconsistent.
    Infeasible,
    /// The QP is unbounded below (no curvature along a feasible ray).
    Unbounded,
    /// Clarabel failed for another reason.
    Failed(String),
}

/// The QP's solution in the NLP's terms.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// How it ended.
    pub outcome: QpOutcome,
    /// The step.
    pub d: Vec<f64>,
    /// Constraint multipliers (scaled), `g + P d + Jᵀλ + z = 0`.
    pub lambda: Vec<f64>,
    /// Bound multipliers.
    pub z: Vec<f64>,
    /// `Σ (p_i + n_i)`: the linearized ℓ1 violation left by an elastic step.
    pub elastic_violation: f64,
    /// Interior-point iterations.
    pub iterations: usize,
}

/// The element-wise positive semidefinite projection of the Hessian blocks.
pub fn convexify(model: &Model, hess: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(hess.len());
    let mut k = 0;
    for b in &model.structure.hessian {
        let s = b.len();
        let block = DMatrix::from_row_slice(s, s, &hess[k..k + s * s]);
        let block = (&block + block.transpose()) * 0.5;
        let eig = SymmetricEigen::new(block);
        let top = eig.eigenvalues.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let floor = 1e-8 * top.max(1e-8);
        let lam = eig.eigenvalues.map(|v| v.abs().max(floor));
        let p = &eig.eigenvectors * DMatrix::from_diagonal(&lam) * eig.eigenvectors.transpose();
        for i in 0..s {
            for j in 0..s {
                out.push(p[(i, j)]);
            }
        }
        k += s * s;
    }
    out
}

struct Triplets {
    entries: Vec<(usize, usize, f64)>, // (col, row, value)
}

impl Triplets {
    fn push(&mut self, row: usize, col: usize, v: f64) {
        if v != 0.0 {
            self.entries.push((col, row, v));
        }
    }
    fn into_csc(mut self, rows: usize, cols: usize) -> CscMatrix<f64> {
        self.entries.sort_by_key(|e| (e.0, e.1));
        let mut colptr = vec![0usize; cols + 1];
        let mut rowval = Vec::with_capacity(self.entries.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(self.entries.len());
        let mut last: Option<(usize, usize)> = None;
        for (c, r, v) in self.entries {
            if last == Some((c, r)) {
                *nzval.last_mut().expect("previous entry") += v;
                continue;
            }
            last = Some((c, r));
            colptr[c + 1] += 1;
            rowval.push(r);
            nzval.push(v);
        }
        for c in 0..cols {
            colptr[c + 1] += colptr[c];
        }
        CscMatrix::new(rows, cols, colptr, rowval, nzval)
    }
}

/// Clarabel's static regularization constants, tried in turn while it fails.
const STATIC_REGULARIZATION: [f64; 3] = [1e-8, 1e-6, 1e-4];

/// Largest normalized primal residual of a stalled clarabel solve still used as a step.
const INEXACT_PRIMAL: f64 = 1e-6;
/// Largest normalized dual residual of a stalled clarabel solve still used as a step.
const INEXACT_DUAL: f64 = 1e-4;

/// What each row of clarabel's `A` stands for, to read multipliers back.
#[derive(Clone, Copy)]
enum Row {
    Equality(usize),
    Fixed(usize),
    Lower(usize),
    Upper(usize),
    BoundLower(usize),
    BoundUpper(usize),
    Other,
}

/// A row of clarabel's `A`: what it stands for, its coefficients, its right-hand side.
type QpRow = (Row, Vec<(usize, f64)>, f64);

/// Solves the QP at `pt` with the convexified Hessian `p_vals` (block order).
pub fn solve(model: &Model, pt: &Point, p_vals: &[f64], opts: &QpOptions) -> QpSolution {
    let (n, m) = (model.n, model.m);
    let elastic_rows: Vec<usize> = if opts.elastic.is_some() {
        (0..m).filter(|&i| model.kind[i] != RowKind::Free).collect()
    } else {
        Vec::new()
    };
    let ne = elastic_rows.len();
    let nv = n + 2 * ne; // d, then p, then n
    let mut pos_of = vec![usize::MAX; m];
    for (k, &i) in elastic_rows.iter().enumerate() {
        pos_of[i] = k;
    }
    // P: upper triangle of the projected blocks plus a tiny diagonal.
    let mut p = Triplets {
        entries: Vec::new(),
    };
    let mut k = 0;
    let mut diag_max = 0.0f64;
    for b in &model.structure.hessian {
        for &ga in b {
            for &gb in b {
                if ga <= gb {
                    p.push(ga, gb, p_vals[k]);
                }
                if ga == gb {
                    diag_max = diag_max.max(p_vals[k].abs());
                }
                k += 1;
            }
        }
    }
    for j in 0..n {
        p.push(j, j, 1e-10 * diag_max.max(1.0));
    }
    let p = p.into_csc(nv, nv);
    let mut q = vec![0.0; nv];
    for j in 0..n {
        q[j] = opts.objective_weight * pt.g[j];
    }
    if let Some(nu) = opts.elastic {
        for v in q[n..].iter_mut() {
            *v = nu;
        }
    }
    // Constraint rows: zero cone first, then nonnegative cone.
    let mut zero_rows: Vec<QpRow> = Vec::new();
    let mut nonneg_rows: Vec<QpRow> = Vec::new();
    let mut jrows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m];
    let mut kk = 0;
    for b in &model.structure.jacobian {
        for r in 0..b.rows {
            for &c in &b.cols {
                jrows[b.row0 + r].push((c, pt.jac[kk]));
                kk += 1;
            }
        }
    }
    for i in 0..m {
        if model.kind[i] == RowKind::Free {
            continue;
        }
        let mut row = jrows[i].clone();
        if pos_of[i] != usize::MAX {
            row.push((n + pos_of[i], -1.0));
            row.push((n + ne + pos_of[i], 1.0));
        }
        let neg: Vec<(usize, f64)> = row.iter().map(|&(c, v)| (c, -v)).collect();
        match model.kind[i] {
            RowKind::Equality => zero_rows.push((Row::Equality(i), row, model.c_lo[i] - pt.c[i])),
            _ => {
                if model.c_lo[i].is_finite() {
                    nonneg_rows.push((Row::Lower(i), neg, pt.c[i] - model.c_lo[i]));
                }
                if model.c_hi[i].is_finite() {
                    nonneg_rows.push((Row::Upper(i), row, model.c_hi[i] - pt.c[i]));
                }
            }
        }
    }
    for j in 0..n {
        let (lo, hi, x) = (model.x_lo[j], model.x_hi[j], pt.x[j]);
        if lo == hi {
            zero_rows.push((Row::Fixed(j), vec![(j, 1.0)], lo - x));
            continue;
        }
        if lo.is_finite() {
            nonneg_rows.push((Row::BoundLower(j), vec![(j, -1.0)], x - lo));
        }
        if hi.is_finite() {
            nonneg_rows.push((Row::BoundUpper(j), vec![(j, 1.0)], hi - x));
        }
        if let Some(delta) = opts.trust_radius {
            nonneg_rows.push((Row::Other, vec![(j, 1.0)], delta));
            nonneg_rows.push((Row::Other, vec![(j, -1.0)], delta));
        }
    }
    for s in n..nv {
        nonneg_rows.push((Row::Other, vec![(s, -1.0)], 0.0));
    }
    let nz = zero_rows.len();
    let rows: Vec<_> = zero_rows.into_iter().chain(nonneg_rows).collect();
    let mut a = Triplets {
        entries: Vec::new(),
    };
    let mut b = Vec::with_capacity(rows.len());
    for (r, (_, coeffs, rhs)) in rows.iter().enumerate() {
        for &(c, v) in coeffs {
            a.push(r, c, v);
        }
        b.push(*rhs);
    }
    let a = a.into_csc(rows.len(), nv);
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if nz > 0 {
        cones.push(ZeroConeT(nz));
    }
    if rows.len() > nz {
        cones.push(NonnegativeConeT(rows.len() - nz));
    }
    let failed = |msg: String| QpSolution {
        outcome: QpOutcome::Failed(msg),
        d: vec![0.0; n],
        lambda: vec![0.0; m],
        z: vec![0.0; n],
        elastic_violation: 0.0,
        iterations: 0,
    };
    // Clarabel's default static regularization (1e-8) can stall on the
    // badly scaled QPs of underactuated strikes (Hessian entries up to 1e7
    // next to fixed controls); each failure is retried with a stronger one,
    // which iterative refinement keeps from biasing the solution.
    let mut iterations = 0;
    let mut solved = None;
    let mut last_failure = String::new();
    let mut inexact = None;
    for &regularization in &STATIC_REGULARIZATION {
        let settings = match DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .tol_gap_abs(1e-11)
            .tol_gap_rel(1e-11)
            .tol_feas(1e-11)
            .static_regularization_constant(regularization)
            .build()
        {
            Ok(s) => s,
            Err(e) => return failed(format!("clarabel settings: {e:?}")),
        };
        let mut solver = match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
            Ok(s) => s,
            Err(e) => return failed(format!("clarabel setup: {e:?}")),
        };
        solver.solve();
        iterations += solver.solution.iterations as usize;
        let outcome = match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpOutcome::Solved,
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpOutcome::Unbounded
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpOutcome::Infeasible
            }
            other => {
                last_failure = format!(
                    "clarabel ended with {other:?} (static regularization {regularization:.0e}, \
                     primal residual {:.2e}, dual residual {:.2e})",
                    solver.solution.r_prim, solver.solution.r_dual
                );
                let (rp, rd) = (solver.solution.r_prim, solver.solution.r_dual);
                if rp <= INEXACT_PRIMAL && rd <= INEXACT_DUAL {
                    inexact = Some(solver.solution);
                }
                continue;
            }
        };
        solved = Some((outcome, solver.solution));
        break;
    }
    // A stalled solve whose residuals are small still gives a usable step:
    // the merit function's line search judges it, and the NLP's convergence
    // test uses its own residuals, never clarabel's.
    let solved = solved.or_else(|| inexact.map(|sol| (QpOutcome::Solved, sol)));
    let Some((outcome, sol)) = solved else {
        let mut out = failed(last_failure);
        out.iterations = iterations;
        return out;
    };
    let mut out = QpSolution {
        outcome,
        d: sol.x[..n].to_vec(),
        lambda: vec![0.0; m],
        z: vec![0.0; n],
        elastic_violation: sol.x[n..].iter().map(|v| v.max(0.0)).sum(),
        iterations,
    };
    for ((kind, _, _), &zr) in rows.iter().zip(&sol.z) {
        match *kind {
            Row::Equality(i) => out.lambda[i] += zr,
            Row::Lower(i) => out.lambda[i] -= zr,
            Row::Upper(i) => out.lambda[i] += zr,
            Row::Fixed(j) => out.z[j] += zr,
            Row::BoundLower(j) => out.z[j] -= zr,
            Row::BoundUpper(j) => out.z[j] += zr,
            Row::Other => {}
        }
    }
    out
}
