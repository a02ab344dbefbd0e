//! Feasibility restoration: Levenberg–Marquardt on the constraint violation,
//! for an SQP iterate from which no step can be computed or taken.
//!
//! When the QP model has no usable step (clarabel fails on inconsistent
//! linearized constraints) or no step length decreases the merit function,
//! the solver does not give up at once: it minimizes
//!
//! ```text
//! ½ ‖r(x)‖²,   r_i = c_i − proj_[c_lo,i, c_hi,i](c_i),   within x_lo ≤ x ≤ x_hi,
//! ```
//!
//! by projected Levenberg–Marquardt steps. Each step solves, with the
//! solver's own KKT factorization (`H = 0`, `δ_w = μ`, `δ_c = 1`),
//!
//! ```text
//! [ μI  J_Wᵀ ] [ d ]   [  0  ]
//! [ J_W  −I  ] [ y ] = [ −r_W ]     ⇔    (J_WᵀJ_W + μI) d = −J_Wᵀ r_W,
//! ```
//!
//! over the violated rows `W` and the variables not held at a bound, in
//! Moré's column scaling (Moré 1978, §6): `J_W` stands for `J_W D⁻¹` and `d`
//! for `d̃ = D d`, `D` the diagonal of the largest column norms of `J_W` met
//! in this restoration, i.e. `(D⁻¹J_WᵀJ_W D⁻¹ + μI) d̃ = −D⁻¹J_Wᵀ r_W`. The
//! damping `μ‖D d‖²` and the stationarity test then weigh every variable in
//! its own units: a fish strike's control columns `h/4 B` are 10⁻⁵ of its
//! position columns `M/h` at the reference step and 10⁻¹¹ at a 0.6 ms
//! duration, and unscaled, no `μ` let the controls move while the violation's
//! gradient looked stationary (a false certificate: every fully actuated
//! strike is feasible). A trial `proj(x + d)` that lowers `½‖r‖²` is taken
//! and `μ` falls, otherwise
//! `μ` grows. It ends in one of three ways ([`Outcome`]): the violation fell
//! to [`RESTORED_FRACTION`] of its entry value (or below the tolerance), and
//! the SQP goes on from there with fresh multipliers; the iterate is a
//! stationary point of a positive violation (a local infeasibility
//! certificate); or it could make no progress. What does not live here: when
//! the solver asks for restoration, and the certificate test itself (see
//! [`super::solver`]).

use super::kkt::{InertiaSettings, Kkt, RowRole};
use super::model::{Model, Point, RowKind};

/// Restoration succeeds once the unscaled violation `‖c − proj(c)‖∞` is at
/// most this fraction of the violation it started from.
pub const RESTORED_FRACTION: f64 = 0.1;

/// Most Levenberg–Marquardt steps of one restoration.
pub const MAX_STEPS: usize = 100;

/// Relative size of the projected gradient `P Jᵀr` below which a violated
/// point counts as stationary (see [`Outcome::Infeasible`]).
pub const STATIONARY: f64 = 1e-6;

/// First `μ`, for the column-scaled Jacobian `J_W D⁻¹` (columns of norm at
/// most 1; `D` holds the largest norms met since restoration began, the
/// problem's scale, not the current point's, which vanishes at a degenerate
/// minimum of the violation).
const FIRST_MU: f64 = 1e-4;

/// `μ` above which a step that fails counts as no progress.
const MAX_MU: f64 = 1e8;

/// How a restoration ended.
#[derive(Debug)]
pub enum Outcome {
    /// The violation fell far enough: the point to go on from (its gradient
    /// and Jacobian evaluated, not its Hessian), after `steps` steps.
    Restored {
        /// The restored point.
        point: Point,
        /// Steps taken.
        steps: usize,
    },
    /// A stationary point of a positive violation: the column-scaled
    /// projected gradient `P D⁻¹ Jᵀr` of `½‖r‖²` vanishes
    /// to [`STATIONARY`] relative to `‖r‖₂` — a local infeasibility
    /// certificate in every variable's own units (`J D⁻¹` has columns of
    /// norm at most 1).
    Infeasible {
        /// The point.
        point: Point,
        /// Steps taken.
        steps: usize,
        /// `‖P D⁻¹ Jᵀr‖∞ / ‖r‖₂` there.
        stationarity: f64,
    },
    /// No step lowers the violation any more (`μ` at its largest, or the
    /// step limit) at a point that is not stationary: the last point reached.
    Stuck {
        /// The least violated point reached.
        point: Point,
        /// Steps taken.
        steps: usize,
        /// Why it stopped.
        reason: String,
    },
}

/// Raises Moré's column scales `d` to the column norms of the rows with a
/// residual (a column that has been zero throughout keeps `d_j = 0`, and
/// scale 1 in [`scaled_jacobian`]); `sq` is scratch. Whether any column
/// has a positive finite norm.
fn raise_column_scales(
    model: &Model,
    jac: &[f64],
    r: &[f64],
    d: &mut [f64],
    sq: &mut [f64],
) -> bool {
    sq.fill(0.0);
    let mut k = 0;
    for b in &model.structure.jacobian {
        for row in 0..b.rows {
            let width = b.cols.len();
            if r[b.row0 + row] != 0.0 {
                for (&j, v) in b.cols.iter().zip(&jac[k..k + width]) {
                    sq[j] += v * v;
                }
            }
            k += width;
        }
    }
    let mut any = false;
    for (dj, &s) in d.iter_mut().zip(sq.iter()) {
        let norm = s.sqrt();
        if norm > 0.0 && norm.is_finite() {
            any = true;
            *dj = dj.max(norm);
        }
    }
    any
}

/// `D⁻¹` of column `j` (1 for a column that has been zero throughout).
fn inverse_scale(d: &[f64], j: usize) -> f64 {
    if d[j] > 0.0 { 1.0 / d[j] } else { 1.0 }
}

/// The column-scaled Jacobian `J D⁻¹`, in the NLP's Jacobian value order.
fn scaled_jacobian(model: &Model, jac: &[f64], d: &[f64], out: &mut Vec<f64>) {
    out.clear();
    let mut k = 0;
    for b in &model.structure.jacobian {
        for _ in 0..b.rows {
            let width = b.cols.len();
            for (&j, v) in b.cols.iter().zip(&jac[k..k + width]) {
                out.push(v * inverse_scale(d, j));
            }
            k += width;
        }
    }
}

/// `½ Σ_i r_i²` of scaled constraint values.
fn half_squared(model: &Model, c: &[f64]) -> f64 {
    0.5 * (0..model.m)
        .map(|i| {
            let r = row_residual(model, i, c[i]);
            r * r
        })
        .sum::<f64>()
}

/// `r_i = c_i − proj(c_i)` (signed).
fn row_residual(model: &Model, i: usize, c: f64) -> f64 {
    if c < model.c_lo[i] {
        c - model.c_lo[i]
    } else if c > model.c_hi[i] {
        c - model.c_hi[i]
    } else {
        0.0
    }
}

/// Restores feasibility from `start` (its `c` and Jacobian evaluated), taking
/// at most `budget` (and [`MAX_STEPS`]) steps; `on_step(point, ‖d‖∞)` sees
/// every point reached (the solver logs it).
pub fn restore(
    model: &mut Model,
    start: &Point,
    kkt: &mut Kkt,
    inertia: &InertiaSettings,
    constraint_tol: f64,
    budget: usize,
    mut on_step: impl FnMut(&Point, f64),
) -> Outcome {
    let (n, m) = (model.n, model.m);
    let entry = model.unscaled_violation(&start.c);
    let target = (RESTORED_FRACTION * entry).max(constraint_tol);
    let zero_hess = vec![0.0; model.structure.hessian_len()];
    let mut pt = start.clone();
    let mut value = half_squared(model, &pt.c);
    let mut mu = FIRST_MU;
    let mut steps = 0;
    let mut jtr = vec![0.0; n];
    let mut c_trial = vec![0.0; m];
    // Moré's column scales `D`, scratch, and the scaled Jacobian `J D⁻¹`.
    let (mut col_scale, mut col_sq) = (vec![0.0; n], vec![0.0; n]);
    let mut jac_scaled = Vec::with_capacity(pt.jac.len());
    let stuck = |pt: Point, steps: usize, reason: String| Outcome::Stuck {
        point: pt,
        steps,
        reason,
    };
    while steps < budget.min(MAX_STEPS) {
        let r: Vec<f64> = (0..m).map(|i| row_residual(model, i, pt.c[i])).collect();
        model.jac_t_mul(&pt.jac, &r, &mut jtr);
        // Violated rows take part; a variable is held where it is fixed, or
        // at a bound that the steepest descent −Jᵀr would leave.
        let mut roles = Vec::with_capacity(n + m);
        for j in 0..n {
            let (lo, hi, x) = (model.x_lo[j], model.x_hi[j], pt.x[j]);
            let held = lo == hi || (x <= lo && jtr[j] > 0.0) || (x >= hi && jtr[j] < 0.0);
            roles.push(if held {
                RowRole::Pinned
            } else {
                RowRole::Active
            });
        }
        // A point whose violated rows have no derivative certifies nothing.
        if !raise_column_scales(model, &pt.jac, &r, &mut col_scale, &mut col_sq) {
            return stuck(
                pt,
                steps,
                "the violated constraints have no derivative".into(),
            );
        }
        // First order: the column-scaled projected gradient of ½‖r‖², against ‖r‖.
        let projected = (0..n)
            .filter(|&j| roles[j] == RowRole::Active)
            .fold(0.0f64, |a, j| {
                a.max((jtr[j] * inverse_scale(&col_scale, j)).abs())
            });
        let r_norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let stationarity = projected / r_norm;
        if stationarity <= STATIONARY {
            return Outcome::Infeasible {
                point: pt,
                steps,
                stationarity,
            };
        }
        for (i, ri) in r.iter().enumerate() {
            let violated = *ri != 0.0 && model.kind[i] != RowKind::Free;
            roles.push(if violated {
                RowRole::Active
            } else {
                RowRole::Pinned
            });
        }
        scaled_jacobian(model, &pt.jac, &col_scale, &mut jac_scaled);
        kkt.assemble(&zero_hess, &jac_scaled, &roles);
        // A trial μ after another until one lowers ½‖r‖².
        let accepted = loop {
            if !kkt.factor_at(mu, 1.0, inertia) {
                mu *= 10.0;
                if mu > MAX_MU * (1.0 + 1e-9) {
                    break None;
                }
                continue;
            }
            let mut rhs = vec![0.0; n + m];
            for i in 0..m {
                if roles[n + i] == RowRole::Active {
                    rhs[n + i] = -r[i];
                }
            }
            kkt.solve(&mut rhs, 1);
            let x_trial: Vec<f64> = (0..n)
                .map(|j| {
                    let d = if roles[j] == RowRole::Active {
                        rhs[j] * inverse_scale(&col_scale, j)
                    } else {
                        0.0
                    };
                    (pt.x[j] + d).clamp(model.x_lo[j], model.x_hi[j])
                })
                .collect();
            let trial = model
                .eval_fc(&x_trial, &mut c_trial)
                .ok()
                .map(|f| (f, half_squared(model, &c_trial)))
                .filter(|(f, v)| f.is_finite() && v.is_finite());
            match trial {
                Some((f, v)) if v < value * (1.0 - 1e-12) => break Some((x_trial, f, v)),
                _ => {
                    mu *= 10.0;
                    if mu > MAX_MU * (1.0 + 1e-9) {
                        break None;
                    }
                }
            }
        };
        let Some((x_new, f_new, v_new)) = accepted else {
            return stuck(
                pt,
                steps,
                format!(
                    "no Levenberg–Marquardt step lowers the violation (μ up to {MAX_MU:.0e} in column-scaled units; projected gradient {stationarity:.2e} relative)"
                ),
            );
        };
        let step_norm = (0..n).fold(0.0f64, |a, j| a.max((x_new[j] - pt.x[j]).abs()));
        let mut next = model.new_point(x_new);
        next.f = f_new;
        next.c.copy_from_slice(&c_trial);
        if let Err(e) = model.eval_first_derivatives(&mut next) {
            return stuck(pt, steps, format!("derivatives failed: {e}"));
        }
        // An accepted step lets μ fall (towards Gauss–Newton steps).
        mu = (mu / 10.0).max(1e-12);
        value = v_new;
        pt = next;
        steps += 1;
        on_step(&pt, step_norm);
        if model.unscaled_violation(&pt.c) <= target {
            return Outcome::Restored { point: pt, steps };
        }
    }
    stuck(
        pt,
        steps,
        format!("the violation is still above {target:.3e} after {steps} steps"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::Bounds;
    use crate::nlp::dense::{DenseNlp, DenseProblem};
    use crate::scalar::{Dual, Real};

    /// `min 0` s.t. `c(x) = 0` with the constraints of `kind`, `x ∈ [lo, hi]²`.
    #[derive(Clone, Copy)]
    struct Case {
        kind: u8,
        lo: f64,
        hi: f64,
    }

    impl DenseProblem<2> for Case {
        fn num_constraints(&self) -> usize {
            if self.kind == 0 || self.kind == 3 {
                2
            } else {
                1
            }
        }
        fn objective<D: Dual>(&self, x: &[Real<D>; 2]) -> Real<D> {
            x[0] * 0.0
        }
        fn constraints<D: Dual>(&self, x: &[Real<D>; 2], c: &mut [Real<D>]) {
            let (a, b) = (x[0], x[1]);
            match self.kind {
                // The unit circle meets the diagonal: feasible.
                0 => {
                    c[0] = a * a + b * b - 1.0;
                    c[1] = a - b;
                }
                // x1² + x2² + 1 = 0: infeasible, least violated at 0.
                1 => c[0] = a * a + b * b + 1.0,
                // x1 = 2 and 10⁻⁹ x2 = 1: feasible, with columns 10⁹ apart
                // (the units of a fast strike's controls).
                3 => {
                    c[0] = a - 2.0;
                    c[1] = b * 1e-9 - 1.0;
                }
                // 1 = 0: violated, without a derivative.
                4 => c[0] = a * 0.0 + 1.0,
                // x1 = 0 outside the bounds x1 ≥ lo > 0.
                _ => c[0] = a + b * 0.0,
            }
        }
        fn bounds(&self) -> Bounds {
            let m = self.num_constraints();
            Bounds {
                x_lo: vec![self.lo; 2],
                x_hi: vec![self.hi; 2],
                c_lo: vec![0.0; m],
                c_hi: vec![0.0; m],
            }
        }
    }

    /// The unscaled violation of constraint values `c` of `case`.
    fn violation(case: Case, c: &[f64]) -> f64 {
        let mut nlp = DenseNlp::<Case, 2>(case);
        Model::new(&mut nlp).expect("valid").unscaled_violation(c)
    }

    fn run(case: Case, x0: [f64; 2]) -> (Outcome, f64) {
        let mut nlp = DenseNlp::<Case, 2>(case);
        let mut model = Model::new(&mut nlp).expect("valid");
        let mut kkt = Kkt::new(model.n, model.m, &model.structure).expect("pattern");
        let mut pt = model.new_point(x0.to_vec());
        pt.f = model.eval_fc(&pt.x, &mut pt.c).expect("values");
        model.eval_first_derivatives(&mut pt).expect("derivatives");
        let entry = model.unscaled_violation(&pt.c);
        let mut seen = 0;
        let out = restore(
            &mut model,
            &pt,
            &mut kkt,
            &InertiaSettings::default(),
            1e-8,
            500,
            |_, _| seen += 1,
        );
        let steps = match &out {
            Outcome::Restored { steps, .. }
            | Outcome::Infeasible { steps, .. }
            | Outcome::Stuck { steps, .. } => *steps,
        };
        assert_eq!(seen, steps, "every step is reported");
        (out, entry)
    }

    #[test]
    fn a_feasible_problem_is_restored_to_a_tenth_of_its_violation() {
        let case = Case {
            kind: 0,
            lo: -10.0,
            hi: 10.0,
        };
        let (out, entry) = run(case, [3.0, -2.0]);
        let Outcome::Restored { point, steps } = out else {
            panic!("not restored: {out:?}");
        };
        let after = violation(case, &point.c);
        assert!(entry > 10.0, "{entry}");
        assert!(after <= RESTORED_FRACTION * entry, "{after} of {entry}");
        assert!((1..=MAX_STEPS).contains(&steps), "{steps}");
        // The Jacobian came with the point: c = (x1²+x2²−1, x1−x2).
        let (a, b) = (point.x[0], point.x[1]);
        assert_eq!(point.jac, vec![2.0 * a, 2.0 * b, 1.0, -1.0]);
    }

    #[test]
    fn a_variable_in_other_units_is_moved_and_not_certified_stationary() {
        // Unscaled, μ (relative to the largest squared entry, 1) held the
        // second variable to steps of 10⁻⁵ where it needs 10⁹, and once the
        // first row held, its gradient 10⁻⁹ r looked stationary.
        let case = Case {
            kind: 3,
            lo: -1e12,
            hi: 1e12,
        };
        let (out, entry) = run(case, [0.0, 0.0]);
        let Outcome::Restored { point, .. } = out else {
            panic!("not restored: {out:?}");
        };
        let after = violation(case, &point.c);
        assert!(after <= RESTORED_FRACTION * entry, "{after} of {entry}");
        assert!(
            (point.x[1] * 1e-9 - 1.0).abs() <= RESTORED_FRACTION,
            "{:?}",
            point.x
        );
    }

    #[test]
    fn a_violated_row_without_a_derivative_is_stuck_not_certified() {
        let case = Case {
            kind: 4,
            lo: -10.0,
            hi: 10.0,
        };
        let (out, _) = run(case, [0.5, 0.5]);
        let Outcome::Stuck { steps, reason, .. } = out else {
            panic!("not stuck: {out:?}");
        };
        assert_eq!(steps, 0);
        assert!(reason.contains("no derivative"), "{reason}");
    }

    #[test]
    fn an_infeasible_problem_ends_at_a_stationary_point_of_its_violation() {
        let case = Case {
            kind: 1,
            lo: -10.0,
            hi: 10.0,
        };
        let (out, _) = run(case, [1.0, 2.0]);
        let Outcome::Infeasible {
            point,
            stationarity,
            ..
        } = out
        else {
            panic!("no certificate: {out:?}");
        };
        assert!(stationarity <= STATIONARY, "{stationarity}");
        // The least violated point is the origin, violation 1.
        assert!(point.x.iter().all(|v| v.abs() < 1e-5), "{:?}", point.x);
        assert!((point.c[0] - 1.0).abs() < 1e-9, "{}", point.c[0]);
    }

    #[test]
    fn a_bound_that_blocks_feasibility_is_held_and_certified() {
        let case = Case {
            kind: 2,
            lo: 1.0,
            hi: 2.0,
        };
        let (out, _) = run(case, [1.5, 1.5]);
        let Outcome::Infeasible { point, .. } = out else {
            panic!("no certificate: {out:?}");
        };
        // x1 = 0 is out of reach: restoration stops on the bound x1 = 1.
        assert_eq!(point.x[0], 1.0);
        assert!(point.x.iter().all(|v| (1.0..=2.0).contains(v)));
    }
}
